//! A validated tuning job: its objective, space and reference, and the record it writes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sim::scenario::MethodEntry;

use crate::driver::{Outcome, Run, Termination};
use crate::objective::Objective;
use crate::objectives::differentiator::DifferentiatorObjective;
use crate::space::Space;
use crate::spec::TuneSpec;

/// Tuned-record schema version.
pub const RECORD_VERSION: u32 = 1;

/// A validated tuning config, ready to run.
pub struct Job {
    /// The config it came from.
    pub spec: TuneSpec,
    /// The free parameters.
    pub space: Space,
    /// The reference values of the free parameters (the scenario method's, e.g. the paper's).
    pub reference: Vec<f64>,
    /// Label of the reference method in the scenario.
    pub reference_label: String,
    /// The objective.
    pub objective: DifferentiatorObjective,
}

/// A parameter set's cost under the job's objective, and its step-halving check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Assessment {
    /// Every parameter of the method, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The cost (NaN if the evaluation failed).
    pub cost: Option<f64>,
    /// The indices the cost is made of, unweighted.
    pub breakdown: BTreeMap<String, f64>,
    /// Why the evaluation failed, if it did.
    pub failure: Option<String>,
    /// Whether the indices at the scenario's step are converged (step halving).
    pub converged: Option<bool>,
    /// The refinement's verdict in words.
    pub convergence: String,
    /// The cost at the converged step, where one was found.
    pub converged_cost: Option<f64>,
    /// That step, in s.
    pub converged_step: Option<f64>,
}

/// The self-describing result of a tuning run (`tuned/<name>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TunedRecord {
    /// Record schema version.
    pub schema_version: u32,
    /// Version of the tool that wrote it.
    pub tool_version: String,
    /// The config's name.
    pub name: String,
    /// The config's description.
    pub description: String,
    /// The tuned method's kind (`sond`).
    pub method: String,
    /// The tuned parameters (all of them), their cost, breakdown and convergence.
    pub tuned: Assessment,
    /// The reference parameters (the scenario's, e.g. the paper's) under the same objective.
    pub reference: Assessment,
    /// `tuned` cost / `reference` cost: below 1 is better than the reference.
    pub cost_ratio: Option<f64>,
    /// The whole tuning config: objective, scenario, bounds, solver settings, stop rules, seed.
    pub config: TuneSpec,
    /// Iterations done.
    pub iterations: u64,
    /// Cost evaluations done.
    pub evaluations: u64,
    /// Why the run ended.
    pub termination: Termination,
    /// True when stopped from outside (Ctrl-C): the best so far.
    pub interrupted: bool,
    /// Wall time of the run, in s.
    pub wall_time_s: f64,
    /// Threads the candidates were evaluated on (results do not depend on it).
    pub threads: usize,
}

impl Job {
    /// The run this job describes.
    pub fn run(&self) -> Run<'_> {
        Run {
            objective: &self.objective,
            space: &self.space,
            solver: self.spec.solver,
            stop: self.spec.stop,
            seed: self.spec.seed,
            reference: Some(self.reference.clone()),
            checkpoint_every: self.spec.checkpoint_every,
        }
    }

    /// Cost, breakdown and step-halving check of free-parameter values `x`.
    pub fn assess(&self, x: &[f64]) -> Assessment {
        let params = self.objective.params(x);
        let ev = self.objective.evaluate(x);
        let mut a = Assessment {
            parameters: params
                .values()
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            cost: ev.cost.is_finite().then_some(ev.cost),
            breakdown: ev.breakdown.into_iter().collect(),
            failure: ev.failure,
            converged: None,
            convergence: String::new(),
            converged_cost: None,
            converged_step: None,
        };
        let Ok(method) = params.build() else {
            a.convergence = "not checked: the parameters are invalid".into();
            return a;
        };
        let mut scenario = self.objective.scenario().clone();
        scenario.methods = vec![MethodEntry {
            label: params.kind().to_string(),
            method,
            paper: None,
        }];
        match scenario.assess().remove(0) {
            Ok(r) => {
                a.converged = Some(r.base_converged());
                let weights = self.objective_weights();
                match r.converged() {
                    Some(l) => {
                        a.converged_cost = Some(weights.cost(&l.result));
                        a.converged_step = Some(l.step);
                        a.convergence = if l.halvings == 0 {
                            format!("converged at h = {} s", l.step)
                        } else {
                            format!(
                                "not converged at h = {} s; converged at h = {} s, where the cost is {:.6e}",
                                r.base().step,
                                l.step,
                                weights.cost(&l.result)
                            )
                        };
                    }
                    None => {
                        a.convergence =
                            format!("not converged within {} halvings", r.settings.max_halvings)
                    }
                }
            }
            Err(e) => a.convergence = format!("not checked: {e}"),
        }
        a
    }

    fn objective_weights(&self) -> crate::objectives::differentiator::Weights {
        let crate::spec::ObjectiveSpec::Differentiator { weights, .. } = &self.spec.objective;
        *weights
    }

    /// The record of a finished (or interrupted) run.
    pub fn record(&self, out: &Outcome, threads: usize, tool_version: &str) -> TunedRecord {
        let tuned = self.assess(&out.best);
        let reference = self.assess(&self.reference);
        let cost_ratio = match (tuned.cost, reference.cost) {
            (Some(t), Some(r)) if r > 0.0 => Some(t / r),
            _ => None,
        };
        TunedRecord {
            schema_version: RECORD_VERSION,
            tool_version: tool_version.to_string(),
            name: self.spec.name.clone(),
            description: self.spec.description.clone(),
            method: self.objective.params(&out.best).kind().to_string(),
            tuned,
            reference,
            cost_ratio,
            config: self.spec.clone(),
            iterations: out.iterations,
            evaluations: out.evaluations,
            termination: out.termination,
            interrupted: out.termination == Termination::Interrupted,
            wall_time_s: out.elapsed_s,
            threads,
        }
    }
}
