//! The measured records a config names (`"kind": "recorded"` noise), read and attached to
//! its spec before validation: the simulation crate reads no files, and neither does the
//! service (its jobs take the samples inline as a `trace`).
//!
//! A relative `file` is relative to the directory of the JSON file that names it; a tuned
//! record written elsewhere gets the path rewritten relative to its own directory
//! ([`rebase`]). The file's SHA-256 is checked against `sha256` when the config gives one
//! and is set otherwise, so a tuned record and a checkpoint say which bytes they ran on.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Component, Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use sha2::{Digest, Sha256};
use sim::noise::{Noise, TraceData};
use sim::record::{parse_csv, Record, RecordLimits};
use sim::signal::{RecordedSignal, Signal};
use sim::spec::ScenarioSpec;
use tune::spec::{ObjectiveSpec, TuneSpec};

/// The directory relative paths in `file` are relative to.
pub fn base_of(file: &Path) -> PathBuf {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A reader that hashes what passes through it.
struct Hashing<R> {
    inner: R,
    hash: Sha256,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
}

/// Read the record at `path` (streamed, its size bounded) and its SHA-256, checked against
/// `want` if given; `field` (the config and the field) prefixes every error.
fn read(path: &Path, want: Option<&str>, field: &str) -> Result<(Record, String)> {
    let f = File::open(path)
        .with_context(|| format!("{field}: cannot read the record {}", path.display()))?;
    let mut reader = BufReader::new(Hashing {
        inner: f,
        hash: Sha256::new(),
    });
    let record = parse_csv(&mut reader, None, RecordLimits::default())
        .map_err(|e| anyhow!("{field}: {}: {e}", path.display()))?;
    // what the parser left unread still counts in the hash
    std::io::copy(&mut reader, &mut std::io::sink())
        .with_context(|| format!("{field}: cannot read the record {}", path.display()))?;
    let digest: String = reader
        .into_inner()
        .hash
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    if let Some(want) = want {
        if !want.eq_ignore_ascii_case(&digest) {
            let at = field.strip_suffix(".file").unwrap_or(field);
            return Err(anyhow!(
                "{at}.sha256: the record {} has SHA-256 {digest}, the config says {want}: the \
                 file changed since the config was written (remove `sha256` to accept the file \
                 as it is now)",
                path.display()
            ));
        }
    }
    Ok((record, digest))
}

/// The column called `name`, or without a name the record's one data column.
fn named_or_only<'a>(
    record: &'a Record,
    name: Option<&String>,
) -> Result<&'a [f64], sim::record::RecordError> {
    match name {
        Some(c) => record.column(c),
        None => record.only_data_column().map(|(_, v)| v),
    }
}

/// Read a scenario's measured signal (at JSON path `at`, e.g. `objective.scenario.`) if it
/// has one that is not attached yet.
pub fn attach_signal(signal: &mut Signal, base: &Path, at: &str, name: &str) -> Result<()> {
    let members: Vec<(String, &mut Signal)> = match signal {
        Signal::Sum { signals } => signals
            .iter_mut()
            .enumerate()
            .map(|(i, s)| (format!("signal.signals[{i}]"), s))
            .collect(),
        s => vec![("signal".to_string(), s)],
    };
    for (path_in, s) in members {
        let Signal::Recorded {
            file,
            column,
            derivative_column,
            sha256,
            data,
        } = s
        else {
            continue;
        };
        if data.is_some() || file.trim().is_empty() {
            continue;
        }
        let path = base.join(&*file);
        let (record, digest) = read(
            &path,
            sha256.as_deref(),
            &format!("{name}: {at}{path_in}.file"),
        )?;
        let col = |field: &str, c: Option<&String>| -> Result<std::sync::Arc<[f64]>> {
            named_or_only(&record, c)
                .map(Into::into)
                .map_err(|e| anyhow!("{name}: {at}{path_in}.{field}: {}: {e}", path.display()))
        };
        let values = col("column", column.as_ref())?;
        let derivative = match derivative_column {
            Some(d) => Some(col("derivative_column", Some(d))?),
            None => None,
        };
        *sha256 = Some(digest);
        *data = Some(RecordedSignal {
            rate: record.rate,
            values,
            derivative,
        });
    }
    Ok(())
}

/// Read every `recorded` component of `noise` (at JSON path `at`, e.g.
/// `objective.scenario.`) whose samples are not attached yet; `name` is the config's name
/// in errors.
pub fn attach(noise: &mut [Noise], base: &Path, at: &str, name: &str) -> Result<()> {
    for (i, n) in noise.iter_mut().enumerate() {
        let Noise::Recorded {
            file,
            column,
            sha256,
            data,
            ..
        } = n
        else {
            continue;
        };
        if data.is_some() || file.trim().is_empty() {
            continue; // attached already, or refused by validation with its rule
        }
        let path = base.join(&*file);
        let field = format!("{name}: {at}noise[{i}].file");
        let (record, digest) = read(&path, sha256.as_deref(), &field)?;
        let samples = named_or_only(&record, column.as_ref()).map_err(|e| {
            let what = if column.is_some() { "column" } else { "file" };
            anyhow!("{name}: {at}noise[{i}].{what}: {}: {e}", path.display())
        })?;
        *sha256 = Some(digest);
        *data = Some(TraceData {
            rate: record.rate,
            samples: samples.into(),
        });
    }
    Ok(())
}

/// [`attach`] for a scenario config.
pub fn attach_scenario(spec: &mut ScenarioSpec, base: &Path, name: &str) -> Result<()> {
    attach_signal(&mut spec.signal, base, "", name)?;
    attach(&mut spec.noise, base, "", name)
}

/// [`attach`] for a tuning config's scenario.
pub fn attach_tune(spec: &mut TuneSpec, base: &Path, name: &str) -> Result<()> {
    match &mut spec.objective {
        ObjectiveSpec::Differentiator { scenario, .. } => {
            attach_signal(&mut scenario.signal, base, "objective.scenario.", name)?;
            attach(&mut scenario.noise, base, "objective.scenario.", name)
        }
        // refused by validation: a controller scenario takes no measured noise
        ObjectiveSpec::Controller { .. } => Ok(()),
    }
}

/// Rewrite the relative record paths of `spec`, relative to `from`, as relative to `to`
/// (where the tuned record that carries them is written).
pub fn rebase(spec: &mut TuneSpec, from: &Path, to: &Path) {
    let ObjectiveSpec::Differentiator { scenario, .. } = &mut spec.objective else {
        return;
    };
    let signals: Vec<&mut String> = match &mut scenario.signal {
        Signal::Recorded { file, .. } => vec![file],
        Signal::Sum { signals } => signals
            .iter_mut()
            .filter_map(|s| match s {
                Signal::Recorded { file, .. } => Some(file),
                _ => None,
            })
            .collect(),
        _ => Vec::new(),
    };
    let noises = scenario.noise.iter_mut().filter_map(|n| match n {
        Noise::Recorded { file, .. } => Some(file),
        _ => None,
    });
    for file in signals.into_iter().chain(noises) {
        if Path::new(file.as_str()).is_relative() {
            if let (Ok(target), Ok(dir)) = (
                std::path::absolute(from.join(&*file)),
                std::path::absolute(to),
            ) {
                *file = relative(&normal(&dir), &normal(&target))
                    .to_string_lossy()
                    .into_owned();
            }
        }
    }
}

/// `path` without `.` and with each `..` taken back (lexically).
fn normal(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the directory `dir` (both absolute and normal).
fn relative(dir: &Path, target: &Path) -> PathBuf {
    let (d, t): (Vec<_>, Vec<_>) = (dir.components().collect(), target.components().collect());
    let common = d.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..d.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_is_rewritten_relative_to_another_directory() {
        let r = |d: &str, t: &str| relative(Path::new(d), Path::new(t));
        assert_eq!(r("/a/b/c", "/a/x/n.csv"), PathBuf::from("../../x/n.csv"));
        assert_eq!(r("/a", "/a/n.csv"), PathBuf::from("n.csv"));
        assert_eq!(
            normal(Path::new("/a/b/../c/./n.csv")),
            PathBuf::from("/a/c/n.csv")
        );
    }
}
