//! The job table, the queue and the workers. A job runs on a worker thread of its own
//! (with its own rayon pool, through [`crate::runner::run_job`], exactly as `sond tune`
//! runs it); a panic or an error in it makes the job `failed`, never the server.

use std::collections::{BTreeMap, VecDeque};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Result};
use tune::{Flow, LogRecord, TuneSpec};

use super::status::{Progress, State, Status};
use super::store::Store;
use crate::config::invalid;
use crate::runner::{budget, read_checkpoint, run_job};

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
    /// first, and resume from their last checkpoint when a worker takes them.
    pub fn open(store: Store, queue_limit: usize, threads: usize) -> Result<Self> {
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

    /// Take the next job (waiting for one), run it, save how it ended.
    fn work_one(&self) {
        let (id, spec, cancel) = {
            let mut t = self.lock();
            let id = loop {
                if let Some(id) = t.queue.pop_front() {
                    break id;
                }
                t = self.wake.wait(t).unwrap_or_else(|e| e.into_inner());
            };
            let entry = t.entries.get_mut(&id).expect("queued ids are in the table");
            entry.status.state = State::Running;
            if let Err(e) = self.store.save(&entry.status) {
                eprintln!("sond serve: {id}: {e:#}");
            }
            (id, entry.spec.clone(), entry.cancel.clone())
        };
        let outcome = guarded(|| self.execute(&id, &spec, &cancel));
        let mut t = self.lock();
        let entry = t
            .entries
            .get_mut(&id)
            .expect("running ids are in the table");
        let status = &mut entry.status;
        match outcome {
            Ok(record) => {
                status.progress = final_progress(&status.progress, &record);
                if record.interrupted {
                    status.state = State::Cancelled;
                    status.message = Some("cancelled: the result is the best so far".into());
                } else {
                    status.state = State::Done;
                    status.message = None;
                }
            }
            Err(e) => {
                status.state = State::Failed;
                status.message = Some(format!("{e:#}"));
            }
        }
        status.progress.eta_s = None;
        if let Err(e) = self.store.save(status) {
            eprintln!("sond serve: {id}: {e:#}");
        }
    }

    /// Run job `id` to its record, from its checkpoint if it has one.
    fn execute(&self, id: &str, spec: &TuneSpec, cancel: &AtomicBool) -> Result<tune::TunedRecord> {
        let job = spec.validate().map_err(|p| invalid(id, &p))?;
        let files = self.store.files(id);
        let resume = if files.checkpoint.exists() {
            Some(read_checkpoint(&files.checkpoint)?)
        } else {
            None
        };
        let started = Instant::now();
        let (it0, ev0) = resume
            .as_ref()
            .map_or((0, 0), |ck| (ck.iteration, ck.evaluations));
        let mut watch = |rec: &LogRecord| {
            let secs = started.elapsed().as_secs_f64();
            let mut t = self.lock();
            if let Some(e) = t.entries.get_mut(id) {
                let p = &mut e.status.progress;
                p.iteration = rec.iteration;
                p.evaluations = rec.evaluations;
                p.best_cost = Some(rec.best_cost);
                p.elapsed_s = rec.elapsed_s;
                p.eta_s = eta(p, secs, rec.iteration - it0, rec.evaluations - ev0);
            }
            if cancel.load(Ordering::SeqCst) {
                Flow::Interrupt
            } else {
                Flow::Continue
            }
        };
        run_job(&job, &files, self.threads, resume, &mut watch)
    }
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
