//! A structural check of a JSON document against one of our schemas that lists every
//! problem (serde stops at the first): types, unknown fields, missing fields, enum
//! values, integer ranges. It reads the subset of JSON Schema that schemars emits for
//! our types: `$ref` to `$defs`, `type`, `properties`, `required`,
//! `additionalProperties: false`, `items`, `oneOf`/`anyOf` (a tagged enum picks its
//! branch by the `kind` constant, or without `kind` the one branch that does not require
//! it: a plant's default kind), `const`, `enum`, `minimum`, `maximum`.
//! Paths are written as in the semantic problems: `methods[0].method.a`.

use serde_json::Value;
use sim::spec::Problem;

/// Every structural problem of `doc` under `schema`.
pub fn check(schema: &Value, doc: &Value) -> Vec<Problem> {
    let mut out = Vec::new();
    walk(schema, schema, doc, "", &mut out);
    out
}

fn join(path: &str, field: &str) -> String {
    if path.is_empty() {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

fn at(path: &str) -> String {
    if path.is_empty() {
        "(top level)".into()
    } else {
        path.to_string()
    }
}

fn type_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_i64() || n.is_u64() => "integer",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

fn type_matches(want: &str, v: &Value) -> bool {
    let got = type_of(v);
    got == want || (want == "number" && got == "integer")
}

fn resolve<'a>(root: &'a Value, reference: &str) -> Option<&'a Value> {
    let pointer = reference.strip_prefix('#')?;
    root.pointer(pointer)
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s
    }
}

/// The `kind` constant a tagged-enum branch requires, if any.
fn branch_tag<'a>(root: &'a Value, branch: &'a Value) -> Option<&'a Value> {
    let b = match branch.get("$ref").and_then(Value::as_str) {
        Some(r) => resolve(root, r)?,
        None => branch,
    };
    let kind = b.get("properties")?.get("kind")?;
    kind.get("const").or_else(|| {
        kind.get("enum")
            .and_then(|e| e.as_array())
            .filter(|e| e.len() == 1)
            .map(|e| &e[0])
    })
}

/// The one branch of a tagged enum whose `kind` may be left out (its default), if any.
fn optional_tag<'a>(root: &'a Value, branches: &'a [Value]) -> Option<&'a Value> {
    let optional: Vec<&Value> = branches
        .iter()
        .filter(|b| {
            let b = match b.get("$ref").and_then(Value::as_str) {
                Some(r) => resolve(root, r),
                None => Some(*b),
            };
            b.and_then(|b| b.get("required"))
                .and_then(Value::as_array)
                .is_some_and(|r| !r.iter().any(|k| k == "kind"))
        })
        .collect();
    match optional[..] {
        [b] => Some(b),
        _ => None,
    }
}

fn walk(root: &Value, schema: &Value, v: &Value, path: &str, out: &mut Vec<Problem>) {
    let fail = |out: &mut Vec<Problem>, p: &str, m: String| {
        out.push(Problem {
            path: at(p),
            message: m,
        })
    };
    let Some(s) = schema.as_object() else {
        if schema == &Value::Bool(false) {
            fail(out, path, "not allowed here".into());
        }
        return;
    };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        match resolve(root, r) {
            Some(target) => walk(root, target, v, path, out),
            None => fail(out, path, format!("schema error: unresolved {r}")),
        }
    }
    if let Some(t) = s.get("type") {
        let wants: Vec<&str> = match t {
            Value::String(w) => vec![w.as_str()],
            Value::Array(ws) => ws.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        if !wants.is_empty() && !wants.iter().any(|w| type_matches(w, v)) {
            fail(
                out,
                path,
                format!(
                    "expected {}, found {} {}",
                    wants.join(" or "),
                    type_of(v),
                    short(v)
                ),
            );
            return;
        }
    }
    if let Some(c) = s.get("const") {
        if c != v {
            fail(out, path, format!("must be {c}, found {}", short(v)));
        }
    }
    if let Some(Value::Array(options)) = s.get("enum") {
        if !options.contains(v) {
            let list: Vec<String> = options.iter().map(|o| o.to_string()).collect();
            fail(
                out,
                path,
                format!("{} is not one of {}", short(v), list.join(", ")),
            );
        }
    }
    if let Some(x) = v.as_f64() {
        if let Some(min) = s.get("minimum").and_then(Value::as_f64) {
            if x < min {
                fail(out, path, format!("{x}: must be ≥ {min}"));
            }
        }
        if let Some(max) = s.get("maximum").and_then(Value::as_f64) {
            if x > max {
                fail(out, path, format!("{x}: must be ≤ {max}"));
            }
        }
    }
    if let Value::Object(map) = v {
        let props = s.get("properties").and_then(Value::as_object);
        if let Some(Value::Array(req)) = s.get("required") {
            for r in req.iter().filter_map(Value::as_str) {
                if !map.contains_key(r) {
                    fail(out, &join(path, r), "missing field (required)".into());
                }
            }
        }
        if let Some(props) = props {
            for (k, sub) in props {
                if let Some(x) = map.get(k) {
                    walk(root, sub, x, &join(path, k), out);
                }
            }
        }
        if s.get("additionalProperties") == Some(&Value::Bool(false)) {
            let known: Vec<&str> = props
                .map(|p| p.keys().map(String::as_str).collect())
                .unwrap_or_default();
            for k in map.keys() {
                if !known.contains(&k.as_str()) {
                    fail(
                        out,
                        &join(path, k),
                        format!(
                            "unknown field (deny_unknown_fields); expected one of: {}",
                            known.join(", ")
                        ),
                    );
                }
            }
        }
    }
    if let (Value::Array(items), Some(item)) = (v, s.get("items")) {
        for (i, x) in items.iter().enumerate() {
            walk(root, item, x, &format!("{path}[{i}]"), out);
        }
    }
    if let Some(Value::Array(all)) = s.get("allOf") {
        for b in all {
            walk(root, b, v, path, out);
        }
    }
    for key in ["oneOf", "anyOf"] {
        let Some(Value::Array(branches)) = s.get(key) else {
            continue;
        };
        // A tagged enum: the branch is the one whose `kind` matches.
        let tags: Vec<Option<&Value>> = branches.iter().map(|b| branch_tag(root, b)).collect();
        if let (Value::Object(map), true) = (v, tags.iter().all(Option::is_some)) {
            match map.get("kind") {
                // the one branch that does not require `kind` is the default (a plant)
                None => match optional_tag(root, branches) {
                    Some(b) => walk(root, b, v, path, out),
                    None => fail(
                        out,
                        &join(path, "kind"),
                        "missing field (required: it names the variant)".into(),
                    ),
                },
                Some(k) => match tags.iter().position(|t| *t == Some(k)) {
                    Some(i) => walk(root, &branches[i], v, path, out),
                    None => {
                        let list: Vec<String> =
                            tags.iter().flatten().map(|t| t.to_string()).collect();
                        fail(
                            out,
                            &join(path, "kind"),
                            format!("{} is not one of {}", short(k), list.join(", ")),
                        );
                    }
                },
            }
            continue;
        }
        // A choice of constants (a unit enum with documented variants): name them all.
        let consts: Vec<&Value> = branches
            .iter()
            .filter_map(|b| {
                let b = match b.get("$ref").and_then(Value::as_str) {
                    Some(r) => resolve(root, r)?,
                    None => b,
                };
                b.get("const").or_else(|| {
                    b.get("enum")
                        .and_then(Value::as_array)
                        .filter(|e| e.len() == 1)
                        .map(|e| &e[0])
                })
            })
            .collect();
        if consts.len() == branches.len() {
            if !consts.contains(&v) {
                let list: Vec<String> = consts.iter().map(|c| c.to_string()).collect();
                fail(
                    out,
                    path,
                    format!("{} is not one of {}", short(v), list.join(", ")),
                );
            }
            continue;
        }
        // Otherwise: fine if one branch fits, else the problems of the closest branch:
        // one whose type fits (`Option<T>` is `anyOf [T, null]`), with the fewest problems.
        let here = at(path);
        let mut best: Option<(bool, Vec<Problem>)> = None;
        for b in branches {
            let mut trial = Vec::new();
            walk(root, b, v, path, &mut trial);
            if trial.is_empty() {
                best = None;
                break;
            }
            let wrong_type = trial
                .iter()
                .any(|p| p.path == here && p.message.starts_with("expected "));
            let better = match &best {
                None => true,
                Some((bw, bp)) => (wrong_type, trial.len()) < (*bw, bp.len()),
            };
            if better {
                best = Some((wrong_type, trial));
            }
        }
        let best = best.map(|(_, p)| p);
        if let Some(p) = best {
            out.extend(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn paths(schema: &Value, doc: Value) -> Vec<String> {
        check(schema, &doc).into_iter().map(|p| p.path).collect()
    }

    /// An `Option<Struct>` (`anyOf [$ref, null]`) reports the struct's problems, not
    /// "expected null"; a tagged enum picks its branch by `kind`; a choice of constants
    /// names them all; every problem of a document is listed.
    #[test]
    fn options_tagged_enums_and_constants_report_the_right_branch() {
        let schema = json!({
            "type": "object",
            "additionalProperties": false,
            "required": ["m"],
            "properties": {
                "o": { "anyOf": [{ "$ref": "#/$defs/S" }, { "type": "null" }] },
                "m": { "oneOf": [
                    { "type": "object", "additionalProperties": false, "required": ["kind", "a"],
                      "properties": { "kind": { "const": "x" }, "a": { "type": "number" } } },
                    { "type": "object", "additionalProperties": false, "required": ["kind", "b"],
                      "properties": { "kind": { "const": "y" }, "b": { "type": "integer", "minimum": 0 } } }
                ]},
                "c": { "oneOf": [{ "const": "p" }, { "const": "q" }] },
                "l": { "type": "array", "items": { "type": "boolean" } }
            },
            "$defs": { "S": { "type": "object", "additionalProperties": false,
                              "properties": { "v": { "type": "number" } } } }
        });
        assert!(paths(&schema, json!({ "m": { "kind": "y", "b": 3 }, "o": null })).is_empty());
        let doc = json!({
            "o": { "v": "no", "w": 1 },
            "m": { "kind": "y", "b": -1, "a": 2 },
            "c": "r",
            "l": [true, 3],
            "z": 0
        });
        let mut got = paths(&schema, doc);
        got.sort();
        assert_eq!(got, ["c", "l[1]", "m.a", "m.b", "o.v", "o.w", "z"]);
        let p = check(&schema, &json!({ "m": { "kind": "w" }, "c": "r" }));
        let msg = |path: &str| &p.iter().find(|q| q.path == path).expect(path).message;
        assert!(msg("m.kind").contains("\"x\", \"y\""), "{}", msg("m.kind"));
        assert!(msg("c").contains("\"p\", \"q\""), "{}", msg("c"));
        assert_eq!(paths(&schema, json!({})), ["m"]);
    }

    /// A tagged enum whose default branch does not require `kind` (the plant): without
    /// `kind` that branch is checked; a branch that requires it still reports it missing.
    #[test]
    fn a_branch_without_a_required_kind_is_the_default() {
        let schema = json!({ "oneOf": [
            { "type": "object", "additionalProperties": false, "required": ["kind", "m"],
              "properties": { "kind": { "const": "x" }, "m": { "type": "number" } } },
            { "type": "object", "additionalProperties": false, "required": [],
              "properties": { "kind": { "const": "d", "default": "d" }, "a": { "type": "number" } } }
        ]});
        assert!(paths(&schema, json!({ "a": 1 })).is_empty());
        assert_eq!(paths(&schema, json!({ "b": 1 })), ["b"]);
        assert_eq!(paths(&schema, json!({ "kind": "x", "a": 1 })), ["m", "a"]);
        let strict = json!({ "oneOf": [schema["oneOf"][0].clone()] });
        assert_eq!(paths(&strict, json!({ "m": 1 })), ["kind"]);
    }
}
