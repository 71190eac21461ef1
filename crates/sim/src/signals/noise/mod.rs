//! Measurement noise added to the clean signal: the config's components, their seeded
//! realisations (exact at any time t, so that every integrator stage sees one and the
//! same continuous signal), and what a sample grid can resolve of them.

mod aliasing;
mod multisine;
mod pulses;
mod trace;

pub use aliasing::{fold, AliasReport, SampleGrid};
pub use multisine::{linear_edges, log_edges, loglog_interpolate, Line, Multisine};
pub use pulses::Pulses;
pub use trace::{
    default_hop, plan, sample_index, PlanError, Trace, TraceData, WindowPlan, MAX_TRACE_SAMPLES,
};

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::rng::SplitMix64;
use crate::signal::describe_tone;

/// Default number of lines of a multisine.
pub const DEFAULT_LINES: usize = 1000;

/// Most lines a multisine may have.
pub const MAX_LINES: usize = 100_000;

fn default_lines() -> usize {
    DEFAULT_LINES
}

/// One noise component of the measured input, as a config writes it.
///
/// The random components draw every number from the scenario's `noise_seed` (one
/// independent stream per component index, see [`crate::rng`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Noise {
    /// A tone `A·sin(2π·f·t + φ)`.
    Tone {
        /// Amplitude A (signal units).
        amplitude: f64,
        /// Frequency f in Hz.
        frequency: f64,
        /// Phase φ in radians (default 0).
        #[serde(default)]
        phase: f64,
    },
    /// Band-limited noise with a flat one-sided PSD on `[f_low, f_high]`, given by its
    /// RMS or its PSD level: a random-phase multisine of `lines` equal lines at the
    /// centres of equal sub-bands.
    BandLimited {
        /// RMS value (signal units); exactly one of `rms` and `psd`.
        #[serde(default)]
        rms: Option<f64>,
        /// One-sided PSD level in units²/Hz; exactly one of `rms` and `psd`.
        #[serde(default)]
        psd: Option<f64>,
        /// Lower band edge in Hz (default 0).
        #[serde(default)]
        f_low: f64,
        /// Upper band edge in Hz.
        f_high: f64,
        /// Number of lines (default 1000).
        #[serde(default = "default_lines")]
        lines: usize,
    },
    /// Coloured noise with the one-sided PSD of a table, piecewise linear in log-log
    /// between its points, on `[f_first, f_last]`: a random-phase multisine of `lines`
    /// lines at the geometric centres of sub-bands of equal frequency ratio.
    Coloured {
        /// `[f in Hz, S in units²/Hz]` points, f strictly ascending, f > 0, S > 0.
        psd: Vec<[f64; 2]>,
        /// Number of lines (default 1000).
        #[serde(default = "default_lines")]
        lines: usize,
    },
    /// Outliers: rectangular pulses of height ±A and width w at the times of a Poisson
    /// process of rate λ (see [`Pulses`]).
    Outliers {
        /// Mean number of pulses per second λ (1/s).
        rate: f64,
        /// Pulse height A (signal units); the sign of each pulse is random.
        amplitude: f64,
        /// Pulse width w in s.
        width: f64,
    },
    /// A noise trace given inline: samples at `rate`, held between samples, cut into
    /// windows that serve as the noise seeds (seed k = window k, from 1). Sampled-data
    /// mode only, at `mode.ts` = a whole multiple of 1/rate.
    Trace {
        /// Sample rate of the trace in Hz.
        rate: f64,
        /// The samples (signal units).
        samples: Vec<f64>,
        /// First sample of window 1 (default 0).
        #[serde(default)]
        offset: u64,
        /// Samples from one window's start to the next (default: (horizon + ts)·rate,
        /// windows that do not overlap).
        #[serde(default)]
        hop: Option<u64>,
    },
    /// A measured noise record (a CSV file, docs/configs.md "Records"): the command reads
    /// it, and it runs as a `trace` of the named column at the record's rate.
    Recorded {
        /// The record's path; a relative path is relative to the directory of the JSON
        /// file that names it.
        file: String,
        /// The column (default: the record's one data column).
        #[serde(default)]
        column: Option<String>,
        /// First sample of window 1 (default 0).
        #[serde(default)]
        offset: u64,
        /// Samples from one window's start to the next (default: (horizon + ts)·rate).
        #[serde(default)]
        hop: Option<u64>,
        /// SHA-256 of the file's bytes: checked when given, written into tuned records.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sha256: Option<String>,
        /// The samples, attached by the command that read the file.
        #[serde(skip)]
        #[schemars(skip)]
        data: Option<TraceData>,
    },
}

/// A trace-like component's samples and windows, borrowed.
pub struct TraceView<'a> {
    /// Sample rate in Hz.
    pub rate: f64,
    /// Number of samples.
    pub len: usize,
    /// First sample of window 1.
    pub offset: u64,
    /// The configured hop, if any.
    pub hop: Option<u64>,
    /// The samples, if they are there (a `recorded` component not yet read has none).
    pub samples: Option<&'a [f64]>,
}

/// A noise component realised from its config and seed: a function of t.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A tone.
    Tone {
        /// Amplitude.
        amplitude: f64,
        /// Frequency in Hz.
        frequency: f64,
        /// Phase in rad.
        phase: f64,
    },
    /// A multisine.
    Multisine(Multisine),
    /// Pulses.
    Pulses(Pulses),
    /// A window of a noise trace.
    Trace(Trace),
}

impl Source {
    /// Value at time `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Source::Tone {
                amplitude,
                frequency,
                phase,
            } => amplitude * (TAU * frequency * t + phase).sin(),
            Source::Multisine(m) => m.value(t),
            Source::Pulses(p) => p.value(t),
            Source::Trace(tr) => tr.value(t),
        }
    }
}

impl Noise {
    /// The component drawn from stream `index` of `seed`, over `[0, horizon)` (the
    /// horizon bounds the outliers' times only).
    pub fn realise(&self, seed: u64, index: usize, horizon: f64) -> Source {
        let mut rng = SplitMix64::for_component(seed, index);
        match self {
            Noise::Tone {
                amplitude,
                frequency,
                phase,
            } => Source::Tone {
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            },
            Noise::BandLimited {
                rms,
                psd,
                f_low,
                f_high,
                lines,
            } => {
                let width = f_high - f_low;
                let level = psd.unwrap_or_else(|| rms.unwrap_or(0.0).powi(2) / width);
                Source::Multisine(Multisine::from_bands(
                    &linear_edges(*f_low, *f_high, *lines),
                    false,
                    |_| level,
                    &mut rng,
                ))
            }
            Noise::Coloured { psd, lines } => Source::Multisine(Multisine::from_bands(
                &log_edges(psd[0][0], psd[psd.len() - 1][0], *lines),
                true,
                |f| loglog_interpolate(psd, f),
                &mut rng,
            )),
            Noise::Outliers {
                rate,
                amplitude,
                width,
            } => Source::Pulses(Pulses::draw(*rate, *amplitude, *width, horizon, &mut rng)),
            Noise::Trace {
                rate,
                samples,
                offset,
                hop,
            } => {
                let data = TraceData {
                    rate: *rate,
                    samples: samples.as_slice().into(),
                };
                let hop = hop.unwrap_or_else(|| default_hop(horizon, *rate));
                Source::Trace(Trace::window(&data, seed, *offset, hop))
            }
            Noise::Recorded {
                offset, hop, data, ..
            } => {
                // validation refuses a record that is not attached
                let data = data.clone().unwrap_or(TraceData {
                    rate: 1.0,
                    samples: Vec::new().into(),
                });
                let hop = hop.unwrap_or_else(|| default_hop(horizon, data.rate));
                Source::Trace(Trace::window(&data, seed, *offset, hop))
            }
        }
    }

    /// The samples and windows of a `trace` or `recorded` component.
    pub fn trace(&self) -> Option<TraceView<'_>> {
        match self {
            Noise::Trace {
                rate,
                samples,
                offset,
                hop,
            } => Some(TraceView {
                rate: *rate,
                len: samples.len(),
                offset: *offset,
                hop: *hop,
                samples: Some(samples),
            }),
            Noise::Recorded {
                offset, hop, data, ..
            } => Some(TraceView {
                rate: data.as_ref().map_or(f64::NAN, |d| d.rate),
                len: data.as_ref().map_or(0, |d| d.samples.len()),
                offset: *offset,
                hop: *hop,
                samples: data.as_ref().map(|d| &d.samples[..]),
            }),
            _ => None,
        }
    }

    /// The highest frequency the component contains, in Hz: a tone's frequency, a
    /// multisine's top line (below the band's upper edge), and for outliers 1/w, the
    /// first null of a pulse's spectrum.
    pub fn max_frequency(&self) -> f64 {
        match self {
            Noise::Tone { frequency, .. } => *frequency,
            Noise::BandLimited {
                f_low,
                f_high,
                lines,
                ..
            } => f_high - 0.5 * (f_high - f_low) / (*lines).max(1) as f64,
            Noise::Coloured { psd, lines } => {
                let (lo, hi) = (psd[0][0], psd[psd.len() - 1][0]);
                hi * (lo / hi).powf(0.5 / (*lines).max(1) as f64)
            }
            Noise::Outliers { width, .. } => 1.0 / width,
            Noise::Trace { .. } | Noise::Recorded { .. } => {
                0.5 * self.trace().map_or(f64::NAN, |t| t.rate)
            }
        }
    }

    /// The largest step that resolves the component under a scheme with `points`
    /// stage-grid points per step: below the Nyquist step `1/(2f)` for tones and
    /// multisines; for outliers, a stage spacing of at most the pulse width.
    pub fn largest_resolving_step(&self, points: usize) -> f64 {
        match self {
            Noise::Outliers { width, .. } => width * points as f64,
            Noise::Trace { rate, .. } => 1.0 / rate,
            _ => 0.5 / self.max_frequency(),
        }
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            Noise::Tone {
                amplitude,
                frequency,
                phase,
            } => describe_tone(*amplitude, *frequency, *phase),
            Noise::BandLimited {
                rms,
                psd,
                f_low,
                f_high,
                lines,
            } => {
                let level = match (rms, psd) {
                    (Some(r), _) => format!("RMS {r}"),
                    (_, Some(p)) => format!("PSD {p}/Hz"),
                    _ => "no level".to_string(),
                };
                format!("band-limited noise, {level} on {f_low}–{f_high} Hz ({lines} lines)")
            }
            Noise::Coloured { psd, lines } => format!(
                "coloured noise, PSD table of {} points on {}–{} Hz ({lines} lines)",
                psd.len(),
                psd.first().map_or(0.0, |p| p[0]),
                psd.last().map_or(0.0, |p| p[0])
            ),
            Noise::Outliers {
                rate,
                amplitude,
                width,
            } => format!("outliers ±{amplitude}, width {width} s, rate {rate}/s"),
            Noise::Trace { rate, samples, .. } => {
                format!("a noise trace of {} samples at {rate} Hz", samples.len())
            }
            Noise::Recorded {
                file, column, data, ..
            } => {
                let col = column
                    .as_deref()
                    .map_or(String::new(), |c| format!(", column `{c}`"));
                match data {
                    Some(d) => format!(
                        "the noise record {file}{col} ({} samples at {} Hz)",
                        d.samples.len(),
                        d.rate
                    ),
                    None => format!("the noise record {file}{col}"),
                }
            }
        }
    }

    /// Every broken rule of the component at `path` (e.g. `noise[2]`), as
    /// `(field path, message)`.
    pub fn problems(&self, path: &str) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut number = |field: &str, v: f64, ok: bool, rule: &str| {
            if !v.is_finite() {
                out.push((
                    format!("{path}.{field}"),
                    format!("{v} is not a finite number"),
                ));
            } else if !ok {
                out.push((format!("{path}.{field}"), format!("{v}: {rule}")));
            }
        };
        match self {
            Noise::Tone {
                amplitude,
                frequency,
                phase,
            } => {
                number("amplitude", *amplitude, true, "");
                number("frequency", *frequency, *frequency > 0.0, "must be > 0 Hz");
                number("phase", *phase, true, "");
            }
            Noise::BandLimited {
                rms,
                psd,
                f_low,
                f_high,
                lines,
            } => {
                number("f_low", *f_low, *f_low >= 0.0, "must be ≥ 0 Hz");
                number(
                    "f_high",
                    *f_high,
                    *f_high > *f_low,
                    "must be > f_low (the band must not be empty)",
                );
                if let Some(r) = rms {
                    number("rms", *r, *r >= 0.0, "must be ≥ 0");
                }
                if let Some(p) = psd {
                    number("psd", *p, *p >= 0.0, "must be ≥ 0 units²/Hz");
                }
                if rms.is_some() == psd.is_some() {
                    out.push((
                        format!("{path}.rms"),
                        "give exactly one of rms and psd".to_string(),
                    ));
                }
                lines_rule(&mut out, path, *lines);
            }
            Noise::Coloured { psd, lines } => {
                if psd.len() < 2 {
                    out.push((
                        format!("{path}.psd"),
                        format!("has {} points: at least 2 are needed", psd.len()),
                    ));
                }
                for (i, [f, s]) in psd.iter().enumerate() {
                    let prev = if i > 0 { psd[i - 1][0] } else { 0.0 };
                    let rule = if i > 0 {
                        "must be > the previous point's frequency (strictly ascending)"
                    } else {
                        "must be > 0 Hz"
                    };
                    if !f.is_finite() || *f <= prev {
                        out.push((format!("{path}.psd[{i}][0]"), format!("{f}: {rule}")));
                    }
                    if !s.is_finite() || *s <= 0.0 {
                        out.push((
                            format!("{path}.psd[{i}][1]"),
                            format!("{s}: must be > 0 units²/Hz (log-log interpolation)"),
                        ));
                    }
                }
                lines_rule(&mut out, path, *lines);
            }
            Noise::Outliers {
                rate,
                amplitude,
                width,
            } => {
                number("rate", *rate, *rate > 0.0, "must be > 0 per s");
                number("amplitude", *amplitude, true, "");
                number("width", *width, *width > 0.0, "must be > 0 s");
            }
            Noise::Trace {
                rate, samples, hop, ..
            } => {
                number("rate", *rate, *rate > 0.0, "must be > 0 Hz");
                if samples.is_empty() || samples.len() > MAX_TRACE_SAMPLES {
                    out.push((
                        format!("{path}.samples"),
                        format!(
                            "has {} samples: must have from 1 to {MAX_TRACE_SAMPLES}",
                            samples.len()
                        ),
                    ));
                }
                if let Some(j) = samples.iter().position(|v| !v.is_finite()) {
                    out.push((
                        format!("{path}.samples[{j}]"),
                        format!("{} is not a finite number", samples[j]),
                    ));
                }
                hop_rule(&mut out, path, *hop);
            }
            Noise::Recorded {
                file, hop, data, ..
            } => {
                if file.trim().is_empty() {
                    out.push((format!("{path}.file"), "must name a record file".into()));
                } else if data.is_none() {
                    out.push((
                        format!("{path}.file"),
                        "the record was not read: only a command that reads files attaches it (`sond compare`, `tune`, `validate`, …); the service reads no files, so send the samples inline as {\"kind\": \"trace\", \"rate\": …, \"samples\": […]}"
                            .into(),
                    ));
                }
                hop_rule(&mut out, path, *hop);
            }
        }
        out
    }
}

fn hop_rule(out: &mut Vec<(String, String)>, path: &str, hop: Option<u64>) {
    if hop == Some(0) {
        out.push((
            format!("{path}.hop"),
            "0: must be ≥ 1 sample (windows one after another)".into(),
        ));
    }
}

fn lines_rule(out: &mut Vec<(String, String)>, path: &str, lines: usize) {
    if !(1..=MAX_LINES).contains(&lines) {
        out.push((
            format!("{path}.lines"),
            format!("{lines}: must be from 1 to {MAX_LINES}"),
        ));
    }
}

#[cfg(test)]
mod tests;
