//! The solver stages a run is made of, stepped one iteration at a time, with state that
//! serialises exactly (a checkpoint holds the current stage).
//!
//! A stage is its own file: its settings as written in a config (a serde struct with
//! `deny_unknown_fields` and a default), its state between iterations (serde, every field a
//! resumed step reads), and a [`StageModel`] impl (validation listing every broken rule,
//! budgets, init, one `step`, `best`, `spread`, and the `check` of a state read from a
//! checkpoint); then its `mod` line below and one line in the registry (`stages!` below),
//! from which the checkpointed [`Stage`], the config's solver of that stage alone
//! ([`SolverSettings`], and so the config schema) and the driver's sequencing follow. A
//! solver made of several stages is a line of the registry's `sequences`.

mod compass;
mod registry;
mod simplex;
mod swarm;

pub use compass::{Compass, CompassSettings};
pub use simplex::{NmSettings, Simplices};
pub use swarm::{PsoSettings, Swarm};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::de::DeserializeOwned;
use serde::Serialize;
use sim::limits::Limits;
use sim::spec::Problem;
use std::sync::atomic::AtomicU64;

use crate::bridge::{Bridge, Coordinates};
use crate::error::TuneError;
use crate::objective::Objective;
use crate::space::Space;

// The registry of stages, the one list of them: each line a stage — its one-stage solver's
// variant and config `kind` (also the stage's name in the log), the config field of its
// settings, its checkpoint tag and its model (in this module) — and below, the solvers made
// of several stages. What it derives is in `registry.rs`.
registry::stages! {
    stages {
        /// Particle swarm only.
        Pso => "pso" {
            /// Swarm settings.
            pso
        }, "pso", Swarm;
        /// Nelder–Mead from the reference parameters (or the box centre if they are outside it).
        NelderMead => "nelder_mead" {
            /// Simplex settings.
            nm
        }, "nm", Simplices;
        /// Compass search from the reference parameters (or the box centre if they are
        /// outside it): polls ± the step along every coordinate, moves to the best point
        /// that lowers the cost, shrinks the step by `contraction` (½ by default) when none does.
        Compass => "compass" {
            /// Compass settings.
            compass
        }, "compass", Compass;
    }
    sequences {
        /// Particle swarm, then a Nelder–Mead polish from the swarm's best.
        PsoNm => "pso_nm" {
            /// Swarm settings.
            #[serde(default)]
            pso: PsoSettings,
            /// Polish settings (default initial step 0.02).
            #[serde(default = "polish_default")]
            polish: NmSettings,
        } => [Pso(pso) from Reference, NelderMead(polish) from Best];
        /// Nelder–Mead from several seeded starts (the first at the reference), run in
        /// lockstep and in parallel; the best wins.
        MultistartNm => "multistart_nm" {
            /// Number of starts (default 8, ≥ 1).
            #[serde(default = "starts_default")]
            starts: usize,
            /// Simplex settings.
            #[serde(default)]
            nm: NmSettings,
        } => [NelderMead(nm) from Multistart(starts)];
    }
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

/// What to do with the type of a solver's settings field
/// ([`crate::settings::SolverSettings::with_field_type`]).
pub trait FieldType {
    /// The result.
    type Out;
    /// Called with the field's type `T`.
    fn of<T: DeserializeOwned>(self) -> Self::Out;
}

/// A solver stage: its settings as a config writes them, and its state between iterations
/// (what a checkpoint holds: everything a resumed `step` reads, and nothing else).
pub trait StageModel: Sized + Clone + Serialize + DeserializeOwned {
    /// Its settings, as written in a config (every field with a default).
    type Settings: Copy
        + std::fmt::Debug
        + PartialEq
        + Default
        + Serialize
        + DeserializeOwned
        + schemars::JsonSchema;

    /// Every broken rule of `s`, as (field path below `at`, message).
    fn problems(s: &Self::Settings, at: &str) -> Vec<(String, String)>;

    /// The size-like fields of `s` above their limits (none by default).
    fn limit_problems(_s: &Self::Settings, _at: &str, _limits: &Limits) -> Vec<Problem> {
        Vec::new()
    }

    /// The stage's iteration budget.
    fn iterations(s: &Self::Settings) -> u64;

    /// Most cost evaluations of the stage with `dims` free parameters from `starts`
    /// points, from the settings alone (the admission of a job counts on it).
    fn max_evaluations(s: &Self::Settings, dims: usize, starts: usize) -> f64;

    /// Most cost evaluations of one iteration.
    fn evaluations_per_iteration(s: &Self::Settings, dims: usize, starts: usize) -> f64;

    /// The stage at its start (its first candidates evaluated).
    fn init(ctx: &Ctx<'_>, s: &Self::Settings, start: &Start<'_>) -> Result<Self, TuneError>;

    /// One iteration. Returns true when the stage's own convergence test holds.
    fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError>;

    /// The best candidate so far, in unit coordinates, and its cost. Ties go to the
    /// first, so the answer does not depend on scheduling.
    fn best(&self) -> (Vec<f64>, f64);

    /// How far apart its candidates still are, in unit coordinates (the log's `spread`).
    fn spread(&self) -> f64;

    /// Whether this state (read from a checkpoint) is one that `s` makes over `dim`
    /// coordinates from `starts` points, everywhere the stage indexes: an error naming
    /// what does not fit, never a panic.
    fn check(&self, dim: usize, s: &Self::Settings, starts: usize) -> Result<(), String>;
}

/// Where a stage of a solver's sequence starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartFrom {
    /// The reference parameters (the box centre if they are outside it).
    Reference,
    /// The best point of the stages before.
    Best,
    /// The reference and this many minus one seeded uniform points.
    Multistart(usize),
}

impl StartFrom {
    /// How many points the settings ask for (a multistart's `starts`, which may be 0 in a
    /// config that is refused): what the budgets count.
    pub fn count(&self) -> usize {
        match self {
            StartFrom::Reference | StartFrom::Best => 1,
            StartFrom::Multistart(n) => *n,
        }
    }

    /// How many points the stage starts from (at least one).
    pub fn starts(&self) -> usize {
        self.count().max(1)
    }
}

/// One stage of a solver's sequence ([`SolverSettings::plan`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StagePlan {
    /// Its settings.
    pub settings: StageSettings,
    /// Where they are in the config, e.g. `solver.polish`.
    pub at: &'static str,
    /// Where it starts.
    pub from: StartFrom,
}

/// What a stage starts from: its points (unit coordinates; a stage that takes one takes
/// the first) and the run's seed.
pub struct Start<'a> {
    /// The start points, at least one.
    pub points: &'a [Vec<f64>],
    /// The seed of every random number of the run.
    pub seed: u64,
}

/// What a stage needs to evaluate candidates.
#[derive(Clone, Copy)]
pub struct Ctx<'a> {
    /// The cost.
    pub objective: &'a dyn Objective,
    /// The free parameters.
    pub space: &'a Space,
    /// Counts every evaluation.
    pub evaluations: &'a AtomicU64,
}

impl<'a> Ctx<'a> {
    fn bridge(&self, coords: Coordinates) -> Bridge<'a> {
        Bridge::new(self.objective, self.space, coords, self.evaluations)
    }
}

fn solver_err(e: argmin::core::Error) -> TuneError {
    TuneError::Solver(e.to_string())
}

/// Euclidean distance.
fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Whether `v` (a serialised point at `at`) has `dim` coordinates.
fn points(at: &str, v: &serde_json::Value, dim: usize) -> Result<(), String> {
    match v.as_array() {
        Some(a) if a.len() == dim => Ok(()),
        Some(a) => Err(format!("{at} has {} coordinates, not {dim}", a.len())),
        None => Err(format!("{at} is not a list of coordinates")),
    }
}

/// `n` seeded uniform points in the unit box.
pub fn random_starts(dim: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(0.0..1.0)).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The solvers that were written by hand before the registry read and write exactly as
    /// they did (the config hash of every config depends on it), and plan the same stages.
    #[test]
    fn the_solvers_before_the_registry_read_and_write_as_they_did() {
        let text = r#"{"kind":"pso_nm","polish":{"initial_step":0.02,"iterations":400,"sd_tolerance":1e-12},"pso":{"cognitive":1.1931471805599454,"inertia":0.7213475204444817,"iterations":200,"particles":40,"social":1.1931471805599454}}"#;
        let s: SolverSettings = serde_json::from_str(text).unwrap();
        assert_eq!(s, SolverSettings::default());
        assert_eq!(
            crate::integrity::canonical_text(&serde_json::to_value(s).unwrap()),
            text
        );
        let plan = s.plan();
        assert_eq!(plan.len(), 2);
        assert_eq!(
            (plan[0].at, plan[0].from, plan[0].settings.name()),
            ("solver.pso", StartFrom::Reference, "pso")
        );
        assert_eq!(
            (plan[1].at, plan[1].from, plan[1].settings.name()),
            ("solver.polish", StartFrom::Best, "nelder_mead")
        );
        let m: SolverSettings = serde_json::from_str(r#"{"kind":"multistart_nm"}"#).unwrap();
        assert_eq!(
            serde_json::to_value(m).unwrap(),
            serde_json::json!({"kind": "multistart_nm", "starts": 8,
                "nm": {"iterations": 400, "initial_step": 0.1, "sd_tolerance": 1e-12}})
        );
        assert_eq!(m.plan()[0].from, StartFrom::Multistart(8));
        for (text, kind) in [
            (r#"{"kind":"pso"}"#, "pso"),
            (r#"{"kind":"nelder_mead"}"#, "nelder_mead"),
        ] {
            let s: SolverSettings = serde_json::from_str(text).unwrap();
            assert_eq!(s.name(), kind);
            assert_eq!(s.plan()[0].from, StartFrom::Reference);
        }
    }
}
