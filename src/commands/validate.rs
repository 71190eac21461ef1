//! `sond validate`: check each file against its schema (every structural problem),
//! then, where the structure is sound, against the rules of its kind (every semantic
//! problem), and list them all with their field paths.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use serde_json::Value;
use sim::spec::{Problem, Problems};

use crate::cli::ValidateArgs;
use app::config::{parse_json, parse_json_as, Override};
use app::schema::{describe, schema};
use app::schema_check::check;

pub use app::kind::{expect_kind, kind_of};

/// The outcome for one file with the `--set` overrides applied: its kind (if told) and
/// every problem.
pub fn validate_text(
    name: &str,
    text: &str,
    overrides: &[Override],
    base: &Path,
) -> (Option<&'static str>, Vec<Problem>) {
    let mut doc: Value = match serde_json::from_str(text) {
        Ok(d) => d,
        Err(e) => {
            return (
                None,
                vec![Problem {
                    path: "(file)".into(),
                    message: format!(
                        "malformed JSON at line {}, column {}: {e}",
                        e.line(),
                        e.column()
                    ),
                }],
            )
        }
    };
    for o in overrides {
        if let Err(e) = o.apply(&mut doc) {
            return (
                kind_of(&doc),
                vec![Problem {
                    path: "(--set)".into(),
                    message: format!("{e:#}"),
                }],
            );
        }
    }
    let Some(kind) = kind_of(&doc) else {
        return (
            None,
            vec![Problem {
                path: "(top level)".into(),
                message: "cannot tell the kind of file: expected a scenario config (`methods`), a \
                          controller config (`controller`), a tuning config (`objective`), a \
                          tuned record (`tuned`) or a sweep config (`base` and `grid` or `list`)"
                    .into(),
            }],
        );
    };
    let structural = check(&schema(kind).expect("a known kind"), &doc);
    if !structural.is_empty() {
        return (Some(kind), structural);
    }
    // The structure is sound: the typed parse (the same as the commands', overrides
    // included) and the rules.
    let o = overrides;
    // A measured record a config names is read (and its errors reported) first.
    let read = |e: anyhow::Error| {
        Some(Problems(vec![Problem {
            path: "(record)".into(),
            message: format!("{e:#}"),
        }]))
    };
    let problems = match kind {
        "scenario" => semantic::<sim::spec::ScenarioSpec, _>(name, text, o, |s| {
            match app::records::attach_scenario(s, base, name) {
                Err(e) => read(e),
                Ok(()) => s.validate().err(),
            }
        }),
        "controller" => semantic::<sim::control_spec::ControlScenarioSpec, _>(name, text, o, |s| {
            s.validate().err()
        }),
        // decoded as `sond tune` decodes it: a problem inside the solver or the objective
        // is named at its field, not at the tagged enum that holds it
        "tune" => typed_then(parse_json_as(name, text, o, app::config::tune_spec), |s| {
            match app::records::attach_tune(s, base, name) {
                Err(e) => read(e),
                Ok(()) => s.validate().err(),
            }
        }),
        // expanded as `sond sweep run` expands it: every job built and validated
        "sweep" => match app::sweep::load_text(name, text, o, base) {
            Ok(_) => Vec::new(),
            Err(e) => vec![Problem {
                path: "(sweep)".into(),
                message: format!("{e:#}"),
            }],
        },
        _ => semantic::<tune::TunedRecord, _>(name, text, o, |r| {
            match app::records::attach_tune(&mut r.config, base, name) {
                Err(e) => read(e),
                Ok(()) => record_problems(r),
            }
        }),
    };
    (Some(kind), problems)
}

fn semantic<T: serde::de::DeserializeOwned, F: FnOnce(&mut T) -> Option<Problems>>(
    name: &str,
    text: &str,
    overrides: &[Override],
    rules: F,
) -> Vec<Problem> {
    typed_then(parse_json::<T>(name, text, overrides), rules)
}

/// The typed parse's error as a problem, or the rules' problems of what it gave.
fn typed_then<T, F: FnOnce(&mut T) -> Option<Problems>>(
    parsed: anyhow::Result<T>,
    rules: F,
) -> Vec<Problem> {
    match parsed {
        Err(e) => vec![Problem {
            path: "(typed parse)".into(),
            message: format!("{e:#}"),
        }],
        Ok(mut spec) => rules(&mut spec).map(|p| p.0).unwrap_or_default(),
    }
}

/// A tuned record as `sond eval` and `sond export` admit it: every rule `sond validate`
/// checks ([`record_problems`]), and the samples of a sample period `ts` given on the
/// command line (horizon / ts) under the limit on steps; the error names the file, the
/// field and the rule.
pub fn admit_record(name: &str, r: &tune::TunedRecord, ts: Option<f64>) -> anyhow::Result<()> {
    let mut problems = record_problems(r).map_or_else(Vec::new, |p| p.0);
    if let Some(ts) = ts {
        let (horizon, noise) = match &r.config.objective {
            tune::spec::ObjectiveSpec::Differentiator { scenario, .. } => {
                (scenario.horizon, &scenario.noise)
            }
            tune::spec::ObjectiveSpec::Controller { scenario, .. } => {
                (scenario.horizon, &scenario.noise)
            }
        };
        if !(ts.is_finite() && ts > 0.0) {
            problems.push(Problem {
                path: "(--ts)".into(),
                message: format!("{ts}: the sample period must be a finite number > 0 s"),
            });
        } else {
            let before = problems.len();
            sim::limits::at_most(
                &mut problems,
                "(--ts)",
                &format!(
                    "samples over the scenario's horizon ({} s / {} s)",
                    sim::limits::figure(horizon),
                    sim::limits::figure(ts)
                ),
                horizon / ts,
                sim::limits::Limits::CLI.max_steps,
                "max_steps",
            );
            if problems.len() > before {
                return Err(app::config::invalid(name, &Problems(problems)));
            }
            let terms = sim::limits::noise_terms(noise);
            sim::limits::at_most(
                &mut problems,
                "(--ts)",
                &format!(
                    "noise work of the sampled input ({} noise terms × {} samples)",
                    sim::limits::figure(terms),
                    sim::limits::figure(horizon / ts)
                ),
                terms * horizon / ts,
                sim::limits::Limits::CLI.max_noise_work,
                "max_noise_work",
            );
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(app::config::invalid(name, &Problems(problems)))
    }
}

/// A tuned record's rules: its version, its config's rules, and that both parameter
/// sets are valid parameters of its method.
pub fn record_problems(r: &tune::TunedRecord) -> Option<Problems> {
    let mut out = Vec::new();
    if r.schema_version != tune::job::RECORD_VERSION {
        out.push(Problem {
            path: "schema_version".into(),
            message: format!(
                "{} is not supported: this build reads tuned records of version {}",
                r.schema_version,
                tune::job::RECORD_VERSION
            ),
        });
    }
    if let Err(Problems(list)) = r.config.validate() {
        out.extend(list.into_iter().map(|p| Problem {
            path: format!("config.{}", p.path),
            message: p.message,
        }));
    }
    for (field, a) in [("tuned", &r.tuned), ("reference", &r.reference)] {
        if let tune::spec::ObjectiveSpec::Controller { .. } = r.config.objective {
            // A controller set names its numbers by their path in the controller scenario:
            // every free one must be there, and the tuned ones inside their bounds.
            for p in &r.config.free {
                match a.parameters.get(&p.name) {
                    None => out.push(Problem {
                        path: format!("{field}.parameters"),
                        message: format!("lacks the free parameter `{}`", p.name),
                    }),
                    Some(v) if field == "tuned" && !(p.lower..=p.upper).contains(v) => {
                        out.push(Problem {
                            path: format!("{field}.parameters.{}", p.name),
                            message: format!("{v}: outside its bounds [{}, {}]", p.lower, p.upper),
                        })
                    }
                    Some(_) => {}
                }
            }
            continue;
        }
        let mut obj = serde_json::Map::new();
        obj.insert("kind".into(), r.method.clone().into());
        for (k, v) in &a.parameters {
            obj.insert(k.clone(), (*v).into());
        }
        match serde_json::from_value::<sim::spec::MethodParams>(obj.into()) {
            Err(e) => out.push(Problem {
                path: format!("{field}.parameters"),
                message: format!("not a parameter set of method `{}`: {e}", r.method),
            }),
            Ok(p) => {
                let ts = match &r.config.objective {
                    tune::spec::ObjectiveSpec::Differentiator { scenario, .. } => {
                        scenario.sample_period()
                    }
                    _ => None,
                };
                if let Err(e) = p.build_at(ts) {
                    out.push(Problem {
                        path: format!("{field}.parameters.{}", e.name),
                        message: format!("{}: {}", e.value, e.rule),
                    });
                }
            }
        }
    }
    (!out.is_empty()).then_some(Problems(out))
}

/// Run `sond validate`.
pub fn run(args: &ValidateArgs) -> Result<ExitCode> {
    let mut bad = 0;
    for file in &args.files {
        let name = file.display().to_string();
        let (kind, problems) = match app::fsutil::read_input(file) {
            Ok(text) => validate_text(
                &name,
                &text,
                &args.config.overrides,
                &app::records::base_of(file),
            ),
            Err(e) => (
                None,
                vec![Problem {
                    path: "(file)".into(),
                    message: format!("{e:#}"),
                }],
            ),
        };
        report(file, kind, &problems, &args.config.overrides);
        if !problems.is_empty() {
            bad += 1;
        }
    }
    if bad > 0 {
        eprintln!("{bad} of {} file(s) have problems", args.files.len());
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn report(file: &Path, kind: Option<&str>, problems: &[Problem], overrides: &[Override]) {
    let what = match (kind.map_or("file", describe), overrides.len()) {
        (what, 0) => what.to_string(),
        (what, n) => format!(
            "{what}, with {n} --set override{}",
            if n == 1 { "" } else { "s" }
        ),
    };
    if problems.is_empty() {
        println!("{}: ok ({what})", file.display());
        return;
    }
    println!(
        "{}: {} problem{} ({what}):",
        file.display(),
        problems.len(),
        if problems.len() == 1 { "" } else { "s" }
    );
    for p in problems {
        println!("  - {p}");
    }
}
