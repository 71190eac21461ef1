//! `sond serve`: tuning jobs over HTTP (JSON), kept under `--data` so that nothing is
//! lost across restarts. The HTTP side is axum on a small tokio runtime (the handlers'
//! file I/O runs on its blocking threads); every job runs in a worker process of its own
//! (`sond __job`, under memory and CPU limits), followed by a worker thread.

mod auth;
mod conn;
mod jobs;
mod os;
mod reply;
mod routes;
mod status;
mod store;
mod worker;

pub use self::store::job_files;
pub use self::worker::Line;

use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use axum::extract::State;
use axum::http::header::{AUTHORIZATION, CONTENT_LENGTH, CONTENT_TYPE};
use axum::http::HeaderMap;
use serde::Serialize;

use self::auth::Auth;
use self::conn::ConnLimits;
use self::jobs::Jobs;
use self::reply::Reply;
use self::store::Store;
use self::worker::WorkerLimits;
use crate::cli::ServeArgs;

/// Executor threads of the HTTP side (each answer takes microseconds; jobs run elsewhere).
const HTTP_THREADS: usize = 2;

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
    /// The resource limits a submitted config is admitted under (`--max-steps`,
    /// `--max-work`, `--max-memory`; the rest as the commands'); past them 400.
    pub admission: sim::limits::Limits,
    /// Each job's worker process's limits.
    pub worker: WorkerLimits,
    /// The connections' limits.
    pub connections: ConnLimits,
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
    let admission = sim::limits::Limits::server(args.max_steps, args.max_work, args.max_memory);
    let limits = Limits {
        workers,
        threads_per_job,
        queue: args.queue as usize,
        max_body_bytes: usize::try_from(args.max_body).unwrap_or(usize::MAX),
        max_evaluations: args.max_evaluations,
        admission,
        worker: WorkerLimits {
            memory_mib: args.worker_memory_mib,
            cpu_s: args.worker_cpu_s,
            stop_grace_s: args.stop_grace_s,
            admission,
            max_evaluations: args.max_evaluations,
        },
        connections: ConnLimits {
            max_connections: conn::max_connections(args.max_connections, os::open_file_limit())?,
            header_timeout_s: args.header_timeout_s,
            body_timeout_s: args.body_timeout_s,
            idle_timeout_s: args.idle_timeout_s,
        },
    };
    let exe = std::env::current_exe().context("cannot find this program for the workers")?;
    let store = Store::open(&args.data)?;
    let jobs = Arc::new(Jobs::open(
        store,
        limits.queue,
        threads_per_job,
        exe,
        limits.worker.clone(),
    )?);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(HTTP_THREADS)
        .thread_name("sond-http")
        .enable_io()
        .enable_time()
        .build()
        .context("cannot start the HTTP threads")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.addr)
            .await
            .with_context(|| format!("cannot listen on {}", args.addr))?;
        let bound = listener.local_addr()?;
        let (queued, _) = jobs.counts();
        jobs.start_workers(workers);
        println!("sond serve: listening on http://{bound}");
        eprintln!(
            "sond serve: data {}, {workers} worker(s) × {threads_per_job} thread(s), {queued} job(s) queued{}",
            args.data.display(),
            if auth.required() { ", bearer token required" } else { "" }
        );
        std::io::stdout().flush().ok();
        let connections = limits.connections.clone();
        let server = Arc::new(Server { jobs, limits, auth });
        let app = axum::Router::new().fallback(answer).with_state(server);
        conn::serve(listener, app, connections).await;
        Ok::<(), anyhow::Error>(())
    })?;
    Ok(ExitCode::SUCCESS)
}

/// What a worker process does first: die with the server `parent`, then limit itself to
/// `memory_mib` MiB of data and `cpu_s` s of CPU (0: no limit).
pub fn limit_worker(memory_mib: u64, cpu_s: u64, parent: u32) -> Result<()> {
    os::die_with_parent(parent)?;
    os::limit_self(memory_mib, cpu_s)
}

/// The body of a request, read up to the limit.
pub enum Body {
    /// All of it.
    Complete(Vec<u8>),
    /// Over the limit.
    TooLarge,
    /// Cut short or otherwise unreadable.
    Broken(String),
    /// Not all there within the body timeout (answered 408 before routing).
    Late,
}

async fn read_body(
    headers: &HeaderMap,
    body: axum::body::Body,
    limit: usize,
    timeout: Duration,
) -> Body {
    // An announced length over the limit is refused before a byte is read.
    let announced = headers
        .get(CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if announced.is_some_and(|n| n > limit as u64) {
        return Body::TooLarge;
    }
    let Ok(read) = tokio::time::timeout(timeout, axum::body::to_bytes(body, limit)).await else {
        return Body::Late;
    };
    match read {
        Ok(bytes) => Body::Complete(bytes.to_vec()),
        Err(e) => {
            let inner = e.into_inner();
            if inner
                .downcast_ref::<http_body_util::LengthLimitError>()
                .is_some()
            {
                Body::TooLarge
            } else {
                Body::Broken(inner.to_string())
            }
        }
    }
}

/// Check the token, read the body (a `POST`'s only), route and answer off the executor;
/// a panic in a handler becomes a 500, never a dropped connection.
async fn answer(
    State(server): State<Arc<Server>>,
    rq: axum::extract::Request,
) -> axum::response::Response {
    let (parts, body) = rq.into_parts();
    let authorization = parts
        .headers
        .get(AUTHORIZATION)
        .and_then(|v| v.to_str().ok());
    let reply = if !server.auth.allows(authorization) {
        Reply::error(
            401,
            "a valid bearer token is required (Authorization: Bearer <token>)",
            None,
        )
        .with_header("WWW-Authenticate", "Bearer")
    } else {
        let method = parts.method.to_string();
        let url = parts
            .uri
            .path_and_query()
            .map_or("/", |p| p.as_str())
            .to_string();
        let body = if parts.method == axum::http::Method::POST {
            let timeout = Duration::from_secs(server.limits.connections.body_timeout_s);
            read_body(&parts.headers, body, server.limits.max_body_bytes, timeout).await
        } else {
            Body::Complete(Vec::new())
        };
        if let Body::Late = body {
            let reply = Reply::error(
                408,
                format!(
                    "the body did not arrive within {} s",
                    server.limits.connections.body_timeout_s
                ),
                None,
            )
            .with_header("Connection", "close");
            return response(reply);
        }
        let panicked = || Reply::error(500, "internal error (the request panicked)", None);
        let s = server.clone();
        tokio::task::spawn_blocking(move || {
            catch_unwind(AssertUnwindSafe(|| routes::handle(&s, &method, &url, body)))
                .unwrap_or_else(|_| panicked())
        })
        .await
        .unwrap_or_else(|_| panicked())
    };
    response(reply)
}

/// The HTTP response of a reply.
fn response(reply: Reply) -> axum::response::Response {
    let mut response = axum::response::Response::builder()
        .status(reply.status)
        .header(CONTENT_TYPE, reply.content_type);
    for (name, value) in reply.headers {
        response = response.header(name, value);
    }
    response
        .body(axum::body::Body::from(reply.body))
        .unwrap_or_else(|e| {
            let mut r = axum::response::Response::new(axum::body::Body::from(e.to_string()));
            *r.status_mut() = axum::http::StatusCode::INTERNAL_SERVER_ERROR;
            r
        })
}
