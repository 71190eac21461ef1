//! `sond simulate`: run each controller config, write its time series (CSV) and its
//! figures with the step-halving verdict (JSON), and print the figures side by side.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{anyhow, bail, Result};
use serde::Serialize;
use sim::closed_loop::{ControlSample, Mode};
use sim::control_metrics::ControlMetrics;
use sim::control_scenario::ControlScenario;
use sim::control_spec::ControlScenarioSpec;
use sim::plant::Signals;
use sim::refine::Refinement;

use super::control_figures;
use super::text_table::{self, left, Col};
use crate::cli::SimulateArgs;
use app::config::{load_json, Override};
use app::fsutil::{ensure_dir, write_atomic};

/// The metrics record written beside each time series.
#[derive(Debug, Serialize)]
struct Record<'a> {
    tool: &'static str,
    tool_version: &'static str,
    schema_version: u32,
    config: String,
    scenario: &'a str,
    description: &'a str,
    controller: &'a str,
    mode: String,
    integrator: &'static str,
    step: f64,
    horizon: f64,
    b0: f64,
    /// The plant's Coulomb friction, for a plant with such a term (the PMDC).
    #[serde(skip_serializing_if = "Option::is_none")]
    fc: Option<f64>,
    /// How the load's rate entered, for a plant whose dynamics see it (the PMDC).
    #[serde(skip_serializing_if = "Option::is_none")]
    dtl_dt: Option<&'static str>,
    /// The figures at the configured step.
    metrics: Option<ControlMetrics>,
    converged: Option<bool>,
    verdict: String,
    refinement: Option<Refinement<ControlMetrics>>,
    error: Option<String>,
    time_series: Option<String>,
}

/// One config's outcome.
struct Outcome {
    label: String,
    mode: String,
    metrics: Option<ControlMetrics>,
    verdict: String,
    error: Option<String>,
}

/// Load and validate a controller config, or the controller scenario of a tuned
/// controller record with its tuned numbers (labelled `tuned`; with `reference`, the
/// config's own numbers beside it, labelled `ref`); for a record the `--set` paths are
/// those of its scenario.
pub fn load_all(
    file: &Path,
    overrides: &[Override],
    reference: bool,
) -> Result<Vec<ControlScenario>> {
    let name = file.display().to_string();
    let text = app::fsutil::read_input(file)?;
    let doc: serde_json::Value = app::config::parse_json(&name, &text, &[])?;
    if !(doc.get("tuned").is_some() && doc.get("config").is_some()) {
        return Ok(vec![load(file, overrides)?]);
    }
    let r: tune::TunedRecord = app::config::parse_json(&name, &text, &[])?;
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &r.config.objective else {
        bail!("{name}: this record tunes a differentiator: `sond compare` and `sond freq` run it");
    };
    let base = serde_json::to_value(scenario)?;
    let label = validated(file, scenario)?.label;
    let mut tuned = base.clone();
    for (path, v) in &r.tuned.parameters {
        if !tune::objectives::controller::set_path(&mut tuned, path, *v) {
            bail!("{name}: tuned.parameters: `{path}` is not a number of the record's scenario");
        }
    }
    let mut docs = vec![(tuned, "tuned")];
    if reference {
        docs.push((base, "ref"));
    }
    docs.into_iter()
        .map(|(mut doc, which)| {
            doc["controller"]["label"] = format!("{label} {which}").into();
            // the record's name too: two records of one scenario do not overwrite each other
            doc["name"] = format!("{}_{}_{which}", scenario.name, r.name).into();
            let text = doc.to_string();
            let spec: ControlScenarioSpec = app::config::parse_json(&name, &text, overrides)?;
            validated(file, &spec)
        })
        .collect()
}

/// Load and validate a controller config; every problem is listed with its field path.
pub fn load(file: &Path, overrides: &[Override]) -> Result<ControlScenario> {
    let spec: ControlScenarioSpec = load_json(file, overrides)?;
    validated(file, &spec)
}

fn validated(file: &Path, spec: &ControlScenarioSpec) -> Result<ControlScenario> {
    spec.validate().map_err(|problems| {
        let list: Vec<String> = problems.0.iter().map(|p| format!("  - {p}")).collect();
        anyhow!(
            "{}: invalid config ({} problem{}):\n{}",
            file.display(),
            list.len(),
            if list.len() == 1 { "" } else { "s" },
            list.join("\n")
        )
    })
}

pub fn run(args: &SimulateArgs) -> Result<ExitCode> {
    // Validate every config before running any.
    let scenarios = args
        .configs
        .iter()
        .map(|p| {
            Ok(load_all(p, &args.config.overrides, args.reference)?
                .into_iter()
                .map(move |s| (p.as_path(), s)))
        })
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect::<Vec<_>>();
    let signals = common_signals(&scenarios)?;
    ensure_dir(&args.out)?;
    let mut outcomes = Vec::new();
    let mut traces = Vec::new();
    for (path, s) in &scenarios {
        let (outcome, trace) = simulate(path, s, &args.out)?;
        outcomes.push(outcome);
        traces.push(trace);
    }
    if let Some(dir) = &args.plot {
        for ((_, s), trace) in scenarios.iter().zip(&traces) {
            if let Some(samples) = trace {
                for f in control_figures::write_one(s, samples, dir)? {
                    eprintln!("wrote {}", f.display());
                }
            }
        }
        let all: Vec<_> = scenarios
            .iter()
            .zip(&traces)
            .filter_map(|((_, s), t)| t.as_ref().map(|t| (s.label.as_str(), &t[..])))
            .collect();
        if all.len() > 1 {
            for f in control_figures::write_overlay(&all, &signals, dir)? {
                eprintln!("wrote {}", f.display());
            }
        }
    }
    print!("{}", table(&outcomes, &signals, args.markdown));
    let failed = outcomes.iter().filter(|o| o.error.is_some()).count();
    if failed > 0 {
        eprintln!("Error: {failed} config(s) could not be completed (see the table)");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

/// The signals of the configs' plants, which must be the same: one table and one overlay
/// label every config's figures with them.
fn common_signals(scenarios: &[(&Path, ControlScenario)]) -> Result<Signals> {
    let Some(((first, s0), rest)) = scenarios.split_first() else {
        bail!("no controller config given");
    };
    let plant = &s0.closed_loop.plant;
    for (path, s) in rest {
        let other = &s.closed_loop.plant;
        if other.signals() != plant.signals() {
            let (a, b) = (plant.signals(), other.signals());
            bail!(
                "{}: its plant (`{}`: y is a {} in {}, u in {}) does not have the signals of {}'s \
                 (`{}`: a {} in {}, u in {}): one table and one overlay show every config in one \
                 set of units, so simulate them separately",
                path.display(),
                other.kind(),
                b.output,
                b.output_unit,
                b.control_unit,
                first.display(),
                plant.kind(),
                a.output,
                a.output_unit,
                a.control_unit
            );
        }
    }
    Ok(plant.signals())
}

fn mode_name(s: &ControlScenario) -> String {
    match s.closed_loop.mode {
        Mode::Continuous => "continuous".into(),
        Mode::Sampled {
            period_steps,
            scheme,
        } => format!(
            "sampled, Ts = {} s, {} controller, ZOH",
            period_steps as f64 * s.step,
            scheme.name()
        ),
    }
}

fn verdict(r: &Refinement<ControlMetrics>) -> String {
    let pct = |v: Option<f64>| v.map_or("–".into(), |v| format!("{:.2e}", v));
    match r.converged() {
        Some(l) if l.halvings == 0 => format!(
            "converged at h = {} s (change {} ≤ {})",
            l.step,
            pct(l.max_change()),
            r.settings.tolerance
        ),
        Some(l) => format!(
            "NOT converged at h = {} s (change {}); converged at h = {} s",
            r.base().step,
            pct(r.base().max_change()),
            l.step
        ),
        None => format!(
            "NOT converged within {} halvings (tolerance {})",
            r.settings.max_halvings, r.settings.tolerance
        ),
    }
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn simulate(
    path: &Path,
    s: &ControlScenario,
    out: &Path,
) -> Result<(Outcome, Option<Vec<ControlSample>>)> {
    let refinement = s.assess();
    let traced = s.trace();
    let (metrics, converged, verdict_text, error, refinement) = match (&refinement, &traced) {
        (Ok(r), Ok((_, m))) => (
            Some(*m),
            Some(r.base_converged()),
            verdict(r),
            None,
            refinement.ok(),
        ),
        (Err(e), _) | (_, Err(e)) => (None, None, "–".into(), Some(e.to_string()), None),
    };
    let stem = slug(&s.name);
    let csv_path: Option<PathBuf> = match &traced {
        Ok((trace, _)) => {
            let p = out.join(format!("{stem}.csv"));
            write_atomic(&p, csv(&trace.samples).as_bytes())?;
            eprintln!("wrote {}", p.display());
            Some(p)
        }
        Err(_) => None,
    };
    let l = &s.closed_loop;
    let record = Record {
        tool: "sond",
        tool_version: env!("CARGO_PKG_VERSION"),
        schema_version: sim::spec::SCHEMA_VERSION,
        config: path.display().to_string(),
        scenario: &s.name,
        description: &s.description,
        controller: &s.label,
        mode: mode_name(s),
        integrator: l.scheme.name(),
        step: s.step,
        horizon: s.horizon(),
        b0: l.controller.b0,
        fc: l.plant.coulomb_friction(),
        dtl_dt: l.plant.load_rate().then_some(match l.dtl {
            sim::plant::DtlHandling::Include => "include",
            sim::plant::DtlHandling::Ignore => "ignore",
        }),
        metrics,
        converged,
        verdict: verdict_text.clone(),
        refinement,
        error: error.clone(),
        time_series: csv_path.map(|p| p.display().to_string()),
    };
    let json_path = out.join(format!("{stem}.metrics.json"));
    write_atomic(
        &json_path,
        serde_json::to_string_pretty(&record)?.as_bytes(),
    )?;
    eprintln!("wrote {}", json_path.display());
    Ok((
        Outcome {
            label: s.label.clone(),
            mode: format!("{}, {} h = {} s", mode_name(s), l.scheme.name(), s.step),
            metrics,
            verdict: verdict_text,
            error,
        },
        traced.ok().map(|(t, _)| t.samples),
    ))
}

/// The CSV header; one row per kept sample.
pub const CSV_HEADER: &str = "t,setpoint,v1,v2,y,y_measured,ydot,z1,z2,z3,total_disturbance,u,\
torque,e_setpoint,e0,e1";

fn csv(samples: &[ControlSample]) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(samples.len() * 200);
    out.push_str(CSV_HEADER);
    out.push('\n');
    for q in samples {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            q.t,
            q.r,
            q.v1,
            q.v2,
            q.y,
            q.y_measured,
            q.ydot,
            q.z1,
            q.z2,
            q.z3,
            q.total_disturbance,
            q.u,
            q.text,
            q.error(),
            q.e0(),
            q.e1()
        );
    }
    out
}

/// Four significant digits, or a dash.
fn num(v: Option<f64>) -> String {
    match v {
        None => "–".into(),
        Some(0.0) => "0".into(),
        Some(v) => {
            let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.digits$}")
        }
    }
}

/// Reads one figure of a run.
type Figure = fn(&ControlMetrics) -> Option<f64>;

/// The figures of every config side by side, in the units of the plants' signals `sig`.
fn table(outcomes: &[Outcome], sig: &Signals, markdown: bool) -> String {
    let rows: [(String, Figure); 9] = [
        (format!("ITAE [{}]", sig.itae_unit), |m| Some(m.itae)),
        (format!("IAE [{}]", sig.iae_unit), |m| Some(m.iae)),
        (format!("ISE [{}]", sig.ise_unit), |m| Some(m.ise)),
        (format!("ISU [{}]", sig.isu_unit), |m| Some(m.isu)),
        (format!("max abs(u) [{}]", sig.control_unit), |m| {
            Some(m.max_abs_u)
        }),
        ("overshoot [%]".into(), |m| Some(m.overshoot_percent)),
        ("2 % settling time [s]".into(), |m| m.settling_time),
        (
            format!("disturbance peak abs(r − y) [{}]", sig.output_unit),
            |m| m.disturbance_peak,
        ),
        ("2 % recovery time [s]".into(), |m| m.recovery_time),
    ];
    let mut grid: Vec<Vec<String>> = Vec::new();
    let mut head = vec!["figure".to_string()];
    head.extend(outcomes.iter().map(|o| o.label.clone()));
    grid.push(head);
    for (i, (name, f)) in rows.iter().enumerate() {
        let mut row = vec![name.clone()];
        for o in outcomes {
            row.push(match (&o.metrics, &o.error) {
                (Some(m), _) => num(f(m)),
                (None, Some(e)) if i == 0 => format!("FAILED: {e}"),
                _ => "–".into(),
            });
        }
        grid.push(row);
    }
    let mut row = vec!["mode".to_string()];
    row.extend(outcomes.iter().map(|o| o.mode.clone()));
    grid.push(row);
    let mut row = vec!["step halving".to_string()];
    row.extend(outcomes.iter().map(|o| o.verdict.clone()));
    grid.push(row);
    render(&grid, markdown)
}

fn render(grid: &[Vec<String>], markdown: bool) -> String {
    if !markdown {
        let cols: Vec<Col> = (0..grid[0].len())
            .map(|c| left(if c == 0 { 0 } else { 2 }))
            .collect();
        return text_table::render(&cols, grid);
    }
    let cols = grid[0].len();
    let width: Vec<usize> = (0..cols)
        .map(|c| grid.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (i, r) in grid.iter().enumerate() {
        let cells: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, v)| format!("{v:<w$}", w = width[c]))
            .collect();
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
        if i == 0 {
            let rule: Vec<String> = width.iter().map(|w| "-".repeat(*w)).collect();
            out.push_str(&format!("| {} |\n", rule.join(" | ")));
        }
    }
    out
}
