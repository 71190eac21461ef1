//! `sond tune`: run a tuning config, with a progress bar, an NDJSON convergence log,
//! checkpoints, Ctrl-C and `--resume`.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use tune::{Checkpoint, Flow, Job, LogRecord, Monitor, SolverSettings, TuneSpec};

use super::eval::print_record;
use crate::cli::TuneArgs;
use crate::config::{invalid, load_json, parse_json, Override};
use crate::fsutil::{ensure_dir, write_atomic};

/// The tuning config `sond tune` runs when it is given none.
pub const DEFAULT_CONFIG: (&str, &str) = (
    "configs/tune/sond_paper_case1.json (built in)",
    include_str!("../../configs/tune/sond_paper_case1.json"),
);

/// Load and validate a tuning config (or the built-in default).
pub fn load_job(file: Option<&Path>, overrides: &[Override]) -> Result<(String, Job)> {
    let (name, spec): (String, TuneSpec) = match file {
        Some(f) => (f.display().to_string(), load_json(f, overrides)?),
        None => (
            DEFAULT_CONFIG.0.to_string(),
            parse_json(DEFAULT_CONFIG.0, DEFAULT_CONFIG.1, overrides)?,
        ),
    };
    let job = spec.validate().map_err(|p| invalid(&name, &p))?;
    Ok((name, job))
}

/// Where a job's files go.
struct Paths {
    record: PathBuf,
    log: PathBuf,
    checkpoint: PathBuf,
}

impl Paths {
    fn new(dir: &Path, name: &str) -> Self {
        Self {
            record: dir.join(format!("{name}.json")),
            log: dir.join(format!("{name}.log.ndjson")),
            checkpoint: dir.join(format!("{name}.checkpoint.json")),
        }
    }
}

/// Writes the log, draws the bar, saves checkpoints, watches Ctrl-C.
struct CliMonitor {
    log: BufWriter<File>,
    log_path: PathBuf,
    checkpoint: PathBuf,
    bar: ProgressBar,
    stop: Arc<AtomicBool>,
    error: Option<String>,
    start_evals: u64,
    start_s: f64,
}

impl Monitor for CliMonitor {
    fn iteration(&mut self, rec: &LogRecord) -> Flow {
        let line = serde_json::to_string(rec).expect("log records serialise");
        if let Err(e) = writeln!(self.log, "{line}").and_then(|_| self.log.flush()) {
            self.error = Some(format!("cannot write {}: {e}", self.log_path.display()));
            return Flow::Interrupt;
        }
        let dt = (rec.elapsed_s - self.start_s).max(1e-9);
        let rate = (rec.evaluations - self.start_evals) as f64 / dt;
        self.bar.set_position(rec.iteration);
        self.bar.set_message(format!(
            "{}  evals {}  best {:.6e}  {:.0} evals/s",
            rec.stage, rec.evaluations, rec.best_cost, rate
        ));
        if self.stop.load(Ordering::SeqCst) {
            Flow::Interrupt
        } else {
            Flow::Continue
        }
    }

    fn checkpoint(&mut self, ck: &Checkpoint) -> Result<(), String> {
        let text = serde_json::to_string(ck).map_err(|e| e.to_string())?;
        write_atomic(&self.checkpoint, text.as_bytes()).map_err(|e| format!("{e:#}"))
    }
}

/// Total iteration budget over the solver's stages (the bar's length; stalls end sooner).
fn budget(s: &SolverSettings) -> u64 {
    match s {
        SolverSettings::Pso { pso } => pso.iterations,
        SolverSettings::NelderMead { nm } | SolverSettings::MultistartNm { nm, .. } => {
            nm.iterations
        }
        SolverSettings::PsoNm { pso, polish } => pso.iterations + polish.iterations,
    }
}

/// Keep the first `n` lines of the log (a resume continues it from the checkpoint).
fn truncate_log(path: &Path, n: u64) -> Result<()> {
    let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut kept = String::new();
    for line in BufReader::new(file).lines().take(n as usize) {
        kept.push_str(&line.with_context(|| format!("cannot read {}", path.display()))?);
        kept.push('\n');
    }
    write_atomic(path, kept.as_bytes())
}

pub fn run(args: &TuneArgs) -> Result<ExitCode> {
    let (source, job) = load_job(args.config.as_deref(), &args.overrides.overrides)?;
    let paths = Paths::new(&args.out, &job.spec.name);
    let threads = args.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;

    let resume: Option<Checkpoint> = if args.resume {
        let text = std::fs::read_to_string(&paths.checkpoint).with_context(|| {
            format!(
                "--resume: cannot read the checkpoint {} (was the run started with this config and --out?)",
                paths.checkpoint.display()
            )
        })?;
        let ck: Checkpoint = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a checkpoint", paths.checkpoint.display()))?;
        truncate_log(&paths.log, ck.iteration)?;
        Some(ck)
    } else {
        None
    };
    ensure_dir(&args.out)?;
    let (start_evals, start_s) = resume
        .as_ref()
        .map_or((0, 0.0), |ck| (ck.evaluations, ck.elapsed_s));
    let log = OpenOptions::new()
        .create(true)
        .write(true)
        .append(resume.is_some())
        .truncate(resume.is_none())
        .open(&paths.log)
        .with_context(|| format!("cannot write {}", paths.log.display()))?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be installed in one process; tests run one job each.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = ProgressBar::new(budget(&job.spec.solver));
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} it  {msg}  ETA {eta}")
            .expect("static template"),
    );
    eprintln!(
        "tuning {} ({source}) on {threads} thread(s); log {}",
        job.spec.name,
        paths.log.display()
    );
    let mut monitor = CliMonitor {
        log: BufWriter::new(log),
        log_path: paths.log.clone(),
        checkpoint: paths.checkpoint.clone(),
        bar,
        stop,
        error: None,
        start_evals,
        start_s,
    };
    let run = job.run();
    let outcome = match resume {
        Some(ck) => run.resume(ck, &pool, &mut monitor),
        None => run.start(&pool, &mut monitor),
    };
    monitor.bar.finish_and_clear();
    if let Some(e) = monitor.error.take() {
        bail!(e);
    }
    let outcome = outcome.with_context(|| format!("tuning {}", job.spec.name))?;
    let record = job.record(&outcome, threads, env!("CARGO_PKG_VERSION"));
    let text = serde_json::to_string_pretty(&record)?;
    write_atomic(&paths.record, text.as_bytes())?;
    if !record.interrupted && paths.checkpoint.exists() {
        std::fs::remove_file(&paths.checkpoint)
            .with_context(|| format!("cannot remove {}", paths.checkpoint.display()))?;
    }
    println!("{}", print_record(&paths.record, &record));
    if let Some(mb) = peak_resident_mb() {
        eprintln!("peak resident memory: {mb:.1} MB");
    }
    eprintln!(
        "wrote {} and {}{}",
        paths.record.display(),
        paths.log.display(),
        if record.interrupted {
            format!(
                "; interrupted: the best so far is kept, `--resume` continues from {}",
                paths.checkpoint.display()
            )
        } else {
            String::new()
        }
    );
    Ok(ExitCode::SUCCESS)
}

/// The process's peak resident set size (VmHWM), where the OS tells it (Linux).
fn peak_resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
