//! What the benches share: the bundled tuning jobs, and a fixed-length PSO run of them.

use tune::{Flow, LogRecord, Monitor, PsoSettings, SolverSettings, StopRules, TuneSpec};

/// The bundled tuning job `configs/tune/{name}.json`, validated (found from the root
/// package or from crates/bench).
pub fn job(name: &str) -> tune::Job {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|d| d.join("configs/tune").is_dir())
        .expect("the repository's configs/tune");
    let path = root.join(format!("configs/tune/{name}.json"));
    let spec: TuneSpec = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    spec.validate().unwrap()
}

/// A monitor that logs nothing and keeps no checkpoint.
struct Quiet;
impl Monitor for Quiet {
    fn iteration(&mut self, _: &LogRecord) -> Flow {
        Flow::Continue
    }
    fn checkpoint(&mut self, _: &tune::Checkpoint) -> Result<(), String> {
        Ok(())
    }
}

/// `j` as a PSO of `particles` × 200 iterations on `pool`, always to the end (no early
/// stop, no checkpoint).
#[allow(dead_code)] // each bench including this module uses its own share of it
pub fn pso_run(j: &tune::Job, particles: usize, pool: &rayon::ThreadPool) -> tune::Outcome {
    pso_run_for(j, particles, 200, pool)
}

/// `j` as a PSO of `particles` × `iterations` on `pool`, always to the end (no early
/// stop, no checkpoint): the job's own objective, space, reference and seed, whatever
/// solver its config names.
#[allow(dead_code)]
pub fn pso_run_for(
    j: &tune::Job,
    particles: usize,
    iterations: u64,
    pool: &rayon::ThreadPool,
) -> tune::Outcome {
    let mut run = j.run();
    run.solver = SolverSettings::Pso {
        pso: PsoSettings {
            particles,
            iterations,
            ..PsoSettings::default()
        },
    };
    run.stop = StopRules {
        stall_iterations: 0,
        ..StopRules::default()
    };
    run.checkpoint_every = 0;
    run.start(pool, &mut Quiet).unwrap()
}
