//! What the `sond` commands and `sond serve` share: loading the files sond reads (configs
//! with `--set` overrides and errors that name the file, field and rule; strict JSON; the
//! measured records a config names; the schemas they are checked against), writing files
//! atomically and durably, running a tuning job to its files ([`runner::run_job`]), and the
//! exit-code table both the binary and the service read. No command line: the binary
//! (`src/`) parses it and calls in here.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod config;
pub mod exit;
pub mod fsutil;
pub mod kind;
pub mod records;
pub mod runner;
pub mod schema;
pub mod schema_check;
pub mod strict_json;
pub mod sweep;
