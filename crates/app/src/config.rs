//! Reading configs: file → JSON → `--set` overrides → typed spec → validated scenario.
//! Every error names the file, the field and the rule.

use std::fmt;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use serde::de::DeserializeOwned;
use serde_json::Value;
use sim::spec::{MethodSpec, Problems, ScenarioSpec};
use sim::Scenario;
use tune::objectives::differentiator::Weights;
use tune::settings::SolverSettings;
use tune::spec::ObjectiveSpec;
use tune::{FieldType, TuneSpec, TunedRecord};

use crate::fsutil::read_input;
use crate::strict_json::first_duplicate;

/// One `--set path.to.field=value` override.
#[derive(Debug, Clone)]
pub struct Override {
    path: Vec<String>,
    value: Value,
}

/// Split a field path at its dots; a segment in double quotes is taken whole, dots and
/// all (`tuned.parameters."controller.law.k11"`: a tuned record's parameter names). A list
/// index may also be written as the error messages write it: `methods[5].method.a` is
/// `methods.5.method.a`.
fn split_path(path: &str) -> Result<Vec<String>, String> {
    let mut segs = vec![String::new()];
    let mut quoted = false;
    let mut closed = false; // the segment's closing quote was seen
    let mut in_index = false; // inside `[…]`
    let mut after_index = false; // just after `]`
    for c in path.chars() {
        let seg = segs.last_mut().expect("never empty");
        match c {
            '"' if quoted => (quoted, closed) = (false, true),
            '"' if seg.is_empty() && !closed && !in_index && !after_index => quoted = true,
            '"' => return Err("a quote may only open or close a whole segment".into()),
            '[' if !quoted && !in_index => {
                if seg.is_empty() && !after_index {
                    return Err("an index `[N]` must follow a field name".into());
                }
                segs.push(String::new());
                (in_index, after_index, closed) = (true, false, false);
            }
            ']' if in_index => {
                if seg.is_empty() {
                    return Err("an index `[]` holds no number".into());
                }
                (in_index, after_index) = (false, true);
            }
            _ if in_index && !c.is_ascii_digit() => {
                return Err("an index `[N]` holds digits only".into())
            }
            '.' if !quoted => {
                segs.push(String::new());
                (closed, after_index) = (false, false);
            }
            _ if after_index => {
                return Err("an index `[N]` must be followed by `.`, `[` or the end".into())
            }
            _ if closed => return Err("a quoted segment must end at a dot".into()),
            _ => seg.push(c),
        }
    }
    if quoted {
        return Err("a quoted segment is not closed".into());
    }
    if in_index {
        return Err("an index `[N` is not closed".into());
    }
    if segs.iter().any(|p| p.is_empty()) {
        return Err("the field path has an empty segment".into());
    }
    Ok(segs)
}

impl Override {
    /// Parse `path.to.field=value`; the value is JSON, or a string if it is not JSON. A
    /// path segment in double quotes may contain dots.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (text, raw) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}` is not of the form path.to.field=value"))?;
        let path = split_path(text).map_err(|e| format!("`{s}`: {e}"))?;
        let lower = raw.trim().to_ascii_lowercase();
        if [
            "nan",
            "+nan",
            "-nan",
            "inf",
            "+inf",
            "-inf",
            "infinity",
            "-infinity",
        ]
        .contains(&lower.as_str())
        {
            return Err(format!(
                "`{s}`: {} is not a finite number (field {})",
                raw.trim(),
                text
            ));
        }
        let value = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
        Ok(Self { path, value })
    }

    /// The override of the field at `path` (written as for [`Override::parse`]) with
    /// `value`: a sweep's grid and list points are overrides too.
    pub fn new(path: &str, value: Value) -> Result<Self, String> {
        Ok(Self {
            path: split_path(path).map_err(|e| format!("`{path}`: {e}"))?,
            value,
        })
    }

    /// Apply to a JSON document: objects gain missing keys (so that a misspelt field
    /// is caught as unknown by validation), arrays are indexed by number.
    pub fn apply(&self, root: &mut Value) -> Result<()> {
        let mut node = root;
        for (i, seg) in self.path.iter().enumerate() {
            let here = self.path_text(i);
            node = match node {
                Value::Object(map) => map.entry(seg.clone()).or_insert(Value::Null),
                Value::Array(items) => {
                    let len = items.len();
                    let idx: usize = seg.parse().map_err(|_| {
                        anyhow!("--set {self}: `{here}` is a list, so `{seg}` must be an index")
                    })?;
                    items.get_mut(idx).ok_or_else(|| {
                        anyhow!("--set {self}: `{here}` has {len} entries, no index {idx}")
                    })?
                }
                Value::Null => {
                    // A missing intermediate object: create it.
                    *node = Value::Object(Default::default());
                    match node {
                        Value::Object(map) => map.entry(seg.clone()).or_insert(Value::Null),
                        _ => unreachable!("just made an object"),
                    }
                }
                _ => bail!("--set {self}: `{here}` is a value, not an object or a list"),
            };
        }
        *node = self.value.clone();
        Ok(())
    }
}

impl Override {
    /// The path as it was written (segments with dots in quotes).
    fn path_text(&self, n: usize) -> String {
        self.path[..n]
            .iter()
            .map(|s| {
                if s.contains('.') {
                    format!("\"{s}\"")
                } else {
                    s.clone()
                }
            })
            .collect::<Vec<_>>()
            .join(".")
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.path_text(self.path.len()), self.value)
    }
}

/// Read `file` as JSON (up to the input size limit), apply the overrides and deserialise
/// it as `T`.
pub fn load_json<T: DeserializeOwned>(file: &Path, overrides: &[Override]) -> Result<T> {
    let text = read_input(file)?;
    parse_json(&file.display().to_string(), &text, overrides)
}

/// Parse `text` (from the source called `name`) as JSON, apply the overrides and
/// deserialise it as `T`.
pub fn parse_json<T: DeserializeOwned>(
    name: &str,
    text: &str,
    overrides: &[Override],
) -> Result<T> {
    parse_json_as(name, text, overrides, typed::<T>)
}

/// [`parse_json`] with `decode` turning the JSON document into the `T`.
pub fn parse_json_as<T>(
    name: &str,
    text: &str,
    overrides: &[Override],
    decode: impl FnOnce(Value) -> Result<T, DocError>,
) -> Result<T> {
    let mut doc = document(text).map_err(|e| match e.field {
        Some(field) => anyhow!("{name}: {field}: {}", e.message),
        None => anyhow!("{name}: {}", e.message),
    })?;
    for o in overrides {
        o.apply(&mut doc).with_context(|| name.to_string())?;
    }
    decode(doc).map_err(|e| {
        let field = e.field.unwrap_or_else(|| "(top level)".to_string());
        anyhow!("{name}: {field}: {}", e.message)
    })
}

/// A document that is not a `T`: the field path where it goes wrong (none for
/// malformed JSON or a wrong top level) and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct DocError {
    /// Field path, e.g. `solver.pso.iterations`; an unknown field's path ends in its name.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// Parse `text` as a tuning config, naming the field inside `solver` and `objective` too.
///
/// serde reads an internally tagged enum (`"kind": ...`) through a buffer, so the path of
/// an error inside one stops at the enum (`solver`); this deserialises the tagged
/// object's fields one by one as their own types to find the field below it.
pub fn parse_tune(text: &str) -> Result<TuneSpec, DocError> {
    tune_spec(document(text)?)
}

/// A JSON document as a tuning config (see [`parse_tune`]).
pub fn tune_spec(doc: Value) -> Result<TuneSpec, DocError> {
    typed(doc.clone()).map_err(|e| {
        // The path stops at the enum, or at the enum plus an unknown field's name.
        let top = e.field.as_deref().and_then(|f| f.split('.').next());
        match top {
            Some(f @ ("solver" | "objective")) => inside_tagged(&doc[f], f).unwrap_or(e),
            _ => e,
        }
    })
}

/// The first field of the tagged object `v` (at `at`) that is not its own type.
fn inside_tagged(v: &Value, at: &str) -> Option<DocError> {
    fn probe<T: DeserializeOwned>(v: &Value, at: String) -> Option<DocError> {
        typed::<T>(v.clone()).err().map(|e| DocError {
            field: Some(e.field.map_or(at.clone(), |f| format!("{at}.{f}"))),
            message: e.message,
        })
    }
    /// The probe of one field, for the solver registry's field types.
    struct Probe<'a>(&'a Value, String);
    impl FieldType for Probe<'_> {
        type Out = Option<DocError>;
        fn of<T: DeserializeOwned>(self) -> Option<DocError> {
            probe::<T>(self.0, self.1)
        }
    }
    v.as_object()?.iter().find_map(|(key, value)| {
        let here = format!("{at}.{key}");
        match (at, key.as_str()) {
            ("solver", _) => SolverSettings::with_field_type(key, Probe(value, here)).flatten(),
            ("objective", "method") => probe::<usize>(value, here),
            ("objective", "scenario") => probe::<ScenarioSpec>(value, here),
            ("objective", "weights") => probe::<Weights>(value, here),
            ("objective", "max_step_wn") => probe::<Option<f64>>(value, here),
            _ => None,
        }
    })
}

/// `text` as a JSON document: well-formed, and no object repeating a key (refused with
/// the key's path: serde_json would keep the last one silently).
fn document(text: &str) -> Result<Value, DocError> {
    let doc = serde_json::from_str(text).map_err(|e| DocError {
        field: None,
        message: format!(
            "malformed JSON at line {}, column {}: {}",
            e.line(),
            e.column(),
            strip_position(&e.to_string())
        ),
    })?;
    match first_duplicate(text) {
        Some(d) => Err(DocError {
            field: Some(d.path),
            message: format!(
                "the key appears twice in one object (again at line {}, column {}); a key may \
                 be given once",
                d.line, d.column
            ),
        }),
        None => Ok(doc),
    }
}

fn typed<T: DeserializeOwned>(doc: Value) -> Result<T, DocError> {
    serde_path_to_error::deserialize(doc).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().to_string();
        let mut field = (path != ".").then_some(path);
        // serde names an unknown field in the message only; put it in the path too.
        if let Some(name) = message
            .strip_prefix("unknown field `")
            .and_then(|m| m.split('`').next())
        {
            field = Some(match field {
                Some(p) if !p.ends_with(name) => format!("{p}.{name}"),
                Some(p) => p,
                None => name.to_string(),
            });
        }
        DocError { field, message }
    })
}

/// serde_json appends " at line L column C", which is meaningless for a document
/// rebuilt from `--set` overrides; the caller adds its own position where it has one.
fn strip_position(msg: &str) -> &str {
    msg.rfind(" at line ").map_or(msg, |i| &msg[..i])
}

/// Load and validate a scenario config, or the scenario of a tuned differentiator record
/// with its tuned parameters (and, with `reference`, the reference ones beside them); for a
/// record, the `--set` paths are those of its scenario.
pub fn load_scenario(file: &Path, overrides: &[Override], reference: bool) -> Result<Scenario> {
    let name = file.display().to_string();
    let text = read_input(file)?;
    // A record stands for its scenario; the overrides apply to that scenario.
    let doc: Value = parse_json(&name, &text, &[])?;
    let mut scenario = if doc.get("tuned").is_some() && doc.get("config").is_some() {
        let record: TunedRecord = parse_json(&name, &text, &[])?;
        scenario_of_record(&record, reference)
            .map_err(|m| anyhow!("{name}: config.objective: {m}"))?
    } else {
        doc
    };
    for o in overrides {
        o.apply(&mut scenario).with_context(|| name.clone())?;
    }
    let mut spec: ScenarioSpec = typed(scenario).map_err(|e| {
        let field = e.field.unwrap_or_else(|| "(top level)".to_string());
        anyhow!("{name}: {field}: {}", e.message)
    })?;
    crate::records::attach_scenario(&mut spec, &crate::records::base_of(file), &name)?;
    spec.validate()
        .map_err(|p| invalid(&file.display().to_string(), &p))
}

/// The scenario of a tuned differentiator record as a document: its tuned method (labelled
/// `<label> tuned`) with every tuned parameter set, then with `reference` the method as the
/// config gives it (`<label> ref`, with the paper's figures if it has them).
fn scenario_of_record(r: &TunedRecord, reference: bool) -> Result<Value, String> {
    let ObjectiveSpec::Differentiator {
        scenario, method, ..
    } = &r.config.objective
    else {
        return Err(
            "this record tunes a controller: `sond simulate` and `sond eval` run it".to_string(),
        );
    };
    let mut spec = scenario.clone();
    let Some(entry) = spec.methods.get(*method).cloned() else {
        return Err(format!("method {method} is not in the scenario"));
    };
    let mut tuned = entry.clone();
    for (name, v) in &r.tuned.parameters {
        if !tuned.method.set(name, *v) {
            return Err(format!(
                "the tuned parameter `{name}` is not one of {}",
                tuned.method.kind()
            ));
        }
    }
    let base = entry
        .label
        .clone()
        .unwrap_or_else(|| entry.method.name().to_string());
    tuned.label = Some(format!("{base} tuned"));
    tuned.paper = None;
    let mut methods = vec![tuned];
    if reference {
        methods.push(MethodSpec {
            label: Some(format!("{base} ref")),
            ..entry
        });
    }
    spec.methods = methods;
    spec.name = format!("{} (tuned record {})", spec.name, r.name);
    serde_json::to_value(&spec).map_err(|e| e.to_string())
}

/// The error for a config that parsed but breaks rules: every problem, one a line.
pub fn invalid(name: &str, problems: &Problems) -> anyhow::Error {
    let list: Vec<String> = problems.0.iter().map(|p| format!("  - {p}")).collect();
    anyhow!(
        "{name}: invalid config ({} problem{}):\n{}",
        list.len(),
        if list.len() == 1 { "" } else { "s" },
        list.join("\n")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        #[allow(dead_code)]
        inner: Inner,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        #[allow(dead_code)]
        n: u32,
    }

    fn parse_document<T: DeserializeOwned>(text: &str) -> Result<T, DocError> {
        typed(document(text)?)
    }

    #[test]
    fn paths_split_at_dots_outside_quotes() {
        let seg = |p: &str| split_path(p);
        assert_eq!(seg("a.b.0").unwrap(), ["a", "b", "0"]);
        assert_eq!(
            seg(r#"tuned.parameters."controller.law.k11""#).unwrap(),
            ["tuned", "parameters", "controller.law.k11"]
        );
        assert_eq!(seg(r#""a.b".c"#).unwrap(), ["a.b", "c"]);
        // indices as the error messages write them
        assert_eq!(
            seg("methods[5].method.a").unwrap(),
            seg("methods.5.method.a").unwrap()
        );
        assert_eq!(seg("a[0][12].b").unwrap(), ["a", "0", "12", "b"]);
        assert_eq!(seg("a[3]").unwrap(), ["a", "3"]);
        for bad in [
            "[0]",
            "a.[0]",
            "a[]",
            "a[x]",
            "a[1",
            "a[0]b",
            "a[-1]",
            "a..b",
            ".a",
            "a.",
            r#"a."b"#,
            r#"a."b"c"#,
            r#"a.b"c""#,
            r#"a."""#,
        ] {
            assert!(seg(bad).is_err(), "{bad}");
        }
        // written back as it was read
        let o = Override::parse(r#"tuned.parameters."controller.law.k11"=3"#).unwrap();
        assert_eq!(o.to_string(), r#"tuned.parameters."controller.law.k11"=3"#);
        let mut doc = serde_json::json!({"tuned": {"parameters": {"controller.law.k11": 1.0}}});
        o.apply(&mut doc).unwrap();
        assert_eq!(doc["tuned"]["parameters"]["controller.law.k11"], 3);
    }

    #[test]
    fn document_errors_name_the_field() {
        let e = parse_document::<Outer>(r#"{"inner": {"n": "x"}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("inner.n"));
        let e = parse_document::<Outer>(r#"{"inner": {"n": 1, "m": 2}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("inner.m"), "{e:?}");
        let e = parse_document::<Outer>(r#"{"inner": {"n": 1}, "zz": 0}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("zz"), "{e:?}");
        let e = parse_document::<Outer>(r#"{"inner": {"n": 1"#).unwrap_err();
        assert_eq!(e.field, None);
        assert!(
            e.message.starts_with("malformed JSON at line 1"),
            "{}",
            e.message
        );
        assert!(parse_document::<Outer>(r#"{"inner": {"n": 1}}"#).is_ok());
    }

    #[test]
    fn a_repeated_key_is_refused_with_its_path_for_every_reader() {
        let e = parse_document::<Outer>(r#"{"inner": {"n": 1, "n": 2}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("inner.n"));
        assert!(e.message.contains("appears twice"), "{}", e.message);
        // the tuning config parser (the server's POST body) and parse_json (every command)
        let text = include_str!("../../../configs/tune/sond_paper_case1.json")
            .replace(r#""itae": 1.0"#, r#""itae": 1.0, "itae": 0.0"#);
        let e = parse_tune(&text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("objective.weights.itae"));
        let e = parse_json::<TuneSpec>("case1.json", &text, &[]).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.starts_with("case1.json: objective.weights.itae: the key appears twice"),
            "{msg}"
        );
    }

    #[test]
    fn tune_config_errors_name_the_field_inside_tagged_enums() {
        let good: Value =
            serde_json::from_str(include_str!("../../../configs/tune/sond_paper_case1.json"))
                .unwrap();
        let field = |path: &[&str], value: Value| {
            let mut doc = good.clone();
            let mut node = &mut doc;
            for p in &path[..path.len() - 1] {
                node = &mut node[*p];
            }
            node[path[path.len() - 1]] = value;
            parse_tune(&doc.to_string()).unwrap_err().field
        };
        let at = |s: &str| Some(s.to_string());
        assert!(parse_tune(&good.to_string()).is_ok());
        assert_eq!(
            field(&["solver", "pso", "iterations"], (-3).into()),
            at("solver.pso.iterations")
        );
        assert_eq!(
            field(&["solver", "polish", "sd_tolerance"], "x".into()),
            at("solver.polish.sd_tolerance")
        );
        assert_eq!(
            field(&["solver", "pso", "bogus"], 1.into()),
            at("solver.pso.bogus")
        );
        assert_eq!(field(&["solver", "bogus"], 1.into()), at("solver.bogus"));
        // every registered stage's settings, found through the registry (compass is
        // named nowhere in this crate)
        let mut compass = good.clone();
        compass["solver"] = serde_json::json!({"kind": "compass", "compass": {"min_step": "x"}});
        assert_eq!(
            parse_tune(&compass.to_string()).unwrap_err().field,
            at("solver.compass.min_step")
        );
        compass["solver"]["compass"] = serde_json::json!({"iterations": 10});
        assert!(parse_tune(&compass.to_string()).is_ok());
        let mut starts = good.clone();
        starts["solver"] = serde_json::json!({"kind": "multistart_nm", "starts": -2});
        assert_eq!(
            parse_tune(&starts.to_string()).unwrap_err().field,
            at("solver.starts")
        );
        assert_eq!(
            field(&["objective", "method"], "first".into()),
            at("objective.method")
        );
        assert_eq!(
            field(&["objective", "weights", "itae"], "1".into()),
            at("objective.weights.itae")
        );
        assert_eq!(
            field(&["objective", "scenario", "step"], "fast".into()),
            at("objective.scenario.step")
        );
        assert_eq!(field(&["seed"], (-1).into()), at("seed"));
    }
}
