//! What the server says about a job, and what it keeps of it in `state.json`.

use serde::{Deserialize, Serialize};

/// Starts after which a job that has not ended is quarantined.
pub const MAX_STARTS: u32 = 2;

/// Where a job is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Waiting for a worker.
    Queued,
    /// On a worker.
    Running,
    /// Finished; the result is the tuned record.
    Done,
    /// Could not be run (the message says why); no result.
    Failed,
    /// Stopped by `DELETE`; the result, if it had started, is the best so far.
    Cancelled,
}

impl State {
    /// Whether the job will not change any more.
    pub fn is_final(self) -> bool {
        matches!(self, State::Done | State::Failed | State::Cancelled)
    }
}

/// How far a job has got.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Iterations done, over all stages.
    pub iteration: u64,
    /// The solver's iteration budget over all stages (a stall ends sooner).
    pub iterations_budget: u64,
    /// Cost evaluations done.
    pub evaluations: u64,
    /// The job's evaluation budget (`stop.max_evaluations`).
    pub max_evaluations: Option<u64>,
    /// Best cost so far.
    pub best_cost: Option<f64>,
    /// Wall time spent on the run so far, in s (over restarts).
    pub elapsed_s: f64,
    /// Estimated time to the end of the budget, in s, from the rate since the job last
    /// started or resumed (an upper bound: stalls and targets end runs sooner).
    pub eta_s: Option<f64>,
}

/// A job as the server reports it (`GET /v1/jobs/{id}`) and keeps it (`state.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// The job's id.
    pub id: String,
    /// The config's `name`.
    pub name: String,
    /// Where it is.
    pub state: State,
    /// Why it failed, or what happened to it.
    pub message: Option<String>,
    /// When it was submitted, in s since the Unix epoch.
    pub submitted_unix_s: u64,
    /// `DELETE` was asked for (kept so that a restart does not run a cancelled job on).
    pub cancel_requested: bool,
    /// Worker starts so far, saved before each start, so that a job that took its worker
    /// or the whole server down is counted even then; a job not ended after
    /// [`MAX_STARTS`] starts is quarantined (`failed`, never run again).
    #[serde(default)]
    pub starts: u32,
    /// How far it has got.
    pub progress: Progress,
}
