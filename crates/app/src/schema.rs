//! The JSON Schemas of the files sond reads, generated from the types (schemars):
//! checked in under docs/schema/ (`sond schema --write docs/schema`, kept in sync by
//! tests/suite/schema.rs) and used by `sond validate` to list every structural problem.

use serde_json::Value;

/// The kinds of file sond reads, with their schema.
pub const KINDS: [&str; 5] = ["scenario", "controller", "tune", "tuned", "sweep"];

/// The schema of file kind `kind` (one of [`KINDS`]).
pub fn schema(kind: &str) -> Option<Value> {
    let s = match kind {
        "scenario" => schemars::schema_for!(sim::spec::ScenarioSpec),
        "controller" => schemars::schema_for!(sim::control_spec::ControlScenarioSpec),
        "tune" => schemars::schema_for!(tune::spec::TuneSpec),
        "tuned" => schemars::schema_for!(tune::TunedRecord),
        "sweep" => schemars::schema_for!(crate::sweep::SweepSpec),
        _ => return None,
    };
    Some(s.to_value())
}

/// What a file of kind `kind` is, in words.
pub fn describe(kind: &str) -> &'static str {
    match kind {
        "scenario" => "scenario config (sond compare)",
        "controller" => "controller config (sond simulate)",
        "tune" => "tuning config (sond tune)",
        "tuned" => "tuned record (sond tune's output)",
        "sweep" => "sweep config (sond sweep run)",
        _ => "unknown",
    }
}

/// The checked-in file name of kind `kind`'s schema.
pub fn file_name(kind: &str) -> String {
    format!("{kind}.schema.json")
}

/// The schema of `kind` as written to its file.
pub fn text(kind: &str) -> Option<String> {
    schema(kind).map(|v| serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n")
}
