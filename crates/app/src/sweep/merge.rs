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

/// A job on the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontPoint {
    /// Its index in the sweep.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Its x figure.
    pub x: f64,
    /// Its y figure.
    pub y: f64,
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
    }
    let front = match &first.front {
        None => None,
        Some(f) => Some(front(f, &summary_jobs)?),
    };
    Ok(Summary {
        schema_version: 1,
        sweep: first.sweep.clone(),
        sweep_hash: first.sweep_hash.clone(),
        jobs: summary_jobs,
        front_figures: first.front.clone(),
        front,
    })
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

/// The jobs no other job dominates in (x, y), both minimised, by increasing x (then index);
/// a job without both figures is refused by name, one that failed (no cost) is left out.
fn front(f: &FrontSpec, jobs: &[SummaryJob]) -> Result<Vec<FrontPoint>> {
    let mut pts = Vec::new();
    for j in jobs.iter().filter(|j| j.cost.is_some()) {
        let get = |k: &str| {
            j.figures.get(k).copied().ok_or_else(|| {
                anyhow!(
                    "front: job {} has no figure `{k}`; its record has {}",
                    j.name,
                    j.figures.keys().cloned().collect::<Vec<_>>().join(", ")
                )
            })
        };
        pts.push(FrontPoint {
            index: j.index,
            name: j.name.clone(),
            x: get(&f.x)?,
            y: get(&f.y)?,
        });
    }
    let dominated = |p: &FrontPoint| {
        pts.iter()
            .any(|q| q.x <= p.x && q.y <= p.y && (q.x < p.x || q.y < p.y))
    };
    let mut front: Vec<FrontPoint> = pts.iter().filter(|p| !dominated(p)).cloned().collect();
    front.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.index.cmp(&b.index)));
    Ok(front)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(index: usize, x: f64, y: f64) -> SummaryJob {
        SummaryJob {
            index,
            name: format!("s-{index:03}"),
            overrides: BTreeMap::new(),
            record: String::new(),
            termination: Termination::Iterations,
            cost: Some(1.0),
            reference_cost: None,
            cost_ratio: None,
            figures: [("a".to_string(), x), ("b".to_string(), y)].into(),
            parameters: BTreeMap::new(),
        }
    }

    #[test]
    fn the_front_is_the_non_dominated_set() {
        let f = FrontSpec {
            x: "a".into(),
            y: "b".into(),
        };
        // 1 dominates 3 (less of both), 2 and 4 tie and stay, 0 is dominated by 1 in x alone
        let jobs = [
            job(0, 2.0, 1.0),
            job(1, 1.0, 1.0),
            job(2, 0.5, 3.0),
            job(3, 1.5, 2.0),
            job(4, 0.5, 3.0),
        ];
        let names: Vec<usize> = front(&f, &jobs).unwrap().iter().map(|p| p.index).collect();
        assert_eq!(names, [2, 4, 1]);
        let e = front(
            &FrontSpec {
                x: "a".into(),
                y: "zz".into(),
            },
            &jobs,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no figure `zz`"), "{e}");
    }
}
