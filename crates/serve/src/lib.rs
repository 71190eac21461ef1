//! `sond serve`: tuning jobs over HTTP (JSON), kept under `--data` so that nothing is
//! lost across restarts. The HTTP side is axum on a small tokio runtime (the handlers'
//! file I/O runs on its blocking threads); every job runs in a worker process of its own
//! (`sond __job`, under memory and CPU limits), followed by a worker thread.
//!
//! The worker is the running executable itself (`std::env::current_exe`), so the binary
//! that calls [`run`] must answer `__job --dir <job> --threads … --parent <pid>` (the
//! arguments worker.rs passes; `sond`'s `JobArgs` takes them) by limiting itself
//! ([`limit_worker`]) and running the job in [`job_files`] as `sond tune` would, printing a
//! [`Line`] per iteration on stdout.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod auth;
mod conn;
mod jobs;
mod os;
mod reply;
mod routes;
mod server;
mod status;
mod store;
mod worker;

pub use server::{limit_worker, run, Options};
pub use store::job_files;
pub use worker::Line;
