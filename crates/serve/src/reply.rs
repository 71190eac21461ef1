//! Responses: JSON bodies, and the error body `{"error": "...", "field": "..."}`.

use serde::Serialize;
use serde_json::json;

/// A response before it is sent.
pub struct Reply {
    /// HTTP status code.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: &'static str,
    /// Extra headers.
    pub headers: Vec<(&'static str, String)>,
    /// The body.
    pub body: Vec<u8>,
}

/// One broken rule of a config, by field path.
#[derive(Debug, Serialize)]
pub struct FieldProblem {
    /// Field path, e.g. `solver.pso.iterations`.
    pub field: String,
    /// The rule broken.
    pub message: String,
}

impl Reply {
    /// `status` with `value` as JSON.
    pub fn json(status: u16, value: &impl Serialize) -> Self {
        Self {
            status,
            content_type: "application/json",
            headers: Vec::new(),
            body: serde_json::to_vec_pretty(value).expect("replies serialise"),
        }
    }

    /// `status` with a body already encoded as `content_type`.
    pub fn raw(status: u16, content_type: &'static str, body: Vec<u8>) -> Self {
        Self {
            status,
            content_type,
            headers: Vec::new(),
            body,
        }
    }

    /// An error: `{"error": message, "field": field}`.
    pub fn error(status: u16, message: impl Into<String>, field: Option<&str>) -> Self {
        Self::json(status, &json!({ "error": message.into(), "field": field }))
    }

    /// A 400 for a config that breaks rules: every problem, the first one's field as `field`.
    pub fn invalid(problems: Vec<FieldProblem>) -> Self {
        let first = problems.first().map(|p| p.field.clone());
        let error = problems
            .iter()
            .map(|p| format!("{}: {}", p.field, p.message))
            .collect::<Vec<_>>()
            .join("; ");
        Self::json(
            400,
            &json!({
                "error": format!("invalid config: {error}"),
                "field": first,
                "problems": problems,
            }),
        )
    }

    /// Add a header.
    pub fn with_header(mut self, name: &'static str, value: impl Into<String>) -> Self {
        self.headers.push((name, value.into()));
        self
    }
}
