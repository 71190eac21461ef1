//! A job's worker process, seen from the server: `sond __job` (the same binary, a hidden
//! subcommand: src/commands/job_worker.rs) runs the job in its directory through
//! [`app::runner::run_job`] under the memory and CPU limits it is given, and reports
//! each iteration as a [`Line`] on its stdout. [`run`] starts one, follows it, asks it to
//! stop (SIGINT: it writes its best so far) when the job is cancelled or out of wall
//! time, kills it if it has not stopped after the grace, and tells how it ended.

use std::io::{BufRead, BufReader, Read};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{ChildStderr, Command, Stdio};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::os;
use app::exit;

/// The hidden subcommand a worker runs.
pub const SUBCOMMAND: &str = "__job";

/// How often the server looks at a running worker (its exit, a cancellation, the clock).
const POLL: Duration = Duration::from_millis(50);

/// The end of a worker's stderr that is kept for a failed job's message.
const STDERR_TAIL_BYTES: usize = 4096;

/// The limits every worker runs under (server flags; `GET /v1/health` reports them).
#[derive(Debug, Clone, Serialize)]
pub struct WorkerLimits {
    /// Data memory (RLIMIT_DATA) per worker, in MiB; 0: none.
    pub memory_mib: u64,
    /// CPU time per worker start (RLIMIT_CPU, over all its threads), in s; 0: none.
    pub cpu_s: u64,
    /// Time a worker has to stop after SIGINT before it is killed, in s.
    pub stop_grace_s: u64,
    /// The server's admission limits, under which the worker validates its job again (a
    /// job queued before a restart with lower limits is refused then, not run).
    #[serde(skip)]
    pub admission: sim::limits::Limits,
    /// The server's `--max-evaluations`, checked again by the worker likewise.
    #[serde(skip)]
    pub max_evaluations: u64,
}

/// One line of a worker's stdout (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Line {
    /// The run starts from this iteration and evaluation count (a checkpoint's, or 0).
    Start {
        /// The iteration it starts from.
        iteration: u64,
        /// The evaluations done before it.
        evaluations: u64,
    },
    /// An iteration ended (its line of the log is written).
    Tick {
        /// The iteration that ended.
        iteration: u64,
        /// The evaluations done so far.
        evaluations: u64,
        /// The best cost so far.
        best_cost: f64,
        /// Wall time of the run so far, in s (its log record's `elapsed_s`).
        elapsed_s: f64,
    },
}

/// Why the server asks a worker to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The job was cancelled (`DELETE`).
    Cancel,
    /// The job's `stop.wall_time_s` has passed.
    WallTime,
}

/// How a worker ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ending {
    /// It exited with this code.
    Exited(i32),
    /// A signal ended it (not the server's kill).
    Signalled(i32),
    /// The server killed it: asked to stop for this reason, it had not after the grace.
    Killed(Stop),
    /// It could not be started.
    NotStarted(String),
}

/// A worker's end and the last lines of its stderr.
#[derive(Debug)]
pub struct Finished {
    pub ending: Ending,
    pub stderr: String,
}

impl Finished {
    /// The cause of a failed job, by crates/app/src/exit.rs's table or the signal's name,
    /// with the worker's last words.
    pub fn cause(&self) -> String {
        let what = match &self.ending {
            Ending::Exited(code) => {
                let meaning = u8::try_from(*code).ok().and_then(|c| match c {
                    exit::BAD_INPUT => Some("bad input"),
                    exit::USAGE => Some("usage"),
                    exit::RUN_FAILED => Some("run failed"),
                    exit::INTERRUPTED => Some("interrupted"),
                    _ => None,
                });
                match meaning {
                    Some(m) => format!("the worker exited with code {code} ({m})"),
                    None => format!("the worker exited with code {code}"),
                }
            }
            Ending::Signalled(n) => {
                let name = os::signal_name(*n);
                match os::signal_meaning(*n) {
                    Some(m) => format!("the worker was killed by {name} ({m})"),
                    None => format!("the worker was killed by {name}"),
                }
            }
            Ending::Killed(_) => "the worker did not stop in time and was killed".into(),
            Ending::NotStarted(e) => format!("the worker could not be started: {e}"),
        };
        if self.stderr.is_empty() {
            what
        } else {
            format!("{what}: {}", self.stderr)
        }
    }
}

/// Run the job in `dir` in a worker process (`exe __job`) with `threads` threads under
/// `limits`; hand each line it reports to `on_line`; ask it to stop as soon as `stop`
/// gives a reason, and kill it `limits.stop_grace_s` later if it is still there.
pub fn run(
    exe: &Path,
    dir: &Path,
    threads: usize,
    limits: &WorkerLimits,
    on_line: &mut dyn FnMut(Line),
    stop: &dyn Fn() -> Option<Stop>,
) -> Finished {
    let mut cmd = Command::new(exe);
    cmd.arg(SUBCOMMAND)
        .arg("--dir")
        .arg(dir)
        .args(["--threads", &threads.to_string()])
        .args(["--memory-mib", &limits.memory_mib.to_string()])
        .args(["--cpu-s", &limits.cpu_s.to_string()])
        .args(["--max-steps", &limits.admission.max_steps.to_string()])
        .args(["--max-work", &limits.admission.max_job_work.to_string()])
        .args([
            "--max-memory",
            &limits.admission.max_memory_bytes.to_string(),
        ])
        .args(["--max-evaluations", &limits.max_evaluations.to_string()])
        .args(["--parent", &std::process::id().to_string()])
        // Its own process group: a Ctrl-C at the server's terminal is the server's
        // alone (its workers die with it, by their parent-death signal).
        .process_group(0)
        // No backtrace: capturing one allocates inside std's out-of-memory report, which
        // under the memory limit fails again and hangs the worker (job_worker.rs).
        .env("RUST_BACKTRACE", "0")
        .env("RUST_LIB_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => {
            return Finished {
                ending: Ending::NotStarted(format!("{}: {e}", exe.display())),
                stderr: String::new(),
            }
        }
    };
    let (stdout, stderr) = (child.stdout.take(), child.stderr.take());
    let grace = Duration::from_secs(limits.stop_grace_s);
    std::thread::scope(|s| {
        let tail = s.spawn(move || stderr.map(tail_of).unwrap_or_default());
        let (tx, rx) = mpsc::channel();
        s.spawn(move || {
            let Some(out) = stdout else { return };
            for line in BufReader::new(out).lines() {
                let Ok(line) = line else { break };
                if let Ok(l) = serde_json::from_str::<Line>(&line) {
                    if tx.send(l).is_err() {
                        break;
                    }
                }
            }
        });
        let mut asked: Option<(Stop, Instant)> = None;
        let mut killed = None;
        let status = loop {
            match rx.recv_timeout(POLL) {
                Ok(line) => on_line(line),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => std::thread::sleep(POLL),
            }
            match child.try_wait() {
                Ok(Some(status)) => break Ok(status),
                Ok(None) => {}
                Err(e) => break Err(e),
            }
            match asked {
                None => {
                    if let Some(why) = stop() {
                        os::interrupt(child.id());
                        asked = Some((why, Instant::now()));
                    }
                }
                Some((why, at)) if killed.is_none() && at.elapsed() >= grace => {
                    let _ = child.kill();
                    killed = Some(why);
                }
                Some(_) => {}
            }
        };
        // The lines written before the end (the reader stops at the pipe's end).
        for line in rx.iter() {
            on_line(line);
        }
        let stderr = tail.join().unwrap_or_default();
        let ending = match (status, killed) {
            (Ok(st), Some(why)) if st.signal().is_some() => Ending::Killed(why),
            (Ok(st), _) => match (st.code(), st.signal()) {
                (Some(code), _) => Ending::Exited(code),
                (None, Some(sig)) => Ending::Signalled(sig),
                (None, None) => Ending::NotStarted(format!("unknown end {st:?}")),
            },
            (Err(e), _) => {
                let _ = child.kill();
                let _ = child.wait();
                Ending::NotStarted(format!("cannot wait for the worker: {e}"))
            }
        };
        Finished { ending, stderr }
    })
}

/// The last meaningful lines of a worker's stderr (its error, a panic's message), one line.
fn tail_of(mut err: ChildStderr) -> String {
    let mut kept: Vec<u8> = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        match err.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                kept.extend_from_slice(&buf[..n]);
                if kept.len() > STDERR_TAIL_BYTES {
                    kept.drain(..kept.len() - STDERR_TAIL_BYTES);
                }
            }
        }
    }
    let text = String::from_utf8_lossy(&kept);
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty()
                && !["note: run with", "stack backtrace:", "skipping backtrace"]
                    .iter()
                    .any(|p| l.starts_with(p))
        })
        .collect();
    let from = lines.len().saturating_sub(3);
    lines[from..].join(" / ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cause(ending: Ending, stderr: &str) -> String {
        Finished {
            ending,
            stderr: stderr.into(),
        }
        .cause()
    }

    #[test]
    fn causes_follow_the_exit_code_table_and_name_the_signal() {
        assert_eq!(
            cause(Ending::Exited(3), "Error: cannot write x"),
            "the worker exited with code 3 (run failed): Error: cannot write x"
        );
        assert_eq!(
            cause(Ending::Exited(1), ""),
            "the worker exited with code 1 (bad input)"
        );
        assert_eq!(
            cause(Ending::Exited(77), ""),
            "the worker exited with code 77"
        );
        assert_eq!(
            cause(Ending::Signalled(24), ""),
            "the worker was killed by SIGXCPU (its CPU time limit (--worker-cpu-s) was reached)"
        );
    }

    #[test]
    fn a_line_is_one_json_object() {
        let l = Line::Tick {
            iteration: 3,
            evaluations: 90,
            best_cost: 0.5,
            elapsed_s: 0.25,
        };
        let text = serde_json::to_string(&l).unwrap();
        assert_eq!(
            text,
            r#"{"tick":{"iteration":3,"evaluations":90,"best_cost":0.5,"elapsed_s":0.25}}"#
        );
        assert_eq!(serde_json::from_str::<Line>(&text).unwrap(), l);
    }
}
