//! `sond plot-log`: the convergence curve of a tuning log.

use std::io::BufRead;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use tune::LogRecord;

use crate::cli::PlotLogArgs;
use crate::plot::{self, Figure, Panel, Series};

pub fn run(args: &PlotLogArgs) -> Result<ExitCode> {
    let path = &args.log;
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut records = Vec::new();
    for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.with_context(|| format!("cannot read {}", path.display()))?;
        if line.trim().is_empty() {
            continue;
        }
        let r: LogRecord = serde_json::from_str(&line)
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
    let fig = Figure {
        title: format!("convergence: {name}"),
        columns: 1,
        panels: vec![
            Panel::new(
                "best cost so far",
                "iteration",
                "log10(best cost)",
                by_stage(&|r| r.best_cost.max(1e-300).log10()),
            ),
            Panel::new(
                "swarm spread / simplex size (unit box)",
                "iteration",
                "log10(spread)",
                by_stage(&|r| r.spread.max(1e-300).log10()),
            ),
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
    Ok(ExitCode::SUCCESS)
}
