//! The command line, as clap derive types.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::config::Override;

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
    /// Draw the convergence curve of a tuning log (SVG and PNG).
    PlotLog(PlotLogArgs),
    /// Run each controller config (ADRC on the PMDC motor) with the step-halving check,
    /// write its time series (CSV) and metrics (JSON), print the figures side by side.
    Simulate(SimulateArgs),
    /// Frequency response of each method of a scenario config: the closed form of its
    /// linearisation (SOND, HGTD, linear TD) and the empirical response of every method
    /// by sine-stream simulation; CSV, JSON and Bode plots (SVG and PNG).
    Freq(FreqArgs),
}

/// `sond freq`.
#[derive(Debug, Args)]
pub struct FreqArgs {
    /// Scenario config (JSON): its methods are analysed; its signal and noise are not used.
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    #[command(flatten)]
    pub overrides: ConfigArgs,
    /// Directory for freq.csv, freq.json and the Bode plots.
    #[arg(long, default_value = "freq", value_name = "DIR")]
    pub out: PathBuf,
    /// Lowest frequency in Hz.
    #[arg(long, default_value_t = 0.5)]
    pub f_min: f64,
    /// Highest frequency in Hz.
    #[arg(long, default_value_t = 500.0)]
    pub f_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 25)]
    pub points: usize,
    /// Input amplitudes of the sine streams (the nonlinear methods depend on it).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1.0])]
    pub amplitudes: Vec<f64>,
}

/// Options shared by every command that reads configs.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Override a config field before validation, e.g. `--set step=0.001` or
    /// `--set methods.5.method.rho=20`; the value is JSON (a bare word is a string).
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = Override::parse)]
    pub overrides: Vec<Override>,
}

/// `sond compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario configs (JSON), e.g. configs/paper/case1.json.
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Print JSON instead of the table.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the tables as Markdown (paper mode and converged, beside the paper's
    /// figures), as pasted into README.md.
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
    pub overrides: ConfigArgs,
    /// Directory for the tuned record, the log and the checkpoint.
    #[arg(long, default_value = "tuned", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads for the candidates (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Continue from <out>/<name>.checkpoint.json.
    #[arg(long)]
    pub resume: bool,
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
    /// Print one Markdown table row per record (as in the README).
    #[arg(long)]
    pub markdown: bool,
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
}

/// `sond simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Controller configs (JSON), e.g. configs/iadrc/paper_pmdc.json.
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Directory for `<name>.csv` (time series) and `<name>.metrics.json`.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Print the table as Markdown (as in the README).
    #[arg(long)]
    pub markdown: bool,
    /// Also draw the panels of the paper's Fig. 9 for each config (and an overlay of
    /// the outputs when several are given) as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}
