//! The job table, the queue and the workers. A worker thread takes a queued job and runs
//! it in a worker process ([`super::worker`]: `sond __job`, which runs it through
//! [`app::runner::run_job`] exactly as `sond tune` does), following its progress;
//! whatever ends the process (an error, an abort, a signal, a limit) makes the job
//! `failed` with its cause, never the server. Each start is counted in `state.json`
//! before it happens: a job not ended after [`MAX_STARTS`] starts is quarantined.

use std::collections::{BTreeMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Result};
use tune::{TuneSpec, TunedRecord};

use super::status::{Progress, State, Status, MAX_STARTS};
use super::store::Store;
use super::worker::{self, Ending, Line, Stop, WorkerLimits};
use app::exit;
use app::runner::budget;

/// How long past its `stop.wall_time_s` a job may go before the server asks its worker
/// to stop (the run itself stops at the first iteration's end past it).
const WALL_TIME_MARGIN_S: f64 = 1.0;

/// How long a job's final state is retried when it cannot be saved (a full or failing
/// disk), so that a restart does not run a failed job on as if it had never ended.
const SAVE_RETRY: Duration = Duration::from_secs(300);

/// Why a submission or a cancellation was refused.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    /// The queue holds `limit` jobs already.
    QueueFull(usize),
    /// No job has this id.
    Unknown,
    /// The job has already ended in this state.
    Ended(State),
    /// The job could not be saved.
    Storage(String),
}

struct Entry {
    status: Status,
    spec: TuneSpec,
    cancel: Arc<AtomicBool>,
}

#[derive(Default)]
struct Table {
    entries: BTreeMap<String, Entry>,
    queue: VecDeque<String>,
    next: u64,
}

/// The jobs, shared by the HTTP handlers and the workers.
pub struct Jobs {
    table: Mutex<Table>,
    wake: Condvar,
    store: Store,
    queue_limit: usize,
    threads: usize,
    /// The binary the workers run (this one).
    exe: PathBuf,
    limits: WorkerLimits,
}

/// How a job's run ended.
enum End {
    /// With a record (`by_deadline`: stopped by the server at `stop.wall_time_s`).
    Record {
        record: Box<TunedRecord>,
        by_deadline: bool,
    },
    /// Cancelled without a record.
    Cancelled(String),
    /// Failed, for this cause.
    Failed(String),
}

fn now_unix_s() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Run `f`, turning a panic into an error: a job's panic fails the job only.
pub fn guarded<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|p| Err(anyhow!("the job panicked: {}", panic_message(&*p))))
}

impl Jobs {
    /// Load the jobs kept in `store`: ended ones are served as they are; queued and
    /// running ones (the server stopped under them) go back on the queue, running ones
    /// first, and resume from their last checkpoint when a worker takes them, unless
    /// they have been started [`MAX_STARTS`] times already: those are quarantined.
    /// Workers run `exe` under `limits`, with `threads` threads each.
    pub fn open(
        store: Store,
        queue_limit: usize,
        threads: usize,
        exe: PathBuf,
        limits: WorkerLimits,
    ) -> Result<Self> {
        let mut table = Table::default();
        let mut requeue: Vec<(bool, String)> = Vec::new();
        for stored in store.load()? {
            let mut status = stored.status;
            let id = status.id.clone();
            if let Some(n) = id.strip_prefix("job-").and_then(|n| n.parse::<u64>().ok()) {
                table.next = table.next.max(n);
            }
            if !status.state.is_final() {
                // A record that is complete (not interrupted) means the run ended and
                // only the state was not saved yet.
                let finished = store
                    .result(&id)
                    .and_then(|t| serde_json::from_str::<tune::TunedRecord>(&t).ok())
                    .filter(|r| !r.interrupted || status.cancel_requested);
                if let Some(r) = finished {
                    status.state = if r.interrupted {
                        State::Cancelled
                    } else {
                        State::Done
                    };
                    status.progress = final_progress(&status.progress, &r);
                } else if status.starts >= MAX_STARTS {
                    status.state = State::Failed;
                    status.message = Some(quarantined(status.starts));
                } else {
                    requeue.push((status.state != State::Running, id.clone()));
                    status.state = State::Queued;
                }
                store.save(&status)?;
            }
            let cancel = Arc::new(AtomicBool::new(status.cancel_requested));
            table.entries.insert(
                id,
                Entry {
                    status,
                    spec: stored.spec,
                    cancel,
                },
            );
        }
        requeue.sort();
        table.queue = requeue.into_iter().map(|(_, id)| id).collect();
        Ok(Self {
            table: Mutex::new(table),
            wake: Condvar::new(),
            store,
            queue_limit,
            threads,
            exe,
            limits,
        })
    }

    fn lock(&self) -> MutexGuard<'_, Table> {
        // A handler never panics while holding the lock; if one did, the table is
        // still consistent (every change is a single assignment), so go on.
        self.table.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Queue a validated config; its status (queued) is saved before this returns.
    pub fn submit(&self, spec: TuneSpec) -> Result<Status, Refusal> {
        let mut t = self.lock();
        if t.queue.len() >= self.queue_limit {
            return Err(Refusal::QueueFull(self.queue_limit));
        }
        t.next += 1;
        let status = Status {
            id: format!("job-{:06}", t.next),
            name: spec.name.clone(),
            state: State::Queued,
            message: None,
            submitted_unix_s: now_unix_s(),
            cancel_requested: false,
            starts: 0,
            progress: Progress {
                iterations_budget: budget(&spec.solver),
                max_evaluations: spec.stop.max_evaluations,
                ..Progress::default()
            },
        };
        self.store
            .create(&spec, &status)
            .map_err(|e| Refusal::Storage(format!("{e:#}")))?;
        let id = status.id.clone();
        t.entries.insert(
            id.clone(),
            Entry {
                status: status.clone(),
                spec,
                cancel: Arc::new(AtomicBool::new(false)),
            },
        );
        t.queue.push_back(id);
        self.wake.notify_one();
        Ok(status)
    }

    /// A job's status.
    pub fn status(&self, id: &str) -> Option<Status> {
        self.lock().entries.get(id).map(|e| e.status.clone())
    }

    /// Every job's status, in id order.
    pub fn list(&self) -> Vec<Status> {
        self.lock()
            .entries
            .values()
            .map(|e| e.status.clone())
            .collect()
    }

    /// (queued, running) counts.
    pub fn counts(&self) -> (usize, usize) {
        let t = self.lock();
        let running = t
            .entries
            .values()
            .filter(|e| e.status.state == State::Running)
            .count();
        (t.queue.len(), running)
    }

    /// The store the jobs are kept in.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Cancel a job: a queued one ends at once (without a result), a running one stops
    /// after its current iteration and keeps the best so far as its result.
    pub fn cancel(&self, id: &str) -> Result<Status, Refusal> {
        let mut t = self.lock();
        let t = &mut *t;
        let entry = t.entries.get_mut(id).ok_or(Refusal::Unknown)?;
        if entry.status.state.is_final() {
            return Err(Refusal::Ended(entry.status.state));
        }
        entry.status.cancel_requested = true;
        entry.cancel.store(true, Ordering::SeqCst);
        if entry.status.state == State::Queued {
            t.queue.retain(|q| q != id);
            entry.status.state = State::Cancelled;
            entry.status.message = Some("cancelled before it started: no result".into());
        }
        self.store
            .save(&entry.status)
            .map_err(|e| Refusal::Storage(format!("{e:#}")))?;
        Ok(entry.status.clone())
    }

    /// Start `n` worker threads; each takes queued jobs one at a time, for ever.
    pub fn start_workers(self: &Arc<Self>, n: usize) {
        for i in 0..n {
            let jobs = self.clone();
            std::thread::Builder::new()
                .name(format!("sond-worker-{i}"))
                .spawn(move || loop {
                    jobs.work_one();
                })
                .expect("cannot start a worker thread");
        }
    }

    /// Take the next job (waiting for one), count its start, run it, save how it ended.
    fn work_one(&self) {
        let (id, spec, cancel, elapsed_s) = {
            let mut t = self.lock();
            let id = loop {
                if let Some(id) = t.queue.pop_front() {
                    break id;
                }
                t = self.wake.wait(t).unwrap_or_else(|e| e.into_inner());
            };
            let entry = t.entries.get_mut(&id).expect("queued ids are in the table");
            entry.status.state = State::Running;
            entry.status.starts = entry.status.starts.saturating_add(1);
            if let Err(e) = self.store.save(&entry.status) {
                // Not counted, so not started: the job ends here.
                entry.status.state = State::Failed;
                entry.status.message =
                    Some(format!("not started: its start could not be saved: {e:#}"));
                eprintln!("sond serve: {id}: {e:#}");
                return;
            }
            let elapsed_s = entry.status.progress.elapsed_s;
            (id, entry.spec.clone(), entry.cancel.clone(), elapsed_s)
        };
        let end = guarded(|| Ok(self.execute(&id, &spec, &cancel, elapsed_s)))
            .unwrap_or_else(|e| End::Failed(format!("{e:#}")));
        let status = {
            let mut t = self.lock();
            let entry = t
                .entries
                .get_mut(&id)
                .expect("running ids are in the table");
            let status = &mut entry.status;
            match end {
                End::Record {
                    record,
                    by_deadline,
                } => {
                    status.progress = final_progress(&status.progress, &record);
                    (status.state, status.message) = if !record.interrupted {
                        (State::Done, None)
                    } else if status.cancel_requested {
                        (
                            State::Cancelled,
                            Some("cancelled: the result is the best so far".into()),
                        )
                    } else if by_deadline {
                        (
                            State::Done,
                            Some("stopped by the server at stop.wall_time_s: the result is the best so far (marked interrupted)".into()),
                        )
                    } else {
                        (
                            State::Cancelled,
                            Some("interrupted from outside the server: the result is the best so far".into()),
                        )
                    };
                }
                End::Cancelled(m) => {
                    status.state = State::Cancelled;
                    status.message = Some(m);
                }
                End::Failed(m) => {
                    status.state = State::Failed;
                    status.message = Some(if status.starts >= MAX_STARTS {
                        format!("{m}; {}", quarantined(status.starts))
                    } else {
                        m
                    });
                }
            }
            status.progress.eta_s = None;
            status.clone()
        };
        self.save_final(&status);
    }

    /// Save a job's final state, retrying for a while if the disk refuses it; while its
    /// directory lasts (a removed job is gone for a restart too).
    fn save_final(&self, status: &Status) {
        let t0 = Instant::now();
        let mut said = false;
        while let Err(e) = self.store.save(status) {
            if !said {
                eprintln!("sond serve: {}: {e:#} (retrying)", status.id);
                said = true;
            }
            let gone = !self.store.dir(&status.id).join("config.json").exists();
            if gone || t0.elapsed() >= SAVE_RETRY {
                eprintln!("sond serve: {}: its final state is not saved", status.id);
                return;
            }
            std::thread::sleep(Duration::from_secs(1));
        }
    }

    /// Run job `id` in a worker process to its end (from its checkpoint if it has one),
    /// following its progress, stopping it on cancellation or at its wall time.
    fn execute(&self, id: &str, spec: &TuneSpec, cancel: &AtomicBool, elapsed_s: f64) -> End {
        let started = Instant::now();
        // The run's own clock counts over restarts; so does this deadline.
        let deadline = spec.stop.wall_time_s.and_then(|w| {
            let left = (w - elapsed_s).max(0.0) + WALL_TIME_MARGIN_S;
            started.checked_add(Duration::try_from_secs_f64(left).ok()?)
        });
        let mut base = (0, 0);
        let mut on_line = |line: Line| match line {
            Line::Start {
                iteration,
                evaluations,
            } => base = (iteration, evaluations),
            Line::Tick {
                iteration,
                evaluations,
                best_cost,
                elapsed_s,
            } => {
                let secs = started.elapsed().as_secs_f64();
                let mut t = self.lock();
                if let Some(e) = t.entries.get_mut(id) {
                    let p = &mut e.status.progress;
                    p.iteration = iteration;
                    p.evaluations = evaluations;
                    p.best_cost = Some(best_cost);
                    p.elapsed_s = elapsed_s;
                    let (it, ev) = (
                        iteration.saturating_sub(base.0),
                        evaluations.saturating_sub(base.1),
                    );
                    p.eta_s = eta(p, secs, it, ev);
                }
            }
        };
        let stop = || {
            if cancel.load(Ordering::SeqCst) {
                Some(Stop::Cancel)
            } else if deadline.is_some_and(|d| Instant::now() >= d) {
                Some(Stop::WallTime)
            } else {
                None
            }
        };
        let dir = self.store.dir(id);
        let finished = worker::run(
            &self.exe,
            &dir,
            self.threads,
            &self.limits,
            &mut on_line,
            &stop,
        );
        let grace = self.limits.stop_grace_s;
        match finished.ending {
            Ending::Exited(c) if c == i32::from(exit::DONE) || c == i32::from(exit::INTERRUPTED) => match self.store.result(id).map(|t| serde_json::from_str(&t)) {
                Some(Ok(record)) => End::Record {
                    record: Box::new(record),
                    by_deadline: stop() == Some(Stop::WallTime),
                },
                Some(Err(e)) => End::Failed(format!("the worker ended, but its result is not a tuned record: {e}")),
                None => End::Failed("the worker ended, but wrote no result".into()),
            },
            Ending::Killed(Stop::Cancel) => End::Cancelled(format!(
                "cancelled: the worker did not stop within {grace} s of the request and was killed; no result"
            )),
            Ending::Killed(Stop::WallTime) => End::Failed(format!(
                "stop.wall_time_s ({} s) passed and the worker did not stop within {grace} s: killed; no result",
                spec.stop.wall_time_s.unwrap_or_default()
            )),
            // Asked to stop, it died before it could write a result (e.g. SIGINT came
            // before its handler was set): what was asked for happened.
            Ending::Signalled(_) if stop() == Some(Stop::Cancel) => {
                End::Cancelled(format!("cancelled: {}; no result", finished.cause()))
            }
            _ => End::Failed(finished.cause()),
        }
    }
}

/// The message of a quarantined job.
fn quarantined(starts: u32) -> String {
    format!(
        "quarantined: started {starts} times without ending (its worker or the server died each time); it is not run again"
    )
}

/// Time left at the rates seen over `secs` (iterations and evaluations since the start
/// or the resume), to whichever budget ends first.
fn eta(p: &Progress, secs: f64, iterations: u64, evaluations: u64) -> Option<f64> {
    if iterations == 0 || secs <= 0.0 {
        return None;
    }
    let by_iterations =
        p.iterations_budget.saturating_sub(p.iteration) as f64 * secs / iterations as f64;
    let by_evaluations = match (p.max_evaluations, evaluations) {
        (Some(m), e) if e > 0 => m.saturating_sub(p.evaluations) as f64 * secs / e as f64,
        _ => f64::INFINITY,
    };
    Some(by_iterations.min(by_evaluations))
}

fn final_progress(p: &Progress, r: &tune::TunedRecord) -> Progress {
    Progress {
        iteration: r.iterations,
        evaluations: r.evaluations,
        best_cost: r.tuned.cost,
        elapsed_s: r.wall_time_s,
        eta_s: None,
        ..p.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_job_is_an_error_not_a_crash() {
        let out: Result<()> = guarded(|| panic!("boom {}", 7));
        let e = out.unwrap_err().to_string();
        assert_eq!(e, "the job panicked: boom 7");
        let ok = guarded(|| Ok(3)).unwrap();
        assert_eq!(ok, 3);
    }

    #[test]
    fn eta_takes_the_nearer_budget() {
        let p = Progress {
            iteration: 10,
            iterations_budget: 110,
            evaluations: 100,
            max_evaluations: Some(150),
            ..Progress::default()
        };
        // 10 iterations and 100 evaluations in 2 s: 100 iterations left = 20 s,
        // 50 evaluations left = 1 s.
        assert_eq!(eta(&p, 2.0, 10, 100), Some(1.0));
        assert_eq!(eta(&p, 2.0, 0, 0), None);
        let p = Progress {
            max_evaluations: None,
            ..p
        };
        assert_eq!(eta(&p, 2.0, 10, 100), Some(20.0));
    }
}
