//! The process's exit codes, one meaning each (documented in docs/guide.md, "Exit codes"). `sond serve`
//! reads a worker process's exit code by the same table to state a failed job's cause.

use std::fmt;

/// The command did what it was asked.
pub const DONE: u8 = 0;
/// Bad input: a config, record or file that is refused (the message names the file,
/// the field and the rule), or a result that does not meet its check.
pub const BAD_INPUT: u8 = 1;
/// Usage: unknown flags or arguments (clap's own code).
pub const USAGE: u8 = 2;
/// The run itself failed: e.g. every candidate of a tuning run diverged (no
/// "converged" verdict is given then), or a result could not be written.
pub const RUN_FAILED: u8 = 3;
/// Interrupted (Ctrl-C, SIGINT): the best so far is kept, marked interrupted.
pub const INTERRUPTED: u8 = 130;

/// Marks an error as the run's failure ([`RUN_FAILED`]) rather than bad input: the input
/// was accepted, but the run, or the writing of its result, failed. Attach it with
/// `.context(RunFailed)`; it reads "the run failed" in front of the cause.
#[derive(Debug, Clone, Copy)]
pub struct RunFailed;

impl fmt::Display for RunFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("the run failed")
    }
}

/// The exit code of a command that ended in `e`: [`RUN_FAILED`] if it is marked so
/// anywhere in its chain of causes, else [`BAD_INPUT`].
pub fn code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<RunFailed>().is_some() {
        RUN_FAILED
    } else {
        BAD_INPUT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::{anyhow, Context};

    #[test]
    fn a_run_failure_is_found_under_later_context() {
        let e = Err::<(), _>(anyhow!("disk full"))
            .context(RunFailed)
            .context("tuning x")
            .unwrap_err();
        assert_eq!(code(&e), RUN_FAILED);
        assert_eq!(format!("{e:#}"), "tuning x: the run failed: disk full");
        assert_eq!(code(&anyhow!("free[0].lower: must be > 0")), BAD_INPUT);
    }
}
