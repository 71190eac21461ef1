//! The Nelder–Mead stage: one argmin `NelderMead` simplex per start point, advanced in
//! lockstep and in parallel, candidates reflected into the box.

use argmin::core::{IterState, Problem, Solver, State, TerminationStatus};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{dist, points, solver_err, Ctx, StageModel, Start};
use crate::bridge::{Bridge, Coordinates};
use crate::error::TuneError;
use crate::point::Point;
use crate::space::fold;

type Nm = NelderMead<Point, f64>;
type NmState = IterState<Point, (), (), (), (), f64>;

/// Nelder–Mead settings (argmin `NelderMead`), in unit coordinates of the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NmSettings {
    /// Iterations (default 400, ≥ 1).
    pub iterations: u64,
    /// Edge of the initial simplex as a fraction of each bound range (default 0.1, in (0, 1]).
    pub initial_step: f64,
    /// Stop when the standard deviation of the simplex's costs falls below this (default 1e-12, ≥ 0).
    pub sd_tolerance: f64,
}

impl Default for NmSettings {
    fn default() -> Self {
        Self {
            iterations: 400,
            initial_step: 0.1,
            sd_tolerance: 1e-12,
        }
    }
}

/// One Nelder–Mead simplex between iterations.
#[derive(Clone, Serialize, Deserialize)]
struct SimplexRun {
    solver: Nm,
    best: Point,
    best_cost: f64,
    converged: bool,
}

/// One or more Nelder–Mead simplices between iterations.
#[derive(Clone, Serialize, Deserialize)]
pub struct Simplices {
    runs: Vec<SimplexRun>,
}

impl StageModel for Simplices {
    type Settings = NmSettings;

    fn problems(n: &NmSettings, at: &str) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if n.iterations < 1 {
            out.push((format!("{at}.iterations"), "0: must be ≥ 1".into()));
        }
        if !(n.initial_step > 0.0 && n.initial_step <= 1.0) {
            out.push((
                format!("{at}.initial_step"),
                format!("{}: must satisfy 0 < initial_step ≤ 1", n.initial_step),
            ));
        }
        if !(n.sd_tolerance.is_finite() && n.sd_tolerance >= 0.0) {
            out.push((
                format!("{at}.sd_tolerance"),
                format!("{}: must be finite and ≥ 0", n.sd_tolerance),
            ));
        }
        out
    }

    fn iterations(n: &NmSettings) -> u64 {
        n.iterations
    }

    /// Per simplex its d + 1 vertices, then at most d + 2 points per iteration
    /// (reflection, expansion or contraction, and a shrink's d).
    fn max_evaluations(n: &NmSettings, dims: usize, starts: usize) -> f64 {
        let d = dims as f64;
        starts as f64 * ((d + 1.0) + n.iterations as f64 * (d + 2.0))
    }

    fn evaluations_per_iteration(_n: &NmSettings, dims: usize, starts: usize) -> f64 {
        starts as f64 * (dims as f64 + 2.0)
    }

    /// A simplex around each start point; each vertex is evaluated once.
    fn init(ctx: &Ctx<'_>, s: &NmSettings, start: &Start<'_>) -> Result<Self, TuneError> {
        let runs = start
            .points
            .par_iter()
            .map(|x0| {
                let x0 = Point::new(x0);
                let mut vertices = vec![x0.clone()];
                for i in 0..x0.len() {
                    let mut v = x0.clone();
                    // step inwards so the first simplex lies inside the box
                    v[i] += if x0[i] + s.initial_step <= 1.0 {
                        s.initial_step
                    } else {
                        -s.initial_step
                    };
                    vertices.push(v);
                }
                let mut solver = NelderMead::new(vertices)
                    .with_sd_tolerance(s.sd_tolerance)
                    .map_err(solver_err)?;
                let mut problem = Problem::new(ctx.bridge(Coordinates::Reflected));
                let (state, _) = solver
                    .init(&mut problem, NmState::new())
                    .map_err(solver_err)?;
                Ok(SimplexRun {
                    best: state.get_param().cloned().unwrap_or_else(|| x0.clone()),
                    best_cost: state.get_cost(),
                    solver,
                    converged: false,
                })
            })
            .collect::<Result<Vec<_>, TuneError>>()?;
        Ok(Simplices { runs })
    }

    /// One iteration of every simplex not yet converged; true once all have.
    fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError> {
        self.runs
            .par_iter_mut()
            .filter(|r| !r.converged)
            .try_for_each(|r| -> Result<(), TuneError> {
                let mut problem = Problem::new(ctx.bridge(Coordinates::Reflected));
                let (state, _) = r
                    .solver
                    .next_iter(&mut problem, NmState::new())
                    .map_err(solver_err)?;
                if let Some(p) = state.get_param() {
                    r.best = p.clone();
                    r.best_cost = state.get_cost();
                }
                r.converged = matches!(
                    Solver::<Bridge<'_>, NmState>::terminate(&mut r.solver, &state),
                    TerminationStatus::Terminated(_)
                );
                Ok(())
            })?;
        Ok(self.runs.iter().all(|r| r.converged))
    }

    /// The best of the simplices' best vertices (ties to the first run), folded into the box.
    fn best(&self) -> (Vec<f64>, f64) {
        let r = self
            .runs
            .iter()
            .reduce(|a, b| if b.best_cost < a.best_cost { b } else { a })
            .expect("at least one start");
        (r.best.iter().map(|z| fold(*z)).collect(), r.best_cost)
    }

    /// Simplex size: the largest vertex distance from the best vertex, over all runs.
    fn spread(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| {
                // argmin keeps the simplex private; its serialised form is public.
                let v = serde_json::to_value(&r.solver).unwrap_or_default();
                let best: Vec<f64> = r.best.iter().map(|z| fold(*z)).collect();
                v["params"]
                    .as_array()
                    .map(|vs| {
                        vs.iter()
                            .filter_map(|p| {
                                let x: Vec<f64> = serde_json::from_value(p[0].clone()).ok()?;
                                let u: Vec<f64> = x.iter().map(|z| fold(*z)).collect();
                                Some(dist(&u, &best))
                            })
                            .fold(0.0, f64::max)
                    })
                    .unwrap_or(0.0)
            })
            .fold(0.0, f64::max)
    }

    /// One simplex per start, each of dim + 1 vertices of `dim` coordinates.
    fn check(&self, dim: usize, _s: &NmSettings, starts: usize) -> Result<(), String> {
        let v = serde_json::to_value(self).map_err(|e| e.to_string())?;
        if self.runs.len() != starts {
            return Err(format!(
                "{} simplices; the config asks for {starts}",
                self.runs.len()
            ));
        }
        for (i, r) in v["runs"].as_array().into_iter().flatten().enumerate() {
            points(&format!("runs[{i}].best"), &r["best"], dim)?;
            let vertices = r["solver"]["params"].as_array();
            if vertices.map(Vec::len) != Some(dim + 1) {
                return Err(format!(
                    "runs[{i}]: the simplex has {} vertices, not {}",
                    vertices.map_or(0, Vec::len),
                    dim + 1
                ));
            }
            for (j, p) in vertices.into_iter().flatten().enumerate() {
                points(&format!("runs[{i}].solver.params[{j}]"), &p[0], dim)?;
            }
        }
        Ok(())
    }
}
