//! `sond`: simulate, compare, tune, export and serve tracking differentiators and ADRC.
#![forbid(unsafe_code)]

mod cli;
mod commands;
mod plot;

use std::process::ExitCode;

use app::exit;
use clap::Parser;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print to stdout and are done; anything else is usage.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                exit::USAGE
            } else {
                exit::DONE
            });
        }
    };
    match commands::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("Error: {e:#}");
            ExitCode::from(exit::code(&e))
        }
    }
}
