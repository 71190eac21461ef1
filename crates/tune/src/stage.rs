//! The solver stages a run is made of, stepped one iteration at a time through
//! argmin's `Solver::init` / `Solver::next_iter`, with state that serialises exactly.

use argmin::core::{IterState, PopulationState, Problem, Solver, State, TerminationStatus};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::bridge::{Bridge, Coordinates};
use crate::error::TuneError;
use crate::objective::Objective;
use crate::point::Point;
use crate::settings::{NmSettings, PsoSettings};
use crate::space::{fold, Space};
use std::sync::atomic::AtomicU64;

type Pso = ParticleSwarm<Point, f64, Xoshiro256PlusPlus>;
type Nm = NelderMead<Point, f64>;
type NmState = IterState<Point, (), (), (), (), f64>;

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

/// A swarm between iterations: everything `next_iter` reads, and nothing else.
///
/// (argmin's own states hold ±∞ in fields this loop never reads, which JSON cannot
/// carry; they are rebuilt from these fields at every step.)
#[derive(Clone, Serialize, Deserialize)]
pub struct SwarmStage {
    solver: Pso,
    population: Vec<Particle<Point, f64>>,
    best: Particle<Point, f64>,
}

/// One Nelder–Mead simplex between iterations.
#[derive(Clone, Serialize, Deserialize)]
pub struct SimplexRun {
    solver: Nm,
    best: Point,
    best_cost: f64,
    converged: bool,
}

/// What a stage of a solver's sequence is made of: what a checkpoint's stage must match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A swarm of this many particles.
    Swarm(usize),
    /// This many Nelder–Mead simplices.
    Simplices(usize),
}

/// A stage between iterations.
#[derive(Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stage {
    /// Particle swarm (boxed: its solver holds the bounds and the best point inline).
    Pso(Box<SwarmStage>),
    /// One or more Nelder–Mead simplices in lockstep.
    Nm {
        /// The simplices.
        runs: Vec<SimplexRun>,
    },
}

impl Stage {
    /// Initialise a swarm (evaluates every particle once).
    pub fn pso(ctx: &Ctx<'_>, dim: usize, s: &PsoSettings, seed: u64) -> Result<Self, TuneError> {
        let rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut solver: Pso = ParticleSwarm::new(
            (Point::new(&vec![0.0; dim]), Point::new(&vec![1.0; dim])),
            s.particles,
        )
        .with_rng_generator(rng)
        .with_inertia_factor(s.inertia)
        .and_then(|p| p.with_cognitive_factor(s.cognitive))
        .and_then(|p| p.with_social_factor(s.social))
        .map_err(solver_err)?;
        let mut problem = Problem::new(ctx.bridge(Coordinates::Unit));
        let (mut state, _) = solver
            .init(&mut problem, PopulationState::new())
            .map_err(solver_err)?;
        Ok(Stage::Pso(Box::new(SwarmStage {
            solver,
            population: state.take_population().unwrap_or_default(),
            best: state.individual.expect("PSO init sets the best particle"),
        })))
    }

    /// Initialise simplices around each start (unit coordinates); each vertex is
    /// evaluated once.
    pub fn nm(ctx: &Ctx<'_>, starts: &[Vec<f64>], s: &NmSettings) -> Result<Self, TuneError> {
        let runs = starts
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
        Ok(Stage::Nm { runs })
    }

    /// One iteration. Returns true when the stage's own convergence test holds
    /// (every simplex converged; a swarm never says so).
    pub fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError> {
        match self {
            Stage::Pso(sw) => {
                let mut problem = Problem::new(ctx.bridge(Coordinates::Unit));
                let state = PopulationState::new()
                    .individual(sw.best.clone())
                    .cost(sw.best.cost)
                    .population(std::mem::take(&mut sw.population));
                let (mut state, _) = sw
                    .solver
                    .next_iter(&mut problem, state)
                    .map_err(solver_err)?;
                sw.population = state.take_population().unwrap_or_default();
                sw.best = state.individual.expect("PSO keeps a best particle");
                Ok(false)
            }
            Stage::Nm { runs } => {
                runs.par_iter_mut().filter(|r| !r.converged).try_for_each(
                    |r| -> Result<(), TuneError> {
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
                    },
                )?;
                Ok(runs.iter().all(|r| r.converged))
            }
        }
    }

    /// The best candidate so far, in unit coordinates, and its cost. Ties go to the
    /// first run, so the answer does not depend on scheduling.
    pub fn best(&self) -> (Vec<f64>, f64) {
        match self {
            Stage::Pso(sw) => (sw.best.position.to_vec(), sw.best.cost),
            Stage::Nm { runs } => {
                let r = runs
                    .iter()
                    .reduce(|a, b| if b.best_cost < a.best_cost { b } else { a })
                    .expect("at least one start");
                (r.best.iter().map(|z| fold(*z)).collect(), r.best_cost)
            }
        }
    }

    /// Swarm spread (RMS distance of the particles from the best, unit coordinates)
    /// or simplex size (largest vertex distance from the best vertex, over all runs).
    pub fn spread(&self) -> f64 {
        let dist = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt()
        };
        match self {
            Stage::Pso(sw) => {
                let n = sw.population.len().max(1) as f64;
                (sw.population
                    .iter()
                    .map(|p| dist(&p.position, &sw.best.position).powi(2))
                    .sum::<f64>()
                    / n)
                    .sqrt()
            }
            Stage::Nm { runs } => runs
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
                .fold(0.0, f64::max),
        }
    }

    /// Whether this stage (read from a checkpoint) has `shape` over `dim` coordinates
    /// everywhere the solvers index: every point of a swarm (positions, velocities, bests,
    /// bounds) or of a simplex (dim + 1 vertices). argmin keeps its solvers' fields
    /// private; their serialised form is public, so that is what is measured.
    pub fn check(&self, dim: usize, shape: Shape) -> Result<(), String> {
        let v = serde_json::to_value(self).map_err(|e| e.to_string())?;
        let points = |at: &str, v: &Value| -> Result<(), String> {
            match v.as_array() {
                Some(a) if a.len() == dim => Ok(()),
                Some(a) => Err(format!("{at} has {} coordinates, not {dim}", a.len())),
                None => Err(format!("{at} is not a list of coordinates")),
            }
        };
        let particle = |at: &str, p: &Value| -> Result<(), String> {
            for f in ["position", "velocity", "best_position"] {
                points(&format!("{at}.{f}"), &p[f])?;
            }
            Ok(())
        };
        match (self, shape) {
            (Stage::Pso(sw), Shape::Swarm(n)) => {
                if sw.population.len() != n || v["solver"]["num_particles"] != n {
                    return Err(format!(
                        "the swarm has {} particles; the config asks for {n}",
                        sw.population.len()
                    ));
                }
                points("solver.bounds[0]", &v["solver"]["bounds"][0])?;
                points("solver.bounds[1]", &v["solver"]["bounds"][1])?;
                for (i, p) in v["population"].as_array().into_iter().flatten().enumerate() {
                    particle(&format!("population[{i}]"), p)?;
                }
                particle("best", &v["best"])
            }
            (Stage::Nm { runs }, Shape::Simplices(n)) => {
                if runs.len() != n {
                    return Err(format!("{} simplices; the config asks for {n}", runs.len()));
                }
                for (i, r) in v["runs"].as_array().into_iter().flatten().enumerate() {
                    points(&format!("runs[{i}].best"), &r["best"])?;
                    let vertices = r["solver"]["params"].as_array();
                    if vertices.map(Vec::len) != Some(dim + 1) {
                        return Err(format!(
                            "runs[{i}]: the simplex has {} vertices, not {}",
                            vertices.map_or(0, Vec::len),
                            dim + 1
                        ));
                    }
                    for (j, p) in vertices.into_iter().flatten().enumerate() {
                        points(&format!("runs[{i}].solver.params[{j}]"), &p[0])?;
                    }
                }
                Ok(())
            }
            (stage, Shape::Swarm(_)) => Err(format!(
                "a {} stage where the solver runs a particle swarm",
                stage.name()
            )),
            (stage, Shape::Simplices(_)) => Err(format!(
                "a {} stage where the solver runs Nelder–Mead",
                stage.name()
            )),
        }
    }

    /// Name for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Stage::Pso(_) => "pso",
            Stage::Nm { .. } => "nelder_mead",
        }
    }
}

/// `n` seeded uniform points in the unit box.
pub fn random_starts(dim: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(0.0..1.0)).collect())
        .collect()
}
