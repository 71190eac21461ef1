//! The routes (one table, which `docs/openapi.json` must match) and their handlers.

use serde_json::json;
use tune::TuneSpec;

use super::jobs::{Jobs, Refusal};
use super::reply::{FieldProblem, Reply};
use super::server::{Body, Server};
use super::status::State;
use app::config::parse_tune;

/// What a route does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// `GET /v1/health`.
    Health,
    /// `POST /v1/jobs`.
    Submit,
    /// `GET /v1/jobs`.
    List,
    /// `GET /v1/jobs/{id}`.
    Status,
    /// `DELETE /v1/jobs/{id}`.
    Cancel,
    /// `GET /v1/jobs/{id}/result`.
    Result,
    /// `GET /v1/jobs/{id}/log`.
    Log,
}

/// Every route: method, path pattern (`{id}` matches one segment), what it does.
pub const ROUTES: &[(&str, &str, Route)] = &[
    ("GET", "/v1/health", Route::Health),
    ("POST", "/v1/jobs", Route::Submit),
    ("GET", "/v1/jobs", Route::List),
    ("GET", "/v1/jobs/{id}", Route::Status),
    ("DELETE", "/v1/jobs/{id}", Route::Cancel),
    ("GET", "/v1/jobs/{id}/result", Route::Result),
    ("GET", "/v1/jobs/{id}/log", Route::Log),
];

/// The `{id}` segment, if `path` matches `pattern`.
fn matches<'p>(pattern: &str, path: &'p str) -> Option<Option<&'p str>> {
    let (a, b): (Vec<&str>, Vec<&str>) = (pattern.split('/').collect(), path.split('/').collect());
    if a.len() != b.len() {
        return None;
    }
    let mut id = None;
    for (x, y) in a.iter().zip(&b) {
        if *x == "{id}" && !y.is_empty() {
            id = Some(*y);
        } else if x != y {
            return None;
        }
    }
    Some(id)
}

/// Find the route of `method path`, or the 404 / 405 reply.
pub fn resolve<'p>(method: &str, path: &'p str) -> Result<(Route, Option<&'p str>), Reply> {
    let path = path.split('?').next().unwrap_or("");
    let path = if path.len() > 1 {
        path.trim_end_matches('/')
    } else {
        path
    };
    let mut allowed = Vec::new();
    for (m, pattern, route) in ROUTES {
        if let Some(id) = matches(pattern, path) {
            if *m == method {
                return Ok((*route, id));
            }
            allowed.push(*m);
        }
    }
    if allowed.is_empty() {
        Err(Reply::error(404, format!("no route {path}"), None))
    } else {
        Err(Reply::error(
            405,
            format!(
                "{method} is not allowed on {path}; allowed: {}",
                allowed.join(", ")
            ),
            None,
        )
        .with_header("Allow", allowed.join(", ")))
    }
}

/// Answer one request (authorised already).
pub fn handle(server: &Server, method: &str, url: &str, body: Body) -> Reply {
    let (route, id) = match resolve(method, url) {
        Ok(r) => r,
        Err(reply) => return reply,
    };
    let jobs = &server.jobs;
    match (route, id) {
        (Route::Health, _) => {
            let (queued, running) = jobs.counts();
            Reply::json(
                200,
                &json!({
                    "status": "ok",
                    "version": env!("CARGO_PKG_VERSION"),
                    "workers": server.limits.workers,
                    "queued": queued,
                    "running": running,
                    "limits": server.limits,
                }),
            )
        }
        (Route::Submit, _) => submit(server, body),
        (Route::List, _) => Reply::json(200, &json!({ "jobs": jobs.list() })),
        (Route::Status, Some(id)) => match jobs.status(id) {
            Some(s) => Reply::json(200, &s),
            None => unknown(id),
        },
        (Route::Cancel, Some(id)) => match jobs.cancel(id) {
            Ok(s) => Reply::json(202, &s),
            Err(r) => refused(id, r),
        },
        (Route::Result, Some(id)) => result(jobs, id),
        (Route::Log, Some(id)) => match jobs.status(id) {
            Some(_) => Reply::raw(
                200,
                "application/x-ndjson",
                jobs.store().log(id).into_bytes(),
            ),
            None => unknown(id),
        },
        (_, None) => Reply::error(404, format!("no route {url}"), None),
    }
}

fn unknown(id: &str) -> Reply {
    Reply::error(404, format!("no job {id}"), None)
}

fn refused(id: &str, r: Refusal) -> Reply {
    match r {
        Refusal::Unknown => unknown(id),
        Refusal::Ended(state) => Reply::error(
            409,
            format!(
                "job {id} has ended ({}): nothing to cancel",
                state_name(state)
            ),
            None,
        ),
        Refusal::QueueFull(n) => Reply::error(
            503,
            format!("the queue is full ({n} jobs waiting): retry later"),
            None,
        )
        .with_header("Retry-After", "5"),
        Refusal::Storage(e) => Reply::error(500, format!("cannot save the job: {e}"), None),
    }
}

fn state_name(s: State) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn result(jobs: &Jobs, id: &str) -> Reply {
    let Some(status) = jobs.status(id) else {
        return unknown(id);
    };
    match (status.state, jobs.store().result(id)) {
        (State::Done | State::Cancelled, Some(text)) => {
            Reply::raw(200, "application/json", text.into_bytes())
        }
        (state, _) => Reply::error(
            409,
            format!(
                "job {id} is {}: no result{}",
                state_name(state),
                status
                    .message
                    .map(|m| format!(" ({m})"))
                    .unwrap_or_default()
            ),
            None,
        ),
    }
}

/// `POST /v1/jobs`: parse, apply the evaluation limit, validate under the server's
/// resource limits (the one admission check, `sim::limits`), queue.
fn submit(server: &Server, body: Body) -> Reply {
    let bytes = match body {
        Body::Complete(b) => b,
        Body::TooLarge => {
            return Reply::error(
                413,
                format!(
                    "the body is larger than the limit of {} bytes",
                    server.limits.max_body_bytes
                ),
                None,
            )
        }
        Body::Broken(e) => return Reply::error(400, format!("cannot read the body: {e}"), None),
        Body::Late => return Reply::error(408, "the body did not arrive in time", None),
    };
    let Ok(text) = std::str::from_utf8(&bytes) else {
        return Reply::error(400, "the body is not UTF-8", None);
    };
    let mut spec: TuneSpec = match parse_tune(text) {
        Ok(s) => s,
        Err(e) => return Reply::error(400, e.message, e.field.as_deref()),
    };
    let max = server.limits.max_evaluations;
    match spec.stop.max_evaluations {
        None => spec.stop.max_evaluations = Some(max),
        Some(n) if n > max => {
            return Reply::invalid(vec![FieldProblem {
                field: "stop.max_evaluations".into(),
                message: format!("{n}: above this server's limit of {max} evaluations per job"),
            }])
        }
        Some(_) => {}
    }
    if let Err(p) = spec.validate_within(&server.limits.admission) {
        return Reply::invalid(
            p.0.into_iter()
                .map(|p| FieldProblem {
                    field: p.path,
                    message: p.message,
                })
                .collect(),
        );
    }
    match server.jobs.submit(spec) {
        Ok(s) => {
            let location = format!("/v1/jobs/{}", s.id);
            Reply::json(202, &s).with_header("Location", location)
        }
        Err(r) => refused("(new)", r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_to_routes_and_ids() {
        assert_eq!(resolve("GET", "/v1/health").ok().unwrap().0, Route::Health);
        let (r, id) = resolve("GET", "/v1/jobs/job-000001/log").ok().unwrap();
        assert_eq!((r, id), (Route::Log, Some("job-000001")));
        let (r, id) = resolve("DELETE", "/v1/jobs/job-7/").ok().unwrap();
        assert_eq!((r, id), (Route::Cancel, Some("job-7")));
        assert_eq!(resolve("GET", "/v1/jobs?x=1").ok().unwrap().0, Route::List);
        assert_eq!(resolve("GET", "/v2/jobs").err().unwrap().status, 404);
        assert_eq!(resolve("GET", "/v1/jobs//log").err().unwrap().status, 404);
        let e = resolve("PUT", "/v1/jobs").err().unwrap();
        assert_eq!(e.status, 405);
        assert!(e.headers.contains(&("Allow", "POST, GET".to_string())));
    }

    /// docs/openapi.json describes exactly the routes of the table.
    #[test]
    fn every_route_is_in_the_openapi_description_and_no_other() {
        let doc: serde_json::Value =
            serde_json::from_str(include_str!("../../../docs/openapi.json")).unwrap();
        let mut documented: Vec<(String, String)> = Vec::new();
        for (path, item) in doc["paths"].as_object().unwrap() {
            for method in item.as_object().unwrap().keys() {
                if ["get", "post", "put", "delete", "patch"].contains(&method.as_str()) {
                    documented.push((method.to_uppercase(), path.clone()));
                }
            }
        }
        let mut routed: Vec<(String, String)> = ROUTES
            .iter()
            .map(|(m, p, _)| (m.to_string(), p.to_string()))
            .collect();
        documented.sort();
        routed.sort();
        assert_eq!(documented, routed);
    }
}
