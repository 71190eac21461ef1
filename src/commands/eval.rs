//! `sond eval`: re-simulate tuned parameter sets beside the reference (paper's)
//! parameters under the same objective and scenario.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{anyhow, Result};
use tune::spec::ObjectiveSpec;
use tune::verdicts::Verdict;
use tune::{Assessment, HeldOut, TunedRecord};

use super::text_table::{self, left, right};
use crate::cli::EvalArgs;
use app::config::invalid;

/// The objective of a record, in words: `1·ITAE`, the scenario's step and name.
fn objective_text(r: &TunedRecord) -> (String, f64, String) {
    fn terms(pairs: &[(&str, f64)]) -> String {
        pairs
            .iter()
            .filter(|(_, w)| *w != 0.0)
            .map(|(n, w)| format!("{w}·{}", n.to_uppercase()))
            .collect::<Vec<_>>()
            .join(" + ")
    }
    match &r.config.objective {
        // The step the scenario runs at (an `"auto"` step is resolved by validation).
        ObjectiveSpec::Differentiator {
            scenario,
            weights,
            gamma_rule,
            ..
        } => {
            let step = scenario.validate().map_or(f64::NAN, |s| s.step);
            let w = tune::spec::GammaRule::applied(gamma_rule.as_ref(), weights, step);
            let mut t = terms(&w.pairs());
            if w.is_ground_truth_free() {
                t.push_str(" (ground-truth-free: no true derivative used");
                if let Some(g) = gamma_rule {
                    t.push_str(&format!(
                        "; TV weight by PyNumDiff's rule for a cutoff of {} Hz",
                        g.cutoff_hz
                    ));
                }
                t.push(')');
            }
            (t, step, scenario.name.clone())
        }
        ObjectiveSpec::Controller {
            scenario,
            weights,
            robust,
        } => {
            let mut t = terms(&weights.pairs());
            if let Some(rb) = robust {
                let how = match rb.aggregate {
                    tune::objectives::controller::Aggregate::Mean => "mean",
                    tune::objectives::controller::Aggregate::Worst => "worst case",
                };
                t.push_str(&format!(
                    " ({how} over the nominal plant and {} varied ones)",
                    rb.samples
                ));
            }
            (t, scenario.step, scenario.name.clone())
        }
    }
}

fn cost_text(c: Option<f64>) -> String {
    c.map_or("failed".to_string(), |c| format!("{c:.6e}"))
}

/// Whether `tuned` beats `reference`, in words.
fn verdict(tuned: Option<f64>, reference: Option<f64>) -> String {
    match (tuned, reference) {
        (Some(t), Some(r)) if t < r => format!("better ({:.3}× the reference cost)", t / r),
        (Some(t), Some(r)) if t > r => format!("WORSE ({:.3}× the reference cost)", t / r),
        (Some(_), Some(_)) => "equal".to_string(),
        _ => "not comparable (an evaluation failed)".to_string(),
    }
}

/// A record (as written, or as re-simulated) as a table.
pub fn print_record(path: &Path, r: &TunedRecord) -> String {
    render(
        path,
        r,
        (&r.tuned, &r.reference),
        r.held_out.as_ref(),
        (&r.verdicts, &r.reference_verdicts),
    )
}

fn render(
    path: &Path,
    r: &TunedRecord,
    (tuned, reference): (&Assessment, &Assessment),
    held_out: Option<&HeldOut>,
    (verdicts, reference_verdicts): (&[Verdict], &[Verdict]),
) -> String {
    let (objective, step, scenario) = objective_text(r);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} ({}): {} on {scenario}, cost = {objective}, h = {step} s; {} after {} iterations, {} evaluations",
        r.name,
        path.display(),
        r.method.to_uppercase(),
        if r.interrupted { "INTERRUPTED" } else { "finished" },
        r.iterations,
        r.evaluations
    );
    // One table of the parameters, the cost, the breakdown and the held-out cost (the
    // step-halving lines stand between the last two).
    let cols = [
        left(2).at_least(12),
        right(1).at_least(16),
        right(1).at_least(16),
        left(3),
    ];
    let row = |cells: [String; 4]| cells.to_vec();
    let mut grid = vec![row([
        "".into(),
        "tuned".into(),
        "reference".into(),
        "".into(),
    ])];
    for (name, v) in &tuned.parameters {
        let free = r.config.free.iter().any(|p| &p.name == name);
        let rv = reference.parameters.get(name).copied().unwrap_or(f64::NAN);
        let fixed = if free { "" } else { "(fixed)" };
        grid.push(row([
            name.clone(),
            format!("{v:.8}"),
            format!("{rv:.8}"),
            fixed.into(),
        ]));
    }
    grid.push(row([
        "cost".into(),
        cost_text(tuned.cost),
        cost_text(reference.cost),
        verdict(tuned.cost, reference.cost),
    ]));
    for (name, v) in &tuned.breakdown {
        let rv = reference.breakdown.get(name).copied().unwrap_or(f64::NAN);
        grid.push(row([
            name.clone(),
            format!("{v:.6e}"),
            format!("{rv:.6e}"),
            "".into(),
        ]));
    }
    if let Some(h) = held_out {
        grid.push(row([
            "held-out cost".into(),
            cost_text(h.tuned_cost),
            cost_text(h.reference_cost),
            verdict(h.tuned_cost, h.reference_cost),
        ]));
    }
    let mut lines = text_table::lines(&cols, &grid);
    let held_out_line = held_out.and_then(|_| lines.pop());
    for l in lines {
        let _ = writeln!(out, "{l}");
    }
    let _ = writeln!(out, "  step halving, tuned:     {}", tuned.convergence);
    let _ = writeln!(out, "  step halving, reference: {}", reference.convergence);
    let both_at_base = tuned.converged == Some(true) && reference.converged == Some(true);
    if let (Some(t), Some(rc), false) =
        (tuned.converged_cost, reference.converged_cost, both_at_base)
    {
        let _ = writeln!(
            out,
            "  at their converged steps: tuned {t:.6e}, reference {rc:.6e}: {}",
            verdict(Some(t), Some(rc))
        );
    }
    if let (Some(h), Some(line)) = (held_out, held_out_line) {
        let seeds: Vec<String> = h.seeds.iter().map(u64::to_string).collect();
        let _ = writeln!(out, "{line}");
        let _ = writeln!(
            out,
            "  held-out noise seeds {} (not tuned on): tuned set's held-out / training cost = {}",
            seeds.join(", "),
            h.held_out_over_training
                .map_or("–".to_string(), |q| format!("{q:.3}"))
        );
    }
    for v in verdicts {
        let _ = writeln!(out, "  NOTE (tuned set): {v}");
    }
    for v in reference_verdicts {
        let _ = writeln!(out, "  NOTE (reference set): {v}");
    }
    out
}

/// The figures of a record's tuned set beside its reference, in `dir`.
fn plot(path: &Path, dir: &Path) -> Result<Vec<PathBuf>> {
    app::fsutil::ensure_dir(dir)?;
    let r = load_record(path)?;
    let mut written = Vec::new();
    match &r.config.objective {
        ObjectiveSpec::Differentiator { .. } => {
            let s = app::config::load_scenario(path, &[], true)?;
            let traces: Vec<_> = super::figures::traces(&s).into_iter().flatten().collect();
            written.extend(super::figures::write(&s, &traces, dir)?);
        }
        ObjectiveSpec::Controller { .. } => {
            let scenarios = super::simulate::load_all(path, &[], true)?;
            let mut runs = Vec::new();
            for s in &scenarios {
                if let Ok((trace, _)) = s.trace() {
                    written.extend(super::control_figures::write_one(s, &trace.samples, dir)?);
                    runs.push((s.label.as_str(), trace.samples));
                }
            }
            let all: Vec<(&str, &[_])> = runs.iter().map(|(l, t)| (*l, &t[..])).collect();
            // the tuned and the reference set run on the record's one plant
            if let (true, Some(s)) = (all.len() > 1, scenarios.first()) {
                let sig = s.closed_loop.plant.signals();
                written.extend(super::control_figures::write_overlay(&all, &sig, dir)?);
            }
        }
    }
    Ok(written)
}

/// A re-simulated record: its path, the record, the tuned and reference assessments and
/// the held-out costs, the verdicts.
type Row = (
    PathBuf,
    TunedRecord,
    Assessment,
    Assessment,
    Option<HeldOut>,
    (Vec<Verdict>, Vec<Verdict>),
);

/// One Markdown row per record, for docs/results.md.
fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| tuning config | cost | h [s] | tuned cost | reference cost | tuned / reference | converged at h? (tuned; reference) | cost at the converged step (tuned; reference) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (path, r, t, re, _, _) in rows {
        let (objective, step, _) = objective_text(r);
        let ratio = match (t.cost, re.cost) {
            (Some(a), Some(b)) => verdict(Some(a), Some(b)),
            _ => "–".into(),
        };
        let yes = |a: &Assessment| match a.converged {
            Some(true) => "yes".to_string(),
            Some(false) => a
                .converged_step
                .map_or("no".into(), |h| format!("no (at {h})")),
            None => "–".into(),
        };
        let _ = writeln!(
            out,
            "| `{}` | {objective} | {step} | {} | {} | {ratio} | {}; {} | {}; {} |",
            path.display(),
            cost_text(t.cost),
            cost_text(re.cost),
            yes(t),
            yes(re),
            cost_text(t.converged_cost),
            cost_text(re.converged_cost),
        );
    }
    out
}

/// Read a tuned record (through the input size limit and the strict JSON reader:
/// a repeated key is refused with its path, as in every config).
pub fn load_record(path: &Path) -> Result<TunedRecord> {
    let name = path.display().to_string();
    let text = app::fsutil::read_input(path)?;
    super::validate::expect_kind(
        &name,
        &text,
        "tuned",
        "`sond tune` makes a tuned record from a tuning config (configs/tune/); `sond compare` \
         and `sond simulate` run scenario and controller configs",
    )?;
    let mut r: TunedRecord = app::config::parse_json(&name, &text, &[])?;
    app::records::attach_tune(&mut r.config, &app::records::base_of(path), &name)?;
    Ok(r)
}

pub fn run(args: &EvalArgs) -> Result<ExitCode> {
    if args.f32 {
        return super::f32_parity::run(args);
    }
    let mut rows = Vec::new();
    for path in &args.records {
        let r = load_record(path)?;
        let name = path.display().to_string();
        super::validate::admit_record(&name, &r, None)?;
        let job = r.config.validate().map_err(|p| invalid(&name, &p))?;
        let x: Vec<f64> = job
            .space
            .free()
            .iter()
            .map(|p| {
                r.tuned
                    .parameters
                    .get(&p.name)
                    .copied()
                    .ok_or_else(|| anyhow!("{name}: tuned.parameters has no `{}`", p.name))
            })
            .collect::<Result<_>>()?;
        let tuned = job.assess(&x);
        let reference = job.assess(&job.reference);
        let held_out = job.held_out(&x, tuned.cost);
        let verdicts = (
            tune::verdicts::verdicts(&job, &x),
            tune::verdicts::reference_verdicts(&job),
        );
        if let (Some(now), Some(then)) = (tuned.cost, r.tuned.cost) {
            if (now - then).abs() > 1e-9 * then.abs() {
                eprintln!(
                    "warning: {name}: the tuned cost re-simulates to {now:.9e}, the record says {then:.9e} \
                     (written by sond {})",
                    r.tool_version
                );
            }
        }
        rows.push((path.clone(), r, tuned, reference, held_out, verdicts));
    }
    if let Some(dir) = &args.plot {
        for path in &args.records {
            for file in plot(path, dir)? {
                eprintln!("wrote {}", file.display());
            }
        }
    }
    if args.markdown {
        print!("{}", markdown(&rows));
    } else if args.json {
        let v: Vec<_> = rows
            .iter()
            .map(|(p, r, t, re, h, v)| {
                serde_json::json!({"record": p, "name": r.name, "tuned": t, "reference": re, "held_out": h, "verdicts": v.0, "reference_verdicts": v.1})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for (p, r, t, re, h, v) in &rows {
            println!("{}", render(p, r, (t, re), h.as_ref(), (&v.0, &v.1)));
        }
    }
    Ok(ExitCode::SUCCESS)
}
