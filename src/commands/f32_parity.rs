//! `sond eval --f32`: a tuned set rerun as a sampled-data filter at the target sample
//! period (one step of [`sim::sampled::Law`] per sample, the input held over the
//! sample) in single and in double precision, and the drift of every index.

use std::fmt::Write;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Result};
use serde::Serialize;
use sim::metrics::{Accumulator, MetricWindow, Metrics};
use sim::sampled::{run_law, Float, Law};
use sim::Scheme;
use tune::spec::ObjectiveSpec;
use tune::TunedRecord;

use super::eval::load_record;
use super::text_table::{self, left, right};
use crate::cli::EvalArgs;
use app::config::invalid;
use export::ExportSet;

/// One index in both precisions.
#[derive(Debug, Clone, Serialize)]
pub struct Drift {
    /// Index name.
    pub index: &'static str,
    /// Its value in double precision.
    pub f64: f64,
    /// Its value in single precision.
    pub f32: f64,
    /// `|f32 − f64|`.
    pub abs: f64,
    /// `|f32 − f64| / |f64|` (absent when the f64 value is 0).
    pub rel: Option<f64>,
}

/// The parity report of one record.
#[derive(Debug, Clone, Serialize)]
pub struct Parity {
    /// The record's name.
    pub name: String,
    /// The method's kind.
    pub method: String,
    /// Sample period in s.
    pub ts: f64,
    /// `rk4`, `euler` or `discrete`.
    pub scheme: String,
    /// Samples run.
    pub samples: usize,
    /// Largest |estimate_f32 − estimate_f64| over the run.
    pub max_estimate_drift: f64,
    /// Largest |estimate_f64| over the run (the signal scale the drift compares with).
    pub estimate_scale: f64,
    /// Every index in both precisions.
    pub indices: Vec<Drift>,
    /// Why a precision could not finish (the state diverged), if one could not.
    pub failure: Option<String>,
}

fn metrics<T: Float>(est: &[T], truth: &[f64], window: MetricWindow, ts: f64) -> Metrics {
    let mut acc = Accumulator::new(window, ts);
    for (k, (e, t)) in est.iter().zip(truth).enumerate() {
        acc.push(k as f64 * ts, t - e.to_f64());
    }
    acc.finish()
}

/// The parity of one record at period `ts` (default: its scenario's step).
pub fn parity(r: &TunedRecord, name: &str, ts: Option<f64>) -> Result<Parity> {
    super::validate::admit_record(name, r, ts)?;
    let ObjectiveSpec::Differentiator { scenario, .. } = &r.config.objective else {
        bail!("{name}: --f32 checks differentiator sets; this record tunes a controller");
    };
    let set = ExportSet::from_record(r, ts, None).map_err(|e| anyhow!("{name}: {e}"))?;
    let sc = scenario.validate().map_err(|p| invalid(name, &p))?;
    let horizon = sc.step * sc.steps as f64;
    let n = (horizon / set.ts).round();
    if n < 1.0 || (n * set.ts - horizon).abs() > 1e-9 * horizon {
        bail!(
            "{name}: --ts {} s does not divide the scenario's horizon {horizon} s",
            set.ts
        );
    }
    let n = n as usize;
    let times: Vec<f64> = (0..n).map(|k| k as f64 * set.ts).collect();
    let input: Vec<f64> = times
        .iter()
        .map(|&t| sc.measurement.measure(sc.signal.value(t), t))
        .collect();
    let truth: Vec<f64> = times.iter().map(|&t| sc.signal.derivative(t)).collect();
    let law: &Law<f64> = &set.law;
    let scheme: Scheme = set.scheme;
    let a = run_law(law, scheme, set.ts, &input);
    let b = run_law(&law.cast::<f32>(), scheme, set.ts, &input);
    let mut out = Parity {
        name: r.name.clone(),
        method: set.kind.clone(),
        ts: set.ts,
        scheme: if law.is_discrete() {
            "discrete".into()
        } else {
            scheme.name().into()
        },
        samples: n,
        max_estimate_drift: f64::NAN,
        estimate_scale: f64::NAN,
        indices: Vec::new(),
        failure: None,
    };
    let (a, b) = match (a, b) {
        (Some(a), Some(b)) => (a, b),
        (a, b) => {
            out.failure = Some(format!(
                "diverged in {}",
                match (a.is_none(), b.is_none()) {
                    (true, true) => "both precisions",
                    (true, false) => "double precision",
                    _ => "single precision",
                }
            ));
            return Ok(out);
        }
    };
    out.max_estimate_drift = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y.to_f64()).abs())
        .fold(0.0, f64::max);
    out.estimate_scale = a.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let ma = metrics(&a, &truth, sc.window, set.ts);
    let mb = metrics(&b, &truth, sc.window, set.ts);
    let pairs = ma
        .indices()
        .into_iter()
        .zip(mb.indices())
        .map(|((n, x), (_, y))| (n, x, y))
        .chain(std::iter::once((
            "peak",
            ma.peak_after_settle,
            mb.peak_after_settle,
        )));
    out.indices = pairs
        .map(|(index, x, y)| Drift {
            index,
            f64: x,
            f32: y,
            abs: (y - x).abs(),
            rel: (x != 0.0).then(|| (y - x).abs() / x.abs()),
        })
        .collect();
    Ok(out)
}

fn render(p: &Parity) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} ({}): sampled at Ts = {} s ({}), {} samples, input held over each sample",
        p.name, p.method, p.ts, p.scheme, p.samples
    );
    if let Some(f) = &p.failure {
        let _ = writeln!(o, "  {f}: no indices");
        return o;
    }
    let _ = writeln!(
        o,
        "  max |estimate f32 − f64| = {:.3e} ({:.3e} of the estimate's scale {:.4})",
        p.max_estimate_drift,
        p.max_estimate_drift / p.estimate_scale,
        p.estimate_scale
    );
    let cols = [
        left(2).at_least(6),
        right(1).at_least(16),
        right(1).at_least(16),
        right(1).at_least(12),
        right(1).at_least(12),
    ];
    let mut grid = vec![["index", "f64", "f32", "|drift|", "relative"]
        .map(String::from)
        .to_vec()];
    for d in &p.indices {
        grid.push(vec![
            d.index.to_string(),
            format!("{:.9e}", d.f64),
            format!("{:.9e}", d.f32),
            format!("{:.3e}", d.abs),
            d.rel.map_or("–".into(), |r| format!("{r:.3e}")),
        ]);
    }
    o.push_str(&text_table::render(&cols, &grid));
    o
}

/// Run `sond eval --f32`.
pub fn run(args: &EvalArgs) -> Result<ExitCode> {
    let mut all = Vec::new();
    for path in &args.records {
        let r = load_record(path)?;
        all.push(parity(&r, &path.display().to_string(), args.ts)?);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&all)?);
    } else {
        for p in &all {
            print!("{}", render(p));
        }
    }
    Ok(ExitCode::SUCCESS)
}
