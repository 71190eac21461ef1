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
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the tables as Markdown (paper mode and converged, beside the paper's
    /// figures), as pasted into README.md.
    #[arg(long)]
    pub markdown: bool,
    /// Also draw each method's input, estimate and error at the base step, and an
    /// overlay of all estimates, as SVG and PNG files in this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}
