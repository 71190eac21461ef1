//! The sweep config and its expansion into validated tuning jobs.
//!
//! Every point of a sweep is the base tuning config with overrides applied through the same
//! [`Override`] that `--set` uses, then parsed, its measured records attached and validated
//! as `sond tune` does; a point that breaks a rule is refused before any job runs, named by
//! where the sweep config says it (`grid[0].path`, `grid[1].values[2]`, `list[3]`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sim::limits::MAX_SWEEP_JOBS;
use tune::integrity::{canonical_text, sha256_hex, ConfigStamp};
use tune::{Job, TuneSpec};

use crate::config::{invalid, parse_json, tune_spec, DocError, Override};
use crate::fsutil::read_input;

/// The sweep config schema version this build reads.
pub const SCHEMA_VERSION: u32 = 1;

/// A sweep config: one tuning config (`base`) and the points at which it is tuned, either
/// a grid (every combination of the axes' values) or a list of points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Sweep config schema version (1).
    pub schema_version: u32,
    /// Short name: letters, digits, `_` and `-`; the jobs are `<name>-000`, `<name>-001`, …
    /// and the shard manifests `<name>.shard-K-of-N.json`.
    pub name: String,
    /// What the sweep is for.
    #[serde(default)]
    pub description: String,
    /// The tuning config every job starts from, relative to the sweep config's directory.
    pub base: String,
    /// Overrides applied to every job before its point's: field path → value, as `--set`
    /// takes them (e.g. a smaller solver budget).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub set: BTreeMap<String, Value>,
    /// Axes of a grid: the jobs are every combination of their values, the last axis
    /// varying fastest. Give `grid` or `list`, not both.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grid: Vec<Axis>,
    /// Points, each a map of field path → value. Give `grid` or `list`, not both.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub list: Vec<BTreeMap<String, Value>>,
    /// Two figures of the tuned records (names of `tuned.breakdown`: for a differentiator
    /// `itae`, `mse`, … and `lag`, `noise` when weighted; for a controller its closed-loop
    /// figures) whose non-dominated set `sond sweep merge` reports, both minimised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<FrontSpec>,
}

/// One axis of a grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Field path in the tuning config, as `--set` writes it (`objective.weights.itae`,
    /// `seed`, `objective.scenario.noise[0].amplitude`).
    pub path: String,
    /// The values the field takes (JSON: numbers, strings, objects…), at least one.
    pub values: Vec<Value>,
}

/// The two figures of a front, both minimised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrontSpec {
    /// The figure on the x axis.
    pub x: String,
    /// The figure on the y axis.
    pub y: String,
}

/// One job of a sweep: its place, name, overrides and its tuning config, validated once
/// (a validated [`Job`] holds its inputs, so only the one that runs is kept: [`SweepJob::job`]).
pub struct SweepJob {
    /// Index in expansion order (0-based).
    pub index: usize,
    /// `<sweep name>-<index:03>`: the record is `<name>.json`.
    pub name: String,
    /// The point's overrides (the common `set` not repeated), as (path, value).
    pub overrides: Vec<(String, Value)>,
    /// Its tuning config (measured records attached), valid.
    pub spec: TuneSpec,
    /// Its config hash (`tune::integrity::ConfigStamp`).
    pub hash: String,
}

/// A sweep config loaded and expanded: every job validated.
pub struct Sweep {
    /// The config as read.
    pub spec: SweepSpec,
    /// The base tuning config's path (relative to the working directory).
    pub base: PathBuf,
    /// SHA-256 over the sweep's name and every job's name and config hash: two shards of
    /// one sweep carry the same; a changed base, point or budget changes it.
    pub hash: String,
    /// The jobs, in expansion order.
    pub jobs: Vec<SweepJob>,
}

impl SweepJob {
    /// The job to run: its config validated again (it was when the sweep was loaded; the
    /// validated job holds its inputs, so it is built when it runs).
    pub fn job(&self) -> Result<Job> {
        self.spec
            .validate()
            .map_err(|p| invalid(&format!("sweep job {}", self.name), &p))
    }
}

/// Where a point's overrides come from, for messages.
#[derive(Clone, Copy)]
enum Origin {
    Set,
    Axis(usize, usize),
    List(usize),
    Point(usize),
}

/// Read, check and expand the sweep config `file`: every job is validated before this
/// returns; an error names the sweep file, where in it, and the base config's rule.
pub fn load(file: &Path) -> Result<Sweep> {
    let name = file.display().to_string();
    load_text(
        &name,
        &read_input(file)?,
        &[],
        &crate::records::base_of(file),
    )
}

/// [`load`] of the sweep config `text` (called `name` in messages) with `overrides` applied
/// to it (`sond validate --set`), its base relative to the directory `dir`.
pub fn load_text(name: &str, text: &str, overrides: &[Override], dir: &Path) -> Result<Sweep> {
    crate::kind::expect_kind(
        name,
        text,
        "sweep",
        "a sweep config names a tuning config (`base`) and the points to tune it at \
         (configs/sweeps/); `sond tune` runs a tuning config itself",
    )?;
    let spec: SweepSpec = parse_json(name, text, overrides)?;
    let count = check(&spec).map_err(|(field, rule)| anyhow!("{name}: {field}: {rule}"))?;
    let base = dir.join(&spec.base);
    let base_name = base.display().to_string();
    let base_text = read_input(&base).map_err(|e| anyhow!("{name}: base: {e:#}"))?;
    let doc: Value = parse_json(&base_name, &base_text, &[])?;
    let expand = Expand {
        sweep: name,
        base: &base,
        base_name: &base_name,
        doc: &doc,
    };
    let common: Vec<(String, Value)> = spec
        .set
        .iter()
        .map(|(p, v)| (p.clone(), v.clone()))
        .collect();
    expand.job("check", &common, &[], Origin::Set)?;
    let points = points(&spec, count);
    let mut jobs = Vec::with_capacity(points.len());
    for (index, overrides) in points.into_iter().enumerate() {
        let job_name = format!("{}-{index:03}", spec.name);
        let origin = if spec.grid.is_empty() {
            Origin::List(index)
        } else {
            Origin::Point(index)
        };
        let mut job_spec = match expand.job(&job_name, &common, &overrides, origin) {
            Ok(job) => job.spec,
            // Name the axis value at fault where the sweep config writes it, if one is bad
            // on its own; a value that is valid only with another axis's (a list and an
            // index into it) is judged with it, so only whole points are refused.
            Err(e) => return Err(culprit(&expand, &spec, &common, index).unwrap_or(e)),
        };
        let hash = ConfigStamp::of(&job_spec).hash;
        job_spec.description = described(&job_spec.description, &spec.name, &overrides);
        jobs.push(SweepJob {
            index,
            name: job_name,
            overrides,
            spec: job_spec,
            hash,
        });
    }
    // two points that tune the same config (a repeated list point, an axis that a later
    // axis's path overwrites) are one job twice: refused, naming both
    let mut seen: std::collections::HashMap<String, &str> = std::collections::HashMap::new();
    for j in &jobs {
        let mut same = j.spec.clone();
        same.name.clear();
        same.description.clear();
        if let Some(first) = seen.insert(ConfigStamp::of(&same).hash, &j.name) {
            return Err(anyhow!(
                "{name}: jobs {first} and {} tune the same config: a point repeated, or an \
                 axis whose path another axis overwrites",
                j.name
            ));
        }
    }
    let hash = {
        let list: Vec<Value> = jobs
            .iter()
            .map(|j| serde_json::json!([j.name, j.hash]))
            .collect();
        sha256_hex(
            canonical_text(&serde_json::json!({"sweep": spec.name, "jobs": list})).as_bytes(),
        )
    };
    Ok(Sweep {
        spec,
        base,
        hash,
        jobs,
    })
}

/// The rules of a sweep config on its own; the number of jobs it expands to. An error is
/// (field, rule).
fn check(spec: &SweepSpec) -> Result<usize, (String, String)> {
    let fail = |f: &str, r: String| Err((f.to_string(), r));
    if spec.schema_version != SCHEMA_VERSION {
        return fail(
            "schema_version",
            format!(
                "{}: this build reads version {SCHEMA_VERSION}",
                spec.schema_version
            ),
        );
    }
    if spec.name.is_empty()
        || !spec
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return fail(
            "name",
            format!(
                "`{}`: must be non-empty and use only letters, digits, `_` and `-` (it names the \
                 output files)",
                spec.name
            ),
        );
    }
    match (spec.grid.is_empty(), spec.list.is_empty()) {
        (true, true) => return fail("grid", "give a `grid` or a `list` of points".into()),
        (false, false) => return fail("list", "give a `grid` or a `list`, not both".into()),
        _ => {}
    }
    for (i, a) in spec.grid.iter().enumerate() {
        if a.values.is_empty() {
            return fail(
                &format!("grid[{i}].values"),
                "needs at least one value".into(),
            );
        }
        if let Some(j) = spec.grid[..i].iter().position(|b| b.path == a.path) {
            return fail(
                &format!("grid[{i}].path"),
                format!("`{}` is already grid[{j}]'s path", a.path),
            );
        }
    }
    if let Some(i) = spec.list.iter().position(BTreeMap::is_empty) {
        return fail(
            &format!("list[{i}]"),
            "a point sets at least one field".into(),
        );
    }
    // the job count in f64 (a product of lengths cannot overflow it), bounded before
    // anything is expanded
    let count = if spec.grid.is_empty() {
        spec.list.len() as f64
    } else {
        spec.grid.iter().map(|a| a.values.len() as f64).product()
    };
    if count > MAX_SWEEP_JOBS as f64 {
        let field = if spec.grid.is_empty() { "list" } else { "grid" };
        return fail(
            field,
            format!(
                "{} jobs, over the limit of {MAX_SWEEP_JOBS} jobs in one sweep",
                sim::limits::figure(count)
            ),
        );
    }
    if let Some(f) = &spec.front {
        if f.x == f.y {
            return fail("front.y", format!("`{}` is the x figure too", f.y));
        }
    }
    Ok(count as usize)
}

/// The points in expansion order: the list as given, or the grid's combinations with the
/// last axis fastest.
fn points(spec: &SweepSpec, count: usize) -> Vec<Vec<(String, Value)>> {
    if spec.grid.is_empty() {
        return spec
            .list
            .iter()
            .map(|p| p.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
            .collect();
    }
    (0..count)
        .map(|mut i| {
            let mut point = Vec::with_capacity(spec.grid.len());
            for a in spec.grid.iter().rev() {
                let n = a.values.len();
                point.push((a.path.clone(), a.values[i % n].clone()));
                i /= n;
            }
            point.reverse();
            point
        })
        .collect()
}

/// The error of the first axis value of grid point `index` that is bad on its own (with
/// the common overrides only), named `grid[i].path` or `grid[i].values[j]`; `None` if each
/// is valid alone (or the sweep is a list).
fn culprit(
    expand: &Expand<'_>,
    spec: &SweepSpec,
    common: &[(String, Value)],
    index: usize,
) -> Option<anyhow::Error> {
    // the point's value index on each axis, the last axis fastest (as `points`)
    let mut rest = index;
    let mut at = vec![0; spec.grid.len()];
    for (i, a) in spec.grid.iter().enumerate().rev() {
        at[i] = rest % a.values.len();
        rest /= a.values.len();
    }
    spec.grid
        .iter()
        .zip(at)
        .enumerate()
        .find_map(|(i, (axis, j))| {
            let one = [(axis.path.clone(), axis.values[j].clone())];
            expand.job("check", common, &one, Origin::Axis(i, j)).err()
        })
}

/// A job's description: the base's, and the point it tunes at.
fn described(base: &str, sweep: &str, overrides: &[(String, Value)]) -> String {
    let point: Vec<String> = overrides.iter().map(|(p, v)| format!("{p}={v}")).collect();
    format!("{base} [sweep {sweep}: {}]", point.join(", "))
}

struct Expand<'a> {
    sweep: &'a str,
    base: &'a Path,
    base_name: &'a str,
    doc: &'a Value,
}

impl Expand<'_> {
    /// The base with `common` and then `point` applied, parsed, attached and validated,
    /// named `name`; an error says where in the sweep config the point comes from.
    fn job(
        &self,
        name: &str,
        common: &[(String, Value)],
        point: &[(String, Value)],
        origin: Origin,
    ) -> Result<Job> {
        let base_name = self.base_name;
        let at = |path_fault: bool| -> String {
            match origin {
                Origin::Set => "set".to_string(),
                Origin::Axis(i, _) if path_fault => format!("grid[{i}].path"),
                Origin::Axis(i, j) => format!("grid[{i}].values[{j}]"),
                Origin::List(k) => format!("list[{k}]"),
                Origin::Point(k) => format!("job {name} (grid point {k})"),
            }
        };
        let mut doc = self.doc.clone();
        let tagged = common
            .iter()
            .map(|pv| (pv, None))
            .chain(point.iter().map(|pv| (pv, Some(()))));
        for ((path, value), in_point) in tagged {
            let origin = match in_point {
                None => format!("set.\"{path}\""),
                Some(()) => at(true),
            };
            let o = Override::new(path, value.clone())
                .map_err(|e| anyhow!("{}: {origin}: {e}", self.sweep))?;
            o.apply(&mut doc)
                .map_err(|e| anyhow!("{}: {origin}: {base_name}: {e:#}", self.sweep))?;
        }
        if let Some(v) = doc.as_object_mut() {
            v.insert("name".into(), Value::String(name.into()));
        }
        let mut spec = tune_spec(doc).map_err(|e: DocError| {
            let field = e.field.unwrap_or_else(|| "(top level)".into());
            let path_fault = e.message.starts_with("unknown field")
                && point.iter().chain(common).any(|(p, _)| field_is(p, &field));
            anyhow!(
                "{}: {}: {base_name}: {field}: {}",
                self.sweep,
                at(path_fault),
                e.message
            )
        })?;
        crate::records::attach_tune(&mut spec, &crate::records::base_of(self.base), base_name)
            .map_err(|e| anyhow!("{}: {}: {e:#}", self.sweep, at(false)))?;
        spec.validate().map_err(|p| {
            anyhow!(
                "{}: {}: {:#}",
                self.sweep,
                at(false),
                invalid(base_name, &p)
            )
        })
    }
}

/// Whether the error's field path is the override's path (written either way: dots or
/// `[N]`).
fn field_is(path: &str, field: &str) -> bool {
    let norm = |s: &str| s.replace('[', ".").replace([']', '"'], "");
    norm(path) == norm(field)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(grid: Vec<Axis>) -> SweepSpec {
        SweepSpec {
            schema_version: 1,
            name: "s".into(),
            description: String::new(),
            base: "b.json".into(),
            set: BTreeMap::new(),
            grid,
            list: Vec::new(),
            front: None,
        }
    }

    #[test]
    fn a_grid_expands_to_every_combination_last_axis_fastest() {
        let s = spec(vec![
            Axis {
                path: "a".into(),
                values: vec![1.into(), 2.into()],
            },
            Axis {
                path: "b".into(),
                values: vec!["x".into(), "y".into(), "z".into()],
            },
        ]);
        let n = check(&s).unwrap();
        assert_eq!(n, 6);
        let p = points(&s, n);
        let text: Vec<String> = p
            .iter()
            .map(|pt| {
                pt.iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        assert_eq!(
            text,
            [
                r#"a=1,b="x""#,
                r#"a=1,b="y""#,
                r#"a=1,b="z""#,
                r#"a=2,b="x""#,
                r#"a=2,b="y""#,
                r#"a=2,b="z""#
            ]
        );
    }

    #[test]
    fn the_rules_of_a_sweep_config_name_their_field() {
        let axis = |n: usize| Axis {
            path: "seed".into(),
            values: (0..n).map(|i| (i as u64).into()).collect(),
        };
        let field = |s: SweepSpec| check(&s).unwrap_err().0;
        assert_eq!(field(spec(vec![])), "grid");
        assert_eq!(field(spec(vec![axis(0)])), "grid[0].values");
        assert_eq!(field(spec(vec![axis(1), axis(1)])), "grid[1].path");
        assert_eq!(
            field(SweepSpec {
                name: "a b".into(),
                ..spec(vec![axis(1)])
            }),
            "name"
        );
        let mut both = spec(vec![axis(1)]);
        both.list.push([("seed".to_string(), 1.into())].into());
        assert_eq!(field(both), "list");
        // the job count is bounded before anything is expanded: 1000^3 jobs
        let big = Axis {
            path: "x".into(),
            values: vec![0.into(); 1000],
        };
        let e = check(&spec(vec![
            big.clone(),
            Axis {
                path: "y".into(),
                ..big.clone()
            },
            Axis {
                path: "z".into(),
                ..big
            },
        ]))
        .unwrap_err();
        assert_eq!(e.0, "grid");
        assert!(e.1.contains("1000000000 jobs"), "{}", e.1);
        let mut front = spec(vec![axis(1)]);
        front.front = Some(FrontSpec {
            x: "itae".into(),
            y: "itae".into(),
        });
        assert_eq!(field(front), "front.y");
    }
}
