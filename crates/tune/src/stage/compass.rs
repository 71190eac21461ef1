//! The compass search stage (coordinate pattern search; Kolda, Lewis & Torczon,
//! "Optimization by direct search: new perspectives on some classical and modern methods",
//! SIAM Review 45(3), 2003, §3 and Algorithm 3.2), in the unit box.
//!
//! Every iteration polls the 2d points x ± Δ·e_i (a point past a wall of the box is put on
//! the wall; one that lands on x itself is not polled), evaluates them together through the
//! objective's batch path, and moves to the best of them if it lowers the cost (ties to the
//! first in the order +e_1, −e_1, +e_2, …, so the path does not depend on the threads);
//! then Δ grows by `expansion` (at most to 1), else it shrinks by `contraction`. The stage
//! has converged once Δ < `min_step`. It needs no gradient and no random numbers, and
//! every point it evaluates is inside the box: a refinement that, unlike a simplex, cannot
//! collapse in a narrow valley, at the price of 2d evaluations per iteration.

use argmin::core::CostFunction;
use serde::{Deserialize, Serialize};

use super::{points, solver_err, Ctx, StageModel, Start};
use crate::bridge::Coordinates;
use crate::error::TuneError;
use crate::point::Point;

/// Compass search settings, in unit coordinates of the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CompassSettings {
    /// Iterations (default 400, ≥ 1); each polls up to 2d points.
    pub iterations: u64,
    /// First step Δ as a fraction of each bound range (default 0.1, in (0, 1]).
    pub initial_step: f64,
    /// Factor on Δ after a poll that found no lower cost (default 0.5, in (0, 1)).
    pub contraction: f64,
    /// Factor on Δ after a poll that moved (default 1, ≥ 1; Δ stays ≤ 1).
    pub expansion: f64,
    /// Converged once Δ falls below this (default 1e-9, 0 < min_step < initial_step).
    pub min_step: f64,
}

impl Default for CompassSettings {
    fn default() -> Self {
        Self {
            iterations: 400,
            initial_step: 0.1,
            contraction: 0.5,
            expansion: 1.0,
            min_step: 1e-9,
        }
    }
}

/// A compass search between iterations.
#[derive(Clone, Serialize, Deserialize)]
pub struct Compass {
    /// Its settings (the factors and the tolerance a step reads).
    settings: CompassSettings,
    /// The current point, unit coordinates.
    x: Vec<f64>,
    /// Its cost.
    cost: f64,
    /// The step Δ.
    step: f64,
}

impl Compass {
    /// The points of the next poll, in order: x ± Δ·e_i, clamped into the box, without
    /// those that land on x.
    fn poll(&self) -> Vec<Point> {
        let mut out = Vec::with_capacity(2 * self.x.len());
        for i in 0..self.x.len() {
            for sign in [1.0, -1.0] {
                let mut p = self.x.clone();
                p[i] = (p[i] + sign * self.step).clamp(0.0, 1.0);
                if p[i] != self.x[i] {
                    out.push(Point::new(&p));
                }
            }
        }
        out
    }
}

impl StageModel for Compass {
    type Settings = CompassSettings;

    fn problems(s: &CompassSettings, at: &str) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if s.iterations < 1 {
            out.push((format!("{at}.iterations"), "0: must be ≥ 1".into()));
        }
        if !(s.initial_step > 0.0 && s.initial_step <= 1.0) {
            out.push((
                format!("{at}.initial_step"),
                format!("{}: must satisfy 0 < initial_step ≤ 1", s.initial_step),
            ));
        }
        if !(s.contraction > 0.0 && s.contraction < 1.0) {
            out.push((
                format!("{at}.contraction"),
                format!("{}: must satisfy 0 < contraction < 1", s.contraction),
            ));
        }
        if !(s.expansion.is_finite() && s.expansion >= 1.0) {
            out.push((
                format!("{at}.expansion"),
                format!("{}: must be finite and ≥ 1", s.expansion),
            ));
        }
        if !(s.min_step > 0.0 && s.min_step < s.initial_step) {
            out.push((
                format!("{at}.min_step"),
                format!(
                    "{}: must satisfy 0 < min_step < initial_step = {}",
                    s.min_step, s.initial_step
                ),
            ));
        }
        out
    }

    fn iterations(s: &CompassSettings) -> u64 {
        s.iterations
    }

    /// The start, then at most 2d points per iteration.
    fn max_evaluations(s: &CompassSettings, dims: usize, _starts: usize) -> f64 {
        1.0 + s.iterations as f64 * 2.0 * dims as f64
    }

    fn evaluations_per_iteration(_s: &CompassSettings, dims: usize, _starts: usize) -> f64 {
        2.0 * dims as f64
    }

    /// The search at the first start point (clamped into the box), evaluated once.
    fn init(ctx: &Ctx<'_>, s: &CompassSettings, start: &Start<'_>) -> Result<Self, TuneError> {
        let x: Vec<f64> = start.points[0].iter().map(|z| z.clamp(0.0, 1.0)).collect();
        let cost = ctx.bridge(Coordinates::Unit).finite_cost(&x);
        Ok(Compass {
            settings: *s,
            x,
            cost,
            step: s.initial_step,
        })
    }

    fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError> {
        let poll = self.poll();
        let costs = ctx
            .bridge(Coordinates::Unit)
            .bulk_cost(&poll)
            .map_err(solver_err)?;
        let mut best: Option<(usize, f64)> = None;
        for (i, c) in costs.iter().enumerate() {
            if *c < best.map_or(self.cost, |b| b.1) {
                best = Some((i, *c));
            }
        }
        let s = self.settings;
        match best {
            Some((i, c)) => {
                self.x = poll[i].to_vec();
                self.cost = c;
                self.step = (self.step * s.expansion).min(1.0);
            }
            None => self.step *= s.contraction,
        }
        Ok(self.step < s.min_step)
    }

    fn best(&self) -> (Vec<f64>, f64) {
        (self.x.clone(), self.cost)
    }

    /// The step Δ.
    fn spread(&self) -> f64 {
        self.step
    }

    /// The point has `dim` coordinates inside the box, its cost and step are finite and
    /// positive where they must be, and the settings are the config's.
    fn check(&self, dim: usize, s: &CompassSettings, _starts: usize) -> Result<(), String> {
        points("x", &serde_json::json!(self.x), dim)?;
        if let Some(z) = self.x.iter().find(|z| !(0.0..=1.0).contains(*z)) {
            return Err(format!("x: {z} is outside the unit box [0, 1]"));
        }
        if !self.cost.is_finite() {
            return Err(format!("cost {}: must be finite", self.cost));
        }
        if !(self.step > 0.0 && self.step <= 1.0) {
            return Err(format!("step {}: must satisfy 0 < step ≤ 1", self.step));
        }
        if self.settings != *s {
            return Err("its settings are not the config's".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SolverSettings;

    /// Every broken rule is listed, each under its field path.
    #[test]
    fn every_broken_rule_is_listed_by_field() {
        let bad = CompassSettings {
            iterations: 0,
            initial_step: 1.5,
            contraction: 1.0,
            expansion: 0.5,
            min_step: 2.0,
        };
        let fields: Vec<String> = Compass::problems(&bad, "solver.compass")
            .into_iter()
            .map(|(f, _)| f)
            .collect();
        assert_eq!(
            fields,
            [
                "solver.compass.iterations",
                "solver.compass.initial_step",
                "solver.compass.contraction",
                "solver.compass.expansion",
                "solver.compass.min_step",
            ]
        );
        assert!(Compass::problems(&CompassSettings::default(), "s").is_empty());
        let nan = CompassSettings {
            min_step: f64::NAN,
            ..CompassSettings::default()
        };
        assert_eq!(Compass::problems(&nan, "s").len(), 1);
    }

    /// The registry line makes `"kind": "compass"` a solver of the config, its settings
    /// defaulted field by field, unknown fields refused; its problems come with the solver's.
    #[test]
    fn the_registry_line_makes_it_a_solver_of_the_config() {
        let s: SolverSettings =
            serde_json::from_str(r#"{"kind": "compass", "compass": {"contraction": 0.25}}"#)
                .unwrap();
        assert_eq!(
            s,
            SolverSettings::Compass {
                compass: CompassSettings {
                    contraction: 0.25,
                    ..CompassSettings::default()
                }
            }
        );
        assert_eq!(s.name(), "compass");
        assert_eq!(s.iterations(), 400);
        assert_eq!(s.max_evaluations(3), 1.0 + 400.0 * 6.0);
        let e = serde_json::from_str::<SolverSettings>(
            r#"{"kind": "compass", "compass": {"step": 0.1}}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("unknown field `step`"), "{e}");
        let s: SolverSettings =
            serde_json::from_str(r#"{"kind": "compass", "compass": {"iterations": 0}}"#).unwrap();
        assert_eq!(
            s.problems(),
            [(
                "solver.compass.iterations".to_string(),
                "0: must be ≥ 1".to_string()
            )]
        );
    }
}
