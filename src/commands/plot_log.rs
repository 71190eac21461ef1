//! `sond plot-log`: the convergence curve of a tuning log, and with `--parameters` the
//! best parameters' traces.

use std::io::{BufRead, Read};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use tune::LogRecord;

use crate::cli::PlotLogArgs;
use crate::plot::{self, Figure, Panel, Series};

/// The longest line of a log read (a record with its parameters is well under 1 KiB a
/// dozen parameters; 1 MiB leaves room for thousands).
const MAX_LINE_BYTES: u64 = 1 << 20;

/// The most records a log may hold: one per iteration, 10⁶ iterations.
const MAX_RECORDS: usize = 1_000_000;

pub fn run(args: &PlotLogArgs) -> Result<ExitCode> {
    let path = &args.log;
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut reader = std::io::BufReader::new(file);
    let mut records = Vec::new();
    let mut line = Vec::new();
    for i in 0u64.. {
        line.clear();
        // each line read up to its bound, so no line or count of lines can exhaust memory
        let n = (&mut reader)
            .take(MAX_LINE_BYTES + 1)
            .read_until(b'\n', &mut line)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if n == 0 {
            break;
        }
        if line.len() as u64 > MAX_LINE_BYTES {
            bail!(
                "{}: line {}: longer than {MAX_LINE_BYTES} bytes, not a log record",
                path.display(),
                i + 1
            );
        }
        let text = std::str::from_utf8(&line)
            .with_context(|| format!("{}: line {}: not UTF-8", path.display(), i + 1))?;
        if text.trim().is_empty() {
            continue;
        }
        if records.len() >= MAX_RECORDS {
            bail!(
                "{}: more than {MAX_RECORDS} log records (a log of sond tune has one per iteration)",
                path.display()
            );
        }
        let r: LogRecord = serde_json::from_str(text)
            .with_context(|| format!("{}: line {}: not a log record", path.display(), i + 1))?;
        records.push(r);
    }
    if records.is_empty() {
        bail!("{}: no log records", path.display());
    }
    let by_stage = |f: &dyn Fn(&LogRecord) -> f64| -> Vec<Series> {
        let mut stages: Vec<String> = Vec::new();
        for r in &records {
            if !stages.contains(&r.stage) {
                stages.push(r.stage.clone());
            }
        }
        stages
            .iter()
            .map(|s| {
                let pts = records
                    .iter()
                    .filter(|r| &r.stage == s)
                    .map(|r| (r.iteration as f64, f(r)))
                    .collect();
                Series::line(s.clone(), pts)
            })
            .collect()
    };
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("log")
        .trim_end_matches(".ndjson")
        .trim_end_matches(".log")
        .to_string();
    // The reference set's cost, from the tuned record beside the log, if it is there.
    let mut costs = by_stage(&|r| r.best_cost);
    let record = path.with_file_name(format!("{name}.json"));
    let reference = std::fs::read_to_string(&record)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["reference"]["cost"].as_f64());
    if let Some(c) = reference.filter(|c| c.is_finite() && *c > 0.0) {
        let first = records.first().map_or(0.0, |r| r.iteration as f64);
        let last = records.last().map_or(1.0, |r| r.iteration as f64);
        costs.push(Series::dashed(
            format!("reference {c:.3e}"),
            vec![(first, c), (last, c)],
        ));
    }
    let fig = Figure {
        title: format!("convergence: {name}"),
        columns: 1,
        panels: vec![
            Panel {
                log_y: true,
                ..Panel::new("best cost so far", "iteration", "best cost", costs)
            },
            Panel {
                log_y: true,
                ..Panel::new(
                    "swarm spread / simplex size (unit box)",
                    "iteration",
                    "spread",
                    by_stage(&|r| r.spread),
                )
            },
        ],
    };
    let dir = args
        .out
        .clone()
        .or_else(|| path.parent().map(|p| p.to_path_buf()))
        .unwrap_or_else(|| ".".into());
    for f in plot::save(&fig, &dir, &format!("{name}.convergence"))? {
        eprintln!("wrote {}", f.display());
    }
    if args.parameters {
        let names = parameter_names(&records, &record)?;
        let panels = names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let series = by_stage(&|r| r.best_parameters[k]);
                let (lo, hi) = series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|q| q.1))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(v), h.max(v))
                    });
                Panel {
                    // a parameter searched over decades reads on a log axis
                    log_y: lo > 0.0 && hi >= 10.0 * lo,
                    ..Panel::new(format!("best {n}"), "iteration", n, series)
                }
            })
            .collect();
        let fig = Figure {
            title: format!("best parameters so far: {name}"),
            columns: 2,
            panels,
        };
        for f in plot::save(&fig, &dir, &format!("{name}.parameters"))? {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The free parameters' names: the log's own (`parameter_names`), else those of the tuned
/// record beside it (`config.free`, the space's order), else p1, p2, …; every record must
/// hold as many parameters as there are names.
fn parameter_names(records: &[LogRecord], record: &std::path::Path) -> Result<Vec<String>> {
    let n = records[0].best_parameters.len();
    let from_log = records
        .iter()
        .find(|r| !r.parameter_names.is_empty())
        .map(|r| r.parameter_names.clone());
    let from_record = || {
        let text = app::fsutil::read_input(record).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        let names: Option<Vec<String>> = v["config"]["free"]
            .as_array()?
            .iter()
            .map(|f| f["name"].as_str().map(str::to_string))
            .collect();
        names.filter(|names| names.len() == n)
    };
    let names = from_log
        .or_else(from_record)
        .unwrap_or_else(|| (1..=n).map(|i| format!("p{i}")).collect());
    if let Some(r) = records
        .iter()
        .find(|r| r.best_parameters.len() != names.len())
    {
        bail!(
            "--parameters: iteration {} has {} parameters where the log names {} ({})",
            r.iteration,
            r.best_parameters.len(),
            names.len(),
            names.join(", ")
        );
    }
    if names.is_empty() {
        bail!("--parameters: the log's records hold no parameters");
    }
    Ok(names)
}
