//! A validated tuning job: its objective, space and reference, and the record it writes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sim::scenario::MethodEntry;

use crate::driver::{Outcome, Run, Termination};
use crate::integrity::ConfigStamp;
use crate::objective::{Evaluation, Objective};
use crate::objectives::controller::{numbers, ControllerObjective};
use crate::objectives::differentiator::DifferentiatorObjective;
use crate::space::Space;
use crate::spec::{ObjectiveSpec, TuneSpec};

/// The objective of a job.
#[allow(clippy::large_enum_variant)] // one per job, never in a hot path
pub enum JobObjective {
    /// A differentiator's indices on a scenario.
    Differentiator(DifferentiatorObjective),
    /// A controller's closed-loop figures on its plant(s).
    Controller(ControllerObjective),
}

impl Objective for JobObjective {
    fn cost(&self, x: &[f64]) -> f64 {
        match self {
            JobObjective::Differentiator(o) => o.cost(x),
            JobObjective::Controller(o) => o.cost(x),
        }
    }

    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self {
            JobObjective::Differentiator(o) => o.evaluate(x),
            JobObjective::Controller(o) => o.evaluate(x),
        }
    }

    fn cost_many(&self, xs: &[&[f64]]) -> Vec<f64> {
        match self {
            JobObjective::Differentiator(o) => o.cost_many(xs),
            JobObjective::Controller(o) => o.cost_many(xs),
        }
    }
}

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
    pub objective: JobObjective,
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
    /// The cost at the converged step, where one was found: for a differentiator the
    /// objective's own at that step (every noise seed, combined as in the tune); for a
    /// controller the cost on the nominal plant (for a robust objective, its cost is over
    /// the varied plants too).
    pub converged_cost: Option<f64>,
    /// That step, in s.
    pub converged_step: Option<f64>,
}

/// The tuned and the reference set on noise seeds held out of the tuning (for a recorded
/// noise: windows of the record the tuning never saw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeldOut {
    /// The held-out seeds.
    pub seeds: Vec<u64>,
    /// The tuned set's cost on them (the seeds' costs combined as the training seeds' are).
    pub tuned_cost: Option<f64>,
    /// The reference set's cost on them.
    pub reference_cost: Option<f64>,
    /// `tuned_cost` / `reference_cost` on the held-out seeds.
    pub cost_ratio: Option<f64>,
    /// `tuned_cost` / the tuned set's training cost: well above 1, the tuning fitted its
    /// training noise rather than the sensor's.
    pub held_out_over_training: Option<f64>,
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
    /// Both sets on the held-out noise seeds, if the objective names some.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<HeldOut>,
    /// What the tuned set says about itself: parameters on a bound, a nonlinear method
    /// that stays linear, redundant free parameters (see `tune::verdicts`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub verdicts: Vec<crate::verdicts::Verdict>,
    /// The same for the reference set (whether it stays in its linear region).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_verdicts: Vec<crate::verdicts::Verdict>,
    /// The whole tuning config: objective, scenario, bounds, solver settings, stop rules, seed.
    pub config: TuneSpec,
    /// SHA-256 of the config's canonical form (see `tune::integrity`; the hash its
    /// checkpoints carry). Records written before it existed have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config_hash: Option<String>,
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
            config: Some(self.stamp()),
        }
    }

    /// The config's canonical form and hash.
    pub fn stamp(&self) -> ConfigStamp {
        ConfigStamp::of(&self.spec)
    }

    /// Every parameter of the tuned thing, by name, with the free ones set to `x`:
    /// a method's parameters, or every number of a controller config by path.
    pub fn parameters(&self, x: &[f64]) -> BTreeMap<String, f64> {
        match &self.objective {
            JobObjective::Differentiator(o) => o
                .params(x)
                .values()
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            JobObjective::Controller(o) => {
                let mut out = BTreeMap::new();
                numbers(&o.document(x, 0)["controller"], "controller", &mut out);
                out
            }
        }
    }

    /// What is tuned, in one word (`sond`, `sond+inlsef+smeso`).
    pub fn kind(&self, x: &[f64]) -> String {
        match &self.objective {
            JobObjective::Differentiator(o) => o.params(x).kind().to_string(),
            JobObjective::Controller(o) => crate::objectives::controller::parts(&o.document(x, 0)),
        }
    }

    /// Cost, breakdown and step-halving check of free-parameter values `x`.
    pub fn assess(&self, x: &[f64]) -> Assessment {
        let ev = self.objective.evaluate(x);
        let failed = !ev.cost.is_finite();
        let mut a = Assessment {
            parameters: self.parameters(x),
            cost: ev.cost.is_finite().then_some(ev.cost),
            breakdown: ev.breakdown.into_iter().collect(),
            failure: ev.failure,
            converged: None,
            convergence: String::new(),
            converged_cost: None,
            converged_step: None,
        };
        if failed {
            // No verdict on a candidate that has no cost: nothing was converged.
            a.convergence = "not checked: the evaluation failed".into();
            return a;
        }
        // (converged at the base step, converged step and cost there, max halvings)
        type Verdict = (bool, Option<(u32, f64, f64)>, u32);
        let verdict: Result<Verdict, String> = match &self.objective {
            JobObjective::Differentiator(o) => {
                let params = o.params(x);
                params
                    .build_at(o.scenario().sample_period())
                    .map_err(|e| e.to_string())
                    .and_then(|method| {
                        let mut scenario = o.scenario().clone();
                        scenario.methods = vec![MethodEntry {
                            label: params.kind().to_string(),
                            method,
                            paper: None,
                        }];
                        let r = scenario.assess().remove(0).map_err(|e| e.to_string())?;
                        // the cost at the converged step is the objective's own there (every
                        // noise seed, combined as in the tune): the refinement ran on the
                        // scenario's own seed only
                        Ok((
                            r.base_converged(),
                            r.converged().map(|l| {
                                let cost = if l.halvings == 0 {
                                    o.cost(x)
                                } else {
                                    o.at_halvings(l.halvings).cost(x)
                                };
                                (l.halvings, l.step, cost)
                            }),
                            r.settings.max_halvings,
                        ))
                    })
            }
            JobObjective::Controller(o) => o.scenario(x, 0).and_then(|s| {
                let r = s.assess().map_err(|e| e.to_string())?;
                let w = o.weights();
                Ok((
                    r.base_converged(),
                    r.converged()
                        .map(|l| (l.halvings, l.step, w.cost(&l.result))),
                    r.settings.max_halvings,
                ))
            }),
        };
        let base_step = self.base_step();
        let nominal = match &self.objective {
            JobObjective::Controller(o) if o.plants() > 1 => " (nominal plant)",
            _ => "",
        };
        match verdict {
            Ok((base, converged, max_halvings)) => {
                a.converged = Some(base);
                if let Some((_, step, cost)) = converged {
                    a.converged_cost = Some(cost);
                    a.converged_step = Some(step);
                }
                a.convergence = match converged {
                    Some((0, step, _)) => format!("converged at h = {step} s{nominal}"),
                    Some((_, step, cost)) => format!(
                        "not converged at h = {base_step} s; converged at h = {step} s, where the cost is {cost:.6e}{nominal}"
                    ),
                    None => format!("not converged within {max_halvings} halvings{nominal}"),
                };
            }
            Err(e) => a.convergence = format!("not checked: {e}"),
        }
        a
    }

    /// The tuned set `x` (training cost `trained`) and the reference on the held-out
    /// noise seeds, if the objective has any.
    pub fn held_out(&self, x: &[f64], trained: Option<f64>) -> Option<HeldOut> {
        let JobObjective::Differentiator(o) = &self.objective else {
            return None;
        };
        let test = o.held_out()?;
        let cost = |x: &[f64]| Some(test.cost(x)).filter(|c| c.is_finite());
        let (tuned, reference) = (cost(x), cost(&self.reference));
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) if b > 0.0 => Some(a / b),
            _ => None,
        };
        Some(HeldOut {
            seeds: o.holdout_seeds().to_vec(),
            tuned_cost: tuned,
            reference_cost: reference,
            cost_ratio: ratio(tuned, reference),
            held_out_over_training: ratio(tuned, trained),
        })
    }

    /// The configured step of the objective's scenario, in s.
    pub fn base_step(&self) -> f64 {
        match (&self.objective, &self.spec.objective) {
            // validated: an `"auto"` step is resolved
            (JobObjective::Differentiator(o), _) => o.scenario().step,
            (_, ObjectiveSpec::Controller { scenario, .. }) => scenario.step,
            (JobObjective::Controller(_), ObjectiveSpec::Differentiator { .. }) => {
                unreachable!("a job's objective is built from its spec")
            }
        }
    }

    /// The record of a finished (or interrupted) run.
    pub fn record(&self, out: &Outcome, threads: usize, tool_version: &str) -> TunedRecord {
        let tuned = self.assess(&out.best);
        let reference = self.assess(&self.reference);
        let cost_ratio = match (tuned.cost, reference.cost) {
            (Some(t), Some(r)) if r > 0.0 => Some(t / r),
            _ => None,
        };
        let held_out = self.held_out(&out.best, tuned.cost);
        let verdicts = crate::verdicts::verdicts(self, &out.best);
        let reference_verdicts = crate::verdicts::reference_verdicts(self);
        TunedRecord {
            schema_version: RECORD_VERSION,
            tool_version: tool_version.to_string(),
            name: self.spec.name.clone(),
            description: self.spec.description.clone(),
            method: self.kind(&out.best),
            tuned,
            reference,
            cost_ratio,
            held_out,
            verdicts,
            reference_verdicts,
            config: self.spec.clone(),
            config_hash: Some(self.stamp().hash),
            iterations: out.iterations,
            evaluations: out.evaluations,
            termination: out.termination,
            interrupted: out.termination == Termination::Interrupted,
            wall_time_s: out.elapsed_s,
            threads,
        }
    }
}
