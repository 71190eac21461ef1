//! A controller on its plant: a weighted sum of closed-loop figures, optionally over
//! seeded variations of the plant parameters (the robust variant).

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sim::adrc::Controller;
use sim::control_metrics::ControlMetrics;
use sim::control_scenario::ControlScenario;
use sim::control_spec::{edited, ControlScenarioSpec, ControllerField};

use crate::objective::{Evaluation, Objective};

/// Weights of the closed-loop figures in the cost (each ≥ 0, at least one > 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ControlWeights {
    /// Weight of ∫t|e|dt (default 0).
    pub itae: f64,
    /// Weight of ∫|e|dt (default 0).
    pub iae: f64,
    /// Weight of ∫e²dt (default 0).
    pub ise: f64,
    /// Weight of ∫u²dt in V²·s (default 0).
    pub isu: f64,
    /// Weight of max |u| in V (default 0).
    pub max_abs_u: f64,
    /// Weight of the overshoot in % (default 0).
    pub overshoot_percent: f64,
}

impl ControlWeights {
    /// (name, weight) pairs, in order.
    pub fn pairs(&self) -> [(&'static str, f64); 6] {
        [
            ("itae", self.itae),
            ("iae", self.iae),
            ("ise", self.ise),
            ("isu", self.isu),
            ("max_abs_u", self.max_abs_u),
            ("overshoot_percent", self.overshoot_percent),
        ]
    }

    /// The figures the weights multiply, by name.
    pub fn terms(m: &ControlMetrics) -> [(&'static str, f64); 6] {
        [
            ("itae", m.itae),
            ("iae", m.iae),
            ("ise", m.ise),
            ("isu", m.isu),
            ("max_abs_u", m.max_abs_u),
            ("overshoot_percent", m.overshoot_percent),
        ]
    }

    /// The weighted sum.
    pub fn cost(&self, m: &ControlMetrics) -> f64 {
        self.pairs()
            .iter()
            .zip(Self::terms(m))
            .map(|((_, w), (_, v))| w * v)
            .sum()
    }
}

/// How the costs over several plants combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// The mean cost.
    #[default]
    Mean,
    /// The largest cost.
    Worst,
}

/// The robust variant: every candidate runs on the nominal plant and on `samples`
/// seeded plants whose parameters vary uniformly within ±fraction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// Plant parameter (a field of `plant`, e.g. `jeq`) → relative variation (0 < v < 1).
    pub variations: BTreeMap<String, f64>,
    /// Number of varied plants (≥ 1).
    pub samples: usize,
    /// Seed of the variations (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Mean (default) or worst case over the plants.
    #[serde(default)]
    pub aggregate: Aggregate,
}

/// Draw the varied plants: each is the nominal `plant` object with the listed
/// parameters scaled by (1 + v·U(−1, 1)).
pub fn plant_variants(nominal: &Value, robust: &RobustSpec) -> Vec<Value> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(robust.seed);
    (0..robust.samples)
        .map(|_| {
            let mut p = nominal.clone();
            for (name, v) in &robust.variations {
                let f = 1.0 + v * rng.random_range(-1.0..=1.0);
                if let Some(x) = p.get_mut(name) {
                    if let Some(n) = x.as_f64() {
                        *x = Value::from(n * f);
                    }
                }
            }
            p
        })
        .collect()
}

/// `tracking+law+observer`: the kinds of a controller scenario document's three blocks
/// (`?` for one it lacks), as tuned records and messages name a controller.
pub fn parts(doc: &Value) -> String {
    let kind = |part: &str| doc["controller"][part]["kind"].as_str().unwrap_or("?");
    format!("{}+{}+{}", kind("tracking"), kind("law"), kind("observer"))
}

/// Set the number at `path` (dot-separated object keys) in `doc`; false if absent.
pub fn set_path(doc: &mut Value, path: &str, v: f64) -> bool {
    let mut node = doc;
    for seg in path.split('.') {
        match node.get_mut(seg) {
            Some(n) => node = n,
            None => return false,
        }
    }
    if node.is_number() {
        *node = Value::from(v);
        true
    } else {
        false
    }
}

/// The number at `path` in `doc`.
pub fn get_path(doc: &Value, path: &str) -> Option<f64> {
    path.split('.').try_fold(doc, |n, seg| n.get(seg))?.as_f64()
}

/// Every number under `node`, by dotted path (`prefix.key…`).
pub fn numbers(node: &Value, prefix: &str, out: &mut BTreeMap<String, f64>) {
    match node {
        Value::Number(n) => {
            if let Some(v) = n.as_f64() {
                out.insert(prefix.to_string(), v);
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                numbers(v, &p, out);
            }
        }
        _ => {}
    }
}

/// Tunes controller gains (free parameters named by their path in the controller
/// scenario, e.g. `controller.law.k11`) on the nominal plant and its variations.
pub struct ControllerObjective {
    template: Value,
    names: Vec<String>,
    plants: Vec<Value>,
    weights: ControlWeights,
    aggregate: Aggregate,
    /// When every free parameter is a number of the controller (a block's parameter,
    /// `b0`, `u_max`): the reference scenario validated once on each plant, and where
    /// each free parameter goes in its controller. A candidate is then this scenario
    /// with its gains set on the validated controller ([`control_spec::edited`]: the
    /// rules of the config, without re-reading it), and [`Objective::cost_many`] runs
    /// the candidates of one plant in lockstep ([`ControlScenario::evaluate_many`]).
    held: Option<Held>,
}

/// The validated reference scenario on each plant, and the free parameters' fields.
struct Held {
    scenarios: Vec<ControlScenario>,
    fields: Vec<ControllerField>,
}

impl ControllerObjective {
    /// `template` is a valid controller scenario; `names` the free paths (validated).
    pub fn new(
        template: &ControlScenarioSpec,
        names: Vec<String>,
        weights: ControlWeights,
        robust: Option<&RobustSpec>,
    ) -> Self {
        let template = serde_json::to_value(template).expect("specs serialise");
        let mut plants = vec![template["plant"].clone()];
        if let Some(r) = robust {
            plants.extend(plant_variants(&template["plant"], r));
        }
        let mut o = Self {
            template,
            names,
            plants,
            weights,
            aggregate: robust.map_or(Aggregate::Mean, |r| r.aggregate),
            held: None,
        };
        o.held = o.held();
        o
    }

    /// The reference scenario on each plant and the free fields, if every free path is
    /// a number of the controller and the reference is valid on every plant.
    fn held(&self) -> Option<Held> {
        let reference: Vec<f64> = self
            .names
            .iter()
            .map(|n| get_path(&self.template, n))
            .collect::<Option<_>>()?;
        let scenarios = (0..self.plants.len())
            .map(|i| self.scenario_from_config(&reference, i).ok())
            .collect::<Option<Vec<_>>>()?;
        let controller = &scenarios[0].closed_loop.controller;
        let fields = self
            .names
            .iter()
            .map(|n| ControllerField::at(controller, n))
            .collect::<Option<_>>()?;
        Some(Held { scenarios, fields })
    }

    /// The scenario with the free parameters set to `x`, on plant `plant` (0 = nominal).
    pub fn document(&self, x: &[f64], plant: usize) -> Value {
        let mut doc = self.template.clone();
        doc["plant"] = self.plants[plant].clone();
        for (name, v) in self.names.iter().zip(x) {
            let known = set_path(&mut doc, name, *v);
            debug_assert!(known, "free paths are validated");
        }
        doc
    }

    /// The validated scenario for `x` on plant `plant`: the reference scenario with the
    /// candidate's controller where the free parameters are all the controller's, else
    /// [`Self::document`] validated.
    pub fn scenario(&self, x: &[f64], plant: usize) -> Result<ControlScenario, String> {
        match &self.held {
            Some(held) => {
                let mut s = held.scenarios[plant].clone();
                s.closed_loop.controller = self.controller(held, x, plant)?;
                Ok(s)
            }
            None => self.scenario_from_config(x, plant),
        }
    }

    /// [`Self::document`] read and validated as a config is (what [`Self::scenario`]
    /// gives, the slow way).
    pub fn scenario_from_config(&self, x: &[f64], plant: usize) -> Result<ControlScenario, String> {
        let spec: ControlScenarioSpec =
            serde_json::from_value(self.document(x, plant)).map_err(|e| e.to_string())?;
        spec.validate().map_err(|e| e.to_string())
    }

    /// The candidate `x`'s controller on plant `plant`, its gains set on the held one. A
    /// number that is not finite is refused as the config path refuses it (JSON has no
    /// NaN or infinity).
    fn controller(&self, held: &Held, x: &[f64], plant: usize) -> Result<Controller, String> {
        if let Some((n, v)) = self.names.iter().zip(x).find(|(_, v)| !v.is_finite()) {
            return Err(format!("{n}: {v} is not a finite number"));
        }
        let set: Vec<(ControllerField, f64)> =
            held.fields.iter().copied().zip(x.iter().copied()).collect();
        edited(&held.scenarios[plant].closed_loop.controller, &set).map_err(|e| e.to_string())
    }

    /// Number of plants each candidate runs on.
    pub fn plants(&self) -> usize {
        self.plants.len()
    }

    /// The cost weights.
    pub fn weights(&self) -> ControlWeights {
        self.weights
    }

    fn per_plant(&self, x: &[f64]) -> Result<Vec<ControlMetrics>, String> {
        (0..self.plants.len())
            .map(|i| {
                self.scenario(x, i)?
                    .evaluate(0)
                    .map_err(|e| format!("plant {i}: {e}"))
            })
            .collect()
    }

    fn combine(&self, costs: impl Iterator<Item = f64>) -> f64 {
        let v: Vec<f64> = costs.collect();
        match self.aggregate {
            Aggregate::Mean => v.iter().sum::<f64>() / v.len() as f64,
            Aggregate::Worst => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

impl Objective for ControllerObjective {
    /// In lockstep per plant where every free parameter is a controller's; each cost is
    /// [`Objective::cost`]'s, bit for bit.
    fn cost_many(&self, xs: &[&[f64]]) -> Vec<f64> {
        let Some(held) = &self.held else {
            return xs.iter().map(|x| self.cost(x)).collect();
        };
        // per candidate, its figures on each plant so far (None: it failed)
        let mut figures: Vec<Option<Vec<ControlMetrics>>> = vec![Some(Vec::new()); xs.len()];
        for (plant, s) in held.scenarios.iter().enumerate() {
            let mut who = Vec::with_capacity(xs.len());
            let mut controllers = Vec::with_capacity(xs.len());
            for (i, x) in xs.iter().enumerate() {
                if figures[i].is_none() {
                    continue;
                }
                match self.controller(held, x, plant) {
                    Ok(c) => {
                        who.push(i);
                        controllers.push(c);
                    }
                    Err(_) => figures[i] = None,
                }
            }
            for (i, m) in who.into_iter().zip(s.evaluate_many(&controllers, 0)) {
                match (m, &mut figures[i]) {
                    (Ok(m), Some(v)) => v.push(m),
                    _ => figures[i] = None,
                }
            }
        }
        figures
            .into_iter()
            .map(|ms| match ms {
                Some(ms) => self.combine(ms.iter().map(|m| self.weights.cost(m))),
                None => f64::NAN,
            })
            .collect()
    }

    fn cost(&self, x: &[f64]) -> f64 {
        match self.per_plant(x) {
            Ok(ms) => self.combine(ms.iter().map(|m| self.weights.cost(m))),
            Err(_) => f64::NAN,
        }
    }

    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.per_plant(x) {
            Ok(ms) => {
                // The breakdown is the nominal plant's figures.
                let breakdown = ControlWeights::terms(&ms[0])
                    .iter()
                    .map(|(n, v)| (n.to_string(), *v))
                    .collect();
                Evaluation {
                    cost: self.combine(ms.iter().map(|m| self.weights.cost(m))),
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
