//! Collects the problems of a config while it is checked, each with its field path.

use crate::error::ParamError;
use crate::spec::{Problem, Problems, SCHEMA_VERSION};

/// Every broken rule found so far.
#[derive(Debug, Default)]
pub struct Checker(pub Vec<Problem>);

impl Checker {
    /// Record a broken rule at `path`.
    pub fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem {
            path: path.into(),
            message: message.into(),
        });
    }

    /// `value` must be finite and satisfy `ok`.
    pub fn number(&mut self, path: impl Into<String>, value: f64, ok: bool, rule: &str) {
        if !value.is_finite() {
            self.fail(path, format!("{value} is not a finite number"));
        } else if !ok {
            self.fail(path, format!("{value}: {rule}"));
        }
    }

    /// A list's length must lie in `range`; says whether it does. The message reads
    /// "has 12 coefficients: from 1 to 11".
    pub fn count(
        &mut self,
        path: impl Into<String>,
        len: usize,
        range: std::ops::RangeInclusive<usize>,
        what: &str,
    ) -> bool {
        let ok = range.contains(&len);
        if !ok {
            self.fail(
                path,
                format!(
                    "has {len} {what}: from {} to {}",
                    range.start(),
                    range.end()
                ),
            );
        }
        ok
    }

    /// A model's parameter error, under `prefix`.
    pub fn param(&mut self, prefix: &str, e: ParamError) {
        self.fail(
            format!("{prefix}.{}", e.name),
            format!("{}: {}", e.value, e.rule),
        );
    }

    /// Several parameter errors, under `prefix`.
    pub fn params(&mut self, prefix: &str, errors: Vec<ParamError>) {
        for e in errors {
            self.param(prefix, e);
        }
    }

    /// `A·sin(2π·f·t + φ)` fields under `path`: finite, f > 0.
    pub fn tone(&mut self, path: &str, amplitude: f64, frequency: f64, phase: f64) {
        self.number(format!("{path}.amplitude"), amplitude, true, "");
        self.number(
            format!("{path}.frequency"),
            frequency,
            frequency > 0.0,
            "must be > 0 Hz",
        );
        self.number(format!("{path}.phase"), phase, true, "");
    }

    /// `value / step` must be a whole number ≥ 1; returns it.
    pub fn multiple(&mut self, path: &str, value: f64, step: f64) -> Option<usize> {
        let n = (value / step).round();
        if n < 1.0 || (n * step - value).abs() > 1e-9 * value.abs() {
            self.fail(
                path,
                format!("{value} s is not an integer multiple of step = {step} s"),
            );
            None
        } else {
            Some(n as usize)
        }
    }

    /// The fields every config starts with: the schema version this build reads and a
    /// non-empty name.
    pub fn header(&mut self, schema_version: u32, name: &str) {
        if schema_version != SCHEMA_VERSION {
            self.fail(
                "schema_version",
                format!(
                    "{schema_version} is not supported: this build reads version {SCHEMA_VERSION}"
                ),
            );
        }
        if name.trim().is_empty() {
            self.fail("name", "must not be empty");
        }
    }

    /// `Ok(())` if nothing broke, else every problem.
    pub fn finish(self) -> Result<(), Problems> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(Problems(self.0))
        }
    }
}
