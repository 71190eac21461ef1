//! A tuned record, ready to export ([`Export`]: a differentiator, controller or filter set,
//! rendered in a [`Format`]); the checks every exported record passes and the literals
//! every printer writes ([`lit`], [`lit32`], [`wrap`]).

use anyhow::{anyhow, bail, Result};
use sim::sampled::Law;
use sim::spec::MethodParams;
use sim::Scheme;
use tune::spec::ObjectiveSpec;
use tune::TunedRecord;

use crate::controller::ControllerSet;
use crate::{filter, Format};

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
    /// The scheme of one sampled step (the record's scenario integrator, or `--scheme`).
    pub scheme: Scheme,
    /// Sample period in s.
    pub ts: f64,
    /// The record's schema version.
    pub schema_version: u32,
    /// The tool version that wrote the record.
    pub tool_version: String,
}

/// A tuned record, ready to export: a differentiator set or a controller set.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per command
pub enum Export {
    /// A differentiator's parameters and its sampled update.
    Differentiator(ExportSet),
    /// A controller's parameters and its sampled control step.
    Controller(ControllerSet),
    /// A discrete-time filter's design and its update.
    Filter(filter::FilterSet),
}

impl Export {
    /// The tuned set of `record` at sample period `ts` and with `scheme` (defaults: see
    /// [`ExportSet::from_record`] and [`ControllerSet::from_record`]).
    pub fn from_record(
        record: &TunedRecord,
        ts: Option<f64>,
        scheme: Option<Scheme>,
    ) -> Result<Self> {
        check_record(record)?;
        Ok(match record.config.objective {
            ObjectiveSpec::Controller { .. } => {
                Export::Controller(ControllerSet::from_record(record, ts, scheme)?)
            }
            ObjectiveSpec::Differentiator { .. } => match filter_set(record, ts)? {
                Some(f) => Export::Filter(f),
                None => Export::Differentiator(ExportSet::from_record(record, ts, scheme)?),
            },
        })
    }

    /// The export in `format`.
    pub fn render(&self, format: Format) -> String {
        let f = format.exporter();
        match self {
            Export::Differentiator(s) => f.differentiator(s),
            Export::Controller(s) => f.controller(s),
            Export::Filter(s) => f.filter(s),
        }
    }
}

/// The tuned parameters of a differentiator record as a parameter set of its method.
fn tuned_params(record: &TunedRecord) -> Result<MethodParams> {
    let mut obj = serde_json::Map::new();
    obj.insert("kind".into(), record.method.clone().into());
    for (k, v) in &record.tuned.parameters {
        obj.insert(k.clone(), (*v).into());
    }
    serde_json::from_value(obj.into()).map_err(|e| {
        anyhow!(
            "tuned.parameters: not a {} parameter set: {e}",
            record.method
        )
    })
}

/// A record of a discrete-time filter, designed at `ts` (default: the scenario's sample
/// period; the parameters are in physical units, so another period is a new design);
/// `None` for a record of another method.
fn filter_set(record: &TunedRecord, ts: Option<f64>) -> Result<Option<filter::FilterSet>> {
    let ObjectiveSpec::Differentiator { scenario, .. } = &record.config.objective else {
        return Ok(None);
    };
    let params = tuned_params(record)?;
    if !params.needs_sample_period() {
        return Ok(None);
    }
    check_record(record)?;
    let ts = ts.or(scenario.sample_period()).unwrap_or(f64::NAN);
    if !(ts.is_finite() && ts > 0.0) {
        bail!("--ts {ts}: the sample period must be a finite number > 0 s");
    }
    let method = params
        .build_at(Some(ts))
        .map_err(|e| anyhow!("tuned.parameters.{e} (designed at Ts = {ts} s)"))?;
    let filter = method
        .filter()
        .expect("a method that needs a sample period is a filter")
        .clone();
    let set = filter::FilterSet {
        name: record.name.clone(),
        kind: params.kind().to_string(),
        params: params.values(),
        filter,
        schema_version: record.schema_version,
        tool_version: record.tool_version.clone(),
    };
    set.check()?;
    Ok(Some(set))
}

/// What every exported record must satisfy: a name fit for identifiers, comments and
/// string literals, and a schema version this build reads.
pub(crate) fn check_record(record: &TunedRecord) -> Result<()> {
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
    code_text("tool_version", &record.tool_version)?;
    if record.schema_version > tune::job::RECORD_VERSION {
        bail!(
            "schema_version: {} is newer than this build reads ({}); use a newer sond",
            record.schema_version,
            tune::job::RECORD_VERSION
        );
    }
    Ok(())
}

/// Free text that the generated code prints in comments, docstrings and strings (a
/// label, a tool version) must stay text in C, Python and MATLAB alike: no control
/// characters (a newline would end a `%` or `//` comment), no quotes or backslashes
/// (which would end a Python docstring or a string, or start an escape), no `*/` (which
/// would end a C comment).
pub(crate) fn code_text(field: &str, text: &str) -> Result<()> {
    if let Some(c) = text
        .chars()
        .find(|c| c.is_control() || matches!(c, '\\' | '"' | '\''))
    {
        bail!(
            "{field}: {text:?} contains {c:?}; text printed into the exported code may not \
             hold control characters, quotes or backslashes"
        );
    }
    if text.contains("*/") {
        bail!("{field}: {text:?} contains `*/`, which would end the C comment it is printed in");
    }
    Ok(())
}

/// The derived constants are printed as literals, in double and (C) in float: each must
/// be a finite number within float's range (3.4e38), or the code would hold `inf`, which
/// neither C nor Python reads as a number.
pub(crate) fn printable_constants<'a>(
    constants: impl Iterator<Item = (&'a str, f64)>,
) -> Result<()> {
    for (name, v) in constants {
        if !(v.is_finite() && v.abs() <= f32::MAX as f64) {
            bail!(
                "tuned.parameters: the derived constant `{name}` = {v:e} is not a finite number \
                 within float's range (|v| ≤ 3.4e38), so it cannot be printed into the code"
            );
        }
    }
    Ok(())
}

/// An identifier made of `name`: letters, digits and `_`, not starting with a digit
/// (`prefix` put in front where it would).
pub(crate) fn ident_of(name: &str, prefix: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
        s.insert_str(0, prefix);
    }
    s
}

impl ExportSet {
    /// The tuned set of a differentiator `record` at sample period `ts` (default: the
    /// scenario's step) with `scheme` (default: the scenario's integrator).
    pub fn from_record(
        record: &TunedRecord,
        ts: Option<f64>,
        scheme: Option<Scheme>,
    ) -> Result<Self> {
        let ObjectiveSpec::Differentiator { scenario, .. } = &record.config.objective else {
            bail!(
                "config.objective.kind: `controller`: a controller set ({}), not a \
                 differentiator's",
                record.method
            );
        };
        check_record(record)?;
        let params = tuned_params(record)?;
        if params.needs_sample_period() {
            bail!(
                "method: `{}` is a discrete-time filter: its export is its design (taps or \
                 matrices), written by `sond export`, and it has no single-precision law",
                record.method
            );
        }
        let law = Law::new(&params).map_err(|e| anyhow!("tuned.parameters.{e}"))?;
        let step = scenario
            .validate()
            .map_err(|p| anyhow!("config.objective.scenario: {p}"))?
            .step;
        let ts = ts.unwrap_or(step);
        if !(ts.is_finite() && ts > 0.0) {
            bail!("--ts {ts}: the sample period must be a finite number > 0 s");
        }
        printable_constants(law.constants().into_iter())?;
        Ok(Self {
            name: record.name.clone(),
            kind: params.kind().to_string(),
            params: params.values(),
            law,
            scheme: scheme.unwrap_or(scenario.integrator),
            ts,
            schema_version: record.schema_version,
            tool_version: record.tool_version.clone(),
        })
    }

    /// An identifier made of the name: letters, digits and `_`, not starting with a digit.
    pub fn ident(&self) -> String {
        ident_of(&self.name, "td_")
    }

    /// How one sample is stepped, in words.
    pub fn stepping(&self) -> String {
        if self.law.is_discrete() {
            "Han TD's discrete update (one per sample)".into()
        } else {
            format!(
                "one {} step of the ODE per sample, input held over the sample (zero-order hold)",
                self.scheme.title()
            )
        }
    }

    /// The scheme's name in the exports: `discrete` for Han TD's discrete update.
    pub fn scheme_name(&self) -> &'static str {
        if self.law.is_discrete() {
            "discrete"
        } else {
            self.scheme.name()
        }
    }
}

/// Version of the `--format json` export document.
pub const EXPORT_VERSION: u32 = 1;

/// A number in shortest round-trip form that C, Python and MATLAB all read as the
/// same double (`1.2813044e2`, `1e0`).
pub fn lit(v: f64) -> String {
    format!("{v:e}")
}

/// `text` broken into lines of at most `width` characters (words kept whole), each
/// starting with `prefix`, joined by newlines (no newline at the end).
pub fn wrap(text: &str, width: usize, prefix: &str) -> String {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && prefix.len() + line.len() + 1 + word.len() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    lines
        .iter()
        .map(|l| format!("{prefix}{l}").trim_end().to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The same for a float constant, rounded to `f32` first (C: append `f`).
pub fn lit32(v: f64) -> String {
    format!("{:e}", v as f32)
}
