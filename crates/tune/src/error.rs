//! Errors of the tuning crate.

use thiserror::Error;

/// A tuning run that could not be done.
#[derive(Debug, Error)]
pub enum TuneError {
    /// The config or the job breaks a rule.
    #[error("{path}: {message}")]
    Invalid {
        /// Field path.
        path: String,
        /// The rule broken.
        message: String,
    },
    /// argmin reported an error.
    #[error("solver: {0}")]
    Solver(String),
    /// A checkpoint does not belong to this job.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The monitor (log, checkpoint writer) failed.
    #[error("{0}")]
    Monitor(String),
}
