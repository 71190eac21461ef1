//! `sond sensitivity`: at a parameter point (default: the reference, i.e. the paper's), each
//! index's normalised gradient and Hessian by finite differences (tune::sensitivity), its
//! eigen-directions (identifiable combinations and ridges), and whether the point is
//! stationary for it: the evidence for or against "these gains are an optimum of that index".

use std::fmt::Write;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Result};
use tune::sensitivity::{sensitivity, IndexSensitivity, STATIONARY};
use tune::spec::ObjectiveSpec;
use tune::{FreeParam, TuneSpec};

use crate::cli::{SensitivityArgs, SensitivityPoint};
use app::config::invalid;
use app::fsutil::read_input;

/// The most parameters a sensitivity varies: 12 give 289 evaluations per step, at most 1,156.
const MAX_PARAMETERS: usize = 12;

/// Run `sond sensitivity`.
pub fn run(args: &SensitivityArgs) -> Result<ExitCode> {
    let name = args.file.display().to_string();
    let text = read_input(&args.file)?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| anyhow!("{name}: not JSON: {e}"))?;
    // a tuned record carries its config; a tuning config is one
    let (mut spec, tuned): (TuneSpec, Option<std::collections::BTreeMap<String, f64>>) =
        if doc.get("tuned").is_some() && doc.get("config").is_some() {
            if !args.overrides.overrides.is_empty() {
                bail!(
                    "--set: {name} is a tuned record, whose config is what it was tuned on; \
                     change its config (`config` in the record) or run on a tuning config"
                );
            }
            let r = super::eval::load_record(&args.file)?;
            (r.config, Some(r.tuned.parameters))
        } else {
            (
                super::tune::load_spec(&args.file, &args.overrides.overrides)?.1,
                None,
            )
        };
    let at_tuned = matches!(args.at, SensitivityPoint::Tuned);
    if at_tuned && tuned.is_none() {
        bail!("--at tuned: {name} is a tuning config, not a tuned record");
    }
    // at a record's tuned set, every parameter of the method is the tuned one (the fixed
    // ones too), so that a parameter --free names varies around the tuned point itself
    if let (
        true,
        Some(t),
        ObjectiveSpec::Differentiator {
            scenario, method, ..
        },
    ) = (at_tuned, &tuned, &mut spec.objective)
    {
        if let Some(m) = scenario.methods.get_mut(*method) {
            for (k, v) in t {
                m.method.set(k, *v);
            }
        }
    }
    if let Some(names) = &args.free {
        let ObjectiveSpec::Differentiator {
            scenario, method, ..
        } = &spec.objective
        else {
            bail!("--free: only for a differentiator objective (a controller's are its config's free paths)");
        };
        let params = &scenario
            .methods
            .get(*method)
            .ok_or_else(|| anyhow!("{name}: objective.method: no such method"))?
            .method;
        let mut free = Vec::new();
        for n in names {
            let v = match (&tuned, at_tuned) {
                (Some(t), true) => t.get(n).copied(),
                _ => params.get(n),
            }
            .ok_or_else(|| {
                anyhow!(
                    "--free: `{n}` is not a parameter of {} (it has {})",
                    params.kind(),
                    params.names().join(", ")
                )
            })?;
            // a band around the point just wider than the largest relative step (e^{±1e-2}),
            // which must keep the parameter valid
            if v == 0.0 || !v.is_finite() {
                bail!("--free: `{n}` = {v}: a relative step needs a finite value ≠ 0");
            }
            let (lo, hi) = (v * (-0.0101f64).exp(), v * 0.0101f64.exp());
            let ts = scenario.sample_period();
            for end in [lo, hi] {
                let mut q = params.clone();
                q.set(n, end);
                if let Err(e) = q.build_at(ts) {
                    bail!(
                        "--free: `{n}` = {v}: a relative step of 1 % takes it to {end}, where \
                         {} ({}); it cannot be varied here",
                        e.rule,
                        e.name
                    );
                }
            }
            free.push(FreeParam {
                name: n.clone(),
                lower: lo.min(hi),
                upper: lo.max(hi),
                log: false,
            });
        }
        spec.free = free;
    }
    // max_step_wn refuses candidates for the tuner; a step around a point on its edge would
    // be refused, and it is no property of the indices: not applied here
    if let ObjectiveSpec::Differentiator { max_step_wn, .. } = &mut spec.objective {
        *max_step_wn = None;
    }
    let job = spec.validate().map_err(|p| invalid(&name, &p))?;
    let names: Vec<String> = job.space.free().iter().map(|p| p.name.clone()).collect();
    // the stencil grows as 2n² evaluations per step, up to four steps
    if names.len() > MAX_PARAMETERS {
        bail!(
            "{name}: {} parameters: the sensitivity takes at most {MAX_PARAMETERS} (each step \
             evaluates 1 + 2n + 2n(n − 1) points); name fewer with --free",
            names.len()
        );
    }
    let x: Vec<f64> = if at_tuned {
        let t = tuned.as_ref().expect("checked above");
        names
            .iter()
            .map(|n| {
                t.get(n)
                    .copied()
                    .ok_or_else(|| anyhow!("{name}: tuned.parameters has no `{n}`"))
            })
            .collect::<Result<_>>()?
    } else {
        job.reference.clone()
    };
    let threads = app::runner::threads(args.threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start the worker threads: {e}"))?;
    let figures = pool
        .install(|| sensitivity(&job.objective, &x))
        .map_err(|e| anyhow!("{name}: {e}"))?;
    if args.json {
        let v = serde_json::json!({
            "file": name,
            "at": if at_tuned { "tuned" } else { "reference" },
            "parameters": names,
            "point": x,
            "stationary_below": STATIONARY,
            "indices": figures,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("{}", report(&args.file, at_tuned, &names, &x, &figures));
    }
    Ok(ExitCode::SUCCESS)
}

fn combination(names: &[String], v: &[f64]) -> String {
    let mut terms: Vec<(f64, &str)> = v
        .iter()
        .zip(names)
        .filter(|(c, _)| c.abs() >= 0.05)
        .map(|(c, n)| (*c, n.as_str()))
        .collect();
    terms.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    terms
        .iter()
        .enumerate()
        .map(|(i, (c, n))| {
            let sign = if *c < 0.0 {
                "− "
            } else if i > 0 {
                "+ "
            } else {
                ""
            };
            format!("{sign}{:.3}·ln {n}", c.abs())
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn report(
    file: &Path,
    at_tuned: bool,
    names: &[String],
    x: &[f64],
    figures: &[IndexSensitivity],
) -> String {
    let mut o = String::new();
    let point: Vec<String> = names
        .iter()
        .zip(x)
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    let _ = writeln!(
        o,
        "sensitivity of {} at its {} set ({}): g = ∂ln f/∂ln x (a parameter's relative change), \
         H = (1/f)·∂²f/∂ln x² by central differences",
        file.display(),
        if at_tuned { "tuned" } else { "reference" },
        point.join(", ")
    );
    for s in figures {
        let grads: Vec<String> = names
            .iter()
            .zip(&s.gradient)
            .map(|(n, g)| format!("{n} {g:+.4e}"))
            .collect();
        let (imax, gmax) = s
            .gradient
            .iter()
            .enumerate()
            .fold(
                (0, 0.0_f64),
                |b, (i, g)| if g.abs() > b.1.abs() { (i, *g) } else { b },
            );
        let _ = writeln!(o, "\n{} = {:.6e}", s.index, s.value);
        let _ = writeln!(
            o,
            "  g: {}   (step δ = {:.2e}{})",
            grads.join(", "),
            s.step,
            if s.step_converged {
                ", converged on halving"
            } else {
                "; NOT converged on halving: the index is not smooth at this scale"
            }
        );
        let _ = writeln!(
            o,
            "  {}",
            if s.stationary {
                format!("stationary: every |g| ≤ {STATIONARY}")
            } else {
                format!(
                    "not stationary: a 1 % change of {} changes it by {:.3} % (|g| = {:.3e} > {STATIONARY})",
                    names[imax],
                    gmax.abs(),
                    gmax.abs()
                )
            }
        );
        if !s.step_converged {
            let _ = writeln!(
                o,
                "  (the eigen-directions below are of a step that did not settle: not reliable, \
                 and none is called a ridge)"
            );
        }
        for d in &s.directions {
            let _ = writeln!(
                o,
                "  λ = {:+.4e}  {}{}",
                d.eigenvalue,
                combination(names, &d.vector),
                if d.ridge {
                    "   ← ridge: the index does not see this combination"
                } else {
                    ""
                }
            );
        }
    }
    o.trim_end().to_string()
}
