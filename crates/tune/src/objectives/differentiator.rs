//! A differentiator on a scenario: a weighted sum of its error indices.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};
use sim::batch::sond_batch;
use sim::spec::MethodParams;
use sim::stepping::Mode;
use sim::tradeoff::{clean_run, noisy_run, LagNoise};
use sim::{InputGrid, Method, Metrics, Scenario, Scheme, Sond};

use super::controller::Aggregate;

use crate::objective::{Evaluation, Objective};

/// Weights of the indices in the cost (each ≥ 0, at least one > 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// Weight of the MSE (default 0).
    pub mse: f64,
    /// Weight of the IAE (default 0).
    pub iae: f64,
    /// Weight of the ITAE (default 0).
    pub itae: f64,
    /// Weight of the ITSE (default 0).
    pub itse: f64,
    /// Weight of the peak |e| after the settle time (default 0).
    pub peak: f64,
    /// Weight of the lag error: the MSE on the clean input, without the noise (default 0;
    /// see `sim::tradeoff`).
    pub lag: f64,
    /// Weight of the noise error: the mean square of what the noise adds to the estimate
    /// (default 0; see `sim::tradeoff`).
    pub noise: f64,
    /// Weight of the ground-truth-free fidelity, the RMS of the measured input minus the
    /// integrated estimate and its best offset (default 0; needs no true derivative).
    pub fidelity: f64,
    /// Weight γ of the estimate's total variation per sample (default 0; needs no true
    /// derivative). `gamma_rule` in the objective sets it by PyNumDiff's rule.
    pub tv: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            mse: 0.0,
            iae: 0.0,
            itae: 0.0,
            itse: 0.0,
            peak: 0.0,
            lag: 0.0,
            noise: 0.0,
            fidelity: 0.0,
            tv: 0.0,
        }
    }
}

impl Weights {
    /// (name, weight) pairs, in order: the [`Weights::TRUTH`] indices that need the true
    /// derivative first, then the ground-truth-free ones.
    pub fn pairs(&self) -> [(&'static str, f64); 9] {
        [
            ("mse", self.mse),
            ("iae", self.iae),
            ("itae", self.itae),
            ("itse", self.itse),
            ("peak", self.peak),
            ("lag", self.lag),
            ("noise", self.noise),
            ("fidelity", self.fidelity),
            ("tv", self.tv),
        ]
    }

    /// How many of [`Weights::pairs`] (the first) need the true derivative.
    pub const TRUTH: usize = 7;

    /// Whether the cost uses an index that needs the true derivative.
    pub fn needs_truth(&self) -> bool {
        self.pairs()[..Self::TRUTH].iter().any(|(_, w)| *w != 0.0)
    }

    /// Whether the cost uses the lag/noise split (two runs per seed: clean and noisy).
    pub fn uses_split(&self) -> bool {
        self.lag != 0.0 || self.noise != 0.0
    }

    /// Whether the cost uses no index that needs the true derivative (reports label such a
    /// cost ground-truth-free).
    pub fn is_ground_truth_free(&self) -> bool {
        !self.needs_truth()
    }

    /// The weighted sum of the indices in `m`.
    ///
    /// An index with weight 0 is left out (not added as 0·x): a scenario without a true
    /// derivative has NaN error indices, and a ground-truth-free cost must not see them.
    pub fn cost(&self, m: &Metrics, split: Option<LagNoise>) -> f64 {
        let mut sum = 0.0;
        for ((_, w), (_, v)) in self.pairs().iter().zip(Self::terms(m, split)) {
            if *w != 0.0 {
                sum += w * v;
            }
        }
        sum
    }

    /// The index values that the weights multiply, by name (the split's NaN when it was
    /// not computed).
    pub fn terms(m: &Metrics, split: Option<LagNoise>) -> [(&'static str, f64); 9] {
        let split = split.unwrap_or(LagNoise {
            lag: f64::NAN,
            noise: f64::NAN,
        });
        [
            ("mse", m.mse),
            ("iae", m.iae),
            ("itae", m.itae),
            ("itse", m.itse),
            ("peak", m.peak_after_settle),
            ("lag", split.lag),
            ("noise", split.noise),
            ("fidelity", m.fidelity),
            ("tv", m.total_variation),
        ]
    }
}

/// Tunes the free parameters of one method of a scenario at the scenario's step.
pub struct DifferentiatorObjective {
    scenario: Scenario,
    template: MethodParams,
    names: Vec<String>,
    /// The noise seeds (empty: the scenario's own).
    seeds: Vec<u64>,
    /// The input of each noise seed, sampled once, at the first evaluation (so that
    /// validating a config samples nothing), and shared by every evaluation after it.
    grids: OnceLock<Vec<InputGrid>>,
    /// The clean input (no noise), for the lag/noise split, sampled at its first use.
    clean: OnceLock<InputGrid>,
    aggregate: Aggregate,
    weights: Weights,
    max_step_wn: Option<f64>,
    /// Noise seeds held out of the tuning, evaluated only when a set is assessed.
    holdout: Vec<u64>,
}

impl DifferentiatorObjective {
    /// `template` holds every parameter; `names` are the free ones, in the space's order.
    /// With `max_step_wn`, a candidate whose linearised ωn times the step exceeds it is
    /// refused (penalised): the step would not resolve its dynamics.
    ///
    /// `seeds` are the noise seeds the cost is taken over (empty: the scenario's own), and
    /// `aggregate` how the costs of the seeds combine.
    pub fn new(
        scenario: Scenario,
        template: MethodParams,
        names: Vec<String>,
        weights: Weights,
        max_step_wn: Option<f64>,
        seeds: &[u64],
        aggregate: Aggregate,
    ) -> Self {
        Self {
            scenario,
            template,
            names,
            seeds: seeds.to_vec(),
            grids: OnceLock::new(),
            clean: OnceLock::new(),
            aggregate,
            weights,
            max_step_wn,
            holdout: Vec::new(),
        }
    }

    /// The objective with `seeds` held out of the tuning (see [`Self::held_out`]).
    pub fn holding_out(mut self, seeds: &[u64]) -> Self {
        self.holdout = seeds.to_vec();
        self
    }

    /// The held-out noise seeds (none unless the config names some).
    pub fn holdout_seeds(&self) -> &[u64] {
        &self.holdout
    }

    /// The same objective on the held-out seeds instead of the training ones (their inputs
    /// sampled at its first evaluation), if there are any.
    pub fn held_out(&self) -> Option<DifferentiatorObjective> {
        (!self.holdout.is_empty())
            .then(|| self.variant(self.scenario.clone(), self.max_step_wn, &self.holdout))
    }

    /// The same method, names, weights and aggregation on another scenario and seeds (their
    /// inputs sampled at its first evaluation).
    fn variant(&self, scenario: Scenario, max_step_wn: Option<f64>, seeds: &[u64]) -> Self {
        DifferentiatorObjective::new(
            scenario,
            self.template.clone(),
            self.names.clone(),
            self.weights,
            max_step_wn,
            seeds,
            self.aggregate,
        )
    }

    /// Number of noise realisations each candidate runs on.
    pub fn seeds(&self) -> usize {
        self.seeds.len().max(1)
    }

    /// The inputs, sampled at the first call.
    fn grids(&self) -> &[InputGrid] {
        self.grids.get_or_init(|| {
            if self.seeds.is_empty() {
                vec![self.scenario.grid(0)]
            } else {
                self.seeds
                    .iter()
                    .map(|s| self.scenario.grid_with_seed(0, *s))
                    .collect()
            }
        })
    }

    /// The method's parameters with the free ones set to `x`.
    pub fn params(&self, x: &[f64]) -> MethodParams {
        let mut p = self.template.clone();
        for (name, v) in self.names.iter().zip(x) {
            let known = p.set(name, *v);
            debug_assert!(known, "free parameter names are validated");
        }
        p
    }

    /// The same objective at the base step halved `halvings` times (the convergence
    /// check's finer steps): every noise seed's input sampled again at that step.
    pub fn at_halvings(&self, halvings: u32) -> DifferentiatorObjective {
        let mut scenario = self.scenario.clone();
        scenario.step = self.scenario.step_at(halvings);
        scenario.steps = self.scenario.steps << halvings;
        self.variant(scenario, None, &self.seeds)
    }

    /// The free parameters' names, in the space's order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The method for `x`, validated and checked against `max_step_wn`.
    pub fn method(&self, x: &[f64]) -> Result<Method, String> {
        let method = self
            .params(x)
            .build_at(self.scenario.sample_period())
            .map_err(|e| e.to_string())?;
        if let (Some(limit), Some(lin)) = (self.max_step_wn, method.linearisation()) {
            let hw = lin.wn * self.scenario.step;
            if hw > limit {
                return Err(format!(
                    "h·ωn = {hw:.4} exceeds max_step_wn = {limit}: the step does not resolve this candidate"
                ));
            }
        }
        Ok(method)
    }

    /// The indices on every seed's input (and the lag/noise split when the weights use it).
    fn metrics(&self, x: &[f64]) -> Result<Vec<(Metrics, Option<LagNoise>)>, String> {
        let m = self.method(x)?;
        let window = self.scenario.window;
        // the lag/noise split: the clean run once (it does not depend on the seed), then one
        // run per seed that gives the indices and the noise part together
        let clean = if self.weights.uses_split() {
            let grid = self.clean.get_or_init(|| self.scenario.clean_grid());
            Some(clean_run(&m, grid, window).map_err(|e| e.to_string())?)
        } else {
            None
        };
        self.grids()
            .iter()
            .map(|g| match &clean {
                Some(c) => noisy_run(&m, g, window, c)
                    .map(|(metrics, split)| (metrics, Some(split)))
                    .map_err(|e| e.to_string()),
                None => m
                    .evaluate(g, window)
                    .map(|metrics| (metrics, None))
                    .map_err(|e| e.to_string()),
            })
            .collect()
    }

    /// The costs of the seeds, combined.
    fn combine(&self, costs: impl Iterator<Item = f64>) -> f64 {
        let v: Vec<f64> = costs.collect();
        match self.aggregate {
            Aggregate::Mean => v.iter().sum::<f64>() / v.len() as f64,
            Aggregate::Worst => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// The cost weights.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// The scenario it evaluates on.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

impl Objective for DifferentiatorObjective {
    fn cost(&self, x: &[f64]) -> f64 {
        self.metrics(x).map_or(f64::NAN, |ms| {
            self.combine(ms.iter().map(|(m, split)| self.weights.cost(m, *split)))
        })
    }

    /// SONDs on a continuous RK4 input go through the batch path (`sim::batch`,
    /// bit-identical to the scalar one); everything else one by one.
    fn cost_many(&self, xs: &[&[f64]]) -> Vec<f64> {
        let batchable = matches!(self.template, MethodParams::Sond(_))
            && !self.weights.uses_split()
            && matches!(self.scenario.mode, Mode::Continuous)
            && self.scenario.scheme == Scheme::Rk4;
        if !batchable {
            return xs.iter().map(|x| self.cost(x)).collect();
        }
        let methods: Vec<Option<Sond>> = xs
            .iter()
            .map(|x| match self.method(x) {
                Ok(Method::Sond(s)) => Some(s),
                _ => None,
            })
            .collect();
        let valid: Vec<Sond> = methods.iter().flatten().copied().collect();
        // costs[seed][candidate] over the valid candidates
        let per_seed: Vec<Vec<f64>> = self
            .grids()
            .iter()
            .map(|g| {
                sond_batch(&valid, g, self.scenario.window)
                    .into_iter()
                    .map(|r| r.map_or(f64::NAN, |m| self.weights.cost(&m, None)))
                    .collect()
            })
            .collect();
        let mut next = 0;
        methods
            .iter()
            .map(|m| match m {
                Some(_) => {
                    let i = next;
                    next += 1;
                    let costs: Vec<f64> = per_seed.iter().map(|c| c[i]).collect();
                    if costs.iter().any(|c| c.is_nan()) {
                        f64::NAN
                    } else {
                        self.combine(costs.into_iter())
                    }
                }
                None => f64::NAN,
            })
            .collect()
    }

    /// The breakdown is the mean of the indices over the seeds (for a worst-case
    /// objective: the worst seed's indices).
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.metrics(x) {
            Ok(ms) => {
                let costs: Vec<f64> = ms
                    .iter()
                    .map(|(m, split)| self.weights.cost(m, *split))
                    .collect();
                let terms: Vec<[(&str, f64); 9]> = ms
                    .iter()
                    .map(|(m, split)| Weights::terms(m, *split))
                    .collect();
                let breakdown: Vec<(String, f64)> = match self.aggregate {
                    Aggregate::Mean => (0..9)
                        .map(|j| {
                            let mean =
                                terms.iter().map(|t| t[j].1).sum::<f64>() / terms.len() as f64;
                            (terms[0][j].0.to_string(), mean)
                        })
                        .collect(),
                    Aggregate::Worst => {
                        let w = (0..costs.len())
                            .fold(0, |b, i| if costs[i] > costs[b] { i } else { b });
                        terms[w].iter().map(|(n, v)| (n.to_string(), *v)).collect()
                    }
                };
                // The error indices where there is a true derivative; the ground-truth-free
                // ones where the cost uses them.
                let free = self.weights.fidelity != 0.0 || self.weights.tv != 0.0;
                let breakdown = breakdown
                    .into_iter()
                    .enumerate()
                    .filter(|(j, (_, v))| {
                        if *j < Weights::TRUTH {
                            !v.is_nan()
                        } else {
                            free
                        }
                    })
                    .map(|(_, p)| p)
                    .collect();
                Evaluation {
                    cost: self.combine(costs.into_iter()),
                    breakdown,
                    failure: None,
                }
            }
            Err(e) => Evaluation {
                cost: f64::NAN,
                breakdown: vec![],
                failure: Some(e),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::GammaRule;
    use sim::spec::ScenarioSpec;

    /// A linear TD (ζ = 1) on `signal` plus white noise (RMS 0.01 to 499 Hz), sampled at
    /// 1 kHz, its ωn scanned on a log grid under the true MSE and under the
    /// ground-truth-free objective (fidelity + γ·TV, γ by PyNumDiff's rule for `cutoff`):
    /// (ωn minimising the MSE, ωn minimising the free cost, MSE there / minimal MSE).
    fn scan(signal: &str, cutoff: f64) -> (f64, f64, f64) {
        let spec: ScenarioSpec = serde_json::from_str(&format!(
            r#"{{ "name": "gtf", "signal": {signal},
                "noise": [{{ "kind": "band_limited", "rms": 0.01, "f_low": 0, "f_high": 499, "lines": 2000 }}],
                "mode": {{ "kind": "sampled", "ts": 0.001 }}, "horizon": 3.0,
                "metrics": {{ "start": 0.5, "settle_time": 0.5 }},
                "methods": [{{ "method": {{ "kind": "linear_td", "wn": 50, "zeta": 1 }} }}] }}"#
        ))
        .unwrap();
        let s = spec.validate().unwrap();
        let template = spec.methods[0].method.clone();
        let objective = |w: Weights| {
            DifferentiatorObjective::new(
                s.clone(),
                template.clone(),
                vec!["wn".into()],
                w,
                None,
                &[1, 2],
                Aggregate::Mean,
            )
        };
        let mse = objective(Weights {
            mse: 1.0,
            ..Weights::default()
        });
        let gamma = GammaRule { cutoff_hz: cutoff }.gamma(0.001);
        let free = objective(Weights {
            fidelity: 1.0,
            tv: gamma,
            ..Weights::default()
        });
        let grid: Vec<f64> = (0..=80)
            .map(|i| 10f64.powf(1.0 + 2.0 * i as f64 / 80.0))
            .collect();
        let argmin = |o: &DifferentiatorObjective| {
            grid.iter()
                .map(|&wn| (wn, o.cost(&[wn])))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap()
        };
        let (wn_mse, best) = argmin(&mse);
        let (wn_free, _) = argmin(&free);
        (wn_mse, wn_free, mse.cost(&[wn_free]) / best)
    }

    /// The ground-truth-free objective's optimum, on two synthetic cases where the truth
    /// is known, lies within a factor 2 of the true-error optimum in ωn, and its true MSE
    /// within a factor 2 of the least MSE (measured on this grid: sine 1 Hz ωn 0.60×, MSE
    /// 1.82×; chirp 0.5 → 3 Hz ωn 0.71×, MSE 1.26×, the figures docs/configs.md states).
    /// It errs towards the smoother estimate, as the TV term asks.
    #[test]
    fn the_ground_truth_free_optimum_lies_near_the_true_error_optimum() {
        for (signal, cutoff) in [
            (r#"{ "kind": "sine", "amplitude": 1, "frequency": 1 }"#, 1.0),
            (
                r#"{ "kind": "chirp", "amplitude": 1, "f_start": 0.5, "f_end": 3, "duration": 3 }"#,
                3.0,
            ),
        ] {
            let (wn_mse, wn_free, ratio) = scan(signal, cutoff);
            eprintln!(
                "{signal}: ωn {wn_mse:.1} (MSE) vs {wn_free:.1} (free), MSE ratio {ratio:.3}"
            );
            let q = wn_free / wn_mse;
            assert!((0.5..=2.0).contains(&q), "{signal}: ωn ratio {q}");
            assert!(ratio <= 2.0, "{signal}: MSE ratio {ratio}");
        }
    }
}
