//! Shard manifests and their merge: the manifests found in the given directories must be
//! every shard of one sweep, once each, and every record they list must be there and be
//! the one the shard wrote; the summary (every job by index, with its figures) and the
//! front are then the same whatever the sharding was.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use tune::{Termination, TunedRecord};

use super::front::{front, place, FrontPoint, FrontScale, Placement};
use super::spec::FrontSpec;
use super::Shard;
use crate::config::parse_json;
use crate::fsutil::read_input;

/// The manifest schema version this build writes and reads.
pub const MANIFEST_VERSION: u32 = 1;

/// What one shard ran: written as `<sweep>.shard-K-of-N.json` beside its records once
/// every job of the shard has ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Manifest schema version.
    pub schema_version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The sweep's hash (`Sweep::hash`): shards of one sweep carry the same.
    pub sweep_hash: String,
    /// Jobs in the whole sweep.
    pub jobs_total: usize,
    /// The shard, from 1.
    pub shard: usize,
    /// Shards of the sweep.
    pub shards: usize,
    /// The sweep's front, if it asks for one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<FrontSpec>,
    /// The jobs this shard ran, by index.
    pub jobs: Vec<ManifestJob>,
}

/// One job of a manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestJob {
    /// Index in the sweep (from 0).
    pub index: usize,
    /// Its name (`<sweep>-<index:03>`).
    pub name: String,
    /// The point's overrides: field path → value.
    pub overrides: BTreeMap<String, Value>,
    /// The record's file name, beside the manifest.
    pub record: String,
    /// The record's `config_hash` as written.
    pub record_hash: Option<String>,
}

/// The merged sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Summary schema version.
    pub schema_version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The sweep's hash.
    pub sweep_hash: String,
    /// Every job, by index.
    pub jobs: Vec<SummaryJob>,
    /// The two figures of the front, if the sweep names them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front_figures: Option<FrontSpec>,
    /// The non-dominated jobs (both figures minimised), by increasing x.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front: Option<Vec<FrontPoint>>,
    /// The scale each axis of the front is drawn and interpolated in.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front_scale: Option<FrontScale>,
    /// The records' reference point (the base scenario's own gains under each job's
    /// objective: the same figures in every record) placed against the front.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<Placement>,
    /// Why there is a front but no reference placed: the records' reference figures differ
    /// (the sweep changes the scenario, not only the objective) or are missing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_note: Option<String>,
}

/// One job of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryJob {
    /// Index in the sweep.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// The point's overrides.
    pub overrides: BTreeMap<String, Value>,
    /// The record's file name.
    pub record: String,
    /// Why its run ended.
    pub termination: Termination,
    /// The tuned set's cost.
    pub cost: Option<f64>,
    /// The reference set's cost under the same objective.
    pub reference_cost: Option<f64>,
    /// tuned / reference.
    pub cost_ratio: Option<f64>,
    /// The tuned set's figures (the record's `tuned.breakdown`).
    pub figures: BTreeMap<String, f64>,
    /// The free parameters' tuned values.
    pub parameters: BTreeMap<String, f64>,
}

/// The manifest files in `dir` (`*.shard-K-of-N.json`), sorted by name.
fn manifests_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry
            .with_context(|| format!("cannot read {}", dir.display()))?
            .path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.ends_with(".json") && name.contains(".shard-") && name.contains("-of-") {
            found.push(path);
        }
    }
    found.sort();
    Ok(found)
}

/// Merge the shard manifests found in `dirs` (and the records beside them) into a summary.
/// Refused, each by name: no manifest, manifests of different sweeps (or of one sweep
/// whose base or points changed between shards), a shard twice, a missing shard, a job
/// name twice, a job in the wrong shard, a listed record missing or not the one written.
pub fn merge(dirs: &[PathBuf]) -> Result<Summary> {
    let mut read: Vec<(PathBuf, Manifest)> = Vec::new();
    for dir in dirs {
        for path in manifests_in(dir)? {
            let name = path.display().to_string();
            let m: Manifest = parse_json(&name, &read_input(&path)?, &[])?;
            if m.schema_version != MANIFEST_VERSION {
                bail!(
                    "{name}: schema_version: {}: this build reads version {MANIFEST_VERSION}",
                    m.schema_version
                );
            }
            if m.jobs_total as u64 > sim::limits::MAX_SWEEP_JOBS || m.jobs.len() > m.jobs_total {
                bail!(
                    "{name}: jobs_total: {} jobs ({} listed): a sweep has at most {} jobs and a \
                     shard no more than its sweep",
                    m.jobs_total,
                    m.jobs.len(),
                    sim::limits::MAX_SWEEP_JOBS
                );
            }
            read.push((path, m));
        }
    }
    let Some((first_path, first)) = read.first().cloned() else {
        let list: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        bail!(
            "no shard manifest (<sweep>.shard-K-of-N.json) in {}: did `sond sweep run` finish \
             there?",
            list.join(", ")
        );
    };
    let mut by_shard: BTreeMap<usize, &Path> = BTreeMap::new();
    let mut by_name: BTreeMap<&str, &Path> = BTreeMap::new();
    let mut jobs: BTreeMap<usize, (&Path, &ManifestJob)> = BTreeMap::new();
    for (path, m) in &read {
        let same = m.sweep == first.sweep
            && m.sweep_hash == first.sweep_hash
            && m.shards == first.shards
            && m.jobs_total == first.jobs_total
            && m.front == first.front;
        if !same {
            bail!(
                "{} and {} are not shards of one sweep (sweep `{}` hash {} in {} shards, and `{}` \
                 hash {} in {} shards): a shard of another sweep, or the sweep config or its base \
                 changed between shards",
                first_path.display(),
                path.display(),
                first.sweep,
                short(&first.sweep_hash),
                first.shards,
                m.sweep,
                short(&m.sweep_hash),
                m.shards
            );
        }
        if let Some(other) = by_shard.insert(m.shard, path) {
            bail!(
                "shard {} of {} of sweep `{}` is given twice: {} and {}",
                m.shard,
                m.shards,
                m.sweep,
                other.display(),
                path.display()
            );
        }
        let shard = Shard::new(m.shard.wrapping_sub(1), m.shards)
            .map_err(|e| anyhow!("{}: shard: {e}", path.display()))?;
        for j in &m.jobs {
            if let Some(other) = by_name.insert(&j.name, path) {
                bail!(
                    "job {} is in two manifests: {} and {}",
                    j.name,
                    other.display(),
                    path.display()
                );
            }
            if j.index >= m.jobs_total || !shard.holds(j.index) {
                bail!(
                    "{}: job {} (index {}) is not one of {shard}'s jobs of {}",
                    path.display(),
                    j.name,
                    j.index,
                    m.jobs_total
                );
            }
            // a job's name and record file are its index's own, so that an index cannot be
            // paired with another job's record, nor a record read from outside the directory
            let own = format!("{}-{:03}", m.sweep, j.index);
            if j.name != own || j.record != format!("{own}.json") {
                bail!(
                    "{}: job index {} is named `{}` with record `{}`: a sweep's job {} is `{own}`, \
                     its record `{own}.json`",
                    path.display(),
                    j.index,
                    j.name,
                    j.record,
                    j.index
                );
            }
            if jobs.insert(j.index, (path.as_path(), j)).is_some() {
                bail!("{}: job index {} twice", path.display(), j.index);
            }
        }
    }
    let missing: Vec<String> = (1..=first.shards)
        .filter(|k| !by_shard.contains_key(k))
        .map(|k| {
            Shard {
                index: k - 1,
                count: first.shards,
            }
            .manifest_name(&first.sweep)
        })
        .collect();
    if !missing.is_empty() {
        bail!(
            "sweep `{}`: {} of its {} shards missing: {} (not in {})",
            first.sweep,
            missing.len(),
            first.shards,
            missing.join(", "),
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if jobs.len() != first.jobs_total {
        let absent: Vec<String> = (0..first.jobs_total)
            .filter(|i| !jobs.contains_key(i))
            .map(|i| format!("{}-{i:03}", first.sweep))
            .collect();
        bail!(
            "sweep `{}`: its manifests list {} of its {} jobs; absent: {}",
            first.sweep,
            jobs.len(),
            first.jobs_total,
            absent.join(", ")
        );
    }
    let mut summary_jobs = Vec::with_capacity(jobs.len());
    let mut references = Vec::with_capacity(jobs.len());
    for (manifest, j) in jobs.values() {
        let dir = manifest.parent().unwrap_or(Path::new("."));
        let path = dir.join(&j.record);
        if !path.exists() {
            bail!(
                "{}: job {}'s record {} is missing",
                manifest.display(),
                j.name,
                path.display()
            );
        }
        let name = path.display().to_string();
        let r: TunedRecord = parse_json(&name, &read_input(&path)?, &[])?;
        if r.config_hash != j.record_hash || r.name != j.name {
            bail!(
                "{name}: not the record {} wrote for job {} (another config or name: rerun that \
                 shard)",
                manifest.display(),
                j.name
            );
        }
        summary_jobs.push(summary_job(j, &r));
        references.push((j.name.clone(), r.reference.breakdown));
    }
    let (mut front_scale, mut reference, mut reference_note) = (None, None, None);
    let front = match &first.front {
        None => None,
        Some(f) => {
            let points = front(f, &summary_jobs)?;
            let scale = FrontScale::of(&points);
            match shared_reference(f, &references) {
                Ok((x, y)) => reference = Some(place(&points, scale, x, y)),
                Err(why) => reference_note = Some(why),
            }
            front_scale = Some(scale);
            Some(points)
        }
    };
    Ok(Summary {
        schema_version: 1,
        sweep: first.sweep.clone(),
        sweep_hash: first.sweep_hash.clone(),
        jobs: summary_jobs,
        front_figures: first.front.clone(),
        front,
        front_scale,
        reference,
        reference_note,
    })
}

/// The reference's (x, y): the same in every record (bit for bit: the same scenario and
/// gains, whatever each job's weights), else why not.
fn shared_reference(
    f: &FrontSpec,
    references: &[(String, BTreeMap<String, f64>)],
) -> Result<(f64, f64), String> {
    let mut shared: Option<(&str, f64, f64)> = None;
    for (name, figures) in references {
        let (Some(&x), Some(&y)) = (figures.get(&f.x), figures.get(&f.y)) else {
            return Err(format!(
                "the reference is not placed: job {name}'s record has no reference `{}` and \
                 `{}` (its reference run failed?)",
                f.x, f.y
            ));
        };
        match shared {
            None => shared = Some((name, x, y)),
            Some((first, x0, y0)) if x.to_bits() != x0.to_bits() || y.to_bits() != y0.to_bits() => {
                return Err(format!(
                    "the reference is not placed: the records' reference figures differ ({first}: \
                     {} {x0:e}, {} {y0:e}; {name}: {x:e}, {y:e}), so the sweep changes the \
                     scenario the reference runs in, not only the objective",
                    f.x, f.y
                ));
            }
            Some(_) => {}
        }
    }
    shared
        .map(|(_, x, y)| (x, y))
        .ok_or_else(|| "the reference is not placed: no record".to_string())
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

fn summary_job(j: &ManifestJob, r: &TunedRecord) -> SummaryJob {
    let parameters = r
        .tuned
        .parameters
        .iter()
        .filter(|(k, _)| r.config.free.iter().any(|p| &p.name == *k))
        .map(|(k, v)| (k.clone(), *v))
        .collect();
    SummaryJob {
        index: j.index,
        name: j.name.clone(),
        overrides: j.overrides.clone(),
        record: j.record.clone(),
        termination: r.termination,
        cost: r.tuned.cost,
        reference_cost: r.reference.cost,
        cost_ratio: r.cost_ratio,
        figures: r.tuned.breakdown.clone(),
        parameters,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refs(v: &[(&str, f64, f64)]) -> Vec<(String, BTreeMap<String, f64>)> {
        v.iter()
            .map(|&(n, x, y)| {
                (
                    n.to_string(),
                    [("a".to_string(), x), ("b".to_string(), y)].into(),
                )
            })
            .collect()
    }

    #[test]
    fn the_reference_is_placed_only_when_every_record_has_the_same() {
        let f = FrontSpec {
            x: "a".into(),
            y: "b".into(),
        };
        let same = refs(&[("s-000", 1.0, 2.0), ("s-001", 1.0, 2.0)]);
        assert_eq!(shared_reference(&f, &same), Ok((1.0, 2.0)));
        // one bit apart is another scenario
        let apart = refs(&[("s-000", 1.0, 2.0), ("s-001", 1.0, 2.0f64.next_up())]);
        let e = shared_reference(&f, &apart).unwrap_err();
        assert!(e.contains("differ") && e.contains("s-001"), "{e}");
        let missing = vec![("s-000".to_string(), BTreeMap::new())];
        let e = shared_reference(&f, &missing).unwrap_err();
        assert!(e.contains("s-000") && e.contains("no reference"), "{e}");
    }
}
