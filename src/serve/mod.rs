//! `sond serve`: tuning jobs over HTTP (JSON), kept under `--data` so that nothing is
//! lost across restarts. The HTTP side is tiny_http (synchronous, a handful of handler
//! threads); every job runs on a worker thread with its own rayon pool.

mod auth;
mod jobs;
mod reply;
mod routes;
mod status;
mod store;

use std::io::Write;
use std::net::SocketAddr;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{anyhow, Context, Result};
use serde::Serialize;

use self::auth::Auth;
use self::jobs::Jobs;
use self::reply::Reply;
use self::store::Store;
use crate::cli::ServeArgs;

/// Threads answering HTTP requests (each answer takes microseconds; jobs run elsewhere).
const HANDLER_THREADS: usize = 8;

/// The server's limits, as `GET /v1/health` reports them.
#[derive(Debug, Clone, Serialize)]
pub struct Limits {
    /// Jobs run at once.
    pub workers: usize,
    /// Rayon threads per job.
    pub threads_per_job: usize,
    /// Jobs waiting at most; past it `POST /v1/jobs` answers 503.
    pub queue: usize,
    /// Largest request body; past it 413.
    pub max_body_bytes: usize,
    /// Largest `stop.max_evaluations` a job may ask for (and the value given to jobs
    /// that set none); past it 400.
    pub max_evaluations: u64,
}

/// What the handlers share.
pub struct Server {
    jobs: Arc<Jobs>,
    limits: Limits,
    auth: Auth,
}

/// Run `sond serve` until the process is stopped.
pub fn run(args: &ServeArgs) -> Result<ExitCode> {
    let token = args
        .token
        .clone()
        .or_else(|| std::env::var("SOND_TOKEN").ok());
    let auth = Auth::new(&args.addr, token)?;
    let workers = usize::from(args.workers);
    let threads_per_job = args.threads.map_or_else(
        || {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            (cores / workers).max(1)
        },
        usize::from,
    );
    let limits = Limits {
        workers,
        threads_per_job,
        queue: args.queue as usize,
        max_body_bytes: usize::try_from(args.max_body).unwrap_or(usize::MAX),
        max_evaluations: args.max_evaluations,
    };
    let store = Store::open(&args.data)?;
    let jobs = Arc::new(Jobs::open(store, limits.queue, threads_per_job)?);
    let http = tiny_http::Server::http(args.addr)
        .map_err(|e| anyhow!("cannot listen on {}: {e}", args.addr))?;
    let bound: SocketAddr = http
        .server_addr()
        .to_ip()
        .context("the server is not on an IP address")?;
    let (queued, _) = jobs.counts();
    jobs.start_workers(workers);
    println!("sond serve: listening on http://{bound}");
    eprintln!(
        "sond serve: data {}, {workers} worker(s) × {threads_per_job} thread(s), {queued} job(s) queued{}",
        args.data.display(),
        if args.token.is_some() || std::env::var_os("SOND_TOKEN").is_some() {
            ", bearer token required"
        } else {
            ""
        }
    );
    std::io::stdout().flush().ok();

    let server = Arc::new(Server { jobs, limits, auth });
    let http = Arc::new(http);
    let handlers: Vec<_> = (0..HANDLER_THREADS)
        .map(|i| {
            let (server, http) = (server.clone(), http.clone());
            std::thread::Builder::new()
                .name(format!("sond-http-{i}"))
                .spawn(move || loop {
                    match http.recv() {
                        Ok(rq) => answer(&server, rq),
                        Err(e) => eprintln!("sond serve: {e}"),
                    }
                })
                .context("cannot start the HTTP threads")
        })
        .collect::<Result<_>>()?;
    for h in handlers {
        h.join().ok();
    }
    Ok(ExitCode::SUCCESS)
}

/// Check the token, route, answer; a panic in a handler becomes a 500, never a dropped
/// connection or a dead thread.
fn answer(server: &Server, mut rq: tiny_http::Request) {
    let authorization = rq
        .headers()
        .iter()
        .find(|h| h.field.equiv("Authorization"))
        .map(|h| h.value.as_str().to_string());
    let reply = if !server.auth.allows(authorization.as_deref()) {
        Reply::error(
            401,
            "a valid bearer token is required (Authorization: Bearer <token>)",
            None,
        )
        .with_header("WWW-Authenticate", "Bearer")
    } else {
        let method = rq.method().to_string();
        let url = rq.url().to_string();
        let length = rq.body_length();
        catch_unwind(AssertUnwindSafe(|| {
            routes::handle(server, &method, &url, rq.as_reader(), length)
        }))
        .unwrap_or_else(|_| Reply::error(500, "internal error (the request panicked)", None))
    };
    // The whole body is at hand: send it with a Content-Length, never chunked.
    let mut response = tiny_http::Response::from_data(reply.body)
        .with_status_code(reply.status)
        .with_chunked_threshold(usize::MAX);
    let headers =
        std::iter::once(("Content-Type", reply.content_type.to_string())).chain(reply.headers);
    for (name, value) in headers {
        if let Ok(h) = tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes()) {
            response.add_header(h);
        }
    }
    // The client may have gone; nothing to do about it.
    let _ = rq.respond(response);
}
