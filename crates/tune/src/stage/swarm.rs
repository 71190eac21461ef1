//! The particle swarm stage: argmin's `ParticleSwarm` in the unit box, stepped one
//! iteration at a time through `Solver::next_iter`.

use argmin::core::{PopulationState, Problem, Solver, State};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use sim::limits::{at_most, Limits};

use super::{dist, points, solver_err, Ctx, StageModel, Start};
use crate::bridge::Coordinates;
use crate::error::TuneError;
use crate::point::Point;

type Pso = ParticleSwarm<Point, f64, Xoshiro256PlusPlus>;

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

/// A swarm between iterations: everything `next_iter` reads, and nothing else.
///
/// (argmin's own states hold ±∞ in fields this loop never reads, which JSON cannot
/// carry; they are rebuilt from these fields at every step.)
#[derive(Clone, Serialize, Deserialize)]
pub struct Swarm {
    solver: Pso,
    population: Vec<Particle<Point, f64>>,
    best: Particle<Point, f64>,
}

impl StageModel for Swarm {
    type Settings = PsoSettings;

    fn problems(p: &PsoSettings, at: &str) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if p.particles < 2 {
            out.push((
                format!("{at}.particles"),
                format!("{}: must be ≥ 2", p.particles),
            ));
        }
        if p.iterations < 1 {
            out.push((format!("{at}.iterations"), "0: must be ≥ 1".into()));
        }
        for (n, v) in [
            ("inertia", p.inertia),
            ("cognitive", p.cognitive),
            ("social", p.social),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                out.push((format!("{at}.{n}"), format!("{v}: must be finite and ≥ 0")));
            }
        }
        out
    }

    fn limit_problems(p: &PsoSettings, at: &str, limits: &Limits) -> Vec<sim::spec::Problem> {
        let mut out = Vec::new();
        at_most(
            &mut out,
            format!("{at}.particles"),
            "particles",
            p.particles as f64,
            limits.max_particles,
            "max_particles",
        );
        out
    }

    fn iterations(p: &PsoSettings) -> u64 {
        p.iterations
    }

    /// Every particle at the start and once per iteration.
    fn max_evaluations(p: &PsoSettings, _dims: usize, _starts: usize) -> f64 {
        p.particles as f64 * (p.iterations as f64 + 1.0)
    }

    fn evaluations_per_iteration(p: &PsoSettings, _dims: usize, _starts: usize) -> f64 {
        p.particles as f64
    }

    /// A swarm seeded by the run's seed over the whole box (the start points are not used);
    /// every particle is evaluated once.
    fn init(ctx: &Ctx<'_>, s: &PsoSettings, start: &Start<'_>) -> Result<Self, TuneError> {
        let dim = ctx.space.dim();
        let rng = Xoshiro256PlusPlus::seed_from_u64(start.seed);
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
        Ok(Swarm {
            solver,
            population: state.take_population().unwrap_or_default(),
            best: state.individual.expect("PSO init sets the best particle"),
        })
    }

    /// One move of every particle; a swarm never says it has converged.
    fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError> {
        let mut problem = Problem::new(ctx.bridge(Coordinates::Unit));
        let state = PopulationState::new()
            .individual(self.best.clone())
            .cost(self.best.cost)
            .population(std::mem::take(&mut self.population));
        let (mut state, _) = self
            .solver
            .next_iter(&mut problem, state)
            .map_err(solver_err)?;
        self.population = state.take_population().unwrap_or_default();
        self.best = state.individual.expect("PSO keeps a best particle");
        Ok(false)
    }

    fn best(&self) -> (Vec<f64>, f64) {
        (self.best.position.to_vec(), self.best.cost)
    }

    /// RMS distance of the particles from the best.
    fn spread(&self) -> f64 {
        let n = self.population.len().max(1) as f64;
        (self
            .population
            .iter()
            .map(|p| dist(&p.position, &self.best.position).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    }

    /// Every point of the swarm (positions, velocities, bests, bounds) has `dim`
    /// coordinates and it has the configured number of particles. argmin keeps its
    /// solver's fields private; their serialised form is public, so that is what is
    /// measured.
    fn check(&self, dim: usize, s: &PsoSettings, _starts: usize) -> Result<(), String> {
        let v = serde_json::to_value(self).map_err(|e| e.to_string())?;
        let n = s.particles;
        if self.population.len() != n || v["solver"]["num_particles"] != n {
            return Err(format!(
                "the swarm has {} particles; the config asks for {n}",
                self.population.len()
            ));
        }
        let particle = |at: &str, p: &serde_json::Value| -> Result<(), String> {
            for f in ["position", "velocity", "best_position"] {
                points(&format!("{at}.{f}"), &p[f], dim)?;
            }
            Ok(())
        };
        points("solver.bounds[0]", &v["solver"]["bounds"][0], dim)?;
        points("solver.bounds[1]", &v["solver"]["bounds"][1], dim)?;
        for (i, p) in v["population"].as_array().into_iter().flatten().enumerate() {
            particle(&format!("population[{i}]"), p)?;
        }
        particle("best", &v["best"])
    }
}
