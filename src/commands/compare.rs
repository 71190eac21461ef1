//! `sond compare`: every method of every scenario, at the configured step and its
//! halvings, beside the paper's figures.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use serde::Serialize;
use sim::noise::AliasReport;
use sim::refine::{Level, Refinement};
use sim::{Metrics, PaperFigures, Scenario};

use super::figures;
use crate::cli::CompareArgs;
use crate::config::load_scenario;

/// The whole report, as printed by `--json`.
#[derive(Debug, Serialize)]
struct Report {
    rows: Vec<Row>,
}

/// One method in one scenario.
#[derive(Debug, Serialize)]
struct Row {
    config: String,
    scenario: String,
    method: String,
    integrator: &'static str,
    step: f64,
    mse: Option<f64>,
    iae: Option<f64>,
    itae: Option<f64>,
    itse: Option<f64>,
    peak_after_settle: Option<f64>,
    arrival_time: Option<f64>,
    paper: Option<PaperFigures>,
    converged: Option<bool>,
    refinement: Option<RefinementReport>,
    warnings: Vec<String>,
    error: Option<String>,
}

#[derive(Debug, Serialize)]
struct RefinementReport {
    tolerance: f64,
    max_halvings: u32,
    verdict: String,
    converged_step: Option<f64>,
    converged_figures: Option<Figures>,
    levels: Vec<LevelReport>,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Figures {
    mse: f64,
    iae: f64,
    itae: f64,
    itse: f64,
    peak_after_settle: f64,
    arrival_time: Option<f64>,
}

impl From<&Metrics> for Figures {
    fn from(m: &Metrics) -> Self {
        Self {
            mse: m.mse,
            iae: m.iae,
            itae: m.itae,
            itse: m.itse,
            peak_after_settle: m.peak_after_settle,
            arrival_time: m.arrival_time,
        }
    }
}

#[derive(Debug, Serialize)]
struct LevelReport {
    halvings: u32,
    step: f64,
    #[serde(flatten)]
    figures: Figures,
    change_to_finer: Option<BTreeMap<&'static str, f64>>,
    aliased_noise: Vec<AliasReport>,
}

pub fn run(args: &CompareArgs) -> Result<ExitCode> {
    // Validate every config before running any, so that a typo in the last one
    // does not cost the time of the first.
    let scenarios = args
        .configs
        .iter()
        .map(|path| Ok((path.as_path(), load_scenario(path, &args.config.overrides)?)))
        .collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    for (path, scenario) in &scenarios {
        rows.extend(assess(path, scenario));
    }
    if let Some(dir) = &args.plot {
        for (_, scenario) in &scenarios {
            // A method that diverged has its row marked already; draw the others.
            let traces: Vec<_> = figures::traces(scenario).into_iter().flatten().collect();
            for file in figures::write(scenario, &traces, dir)? {
                eprintln!("wrote {}", file.display());
            }
        }
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&Report { rows })?);
    } else {
        print!("{}", render(&scenarios, &rows));
    }
    if failed > 0 {
        eprintln!("Error: {failed} row(s) could not be computed (see the table)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn assess(path: &Path, s: &Scenario) -> Vec<Row> {
    let warnings: Vec<String> = s.aliasing(s.step).iter().map(|a| a.to_string()).collect();
    s.methods
        .iter()
        .zip(s.assess())
        .map(|(entry, outcome)| {
            let mut row = Row {
                config: path.display().to_string(),
                scenario: s.name.clone(),
                method: entry.label.clone(),
                integrator: s.scheme.name(),
                step: s.step,
                mse: None,
                iae: None,
                itae: None,
                itse: None,
                peak_after_settle: None,
                arrival_time: None,
                paper: entry.paper,
                converged: None,
                refinement: None,
                warnings: warnings.clone(),
                error: None,
            };
            match outcome {
                Ok(r) => {
                    let m = &r.base().result;
                    row.mse = Some(m.mse);
                    row.iae = Some(m.iae);
                    row.itae = Some(m.itae);
                    row.itse = Some(m.itse);
                    row.peak_after_settle = Some(m.peak_after_settle);
                    row.arrival_time = m.arrival_time;
                    row.converged = Some(r.base_converged());
                    row.refinement = Some(refinement_report(s, &r));
                }
                Err(e) => row.error = Some(e.to_string()),
            }
            row
        })
        .collect()
}

fn level_report(s: &Scenario, l: &Level<Metrics>) -> LevelReport {
    LevelReport {
        halvings: l.halvings,
        step: l.step,
        figures: Figures::from(&l.result),
        change_to_finer: l
            .change_to_finer
            .as_ref()
            .map(|c| c.iter().copied().collect()),
        aliased_noise: s.aliasing(l.step),
    }
}

fn refinement_report(s: &Scenario, r: &Refinement<Metrics>) -> RefinementReport {
    let tol = r.settings.tolerance;
    let base = r.base();
    let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.3} %", 100.0 * v));
    let mut verdict = match r.converged() {
        Some(l) if l.halvings == 0 => format!(
            "converged at h = {} s: every index changes by {} at most on halving",
            l.step,
            pct(l.max_change())
        ),
        Some(l) => format!(
            "not converged at h = {} s (indices change by up to {} on halving); converged at \
             h = {} s (change {} on halving)",
            base.step,
            pct(base.max_change()),
            l.step,
            pct(l.max_change())
        ),
        None => {
            let last = r.levels.iter().rev().find_map(|l| l.max_change());
            format!(
                "not converged within {} halvings (h down to {} s; last change {}, tolerance {})",
                r.settings.max_halvings,
                r.levels.last().map_or(base.step, |l| l.step),
                pct(last),
                pct(Some(tol))
            )
        }
    };
    let checked_to = r.converged_level.map_or(r.levels.len() - 1, |i| i + 1);
    if !s.aliasing(r.levels[checked_to].step).is_empty() {
        verdict.push_str(
            "; WARNING: the noise is aliased at every step checked, so this speaks of the \
             sampled input only, not of the continuous signal the config describes",
        );
    }
    RefinementReport {
        tolerance: tol,
        max_halvings: r.settings.max_halvings,
        verdict,
        converged_step: r.converged().map(|l| l.step),
        converged_figures: r.converged().map(|l| Figures::from(&l.result)),
        levels: r.levels.iter().map(|l| level_report(s, l)).collect(),
    }
}

/// The four indices in the order of the paper's tables.
fn indices(f: &Figures) -> [f64; 4] {
    [f.mse, f.iae, f.itae, f.itse]
}

fn render(scenarios: &[(&Path, Scenario)], rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for (path, s) in scenarios {
        let noise = if s.noise.is_empty() {
            String::new()
        } else {
            let n: Vec<String> = s.noise.iter().map(|n| n.describe()).collect();
            format!(" + noise {}", n.join(" + "))
        };
        let _ = writeln!(
            out,
            "{} ({}): r(t) = {}{}\n  {}, h = {} s, {} steps; indices on t ∈ [{}, {}) s",
            s.name,
            path.display(),
            s.signal.describe(),
            noise,
            s.scheme.name(),
            s.step,
            s.steps,
            s.window.start,
            s.window.end,
        );
        let mine: Vec<&Row> = rows
            .iter()
            .filter(|r| r.config == path.display().to_string())
            .collect();
        for w in mine.first().map_or(&[][..], |r| &r.warnings[..]) {
            let _ = writeln!(out, "  WARNING (allow_aliasing): {w}");
        }
        let _ = writeln!(
            out,
            "\n  {:<10} {:>10} {:>10}  {:>10} {:>10}  {:>10} {:>10}  {:>10} {:>10}  converged?",
            "method", "MSE", "(paper)", "IAE", "(paper)", "ITAE", "(paper)", "ITSE", "(paper)"
        );
        for r in &mine {
            let _ = write!(out, "  {:<10}", r.method);
            match (&r.refinement, &r.error) {
                (Some(rf), _) => {
                    let ours = indices(&rf.levels[0].figures);
                    let paper = r.paper.map(|p| [p.mse, p.iae, p.itae, p.itse]);
                    for (i, v) in ours.iter().enumerate() {
                        let p = paper.map_or("–".to_string(), |p| format!("{:.6}", p[i]));
                        let _ = write!(out, " {v:>10.6} {p:>10} ");
                    }
                    let _ = writeln!(
                        out,
                        " {}",
                        if r.converged == Some(true) {
                            "yes"
                        } else {
                            "NO"
                        }
                    );
                }
                (None, Some(e)) => {
                    let _ = writeln!(out, " FAILED: {e}");
                }
                (None, None) => unreachable!("a row has figures or an error"),
            }
        }
        for r in &mine {
            let Some(rf) = &r.refinement else { continue };
            let _ = writeln!(
                out,
                "\n  {} step halving (tolerance {} %): {}",
                r.method,
                100.0 * rf.tolerance,
                rf.verdict
            );
            let _ = writeln!(
                out,
                "    {:>12} {:>10} {:>10} {:>10} {:>10}  {:>9}  {:>10}",
                "h [s]", "MSE", "IAE", "ITAE", "ITSE", "max Δ→h/2", "noise seen"
            );
            for l in &rf.levels {
                let f = indices(&l.figures);
                let change = l
                    .change_to_finer
                    .as_ref()
                    .map(|c| c.values().copied().fold(0.0, f64::max))
                    .map_or("–".to_string(), |v| format!("{:.3} %", 100.0 * v));
                let seen = if l.aliased_noise.is_empty() {
                    "resolved"
                } else {
                    "ALIASED"
                };
                let mark = if Some(l.step) == rf.converged_step {
                    "  ← converged"
                } else {
                    ""
                };
                let _ = writeln!(
                    out,
                    "    {:>12} {:>10.6} {:>10.6} {:>10.6} {:>10.6}  {:>9}  {:>10}{mark}",
                    format!("{}", l.step),
                    f[0],
                    f[1],
                    f[2],
                    f[3],
                    change,
                    seen
                );
            }
        }
        out.push('\n');
    }
    out
}
