//! The structural check of a JSON document against one of our schemas, listing every
//! problem (serde stops at the first). The JSON Schema semantics are the `jsonschema`
//! crate's; what stays ours is how its errors are told:
//! - paths in the syntax of `--set` and the semantic problems (`methods[0].method.a`,
//!   `(top level)`), messages in the words of the typed parse (`missing field`,
//!   `unknown field … expected one of: …`);
//! - a `oneOf`/`anyOf` that fails is replaced by the problems of the branch the user
//!   meant, read from the crate's per-branch errors: a tagged enum's branch is the one
//!   whose `kind` constant matches (or, without `kind`, the one branch that does not
//!   require it: a plant's default kind); a choice of constants names them all; otherwise
//!   (an `Option<T>`: `anyOf [T, null]`) the closest branch, one whose type fits, with the
//!   fewest problems;
//! - a value of the wrong type reports that alone, not also the constants it misses.

use jsonschema::error::{TypeKind, ValidationErrorKind};
use jsonschema::paths::{Location, LocationSegment};
use jsonschema::ValidationError;
use serde_json::Value;
use sim::spec::Problem;

/// Every structural problem of `doc` under `schema`.
pub fn check(schema: &Value, doc: &Value) -> Vec<Problem> {
    let validator = match jsonschema::validator_for(schema) {
        Ok(v) => v,
        Err(e) => {
            return vec![Problem {
                path: "(schema)".into(),
                message: format!("the schema does not compile: {e}"),
            }]
        }
    };
    let errors: Vec<ValidationError> = validator.iter_errors(doc).collect();
    let mut out = Vec::new();
    tell_all(schema, &errors, &mut out);
    out
}

/// `l` in our field-path syntax: `methods[0].method.a`, `(top level)` for the root.
fn field_path(l: &Location) -> String {
    let mut s = String::new();
    for seg in l.segments() {
        match seg {
            LocationSegment::Property(p) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(&p);
            }
            LocationSegment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    if s.is_empty() {
        "(top level)".into()
    } else {
        s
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

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s
    }
}

/// A number as the rules print it (`-4`, `0.5`).
fn figure(v: &Value) -> String {
    v.as_f64().map_or_else(|| short(v), |x| x.to_string())
}

fn listed(values: &[Value]) -> String {
    let list: Vec<String> = values.iter().map(Value::to_string).collect();
    list.join(", ")
}

/// The constants a `const` or `enum` error admits.
fn admitted(kind: &ValidationErrorKind) -> Option<Vec<Value>> {
    match kind {
        ValidationErrorKind::Constant { expected_value } => Some(vec![(**expected_value).clone()]),
        ValidationErrorKind::Enum { options } => options.as_array().cloned(),
        _ => None,
    }
}

/// The fields the object schema of an `additionalProperties` error names.
fn known_fields(root: &Value, keyword: &Location) -> Option<Vec<String>> {
    let object = keyword.as_str().strip_suffix("/additionalProperties")?;
    let props = root.pointer(object)?.get("properties")?.as_object()?;
    Some(props.keys().cloned().collect())
}

/// Every error of `errors` told as problems; a value of the wrong type reports that alone.
fn tell_all(root: &Value, errors: &[ValidationError], out: &mut Vec<Problem>) {
    let mistyped: Vec<&Location> = errors
        .iter()
        .filter(|e| matches!(e.kind(), ValidationErrorKind::Type { .. }))
        .map(ValidationError::instance_path)
        .collect();
    for e in errors {
        let is_type = matches!(e.kind(), ValidationErrorKind::Type { .. });
        if is_type || !mistyped.contains(&e.instance_path()) {
            tell(root, e, out);
        }
    }
}

fn tell(root: &Value, e: &ValidationError, out: &mut Vec<Problem>) {
    let at = e.instance_path();
    let v: &Value = e.instance();
    let mut push = |l: &Location, message: String| {
        out.push(Problem {
            path: field_path(l),
            message,
        })
    };
    match e.kind() {
        ValidationErrorKind::Type { kind } => {
            let wants: Vec<&str> = match kind {
                TypeKind::Single(t) => vec![t.as_str()],
                TypeKind::Multiple(ts) => ts.iter().map(|t| t.as_str()).collect(),
            };
            // `null` last, as schemars writes an `Option<T>`'s types
            let mut wants = wants;
            wants.sort_by_key(|t| *t == "null");
            let found = format!("found {} {}", type_of(v), short(v));
            push(at, format!("expected {}, {found}", wants.join(" or ")));
        }
        ValidationErrorKind::Constant { expected_value } => {
            push(at, format!("must be {expected_value}, found {}", short(v)))
        }
        ValidationErrorKind::Enum { options } => {
            let options = options.as_array().map_or_else(Vec::new, Clone::clone);
            push(
                at,
                format!("{} is not one of {}", short(v), listed(&options)),
            )
        }
        ValidationErrorKind::Minimum { limit } => {
            push(at, format!("{}: must be ≥ {}", figure(v), figure(limit)))
        }
        ValidationErrorKind::Maximum { limit } => {
            push(at, format!("{}: must be ≤ {}", figure(v), figure(limit)))
        }
        ValidationErrorKind::ExclusiveMinimum { limit } => {
            push(at, format!("{}: must be > {}", figure(v), figure(limit)))
        }
        ValidationErrorKind::ExclusiveMaximum { limit } => {
            push(at, format!("{}: must be < {}", figure(v), figure(limit)))
        }
        ValidationErrorKind::Required { property } => {
            let field = property
                .as_str()
                .map_or_else(|| property.to_string(), String::from);
            push(&at.join(field.as_str()), "missing field (required)".into())
        }
        ValidationErrorKind::AdditionalProperties { unexpected } => {
            let expected = known_fields(root, e.schema_path()).map_or_else(String::new, |k| {
                format!("; expected one of: {}", k.join(", "))
            });
            for k in unexpected {
                push(
                    &at.join(k.as_str()),
                    format!("unknown field (deny_unknown_fields){expected}"),
                );
            }
        }
        ValidationErrorKind::FalseSchema => push(at, "not allowed here".into()),
        ValidationErrorKind::AnyOf { context } | ValidationErrorKind::OneOfNotValid { context } => {
            out.extend(meant_branch(root, at, v, context))
        }
        // The crate's own words for the rest (array lengths, patterns, …).
        _ => push(at, e.to_string()),
    }
}

/// The problems of the branch of a failed `oneOf`/`anyOf` at `at` that the user meant,
/// from the crate's errors of every branch (`context`).
fn meant_branch(
    root: &Value,
    at: &Location,
    v: &Value,
    context: &[Vec<ValidationError<'static>>],
) -> Vec<Problem> {
    let told: Vec<Vec<Problem>> = context
        .iter()
        .map(|errors| {
            let mut o = Vec::new();
            tell_all(root, errors, &mut o);
            o
        })
        .collect();
    let problem = |l: &Location, message: String| {
        vec![Problem {
            path: field_path(l),
            message,
        }]
    };
    let only = |picked: Vec<usize>| match picked[..] {
        [i] => Some(i),
        _ => None,
    };
    // A tagged enum: the branch is the one whose `kind` constant the value's matches.
    let kind_at = at.join("kind");
    if let Value::Object(map) = v {
        match map.get("kind") {
            Some(k) => {
                // what each branch admits as `kind`, where it refuses this one
                let refused: Vec<Option<Vec<Value>>> = context
                    .iter()
                    .map(|errors| {
                        errors
                            .iter()
                            .filter(|x| x.instance_path() == &kind_at)
                            .find_map(|x| admitted(x.kind()))
                    })
                    .collect();
                if refused.iter().any(Option::is_some) {
                    let takers = (0..context.len()).filter(|i| refused[*i].is_none());
                    let takers: Vec<usize> = takers.collect();
                    if let Some(i) = only(takers.clone()) {
                        return told[i].clone();
                    }
                    if takers.is_empty() {
                        let tags: Vec<Value> = refused.into_iter().flatten().flatten().collect();
                        let list = listed(&tags);
                        return problem(&kind_at, format!("{} is not one of {list}", short(k)));
                    }
                }
            }
            None => {
                let requires: Vec<bool> = context
                    .iter()
                    .map(|errors| {
                        errors.iter().any(|x| {
                            x.instance_path() == at
                                && matches!(x.kind(), ValidationErrorKind::Required { property }
                                            if property == "kind")
                        })
                    })
                    .collect();
                if requires.iter().any(|r| *r) {
                    // the one branch that does not require `kind` is the default (a plant)
                    let optional: Vec<usize> =
                        (0..context.len()).filter(|i| !requires[*i]).collect();
                    if let Some(i) = only(optional.clone()) {
                        return told[i].clone();
                    }
                    if optional.is_empty() {
                        let why = "missing field (required: it names the variant)";
                        return problem(&kind_at, why.into());
                    }
                }
            }
        }
    }
    // A choice of constants (a unit enum with documented variants): name them all.
    let constants: Option<Vec<Vec<Value>>> = context
        .iter()
        .map(|errors| {
            let here = errors.iter().all(|x| x.instance_path() == at);
            here.then(|| errors.iter().find_map(|x| admitted(x.kind())))
                .flatten()
        })
        .collect();
    if let Some(constants) = constants {
        let list = listed(&constants.concat());
        return problem(at, format!("{} is not one of {list}", short(v)));
    }
    // Otherwise the closest branch: one whose type fits (`Option<T>` is `anyOf [T, null]`),
    // with the fewest problems.
    let wrong_type = |errors: &[ValidationError]| {
        errors.iter().any(|x| {
            x.instance_path() == at && matches!(x.kind(), ValidationErrorKind::Type { .. })
        })
    };
    (0..context.len())
        .min_by_key(|i| (wrong_type(&context[*i]), told[*i].len()))
        .map_or_else(Vec::new, |i| told[i].clone())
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

    /// Keywords the hand-written walk skipped are the crate's to check too (an array's
    /// length, in the crate's words); a value of the wrong type reports that alone, not
    /// also the constant it misses.
    #[test]
    fn array_lengths_are_checked_and_a_wrong_type_is_told_alone() {
        let schema = json!({ "type": "object", "properties": {
            "p": { "type": "array", "items": { "type": "array", "items": { "type": "number" },
                                               "minItems": 2, "maxItems": 2 } },
            "k": { "type": "string", "const": "x" }
        }});
        let p = check(&schema, &json!({ "p": [[0, 1], [1], [2, 3, 4]], "k": 5 }));
        let msg = |path: &str| {
            let at: Vec<&str> = p
                .iter()
                .filter(|q| q.path == path)
                .map(|q| q.message.as_str())
                .collect();
            assert_eq!(at.len(), 1, "{path}: {p:?}");
            at[0]
        };
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(msg("p[1]").contains("less than 2 items"), "{p:?}");
        assert!(msg("p[2]").contains("more than 2 items"), "{p:?}");
        assert_eq!(msg("k"), "expected string, found integer 5");
    }
}
