//! What a grid of sample times holds of a noise component it cannot resolve.

use std::f64::consts::TAU;

use serde::Serialize;

use super::{Noise, Source};

/// The times a run evaluates the input at: `t_j = t0 + j/rate`, and the Nyquist
/// frequency above which a component counts as unresolved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SampleGrid {
    /// Rate of the grid in Hz: the stage grid (points per step / h) in continuous
    /// mode, the sample rate 1/Ts in sampled-data mode.
    pub rate: f64,
    /// Time of the first sample in s (the sampling phase).
    pub t0: f64,
    /// The Nyquist frequency of the step, 1/(2h), or of the sampling, 1/(2Ts), in Hz.
    pub nyquist: f64,
    /// Whether the grid is the sampling of a sampled-data run (aliasing is physical).
    pub sampled: bool,
}

/// The frequency in `[0, rate/2]` that a sinusoid of frequency `f` shows on samples
/// taken at `rate`: the distance from `f` to the nearest multiple of `rate`.
///
/// ```
/// use sim::noise::fold;
/// assert!((fold(1300.0, 1000.0) - 300.0).abs() < 1e-9);
/// assert!((fold(1700.0, 1000.0) - 300.0).abs() < 1e-9);
/// assert!(fold(16000.0, 1000.0).abs() < 1e-9);
/// assert!((fold(16000.0, 32000.0) - 16000.0).abs() < 1e-9);
/// ```
pub fn fold(f: f64, rate: f64) -> f64 {
    let cycles = f / rate;
    (cycles - cycles.round()).abs() * rate
}

/// A noise component the grid cannot resolve, and what the sampled input holds instead.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct AliasReport {
    /// Index of the component in the scenario's `noise` list.
    pub index: usize,
    /// The component as configured.
    pub description: String,
    /// Its highest frequency in Hz (for outliers 1/width).
    pub frequency: f64,
    /// The Nyquist frequency of the step or of the sampling, in Hz.
    pub nyquist: f64,
    /// Rate of the grid the input is evaluated on, in Hz.
    pub stage_rate: f64,
    /// The frequency the component's top frequency folds to on that grid, in Hz.
    pub folded_frequency: f64,
    /// The lowest and highest folded frequencies of its unresolved lines, in Hz.
    pub folded_range: [f64; 2],
    /// Whether this is the sampling of a sampled-data run (the aliasing is physical).
    pub sampled: bool,
    /// What the sampled input actually contains of it, in words.
    pub seen: String,
}

impl std::fmt::Display for AliasReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.sampled {
            write!(
                f,
                "noise[{}] {} is at or above the Nyquist frequency {} Hz of the sampling; \
                 sampled at {} Hz it is {}",
                self.index, self.description, self.nyquist, self.stage_rate, self.seen
            )
        } else {
            write!(
                f,
                "noise[{}] {} is at or above the Nyquist frequency {} Hz of the step; on the \
                 stage grid ({} Hz) it is {}",
                self.index, self.description, self.nyquist, self.stage_rate, self.seen
            )
        }
    }
}

/// Relative size below which a folded frequency counts as 0 or as the grid's Nyquist.
const ON_GRID: f64 = 1e-9;

/// What samples at `grid` show of `A·sin(2πft + φ)`, and its folded frequency.
fn tone_seen(amplitude: f64, frequency: f64, phase: f64, grid: SampleGrid) -> (String, f64) {
    let rate = grid.rate;
    let folded = fold(frequency, rate);
    // The phase at the first sample; the tone's value there is A·sin(φ0).
    let phase0 = phase + TAU * frequency * grid.t0;
    let level = amplitude * phase0.sin();
    let negligible = level.abs() <= 1e-12 * amplitude.abs().max(f64::MIN_POSITIVE);
    let at = if grid.sampled { "sample" } else { "stage" };
    let seen = if folded <= ON_GRID * rate {
        // f = m·rate: every sample is A·sin(2πm·j + φ0) = A·sin(φ0).
        if negligible {
            format!("zero at every {at} time: the run sees no noise at all")
        } else {
            format!("a constant {level:.6} at every {at} time (folded to 0 Hz)")
        }
    } else if (folded - 0.5 * rate).abs() <= ON_GRID * rate {
        // f = (m + 1/2)·rate: sample j is A·sin(π(2m+1)j + φ0) = (−1)^j·A·sin(φ0).
        if negligible {
            format!(
                "zero at every {at} time (a sine at exactly the grid's Nyquist frequency, \
                 sampled at its zero crossings): the run sees no noise at all"
            )
        } else {
            format!(
                "±{:.6} alternating from {at} time to {at} time (folded to the grid's \
                 Nyquist frequency {folded:.6} Hz)",
                level.abs()
            )
        }
    } else {
        format!(
            "a tone of amplitude ≤ {} folded to {folded:.6} Hz",
            amplitude.abs()
        )
    };
    (seen, folded)
}

impl Source {
    /// What `grid` sees of component `index` (configured as `noise`), if anything of it
    /// is unresolved: `None` when the grid resolves it.
    pub fn aliasing(&self, noise: &Noise, index: usize, grid: SampleGrid) -> Option<AliasReport> {
        let (seen, frequency, folded, range) = match self {
            Source::Tone {
                amplitude,
                frequency,
                phase,
            } => {
                if *frequency < grid.nyquist {
                    return None;
                }
                let (seen, folded) = tone_seen(*amplitude, *frequency, *phase, grid);
                (seen, *frequency, folded, [folded, folded])
            }
            Source::Multisine(m) => {
                let top = m.max_frequency();
                let above: Vec<_> = m
                    .lines()
                    .iter()
                    .filter(|l| l.frequency >= grid.nyquist)
                    .collect();
                if above.is_empty() {
                    return None;
                }
                let folded: Vec<f64> = above.iter().map(|l| fold(l.frequency, grid.rate)).collect();
                let lo = folded.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = folded.iter().copied().fold(0.0, f64::max);
                let power: f64 = above.iter().map(|l| 0.5 * l.amplitude * l.amplitude).sum();
                let total = m.rms().powi(2);
                let seen = format!(
                    "{} of its {} lines ({:.1} % of its power) folded into {lo:.3}–{hi:.3} Hz",
                    above.len(),
                    m.lines().len(),
                    100.0 * power / total.max(f64::MIN_POSITIVE)
                );
                (seen, top, fold(top, grid.rate), [lo, hi])
            }
            Source::Pulses(p) => {
                let spacing = 1.0 / grid.rate;
                if p.width() >= spacing {
                    return None;
                }
                let seen = format!(
                    "pulses of width {} s narrower than the sample spacing {spacing} s: a pulse \
                     is seen only if a sample falls in it (a fraction {:.3} of them on average)",
                    p.width(),
                    p.width() / spacing
                );
                let f = 1.0 / p.width();
                (seen, f, fold(f, grid.rate), [0.0, 0.5 * grid.rate])
            }
            Source::Trace(tr) => {
                // Read every d-th sample: what the record holds between the run's Nyquist
                // frequency and its own folds (no anti-alias filter, as a slower ADC
                // without one would see it).
                let top = 0.5 * tr.rate();
                if grid.nyquist >= top * (1.0 - 1e-9) {
                    return None;
                }
                let d = (tr.rate() / grid.rate).round();
                let seen = format!(
                    "every {d}th sample of the record: its content from {} to {top} Hz folded into 0–{} Hz (no anti-alias filter)",
                    grid.nyquist, grid.nyquist
                );
                (seen, top, fold(top, grid.rate), [0.0, grid.nyquist])
            }
        };
        Some(AliasReport {
            index,
            description: noise.describe(),
            frequency,
            nyquist: grid.nyquist,
            stage_rate: grid.rate,
            folded_frequency: folded,
            folded_range: range,
            sampled: grid.sampled,
            seen,
        })
    }
}
