//! One module per subcommand; this file only dispatches.

mod compare;
mod control_figures;
mod design;
mod eval;
mod export;
mod f32_parity;
mod figures;
mod freq;
mod front;
mod job_worker;
mod markdown;
mod noise;
mod plot_log;
mod schema;
mod sensitivity;
mod serve;
mod simulate;
mod sweep;
mod table;
mod text_table;
mod tune;
mod validate;

use std::process::ExitCode;

use anyhow::Result;

use crate::cli::{Cli, Command};

/// Run the chosen subcommand.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Compare(args) => compare::run(&args),
        Command::Tune(args) => tune::run(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Design(args) => design::run(&args),
        Command::Front(args) => front::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Sensitivity(args) => sensitivity::run(&args),
        Command::PlotLog(args) => plot_log::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Validate(args) => validate::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Schema(args) => schema::run(&args),
        Command::Serve(args) => serve::run(&args),
        Command::Freq(args) => freq::run(&args),
        Command::Noise(args) => noise::run(&args),
        Command::Job(args) => job_worker::run(&args),
    }
}
