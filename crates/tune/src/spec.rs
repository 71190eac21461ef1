//! Tuning configs as written in JSON, and their validation into a [`Job`].

use serde::{Deserialize, Serialize};
use sim::spec::{MethodParams, Problem, Problems, ScenarioSpec};

use crate::job::Job;
use crate::objectives::differentiator::{DifferentiatorObjective, Weights};
use crate::settings::{SolverSettings, StopRules};
use crate::space::{FreeParam, Space};

/// The tuning config schema version this build reads.
pub const SCHEMA_VERSION: u32 = 1;

/// A tuning config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// Schema version (default and only value: 1).
    #[serde(default = "schema_version")]
    pub schema_version: u32,
    /// Name; the outputs are `<out>/<name>.json` and `<out>/<name>.log.ndjson`.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// What is minimised.
    pub objective: ObjectiveSpec,
    /// The free parameters and their bounds; every other parameter keeps its reference value.
    pub free: Vec<FreeParam>,
    /// The solver (default: PSO then a Nelder–Mead polish).
    #[serde(default)]
    pub solver: SolverSettings,
    /// Stopping rules.
    #[serde(default)]
    pub stop: StopRules,
    /// Seed of every random number of the run (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Write a checkpoint every this many iterations (default 10; 0 = never).
    #[serde(default = "checkpoint_every")]
    pub checkpoint_every: u64,
}

fn schema_version() -> u32 {
    SCHEMA_VERSION
}

fn checkpoint_every() -> u64 {
    10
}

/// The objective, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectiveSpec {
    /// A differentiator's weighted error indices on a scenario.
    Differentiator {
        /// The scenario (the format of `sond compare` configs); its `methods[method]`
        /// supplies the reference parameters (the paper's) and the fixed ones.
        scenario: ScenarioSpec,
        /// Index of the tuned method in `scenario.methods` (default 0).
        #[serde(default)]
        method: usize,
        /// Weights of the indices.
        weights: Weights,
        /// Refuse candidates whose linearised ωn·h exceeds this (default: no limit).
        #[serde(default)]
        max_step_wn: Option<f64>,
    },
}

impl TuneSpec {
    /// Check every rule and build the job, or list every problem found.
    pub fn validate(&self) -> Result<Job, Problems> {
        let mut problems = Vec::new();
        let mut fail = |path: String, message: String| problems.push(Problem { path, message });
        if self.schema_version != SCHEMA_VERSION {
            fail(
                "schema_version".into(),
                format!(
                    "{} is not supported: this build reads version {SCHEMA_VERSION}",
                    self.schema_version
                ),
            );
        }
        if self.name.trim().is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            fail(
                "name".into(),
                format!("`{}`: must be non-empty and use only letters, digits, `_` and `-` (it names the output files)", self.name),
            );
        }
        for (path, message) in self
            .solver
            .problems()
            .into_iter()
            .chain(self.stop.problems())
        {
            fail(path, message);
        }

        let ObjectiveSpec::Differentiator {
            scenario,
            method,
            weights,
            max_step_wn,
        } = &self.objective;
        if let Some(m) = max_step_wn {
            if !(m.is_finite() && *m > 0.0) {
                fail("objective.max_step_wn".into(), format!("{m}: must be > 0"));
            }
        }
        let scenario = match scenario.validate() {
            Ok(s) => Some(s),
            Err(Problems(list)) => {
                for p in list {
                    fail(format!("objective.scenario.{}", p.path), p.message);
                }
                None
            }
        };
        let template: Option<MethodParams> = match scenario.as_ref() {
            Some(_) => match self_method(self, *method) {
                Some(m) => Some(m),
                None => {
                    fail(
                        "objective.method".into(),
                        format!(
                            "{method}: the scenario has {} method(s)",
                            count_methods(self)
                        ),
                    );
                    None
                }
            },
            None => None,
        };
        for (name, w) in weights.pairs() {
            if !(w.is_finite() && w >= 0.0) {
                fail(
                    format!("objective.weights.{name}"),
                    format!("{w}: must be finite and ≥ 0"),
                );
            }
        }
        if weights.pairs().iter().all(|(_, w)| *w == 0.0) {
            fail(
                "objective.weights".into(),
                "at least one weight must be > 0".into(),
            );
        }

        if self.free.is_empty() {
            fail("free".into(), "must list at least one parameter".into());
        }
        for (i, p) in self.free.iter().enumerate() {
            let at = |f: &str| format!("free[{i}].{f}");
            if self.free[..i].iter().any(|q| q.name == p.name) {
                fail(at("name"), format!("`{}` is listed twice", p.name));
            }
            if !(p.lower.is_finite() && p.upper.is_finite()) {
                fail(at("lower"), "bounds must be finite numbers".into());
                continue;
            }
            if p.lower >= p.upper {
                fail(
                    at("upper"),
                    format!("{}: must be > lower = {}", p.upper, p.lower),
                );
            }
            if p.log && p.lower <= 0.0 {
                fail(
                    at("lower"),
                    format!("{}: must be > 0 on a log scale", p.lower),
                );
            }
            if let Some(t) = &template {
                if t.get(&p.name).is_none() {
                    fail(
                        at("name"),
                        format!(
                            "`{}` is not a parameter of {}: it has {}",
                            p.name,
                            t.kind(),
                            t.names().join(", ")
                        ),
                    );
                    continue;
                }
                for (bound, v) in [("lower", p.lower), ("upper", p.upper)] {
                    let mut q = t.clone();
                    q.set(&p.name, v);
                    if let Err(e) = q.build() {
                        fail(
                            at(bound),
                            format!("{v}: outside the valid range of {} ({})", p.name, e.rule),
                        );
                    }
                }
            }
        }

        if !problems.is_empty() {
            return Err(Problems(problems));
        }
        let scenario = scenario.expect("no problems, so the scenario validated");
        let template = template.expect("no problems, so the method exists");
        let names: Vec<String> = self.free.iter().map(|p| p.name.clone()).collect();
        let reference: Vec<f64> = names
            .iter()
            .map(|n| template.get(n).expect("validated names"))
            .collect();
        let reference_label = scenario.methods[*method].label.clone();
        Ok(Job {
            spec: self.clone(),
            space: Space::new(self.free.clone()),
            reference,
            reference_label,
            objective: DifferentiatorObjective::new(
                scenario,
                template,
                names,
                *weights,
                *max_step_wn,
            ),
        })
    }
}

fn self_method(spec: &TuneSpec, index: usize) -> Option<MethodParams> {
    let ObjectiveSpec::Differentiator { scenario, .. } = &spec.objective;
    scenario.methods.get(index).map(|m| m.method.clone())
}

fn count_methods(spec: &TuneSpec) -> usize {
    let ObjectiveSpec::Differentiator { scenario, .. } = &spec.objective;
    scenario.methods.len()
}
