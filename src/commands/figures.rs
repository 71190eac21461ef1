//! The figures of `sond compare --plot`: one per method in the manner of the
//! paper's Figs 2–8, and one overlay of every estimate.

use std::path::{Path, PathBuf};

use anyhow::Result;
use sim::run::Sample;
use sim::Scenario;

use crate::plot::{self, Figure, Panel, Series};

/// A method's trace at the base step, as the figures need it.
pub struct Trace<'a> {
    /// The method's label.
    pub label: &'a str,
    /// Whether the method's equations are an approximation of the original.
    pub approximation: bool,
    /// How it is stepped: the scheme's name, or `discrete`.
    pub stepping: &'static str,
    /// Every sample of the run.
    pub samples: Vec<Sample>,
}

fn series(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|s| (s.t, f(s))).collect()
}

/// Run every method of `s` at the base step, keeping the whole trace.
pub fn traces(s: &Scenario) -> Vec<Result<Trace<'_>, sim::SimError>> {
    let grid = s.grid(0);
    s.methods
        .iter()
        .map(|m| {
            let mut samples = Vec::with_capacity(grid.steps());
            m.method.run(&grid, &mut samples)?;
            Ok(Trace {
                label: &m.label,
                approximation: m.method.provenance().approximation.is_some(),
                stepping: m.method.stepping(s.scheme),
                samples,
            })
        })
        .collect()
}

/// File-name-safe form of a label.
fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect::<String>()
        .trim_end_matches('_')
        .to_string()
}

/// The time from which the settled indices count: the settle time, within the window.
fn settled_from(s: &Scenario) -> f64 {
    s.window.settle_time.max(s.window.start)
}

/// The range of the values `fs` of `runs`' samples at or after the settle time inside
/// the metric window, padded by 10 % (none if there are no such samples): a start-up
/// transient does not flatten the rest.
fn settled_range(
    s: &Scenario,
    runs: &[&[Sample]],
    fs: &[fn(&Sample) -> f64],
) -> Option<(f64, f64)> {
    let from = settled_from(s);
    let (lo, hi) = runs
        .iter()
        .flat_map(|r| r.iter())
        .filter(|q| q.t >= from && q.t < s.window.end)
        .flat_map(|q| fs.iter().map(move |f| f(q)))
        .filter(|e| e.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
            (a.min(e), b.max(e))
        });
    (lo < hi).then(|| {
        let pad = 0.1 * (hi - lo);
        (lo - pad, hi + pad)
    })
}

/// The samples of the start-up, before the settle time (none when the indices count
/// from the first sample).
fn start_up<'a>(s: &Scenario, samples: &'a [Sample]) -> &'a [Sample] {
    let from = settled_from(s);
    let n = samples.iter().take_while(|q| q.t <= from).count();
    if n < 2 || samples.first().is_some_and(|q| q.t >= from) {
        &[]
    } else {
        &samples[..n]
    }
}

fn truth(q: &Sample) -> f64 {
    q.truth
}

fn estimate(q: &Sample) -> f64 {
    q.estimate
}

/// The start-up's own panel, fitted to all of it (what the settled ranges leave out).
fn start_up_panel(s: &Scenario, lines: Vec<Series>) -> Panel {
    Panel::new(
        format!("start-up, t ≤ {} s (its whole range)", settled_from(s)),
        "t [s]",
        "dr/dt [units/s]",
        lines,
    )
}

/// Write the per-method figures and the overlay for scenario `s` into `dir`.
pub fn write(s: &Scenario, traces: &[Trace<'_>], dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let step = format!("{} h = {} s", s.scheme.name().to_uppercase(), s.step);
    for t in traces {
        let own_step = if t.stepping == "discrete" {
            format!("discrete update, h = {} s", s.step)
        } else {
            step.clone()
        };
        let mut fig = Figure {
            title: format!(
                "{}{}: {} ({})",
                t.label,
                if t.approximation {
                    " (approximation of the original)"
                } else {
                    ""
                },
                s.name,
                own_step
            ),
            columns: 1,
            panels: vec![
                Panel::new(
                    "input and tracked signal",
                    "t [s]",
                    "r [signal units]",
                    vec![
                        Series::dashed("measured r(t)", series(&t.samples, |q| q.measured)),
                        Series::line("tracked", series(&t.samples, |q| q.tracked)),
                    ],
                ),
                Panel {
                    y_range: settled_range(s, &[&t.samples], &[truth, estimate]),
                    ..Panel::new(
                        format!(
                            "derivative (range from t ≥ {} s)",
                            settled_from(s)
                        ),
                        "t [s]",
                        "dr/dt [units/s]",
                        vec![
                            Series::dashed("true derivative", series(&t.samples, truth)),
                            Series::line("estimate", series(&t.samples, estimate)),
                        ],
                    )
                },
                Panel {
                    // the range of the samples the settled indices cover
                    y_range: settled_range(s, &[&t.samples], &[Sample::error]),
                    shade: Some((
                        s.window.start,
                        s.window.end,
                        "metrics window".to_string(),
                    )),
                    ..Panel::new(
                        format!(
                            "error e = true − estimate (range from t ≥ {} s; indices on [{}, {}) s)",
                            settled_from(s),
                            s.window.start,
                            s.window.end
                        ),
                        "t [s]",
                        "e [units/s]",
                        vec![Series::line("e", series(&t.samples, Sample::error))],
                    )
                },
            ],
        };
        let early = start_up(s, &t.samples);
        if !early.is_empty() {
            fig.panels.push(start_up_panel(
                s,
                vec![
                    Series::dashed("true derivative", series(early, truth)),
                    Series::line("estimate", series(early, estimate)),
                ],
            ));
        }
        written.extend(plot::save(
            &fig,
            dir,
            &format!("{}_{}", slug(&s.name), slug(t.label)),
        )?);
    }
    if let Some(first) = traces.first() {
        let mut lines = vec![Series::dashed(
            "true derivative",
            series(&first.samples, truth),
        )];
        lines.extend(
            traces
                .iter()
                .map(|t| Series::line(t.label, series(&t.samples, estimate))),
        );
        let runs: Vec<&[Sample]> = traces.iter().map(|t| t.samples.as_slice()).collect();
        let mut early = vec![Series::dashed(
            "true derivative",
            series(start_up(s, &first.samples), truth),
        )];
        early.extend(
            traces
                .iter()
                .map(|t| Series::line(t.label, series(start_up(s, &t.samples), estimate))),
        );
        let mut fig = Figure {
            title: format!(
                "all estimates: {} ({}){}",
                s.name,
                step,
                if traces.iter().any(|t| t.approximation) {
                    "; * approximation"
                } else {
                    ""
                }
            ),
            columns: 1,
            panels: vec![Panel {
                y_range: settled_range(s, &runs, &[truth, estimate]),
                ..Panel::new(
                    format!(
                        "derivative estimates (range from t ≥ {} s)",
                        settled_from(s)
                    ),
                    "t [s]",
                    "dr/dt [units/s]",
                    lines,
                )
            }],
        };
        if !start_up(s, &first.samples).is_empty() {
            fig.panels.push(start_up_panel(s, early));
        }
        written.extend(plot::save(
            &fig,
            dir,
            &format!("{}_overlay", slug(&s.name)),
        )?);
    }
    Ok(written)
}
