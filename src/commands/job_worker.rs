//! `sond __job` (hidden): one job of `sond serve`, run in a worker process of its own so
//! that a job that aborts, runs out of memory or CPU time, or never ends takes only
//! itself down. It limits itself first (memory, CPU), dies with the server, then runs
//! the job in its directory exactly as `sond tune` would ([`app::runner::run_job`]:
//! the same log, checkpoints and record, resumed from the checkpoint if there is one),
//! printing a [`Line`] per iteration on stdout. SIGINT stops it at the end of the
//! iteration with the best so far written, marked interrupted. Exit codes:
//! crates/app/src/exit.rs.

use std::fmt;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use tune::{Flow, LogRecord, TuneSpec};

use crate::cli::JobArgs;
use app::config::invalid;
use app::exit;
use app::runner::{read_checkpoint, run_job};
use serve::{job_files, limit_worker, Line};

/// Run the job; every failure is reported on stderr and by the exit code.
pub fn run(args: &JobArgs) -> Result<ExitCode> {
    abort_on_panic();
    // First of all, so that a stop asked for at once is a stop, not a death by SIGINT.
    let stop = Arc::new(AtomicBool::new(false));
    let handler = {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
    };
    let code = match handler
        .map_err(anyhow::Error::from)
        .and_then(|()| limit_worker(args.memory_mib, args.cpu_s, args.parent))
    {
        Err(e) => fail(exit::RUN_FAILED, &e),
        Ok(()) => match prepare(args) {
            Err(e) => fail(exit::BAD_INPUT, &e),
            Ok((job, resume)) => execute(args, &job, resume, &stop),
        },
    };
    Ok(ExitCode::from(code))
}

/// A panic in a worker writes its message into a buffer on the stack, holding no lock, and
/// aborts (SIGABRT, which the server names). std's own hook holds a lock while it prints,
/// and its out-of-memory handler takes that lock again: under the worker's memory limit, a
/// panic whose printing ran out of memory (a thread that could not get its stack, say)
/// hung the worker forever. (A payload whose Display allocates may still allocate here; if
/// that fails, the out-of-memory handler aborts, with no lock held.)
fn abort_on_panic() {
    std::panic::set_hook(Box::new(|info| {
        use std::fmt::Write as _;
        let mut line = Line1k::default();
        let _ = writeln!(line, "worker {info}");
        let _ = std::io::stderr().write_all(line.text());
        std::process::abort();
    }));
}

/// A 1 KiB line on the stack: what is written past its end is dropped.
struct Line1k {
    bytes: [u8; 1024],
    len: usize,
}

impl Default for Line1k {
    fn default() -> Self {
        Line1k {
            bytes: [0; 1024],
            len: 0,
        }
    }
}

impl Line1k {
    fn text(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl fmt::Write for Line1k {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.bytes.len() - self.len;
        let n = s.len().min(room);
        self.bytes[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

fn fail(code: u8, e: &anyhow::Error) -> u8 {
    eprintln!("Error: {e:#}");
    code
}

/// The job's validated config and its checkpoint, if it has one.
fn prepare(args: &JobArgs) -> Result<(tune::Job, Option<tune::Checkpoint>)> {
    let path = args.dir.join("config.json");
    let name = path.display().to_string();
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {name}"))?;
    let spec: TuneSpec = serde_json::from_str(&text).with_context(|| name.clone())?;
    // under the server's limits, which may have changed since the job was queued
    let limits = sim::limits::Limits::server(args.max_steps, args.max_work, args.max_memory);
    if let Some(n) = spec.stop.max_evaluations {
        if n > args.max_evaluations {
            anyhow::bail!(
                "{name}: stop.max_evaluations: {n}: above this server's limit of {} evaluations per job",
                args.max_evaluations
            );
        }
    }
    let job = spec
        .validate_within(&limits)
        .map_err(|p| invalid(&name, &p))?;
    let files = job_files(&args.dir);
    let resume = if files.checkpoint.exists() {
        Some(read_checkpoint(&files.checkpoint)?)
    } else {
        None
    };
    Ok((job, resume))
}

fn execute(
    args: &JobArgs,
    job: &tune::Job,
    resume: Option<tune::Checkpoint>,
    stop: &AtomicBool,
) -> u8 {
    let (iteration, evaluations) = resume
        .as_ref()
        .map_or((0, 0), |ck| (ck.iteration, ck.evaluations));
    let mut out = std::io::stdout();
    // A server that has gone cannot read on: the worker dies with it anyway.
    let mut say = |line: &Line| {
        let text = serde_json::to_string(line).expect("lines serialise");
        let _ = writeln!(out, "{text}").and_then(|_| out.flush());
    };
    say(&Line::Start {
        iteration,
        evaluations,
    });
    let mut watch = |rec: &LogRecord| {
        say(&Line::Tick {
            iteration: rec.iteration,
            evaluations: rec.evaluations,
            best_cost: rec.best_cost,
            elapsed_s: rec.elapsed_s,
        });
        if stop.load(Ordering::SeqCst) {
            Flow::Interrupt
        } else {
            Flow::Continue
        }
    };
    match run_job(
        job,
        &job_files(&args.dir),
        usize::from(args.threads),
        resume,
        &mut watch,
    ) {
        Ok(record) if record.interrupted => exit::INTERRUPTED,
        Ok(_) => exit::DONE,
        Err(e) => fail(exit::RUN_FAILED, &e),
    }
}
