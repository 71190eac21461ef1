//! The solvers on known test functions, and the run's guarantees: determinism across
//! thread counts, seeds that matter, exact resume, finite costs, bounds respected.

use std::sync::atomic::{AtomicUsize, Ordering};

use tune::{
    Checkpoint, CompassSettings, Evaluation, Flow, FreeParam, LogRecord, Monitor, NmSettings,
    Objective, PsoSettings, Run, SolverSettings, Space, StopRules, Termination,
};

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos())
            .sum::<f64>()
}

/// A test function that also counts candidates outside its bounds.
struct TestFn {
    f: fn(&[f64]) -> f64,
    bounds: (f64, f64),
    outside: AtomicUsize,
    /// Cost is NaN in this region (x0 > nan_above), to play a diverging simulation.
    nan_above: f64,
}

impl TestFn {
    fn new(f: fn(&[f64]) -> f64, bounds: (f64, f64)) -> Self {
        Self {
            f,
            bounds,
            outside: AtomicUsize::new(0),
            nan_above: f64::INFINITY,
        }
    }
    fn space(&self, dim: usize) -> Space {
        Space::new(
            (0..dim)
                .map(|i| FreeParam {
                    name: format!("x{i}"),
                    lower: self.bounds.0,
                    upper: self.bounds.1,
                    log: false,
                })
                .collect(),
        )
    }
}

impl Objective for TestFn {
    fn cost(&self, x: &[f64]) -> f64 {
        if x.iter().any(|v| *v < self.bounds.0 || *v > self.bounds.1) {
            self.outside.fetch_add(1, Ordering::Relaxed);
        }
        if x[0] > self.nan_above {
            return f64::NAN;
        }
        (self.f)(x)
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        Evaluation {
            cost: self.cost(x),
            breakdown: vec![],
            failure: None,
        }
    }
}

/// Keeps the log; interrupts at a given iteration; keeps the last checkpoint.
#[derive(Default)]
struct Keep {
    log: Vec<LogRecord>,
    interrupt_at: Option<u64>,
    last_checkpoint: Option<Checkpoint>,
}

impl Monitor for Keep {
    fn iteration(&mut self, rec: &LogRecord) -> Flow {
        self.log.push(rec.clone());
        if Some(rec.iteration) == self.interrupt_at {
            Flow::Interrupt
        } else {
            Flow::Continue
        }
    }
    fn checkpoint(&mut self, ck: &Checkpoint) -> Result<(), String> {
        // through JSON, as the command line does
        let text = serde_json::to_string(ck).map_err(|e| e.to_string())?;
        self.last_checkpoint = Some(serde_json::from_str(&text).map_err(|e| e.to_string())?);
        Ok(())
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn pso_nm(particles: usize, iterations: u64) -> SolverSettings {
    SolverSettings::PsoNm {
        pso: PsoSettings {
            particles,
            iterations,
            ..PsoSettings::default()
        },
        polish: NmSettings {
            iterations: 2000,
            initial_step: 0.01,
            sd_tolerance: 1e-16,
        },
    }
}

fn run_with(
    obj: &TestFn,
    space: &Space,
    solver: SolverSettings,
    seed: u64,
    threads: usize,
    monitor: &mut Keep,
) -> tune::Outcome {
    let run = Run {
        objective: obj,
        space,
        solver,
        stop: StopRules {
            stall_iterations: 200,
            ..StopRules::default()
        },
        seed,
        reference: None,
        checkpoint_every: 10,
        config: None,
    };
    run.start(&pool(threads), monitor).unwrap()
}

#[test]
fn pso_then_nelder_mead_finds_the_rosenbrock_minimum() {
    for dim in [2, 4] {
        let f = TestFn::new(rosenbrock, (-2.0, 2.0));
        let out = run_with(
            &f,
            &f.space(dim),
            pso_nm(40, 200),
            7,
            2,
            &mut Keep::default(),
        );
        assert!(out.best_cost < 1e-8, "dim {dim}: cost {}", out.best_cost);
        for x in &out.best {
            assert!((x - 1.0).abs() < 1e-3, "dim {dim}: {:?}", out.best);
        }
    }
}

#[test]
fn particle_swarm_finds_the_rastrigin_minimum() {
    for dim in [2, 3] {
        let f = TestFn::new(rastrigin, (-5.12, 5.12));
        let out = run_with(
            &f,
            &f.space(dim),
            pso_nm(60, 300),
            11,
            2,
            &mut Keep::default(),
        );
        assert!(
            out.best_cost < 1e-8,
            "dim {dim}: cost {} at {:?}",
            out.best_cost,
            out.best
        );
        assert!(out.best.iter().all(|x| x.abs() < 1e-4), "{:?}", out.best);
    }
}

#[test]
fn nelder_mead_alone_finds_the_rosenbrock_minimum() {
    let f = TestFn::new(rosenbrock, (-2.0, 2.0));
    let solver = SolverSettings::NelderMead {
        nm: NmSettings {
            iterations: 5000,
            initial_step: 0.1,
            sd_tolerance: 1e-16,
        },
    };
    let out = run_with(&f, &f.space(2), solver, 1, 1, &mut Keep::default());
    assert!(
        out.best_cost < 1e-8,
        "cost {} at {:?}",
        out.best_cost,
        out.best
    );
}

#[test]
fn multistart_nelder_mead_escapes_rastrigin_local_minima() {
    let f = TestFn::new(rastrigin, (-5.12, 5.12));
    let solver = SolverSettings::MultistartNm {
        starts: 48,
        nm: NmSettings {
            iterations: 600,
            initial_step: 0.05,
            sd_tolerance: 1e-16,
        },
    };
    let out = run_with(&f, &f.space(2), solver, 5, 2, &mut Keep::default());
    assert!(
        out.best_cost < 1e-8,
        "cost {} at {:?}",
        out.best_cost,
        out.best
    );
}

fn compass(iterations: u64, expansion: f64) -> SolverSettings {
    SolverSettings::Compass {
        compass: CompassSettings {
            iterations,
            expansion,
            min_step: 1e-12,
            ..CompassSettings::default()
        },
    }
}

/// A shifted sphere: minimum 0 at (0.3, −0.7, 1.1, −1.9), off every point of the poll lattice.
fn sphere(x: &[f64]) -> f64 {
    const AT: [f64; 4] = [0.3, -0.7, 1.1, -1.9];
    x.iter().zip(AT).map(|(v, a)| (v - a).powi(2)).sum()
}

/// Booth's function: a tilted quadratic valley, minimum 0 at (1, 3).
fn booth(x: &[f64]) -> f64 {
    (x[0] + 2.0 * x[1] - 7.0).powi(2) + (2.0 * x[0] + x[1] - 5.0).powi(2)
}

#[test]
fn compass_search_finds_the_minima_of_the_sphere_booth_and_rosenbrock() {
    let f = TestFn::new(sphere, (-2.0, 2.0));
    let out = run_with(
        &f,
        &f.space(4),
        compass(2000, 1.0),
        0,
        2,
        &mut Keep::default(),
    );
    assert_eq!(out.termination, Termination::Converged);
    assert!(
        out.best_cost < 1e-18,
        "sphere: {} at {:?}",
        out.best_cost,
        out.best
    );

    let f = TestFn::new(booth, (-10.0, 10.0));
    let out = run_with(
        &f,
        &f.space(2),
        compass(5000, 2.0),
        0,
        2,
        &mut Keep::default(),
    );
    assert!(
        out.best_cost < 1e-12,
        "booth: {} at {:?}",
        out.best_cost,
        out.best
    );
    assert!((out.best[0] - 1.0).abs() < 1e-5 && (out.best[1] - 3.0).abs() < 1e-5);

    // The curved valley is the hard case for a coordinate search: it crawls, but gets there.
    let f = TestFn::new(rosenbrock, (-2.0, 2.0));
    let out = run_with(
        &f,
        &f.space(2),
        compass(100_000, 2.0),
        0,
        2,
        &mut Keep::default(),
    );
    assert!(
        out.best_cost < 1e-8,
        "rosenbrock: {} at {:?}",
        out.best_cost,
        out.best
    );
}

#[test]
fn compass_search_halves_its_step_after_a_failed_poll_and_counts_its_evaluations() {
    // From the centre of [-1, 1]² the minimum of x² + y² is the start itself: every poll
    // fails, so the step halves each iteration from 0.1, and each poll evaluates 4 points.
    fn bowl(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
    let f = TestFn::new(bowl, (-1.0, 1.0));
    let mut keep = Keep::default();
    let out = run_with(&f, &f.space(2), compass(5, 1.0), 0, 1, &mut keep);
    let steps: Vec<f64> = keep.log.iter().map(|r| r.spread).collect();
    assert_eq!(steps, [0.05, 0.025, 0.0125, 0.00625, 0.003125]);
    assert!(keep.log.iter().all(|r| r.stage == "compass"));
    assert_eq!(out.evaluations, 1 + 5 * 4);
    assert_eq!(out.best, [0.0, 0.0]);
    assert_eq!(out.termination, Termination::Iterations);
}

fn without_time(log: &[LogRecord]) -> Vec<LogRecord> {
    log.iter()
        .map(|r| LogRecord {
            elapsed_s: 0.0,
            ..r.clone()
        })
        .collect()
}

#[test]
fn one_and_two_threads_give_identical_runs_and_seeds_matter() {
    let f = TestFn::new(rastrigin, (-5.12, 5.12));
    let space = f.space(3);
    let mut one = Keep::default();
    let mut two = Keep::default();
    let a = run_with(&f, &space, pso_nm(30, 60), 3, 1, &mut one);
    let b = run_with(&f, &space, pso_nm(30, 60), 3, 2, &mut two);
    assert_eq!(
        (&a.best, a.best_cost, a.iterations, a.evaluations),
        (&b.best, b.best_cost, b.iterations, b.evaluations)
    );
    assert_eq!(without_time(&one.log), without_time(&two.log));
    let mut other = Keep::default();
    let c = run_with(&f, &space, pso_nm(30, 60), 4, 2, &mut other);
    assert_ne!(without_time(&one.log), without_time(&other.log));
    assert_ne!(a.best, c.best);
}

#[test]
fn interrupt_and_resume_equals_an_uninterrupted_run() {
    let f = TestFn::new(rosenbrock, (-2.0, 2.0));
    let space = f.space(3);
    for (solver, stop_at) in [
        (pso_nm(20, 40), 23), // inside the swarm stage
        (pso_nm(20, 40), 57), // inside the polish
        (
            SolverSettings::MultistartNm {
                starts: 4,
                nm: NmSettings::default(),
            },
            31,
        ),
        (compass(300, 2.0), 41),
    ] {
        let mut whole = Keep::default();
        let full = run_with(&f, &space, solver, 9, 2, &mut whole);

        let mut first = Keep {
            interrupt_at: Some(stop_at),
            ..Keep::default()
        };
        let cut = run_with(&f, &space, solver, 9, 2, &mut first);
        assert_eq!(cut.termination, Termination::Interrupted);
        assert_eq!(cut.iterations, stop_at);
        let ck = first
            .last_checkpoint
            .take()
            .expect("a checkpoint at the interrupt");

        let run = Run {
            objective: &f,
            space: &space,
            solver,
            stop: StopRules {
                stall_iterations: 200,
                ..StopRules::default()
            },
            seed: 9,
            reference: None,
            checkpoint_every: 10,
            config: None,
        };
        let mut second = Keep::default();
        let resumed = run.resume(ck, &pool(1), &mut second).unwrap();
        assert_eq!(
            (
                &resumed.best,
                resumed.best_cost,
                resumed.iterations,
                resumed.evaluations,
                resumed.termination
            ),
            (
                &full.best,
                full.best_cost,
                full.iterations,
                full.evaluations,
                full.termination
            )
        );
        let mut joined = first.log.clone();
        joined.extend(second.log);
        assert_eq!(without_time(&joined), without_time(&whole.log));
    }
}

#[test]
fn failing_candidates_get_finite_penalties_and_the_run_finishes() {
    let mut f = TestFn::new(rosenbrock, (-2.0, 2.0));
    f.nan_above = 0.5; // the minimum (1, 1) lies in the failing region
    let mut keep = Keep::default();
    let out = run_with(&f, &f.space(2), pso_nm(20, 50), 2, 2, &mut keep);
    assert!(out.best_cost.is_finite());
    assert!(out.best[0] <= 0.5, "{:?}", out.best);
    assert!(keep.log.iter().all(|r| r.best_cost.is_finite()));
}

#[test]
fn every_candidate_lies_inside_the_bounds() {
    // Minimum at the corner (2, 2) of the box: every solver pushes into the walls.
    fn corner(x: &[f64]) -> f64 {
        x.iter().map(|v| (v - 3.0).powi(2)).sum()
    }
    let solvers = [
        pso_nm(20, 40),
        SolverSettings::NelderMead {
            nm: NmSettings {
                iterations: 300,
                initial_step: 0.5,
                sd_tolerance: 0.0,
            },
        },
        SolverSettings::MultistartNm {
            starts: 6,
            nm: NmSettings::default(),
        },
        compass(400, 2.0),
    ];
    for solver in solvers {
        let f = TestFn::new(corner, (-2.0, 2.0));
        let out = run_with(&f, &f.space(3), solver, 8, 2, &mut Keep::default());
        assert_eq!(f.outside.load(Ordering::Relaxed), 0, "{}", solver.name());
        assert!(
            out.best.iter().all(|x| (x - 2.0).abs() < 1e-3),
            "{}: {:?}",
            solver.name(),
            out.best
        );
    }
}
