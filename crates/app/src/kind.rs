//! What kind of file a document is (a scenario, controller, tuning or sweep config, a
//! tuned record), told by its top-level fields: so that a command given a file of another
//! kind says what it was given, not the first field its own kind lacks.

use anyhow::Result;
use serde_json::Value;

/// The kind of a config or record, told by its top-level fields.
pub fn kind_of(doc: &Value) -> Option<&'static str> {
    let o = doc.as_object()?;
    if o.contains_key("base") && (o.contains_key("grid") || o.contains_key("list")) {
        Some("sweep")
    } else if o.contains_key("tuned") || o.contains_key("termination") {
        Some("tuned")
    } else if o.contains_key("objective") || o.contains_key("free") {
        Some("tune")
    } else if o.contains_key("controller") || o.contains_key("plant") || o.contains_key("setpoint")
    {
        Some("controller")
    } else if o.contains_key("methods") || o.contains_key("signal") {
        Some("scenario")
    } else {
        None
    }
}

/// What a kind of file is, for messages.
fn kind_text(kind: &str) -> &'static str {
    match kind {
        "tuned" => "a tuned record (`tuned`)",
        "tune" => "a tuning config (`objective`, `free`)",
        "controller" => "a controller config (`controller`, `plant`)",
        "sweep" => "a sweep config (`base`, `grid` or `list`: `sond sweep run` runs it)",
        _ => "a scenario config (`methods`)",
    }
}

/// Refuse a file that is plainly of another kind than `want` (told by its top-level
/// fields, [`kind_of`]) by what it is, before its fields are read as `want`'s, whose
/// first unknown field would otherwise be the whole message. A file whose kind cannot be
/// told, or that is not JSON, is left to the reader's own errors.
pub fn expect_kind(name: &str, text: &str, want: &str, what_to_do: &str) -> Result<()> {
    let Ok(doc) = serde_json::from_str::<Value>(text) else {
        return Ok(());
    };
    match kind_of(&doc) {
        Some(kind) if kind != want => anyhow::bail!(
            "{name}: this is {}, not {}: {what_to_do}",
            kind_text(kind),
            kind_text(want)
        ),
        _ => Ok(()),
    }
}
