//! Solver settings and stopping rules, as written in tuning configs.

use serde::{Deserialize, Serialize};
use sim::limits::{at_most, Limits};
use sim::spec::Problem;

/// Particle swarm settings (argmin `ParticleSwarm`, SPSO-2011 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PsoSettings {
    /// Swarm size (default 40, ≥ 2).
    pub particles: usize,
    /// Iterations of the swarm (default 200, ≥ 1).
    pub iterations: u64,
    /// Inertia weight (default 1/(2 ln 2) ≈ 0.721).
    pub inertia: f64,
    /// Pull to each particle's best (default ½ + ln 2 ≈ 1.193).
    pub cognitive: f64,
    /// Pull to the swarm's best (default ½ + ln 2 ≈ 1.193).
    pub social: f64,
}

impl Default for PsoSettings {
    fn default() -> Self {
        Self {
            particles: 40,
            iterations: 200,
            inertia: 1.0 / (2.0 * std::f64::consts::LN_2),
            cognitive: 0.5 + std::f64::consts::LN_2,
            social: 0.5 + std::f64::consts::LN_2,
        }
    }
}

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

/// Which solver runs, tagged by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SolverSettings {
    /// Particle swarm only.
    Pso {
        /// Swarm settings.
        #[serde(default)]
        pso: PsoSettings,
    },
    /// Nelder–Mead from the reference parameters (or the box centre if they are outside it).
    NelderMead {
        /// Simplex settings.
        #[serde(default)]
        nm: NmSettings,
    },
    /// Particle swarm, then a Nelder–Mead polish from the swarm's best.
    PsoNm {
        /// Swarm settings.
        #[serde(default)]
        pso: PsoSettings,
        /// Polish settings (default initial step 0.02).
        #[serde(default = "polish_default")]
        polish: NmSettings,
    },
    /// Nelder–Mead from several seeded starts (the first at the reference), run in
    /// lockstep and in parallel; the best wins.
    MultistartNm {
        /// Number of starts (default 8, ≥ 1).
        #[serde(default = "starts_default")]
        starts: usize,
        /// Simplex settings.
        #[serde(default)]
        nm: NmSettings,
    },
}

fn polish_default() -> NmSettings {
    NmSettings {
        initial_step: 0.02,
        ..NmSettings::default()
    }
}

fn starts_default() -> usize {
    8
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings::PsoNm {
            pso: PsoSettings::default(),
            polish: polish_default(),
        }
    }
}

impl SolverSettings {
    /// Name as written in configs.
    pub fn name(&self) -> &'static str {
        match self {
            SolverSettings::Pso { .. } => "pso",
            SolverSettings::NelderMead { .. } => "nelder_mead",
            SolverSettings::PsoNm { .. } => "pso_nm",
            SolverSettings::MultistartNm { .. } => "multistart_nm",
        }
    }

    /// Every broken rule, as (field path below `solver`, message).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut pso = |prefix: &str, p: &PsoSettings| {
            if p.particles < 2 {
                out.push((
                    format!("{prefix}.particles"),
                    format!("{}: must be ≥ 2", p.particles),
                ));
            }
            if p.iterations < 1 {
                out.push((format!("{prefix}.iterations"), "0: must be ≥ 1".into()));
            }
            for (n, v) in [
                ("inertia", p.inertia),
                ("cognitive", p.cognitive),
                ("social", p.social),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    out.push((
                        format!("{prefix}.{n}"),
                        format!("{v}: must be finite and ≥ 0"),
                    ));
                }
            }
        };
        let mut nm_rules = Vec::new();
        let mut nm = |prefix: &str, n: &NmSettings| {
            if n.iterations < 1 {
                nm_rules.push((format!("{prefix}.iterations"), "0: must be ≥ 1".into()));
            }
            if !(n.initial_step > 0.0 && n.initial_step <= 1.0) {
                nm_rules.push((
                    format!("{prefix}.initial_step"),
                    format!("{}: must satisfy 0 < initial_step ≤ 1", n.initial_step),
                ));
            }
            if !(n.sd_tolerance.is_finite() && n.sd_tolerance >= 0.0) {
                nm_rules.push((
                    format!("{prefix}.sd_tolerance"),
                    format!("{}: must be finite and ≥ 0", n.sd_tolerance),
                ));
            }
        };
        match self {
            SolverSettings::Pso { pso: p } => pso("solver.pso", p),
            SolverSettings::NelderMead { nm: n } => nm("solver.nm", n),
            SolverSettings::PsoNm { pso: p, polish } => {
                pso("solver.pso", p);
                nm("solver.polish", polish);
            }
            SolverSettings::MultistartNm { starts, nm: n } => {
                if *starts < 1 {
                    out.push(("solver.starts".into(), "0: must be ≥ 1".into()));
                }
                nm("solver.nm", n);
            }
        }
        out.extend(nm_rules);
        out
    }

    /// The size-like fields above their limits (`solver.pso.particles`, `solver.starts`).
    pub fn limit_problems(&self, limits: &Limits) -> Vec<Problem> {
        let mut out = Vec::new();
        match self {
            SolverSettings::Pso { pso } | SolverSettings::PsoNm { pso, .. } => at_most(
                &mut out,
                "solver.pso.particles",
                "particles",
                pso.particles as f64,
                limits.max_particles,
                "max_particles",
            ),
            SolverSettings::MultistartNm { starts, .. } => at_most(
                &mut out,
                "solver.starts",
                "starts",
                *starts as f64,
                limits.max_starts,
                "max_starts",
            ),
            SolverSettings::NelderMead { .. } => {}
        }
        out
    }

    /// Most cost evaluations the stages can make with `dims` free parameters, from the
    /// settings alone: a swarm evaluates every particle at its start and once per
    /// iteration; a Nelder–Mead simplex its d + 1 vertices, then at most d + 2 points per
    /// iteration (reflection, expansion or contraction, and a shrink's d).
    pub fn max_evaluations(&self, dims: usize) -> f64 {
        let d = dims as f64;
        let pso = |p: &PsoSettings| p.particles as f64 * (p.iterations as f64 + 1.0);
        let nm = |n: &NmSettings| (d + 1.0) + n.iterations as f64 * (d + 2.0);
        match self {
            SolverSettings::Pso { pso: p } => pso(p),
            SolverSettings::NelderMead { nm: n } => nm(n),
            SolverSettings::PsoNm { pso: p, polish } => pso(p) + nm(polish),
            SolverSettings::MultistartNm { starts, nm: n } => *starts as f64 * nm(n),
        }
    }

    /// Most cost evaluations of one iteration (a stop rule is checked after each).
    pub fn evaluations_per_iteration(&self, dims: usize) -> f64 {
        let step = dims as f64 + 2.0;
        match self {
            SolverSettings::Pso { pso } => pso.particles as f64,
            SolverSettings::NelderMead { .. } => step,
            SolverSettings::PsoNm { pso, .. } => (pso.particles as f64).max(step),
            SolverSettings::MultistartNm { starts, .. } => *starts as f64 * step,
        }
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
