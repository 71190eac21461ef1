//! `sond design`: "which differentiator for this noise?" Every family (tune::design) tuned
//! on one differentiator tuning config's scenario, objective, seeds, solver budget and
//! stopping rules, one after another (each tune's candidates on every thread), ranked in
//! one table; one tuned record per family and a summary JSON; `--plot` draws the tuned
//! estimates side by side and the costs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use tune::design::{family_spec, FAMILIES};
use tune::spec::ObjectiveSpec;
use tune::{Flow, LogRecord, TuneSpec, TunedRecord};

use super::text_table::{self, left, right, Col};
use crate::cli::DesignArgs;
use crate::plot::{self, Figure, Panel, Series};
use app::config::invalid;
use app::exit::INTERRUPTED;
use app::fsutil::{ensure_dir, read_input, write_atomic};
use app::runner::{run_job, stop_on_ctrl_c, threads};

/// Version of the `<name>.design.json` summary.
const SUMMARY_VERSION: u32 = 1;

/// One family's line of the summary.
#[derive(Debug, Serialize, Deserialize)]
struct Row {
    family: String,
    /// The tuned record (absent for a family that could not run).
    record: Option<PathBuf>,
    /// Why the family was not tuned.
    skipped: Option<String>,
    cost: Option<f64>,
    held_out_cost: Option<f64>,
    /// The indices the weights use, at the tuned set.
    indices: std::collections::BTreeMap<String, f64>,
    /// A discrete-time filter's stated latency in samples (beyond the one-sample hold of
    /// every method).
    latency_samples: Option<f64>,
    convergence: String,
    parameters: std::collections::BTreeMap<String, f64>,
    verdicts: Vec<String>,
    evaluations: u64,
    wall_time_s: f64,
}

#[derive(Debug, Serialize, Deserialize)]
struct Summary {
    schema_version: u32,
    name: String,
    config: String,
    /// The indices the objective weighs (the table's columns).
    objective_indices: Vec<String>,
    /// Ranked by tuned cost (families that could not run last).
    families: Vec<Row>,
}

/// Run `sond design`.
pub fn run(args: &DesignArgs) -> Result<ExitCode> {
    if let Some(path) = &args.summary {
        // the table of a design already run, from its summary
        let text = read_input(path)?;
        let summary: Summary = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a design summary", path.display()))?;
        if summary.schema_version != SUMMARY_VERSION {
            bail!(
                "{}: schema_version: {} is not supported: this build reads design summaries of \
                 version {SUMMARY_VERSION}",
                path.display(),
                summary.schema_version
            );
        }
        println!(
            "{}",
            render(
                &summary.config,
                &summary.objective_indices,
                &summary.families,
                args.markdown
            )
        );
        return Ok(ExitCode::SUCCESS);
    }
    let config = args
        .config
        .as_ref()
        .expect("clap requires CONFIG without --summary");
    let (name, spec) = super::tune::load_spec(config, &args.overrides.overrides)?;
    if !matches!(spec.objective, ObjectiveSpec::Differentiator { .. }) {
        bail!("{name}: objective.kind: `sond design` compares differentiators; this is a controller tune");
    }
    let families = chosen(args.families.as_deref())?;
    // the config itself must be valid (a bad method index, a bad scenario: an error)
    spec.validate().map_err(|p| invalid(&name, &p))?;
    // every family's config is built and validated before anything runs; a family that
    // cannot run on this scenario is skipped with its reason
    let mut jobs = Vec::new();
    let mut rows = Vec::new();
    for f in &families {
        match family_spec(&spec, f).and_then(|s| s.validate().map_err(|p| p.to_string())) {
            Ok(job) => jobs.push((f.clone(), job)),
            Err(why) => rows.push(skipped(f, why)),
        }
    }
    if jobs.is_empty() {
        let why: Vec<String> = rows.iter().filter_map(|r| r.skipped.clone()).collect();
        bail!(
            "{name}: no family can run on this config: {}",
            why.join("; ")
        );
    }
    ensure_dir(&args.out)?;
    let threads = threads(args.threads);
    let stop = stop_on_ctrl_c();
    eprintln!(
        "designing on {name}: {} families on {threads} thread(s), the same objective and budget each",
        jobs.len()
    );
    let mut records = Vec::new();
    let mut interrupted = false;
    for (i, (family, job)) in jobs.iter().enumerate() {
        let files = super::tune::files(&args.out, &job.spec.name, Some(config));
        let started = Instant::now();
        let mut last = Instant::now();
        let mut watch = |rec: &LogRecord| {
            if last.elapsed().as_secs_f64() >= args.progress_every {
                last = Instant::now();
                eprintln!(
                    "progress: {family}: iteration {} ({}), {} evaluations, best cost {:.6e}",
                    rec.iteration, rec.stage, rec.evaluations, rec.best_cost
                );
            }
            if stop.load(Ordering::SeqCst) {
                Flow::Interrupt
            } else {
                Flow::Continue
            }
        };
        let record = run_job(job, &files, threads, None, &mut watch)
            .with_context(|| format!("family {family}"))?;
        eprintln!(
            "[{}/{}] {family}: cost {} after {} evaluations in {:.1} s",
            i + 1,
            jobs.len(),
            record.tuned.cost.map_or("–".into(), |c| format!("{c:.6e}")),
            record.evaluations,
            started.elapsed().as_secs_f64()
        );
        interrupted |= record.interrupted;
        rows.push(row(family, &files.record, &record));
        records.push((family.clone(), record));
        if interrupted {
            break;
        }
    }
    // ranked: tuned cost, then the family order (stable)
    rows.sort_by(|a, b| match (a.cost, b.cost) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    let ObjectiveSpec::Differentiator { weights, .. } = &spec.objective else {
        unreachable!("checked at the start")
    };
    let objective_indices: Vec<String> = weights
        .pairs()
        .iter()
        .filter(|(_, w)| *w != 0.0)
        .map(|(n, _)| n.to_string())
        .collect();
    println!(
        "{}",
        render(&name, &objective_indices, &rows, args.markdown)
    );
    let summary = Summary {
        schema_version: SUMMARY_VERSION,
        name: spec.name.clone(),
        config: name.clone(),
        objective_indices,
        families: rows,
    };
    let path = args.out.join(format!("{}.design.json", spec.name));
    write_atomic(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    eprintln!(
        "wrote {} and one tuned record per family in {}",
        path.display(),
        args.out.display()
    );
    if let Some(dir) = &args.plot {
        for p in plot_all(&spec, &records, &summary, dir)? {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(if interrupted {
        eprintln!("interrupted: the families tuned so far are in the table");
        ExitCode::from(INTERRUPTED)
    } else {
        ExitCode::SUCCESS
    })
}

/// The families asked for (default: all), each once, each a family.
pub(crate) fn chosen(list: Option<&[String]>) -> Result<Vec<String>> {
    let families: Vec<String> = match list {
        Some(list) => list.to_vec(),
        None => FAMILIES.iter().map(|s| s.to_string()).collect(),
    };
    if let Some(bad) = families.iter().find(|f| !FAMILIES.contains(&f.as_str())) {
        bail!(
            "--families: `{bad}` is not a family (the families: {})",
            FAMILIES.join(", ")
        );
    }
    if let Some(f) = families
        .iter()
        .enumerate()
        .find_map(|(i, f)| families[..i].contains(f).then_some(f))
    {
        bail!("--families: `{f}` is named twice");
    }
    if families.is_empty() {
        bail!("--families: name at least one family");
    }
    Ok(families)
}

fn skipped(family: &str, why: String) -> Row {
    Row {
        family: family.into(),
        record: None,
        skipped: Some(why),
        cost: None,
        held_out_cost: None,
        indices: Default::default(),
        latency_samples: None,
        convergence: "–".into(),
        parameters: Default::default(),
        verdicts: Vec::new(),
        evaluations: 0,
        wall_time_s: 0.0,
    }
}

fn row(family: &str, path: &Path, r: &TunedRecord) -> Row {
    let free: Vec<&str> = r.config.free.iter().map(|p| p.name.as_str()).collect();
    let latency = match (family, r.tuned.parameters.get("delay")) {
        ("savgol", Some(d)) => Some(*d),
        ("savgol" | "butterworth" | "kalman", _) => Some(0.0),
        _ => None,
    };
    Row {
        family: family.into(),
        record: Some(path.to_path_buf()),
        skipped: None,
        cost: r.tuned.cost,
        held_out_cost: r.held_out.as_ref().and_then(|h| h.tuned_cost),
        indices: r.tuned.breakdown.clone(),
        latency_samples: latency,
        convergence: match r.tuned.converged {
            Some(true) => "converged".into(),
            Some(false) => "NOT converged".into(),
            None => r.tuned.convergence.clone(),
        },
        parameters: r
            .tuned
            .parameters
            .iter()
            .filter(|(k, _)| free.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), *v))
            .collect(),
        verdicts: r.verdicts.iter().map(|v| v.to_string()).collect(),
        evaluations: r.evaluations,
        wall_time_s: r.wall_time_s,
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or("–".into(), |c| format!("{c:.4e}"))
}

/// The ranked table (text, or Markdown as in docs/results.md), and each family's notes.
fn render(config: &str, indices: &[String], rows: &[Row], markdown: bool) -> String {
    use std::fmt::Write;
    let mut head = vec![
        "rank".to_string(),
        "family".into(),
        "cost".into(),
        "held-out".into(),
    ];
    head.extend(indices.iter().cloned());
    head.extend(["latency".into(), "step".into(), "tuned parameters".into()]);
    let mut body: Vec<Vec<String>> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let mut line = vec![
            if r.cost.is_some() {
                (i + 1).to_string()
            } else {
                "–".into()
            },
            r.family.clone(),
            num(r.cost),
            num(r.held_out_cost),
        ];
        line.extend(indices.iter().map(|k| num(r.indices.get(k).copied())));
        line.push(r.latency_samples.map_or("–".into(), |d| format!("{d} smp")));
        line.push(if r.skipped.is_some() {
            "skipped".into()
        } else {
            r.convergence.clone()
        });
        line.push(
            r.parameters
                .iter()
                .map(|(k, v)| format!("{k}={v:.6}"))
                .collect::<Vec<_>>()
                .join(" "),
        );
        body.push(line);
    }
    if markdown {
        return markdown_table(&head, &body, rows);
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "sond design on {config}: every family tuned on the same objective and budget, ranked by \
         tuned cost (over the training seeds; held-out: on the noise seeds it was not tuned on; \
         the objective's indices at the tuned set; every index is in the summary and the records)"
    );
    // The family and the tuned parameters are words, left-aligned; the figures right.
    let cols: Vec<Col> = (0..head.len())
        .map(|c| {
            let gap = if c == 0 { 0 } else { 2 };
            if c == 1 || c + 1 == head.len() {
                left(gap)
            } else {
                right(gap)
            }
        })
        .collect();
    let grid: Vec<Vec<String>> = std::iter::once(head).chain(body).collect();
    out.push_str(&text_table::render(&cols, &grid));
    if let Some(best) = rows.first().filter(|r| r.cost.is_some()) {
        if let Some(sond) = rows.iter().find(|r| r.family == "sond" && r.cost.is_some()) {
            if best.family != "sond" {
                let _ = writeln!(
                    out,
                    "The best here is {}, not the SOND: its tuned cost is {:.2}× lower than the tuned SOND's.",
                    best.family,
                    sond.cost.unwrap_or(f64::NAN) / best.cost.unwrap_or(f64::NAN)
                );
            } else {
                let _ = writeln!(out, "The tuned SOND ranks first here.");
            }
        }
    }
    for r in rows {
        if let Some(why) = &r.skipped {
            let _ = writeln!(out, "  {}: not tuned: {why}", r.family);
        }
        for v in &r.verdicts {
            let _ = writeln!(out, "  NOTE ({}): {v}", r.family);
        }
    }
    out.trim_end().to_string()
}

/// The Markdown form: the table, then the notes as a list.
fn markdown_table(head: &[String], body: &[Vec<String>], rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "| {} |", head.join(" | "));
    let align: Vec<&str> = (0..head.len())
        .map(|c| {
            if c == 1 || c + 1 == head.len() || c + 2 == head.len() {
                "---"
            } else {
                "---:"
            }
        })
        .collect();
    let _ = writeln!(out, "|{}|", align.join("|"));
    for l in body {
        let _ = writeln!(out, "| {} |", l.join(" | "));
    }
    let notes: Vec<String> = rows
        .iter()
        .flat_map(|r| {
            r.skipped
                .iter()
                .map(move |why| format!("- {}: not tuned: {why}", r.family))
                .chain(
                    r.verdicts
                        .iter()
                        .map(move |v| format!("- {}: {v}", r.family)),
                )
        })
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "\n{}", notes.join("\n"));
    }
    out.trim_end().to_string()
}

/// The tuned estimates side by side (`compare --plot`'s figures on one scenario holding
/// every tuned family) and a stick chart of the costs.
fn plot_all(
    spec: &TuneSpec,
    records: &[(String, TunedRecord)],
    summary: &Summary,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let ObjectiveSpec::Differentiator {
        scenario, method, ..
    } = &spec.objective
    else {
        unreachable!("checked at the start")
    };
    let mut sc = scenario.clone();
    let base = sc.methods[*method].clone();
    sc.methods = records
        .iter()
        .map(|(family, r)| {
            let mut m = base.clone();
            // the family's parameter set with every tuned (and fixed) value of the record
            let (mut p, _) = tune::design::family(family, scenario)
                .unwrap_or_else(|_| (base.method.clone(), Vec::new()));
            for (k, v) in &r.tuned.parameters {
                p.set(k, *v);
            }
            m.method = p;
            m.label = Some(format!("{family} tuned"));
            m.paper = None;
            m
        })
        .collect();
    let s = sc
        .validate()
        .map_err(|p| anyhow::anyhow!("the tuned families' scenario: {p}"))?;
    let traces: Vec<_> = super::figures::traces(&s).into_iter().flatten().collect();
    let mut written = super::figures::write(&s, &traces, dir)?;
    let costs: Vec<(usize, &Row, f64)> = summary
        .families
        .iter()
        .enumerate()
        .filter_map(|(i, r)| Some((i + 1, r, r.cost?)))
        .collect();
    // a stick from a baseline a little below the least cost up to each family's cost
    let floor = costs.iter().map(|c| c.2).fold(f64::INFINITY, f64::min) / 1.5;
    let mut sticks: Vec<Series> = costs
        .iter()
        .map(|&(i, r, c)| {
            let x = i as f64;
            Series::line(
                format!("{i}. {} {c:.3e}", r.family),
                vec![(x, floor), (x, c)],
            )
        })
        .collect();
    sticks.push(Series::dashed(
        "baseline",
        vec![(0.0, floor), ((costs.len() + 1) as f64, floor)],
    ));
    let mut panel = Panel::new(
        "tuned cost by family (ranked; log scale)",
        "rank",
        "tuned cost",
        sticks,
    );
    panel.log_y = true;
    let fig = Figure {
        title: format!("sond design: {}", spec.name),
        panels: vec![panel],
        columns: 1,
    };
    written.extend(plot::save(&fig, dir, "design_costs")?);
    Ok(written)
}
