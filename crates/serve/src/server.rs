//! The server: its [`Options`] and [`Limits`], its start-up ([`run`]: the store, the job
//! table and its worker threads, the tokio runtime, the listener) and the one handler that
//! answers every request (`answer`: token, body, route, reply).

use std::io::Write;
use std::net::SocketAddr;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use axum::extract::State;
use axum::http::header::{AUTHORIZATION, CONTENT_LENGTH, CONTENT_TYPE};
use axum::http::HeaderMap;
use serde::Serialize;

use crate::auth::Auth;
use crate::conn::{self, ConnLimits};
use crate::jobs::Jobs;
use crate::reply::Reply;
use crate::store::Store;
use crate::worker::WorkerLimits;
use crate::{os, routes};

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
    pub(crate) jobs: Arc<Jobs>,
    pub(crate) limits: Limits,
    auth: Auth,
}

/// What the server is started with (`sond serve`'s flags, docs/guide.md; the binary
/// converts its command line to this). [`run`] refuses a value out of its range.
#[derive(Debug, Clone)]
pub struct Options {
    /// Address to listen on (port 0: any free port, printed on stdout). Anything but
    /// loopback requires a token.
    pub addr: SocketAddr,
    /// Directory the jobs are kept in: per job its config, state, log, checkpoint, result.
    pub data: PathBuf,
    /// Jobs run at once (1 to 256).
    pub workers: u16,
    /// Worker threads per job (1 to 1024; none: the cores divided by `workers`, at least 1).
    pub threads: Option<u16>,
    /// Bearer token every request must carry (none: no token is asked for).
    pub token: Option<String>,
    /// Jobs waiting at most (≥ 1); past it a submission gets 503.
    pub queue: u32,
    /// Largest request body, in bytes (≥ 1); past it 413.
    pub max_body: u64,
    /// Largest `stop.max_evaluations` a job may set (≥ 1; past it 400), and the value
    /// given to jobs that set none.
    pub max_evaluations: u64,
    /// Most steps one simulation of a job may take at its finest refinement level (≥ 1).
    pub max_steps: u64,
    /// Most work a job may ask for, in input samples (≥ 1).
    pub max_work: u64,
    /// Most memory a job's largest allocations may take, in bytes (≥ 1).
    pub max_memory: u64,
    /// Memory each job's worker process may use, in MiB (0: no limit).
    pub worker_memory_mib: u64,
    /// CPU time each start of a job's worker process may use, in s (0: no limit).
    pub worker_cpu_s: u64,
    /// Time a job has to stop before its worker is killed, in s (1 to 3600).
    pub stop_grace_s: u64,
    /// Connections served at once (≥ 1; none: what the open-file limit leaves, at most 4096).
    pub max_connections: Option<u64>,
    /// Time a request's head may take to arrive, in s (1 to 3600).
    pub header_timeout_s: u64,
    /// Time a request's body may take to arrive, in s (1 to 3600).
    pub body_timeout_s: u64,
    /// Time a connection may pass without a byte read or written, in s (1 to 3600).
    pub idle_timeout_s: u64,
}

impl Options {
    /// The first value out of its range, named by its flag (the command line admits
    /// the same ranges, so only another caller can meet this).
    fn check(&self) -> Result<()> {
        let within = |flag: &str, v: u64, lo: u64, hi: u64| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else if hi == u64::MAX {
                bail!("--{flag} {v}: must be at least {lo}")
            } else {
                bail!("--{flag} {v}: must be {lo} to {hi}")
            }
        };
        within("workers", self.workers.into(), 1, 256)?;
        if let Some(t) = self.threads {
            within("threads", t.into(), 1, 1024)?;
        }
        within("queue", self.queue.into(), 1, u64::MAX)?;
        within("max-body", self.max_body, 1, u64::MAX)?;
        within("max-evaluations", self.max_evaluations, 1, u64::MAX)?;
        within("max-steps", self.max_steps, 1, u64::MAX)?;
        within("max-work", self.max_work, 1, u64::MAX)?;
        within("max-memory", self.max_memory, 1, u64::MAX)?;
        within("stop-grace-s", self.stop_grace_s, 1, 3600)?;
        if let Some(n) = self.max_connections {
            within("max-connections", n, 1, u64::MAX)?;
        }
        within("header-timeout-s", self.header_timeout_s, 1, 3600)?;
        within("body-timeout-s", self.body_timeout_s, 1, 3600)?;
        within("idle-timeout-s", self.idle_timeout_s, 1, 3600)
    }
}

/// Run the server until the process is stopped.
pub fn run(args: &Options) -> Result<ExitCode> {
    args.check()?;
    let auth = Auth::new(&args.addr, args.token.clone())?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `sond serve`'s defaults.
    fn options() -> Options {
        Options {
            addr: "127.0.0.1:8700".parse().unwrap(),
            data: PathBuf::from("data"),
            workers: 1,
            threads: None,
            token: None,
            queue: 64,
            max_body: 1 << 20,
            max_evaluations: 1_000_000,
            max_steps: sim::limits::Limits::CLI.max_steps,
            max_work: sim::limits::Limits::CLI.max_job_work,
            max_memory: 1 << 30,
            worker_memory_mib: 4096,
            worker_cpu_s: 86_400,
            stop_grace_s: 5,
            max_connections: None,
            header_timeout_s: 10,
            body_timeout_s: 30,
            idle_timeout_s: 60,
        }
    }

    #[test]
    fn options_out_of_range_are_refused_by_their_flag_not_a_panic() {
        assert!(options().check().is_ok());
        let e = |o: Options| o.check().unwrap_err().to_string();
        assert_eq!(
            e(Options {
                workers: 0,
                ..options()
            }),
            "--workers 0: must be 1 to 256"
        );
        assert_eq!(
            e(Options {
                threads: Some(0),
                ..options()
            }),
            "--threads 0: must be 1 to 1024"
        );
        assert_eq!(
            e(Options {
                queue: 0,
                ..options()
            }),
            "--queue 0: must be at least 1"
        );
        assert_eq!(
            e(Options {
                idle_timeout_s: 3601,
                ..options()
            }),
            "--idle-timeout-s 3601: must be 1 to 3600"
        );
        // Zero is "no limit" for the worker's memory and CPU.
        assert!(Options {
            worker_memory_mib: 0,
            worker_cpu_s: 0,
            ..options()
        }
        .check()
        .is_ok());
    }
}
