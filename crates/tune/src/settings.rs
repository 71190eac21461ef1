//! Solver settings and stopping rules, as written in tuning configs: the solver's rules and
//! budgets over its stages (each stage's settings are in its file under `stage/`).

use serde::{Deserialize, Serialize};
use sim::limits::{at_most, Limits};
use sim::spec::Problem;

pub use crate::stage::SolverSettings;
use crate::stage::StartFrom;

impl SolverSettings {
    /// Every broken rule, as (field path below `solver`, message): each stage's in order
    /// (a multistart's `starts` before its stage's).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for p in self.plan() {
            if let StartFrom::Multistart(0) = p.from {
                out.push(("solver.starts".into(), "0: must be ≥ 1".into()));
            }
            out.extend(p.settings.problems(p.at));
        }
        out
    }

    /// The size-like fields above their limits (`solver.pso.particles`, `solver.starts`).
    pub fn limit_problems(&self, limits: &Limits) -> Vec<Problem> {
        let mut out = Vec::new();
        for p in self.plan() {
            out.extend(p.settings.limit_problems(p.at, limits));
            if let StartFrom::Multistart(n) = p.from {
                at_most(
                    &mut out,
                    "solver.starts",
                    "starts",
                    n as f64,
                    limits.max_starts,
                    "max_starts",
                );
            }
        }
        out
    }

    /// Total iteration budget over the stages (stalls end sooner).
    pub fn iterations(&self) -> u64 {
        self.plan().iter().map(|p| p.settings.iterations()).sum()
    }

    /// Most cost evaluations the stages can make with `dims` free parameters, from the
    /// settings alone: the sum of the stages' ([`crate::stage::StageModel::max_evaluations`]).
    pub fn max_evaluations(&self, dims: usize) -> f64 {
        self.plan()
            .iter()
            .map(|p| p.settings.max_evaluations(dims, p.from.count()))
            .sum()
    }

    /// Most cost evaluations of one iteration (a stop rule is checked after each): the
    /// largest of the stages'.
    pub fn evaluations_per_iteration(&self, dims: usize) -> f64 {
        self.plan()
            .iter()
            .map(|p| p.settings.evaluations_per_iteration(dims, p.from.count()))
            .fold(0.0, f64::max)
    }
}

/// When a run stops, besides each stage's own iteration budget.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StopRules {
    /// Stop once this many cost evaluations have been made (checked after each iteration).
    pub max_evaluations: Option<u64>,
    /// A stage stalls when its best cost has not improved by more than
    /// `stall_tolerance` (relative) over this many iterations (default 40; 0 = never).
    pub stall_iterations: u64,
    /// Relative improvement that counts against a stall (default 1e-9).
    pub stall_tolerance: f64,
    /// Stop once the best cost is at or below this.
    pub target_cost: Option<f64>,
    /// Stop after this much wall time, in s (the only rule that depends on the machine).
    pub wall_time_s: Option<f64>,
}

impl Default for StopRules {
    fn default() -> Self {
        Self {
            max_evaluations: None,
            stall_iterations: 40,
            stall_tolerance: 1e-9,
            target_cost: None,
            wall_time_s: None,
        }
    }
}

impl StopRules {
    /// Every broken rule, as (field path below `stop`, message).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if !(self.stall_tolerance.is_finite() && self.stall_tolerance >= 0.0) {
            out.push((
                "stop.stall_tolerance".into(),
                format!("{}: must be finite and ≥ 0", self.stall_tolerance),
            ));
        }
        if let Some(t) = self.target_cost {
            if !t.is_finite() {
                out.push(("stop.target_cost".into(), format!("{t}: must be finite")));
            }
        }
        if let Some(w) = self.wall_time_s {
            if !(w.is_finite() && w > 0.0) {
                out.push(("stop.wall_time_s".into(), format!("{w}: must be > 0 s")));
            }
        }
        if self.max_evaluations == Some(0) {
            out.push(("stop.max_evaluations".into(), "0: must be ≥ 1".into()));
        }
        out
    }
}
