//! The command line, as clap derive types.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::config::Override;

/// Simulate and compare nonlinear tracking differentiators (the SOND and its rivals).
#[derive(Debug, Parser)]
#[command(name = "sond", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run every method of each scenario config, with the step-halving convergence
    /// check, and print a Table-II-style table beside the paper's figures.
    Compare(CompareArgs),
    /// Run each controller config (ADRC on the PMDC motor) with the step-halving check,
    /// write its time series (CSV) and metrics (JSON), print the figures side by side.
    Simulate(SimulateArgs),
}

/// Options shared by every command that reads configs.
#[derive(Debug, Args)]
pub struct ConfigArgs {
    /// Override a config field before validation, e.g. `--set step=0.001` or
    /// `--set methods.0.method.rho=20`; the value is JSON (a bare word is a string).
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = Override::parse)]
    pub overrides: Vec<Override>,
}

/// `sond compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario configs (JSON), e.g. configs/paper/case1.json.
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also draw each method's input, estimate and error at the base step, and an
    /// overlay of all estimates, as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// `sond simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Controller configs (JSON), e.g. configs/iadrc/paper_pmdc.json.
    #[arg(required = true, value_name = "CONFIG")]
    pub configs: Vec<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Directory for `<name>.csv` (time series) and `<name>.metrics.json`.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Print the table as Markdown (as in the README).
    #[arg(long)]
    pub markdown: bool,
    /// Also draw the panels of the paper's Fig. 9 for each config (and an overlay of
    /// the outputs when several are given) as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}
