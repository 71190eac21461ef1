//! The figures of `sond simulate --plot`: the panels of the paper's Fig. 9 for one
//! controller, and an overlay of the outputs of several; every axis is labelled with the
//! plant's signals and units (`sim::plant::Signals`).

use std::path::{Path, PathBuf};

use anyhow::Result;
use sim::closed_loop::ControlSample;
use sim::control_scenario::ControlScenario;
use sim::plant::Signals;

use crate::plot::{self, Figure, Panel, Series};

fn series(samples: &[ControlSample], f: impl Fn(&ControlSample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|s| (s.t, f(s))).collect()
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

/// The six panels of Fig. 9 for scenario `s`.
pub fn write_one(s: &ControlScenario, q: &[ControlSample], dir: &Path) -> Result<[PathBuf; 2]> {
    let td = s.closed_loop.controller.tracking.name();
    let sig = s.closed_loop.plant.signals();
    let (y_axis, ydot_axis) = (
        output_axis(&sig),
        format!("{} [{}]", sig.rate, sig.rate_unit),
    );
    let fig = Figure {
        title: format!("{}: {} (h = {} s)", s.label, s.name, s.step),
        columns: 2,
        panels: vec![
            Panel::new(
                format!("{td} output v1 against the set-point and y"),
                "t [s]",
                &y_axis,
                vec![
                    Series::dashed("set-point r", series(q, |p| p.r)),
                    Series::line("v1", series(q, |p| p.v1)),
                    Series::line("y", series(q, |p| p.y)),
                ],
            ),
            Panel::new(
                "z1 against y",
                "t [s]",
                &y_axis,
                vec![
                    Series::dashed("y", series(q, |p| p.y)),
                    Series::line("z1", series(q, |p| p.z1)),
                ],
            ),
            Panel::new(
                "z2 against dy/dt",
                "t [s]",
                &ydot_axis,
                vec![
                    Series::dashed("dy/dt", series(q, |p| p.ydot)),
                    Series::line("z2", series(q, |p| p.z2)),
                ],
            ),
            Panel::new(
                "z3 against the actual total disturbance f = ÿ − b0·u",
                "t [s]",
                &format!("total disturbance f, z3 [{}]", sig.accel_unit),
                vec![
                    Series::dashed("f (plant model)", series(q, |p| p.total_disturbance)),
                    Series::line("z3", series(q, |p| p.z3)),
                ],
            ),
            Panel::new(
                "tracking errors",
                "t [s]",
                // e1 is a rate's error: its unit is named apart
                &format!(
                    "errors r − y, e0 [{}]; e1 [{}]",
                    sig.output_unit, sig.rate_unit
                ),
                vec![
                    Series::line(
                        format!("r − y [{}]", sig.output_unit),
                        series(q, ControlSample::error),
                    ),
                    Series::line(
                        format!("e0 = v1 − z1 [{}]", sig.output_unit),
                        series(q, ControlSample::e0),
                    ),
                    Series::line(
                        format!("e1 = v2 − z2 [{}]", sig.rate_unit),
                        series(q, ControlSample::e1),
                    ),
                ],
            ),
            Panel::new(
                format!("control signal ({})", sig.control),
                "t [s]",
                &control_axis(&sig),
                vec![Series::line("u", series(q, |p| p.u))],
            ),
        ],
    };
    plot::save(&fig, dir, &format!("{}_fig9", slug(&s.name)))
}

/// `speed [rad/s]`: y's axis.
fn output_axis(sig: &Signals) -> String {
    format!("{} [{}]", sig.output, sig.output_unit)
}

/// `u [V]`: u's axis.
fn control_axis(sig: &Signals) -> String {
    format!("u [{}]", sig.control_unit)
}

/// y of several controllers on one set of axes (on plants with the same signals `sig`).
pub fn write_overlay(
    runs: &[(&str, &[ControlSample])],
    sig: &Signals,
    dir: &Path,
) -> Result<[PathBuf; 2]> {
    // The set-point last, so that each controller has the same colour in both panels.
    let mut lines: Vec<Series> = runs
        .iter()
        .map(|(label, q)| Series::line(*label, series(q, |p| p.y)))
        .collect();
    lines.push(Series::dashed("set-point r", series(runs[0].1, |p| p.r)));
    let mut u = Vec::new();
    u.extend(
        runs.iter()
            .map(|(label, q)| Series::line(*label, series(q, |p| p.u))),
    );
    let fig = Figure {
        title: "controllers compared".into(),
        columns: 1,
        panels: vec![
            Panel::new("output y", "t [s]", &output_axis(sig), lines),
            Panel::new("control u", "t [s]", &control_axis(sig), u),
        ],
    };
    plot::save(&fig, dir, "controllers_overlay")
}
