//! The integration tests of the `sond` binary, one test binary (a module per area), so that
//! the suite links once: see ARCHITECTURE.md.

mod architecture;
mod cli_compare;
mod cli_freq;
mod cli_tune;
mod common;
mod convergence_report;
mod corpus;
mod docs;
mod docs_configs;
mod eval_f32;
mod export;
mod export_controller;
mod noise;
mod paper_tables;
mod plots;
mod readme;
mod readme_tables;
mod schema;
mod serve;
mod simulate;
mod strict_input;
mod sweep;
mod sweep_front;
mod validate;
