//! The process's exit codes, one meaning each (documented in the README). `sond serve`
//! reads a worker process's exit code by the same table to state a failed job's cause.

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
