//! Which config made a run, and whether a checkpoint file is whole.
//!
//! A run is named by its config's canonical form: the [`TuneSpec`] as JSON with every
//! default filled in, object keys sorted, and the two free-text descriptions
//! ([`LEFT_OUT`]: the config's and its scenario's, the only fields that cannot change a
//! run) left out. Its SHA-256 is the config hash that a checkpoint and a tuned record carry;
//! a checkpoint keeps the canonical form too, so that a refused resume can say what changed,
//! field by field ([`differences`]).
//!
//! A checkpoint file is sealed ([`seal`], [`open`]): `{"format": "sond-checkpoint",
//! "version": N, "sha256": "…", "checkpoint": {…}}`, the checksum taken over the canonical
//! text of `checkpoint`, so that a changed number, a cut-off file or an old format is told
//! apart from a checkpoint that can be resumed.

use std::fmt;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::driver::{Checkpoint, CHECKPOINT_VERSION};
use crate::error::TuneError;
use crate::spec::TuneSpec;

/// The fields of a tuning config that the canonical form leaves out: free text.
pub const LEFT_OUT: [&[&str]; 2] = [&["description"], &["objective", "scenario", "description"]];

/// The `format` of a sealed checkpoint file.
pub const FORMAT: &str = "sond-checkpoint";

/// The config a run was started from: its canonical form and that form's hash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigStamp {
    /// SHA-256 of the canonical text of `canonical`, in hex.
    pub hash: String,
    /// The canonical config.
    pub canonical: Value,
}

impl ConfigStamp {
    /// The stamp of `spec`.
    pub fn of(spec: &TuneSpec) -> Self {
        // A TuneSpec is plain data with string keys: it always serialises.
        let mut canonical = serde_json::to_value(spec).unwrap_or(Value::Null);
        for path in LEFT_OUT {
            remove(&mut canonical, path);
        }
        let hash = sha256_hex(canonical_text(&canonical).as_bytes());
        ConfigStamp { hash, canonical }
    }

    /// Whether `hash` is the hash of `canonical` (false: the stamp was edited or damaged).
    pub fn is_consistent(&self) -> bool {
        self.hash == sha256_hex(canonical_text(&self.canonical).as_bytes())
    }
}

fn remove(v: &mut Value, path: &[&str]) {
    match path {
        [] => {}
        [last] => {
            if let Some(o) = v.as_object_mut() {
                o.remove(*last);
            }
        }
        [first, rest @ ..] => {
            if let Some(child) = v.get_mut(*first) {
                remove(child, rest);
            }
        }
    }
}

/// SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `v` as compact JSON with every object's keys in sorted order: the same text for the
/// same value whatever order its keys were read or built in. Numbers are written as
/// serde_json writes them (shortest round-trip form), which reads back to the same bits.
pub fn canonical_text(v: &Value) -> String {
    let mut out = String::new();
    write_canonical(v, &mut out);
    out
}

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(map) => {
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_by(|a, b| a.0.cmp(b.0));
            out.push('{');
            for (i, (k, v)) in entries.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_canonical(v, out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(v, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// One field that differs between two configs: its path (`objective.weights.itae`,
/// `free[1].upper`) and its value in each (`None`: absent).
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Field path.
    pub path: String,
    /// The value before (in the checkpoint's config).
    pub before: Option<Value>,
    /// The value now (in the config given).
    pub now: Option<Value>,
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |v: &Option<Value>| match v {
            None => "(absent)".to_string(),
            Some(v) => {
                let t = v.to_string();
                if t.chars().count() > 60 {
                    format!("{}…", t.chars().take(59).collect::<String>())
                } else {
                    t
                }
            }
        };
        write!(
            f,
            "{}: {} → {}",
            self.path,
            show(&self.before),
            show(&self.now)
        )
    }
}

/// Every leaf where `before` and `now` differ, in order (object keys sorted). A value
/// whose type changed, or a list whose length changed, is one change at its own path
/// (lists also report their differing entries).
pub fn differences(before: &Value, now: &Value) -> Vec<Change> {
    let mut out = Vec::new();
    diff_at("", before, now, &mut out);
    out
}

fn child(at: &str, key: &str) -> String {
    let key = if key.contains('.') {
        format!("\"{key}\"")
    } else {
        key.to_string()
    };
    if at.is_empty() {
        key
    } else {
        format!("{at}.{key}")
    }
}

fn diff_at(at: &str, before: &Value, now: &Value, out: &mut Vec<Change>) {
    let change = |out: &mut Vec<Change>, a: Option<&Value>, b: Option<&Value>| {
        out.push(Change {
            path: if at.is_empty() {
                "(top level)".into()
            } else {
                at.into()
            },
            before: a.cloned(),
            now: b.cloned(),
        })
    };
    match (before, now) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let here = child(at, k);
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => diff_at(&here, x, y, out),
                    (x, y) => out.push(Change {
                        path: here,
                        before: x.cloned(),
                        now: y.cloned(),
                    }),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                out.push(Change {
                    path: format!("{at} (length)"),
                    before: Some(a.len().into()),
                    now: Some(b.len().into()),
                });
            }
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                diff_at(&format!("{at}[{i}]"), x, y, out);
            }
        }
        (a, b) if a == b => {}
        (a, b) => change(out, Some(a), Some(b)),
    }
}

/// The sealed text of a checkpoint file (see the module doc).
pub fn seal(ck: &Checkpoint) -> Result<String, TuneError> {
    let content = serde_json::to_value(ck).map_err(|e| TuneError::Checkpoint(e.to_string()))?;
    let text = canonical_text(&content);
    let sum = sha256_hex(text.as_bytes());
    Ok(format!(
        "{{\"format\":\"{FORMAT}\",\"version\":{CHECKPOINT_VERSION},\"sha256\":\"{sum}\",\"checkpoint\":{text}}}"
    ))
}

/// Read a sealed checkpoint file's text: refuses another format or version, a checksum
/// that does not match the content, and content that is not a checkpoint. (Whether it
/// belongs to a given run is [`crate::Run::check`]'s question.)
pub fn open(text: &str) -> Result<Checkpoint, TuneError> {
    let refuse = |m: String| Err(TuneError::Checkpoint(m));
    let file: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            return refuse(format!(
                "not JSON (cut off or damaged?): line {}, column {}: {e}",
                e.line(),
                e.column()
            ))
        }
    };
    let version = file.get("version").and_then(Value::as_u64);
    if file.get("format").and_then(Value::as_str) != Some(FORMAT) {
        return refuse(match version {
            Some(v) => format!(
                "format version {v}, which this build does not read (it reads version \
                 {CHECKPOINT_VERSION}): start the run again without --resume"
            ),
            None => "not a sond checkpoint (no `format`/`version`)".to_string(),
        });
    }
    if version != Some(u64::from(CHECKPOINT_VERSION)) {
        return refuse(format!(
            "format version {}, which this build does not read (it reads version \
             {CHECKPOINT_VERSION}): start the run again without --resume",
            file.get("version")
                .map_or("(missing)".into(), Value::to_string)
        ));
    }
    let Some(content) = file.get("checkpoint") else {
        return refuse("it has no `checkpoint` content".into());
    };
    let sum = sha256_hex(canonical_text(content).as_bytes());
    if file.get("sha256").and_then(Value::as_str) != Some(sum.as_str()) {
        return refuse(
            "its sha256 checksum does not match its content: the file was changed or damaged"
                .into(),
        );
    }
    Checkpoint::deserialize(content)
        .map_err(|e| TuneError::Checkpoint(format!("its content is not a checkpoint: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn canonical_text_sorts_keys_and_keeps_numbers_exact() {
        let a: Value =
            serde_json::from_str(r#"{"b": [1, 0.1, -0.0], "a": {"y": 1e-300, "x": 2}}"#).unwrap();
        let t = canonical_text(&a);
        assert_eq!(t, r#"{"a":{"x":2,"y":1e-300},"b":[1,0.1,-0.0]}"#);
        let back: Value = serde_json::from_str(&t).unwrap();
        assert_eq!(canonical_text(&back), t);
    }

    #[test]
    fn sha256_is_the_standard_one() {
        // FIPS 180-2's first example
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn differences_name_each_changed_leaf() {
        let a = json!({"objective": {"weights": {"itae": 1.0}}, "free": [{"name": "b"}, {"name": "c"}], "seed": 1});
        let b = json!({"objective": {"weights": {"itae": 2.0, "iae": 1.0}}, "free": [{"name": "b"}], "seed": 1});
        let d: Vec<String> = differences(&a, &b).iter().map(|c| c.to_string()).collect();
        assert_eq!(
            d,
            [
                "free (length): 2 → 1",
                "objective.weights.iae: (absent) → 1.0",
                "objective.weights.itae: 1.0 → 2.0",
            ]
        );
        assert!(differences(&a, &a).is_empty());
    }
}
