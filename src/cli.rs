//! The command line, as clap derive types.
//!
//! The items' doc comments are clap's `--help` text, written for a terminal: a path such
//! as `<out>/<name>.json` is plain text there, not an HTML tag.
#![allow(rustdoc::invalid_html_tags)]

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use app::config::Override;

/// Simulate and compare nonlinear tracking differentiators (the SOND and its rivals).
#[derive(Debug, Parser)]
#[command(name = "sond", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run every method of each scenario config, with the step-halving convergence
    /// check, and print a Table-II-style table beside the paper's figures.
    Compare(CompareArgs),
    /// Tune a method's parameters (PSO, Nelder–Mead, PSO→NM, multi-start NM); with no
    /// config, the SOND on the paper's case 1. Writes <out>/<name>.json and a log.
    Tune(TuneArgs),
    /// Re-simulate tuned parameter sets beside the reference (paper's) parameters.
    Eval(EvalArgs),
    /// Which differentiator for this noise? Tune every family (the paper's six, Han TD,
    /// linear TD, and in sampled-data mode the Savitzky–Golay FIR, Butterworth + difference
    /// and steady-state Kalman baselines) on one tuning config's objective and budget, and
    /// rank them in one table; one tuned record per family and a summary JSON.
    Design(DesignArgs),
    /// The lag/noise trade-off: each family tuned on lag + λ·noise for a sweep of λ, the
    /// fronts on one plot, the config's reference set (Table I's) placed against them.
    Front(FrontArgs),
    /// Tune one tuning config at every point of a sweep config (a grid or a list of field
    /// overrides: weights, seeds, scenarios, plant numbers), one record per job, sharded
    /// across processes or machines (Slurm job arrays, Kubernetes Indexed Jobs) and merged
    /// into one summary and front.
    Sweep(SweepArgs),
    /// At a parameter point (default: the reference, the paper's), each index's normalised
    /// gradient and Hessian by finite differences, its eigen-directions (identifiable
    /// combinations and ridges), and whether the point is stationary for it.
    Sensitivity(SensitivityArgs),
    /// Draw the convergence curve of a tuning log (SVG and PNG).
    PlotLog(PlotLogArgs),
    /// Run each controller config (ADRC on the PMDC motor) with the step-halving check,
    /// write its time series (CSV) and metrics (JSON), print the figures side by side.
    Simulate(SimulateArgs),
    /// Check configs and tuned records against the types and the rules; list every
    /// problem of every file, each with its field path.
    Validate(ValidateArgs),
    /// Export a tuned record: parameters (JSON, CSV), or the sampled-data update of its
    /// differentiator, or its sampled ADRC controller, as C (header-only, double and
    /// float), Python or MATLAB/Octave code.
    Export(ExportArgs),
    /// Print or write the JSON Schemas of the configs and tuned records (docs/schema/).
    Schema(SchemaArgs),
    /// Serve tuning jobs over HTTP (JSON): submit tuning configs, poll their progress,
    /// fetch tuned records and logs; jobs are kept under --data and survive restarts.
    Serve(ServeArgs),
    /// Frequency response of each method of a scenario config: the closed form of its
    /// linearisation (SOND, HGTD, linear TD) and the empirical response of every method
    /// by sine-stream simulation; CSV, JSON and Bode plots (SVG and PNG).
    Freq(FreqArgs),
    /// What a measured noise record is: RMS, mean, the Welch PSD, its tones and its
    /// quantisation step, fitted as scenario noise components (a config fragment that
    /// scenarios and tuning configs take as it is), checked band by band, and plotted.
    Noise(NoiseArgs),
    /// One job of `sond serve`, in a worker process of its own (started by the server;
    /// not for use by hand).
    #[command(name = "__job", hide = true)]
    Job(JobArgs),
}

/// `sond noise`.
#[derive(Debug, Args)]
pub struct NoiseArgs {
    /// The record (CSV: a header of column names, then one number per column a line; `#`
    /// comments; a time column `t`, `time` or `time_s`, or a comment `# rate_hz = R`).
    #[arg(value_name = "RECORD")]
    pub record: PathBuf,
    /// The column to analyse (default: the one column that is not the time).
    #[arg(long, value_name = "NAME")]
    pub column: Option<String>,
    /// Sample rate in Hz, for a record without a time column or `# rate_hz`.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Welch segment length in samples (default: the largest power of two up to 1/8 of the
    /// record, 16 … 65536).
    #[arg(long, value_name = "N")]
    pub segment: Option<usize>,
    /// Fraction of a Welch segment shared with the next (0 … 0.95).
    #[arg(long, default_value_t = 0.5)]
    pub overlap: f64,
    /// A tone must stand this factor above the PSD's background (10 = 10 dB).
    #[arg(long, default_value_t = 10.0)]
    pub tone_threshold: f64,
    /// Points of the fitted coloured PSD table (log-spaced).
    #[arg(long, default_value_t = 32)]
    pub points: usize,
    /// Directory for `<record>.noise.json` (the fitted components) and `<record>.psd.svg|png`.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Print the whole analysis (PSD, background, tones, model, band check) as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `sond __job` (hidden): what `sond serve` gives a worker process.
#[derive(Debug, Args)]
pub struct JobArgs {
    /// The job's directory (config.json; log, checkpoint and result are written there).
    #[arg(long, value_name = "DIR")]
    pub dir: PathBuf,
    /// Rayon threads of the run.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: u16,
    /// Data memory limit in MiB (0: none).
    #[arg(long, default_value_t = 0)]
    pub memory_mib: u64,
    /// CPU time limit in s (0: none).
    #[arg(long, default_value_t = 0)]
    pub cpu_s: u64,
    /// The server's pid: the worker dies with it.
    #[arg(long)]
    pub parent: u32,
    /// The server's `--max-steps`, `--max-work` and `--max-memory`: the job is validated
    /// again under them.
    #[arg(long)]
    pub max_steps: u64,
    /// See `max_steps`.
    #[arg(long)]
    pub max_work: u64,
    /// See `max_steps`.
    #[arg(long)]
    pub max_memory: u64,
    /// The server's `--max-evaluations`: a job asking for more is refused.
    #[arg(long)]
    pub max_evaluations: u64,
}

/// `sond freq`.
#[derive(Debug, Args)]
pub struct FreqArgs {
    /// Scenario config (JSON): its methods are analysed; its signal and noise are not used.
    /// Or a tuned differentiator record: its tuned parameters.
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    #[command(flatten)]
    pub overrides: ConfigArgs,
    /// With a tuned record: analyse the reference parameters beside the tuned ones.
    #[arg(long)]
    pub reference: bool,
    /// Directory for freq.csv, freq.json and the Bode plots.
    #[arg(long, default_value = "freq", value_name = "DIR")]
    pub out: PathBuf,
    /// Lowest frequency in Hz.
    #[arg(long, default_value_t = 0.5)]
    pub f_min: f64,
    /// Highest frequency in Hz (of a sampled-data scenario's update, the log grid runs on
    /// to its Nyquist frequency).
    #[arg(long, default_value_t = 500.0)]
    pub f_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 25)]
    pub points: usize,
    /// Input amplitudes of the sine streams (the nonlinear methods depend on it).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1.0])]
    pub amplitudes: Vec<f64>,
}

/// The `--set` option of a command, with examples for the kind of file it reads (a test
/// runs every example of every `--help` on a bundled file of that kind).
macro_rules! overrides {
    ($(#[$meta:meta])* $name:ident, $doc:literal) => {
        $(#[$meta])*
        #[derive(Debug, Args)]
        pub struct $name {
            #[doc = $doc]
            #[arg(long = "set", value_name = "PATH=VALUE", value_parser = Override::parse)]
            pub overrides: Vec<Override>,
        }
    };
}

overrides!(
    /// `--set` for the commands that read scenario configs.
    ConfigArgs,
    "Override a field of the scenario config before validation, e.g. `--set step=0.001` or `--set methods[5].method.rho=20` (or `methods.5.method.rho=20`); for a tuned record, a field of the scenario it runs, whose tuned method is `methods[0]` (with --reference the reference one is `methods[1]`), e.g. `--set methods[0].method.rho=20`. The value is JSON (a bare word is a string); a path segment in double quotes may contain dots"
);

overrides!(
    /// `--set` for `sond tune`.
    TuneOverrides,
    "Override a field of the tuning config before validation, e.g. `--set solver.pso.iterations=20` or `--set objective.scenario.step=0.0005`. The value is JSON (a bare word is a string); a path segment in double quotes may contain dots"
);

overrides!(
    /// `--set` for `sond simulate`.
    ControllerOverrides,
    "Override a field of the controller config before validation, e.g. `--set controller.law.k11=150` or `--set step=0.0005`; for a tuned record, a field of its scenario. The value is JSON (a bare word is a string); a path segment in double quotes may contain dots"
);

overrides!(
    /// `--set` for `sond validate` (any kind of file).
    AnyOverrides,
    "Override a field of every file before it is checked, e.g. `--set horizon=1` (a scenario or controller config) or `--set seed=7` (a tuning config). The value is JSON (a bare word is a string); a path segment in double quotes may contain dots"
);

/// `sond compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario configs (JSON), e.g. configs/paper/case1.json, or tuned differentiator
    /// records (tuned/<name>.json: their scenario with the tuned parameters).
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// With a tuned record: run the reference parameters (e.g. the paper's) beside the
    /// tuned ones.
    #[arg(long)]
    pub reference: bool,
    /// Print JSON instead of the table.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the tables as Markdown (paper mode and converged, beside the paper's
    /// figures), as pasted into docs/results.md.
    #[arg(long)]
    pub markdown: bool,
    /// Also draw each method's input, estimate and error at the base step, and an
    /// overlay of all estimates, as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `sond tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Tuning config (JSON); default: the built-in configs/tune/sond_paper_case1.json.
    #[arg(value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub overrides: TuneOverrides,
    /// Seconds between the plain progress lines written to stderr when it is not a
    /// terminal (a log file, CI); on a terminal a progress bar is drawn instead.
    #[arg(long, default_value_t = 10.0, value_name = "S", value_parser = positive_seconds)]
    pub progress_every: f64,
    /// Directory for the tuned record, the log and the checkpoint (default `out/`, a working
    /// directory: the repository's own `tuned/` records are only replaced on purpose, with
    /// `--out tuned`).
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads for the candidates (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Continue from <out>/<name>.checkpoint.json.
    #[arg(long)]
    pub resume: bool,
}

/// `sond design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// A differentiator tuning config: its scenario, objective, noise seeds (and held-out
    /// seeds), solver and stopping rules are every family's.
    #[arg(value_name = "CONFIG", required_unless_present = "summary")]
    pub config: Option<PathBuf>,
    /// Print the table of a design already run from its summary (`<name>.design.json`)
    /// instead of running one.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["config", "plot", "families"])]
    pub summary: Option<PathBuf>,
    /// Print the table as Markdown (as in docs/results.md).
    #[arg(long)]
    pub markdown: bool,
    /// The families to tune, comma-separated (default: all of them, in the order sond,
    /// hgtd, red, hcnd, rcnd, reucaod, han_td, linear_td, savgol, butterworth, kalman).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub families: Option<Vec<String>>,
    #[command(flatten)]
    pub overrides: TuneOverrides,
    /// Directory for the tuned records, logs and the summary (`<name>.design.json`).
    #[arg(long, default_value = "out/design", value_name = "DIR")]
    pub out: PathBuf,
    /// Also draw every tuned family's estimate (one figure each and an overlay) and the
    /// costs, as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Seconds between progress lines on stderr.
    #[arg(long, default_value_t = 10.0, value_name = "S", value_parser = positive_seconds)]
    pub progress_every: f64,
    /// Worker threads for the candidates (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

/// Where `sond sensitivity` looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensitivityPoint {
    /// The config's reference set (the scenario method's parameters, e.g. Table I's).
    Reference,
    /// A tuned record's tuned set.
    Tuned,
}

/// `sond sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// A tuning config or a tuned record (its config).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The point: the reference set, or a record's tuned set.
    #[arg(long, value_enum, default_value = "reference")]
    pub at: SensitivityPoint,
    /// The parameters to vary, comma-separated (default: the config's free ones; a
    /// differentiator's may name any of its method's, e.g. `a,b,c,rho`).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub free: Option<Vec<String>>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub overrides: TuneOverrides,
    /// Worker threads for the evaluations (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

/// `sond sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Run a sweep (or one shard of it), or merge shards.
    #[command(subcommand)]
    pub command: SweepCommand,
}

/// `sond sweep run` / `sond sweep merge`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Run the jobs of a sweep config, or of one shard of it, one after another (each on
    /// every thread), writing <out>/<sweep>-NNN.json (the tuned record) and its log per job,
    /// then the shard's manifest <out>/<sweep>.shard-K-of-N.json. The shard is --shard K/N,
    /// else SLURM_ARRAY_TASK_ID (less SLURM_ARRAY_TASK_MIN) of SLURM_ARRAY_TASK_COUNT, else
    /// JOB_COMPLETION_INDEX of --shards N, else the whole sweep (shard 1 of 1).
    Run(SweepRunArgs),
    /// Merge the shard manifests found in the directories (every shard of one sweep, once
    /// each) and the records beside them into a summary JSON, with the front of the
    /// sweep's two figures (and its plot: <file stem>_front.svg and .png beside it).
    Merge(SweepMergeArgs),
}

/// `sond sweep run`.
#[derive(Debug, Args)]
pub struct SweepRunArgs {
    /// The sweep config (configs/sweeps/*.json).
    #[arg(value_name = "SWEEP")]
    pub config: PathBuf,
    /// Run only shard K of N, K counted from 1 (job i, from 0, is in shard i mod N + 1);
    /// the scheduler's variables are then not read.
    #[arg(long, value_name = "K/N", value_parser = app::sweep::Shard::parse)]
    pub shard: Option<app::sweep::Shard>,
    /// The number of shards: required with JOB_COMPLETION_INDEX (a Kubernetes Indexed Job's
    /// `completions`), checked against --shard or SLURM_ARRAY_TASK_COUNT otherwise.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Directory for the records, logs and the shard's manifest (shared by every shard, or
    /// one per shard: `sond sweep merge` takes several).
    #[arg(long, default_value = "out/sweep", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads for the candidates (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// List the shard's jobs and their overrides (every job validated) without running them.
    #[arg(long)]
    pub dry_run: bool,
    /// Continue a shard that was stopped (Ctrl-C, a preempted or requeued task): a job whose
    /// complete record is in --out with this job's config hash is kept as it is, an
    /// interrupted one continues from its checkpoint, the others run.
    #[arg(long)]
    pub resume: bool,
}

/// `sond sweep merge`.
#[derive(Debug, Args)]
pub struct SweepMergeArgs {
    /// Directories holding shard manifests and their records.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// The summary JSON to write (every job by index: overrides, cost, figures, free
    /// parameters; and the front).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `sond front`.
#[derive(Debug, Args)]
pub struct FrontArgs {
    /// A differentiator tuning config: its scenario, noise seeds, solver and stopping rules
    /// are every point's (its weights are replaced by lag and noise).
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    /// The families, comma-separated (default: sond, linear_td, savgol, butterworth, kalman;
    /// the filters only in sampled-data mode).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub families: Option<Vec<String>>,
    /// Weights per family (λ log-spaced from --lambda-min to --lambda-max), 2 to 25.
    #[arg(long, default_value_t = 7)]
    pub points: usize,
    /// Smallest λ (the fastest set of each front).
    #[arg(long, default_value_t = 0.01)]
    pub lambda_min: f64,
    /// Largest λ (the smoothest set).
    #[arg(long, default_value_t = 100.0)]
    pub lambda_max: f64,
    #[command(flatten)]
    pub overrides: TuneOverrides,
    /// Directory for the tuned records, the front (`<name>.front.json`) and its plot.
    #[arg(long, default_value = "out/front", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads for the candidates (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

/// `sond eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Tuned records (tuned/*.json).
    #[arg(required = true, value_name = "TUNED")]
    pub records: Vec<PathBuf>,
    /// Print JSON.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print one Markdown table row per record (as in docs/results.md).
    #[arg(long)]
    pub markdown: bool,
    /// Rerun each tuned set as a sampled-data filter (input held over the sample) in
    /// single and in double precision and report the drift of every index.
    #[arg(long = "f32", conflicts_with = "markdown")]
    pub f32: bool,
    /// Sample period for --f32 in s (default: the record's scenario step).
    #[arg(long, value_name = "S", requires = "f32")]
    pub ts: Option<f64>,
    /// Also draw the tuned set beside the reference (a differentiator's input, estimates
    /// and errors and their overlay; a controller's Fig. 9 panels and the overlay of the
    /// outputs) as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR", conflicts_with = "f32")]
    pub plot: Option<PathBuf>,
}

/// `sond plot-log`.
#[derive(Debug, Args)]
pub struct PlotLogArgs {
    /// A convergence log (tuned/<name>.log.ndjson).
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Output directory (default: beside the log).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also draw the best parameters' traces (`<name>.parameters.svg|png`, a panel per
    /// parameter, on a log axis where its values span a decade or more).
    #[arg(long)]
    pub parameters: bool,
}

/// `sond simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Controller configs (JSON), e.g. configs/iadrc/paper_pmdc.json, or tuned controller
    /// records (tuned/<name>.json: their scenario with the tuned gains).
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ControllerOverrides,
    /// With a tuned record: run the reference gains (e.g. the paper's) beside the tuned ones.
    #[arg(long)]
    pub reference: bool,
    /// Directory for `<name>.csv` (time series) and `<name>.metrics.json`.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Print the table as Markdown (as in docs/results.md).
    #[arg(long)]
    pub markdown: bool,
    /// Also draw the panels of the paper's Fig. 9 for each config (and an overlay of
    /// the outputs when several are given) as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `sond validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Scenario, controller or tuning configs, or tuned records (JSON); the kind is
    /// told by the content.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Applied to every file before it is checked (the schema and the rules see the
    /// overridden document), as the commands apply it.
    #[command(flatten)]
    pub config: AnyOverrides,
}

/// `sond export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A tuned record (tuned/*.json).
    #[arg(value_name = "TUNED")]
    pub record: PathBuf,
    /// Output format.
    #[arg(long, value_parser = format_parser())]
    pub format: export::Format,
    /// Sample period of the generated update in s. Default: a differentiator set's
    /// scenario step; a controller set's `mode.period` if it was tuned sampled (a
    /// continuous-time controller has no period: --ts is then required).
    #[arg(long, value_name = "S")]
    pub ts: Option<f64>,
    /// Scheme of one sampled step of an ODE. Default: a differentiator set's scenario
    /// integrator; a controller set's `mode.scheme` if it was tuned sampled, else its
    /// scenario integrator. (Han's TD as a differentiator is discrete and ignores it.)
    #[arg(long, value_name = "SCHEME", value_parser = scheme_parser())]
    pub scheme: Option<sim::Scheme>,
    /// Write to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// An export format on the command line, by its name (`export::Format`).
fn format_parser() -> impl clap::builder::TypedValueParser<Value = export::Format> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(
        export::Format::ALL
            .iter()
            .map(|f| PossibleValue::new(f.name()).help(f.title())),
    )
    .map(|name| export::Format::from_name(&name).expect("the parser admits only listed names"))
}

/// An integration scheme on the command line, by its config name, from the registry
/// (`sim::integrate`'s `schemes!`).
fn scheme_parser() -> impl clap::builder::TypedValueParser<Value = sim::Scheme> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(
        sim::Scheme::ALL
            .iter()
            .map(|s| PossibleValue::new(s.name()).help(s.title())),
    )
    .map(|name| sim::Scheme::from_name(&name).expect("the parser admits only listed names"))
}

/// `sond schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// Write every schema into this directory (as checked in under docs/schema/)
    /// instead of listing them.
    #[arg(long, value_name = "DIR")]
    pub write: Option<PathBuf>,
}

/// `sond serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0: any free port, printed on stdout). Anything but
    /// loopback requires a token.
    #[arg(long, default_value = "127.0.0.1:8700")]
    pub addr: SocketAddr,
    /// Directory the jobs are kept in: per job its config, state, log, checkpoint, result.
    #[arg(long, value_name = "DIR")]
    pub data: PathBuf,
    /// Jobs run at once.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    pub workers: u16,
    /// Worker threads per job (default: the cores divided by --workers, at least 1);
    /// results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Bearer token every request must carry (default: the environment variable
    /// SOND_TOKEN, which keeps it out of the process list).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// Jobs waiting at most; past it a submission gets 503.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    pub queue: u32,
    /// Largest request body, in bytes; past it 413.
    #[arg(long, value_name = "BYTES", default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_body: u64,
    /// Largest `stop.max_evaluations` a job may set (past it 400), and the value given
    /// to jobs that set none.
    #[arg(long, value_name = "N", default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_evaluations: u64,
    /// Most steps one simulation of a job may take at its finest refinement level
    /// (docs/configs.md, "Limits"); past it 400.
    #[arg(long, value_name = "N", default_value_t = sim::limits::Limits::CLI.max_steps, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_steps: u64,
    /// Most work a job may ask for, in input samples (its evaluations × the work of
    /// each, plus its inputs and final assessment); also caps the work of one
    /// evaluation and the noise work. Past it 400.
    #[arg(long, value_name = "N", default_value_t = sim::limits::Limits::CLI.max_job_work, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_work: u64,
    /// Most memory a job's largest allocations may take, in bytes (input grids,
    /// realised noise, traces); past it 400.
    #[arg(long, value_name = "BYTES", default_value_t = 1 << 30, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_memory: u64,
    /// Memory (data: heap and private mappings) each job's worker process may use, in
    /// MiB; past it the job fails. 0: no limit.
    #[arg(long, value_name = "MIB", default_value_t = 4096)]
    pub worker_memory_mib: u64,
    /// CPU time each start of a job's worker process may use (over all its threads), in
    /// s; past it the job fails (SIGXCPU). 0: no limit.
    #[arg(long, value_name = "S", default_value_t = 86_400)]
    pub worker_cpu_s: u64,
    /// Time a job has to stop after `DELETE` or its `stop.wall_time_s` before its worker
    /// is killed, in s.
    #[arg(long, value_name = "S", default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub stop_grace_s: u64,
    /// Connections served at once (default: what the open-file limit leaves, at most
    /// 4096); one past it gets 503 with Retry-After. Must leave room under `ulimit -n`.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_connections: Option<u64>,
    /// Time a request's head may take to arrive (from the connection's start or the
    /// previous answer), in s; past it the connection is closed.
    #[arg(long, value_name = "S", default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub header_timeout_s: u64,
    /// Time a request's body may take to arrive, in s; past it 408.
    #[arg(long, value_name = "S", default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub body_timeout_s: u64,
    /// Time a connection may pass without a byte read or written, in s; past it the
    /// connection is closed.
    #[arg(long, value_name = "S", default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..=3600))]
    pub idle_timeout_s: u64,
}

/// A number of seconds > 0 and finite.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}`: must be a number of seconds > 0")),
    }
}
