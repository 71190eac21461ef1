//! `sond sweep run` and `sond sweep merge`: a sweep config's jobs (or one shard of them)
//! run through `runner::run_job`, one after another, each on every thread (the tuner's
//! results do not depend on the thread count, and one job's candidates already fill the
//! machine, so jobs side by side would only share the cores and each take longer); then the
//! shard's manifest. Merging reads the manifests and records (`app::sweep::merge`) and
//! writes the summary and the front's plot. Exits 130 when interrupted (the job's best so
//! far and its checkpoint are written, no manifest; `--resume` continues), 3 when a job fails.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{Context, Result};
use app::exit::INTERRUPTED;
use app::fsutil::{ensure_dir, write_atomic};
use app::runner::{read_checkpoint, record_hash, run_job, stop_on_ctrl_c, threads, JobFiles};
use app::sweep::{
    shard, Manifest, ManifestJob, Placement, Reach, Scale, ShardEnv, Standing, Summary, SweepJob,
};
use tune::{Flow, Job, LogRecord, Termination, TunedRecord};

use super::text_table::{self, left, right};
use crate::cli::{SweepArgs, SweepCommand, SweepMergeArgs, SweepRunArgs};
use crate::plot::{self, Figure, Panel, Series};

/// Run `sond sweep …`.
pub fn run(args: &SweepArgs) -> Result<ExitCode> {
    match &args.command {
        SweepCommand::Run(a) => run_shard(a),
        SweepCommand::Merge(a) => merge(a),
    }
}

fn run_shard(args: &SweepRunArgs) -> Result<ExitCode> {
    let sweep = app::sweep::load(&args.config)?;
    let (shard, source) = shard::choose(args.shard, args.shards, &ShardEnv::from_process())?;
    let mine: Vec<_> = sweep.jobs.iter().filter(|j| shard.holds(j.index)).collect();
    let threads = threads(args.threads);
    eprintln!(
        "sweep {} ({}, base {}): {} jobs; {shard} ({source}): {} of them, one after another on \
         {threads} thread(s), into {}",
        sweep.spec.name,
        args.config.display(),
        sweep.base.display(),
        sweep.jobs.len(),
        mine.len(),
        args.out.display()
    );
    if args.dry_run {
        for j in &mine {
            println!("{}  {}", j.name, point(&j.overrides));
        }
        return Ok(ExitCode::SUCCESS);
    }
    ensure_dir(&args.out)?;
    let stop = stop_on_ctrl_c();
    let mut done = Vec::with_capacity(mine.len());
    for (n, j) in mine.iter().enumerate() {
        let files = super::tune::files(&args.out, &j.name, Some(&sweep.base));
        let job = j.job()?;
        if let Some(r) = args.resume.then(|| finished(&job, &files)).flatten() {
            eprintln!(
                "[{}/{}] {}: complete already ({}), cost {}",
                n + 1,
                mine.len(),
                j.name,
                files.record.display(),
                r.tuned.cost.map_or("failed".into(), |c| format!("{c:.6e}")),
            );
            done.push(entry(j, r.config_hash));
            continue;
        }
        let resume = if args.resume && files.checkpoint.exists() {
            Some(read_checkpoint(&files.checkpoint).with_context(|| {
                format!(
                    "sweep {}: job {}: --resume (remove the checkpoint to run the job afresh)",
                    sweep.spec.name, j.name
                )
            })?)
        } else {
            None
        };
        let mut watch = |_: &LogRecord| {
            if stop.load(Ordering::SeqCst) {
                Flow::Interrupt
            } else {
                Flow::Continue
            }
        };
        let t0 = Instant::now();
        let r = run_job(&job, &files, threads, resume, &mut watch).with_context(|| {
            format!(
                "sweep {}: job {} ({})",
                sweep.spec.name,
                j.name,
                point(&j.overrides)
            )
        })?;
        eprintln!(
            "[{}/{}] {}: cost {}, {:.1} s  ({})",
            n + 1,
            mine.len(),
            j.name,
            r.tuned.cost.map_or("failed".into(), |c| format!("{c:.6e}")),
            t0.elapsed().as_secs_f64(),
            point(&j.overrides)
        );
        if r.interrupted {
            eprintln!(
                "interrupted: {} holds job {}'s best so far; the manifest of {shard} is not written \
                 (the same command with --resume continues the shard from there)",
                files.record.display(),
                j.name
            );
            return Ok(ExitCode::from(INTERRUPTED));
        }
        done.push(entry(j, r.config_hash));
    }
    let manifest = Manifest {
        schema_version: app::sweep::merge::MANIFEST_VERSION,
        sweep: sweep.spec.name.clone(),
        sweep_hash: sweep.hash.clone(),
        jobs_total: sweep.jobs.len(),
        shard: shard.index + 1,
        shards: shard.count,
        front: sweep.spec.front.clone(),
        jobs: done,
    };
    let path = args.out.join(shard.manifest_name(&sweep.spec.name));
    write_atomic(
        &path,
        (serde_json::to_string_pretty(&manifest)? + "\n").as_bytes(),
    )?;
    eprintln!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}

/// A job's line in its shard's manifest.
fn entry(j: &SweepJob, record_hash: Option<String>) -> ManifestJob {
    ManifestJob {
        index: j.index,
        name: j.name.clone(),
        overrides: j.overrides.iter().cloned().collect::<BTreeMap<_, _>>(),
        record: format!("{}.json", j.name),
        record_hash,
    }
}

/// The record of `job` in `files` if it is complete: this job's (same name and config
/// hash), not interrupted, not diverged. Anything else (no file, unreadable, another
/// config) is run again.
fn finished(job: &Job, files: &JobFiles) -> Option<TunedRecord> {
    let text = app::fsutil::read_input(&files.record).ok()?;
    let r: TunedRecord = serde_json::from_str(&text).ok()?;
    let complete = r.name == job.spec.name
        && !r.interrupted
        && r.termination != Termination::Diverged
        && r.config_hash.as_deref() == Some(record_hash(job, files).as_str());
    complete.then_some(r)
}

/// A point's overrides as one line.
fn point(overrides: &[(String, serde_json::Value)]) -> String {
    let parts: Vec<String> = overrides.iter().map(|(p, v)| format!("{p}={v}")).collect();
    parts.join(" ")
}

fn merge(args: &SweepMergeArgs) -> Result<ExitCode> {
    let summary = app::sweep::merge(&args.dirs)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    write_atomic(
        &args.out,
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    println!("{}", report(&summary));
    eprintln!("wrote {}", args.out.display());
    if summary.front.is_some() {
        for p in draw(&summary, &args.out)? {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn report(s: &Summary) -> String {
    let on_front = |i: usize| {
        s.front
            .as_ref()
            .is_some_and(|f| f.iter().any(|p| p.index == i))
    };
    let mut header = vec!["job".to_string(), "cost".into(), "cost ratio".into()];
    if let Some(f) = &s.front_figures {
        header.extend([f.x.clone(), f.y.clone(), "front".into()]);
    }
    header.push("point".into());
    let mut cols = vec![left(0), right(2), right(2)];
    if s.front_figures.is_some() {
        cols.extend([right(2), right(2), left(2)]);
    }
    cols.push(left(2));
    let num = |v: Option<f64>| v.map_or("–".to_string(), |c| format!("{c:.4e}"));
    let mut grid = vec![header];
    for j in &s.jobs {
        let mut row = vec![j.name.clone(), num(j.cost), num(j.cost_ratio)];
        if let Some(f) = &s.front_figures {
            row.extend([
                num(j.figures.get(&f.x).copied()),
                num(j.figures.get(&f.y).copied()),
                if on_front(j.index) {
                    "*".into()
                } else {
                    String::new()
                },
            ]);
        }
        let pt: Vec<(String, serde_json::Value)> = j
            .overrides
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        row.push(point(&pt));
        grid.push(row);
    }
    let mut out = format!("sweep {}: {} jobs\n", s.sweep, s.jobs.len());
    out.push_str(&text_table::lines(&cols, &grid).join("\n"));
    if let (Some(f), Some(front)) = (&s.front_figures, &s.front) {
        out.push_str(&format!(
            "\nfront ({} and {} both minimised): {} of {} jobs are on it (*)",
            f.x,
            f.y,
            front.len(),
            s.jobs.len()
        ));
    }
    if let Some(p) = &s.reference {
        out.push('\n');
        out.push_str(&placement(s, p));
    }
    if let Some(note) = &s.reference_note {
        out.push_str(&format!("\n{note}"));
    }
    out
}

/// The reference's place against the front, in words: dominated or not, by which front
/// points, and the best of each figure the front reaches at the reference's other one.
fn placement(s: &Summary, p: &Placement) -> String {
    let (Some(f), Some(front), Some(scale)) = (&s.front_figures, &s.front, &s.front_scale) else {
        unreachable!("a placement is made against a front");
    };
    let num = |v: f64| format!("{v:.4e}");
    let at = |name: &str| {
        front
            .iter()
            .find(|q| q.name == name)
            .map_or(String::new(), |q| {
                format!("{name} ({} {}, {} {})", f.x, num(q.x), f.y, num(q.y))
            })
    };
    let mut out = format!(
        "reference (the base scenario's own gains, the same figures in every record): {} {}, {} {}\n",
        f.x,
        num(p.x),
        f.y,
        num(p.y)
    );
    out.push_str(&match p.standing {
        Standing::Dominated => format!(
            "  dominated by {} of the front's {} points: {}",
            p.dominated_by.len(),
            front.len(),
            p.dominated_by
                .iter()
                .map(|n| at(n))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Standing::NonDominated => "  not dominated: no front point has less of both".into(),
        Standing::Dominates => format!(
            "  not dominated, and it dominates {} of the front's {} points: {}",
            p.dominates.len(),
            front.len(),
            p.dominates
                .iter()
                .map(|n| at(n))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let reach = |what: &str, other: &str, v: f64, r: &Reach| {
        match r {
        Reach::OnFront {
            value,
            ratio,
            between,
        } => {
            let nb = if between[0] == between[1] {
                format!("at {}", between[0])
            } else {
                format!("between {} and {}", between[0], between[1])
            };
            format!(
                "\n  best {what} at the reference's {other} ({}): {} ({ratio:.3}× the reference's), {nb}",
                num(v),
                num(*value)
            )
        }
        Reach::BeyondTheFront { span } => format!(
            "\n  best {what} at the reference's {other} ({}): beyond the front (its {other} spans {} … {})",
            num(v),
            num(span[0]),
            num(span[1])
        ),
    }
    };
    out.push_str(&reach(&f.x, &f.y, p.y, &p.best_x_at_its_y));
    out.push_str(&reach(&f.y, &f.x, p.x, &p.best_y_at_its_x));
    out.push_str(&format!(
        "\n  interpolated linearly between neighbours on the front in {} {} and {} {} (the plot's axes)",
        scale.x.word(),
        f.x,
        scale.y.word(),
        f.y
    ));
    out
}

/// The front as a line through its points, beside the summary: `<stem>_front.svg|png`,
/// each axis in the summary's `front_scale` (logarithmic where the front's figures are
/// positive and span a decade or more); the reference, where placed, as a `+` named by
/// its standing.
fn draw(s: &Summary, out: &Path) -> Result<[std::path::PathBuf; 2]> {
    let (Some(f), Some(front)) = (&s.front_figures, &s.front) else {
        unreachable!("called with a front");
    };
    let Some(scale) = s.front_scale else {
        unreachable!("a front has its scale");
    };
    let pts: Vec<(f64, f64)> = front.iter().map(|p| (p.x, p.y)).collect();
    let (log_x, log_y) = (scale.x == Scale::Log, scale.y == Scale::Log);
    let mut series = vec![Series::line("front", pts.clone())];
    if let Some(p) = &s.reference {
        series.push(Series::dashed(
            format!("reference ({})", standing_word(p.standing)),
            cross(&pts, (p.x, p.y), log_x, log_y),
        ));
    }
    let mut panel = Panel::new(
        format!(
            "non-dominated jobs of the sweep ({} of {})",
            front.len(),
            s.jobs.len()
        ),
        &f.x,
        &f.y,
        series,
    );
    panel.log_x = log_x;
    panel.log_y = log_y;
    let fig = Figure {
        title: format!("sond sweep: {}", s.sweep),
        panels: vec![panel],
        columns: 1,
    };
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
    plot::save(&fig, &dir, &format!("{stem}_front"))
}

fn standing_word(s: Standing) -> &'static str {
    match s {
        Standing::Dominated => "dominated",
        Standing::NonDominated => "not dominated",
        Standing::Dominates => "dominates front points",
    }
}

/// A cross (×) at `c` drawn as one polyline, as `sond front` draws its reference: each arm
/// reaches 4 % of the span of the front and `c` along each axis (in the axis's scale; at
/// least a tenth of a decade on a log axis, a tenth of |c| on a linear one), so it reads as
/// a marker whatever the figures' size.
fn cross(front: &[(f64, f64)], c: (f64, f64), log_x: bool, log_y: bool) -> Vec<(f64, f64)> {
    let arm = |vals: Vec<f64>, v: f64, log: bool| {
        let t = |u: f64| if log { u.ln() } else { u };
        let back = |u: f64| if log { u.exp() } else { u };
        let lo = vals.iter().copied().map(t).fold(t(v), f64::min);
        let hi = vals.iter().copied().map(t).fold(t(v), f64::max);
        let least = if log {
            0.1 * std::f64::consts::LN_10
        } else {
            0.1 * v.abs()
        };
        let d = 0.04 * (hi - lo).max(least);
        (back(t(v) - d), back(t(v) + d))
    };
    let (x0, x1) = arm(front.iter().map(|p| p.0).collect(), c.0, log_x);
    let (y0, y1) = arm(front.iter().map(|p| p.1).collect(), c.1, log_y);
    vec![(x0, y0), (x1, y1), c, (x0, y1), (x1, y0)]
}
