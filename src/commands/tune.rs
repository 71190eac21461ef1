//! `sond tune`: run a tuning config, with a progress bar, an NDJSON convergence log,
//! checkpoints, Ctrl-C and `--resume`. Exits 130 when interrupted (the best so far is
//! written), 3 when the run fails (every candidate diverged, or a result cannot be
//! written), 1 for a refused config or checkpoint.

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use tune::{Checkpoint, Flow, Job, LogRecord, TuneSpec};

use super::eval::print_record;
use crate::cli::TuneArgs;
use app::config::{invalid, parse_json_as, tune_spec, Override};
use app::exit::INTERRUPTED;
use app::fsutil::{ensure_dir, read_input};
use app::runner::{budget, read_checkpoint, run_job, stop_on_ctrl_c, threads, JobFiles};

/// The tuning config `sond tune` runs when it is given none.
pub const DEFAULT_CONFIG: (&str, &str) = (
    "configs/tune/sond_paper_case1.json (built in)",
    include_str!("../../configs/tune/sond_paper_case1.json"),
);

/// Load and validate a tuning config (or the built-in default).
pub fn load_job(file: Option<&Path>, overrides: &[Override]) -> Result<(String, Job)> {
    let (name, spec): (String, TuneSpec) = match file {
        Some(f) => load_spec(f, overrides)?,
        None => (
            DEFAULT_CONFIG.0.to_string(),
            parse_json_as(DEFAULT_CONFIG.0, DEFAULT_CONFIG.1, overrides, tune_spec)?,
        ),
    };
    let job = spec.validate().map_err(|p| invalid(&name, &p))?;
    Ok((name, job))
}

/// A tuning config read, `--set` applied and its measured records attached (not validated):
/// its name for messages, and the spec.
pub(crate) fn load_spec(file: &Path, overrides: &[Override]) -> Result<(String, TuneSpec)> {
    let name = file.display().to_string();
    let text = read_input(file)?;
    super::validate::expect_kind(
        &name,
        &text,
        "tune",
        "a tuning config names an objective and its free parameters (configs/tune/); \
         `sond compare` and `sond simulate` run scenario and controller configs",
    )?;
    let mut spec = parse_json_as(&name, &text, overrides, tune_spec)?;
    app::records::attach_tune(&mut spec, &app::records::base_of(file), &name)?;
    Ok((name, spec))
}

/// Where `sond tune` (and `design`, `front`) put a job's files: `<out>/<name>.json`,
/// `.log.ndjson`, `.checkpoint.json`.
pub(crate) fn files(dir: &Path, name: &str, config: Option<&Path>) -> JobFiles {
    JobFiles {
        records_from: config.map(app::records::base_of),
        record: dir.join(format!("{name}.json")),
        log: dir.join(format!("{name}.log.ndjson")),
        checkpoint: dir.join(format!("{name}.checkpoint.json")),
    }
}

pub fn run(args: &TuneArgs) -> Result<ExitCode> {
    let (source, job) = load_job(args.config.as_deref(), &args.overrides.overrides)?;
    let paths = files(&args.out, &job.spec.name, args.config.as_deref());
    let threads = threads(args.threads);
    let resume: Option<Checkpoint> = if args.resume {
        Some(
            read_checkpoint(&paths.checkpoint)
                .context("--resume: was the run started with this config and --out?")?,
        )
    } else {
        None
    };
    ensure_dir(&args.out)?;
    let (start_evals, start_s, start_it) = resume.as_ref().map_or((0, 0.0, 0), |ck| {
        (ck.evaluations, ck.elapsed_s, ck.iteration)
    });

    let stop = stop_on_ctrl_c();
    // The iterations the stopping rules in force allow: the solver's budget, cut by
    // max_evaluations (a stall or the wall time may end the run sooner still).
    let iterations = {
        let b = budget(&job.spec.solver);
        match job.spec.stop.max_evaluations {
            Some(m) => {
                let per = job
                    .spec
                    .solver
                    .evaluations_per_iteration(job.space.dim())
                    .max(1.0);
                b.min((m as f64 / per).ceil() as u64)
            }
            None => b,
        }
    };
    let wall = job.spec.stop.wall_time_s;
    let bar = ProgressBar::new(iterations);
    // Without a terminal (a log file, CI, a pipe) a plain line every --progress-every s.
    let plain = !std::io::stderr().is_terminal();
    let mut last_line = std::time::Instant::now();
    bar.set_style(
        // the time to go is ours (`msg`), from the stopping rules in force: indicatif's
        // {eta} knows only the iteration count, not the wall-time limit
        ProgressStyle::with_template("{bar:30} {pos}/{len} it  {msg}").expect("static template"),
    );
    eprintln!(
        "tuning {} ({source}) on {threads} thread(s); log {}",
        job.spec.name,
        paths.log.display()
    );
    // Draws the bar and watches Ctrl-C; the runner writes the log and the checkpoints.
    let mut watch = |rec: &LogRecord| {
        let dt = (rec.elapsed_s - start_s).max(1e-9);
        let rate = (rec.evaluations - start_evals) as f64 / dt;
        // at most this long to go: the iterations left at the rate so far, cut by the
        // wall-time limit (a stall may end the run sooner still)
        let per_it = dt / (rec.iteration.saturating_sub(start_it).max(1)) as f64;
        let mut eta = iterations.saturating_sub(rec.iteration) as f64 * per_it;
        if let Some(w) = wall {
            eta = eta.min((w - rec.elapsed_s).max(0.0));
        }
        bar.set_position(rec.iteration);
        bar.set_message(format!(
            "{}  evals {}  best {:.6e}  {:.0} evals/s  at most {eta:.0} s to go",
            rec.stage, rec.evaluations, rec.best_cost, rate
        ));
        if plain && last_line.elapsed().as_secs_f64() >= args.progress_every {
            last_line = std::time::Instant::now();
            eprintln!(
                "progress: iteration {} of at most {iterations} ({}), {} evaluations, best cost \
                 {:.6e}, {rate:.0} evals/s, {:.1} s elapsed, at most {eta:.1} s to go",
                rec.iteration, rec.stage, rec.evaluations, rec.best_cost, rec.elapsed_s
            );
        }
        if stop.load(Ordering::SeqCst) {
            Flow::Interrupt
        } else {
            Flow::Continue
        }
    };
    let record = run_job(&job, &paths, threads, resume, &mut watch);
    bar.finish_and_clear();
    let record = record?;
    println!("{}", print_record(&paths.record, &record));
    if let Some(mb) = peak_resident_mb() {
        eprintln!("peak resident memory: {mb:.1} MB");
    }
    eprintln!(
        "wrote {} and {}{}",
        paths.record.display(),
        paths.log.display(),
        if record.interrupted {
            format!(
                "; interrupted: the best so far is kept, `--resume` continues from {}",
                paths.checkpoint.display()
            )
        } else {
            String::new()
        }
    );
    Ok(if record.interrupted {
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

/// The process's peak resident set size (VmHWM), where the OS tells it (Linux).
fn peak_resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
