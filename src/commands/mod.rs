//! One module per subcommand; this file only dispatches.

mod compare;
mod figures;
mod markdown;
mod table;

use std::process::ExitCode;

use anyhow::Result;

use crate::cli::{Cli, Command};

/// Run the chosen subcommand.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Compare(args) => compare::run(&args),
    }
}
