//! One module per subcommand; this file only dispatches.

mod compare;
mod control_figures;
mod figures;
mod simulate;

use std::process::ExitCode;

use anyhow::Result;

use crate::cli::{Cli, Command};

/// Run the chosen subcommand.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Compare(args) => compare::run(&args),
        Command::Simulate(args) => simulate::run(&args),
    }
}
