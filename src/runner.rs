//! Running one tuning job to its files: the rayon pool, the NDJSON log, the checkpoints
//! and the tuned record, each written atomically. `sond tune` and `sond serve` both run
//! their jobs through [`run_job`], so that a job gives the same record either way.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use tune::{Checkpoint, Flow, Job, LogRecord, Monitor, SolverSettings, TunedRecord};

use crate::fsutil::write_atomic;

/// Where a job's files go.
#[derive(Debug, Clone)]
pub struct JobFiles {
    /// The tuned record (JSON).
    pub record: PathBuf,
    /// The convergence log (NDJSON, one line per iteration).
    pub log: PathBuf,
    /// The latest checkpoint (JSON).
    pub checkpoint: PathBuf,
}

/// Writes the log and the checkpoints; hands every log record to `watch`.
struct FileMonitor<'a> {
    log: BufWriter<File>,
    log_path: &'a Path,
    checkpoint: &'a Path,
    watch: &'a mut (dyn FnMut(&LogRecord) -> Flow + Send),
    error: Option<String>,
}

impl Monitor for FileMonitor<'_> {
    fn iteration(&mut self, rec: &LogRecord) -> Flow {
        let line = serde_json::to_string(rec).expect("log records serialise");
        if let Err(e) = writeln!(self.log, "{line}").and_then(|_| self.log.flush()) {
            self.error = Some(format!("cannot write {}: {e}", self.log_path.display()));
            return Flow::Interrupt;
        }
        (self.watch)(rec)
    }

    fn checkpoint(&mut self, ck: &Checkpoint) -> Result<(), String> {
        let text = serde_json::to_string(ck).map_err(|e| e.to_string())?;
        write_atomic(self.checkpoint, text.as_bytes()).map_err(|e| format!("{e:#}"))
    }
}

/// Total iteration budget over the solver's stages (stalls end sooner).
pub fn budget(s: &SolverSettings) -> u64 {
    match s {
        SolverSettings::Pso { pso } => pso.iterations,
        SolverSettings::NelderMead { nm } | SolverSettings::MultistartNm { nm, .. } => {
            nm.iterations
        }
        SolverSettings::PsoNm { pso, polish } => pso.iterations + polish.iterations,
    }
}

/// Read a checkpoint written by [`run_job`].
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the checkpoint {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a checkpoint", path.display()))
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

/// Run `job` on `threads` worker threads, from the start or from `resume` (whose log is
/// cut back to the checkpoint's iteration first), writing the log, the checkpoints and
/// finally the record. `watch` sees every log record once it is written and may stop
/// the run ([`Flow::Interrupt`]): the best so far is then written, marked interrupted,
/// and the checkpoint is kept; a run that ends otherwise removes its checkpoint.
pub fn run_job(
    job: &Job,
    files: &JobFiles,
    threads: usize,
    resume: Option<Checkpoint>,
    watch: &mut (dyn FnMut(&LogRecord) -> Flow + Send),
) -> Result<TunedRecord> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    if let Some(ck) = &resume {
        truncate_log(&files.log, ck.iteration)?;
    }
    let log = OpenOptions::new()
        .create(true)
        .write(true)
        .append(resume.is_some())
        .truncate(resume.is_none())
        .open(&files.log)
        .with_context(|| format!("cannot write {}", files.log.display()))?;
    let mut monitor = FileMonitor {
        log: BufWriter::new(log),
        log_path: &files.log,
        checkpoint: &files.checkpoint,
        watch,
        error: None,
    };
    let run = job.run();
    let outcome = match resume {
        Some(ck) => run.resume(ck, &pool, &mut monitor),
        None => run.start(&pool, &mut monitor),
    };
    if let Some(e) = monitor.error.take() {
        bail!(e);
    }
    let outcome = outcome.with_context(|| format!("tuning {}", job.spec.name))?;
    let record = job.record(&outcome, threads, env!("CARGO_PKG_VERSION"));
    let text = serde_json::to_string_pretty(&record)?;
    write_atomic(&files.record, text.as_bytes())?;
    if !record.interrupted && files.checkpoint.exists() {
        std::fs::remove_file(&files.checkpoint)
            .with_context(|| format!("cannot remove {}", files.checkpoint.display()))?;
    }
    Ok(record)
}
