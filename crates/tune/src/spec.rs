//! Tuning configs as written in JSON, and their validation into a [`Job`].

use serde::{Deserialize, Serialize};
use sim::limits::{self, at_most, figure, Limits, RunSize};
use sim::spec::{MethodParams, Problem, Problems, ScenarioSpec};

use crate::job::{Job, JobObjective};
use crate::objectives::controller::{
    get_path, Aggregate, ControlWeights, ControllerObjective, RobustSpec,
};
use crate::objectives::differentiator::{DifferentiatorObjective, Weights};
use crate::settings::{SolverSettings, StopRules};
use crate::space::{FreeParam, Space};
use sim::control_spec::ControlScenarioSpec;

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
#[allow(clippy::large_enum_variant)] // one per config, never in a hot path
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
        /// Noise seeds the cost is taken over (default: the scenario's own `noise_seed`).
        #[serde(default)]
        noise_seeds: Vec<u64>,
        /// How the seeds' costs combine: `mean` (default) or `worst`.
        #[serde(default)]
        aggregate: Aggregate,
        /// Noise seeds held out of the tuning (for a recorded noise: windows of the
        /// record): the tuned and the reference set's costs on them are reported beside
        /// the training cost, so over-fitting to the training noise shows (default none).
        #[serde(default)]
        holdout_seeds: Vec<u64>,
        /// Set the weight of `tv` against `fidelity` by PyNumDiff's rule (the
        /// ground-truth-free objective): `weights.tv = weights.fidelity · γ`,
        /// `γ = exp(−1.6·ln f − 0.71·ln Ts − 5.1)` with f the cutoff and Ts the step.
        #[serde(default)]
        gamma_rule: Option<GammaRule>,
    },
    /// A controller's weighted closed-loop figures on its plant (`sond simulate` configs);
    /// free parameters are named by their path in it, e.g. `controller.law.k11`.
    Controller {
        /// The controller scenario; its values are the reference (e.g. the paper's gains).
        scenario: ControlScenarioSpec,
        /// Weights of the figures.
        weights: ControlWeights,
        /// Also run every candidate on seeded variations of the plant.
        #[serde(default)]
        robust: Option<RobustSpec>,
    },
}

/// The rule that weighs the total variation against the fidelity (van Breugel, Kutz &
/// Brunton, "Numerical differentiation of noisy data: a unifying multi-objective
/// optimization framework", IEEE Access 2020, the heuristic PyNumDiff documents).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GammaRule {
    /// The highest frequency of the signal to keep, in Hz (f > 0).
    pub cutoff_hz: f64,
}

impl GammaRule {
    /// γ for sample period `ts`: `exp(−1.6·ln f − 0.71·ln Ts − 5.1)`.
    pub fn gamma(&self, ts: f64) -> f64 {
        (-1.6 * self.cutoff_hz.ln() - 0.71 * ts.ln() - 5.1).exp()
    }

    /// The weights the cost uses: `weights` with `tv = fidelity·γ` at step `ts` where a
    /// rule is given.
    pub fn applied(rule: Option<&GammaRule>, weights: &Weights, ts: f64) -> Weights {
        let mut w = *weights;
        if let Some(g) = rule {
            w.tv = w.fidelity * g.gamma(ts);
        }
        w
    }
}

/// Collects problems with their field paths.
#[derive(Default)]
struct Checker(Vec<Problem>);

impl Checker {
    fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem {
            path: path.into(),
            message: message.into(),
        });
    }

    fn weights(&mut self, prefix: &str, pairs: &[(&'static str, f64)]) {
        for (name, w) in pairs {
            if !(w.is_finite() && *w >= 0.0) {
                self.fail(
                    format!("{prefix}.{name}"),
                    format!("{w}: must be finite and ≥ 0"),
                );
            }
        }
        if pairs.iter().all(|(_, w)| *w == 0.0) {
            self.fail(prefix, "at least one weight must be > 0");
        }
    }

    /// Bounds of every free parameter; `check(name, value)` says whether the parameter
    /// exists (`None`) or why `value` is outside its valid range (`Some(Err)`).
    fn free(
        &mut self,
        free: &[FreeParam],
        (known, limit): (&str, u64),
        check: impl Fn(&str, f64) -> Option<Result<(), String>>,
    ) {
        if free.is_empty() {
            self.fail("free", "must list at least one parameter");
        }
        let before = self.0.len();
        at_most(
            &mut self.0,
            "free",
            "free parameters",
            free.len() as f64,
            limit,
            "max_free",
        );
        if self.0.len() > before {
            return; // each bound is checked on its own: not past the limit
        }
        for (i, p) in free.iter().enumerate() {
            let at = |f: &str| format!("free[{i}].{f}");
            if free[..i].iter().any(|q| q.name == p.name) {
                self.fail(at("name"), format!("`{}` is listed twice", p.name));
            }
            if !(p.lower.is_finite() && p.upper.is_finite()) {
                self.fail(at("lower"), "bounds must be finite numbers");
                continue;
            }
            if p.lower >= p.upper {
                self.fail(
                    at("upper"),
                    format!("{}: must be > lower = {}", p.upper, p.lower),
                );
            }
            if p.log && p.lower <= 0.0 {
                self.fail(
                    at("lower"),
                    format!("{}: must be > 0 on a log scale", p.lower),
                );
            }
            for (bound, v) in [("lower", p.lower), ("upper", p.upper)] {
                match check(&p.name, v) {
                    None => {
                        self.fail(
                            at("name"),
                            format!("`{}` is not a parameter of {known}", p.name),
                        );
                        break;
                    }
                    Some(Err(rule)) => self.fail(
                        at(bound),
                        format!("{v}: outside the valid range of {} ({rule})", p.name),
                    ),
                    Some(Ok(())) => {}
                }
            }
        }
    }
}

impl TuneSpec {
    /// Check every rule under the commands' limits and build the job, or list every
    /// problem found.
    pub fn validate(&self) -> Result<Job, Problems> {
        self.validate_within(&Limits::CLI)
    }

    /// Check every rule and the resource limits (the scenario's before its noise is
    /// realised; the job's from the settings, before any input is sampled) and build
    /// the job, or list every problem found.
    pub fn validate_within(&self, limits: &Limits) -> Result<Job, Problems> {
        let mut c = Checker::default();
        c.0.extend(self.solver.limit_problems(limits));
        if self.schema_version != SCHEMA_VERSION {
            c.fail(
                "schema_version",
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
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
        {
            c.fail(
                "name",
                format!("`{}`: must be non-empty and use only letters, digits, `_` and `-` (it names the output files)", self.name),
            );
        }
        for (path, message) in self
            .solver
            .problems()
            .into_iter()
            .chain(self.stop.problems())
        {
            c.fail(path, message);
        }
        let built = match &self.objective {
            ObjectiveSpec::Differentiator {
                scenario,
                method,
                weights,
                max_step_wn,
                noise_seeds,
                aggregate,
                holdout_seeds,
                gamma_rule,
            } => self.differentiator(
                &mut c,
                limits,
                scenario,
                *method,
                (weights, gamma_rule.as_ref()),
                *max_step_wn,
                (noise_seeds, holdout_seeds, *aggregate),
            ),
            ObjectiveSpec::Controller {
                scenario,
                weights,
                robust,
            } => self.controller(&mut c, limits, scenario, weights, robust.as_ref()),
        };
        match built {
            Some((objective, reference, reference_label)) if c.0.is_empty() => Ok(Job {
                spec: self.clone(),
                space: Space::new(self.free.clone()),
                reference,
                reference_label,
                objective,
            }),
            _ => Err(Problems(c.0)),
        }
    }

    /// The job's work and memory against the limits: `per_evaluation` is the work of
    /// one candidate, `once` the work done once (inputs, final assessment).
    fn job_limits(
        &self,
        c: &mut Checker,
        limits: &Limits,
        (per_evaluation, once, memory): (f64, f64, f64),
        blame: &str,
    ) {
        let dims = self.free.len();
        let solver = self.solver.max_evaluations(dims);
        let evaluations = match self.stop.max_evaluations {
            Some(n) => solver.min(n as f64 + self.solver.evaluations_per_iteration(dims)),
            None => solver,
        };
        at_most(
            &mut c.0,
            format!("objective.{blame}"),
            "work of one candidate evaluation in input samples",
            per_evaluation,
            limits.max_evaluation_work,
            "max_evaluation_work",
        );
        let at = if self.stop.max_evaluations.is_some() {
            "stop.max_evaluations"
        } else {
            "solver"
        };
        at_most(
            &mut c.0,
            at,
            &format!(
                "work of the job ({} evaluations × {} + {} for the inputs and the final \
                 assessment)",
                figure(evaluations),
                figure(per_evaluation),
                figure(once)
            ),
            evaluations * per_evaluation + once,
            limits.max_job_work,
            "max_job_work",
        );
        at_most(
            &mut c.0,
            format!("objective.{blame}"),
            "memory of the job in bytes",
            memory,
            limits.max_memory_bytes,
            "max_memory_bytes",
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn differentiator(
        &self,
        c: &mut Checker,
        limits: &Limits,
        scenario: &ScenarioSpec,
        method: usize,
        (weights, gamma_rule): (&Weights, Option<&GammaRule>),
        max_step_wn: Option<f64>,
        (seeds, holdout, aggregate): (&[u64], &[u64], Aggregate),
    ) -> Option<(JobObjective, Vec<f64>, String)> {
        for (field, list) in [("noise_seeds", seeds), ("holdout_seeds", holdout)] {
            at_most(
                &mut c.0,
                format!("objective.{field}"),
                "noise seeds",
                list.len() as f64,
                limits.max_noise_seeds,
                "max_noise_seeds",
            );
        }
        // (Quadratic in the seeds: only within their limit.)
        let few = (seeds.len() as u64) <= limits.max_noise_seeds
            && (holdout.len() as u64) <= limits.max_noise_seeds;
        for (field, list) in [("noise_seeds", seeds), ("holdout_seeds", holdout)] {
            if let Some(i) = (1..list.len()).find(|&i| few && list[..i].contains(&list[i])) {
                c.fail(
                    format!("objective.{field}[{i}]"),
                    format!("{} is listed twice", list[i]),
                );
            }
        }
        let training: &[u64] = if seeds.is_empty() {
            std::slice::from_ref(&scenario.noise_seed)
        } else {
            seeds
        };
        if let Some(i) = (0..holdout.len()).find(|&i| few && training.contains(&holdout[i])) {
            c.fail(
                format!("objective.holdout_seeds[{i}]"),
                format!(
                    "{} is also a training seed ({}): a held-out seed must not be tuned on",
                    holdout[i],
                    if seeds.is_empty() {
                        "the scenario's noise_seed"
                    } else {
                        "in noise_seeds"
                    }
                ),
            );
        }
        if let Some(m) = max_step_wn {
            if !(m.is_finite() && m > 0.0) {
                c.fail("objective.max_step_wn", format!("{m}: must be > 0"));
            }
        }
        c.weights("objective.weights", &weights.pairs());
        if !scenario.signal.has_derivative() {
            for (name, w) in &weights.pairs()[..Weights::TRUTH] {
                if *w != 0.0 {
                    c.fail(
                        format!("objective.weights.{name}"),
                        format!(
                            "{w}: the scenario's signal has no reference derivative (a measured \
                             signal without derivative_column), so there is no error to weigh: \
                             weigh only fidelity and tv, the ground-truth-free indices (and set \
                             their balance with gamma_rule)"
                        ),
                    );
                }
            }
        }
        if let Some(g) = gamma_rule {
            if !(g.cutoff_hz.is_finite() && g.cutoff_hz > 0.0) {
                c.fail(
                    "objective.gamma_rule.cutoff_hz",
                    format!("{}: must be > 0 Hz", g.cutoff_hz),
                );
            }
            if weights.tv != 0.0 {
                c.fail(
                    "objective.weights.tv",
                    "give weights.tv or gamma_rule, not both: the rule sets tv",
                );
            }
            if weights.fidelity <= 0.0 {
                c.fail(
                    "objective.weights.fidelity",
                    "must be > 0 with gamma_rule: the rule weighs tv against the fidelity",
                );
            }
        }
        let valid = match scenario.validate_within(limits) {
            Ok(s) => Some(s),
            Err(Problems(list)) => {
                for p in list {
                    c.fail(format!("objective.scenario.{}", p.path), p.message);
                }
                None
            }
        };
        if let Some(s) = &valid {
            // A held-out window must share no sample with a training window (an explicit hop
            // shorter than the window overlaps them).
            for p in sim::spec::noise_window_plans(s) {
                for (i, h) in holdout.iter().enumerate() {
                    if let Some(t) = training
                        .iter()
                        .find(|t| h.abs_diff(**t).saturating_mul(p.hop) < p.length)
                    {
                        c.fail(
                            format!("objective.holdout_seeds[{i}]"),
                            format!(
                                "window {h} shares samples with training window {t} (windows of {} \
                                 samples start {} apart): a held-out window must not overlap one \
                                 the tune sees; pick windows at least {} apart, or a hop ≥ {}",
                                p.length,
                                p.hop,
                                p.length.div_ceil(p.hop.max(1)),
                                p.length
                            ),
                        );
                        break;
                    }
                }
            }
            // A recorded noise has as many seeds as its record has windows.
            if let Some(w) = sim::spec::noise_windows(s) {
                for (field, list) in [("noise_seeds", seeds), ("holdout_seeds", holdout)] {
                    for (i, seed) in list
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| !(1..=w).contains(*s))
                    {
                        c.fail(
                            format!("objective.{field}[{i}]"),
                            format!(
                                "{seed}: the scenario's noise record gives {w} window(s) (seed k \
                                 is window k): a seed must be from 1 to {w}"
                            ),
                        );
                    }
                }
            }
            // One method on each seed's input, sampled once; the assessment at the end
            // refines the tuned and the reference set, and runs both on the held-out seeds.
            let size = RunSize {
                // the lag/noise split adds a clean run per parameter set (counted per seed)
                runs: scenario
                    .methods
                    .get(method)
                    .map_or(1.0, |m| m.method.work_weight(scenario.sample_period()))
                    * if weights.uses_split() { 2.0 } else { 1.0 },
                ..scenario.run_size(s.steps as f64, s.step, s.is_sampled())
            };
            let trained = seeds.len().max(1) as f64;
            let n = trained + holdout.len() as f64;
            let samples = size.steps * size.per_step;
            at_most(
                &mut c.0,
                "objective.noise_seeds",
                &format!(
                    "noise work of the inputs ({} seeds × {} noise terms × {} input samples)",
                    figure(n),
                    figure(size.noise_terms),
                    figure(samples)
                ),
                n * samples * size.noise_terms,
                limits.max_noise_work,
                "max_noise_work",
            );
            let memory = n * size.steps * size.grid_bytes_per_step + 2.0 * size.memory();
            let once = n * samples * size.noise_terms
                + 2.0 * size.work()
                + 2.0 * holdout.len() as f64 * samples;
            let blame = if seeds.len() > 1 {
                "noise_seeds"
            } else {
                "scenario.horizon"
            };
            self.job_limits(c, limits, (trained * samples, once, memory), blame);
        }
        let template: Option<MethodParams> = scenario.methods.get(method).map(|m| m.method.clone());
        if template.is_none() {
            c.fail(
                "objective.method",
                format!(
                    "{method}: the scenario has {} method(s)",
                    scenario.methods.len()
                ),
            );
        }
        if let Some(t) = &template {
            let known = format!("{} (it has {})", t.kind(), t.names().join(", "));
            // from the spec itself: a problem elsewhere in the scenario must not make the
            // bounds of a filter's parameters look wrong
            let ts = scenario
                .sample_period()
                .filter(|ts| ts.is_finite() && *ts > 0.0);
            c.free(&self.free, (&known, limits.max_free), |name, v| {
                let mut q = t.clone();
                q.set(name, v)
                    .then(|| q.build_at(ts).map(|_| ()).map_err(|e| e.rule.to_string()))
            });
        }
        // Nothing is built for a refused config (its sizes may be absurd).
        let (scenario, template) = (valid?, template?);
        if !c.0.is_empty() {
            return None;
        }
        let names: Vec<String> = self.free.iter().map(|p| p.name.clone()).collect();
        let reference = names
            .iter()
            .map(|n| template.get(n))
            .collect::<Option<Vec<f64>>>()?;
        let label = scenario.methods[method].label.clone();
        let weights = GammaRule::applied(gamma_rule, weights, scenario.step);
        let objective = DifferentiatorObjective::new(
            scenario,
            template,
            names,
            weights,
            max_step_wn,
            seeds,
            aggregate,
        )
        .holding_out(holdout);
        Some((JobObjective::Differentiator(objective), reference, label))
    }

    fn controller(
        &self,
        c: &mut Checker,
        limits: &Limits,
        scenario: &ControlScenarioSpec,
        weights: &ControlWeights,
        robust: Option<&RobustSpec>,
    ) -> Option<(JobObjective, Vec<f64>, String)> {
        c.weights("objective.weights", &weights.pairs());
        if let Some(r) = robust {
            at_most(
                &mut c.0,
                "objective.robust.samples",
                "varied plants",
                r.samples as f64,
                limits.max_robust_samples,
                "max_robust_samples",
            );
        }
        let valid = match scenario.validate_within(limits) {
            Ok(s) => Some(s),
            Err(Problems(list)) => {
                for p in list {
                    c.fail(format!("objective.scenario.{}", p.path), p.message);
                }
                None
            }
        };
        if let Some(s) = &valid {
            // Every candidate validates its scenario (realising the noise) and runs the
            // loop on each plant; the assessment at the end refines on each plant.
            let size = scenario.run_size(s.steps as f64, s.output_every as f64);
            let plants = 1.0 + robust.map_or(0.0, |r| r.samples as f64);
            let realise = limits::noise_draws(&scenario.noise, scenario.horizon + scenario.step);
            let per_evaluation = plants * (size.base_work() + realise);
            let memory = plants * 4096.0 + size.memory();
            let blame = if robust.is_some() {
                "robust.samples"
            } else {
                "scenario.horizon"
            };
            self.job_limits(
                c,
                limits,
                (per_evaluation, 2.0 * plants * size.work(), memory),
                blame,
            );
        }
        let doc = serde_json::to_value(scenario).expect("specs serialise");
        if let Some(r) = robust {
            if r.samples < 1 {
                c.fail("objective.robust.samples", "0: must be ≥ 1");
            }
            if r.variations.is_empty() {
                c.fail(
                    "objective.robust.variations",
                    "must list at least one plant parameter",
                );
            }
            for (name, v) in &r.variations {
                let at = format!("objective.robust.variations.{name}");
                if get_path(&doc["plant"], name).is_none() {
                    c.fail(at, format!("`{name}` is not a plant parameter"));
                } else if !(v.is_finite() && *v > 0.0 && *v < 1.0) {
                    c.fail(at, format!("{v}: must satisfy 0 < variation < 1"));
                }
            }
        }
        let known = "the controller scenario (name a number by its path, e.g. controller.law.k11)";
        c.free(&self.free, (known, limits.max_free), |name, v| {
            get_path(&doc, name)?;
            let mut d = doc.clone();
            // The noise was checked with the scenario; a bound re-realises it only where
            // it can change what the noise asks for or whether the step resolves it.
            let noise_free =
                !(name.starts_with("noise") || ["step", "horizon", "integrator"].contains(&name));
            if noise_free {
                d["noise"] = serde_json::Value::Array(Vec::new());
            }
            crate::objectives::controller::set_path(&mut d, name, v);
            Some(
                serde_json::from_value::<ControlScenarioSpec>(d)
                    .map_err(|e| e.to_string())
                    .and_then(|s| {
                        s.validate_within(limits)
                            .map(|_| ())
                            .map_err(|e| e.to_string())
                    }),
            )
        });
        // Nothing is built for a refused config: plant_variants would allocate
        // `robust.samples` plants.
        let valid = valid?;
        if !c.0.is_empty() {
            return None;
        }
        let names: Vec<String> = self.free.iter().map(|p| p.name.clone()).collect();
        let reference = names
            .iter()
            .map(|n| get_path(&doc, n))
            .collect::<Option<Vec<f64>>>()?;
        let objective = ControllerObjective::new(scenario, names, *weights, robust);
        Some((JobObjective::Controller(objective), reference, valid.label))
    }
}
