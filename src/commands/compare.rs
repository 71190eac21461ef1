//! `sond compare`: every method of every scenario, at the configured step and its
//! halvings, beside the paper's figures.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use serde::Serialize;
use sim::noise::AliasReport;
use sim::refine::{self, IndexTrend, Level, Refinement, TrendKind};
use sim::{Metrics, PaperFigures, Scenario};

use super::{figures, markdown, table};
use crate::cli::CompareArgs;
use app::config::load_scenario;

/// The whole report, as printed by `--json`.
#[derive(Debug, Serialize)]
struct Report {
    rows: Vec<Row>,
}

/// One method in one scenario.
#[derive(Debug, Serialize)]
pub(super) struct Row {
    pub(super) config: String,
    scenario: String,
    pub(super) method: String,
    /// The equations are not the original's (the label carries a `*`).
    pub(super) approximation: bool,
    /// What was implemented instead, if an approximation.
    pub(super) approximation_note: Option<&'static str>,
    /// Where the method's equations come from.
    source: &'static str,
    integrator: &'static str,
    step: f64,
    /// How the step was fixed: explicit, auto (with the deciding bound) or the sample period.
    step_choice: sim::stepping::StepChoice,
    /// Continuous, or sampled-data with its period and sampling phase.
    mode: sim::stepping::Mode,
    mse: Option<f64>,
    iae: Option<f64>,
    itae: Option<f64>,
    itse: Option<f64>,
    peak_after_settle: Option<f64>,
    arrival_time: Option<f64>,
    /// The ground-truth-free indices (they need no true derivative).
    pub(super) fidelity: Option<f64>,
    pub(super) total_variation: Option<f64>,
    pub(super) paper: Option<PaperFigures>,
    pub(super) converged: Option<bool>,
    pub(super) refinement: Option<RefinementReport>,
    pub(super) warnings: Vec<String>,
    pub(super) error: Option<String>,
}

#[derive(Debug, Serialize)]
pub(super) struct RefinementReport {
    pub(super) tolerance: f64,
    max_halvings: u32,
    pub(super) verdict: String,
    /// What the sequence of changes shows (see `sim::refine::TrendKind`).
    pub(super) trend_kind: TrendKind,
    /// Largest relative change of any index on each halving, coarsest first.
    pub(super) max_change_per_halving: Vec<f64>,
    /// Per index: relative change on each halving and the observed order.
    trend: Vec<IndexTrend>,
    pub(super) converged_step: Option<f64>,
    pub(super) converged_figures: Option<Figures>,
    pub(super) levels: Vec<LevelReport>,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Figures {
    pub(super) mse: f64,
    pub(super) iae: f64,
    pub(super) itae: f64,
    pub(super) itse: f64,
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
pub(super) struct LevelReport {
    halvings: u32,
    pub(super) step: f64,
    #[serde(flatten)]
    pub(super) figures: Figures,
    pub(super) change_to_finer: Option<BTreeMap<&'static str, f64>>,
    pub(super) aliased_noise: Vec<AliasReport>,
}

pub fn run(args: &CompareArgs) -> Result<ExitCode> {
    // Validate every config before running any, so that a typo in the last one
    // does not cost the time of the first.
    let scenarios = args
        .configs
        .iter()
        .map(|path| {
            Ok((
                path.as_path(),
                load_scenario(path, &args.config.overrides, args.reference)?,
            ))
        })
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
    } else if args.markdown {
        print!("{}", markdown::render(&scenarios, &rows));
    } else {
        print!("{}", table::render(&scenarios, &rows));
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
            let provenance = entry.method.provenance();
            let mut row = Row {
                config: path.display().to_string(),
                scenario: s.name.clone(),
                method: entry.label.clone(),
                approximation: provenance.approximation.is_some(),
                approximation_note: provenance.approximation,
                source: provenance.source,
                integrator: entry.method.stepping(s.scheme),
                step: s.step,
                step_choice: s.step_choice.clone(),
                mode: s.mode,
                mse: None,
                iae: None,
                itae: None,
                itse: None,
                peak_after_settle: None,
                arrival_time: None,
                fidelity: None,
                total_variation: None,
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
                    row.fidelity = Some(m.fidelity);
                    row.total_variation = Some(m.total_variation);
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
    let changes = refine::max_changes(r);
    let kind = refine::trend_kind(r);
    let sequence = changes
        .iter()
        .map(|c| format!("{:.3} %", 100.0 * c))
        .collect::<Vec<_>>()
        .join(", ");
    let trend = refine::trends(r);
    // The smallest observed order on the last halving among the indices that are
    // still above the tolerance (those that decide the verdict).
    let last_order = trend
        .iter()
        .filter(|t| t.changes.last().is_some_and(|c| *c > tol))
        .filter_map(|t| t.orders.last().copied().flatten())
        .reduce(f64::min);
    let order = last_order.map_or("–".to_string(), |p| format!("{p:.2}"));
    let mut verdict = match (kind, r.converged()) {
        (TrendKind::ConvergedAtBase, Some(l)) => format!(
            "converged at h = {} s: every index changes by {} at most on halving",
            l.step,
            pct(l.max_change())
        ),
        (_, Some(l)) => format!(
            "not converged at h = {} s (indices change by up to {} on halving); converged at \
             h = {} s (change {} on halving)",
            base.step,
            pct(base.max_change()),
            l.step,
            pct(l.max_change())
        ),
        (TrendKind::ShrinkingNotYetConverged, None) => format!(
            "not converged within {} halvings (h down to {} s, tolerance {}); the changes still \
             shrink with h (smallest observed order of an index on the last halving: {order}), \
             so more halvings may converge",
            r.settings.max_halvings,
            r.levels.last().map_or(base.step, |l| l.step),
            pct(Some(tol))
        ),
        (_, None) => format!(
            "no classical convergence: the changes do not shrink with h on the last halving \
             (smallest observed order of an index: {order}; h down to {} s, tolerance {}) — \
             chattering, or input that the finer steps begin to resolve",
            r.levels.last().map_or(base.step, |l| l.step),
            pct(Some(tol))
        ),
    };
    if s.is_sampled() {
        verdict = format!(
            "sampled-data mode: the discrete algorithm at Ts = {} s is the system run, so no \
             step refinement applies (its figures are exact for that target)",
            s.step
        );
    } else {
        verdict.push_str(&format!("; largest change per halving: {sequence}"));
    }
    // A finer step that samples the noise differently changes the input, not the method.
    let seen = |step: f64| {
        s.aliasing(step)
            .iter()
            .map(|a| a.seen.clone())
            .collect::<Vec<_>>()
    };
    let base_seen = seen(base.step);
    if let Some(l) = r.levels.iter().find(|l| seen(l.step) != base_seen) {
        verdict.push_str(&format!(
            "; NOTE: from h = {} s on the step samples the noise differently from the base \
             step (the input changes, not only the step), so changes from there on are the \
             input's as much as the method's",
            l.step
        ));
    }
    let checked_to = r
        .converged_level
        .map_or(r.levels.len() - 1, |i| i + 1)
        .min(r.levels.len() - 1);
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
        trend_kind: kind,
        max_change_per_halving: changes,
        trend,
        converged_step: r.converged().map(|l| l.step),
        converged_figures: r.converged().map(|l| Figures::from(&l.result)),
        levels: r.levels.iter().map(|l| level_report(s, l)).collect(),
    }
}

/// The four indices in the order of the paper's tables.
pub(super) fn indices(f: &Figures) -> [f64; 4] {
    [f.mse, f.iae, f.itae, f.itse]
}
