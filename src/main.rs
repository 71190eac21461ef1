//! `sond`: simulate, compare, tune, export and serve tracking differentiators and ADRC.

mod cli;
mod commands;
mod config;
mod exit;
mod export;
mod fsutil;
mod plot;
mod runner;
mod schema;
mod schema_check;
mod serve;
mod strict_json;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("Error: {e:#}");
            std::process::ExitCode::from(exit::BAD_INPUT)
        }
    }
}
