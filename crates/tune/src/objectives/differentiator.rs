//! A differentiator on a scenario: a weighted sum of its error indices.

use serde::{Deserialize, Serialize};
use sim::batch::sond_batch;
use sim::spec::MethodParams;
use sim::{InputGrid, Method, Metrics, Scenario, Scheme, Sond};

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
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            mse: 0.0,
            iae: 0.0,
            itae: 0.0,
            itse: 0.0,
            peak: 0.0,
        }
    }
}

impl Weights {
    /// (name, weight) pairs, in order.
    pub fn pairs(&self) -> [(&'static str, f64); 5] {
        [
            ("mse", self.mse),
            ("iae", self.iae),
            ("itae", self.itae),
            ("itse", self.itse),
            ("peak", self.peak),
        ]
    }

    /// The weighted sum of the indices in `m`.
    pub fn cost(&self, m: &Metrics) -> f64 {
        self.mse * m.mse
            + self.iae * m.iae
            + self.itae * m.itae
            + self.itse * m.itse
            + self.peak * m.peak_after_settle
    }

    /// The index values that the weights multiply, by name.
    pub fn terms(m: &Metrics) -> [(&'static str, f64); 5] {
        [
            ("mse", m.mse),
            ("iae", m.iae),
            ("itae", m.itae),
            ("itse", m.itse),
            ("peak", m.peak_after_settle),
        ]
    }
}

/// Tunes the free parameters of one method of a scenario at the scenario's step.
pub struct DifferentiatorObjective {
    scenario: Scenario,
    template: MethodParams,
    names: Vec<String>,
    grid: InputGrid,
    weights: Weights,
    max_step_wn: Option<f64>,
}

impl DifferentiatorObjective {
    /// `template` holds every parameter; `names` are the free ones, in the space's order.
    /// With `max_step_wn`, a candidate whose linearised ωn times the step exceeds it is
    /// refused (penalised): the step would not resolve its dynamics.
    pub fn new(
        scenario: Scenario,
        template: MethodParams,
        names: Vec<String>,
        weights: Weights,
        max_step_wn: Option<f64>,
    ) -> Self {
        // The input is sampled once, here, and shared by every evaluation.
        let grid = scenario.grid(0);
        Self {
            scenario,
            template,
            names,
            grid,
            weights,
            max_step_wn,
        }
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

    /// The method for `x`, validated and checked against `max_step_wn`.
    fn method(&self, x: &[f64]) -> Result<Method, String> {
        let method = self.params(x).build().map_err(|e| e.to_string())?;
        if let (Some(limit), Some(lin)) = (self.max_step_wn, method.linearisation()) {
            let hw = lin.wn * self.grid.step();
            if hw > limit {
                return Err(format!(
                    "h·ωn = {hw:.4} exceeds max_step_wn = {limit}: the step does not resolve this candidate"
                ));
            }
        }
        Ok(method)
    }

    fn metrics(&self, x: &[f64]) -> Result<Metrics, String> {
        self.method(x)?
            .evaluate(&self.grid, self.scenario.window)
            .map_err(|e| e.to_string())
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
        self.metrics(x).map_or(f64::NAN, |m| self.weights.cost(&m))
    }

    /// SONDs on an RK4 grid go through the batch path (`sim::batch`, bit-identical to
    /// the scalar one); everything else one by one.
    fn cost_many(&self, xs: &[&[f64]]) -> Vec<f64> {
        if !matches!(self.template, MethodParams::Sond(_)) || self.grid.scheme() != Scheme::Rk4 {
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
        let mut results = sond_batch(&valid, &self.grid, self.scenario.window).into_iter();
        methods
            .iter()
            .map(|m| match m {
                Some(_) => results
                    .next()
                    .expect("one result per valid candidate")
                    .map_or(f64::NAN, |r| self.weights.cost(&r)),
                None => f64::NAN,
            })
            .collect()
    }

    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.metrics(x) {
            Ok(m) => Evaluation {
                cost: self.weights.cost(&m),
                breakdown: Weights::terms(&m)
                    .iter()
                    .map(|(n, v)| (n.to_string(), *v))
                    .collect(),
                failure: None,
            },
            Err(e) => Evaluation {
                cost: f64::NAN,
                breakdown: vec![],
                failure: Some(e),
            },
        }
    }
}
