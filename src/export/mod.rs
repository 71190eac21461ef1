//! `sond export`: a tuned record's parameters in other tools' formats, and the
//! sampled-data update of its differentiator as code (C, Python, MATLAB/Octave).
//!
//! Every generator writes the step of [`sim::sampled::Law`] (the Rust reference,
//! [`sim::sampled::sampled_step`]) with the same operations in the same order and its
//! constants derived in Rust and printed in shortest round-trip form, so that the
//! double-precision code reproduces Rust bit for bit where the C library's `tanh` and
//! `pow` are the ones Rust calls (tested: tests/export.rs).

mod c;
mod csv;
mod law_code;
mod matlab;
mod python;

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use sim::sampled::Law;
use sim::spec::MethodParams;
use sim::Scheme;
use tune::spec::ObjectiveSpec;
use tune::TunedRecord;

/// Output formats of `sond export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// The tuned parameters and the derived constants of the update as JSON.
    Json,
    /// A MATLAB/Octave function file that builds a struct and steps the update.
    Matlab,
    /// A Python module: `PARAMS` and `update(state, u, ts)`.
    Python,
    /// A header-only C implementation, double and float.
    C,
    /// One row per parameter: name, value, unit.
    Csv,
}

/// What an export needs from a tuned record.
#[derive(Debug, Clone)]
pub struct ExportSet {
    /// The record's name (also the identifier prefix of the generated code).
    pub name: String,
    /// The method's kind (`sond`).
    pub kind: String,
    /// The tuned parameters, in config order.
    pub params: Vec<(&'static str, f64)>,
    /// The sampled step with its derived constants.
    pub law: Law<f64>,
    /// The scheme of one sampled step (the record's scenario integrator).
    pub scheme: Scheme,
    /// Sample period in s.
    pub ts: f64,
    /// The record's schema version.
    pub schema_version: u32,
    /// The tool version that wrote the record.
    pub tool_version: String,
}

impl ExportSet {
    /// The tuned set of `record` at sample period `ts` (default: the scenario's step).
    pub fn from_record(record: &TunedRecord, ts: Option<f64>) -> Result<Self> {
        if let ObjectiveSpec::Controller { .. } = record.config.objective {
            bail!(
                "config.objective.kind: `controller`: exporting controller sets ({}) is not \
                 supported yet; differentiator sets only",
                record.method
            );
        }
        let mut obj = serde_json::Map::new();
        obj.insert("kind".into(), record.method.clone().into());
        for (k, v) in &record.tuned.parameters {
            obj.insert(k.clone(), (*v).into());
        }
        let params: MethodParams = serde_json::from_value(obj.into()).map_err(|e| {
            anyhow!(
                "tuned.parameters: not a {} parameter set: {e}",
                record.method
            )
        })?;
        // The name goes into identifiers, comments and string literals of the code.
        if record.name.is_empty()
            || !record
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            bail!(
                "name: `{}` must be non-empty and use only letters, digits, `_` and `-`",
                record.name
            );
        }
        if record.schema_version > tune::job::RECORD_VERSION {
            bail!(
                "schema_version: {} is newer than this build reads ({}); use a newer sond",
                record.schema_version,
                tune::job::RECORD_VERSION
            );
        }
        let law = Law::new(&params).map_err(|e| anyhow!("tuned.parameters.{e}"))?;
        let ObjectiveSpec::Differentiator { scenario, .. } = &record.config.objective else {
            unreachable!("controller records are refused above");
        };
        let step = scenario
            .validate()
            .map_err(|p| anyhow!("config.objective.scenario: {p}"))?
            .step;
        let ts = ts.unwrap_or(step);
        if !(ts.is_finite() && ts > 0.0) {
            bail!("--ts {ts}: the sample period must be a finite number > 0 s");
        }
        Ok(Self {
            name: record.name.clone(),
            kind: params.kind().to_string(),
            params: params.values(),
            law,
            scheme: scenario.integrator,
            ts,
            schema_version: record.schema_version,
            tool_version: record.tool_version.clone(),
        })
    }

    /// An identifier made of the name: letters, digits and `_`, not starting with a digit.
    pub fn ident(&self) -> String {
        let mut s: String = self
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
            s.insert_str(0, "td_");
        }
        s
    }

    /// How one sample is stepped, in words.
    pub fn stepping(&self) -> String {
        if self.law.is_discrete() {
            "Han TD's discrete update (one per sample)".into()
        } else {
            format!(
                "one {} step of the ODE per sample, input held over the sample (zero-order hold)",
                match self.scheme {
                    Scheme::Rk4 => "classical RK4",
                    Scheme::Euler => "forward-Euler",
                }
            )
        }
    }

    /// The export in `format`.
    pub fn render(&self, format: Format) -> String {
        match format {
            Format::Json => self.json(),
            Format::Matlab => matlab::render(self),
            Format::Python => python::render(self),
            Format::C => c::render(self),
            Format::Csv => csv::render(self),
        }
    }

    fn json(&self) -> String {
        let params: BTreeMap<&str, f64> = self.params.iter().copied().collect();
        let constants: serde_json::Map<String, serde_json::Value> = self
            .law
            .constants()
            .into_iter()
            .map(|(n, v)| (n.to_string(), v.into()))
            .collect();
        let v = serde_json::json!({
            "schema_version": EXPORT_VERSION,
            "name": self.name,
            "method": self.kind,
            "parameters": params,
            "sample_period_s": self.ts,
            "scheme": if self.law.is_discrete() { "discrete" } else { self.scheme.name() },
            "update_constants": constants,
            "source": {
                "record_schema_version": self.schema_version,
                "tool_version": self.tool_version,
            },
        });
        serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
    }
}

/// Version of the `--format json` export document.
pub const EXPORT_VERSION: u32 = 1;

/// A number in shortest round-trip form that C, Python and MATLAB all read as the
/// same double (`1.2813044e2`, `1e0`).
pub fn lit(v: f64) -> String {
    format!("{v:e}")
}

/// The same for a float constant, rounded to `f32` first (C: append `f`).
pub fn lit32(v: f64) -> String {
    format!("{:e}", v as f32)
}
