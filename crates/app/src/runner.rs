//! Running one tuning job to its files: the rayon pool, the NDJSON log, the checkpoints
//! and the tuned record, each written atomically. `sond tune` and `sond serve` both run
//! their jobs through [`run_job`], so that a job gives the same record either way, and
//! both resume through it: a checkpoint is checked here (sealed file, config, dimensions)
//! before anything of the run is touched.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;

use anyhow::{anyhow, Context, Result};
use tune::{Checkpoint, Flow, Job, LogRecord, Monitor, SolverSettings, Termination, TunedRecord};

use crate::exit::RunFailed;
use crate::fsutil::{read_input, write_atomic};

/// Where a job's files go.
#[derive(Debug, Clone)]
pub struct JobFiles {
    /// The tuned record (JSON).
    pub record: PathBuf,
    /// The convergence log (NDJSON, one line per iteration).
    pub log: PathBuf,
    /// The latest checkpoint (JSON).
    pub checkpoint: PathBuf,
    /// The directory the config's relative record paths are relative to: the tuned
    /// record gets them relative to its own directory (none: no files were read).
    pub records_from: Option<PathBuf>,
}

/// Writes the log, hands the checkpoints to the writer thread ([`write_each`]) and
/// every log record to `watch`.
struct FileMonitor<'a> {
    log: BufWriter<File>,
    log_path: &'a Path,
    checkpoints: mpsc::SyncSender<String>,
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
        let text = tune::integrity::seal(ck).map_err(|e| e.to_string())?;
        self.checkpoints
            .send(text)
            .map_err(|_| "the checkpoint writer stopped".to_string())
    }
}

/// Write each checkpoint text received to `path` (atomically and durably) while the run
/// goes on. The channel is a rendezvous: a checkpoint is handed over only once the one
/// before it is on the disk, so the run waits for the disk only when checkpoints come
/// faster than it writes them, and the checkpoint on the disk is never more than one
/// behind the last one handed over. Ends when the sender is dropped.
fn write_each(path: &Path, texts: mpsc::Receiver<String>) -> Result<()> {
    for text in texts {
        write_atomic(path, text.as_bytes())?;
    }
    Ok(())
}

/// The worker threads a command runs on: `--threads`, or every core.
pub fn threads(arg: Option<u16>) -> usize {
    arg.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    )
}

/// A flag that Ctrl-C sets (a second handler cannot be installed in one process; each
/// command runs its jobs under one).
pub fn stop_on_ctrl_c() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
    stop
}

/// Total iteration budget over the solver's stages (stalls end sooner).
pub fn budget(s: &SolverSettings) -> u64 {
    s.iterations()
}

/// Read a checkpoint written by [`run_job`]: a sealed file of this build's format whose
/// checksum matches (whether it belongs to the job, [`run_job`] checks).
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint> {
    let text = read_input(path).context("cannot read the checkpoint")?;
    tune::integrity::open(&text).map_err(|e| anyhow!("{}: refused: {e}", path.display()))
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

/// The config hash of the record [`run_job`] writes for `job` to `files`: the job's config
/// with its measured records' paths made relative to the record's directory, stamped
/// (`tune::integrity::ConfigStamp`). A record on the disk carrying it is that job's.
pub fn record_hash(job: &Job, files: &JobFiles) -> String {
    let mut spec = job.spec.clone();
    if let Some(from) = &files.records_from {
        crate::records::rebase(&mut spec, from, &crate::records::base_of(&files.record));
    }
    tune::integrity::ConfigStamp::of(&spec).hash
}

/// Run `job` on `threads` worker threads, from the start or from `resume` (whose log is
/// cut back to the checkpoint's iteration first), writing the log, the checkpoints and
/// finally the record. `watch` sees every log record once it is written and may stop
/// the run ([`Flow::Interrupt`]): the best so far is then written, marked interrupted,
/// and the checkpoint is kept; a run that ends otherwise removes its checkpoint.
///
/// A `resume` checkpoint that does not belong to `job` (another config: the error names
/// every field that changed; or dimensions that do not fit) is refused before the log
/// is touched. A run whose every candidate failed writes its record (termination
/// `diverged`) and returns an error marked [`RunFailed`], as does a failure to write.
pub fn run_job(
    job: &Job,
    files: &JobFiles,
    threads: usize,
    resume: Option<Checkpoint>,
    watch: &mut (dyn FnMut(&LogRecord) -> Flow + Send),
) -> Result<TunedRecord> {
    let run = job.run();
    if let Some(ck) = &resume {
        run.check(ck)
            .map_err(|e| anyhow!("{}: refused: {e}", files.checkpoint.display()))?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")
        .context(RunFailed)?;
    if let Some(ck) = &resume {
        truncate_log(&files.log, ck.iteration).context(RunFailed)?;
    }
    let log = OpenOptions::new()
        .create(true)
        .write(true)
        .append(resume.is_some())
        .truncate(resume.is_none())
        .open(&files.log)
        .with_context(|| format!("cannot write {}", files.log.display()))
        .context(RunFailed)?;
    let (outcome, log_error, written) = std::thread::scope(|s| {
        let (checkpoints, texts) = mpsc::sync_channel(0);
        let path = files.checkpoint.as_path();
        let writer = s.spawn(move || write_each(path, texts));
        let mut monitor = FileMonitor {
            log: BufWriter::new(log),
            log_path: &files.log,
            checkpoints,
            watch,
            error: None,
        };
        let outcome = match resume {
            Some(ck) => run.resume(ck, &pool, &mut monitor),
            None => run.start(&pool, &mut monitor),
        };
        let log_error = monitor.error.take();
        drop(monitor); // the writer writes what it has and ends
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(anyhow!("the checkpoint writer panicked")));
        (outcome, log_error, written)
    });
    written.context(RunFailed)?;
    if let Some(e) = log_error {
        return Err(anyhow!(e).context(RunFailed));
    }
    let outcome = outcome
        .context(RunFailed)
        .with_context(|| format!("tuning {}", job.spec.name))?;
    let mut record = job.record(&outcome, threads, env!("CARGO_PKG_VERSION"));
    if let Some(from) = &files.records_from {
        crate::records::rebase(
            &mut record.config,
            from,
            &crate::records::base_of(&files.record),
        );
    }
    record.config_hash = Some(record_hash(job, files));
    let text = serde_json::to_string_pretty(&record)?;
    write_atomic(&files.record, text.as_bytes()).context(RunFailed)?;
    if !record.interrupted && files.checkpoint.exists() {
        std::fs::remove_file(&files.checkpoint)
            .with_context(|| format!("cannot remove {}", files.checkpoint.display()))
            .context(RunFailed)?;
    }
    if record.termination == Termination::Diverged {
        return Err(anyhow!(
            "tuning {}: every candidate failed (cost NaN or at the penalty) in {} evaluations, \
             so there is no result (the record {} says `diverged`); the best candidate failed with: \
             {}",
            job.spec.name,
            record.evaluations,
            files.record.display(),
            record.tuned.failure.as_deref().unwrap_or("(no message)")
        )
        .context(RunFailed));
    }
    Ok(record)
}
