//! The one loop that owns a tuning run: stages, stopping rules, logs, checkpoints.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::bridge::PENALTY;
use crate::error::TuneError;
use crate::integrity::{differences, ConfigStamp};
use crate::objective::Objective;
use crate::settings::{SolverSettings, StopRules};
use crate::space::Space;
use crate::stage::{random_starts, Ctx, Stage, StagePlan, Start, StartFrom};

/// Checkpoint format version (2: the config stamp, and files sealed with a checksum).
pub const CHECKPOINT_VERSION: u32 = 2;

/// Everything a run needs.
pub struct Run<'a> {
    /// The cost.
    pub objective: &'a dyn Objective,
    /// The free parameters.
    pub space: &'a Space,
    /// The solver.
    pub solver: SolverSettings,
    /// Stopping rules.
    pub stop: StopRules,
    /// Seed of every random number in the run.
    pub seed: u64,
    /// Reference parameters (physical), where Nelder–Mead starts; `None` = the box centre.
    pub reference: Option<Vec<f64>>,
    /// Write a checkpoint every this many iterations (0 = never).
    pub checkpoint_every: u64,
    /// The config the run is made from (a [`crate::Job`]'s), carried by its checkpoints: a
    /// resume from a checkpoint of another config is refused, naming what changed.
    pub config: Option<ConfigStamp>,
}

/// One line of the convergence log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogRecord {
    /// Iteration, counted over all stages from 1.
    pub iteration: u64,
    /// The stage that made it (`pso`, `nelder_mead`, `compass`).
    pub stage: String,
    /// Cost evaluations so far.
    pub evaluations: u64,
    /// Best cost so far.
    pub best_cost: f64,
    /// Best parameters so far (physical values, in the space's order).
    pub best_parameters: Vec<f64>,
    /// The free parameters' names, in the order of `best_parameters` (logs written before
    /// it existed have none).
    #[serde(default)]
    pub parameter_names: Vec<String>,
    /// Swarm spread, simplex size or compass step, in unit coordinates.
    pub spread: f64,
    /// Wall time since the run started, in s (the only field that differs between runs).
    pub elapsed_s: f64,
}

/// What the monitor tells the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop now and keep the best so far (Ctrl-C).
    Interrupt,
}

/// Receives the log and the checkpoints; does the I/O the loop does not.
pub trait Monitor {
    /// After every iteration.
    fn iteration(&mut self, rec: &LogRecord) -> Flow;
    /// Every `checkpoint_every` iterations, and when interrupted.
    fn checkpoint(&mut self, ck: &Checkpoint) -> Result<(), String>;
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The last stage used its iteration budget.
    Iterations,
    /// The last stage stalled.
    Stall,
    /// The last stage's own convergence test held (every simplex met its tolerance, or the
    /// compass step fell below its minimum).
    Converged,
    /// The target cost was reached.
    TargetCost,
    /// The evaluation budget was used.
    Evaluations,
    /// The wall-time budget was used.
    WallTime,
    /// Stopped from outside (Ctrl-C); the best so far is kept.
    Interrupted,
    /// Every candidate failed (cost NaN or at the penalty): there is no result, whatever
    /// the stopping rule said.
    Diverged,
}

/// Improvement tracking for the stall rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stall {
    reference: f64,
    since: u64,
}

/// A run between iterations, exactly: resuming from it gives the same run.
#[derive(Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Format version.
    pub version: u32,
    /// The config of the run that wrote it (`None` for a run made without one).
    pub config: Option<ConfigStamp>,
    /// The run's seed.
    pub seed: u64,
    /// The run's solver settings (a resume with other settings is refused).
    pub solver: SolverSettings,
    /// Index of the current stage in the solver's sequence.
    pub stage_index: usize,
    /// Iterations done in the current stage.
    pub stage_iteration: u64,
    /// Iterations done in all.
    pub iteration: u64,
    /// Evaluations done.
    pub evaluations: u64,
    /// Wall time spent before this checkpoint, in s.
    pub elapsed_s: f64,
    /// Stall tracking of the current stage.
    pub stall: Stall,
    /// Best so far, unit coordinates.
    pub best_unit: Vec<f64>,
    /// Best cost so far.
    pub best_cost: f64,
    /// The current stage.
    pub stage: Stage,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Best parameters (physical values, in the space's order).
    pub best: Vec<f64>,
    /// Their cost (finite: failures are penalised).
    pub best_cost: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Evaluations done.
    pub evaluations: u64,
    /// Why it ended.
    pub termination: Termination,
    /// Wall time, in s (including time before a resume).
    pub elapsed_s: f64,
}

impl Run<'_> {
    fn reference_unit(&self) -> Vec<f64> {
        match &self.reference {
            Some(x) if self.space.contains(x) => self.space.to_unit(x),
            _ => vec![0.5; self.space.dim()],
        }
    }

    /// The stage `plan` makes, started where it says: at the reference, at `best_unit`, or
    /// at the reference and seeded uniform points.
    fn init_stage(
        &self,
        ctx: &Ctx<'_>,
        plan: &StagePlan,
        best_unit: &[f64],
    ) -> Result<Stage, TuneError> {
        let points = match plan.from {
            StartFrom::Reference => vec![self.reference_unit()],
            StartFrom::Best => vec![best_unit.to_vec()],
            StartFrom::Multistart(n) => {
                let mut points = vec![self.reference_unit()];
                points.extend(random_starts(
                    self.space.dim(),
                    n.saturating_sub(1),
                    self.seed,
                ));
                points
            }
        };
        let start = Start {
            points: &points,
            seed: self.seed,
        };
        Stage::init(ctx, &plan.settings, &start)
    }

    /// Run from the start.
    pub fn start(
        &self,
        pool: &rayon::ThreadPool,
        monitor: &mut (dyn Monitor + Send),
    ) -> Result<Outcome, TuneError> {
        self.go(pool, monitor, None)
    }

    /// Continue from a checkpoint written by a run of the same job (see [`Run::check`]).
    pub fn resume(
        &self,
        ck: Checkpoint,
        pool: &rayon::ThreadPool,
        monitor: &mut (dyn Monitor + Send),
    ) -> Result<Outcome, TuneError> {
        self.check(&ck)?;
        self.go(pool, monitor, Some(ck))
    }

    /// Whether `ck` can be resumed by this run: its version, its config (the same hash
    /// as this run's; if not, the error lists every field that changed), seed and solver,
    /// and every dimension and counter the loop indexes or subtracts with (an error, never
    /// a panic, for a checkpoint that does not fit).
    pub fn check(&self, ck: &Checkpoint) -> Result<(), TuneError> {
        let refuse = |m: String| Err(TuneError::Checkpoint(m));
        if ck.version != CHECKPOINT_VERSION {
            return refuse(format!(
                "version {} is not {CHECKPOINT_VERSION}",
                ck.version
            ));
        }
        if let Some(mine) = &self.config {
            match &ck.config {
                None => return refuse("it does not say which config wrote it".into()),
                Some(theirs) if !theirs.is_consistent() => {
                    return refuse(
                        "its config hash is not the hash of the config it holds: the file was \
                         edited or damaged"
                            .into(),
                    )
                }
                Some(theirs) if theirs.hash != mine.hash => {
                    let changes = differences(&theirs.canonical, &mine.canonical);
                    let shown: Vec<String> =
                        changes.iter().take(12).map(|c| c.to_string()).collect();
                    let more = match changes.len().saturating_sub(shown.len()) {
                        0 => String::new(),
                        n => format!("; and {n} more"),
                    };
                    return refuse(format!(
                        "the config changed since it was written (config hash {} → {}): {}{more}; \
                         resume with the config it was written with, or start again without --resume",
                        short(&theirs.hash),
                        short(&mine.hash),
                        shown.join("; ")
                    ));
                }
                Some(_) => {}
            }
        }
        if ck.seed != self.seed || ck.solver != self.solver {
            return refuse(
                "it was written by a run with another seed or other solver settings".into(),
            );
        }
        self.check_shape(ck).map_err(TuneError::Checkpoint)
    }

    /// The dimensions and counters of `ck` against this run's space and solver.
    fn check_shape(&self, ck: &Checkpoint) -> Result<(), String> {
        let dim = self.space.dim();
        if ck.best_unit.len() != dim {
            return Err(format!(
                "best_unit has {} coordinates; the config has {dim} free parameters",
                ck.best_unit.len()
            ));
        }
        if let Some(z) = ck.best_unit.iter().find(|z| !(0.0..=1.0).contains(*z)) {
            return Err(format!("best_unit: {z} is outside the unit box [0, 1]"));
        }
        if !ck.best_cost.is_finite() || !ck.elapsed_s.is_finite() || ck.elapsed_s < 0.0 {
            return Err("best_cost and elapsed_s must be finite (elapsed_s ≥ 0)".into());
        }
        let plan = self.solver.plan();
        let Some(stage) = plan.get(ck.stage_index) else {
            return Err(format!(
                "stage_index {}: the solver has {} stage(s)",
                ck.stage_index,
                plan.len()
            ));
        };
        if ck.stage_iteration > ck.iteration || ck.stall.since > ck.stage_iteration {
            return Err(format!(
                "its counters do not fit: stall.since {} ≤ stage_iteration {} ≤ iteration {} \
                 does not hold",
                ck.stall.since, ck.stage_iteration, ck.iteration
            ));
        }
        ck.stage
            .check(dim, stage)
            .map_err(|e| format!("stage: {e}"))
    }

    fn go(
        &self,
        pool: &rayon::ThreadPool,
        monitor: &mut (dyn Monitor + Send),
        resume: Option<Checkpoint>,
    ) -> Result<Outcome, TuneError> {
        // The whole loop runs on one of the pool's threads, so that handing the
        // evaluations to the others costs no cross-pool wake-up every iteration.
        pool.install(|| self.go_on_pool(monitor, resume))
    }

    fn go_on_pool(
        &self,
        monitor: &mut (dyn Monitor + Send),
        resume: Option<Checkpoint>,
    ) -> Result<Outcome, TuneError> {
        let clock = Instant::now();
        let evaluations = AtomicU64::new(0);
        let ctx = Ctx {
            objective: self.objective,
            space: self.space,
            evaluations: &evaluations,
        };
        let plan = self.solver.plan();
        let fresh_stall = |cost: f64| Stall {
            reference: cost,
            since: 0,
        };
        let (mut ck, before) = match resume {
            Some(ck) => {
                evaluations.store(ck.evaluations, Ordering::Relaxed);
                let before = ck.elapsed_s;
                (ck, before)
            }
            None => {
                let stage = self.init_stage(&ctx, &plan[0], &self.reference_unit())?;
                let (best_unit, best_cost) = stage.best();
                (
                    Checkpoint {
                        version: CHECKPOINT_VERSION,
                        config: self.config.clone(),
                        seed: self.seed,
                        solver: self.solver,
                        stage_index: 0,
                        stage_iteration: 0,
                        iteration: 0,
                        evaluations: 0,
                        elapsed_s: 0.0,
                        stall: fresh_stall(best_cost),
                        best_unit,
                        best_cost,
                        stage,
                    },
                    0.0,
                )
            }
        };
        let elapsed = |clock: &Instant| before + clock.elapsed().as_secs_f64();
        let stop = self.stop;
        loop {
            let converged = ck.stage.step(&ctx)?;
            ck.iteration += 1;
            ck.stage_iteration += 1;
            let (unit, cost) = ck.stage.best();
            if cost < ck.best_cost {
                ck.best_cost = cost;
                ck.best_unit = unit;
            }
            if ck.best_cost < ck.stall.reference - stop.stall_tolerance * ck.stall.reference.abs() {
                ck.stall = Stall {
                    reference: ck.best_cost,
                    since: ck.stage_iteration,
                };
            }
            ck.evaluations = evaluations.load(Ordering::Relaxed);
            ck.elapsed_s = elapsed(&clock);
            let rec = LogRecord {
                iteration: ck.iteration,
                stage: ck.stage.name().to_string(),
                evaluations: ck.evaluations,
                best_cost: ck.best_cost,
                best_parameters: self.space.to_physical(&ck.best_unit),
                parameter_names: self.space.free().iter().map(|p| p.name.clone()).collect(),
                spread: ck.stage.spread(),
                elapsed_s: ck.elapsed_s,
            };
            let flow = monitor.iteration(&rec);

            let global = if flow == Flow::Interrupt {
                Some(Termination::Interrupted)
            } else if stop.target_cost.is_some_and(|t| ck.best_cost <= t) {
                Some(Termination::TargetCost)
            } else if stop.max_evaluations.is_some_and(|m| ck.evaluations >= m) {
                Some(Termination::Evaluations)
            } else if stop.wall_time_s.is_some_and(|w| ck.elapsed_s >= w) {
                Some(Termination::WallTime)
            } else {
                None
            };
            let stage_end = if converged {
                Some(Termination::Converged)
            } else if ck.stage_iteration >= plan[ck.stage_index].settings.iterations() {
                Some(Termination::Iterations)
            } else if stop.stall_iterations > 0
                && ck.stage_iteration - ck.stall.since >= stop.stall_iterations
            {
                Some(Termination::Stall)
            } else {
                None
            };
            let finished = global.or(stage_end.filter(|_| ck.stage_index + 1 >= plan.len()));
            if let Some(mut termination) = finished {
                // The best is the least cost of every candidate: at the penalty, all failed.
                if termination != Termination::Interrupted && ck.best_cost >= PENALTY {
                    termination = Termination::Diverged;
                }
                if termination == Termination::Interrupted
                    || (self.checkpoint_every > 0 && ck.iteration % self.checkpoint_every == 0)
                {
                    monitor.checkpoint(&ck).map_err(TuneError::Monitor)?;
                }
                return Ok(Outcome {
                    best: self.space.to_physical(&ck.best_unit),
                    best_cost: ck.best_cost,
                    iterations: ck.iteration,
                    evaluations: ck.evaluations,
                    termination,
                    elapsed_s: ck.elapsed_s,
                });
            }
            if stage_end.is_some() {
                ck.stage_index += 1;
                ck.stage_iteration = 0;
                let best = ck.best_unit.clone();
                ck.stage = self.init_stage(&ctx, &plan[ck.stage_index], &best)?;
                let (unit, cost) = ck.stage.best();
                if cost < ck.best_cost {
                    ck.best_cost = cost;
                    ck.best_unit = unit;
                }
                ck.stall = fresh_stall(ck.best_cost);
                ck.evaluations = evaluations.load(Ordering::Relaxed);
            }
            if self.checkpoint_every > 0 && ck.iteration % self.checkpoint_every == 0 {
                monitor.checkpoint(&ck).map_err(TuneError::Monitor)?;
            }
        }
    }
}

/// The first characters of a hash, enough to tell two apart in a message.
fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}
