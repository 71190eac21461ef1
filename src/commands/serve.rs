//! `sond serve`: the command line as the service's options (the `serve` crate, which
//! runs the server); the token from SOND_TOKEN if `--token` is not given.

use std::process::ExitCode;

use anyhow::Result;

use crate::cli::ServeArgs;

/// Run `sond serve` until the process is stopped.
pub fn run(args: &ServeArgs) -> Result<ExitCode> {
    serve::run(&serve::Options {
        addr: args.addr,
        data: args.data.clone(),
        workers: args.workers,
        threads: args.threads,
        token: args
            .token
            .clone()
            .or_else(|| std::env::var("SOND_TOKEN").ok()),
        queue: args.queue,
        max_body: args.max_body,
        max_evaluations: args.max_evaluations,
        max_steps: args.max_steps,
        max_work: args.max_work,
        max_memory: args.max_memory,
        worker_memory_mib: args.worker_memory_mib,
        worker_cpu_s: args.worker_cpu_s,
        stop_grace_s: args.stop_grace_s,
        max_connections: args.max_connections,
        header_timeout_s: args.header_timeout_s,
        body_timeout_s: args.body_timeout_s,
        idle_timeout_s: args.idle_timeout_s,
    })
}
