//! The accept loop and the connections: each accepted connection is served by hyper's
//! HTTP/1 connection (with its header-read timeout, which also bounds the wait for the
//! next request on a kept-alive connection) over a stream that closes itself after an
//! idle time without a byte in either direction; at most `max_connections` are served
//! at once, and one past that gets a `503` with `Retry-After` and is closed (a few at a
//! time, then dropped), so that the process never runs out of file descriptors. An
//! accept error (EMFILE, ENFILE, ECONNABORTED …) is logged (at most once a second) and
//! survived.

use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use anyhow::{bail, Result};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use serde::Serialize;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;
use tokio::time::{Instant, Sleep};

/// File descriptors kept out of the connection limit: jobs' files and worker pipes, the
/// store, the runtime's own.
const RESERVED_FDS: u64 = 256;

/// Connections past the limit answered with a 503 at once; past these, dropped.
const SHED_AT_ONCE: usize = 64;

/// How long a refused connection is kept to read (and discard) its request, so that it
/// gets the 503 rather than a reset.
const SHED_LINGER: Duration = Duration::from_millis(200);

/// Pause after an accept error (e.g. out of file descriptors), so that the loop does not
/// spin while the condition lasts.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);

/// What a connection past the limit is told.
const SHED: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\n\
Content-Type: application/json\r\nConnection: close\r\nContent-Length: 61\r\n\r\n\
{\"error\": \"too many connections: retry later\", \"field\": null}";

/// The connection limits (server flags; `GET /v1/health` reports them).
#[derive(Debug, Clone, Serialize)]
pub struct ConnLimits {
    /// Connections served at once.
    pub max_connections: usize,
    /// Time a request's head may take to arrive (from the connection's start or the
    /// previous answer), in s.
    pub header_timeout_s: u64,
    /// Time a request's body may take to arrive, in s (past it 408).
    pub body_timeout_s: u64,
    /// Time a connection may pass without a byte read or written, in s.
    pub idle_timeout_s: u64,
}

/// The connection limit under an open-file limit of `nofile`: what is asked for, if it
/// fits, or all that fits.
pub fn max_connections(asked: Option<u64>, nofile: Option<u64>) -> Result<usize> {
    let fits = nofile.map_or(u64::MAX, |n| {
        n.saturating_sub(RESERVED_FDS + SHED_AT_ONCE as u64)
    });
    if fits < 1 {
        bail!(
            "the open-file limit ({}) leaves no room for connections (ulimit -n; {} are kept for jobs and files)",
            nofile.unwrap_or_default(),
            RESERVED_FDS + SHED_AT_ONCE as u64
        );
    }
    let n = match asked {
        Some(a) if a > fits => bail!(
            "--max-connections {a}: above the {fits} that the open-file limit ({}, ulimit -n) allows",
            nofile.unwrap_or_default()
        ),
        Some(a) => a,
        None => fits.min(4096),
    };
    Ok(usize::try_from(n).unwrap_or(usize::MAX))
}

/// Accept and serve connections on `listener` with `app`, for ever.
pub async fn serve(listener: TcpListener, app: axum::Router, limits: ConnLimits) {
    let permits = Arc::new(Semaphore::new(limits.max_connections));
    let shedding = Arc::new(Semaphore::new(SHED_AT_ONCE));
    let mut log = ErrorLog::default();
    loop {
        let stream = match listener.accept().await {
            Ok((s, _)) => s,
            Err(e) => {
                log.error(&e);
                tokio::time::sleep(ACCEPT_BACKOFF).await;
                continue;
            }
        };
        let Ok(permit) = permits.clone().try_acquire_owned() else {
            if let Ok(p) = shedding.clone().try_acquire_owned() {
                tokio::spawn(async move {
                    shed(stream).await;
                    drop(p);
                });
            }
            continue;
        };
        let service = TowerToHyperService::new(app.clone());
        let idle = Duration::from_secs(limits.idle_timeout_s);
        let header = Duration::from_secs(limits.header_timeout_s);
        tokio::spawn(async move {
            let io = TokioIo::new(Idle::new(stream, idle));
            let _ = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(header)
                .serve_connection(io, service)
                .await;
            drop(permit);
        });
    }
}

/// Tell a connection past the limit to come back later, read what it sent for a moment
/// (a close with unread data would reset the connection before the answer is read).
async fn shed(mut stream: TcpStream) {
    let _ = tokio::time::timeout(SHED_LINGER, async {
        stream.write_all(SHED).await?;
        stream.shutdown().await?;
        let mut sink = [0u8; 1024];
        while stream.read(&mut sink).await? > 0 {}
        Ok::<(), io::Error>(())
    })
    .await;
}

/// Accept errors, logged at most once a second with the number left unsaid.
#[derive(Default)]
struct ErrorLog {
    last: Option<Instant>,
    unsaid: u64,
}

impl ErrorLog {
    fn error(&mut self, e: &io::Error) {
        let now = Instant::now();
        if self
            .last
            .is_some_and(|t| now.duration_since(t) < Duration::from_secs(1))
        {
            self.unsaid += 1;
            return;
        }
        let more = match self.unsaid {
            0 => String::new(),
            n => format!(" ({n} more since the last message)"),
        };
        eprintln!("sond serve: cannot accept a connection: {e}{more}; going on");
        self.last = Some(now);
        self.unsaid = 0;
    }
}

/// A stream that fails (TimedOut) once `timeout` passes without a byte moving.
struct Idle {
    io: TcpStream,
    timeout: Duration,
    deadline: Pin<Box<Sleep>>,
}

impl Idle {
    fn new(io: TcpStream, timeout: Duration) -> Self {
        Self {
            io,
            timeout,
            deadline: Box::pin(tokio::time::sleep(timeout)),
        }
    }

    fn moved(&mut self) {
        let next = Instant::now() + self.timeout;
        self.deadline.as_mut().reset(next);
    }

    /// While the stream waits: Ready(error) if the idle time is over.
    fn expired<T>(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<T>> {
        match self.deadline.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the connection was idle too long",
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for Idle {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        let before = buf.filled().len();
        match Pin::new(&mut this.io).poll_read(cx, buf) {
            Poll::Ready(r) => {
                if buf.filled().len() > before {
                    this.moved();
                }
                Poll::Ready(r)
            }
            Poll::Pending => this.expired(cx),
        }
    }
}

impl AsyncWrite for Idle {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        match Pin::new(&mut this.io).poll_write(cx, buf) {
            Poll::Ready(r) => {
                if r.as_ref().is_ok_and(|n| *n > 0) {
                    this.moved();
                }
                Poll::Ready(r)
            }
            Poll::Pending => this.expired(cx),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().io).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().io).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_connection_limit_stays_below_the_open_file_limit() {
        // 1024 files: 1024 - 256 - 64 = 704 connections at most.
        assert_eq!(max_connections(None, Some(1024)).unwrap(), 704);
        assert_eq!(max_connections(Some(100), Some(1024)).unwrap(), 100);
        let e = max_connections(Some(705), Some(1024)).unwrap_err();
        assert!(e.to_string().contains("above the 704"), "{e}");
        assert!(max_connections(None, Some(300)).is_err());
        assert_eq!(max_connections(None, None).unwrap(), 4096);
        assert_eq!(max_connections(None, Some(1 << 20)).unwrap(), 4096);
    }

    #[test]
    fn the_503_is_a_complete_http_answer() {
        let text = std::str::from_utf8(SHED).unwrap();
        let (head, body) = text.split_once("\r\n\r\n").unwrap();
        let length: usize = head
            .lines()
            .find_map(|l| l.strip_prefix("Content-Length: "))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(body.len(), length);
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        assert!(v["error"]
            .as_str()
            .unwrap()
            .contains("too many connections"));
    }
}
