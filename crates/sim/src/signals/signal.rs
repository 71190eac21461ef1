//! Clean test signals and their exact derivatives.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::checker::Checker;

/// Most coefficients of a polynomial (degree 10).
pub const MAX_COEFFICIENTS: usize = 11;

/// Most points of a piecewise-linear profile.
pub const MAX_POINTS: usize = 10_000;

/// Most terms of a sum.
pub const MAX_TERMS: usize = 64;

/// One sinusoid `A·sin(2π·f·t + φ)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Tone {
    /// Amplitude A (signal units).
    pub amplitude: f64,
    /// Frequency f in Hz.
    pub frequency: f64,
    /// Phase φ in radians (default 0).
    #[serde(default)]
    pub phase: f64,
}

impl Tone {
    /// Value at time `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.amplitude * (TAU * self.frequency * t + self.phase).sin()
    }

    /// Exact time derivative at `t`.
    #[inline]
    pub fn derivative(&self, t: f64) -> f64 {
        let w = TAU * self.frequency;
        self.amplitude * w * (w * t + self.phase).cos()
    }
}

/// A clean (noise-free) input signal with a known exact derivative.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// `A·sin(2π·f·t + φ)`.
    Sine {
        /// Amplitude A.
        amplitude: f64,
        /// Frequency f in Hz.
        frequency: f64,
        /// Phase φ in radians (default 0).
        #[serde(default)]
        phase: f64,
    },
    /// A sum of tones `Σ Aᵢ·sin(2π·fᵢ·t + φᵢ)`.
    Tones {
        /// The components.
        tones: Vec<Tone>,
    },
    /// `A` for `t ≥ t0`, 0 before. Its derivative is taken as 0 everywhere: the
    /// Dirac impulse at `t0` cannot be sampled and is left out of the error.
    Step {
        /// Height A.
        amplitude: f64,
        /// Switching time t0 in s (default 0).
        #[serde(default)]
        time: f64,
    },
    /// A constant `value` (an offset, e.g. a sensor's bias); its derivative is 0.
    Offset {
        /// The constant (signal units).
        value: f64,
    },
    /// `Σ cᵢ·(t − t0)ⁱ`, c₀ first (a ramp is `[c0, slope]`); derivative `Σ i·cᵢ·(t − t0)ⁱ⁻¹`.
    Polynomial {
        /// Coefficients c₀ … cₙ, n ≤ 10 (units/sⁱ).
        coefficients: Vec<f64>,
        /// Origin t0 in s (default 0).
        #[serde(default)]
        time: f64,
    },
    /// A linear chirp `A·sin(φ(t) + φ0)` whose frequency rises (or falls) linearly from
    /// `f_start` at t = 0 to `f_end` at t = `duration` and stays at `f_end` after it.
    Chirp {
        /// Amplitude A.
        amplitude: f64,
        /// Frequency at t = 0 in Hz.
        f_start: f64,
        /// Frequency from t = `duration` on, in Hz.
        f_end: f64,
        /// Sweep time in s.
        duration: f64,
        /// Phase φ0 in radians (default 0).
        #[serde(default)]
        phase: f64,
    },
    /// A piecewise-linear profile through `[t, value]` points (e.g. a speed profile), held at
    /// its first value before the first point and at its last after the last. Its derivative
    /// is each segment's slope (at a breakpoint, the slope of the segment that starts there).
    PiecewiseLinear {
        /// `[t in s, value]` points, t strictly ascending, 2 … 10 000 of them.
        points: Vec<[f64; 2]>,
    },
    /// The sum of other signals (not sums themselves), e.g. an offset plus a sine.
    Sum {
        /// The terms, 1 … 64.
        signals: Vec<Signal>,
    },
    /// A measured signal (a CSV record, docs/configs.md "Records"), held between its
    /// samples from t = 0; sampled-data mode only, at a whole multiple of its period. With
    /// `derivative_column` (a better sensor, a simulation) that column is the true
    /// derivative; without it there is none, and only the ground-truth-free indices
    /// (fidelity, tv) mean anything.
    Recorded {
        /// The record's path; a relative path is relative to the directory of the JSON
        /// file that names it.
        file: String,
        /// The signal's column (default: the record's one data column).
        #[serde(default)]
        column: Option<String>,
        /// The column of its reference derivative, if there is one.
        #[serde(default)]
        derivative_column: Option<String>,
        /// SHA-256 of the file's bytes: checked when given, written into tuned records.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sha256: Option<String>,
        /// The samples, attached by the command that read the file.
        #[serde(skip)]
        #[schemars(skip)]
        data: Option<RecordedSignal>,
    },
}

/// A measured signal's samples, as the command that read its record attached them.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedSignal {
    /// Sample rate in Hz.
    pub rate: f64,
    /// The signal.
    pub values: std::sync::Arc<[f64]>,
    /// Its reference derivative, if the record has one.
    pub derivative: Option<std::sync::Arc<[f64]>>,
}

impl RecordedSignal {
    /// The sample of `v` held at `t` (NaN outside the record).
    #[inline]
    fn at(&self, v: &[f64], t: f64) -> f64 {
        let j = crate::noise::sample_index(t, self.rate);
        if j.is_nan() || j < 0.0 {
            return f64::NAN;
        }
        v.get(j as usize).copied().unwrap_or(f64::NAN)
    }
}

/// The chirp's frequency (Hz) and phase (rad, without φ0) at t ≥ 0.
fn chirp_at(f0: f64, f1: f64, duration: f64, t: f64) -> (f64, f64) {
    let rate = (f1 - f0) / duration;
    if t <= duration {
        (f0 + rate * t, TAU * (f0 * t + 0.5 * rate * t * t))
    } else {
        let at_end = TAU * (f0 * duration + 0.5 * rate * duration * duration);
        (f1, at_end + TAU * f1 * (t - duration))
    }
}

/// The segment of a piecewise-linear profile that holds `t`: `None` outside the points.
fn segment(points: &[[f64; 2]], t: f64) -> Option<(usize, f64)> {
    let first = points.first()?[0];
    let last = points.last()?[0];
    if t < first || t >= last {
        return None;
    }
    // the last point at or before t
    let i = points.partition_point(|p| p[0] <= t) - 1;
    let [t0, v0] = points[i];
    let [t1, v1] = points[i + 1];
    Some((i, (v1 - v0) / (t1 - t0)))
}

impl Signal {
    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Sine {
                amplitude,
                frequency,
                phase,
            } => Tone {
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
            .value(t),
            Signal::Tones { tones } => tones.iter().map(|c| c.value(t)).sum(),
            Signal::Step { amplitude, time } => {
                if t >= *time {
                    *amplitude
                } else {
                    0.0
                }
            }
            Signal::Offset { value } => *value,
            Signal::Polynomial { coefficients, time } => {
                let x = t - time;
                coefficients.iter().rev().fold(0.0, |acc, c| acc * x + c)
            }
            Signal::Chirp {
                amplitude,
                f_start,
                f_end,
                duration,
                phase,
            } => amplitude * (chirp_at(*f_start, *f_end, *duration, t.max(0.0)).1 + phase).sin(),
            Signal::PiecewiseLinear { points } => match segment(points, t) {
                Some((i, slope)) => points[i][1] + slope * (t - points[i][0]),
                None if t < points[0][0] => points[0][1],
                None => points[points.len() - 1][1],
            },
            Signal::Sum { signals } => signals.iter().map(|s| s.value(t)).sum(),
            Signal::Recorded { data, .. } => data.as_ref().map_or(f64::NAN, |d| d.at(&d.values, t)),
        }
    }

    /// The measured signals inside it (itself, or a sum's terms), with their paths.
    pub fn recorded(&self) -> Vec<(String, &Signal)> {
        match self {
            Signal::Recorded { .. } => vec![(String::new(), self)],
            Signal::Sum { signals } => signals
                .iter()
                .enumerate()
                .filter(|(_, s)| matches!(s, Signal::Recorded { .. }))
                .map(|(i, s)| (format!(".signals[{i}]"), s))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// Whether its exact derivative is known (false for a measured signal without a
    /// reference derivative).
    pub fn has_derivative(&self) -> bool {
        match self {
            Signal::Recorded {
                derivative_column, ..
            } => derivative_column.is_some(),
            Signal::Sum { signals } => signals.iter().all(Signal::has_derivative),
            _ => true,
        }
    }

    /// Exact derivative at time `t` (0 for a step, see [`Signal::Step`]).
    pub fn derivative(&self, t: f64) -> f64 {
        match self {
            Signal::Sine {
                amplitude,
                frequency,
                phase,
            } => Tone {
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
            .derivative(t),
            Signal::Tones { tones } => tones.iter().map(|c| c.derivative(t)).sum(),
            Signal::Step { .. } | Signal::Offset { .. } => 0.0,
            Signal::Polynomial { coefficients, time } => {
                let x = t - time;
                coefficients
                    .iter()
                    .enumerate()
                    .skip(1)
                    .rev()
                    .fold(0.0, |acc, (i, c)| acc * x + i as f64 * c)
            }
            Signal::Chirp {
                amplitude,
                f_start,
                f_end,
                duration,
                phase,
            } => {
                let (f, p) = chirp_at(*f_start, *f_end, *duration, t.max(0.0));
                amplitude * TAU * f * (p + phase).cos()
            }
            Signal::PiecewiseLinear { points } => segment(points, t).map_or(0.0, |(_, s)| s),
            Signal::Sum { signals } => signals.iter().map(|s| s.derivative(t)).sum(),
            Signal::Recorded { data, .. } => data
                .as_ref()
                .and_then(|d| d.derivative.as_ref().map(|v| d.at(v, t)))
                .unwrap_or(f64::NAN),
        }
    }

    /// The frequencies it contains in Hz, for the step rule: a sine's and each tone's, a
    /// chirp's two ends (its highest is the larger); none for the others.
    pub fn frequencies(&self) -> Vec<f64> {
        match self {
            Signal::Sine { frequency, .. } => vec![*frequency],
            Signal::Tones { tones } => tones.iter().map(|c| c.frequency).collect(),
            Signal::Chirp { f_start, f_end, .. } => vec![*f_start, *f_end],
            Signal::Sum { signals } => signals.iter().flat_map(Signal::frequencies).collect(),
            Signal::Step { .. }
            | Signal::Offset { .. }
            | Signal::Polynomial { .. }
            | Signal::PiecewiseLinear { .. }
            | Signal::Recorded { .. } => Vec::new(),
        }
    }

    /// Check every rule of the signal at `path` (e.g. `signal`).
    pub fn check(&self, c: &mut Checker, path: &str) {
        match self {
            Signal::Sine {
                amplitude,
                frequency,
                phase,
            } => c.tone(path, *amplitude, *frequency, *phase),
            Signal::Tones { tones } => {
                if tones.is_empty() {
                    c.fail(format!("{path}.tones"), "must list at least one tone");
                }
                for (i, tone) in tones.iter().enumerate() {
                    c.tone(
                        &format!("{path}.tones[{i}]"),
                        tone.amplitude,
                        tone.frequency,
                        tone.phase,
                    );
                }
            }
            Signal::Step { amplitude, time } => {
                c.number(format!("{path}.amplitude"), *amplitude, true, "");
                c.number(format!("{path}.time"), *time, *time >= 0.0, "must be ≥ 0 s");
            }
            Signal::Offset { value } => c.number(format!("{path}.value"), *value, true, ""),
            Signal::Polynomial { coefficients, time } => {
                let at = format!("{path}.coefficients");
                if c.count(at, coefficients.len(), 1..=MAX_COEFFICIENTS, "coefficients") {
                    for (i, v) in coefficients.iter().enumerate() {
                        c.number(format!("{path}.coefficients[{i}]"), *v, true, "");
                    }
                }
                c.number(format!("{path}.time"), *time, true, "");
            }
            Signal::Chirp {
                amplitude,
                f_start,
                f_end,
                duration,
                phase,
            } => {
                c.number(format!("{path}.amplitude"), *amplitude, true, "");
                for (name, f) in [("f_start", f_start), ("f_end", f_end)] {
                    c.number(format!("{path}.{name}"), *f, *f > 0.0, "must be > 0 Hz");
                }
                c.number(
                    format!("{path}.duration"),
                    *duration,
                    *duration > 0.0,
                    "must be > 0 s",
                );
                c.number(format!("{path}.phase"), *phase, true, "");
            }
            Signal::PiecewiseLinear { points } => {
                if !c.count(
                    format!("{path}.points"),
                    points.len(),
                    2..=MAX_POINTS,
                    "points",
                ) {
                    return;
                }
                for (i, [time, value]) in points.iter().enumerate() {
                    let after = i.checked_sub(1).map(|j| points[j][0]);
                    c.number(
                        format!("{path}.points[{i}][0]"),
                        *time,
                        after.is_none_or(|a| *time > a),
                        "must be > the previous point's time (strictly ascending)",
                    );
                    c.number(format!("{path}.points[{i}][1]"), *value, true, "");
                }
            }
            Signal::Sum { signals } => {
                if !c.count(
                    format!("{path}.signals"),
                    signals.len(),
                    1..=MAX_TERMS,
                    "terms",
                ) {
                    return;
                }
                for (i, s) in signals.iter().enumerate() {
                    let at = format!("{path}.signals[{i}]");
                    if matches!(s, Signal::Sum { .. }) {
                        c.fail(
                            at,
                            "a sum's terms may not be sums: list their terms instead",
                        );
                    } else {
                        s.check(c, &at);
                    }
                }
            }
            Signal::Recorded { file, data, .. } => {
                if file.trim().is_empty() {
                    c.fail(format!("{path}.file"), "must name a record file");
                } else if data.is_none() {
                    c.fail(
                        format!("{path}.file"),
                        "the record was not read: only a command that reads files attaches it \
                         (`sond compare`, `tune`, `validate`, …); the service reads no files",
                    );
                }
            }
        }
    }

    /// A one-line description, e.g. `1·sin(2π·1·t)`.
    pub fn describe(&self) -> String {
        match self {
            Signal::Sine {
                amplitude,
                frequency,
                phase,
            } => describe_tone(*amplitude, *frequency, *phase),
            Signal::Tones { tones } => tones
                .iter()
                .map(|c| describe_tone(c.amplitude, c.frequency, c.phase))
                .collect::<Vec<_>>()
                .join(" + "),
            Signal::Step { amplitude, time } => format!("{amplitude}·step(t − {time})"),
            Signal::Offset { value } => format!("{value}"),
            Signal::Polynomial { coefficients, time } => {
                let x = if *time == 0.0 {
                    "t".to_string()
                } else {
                    format!("(t − {time})")
                };
                coefficients
                    .iter()
                    .enumerate()
                    .map(|(i, c)| match i {
                        0 => format!("{c}"),
                        1 => format!("{c}·{x}"),
                        _ => format!("{c}·{x}^{i}"),
                    })
                    .collect::<Vec<_>>()
                    .join(" + ")
            }
            Signal::Chirp {
                amplitude,
                f_start,
                f_end,
                duration,
                ..
            } => format!("{amplitude}·chirp({f_start} → {f_end} Hz over {duration} s)"),
            Signal::PiecewiseLinear { points } => format!(
                "piecewise linear through {} points on {}–{} s",
                points.len(),
                points.first().map_or(0.0, |p| p[0]),
                points.last().map_or(0.0, |p| p[0])
            ),
            Signal::Sum { signals } => signals
                .iter()
                .map(Signal::describe)
                .collect::<Vec<_>>()
                .join(" + "),
            Signal::Recorded {
                file,
                column,
                derivative_column,
                ..
            } => format!(
                "the measured signal {file}{}{}",
                column
                    .as_deref()
                    .map_or(String::new(), |c| format!(", column `{c}`")),
                derivative_column
                    .as_deref()
                    .map_or(" (no reference derivative)".to_string(), |c| format!(
                        ", derivative `{c}`"
                    ))
            ),
        }
    }
}

/// `A·sin(2π·f·t + φ)` as text.
pub fn describe_tone(amplitude: f64, frequency: f64, phase: f64) -> String {
    if phase == 0.0 {
        format!("{amplitude}·sin(2π·{frequency}·t)")
    } else {
        format!("{amplitude}·sin(2π·{frequency}·t + {phase})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central difference with a small step, against the exact derivative.
    fn check_derivative(s: &Signal) {
        let d = 1e-6;
        for i in 0..50 {
            let t = 0.013 + 0.037 * i as f64;
            let fd = (s.value(t + d) - s.value(t - d)) / (2.0 * d);
            let exact = s.derivative(t);
            assert!(
                (fd - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                "t={t}: {fd} vs {exact}"
            );
        }
    }

    #[test]
    fn sine_and_tones_derivatives_are_exact() {
        check_derivative(&Signal::Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.3,
        });
        check_derivative(&Signal::Tones {
            tones: vec![
                Tone {
                    amplitude: 1.0,
                    frequency: 1.0,
                    phase: 0.0,
                },
                Tone {
                    amplitude: 0.2,
                    frequency: 7.0,
                    phase: -1.0,
                },
            ],
        });
    }

    #[test]
    fn the_new_kinds_have_exact_derivatives() {
        check_derivative(&Signal::Polynomial {
            coefficients: vec![0.5, -2.0, 0.3, 0.04],
            time: 0.2,
        });
        // a chirp through its sweep and past its end (t up to 1.83 s, duration 1 s)
        check_derivative(&Signal::Chirp {
            amplitude: 0.7,
            f_start: 1.0,
            f_end: 5.0,
            duration: 1.0,
            phase: 0.4,
        });
        // kinks at 0.1, 0.6 and 1.2 s; the sample times of check_derivative avoid them by
        // more than the difference step
        let profile = Signal::PiecewiseLinear {
            points: vec![[0.1, 0.0], [0.6, 2.0], [1.2, 2.0], [1.9, -1.0]],
        };
        check_derivative(&profile);
        check_derivative(&Signal::Sum {
            signals: vec![
                Signal::Offset { value: 0.3 },
                profile.clone(),
                Signal::Sine {
                    amplitude: 0.1,
                    frequency: 3.0,
                    phase: 0.0,
                },
            ],
        });
    }

    #[test]
    fn the_new_kinds_take_their_values_where_they_are_defined() {
        let p = Signal::PiecewiseLinear {
            points: vec![[0.0, 1.0], [1.0, 3.0], [2.0, 3.0]],
        };
        assert_eq!(p.value(-1.0), 1.0);
        assert_eq!(p.value(0.5), 2.0);
        assert_eq!(p.value(1.0), 3.0);
        assert_eq!(p.value(5.0), 3.0);
        assert_eq!(p.derivative(0.5), 2.0);
        assert_eq!(p.derivative(1.0), 0.0); // the segment that starts there
        assert_eq!(p.derivative(2.5), 0.0);
        let ramp = Signal::Polynomial {
            coefficients: vec![1.0, 2.0],
            time: 1.0,
        };
        assert_eq!(ramp.value(3.0), 5.0);
        assert_eq!(ramp.derivative(3.0), 2.0);
        // the chirp's frequency at its ends: 2π·f·A·cos at the phase's zero crossings
        let c = Signal::Chirp {
            amplitude: 1.0,
            f_start: 2.0,
            f_end: 6.0,
            duration: 2.0,
            phase: 0.0,
        };
        assert!((c.derivative(0.0) - TAU * 2.0).abs() < 1e-12);
        assert_eq!(c.frequencies(), vec![2.0, 6.0]);
        // phase continuous across the end of the sweep
        let d = 1e-9;
        assert!((c.value(2.0 + d) - c.value(2.0 - d)).abs() < 1e-7);
    }

    #[test]
    fn every_rule_of_the_new_kinds_names_its_field() {
        let problems = |s: &Signal| {
            let mut c = Checker::default();
            s.check(&mut c, "signal");
            c.0.into_iter().map(|p| p.path).collect::<Vec<_>>()
        };
        assert_eq!(
            problems(&Signal::Polynomial {
                coefficients: vec![0.0; 12],
                time: 0.0
            }),
            ["signal.coefficients"]
        );
        assert_eq!(
            problems(&Signal::Chirp {
                amplitude: 1.0,
                f_start: 0.0,
                f_end: f64::NAN,
                duration: -1.0,
                phase: 0.0
            }),
            ["signal.f_start", "signal.f_end", "signal.duration"]
        );
        assert_eq!(
            problems(&Signal::PiecewiseLinear {
                points: vec![[0.0, 1.0], [0.0, 2.0], [1.0, f64::INFINITY]]
            }),
            ["signal.points[1][0]", "signal.points[2][1]"]
        );
        assert_eq!(
            problems(&Signal::PiecewiseLinear {
                points: vec![[0.0, 1.0]; MAX_POINTS + 1]
            }),
            ["signal.points"]
        );
        assert_eq!(
            problems(&Signal::Sum {
                signals: vec![
                    Signal::Sum { signals: vec![] },
                    Signal::Offset { value: f64::NAN }
                ]
            }),
            ["signal.signals[0]", "signal.signals[1].value"]
        );
        assert_eq!(
            problems(&Signal::Sum { signals: vec![] }),
            ["signal.signals"]
        );
    }

    #[test]
    fn step_switches_at_its_time() {
        let s = Signal::Step {
            amplitude: 2.0,
            time: 0.5,
        };
        assert_eq!(s.value(0.49), 0.0);
        assert_eq!(s.value(0.5), 2.0);
        assert_eq!(s.derivative(0.7), 0.0);
    }
}
