//! `sond front`: the lag/noise trade-off a designer picks from. For each chosen family, the
//! config's tune run once per weight λ on `lag + λ·noise` (normalised: weights 1/(1+λ) and
//! λ/(1+λ); `sim::tradeoff` defines both errors), λ log-spaced; the tuned (lag, noise)
//! pairs are the family's front. The config's reference set (Table I's SOND in the bundled
//! configs) is placed against every front: dominated or not, and by how much.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use tune::design::family_spec;
use tune::objectives::differentiator::Weights;
use tune::spec::ObjectiveSpec;
use tune::{Flow, LogRecord, TunedRecord};

use super::text_table::{self, left, right};
use crate::cli::FrontArgs;
use crate::plot::{self, Figure, Panel, Series};
use app::config::invalid;
use app::exit::INTERRUPTED;
use app::fsutil::{ensure_dir, write_atomic};
use app::runner::{run_job, stop_on_ctrl_c, threads};

/// The families `sond front` draws by default: the linear and nonlinear second-order
/// filters and the three discrete-time baselines.
pub const DEFAULT_FAMILIES: &[&str] = &["sond", "linear_td", "savgol", "butterworth", "kalman"];

#[derive(Debug, Serialize)]
struct Point {
    lambda: f64,
    lag: f64,
    noise: f64,
    parameters: std::collections::BTreeMap<String, f64>,
    record: PathBuf,
    /// The tuned set's verdicts (a parameter on its bound, in effect linear).
    verdicts: Vec<String>,
    /// The tune was interrupted: the point is its best so far, not its optimum.
    interrupted: bool,
}

#[derive(Debug, Serialize)]
struct FamilyFront {
    family: String,
    /// Why the family has no front (a discrete-time filter on a continuous scenario).
    skipped: Option<String>,
    points: Vec<Point>,
    /// The reference against this front.
    verdict: Option<String>,
}

#[derive(Debug, Serialize)]
struct Front {
    schema_version: u32,
    name: String,
    config: String,
    /// The config's own method at its reference parameters.
    reference: Option<(f64, f64)>,
    /// The run was interrupted: the last point is partial and later families did not run.
    interrupted: bool,
    families: Vec<FamilyFront>,
}

/// A family's tunes, one per λ, or why it has none.
type Planned = Result<Vec<(f64, tune::Job)>, String>;

/// Run `sond front`.
pub fn run(args: &FrontArgs) -> Result<ExitCode> {
    let (name, spec) = super::tune::load_spec(&args.config, &args.overrides.overrides)?;
    if !matches!(spec.objective, ObjectiveSpec::Differentiator { .. }) {
        bail!("{name}: objective.kind: `sond front` is for differentiators; this is a controller tune");
    }
    if !(2..=25).contains(&args.points) {
        bail!("--points: from 2 to 25 weights (got {})", args.points);
    }
    if !(args.lambda_max > args.lambda_min && args.lambda_min > 0.0 && args.lambda_max.is_finite())
    {
        bail!(
            "--lambda-min {} / --lambda-max {}: need 0 < min < max",
            args.lambda_min,
            args.lambda_max
        );
    }
    let default: Vec<String> = DEFAULT_FAMILIES.iter().map(|s| s.to_string()).collect();
    let families = super::design::chosen(Some(args.families.as_deref().unwrap_or(&default)))?;
    spec.validate().map_err(|p| invalid(&name, &p))?;
    let n = args.points;
    let lambdas: Vec<f64> = (0..n)
        .map(|i| {
            args.lambda_min * (args.lambda_max / args.lambda_min).powf(i as f64 / (n - 1) as f64)
        })
        .collect();
    // every config built and validated before anything runs
    let mut plan: Vec<(String, Planned)> = Vec::new();
    for f in &families {
        let jobs = match family_spec(&spec, f) {
            Err(why) => Err(why),
            Ok(base) => {
                let mut jobs = Vec::new();
                let mut why = None;
                for (i, &l) in lambdas.iter().enumerate() {
                    let mut s = base.clone();
                    if let ObjectiveSpec::Differentiator {
                        weights,
                        gamma_rule,
                        ..
                    } = &mut s.objective
                    {
                        *weights = Weights {
                            lag: 1.0 / (1.0 + l),
                            noise: l / (1.0 + l),
                            ..Weights::default()
                        };
                        *gamma_rule = None;
                    }
                    s.name = format!("{}_front{i}", base.name);
                    match s.validate() {
                        Ok(job) => jobs.push((l, job)),
                        Err(p) => {
                            why = Some(p.to_string());
                            break;
                        }
                    }
                }
                match why.take() {
                    Some(w) => Err(w),
                    None => Ok(jobs),
                }
            }
        };
        plan.push((f.clone(), jobs));
    }
    ensure_dir(&args.out)?;
    let threads = threads(args.threads);
    let stop = stop_on_ctrl_c();
    let total: usize = plan
        .iter()
        .map(|(_, j)| j.as_ref().map_or(0, Vec::len))
        .sum();
    eprintln!("front on {name}: {total} tunes ({n} weights per family) on {threads} thread(s)");
    // the config's own method at its reference parameters, on the same two errors
    let reference = {
        let mut s = spec.clone();
        if let ObjectiveSpec::Differentiator {
            weights,
            gamma_rule,
            ..
        } = &mut s.objective
        {
            *weights = Weights {
                lag: 0.5,
                noise: 0.5,
                ..Weights::default()
            };
            *gamma_rule = None;
        }
        let job = s.validate().map_err(|p| invalid(&name, &p))?;
        let e = tune::Objective::evaluate(&job.objective, &job.reference);
        let get = |k: &str| e.breakdown.iter().find(|(n, _)| n == k).map(|(_, v)| *v);
        match (get("lag"), get("noise")) {
            (Some(l), Some(n)) if e.failure.is_none() => Some((l, n)),
            _ => {
                eprintln!(
                    "the reference set cannot be placed: {}",
                    e.failure.unwrap_or_else(|| "no lag/noise figures".into())
                );
                None
            }
        }
    };
    let mut fronts = Vec::new();
    let mut done = 0;
    let mut interrupted = false;
    'families: for (family, jobs) in plan {
        let jobs = match jobs {
            Ok(j) => j,
            Err(why) => {
                fronts.push(FamilyFront {
                    family,
                    skipped: Some(why),
                    points: Vec::new(),
                    verdict: None,
                });
                continue;
            }
        };
        let mut points = Vec::new();
        for (lambda, job) in &jobs {
            let files = super::tune::files(&args.out, &job.spec.name, Some(&args.config));
            let mut watch = |_: &LogRecord| {
                if stop.load(Ordering::SeqCst) {
                    Flow::Interrupt
                } else {
                    Flow::Continue
                }
            };
            let r = run_job(job, &files, threads, None, &mut watch)
                .with_context(|| format!("family {family}, λ = {lambda}"))?;
            done += 1;
            let split =
                |a: &tune::Assessment| Some((*a.breakdown.get("lag")?, *a.breakdown.get("noise")?));
            if let Some((lag, noise)) = split(&r.tuned) {
                eprintln!(
                    "[{done}/{total}] {family} λ = {lambda:.3e}: lag {lag:.4e}, noise {noise:.4e}"
                );
                points.push(Point {
                    lambda: *lambda,
                    lag,
                    noise,
                    parameters: free_parameters(&r),
                    record: files.record.clone(),
                    verdicts: r.verdicts.iter().map(|v| v.to_string()).collect(),
                    interrupted: r.interrupted,
                });
            }
            if r.interrupted {
                interrupted = true;
                fronts.push(FamilyFront {
                    family,
                    skipped: None,
                    points,
                    verdict: None,
                });
                break 'families;
            }
        }
        fronts.push(FamilyFront {
            family,
            skipped: None,
            points,
            verdict: None,
        });
    }
    for f in &mut fronts {
        if let Some(r) = reference {
            f.verdict = verdict(&f.points, r);
        }
    }
    let front = Front {
        schema_version: 1,
        name: spec.name.clone(),
        config: name.clone(),
        reference,
        interrupted,
        families: fronts,
    };
    println!("{}", report(&front));
    let path = args.out.join(format!("{}.front.json", spec.name));
    write_atomic(&path, serde_json::to_string_pretty(&front)?.as_bytes())?;
    eprintln!("wrote {}", path.display());
    for p in draw(&front, &args.out)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(if interrupted {
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

fn free_parameters(r: &TunedRecord) -> std::collections::BTreeMap<String, f64> {
    r.tuned
        .parameters
        .iter()
        .filter(|(k, _)| r.config.free.iter().any(|p| &p.name == *k))
        .map(|(k, v)| (k.clone(), *v))
        .collect()
}

/// Whether a front dominates the reference point `(lag, noise)`, and by how much: the
/// least lag among its points with no more noise, and the least noise among those with
/// no more lag.
fn verdict(points: &[Point], (lag, noise): (f64, f64)) -> Option<String> {
    if points.is_empty() {
        return None;
    }
    let best_lag = points
        .iter()
        .filter(|p| p.noise <= noise)
        .map(|p| p.lag)
        .fold(f64::INFINITY, f64::min);
    let best_noise = points
        .iter()
        .filter(|p| p.lag <= lag)
        .map(|p| p.noise)
        .fold(f64::INFINITY, f64::min);
    let dominated = points
        .iter()
        .any(|p| p.lag <= lag && p.noise <= noise && (p.lag < lag || p.noise < noise));
    Some(if dominated {
        let mut parts = Vec::new();
        if best_lag.is_finite() {
            parts.push(format!(
                "at no more noise its lag goes down to {:.3e}× the reference's",
                best_lag / lag
            ));
        }
        if best_noise.is_finite() {
            parts.push(format!(
                "at no more lag its noise error goes down to {:.3e}×",
                best_noise / noise
            ));
        }
        format!("dominates the reference: {}", parts.join("; "))
    } else {
        "no point of this front dominates the reference (at these weights)".into()
    })
}

fn report(f: &Front) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "sond front on {}: each family tuned on lag + λ·noise (weights 1/(1+λ), λ/(1+λ)); lag = \
         MSE on the clean input, noise = mean square of what the noise adds to the estimate",
        f.config
    );
    if let Some((l, n)) = f.reference {
        let _ = writeln!(
            o,
            "reference (the config's own parameters): lag {l:.4e}, noise {n:.4e}"
        );
    }
    if f.interrupted {
        let _ = writeln!(
            o,
            "INTERRUPTED: the last point is the best so far of its tune, and the families after \
             it did not run"
        );
    }
    for fam in &f.families {
        if let Some(why) = &fam.skipped {
            let _ = writeln!(o, "{}: not tuned: {why}", fam.family);
            continue;
        }
        let _ = writeln!(o, "{}:", fam.family);
        let cols = [
            right(2).at_least(10),
            right(2).at_least(11),
            right(2).at_least(11),
            left(2),
        ];
        let mut grid = vec![["λ", "lag", "noise", "tuned parameters"]
            .map(String::from)
            .to_vec()];
        for p in &fam.points {
            let params: Vec<String> = p
                .parameters
                .iter()
                .map(|(k, v)| format!("{k}={v:.6}"))
                .collect();
            let bound = p.verdicts.iter().any(|v| v.contains("on its"));
            grid.push(vec![
                format!("{:.3e}", p.lambda),
                format!("{:.4e}", p.lag),
                format!("{:.4e}", p.noise),
                format!(
                    "{}{}",
                    params.join(" "),
                    if bound { "  (on a bound)" } else { "" }
                ),
            ]);
        }
        let mut lines = text_table::lines(&cols, &grid).into_iter();
        let _ = writeln!(o, "{}", lines.next().unwrap_or_default());
        for (p, line) in fam.points.iter().zip(lines) {
            let _ = writeln!(o, "{line}");
            if p.interrupted {
                let _ = writeln!(
                    o,
                    "  (the point above is an interrupted tune's best so far)"
                );
            }
        }
        if fam
            .points
            .iter()
            .any(|p| p.verdicts.iter().any(|v| v.contains("on its")))
        {
            let _ = writeln!(
                o,
                "  (on a bound): a tuned parameter ended on its bound, so that point may not be the \
                 family's best for its λ; the records' verdicts say which"
            );
        }
        if let Some(v) = &fam.verdict {
            let _ = writeln!(o, "  {v}");
        }
    }
    o.trim_end().to_string()
}

/// The fronts on log-log axes (lag → noise), the reference as a cross.
fn draw(f: &Front, dir: &Path) -> Result<[PathBuf; 2]> {
    let mut series: Vec<Series> = f
        .families
        .iter()
        .filter(|fam| !fam.points.is_empty())
        .map(|fam| {
            let mut pts: Vec<(f64, f64)> = fam.points.iter().map(|p| (p.lag, p.noise)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series::line(fam.family.clone(), pts)
        })
        .collect();
    if let Some((l, n)) = f.reference {
        // a cross a fifth of a decade wide
        let k = 10f64.powf(0.1);
        series.push(Series::dashed(
            "reference",
            vec![
                (l / k, n / k),
                (l * k, n * k),
                (l, n),
                (l / k, n * k),
                (l * k, n / k),
            ],
        ));
    }
    let mut panel = Panel::new(
        "lag/noise trade-off: each family's tuned sets for λ from small (left: fast, noisy) to large",
        "lag error (MSE on the clean input)",
        "noise error (mean square the noise adds)",
        series,
    );
    panel.log_x = true;
    panel.log_y = true;
    let fig = Figure {
        title: format!("sond front: {}", f.name),
        panels: vec![panel],
        columns: 1,
    };
    plot::save(&fig, dir, &format!("{}_front", f.name))
}
