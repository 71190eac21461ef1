//! Measurement noise added to the clean signal, and what a step can resolve of it.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::signal::describe_tone;
use crate::Scheme;

/// One noise component of the measured input.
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
}

impl Noise {
    /// Value at time `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Noise::Tone {
                amplitude,
                frequency,
                phase,
            } => amplitude * (TAU * frequency * t + phase).sin(),
        }
    }

    /// The highest frequency the component contains, in Hz.
    pub fn max_frequency(&self) -> f64 {
        match self {
            Noise::Tone { frequency, .. } => *frequency,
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
        }
    }

    /// What the integrator sees of this component at step `h`, if the component is at
    /// or above the step's Nyquist frequency 1/(2h); `None` when it is resolved.
    pub fn aliasing(&self, index: usize, scheme: Scheme, h: f64) -> Option<AliasReport> {
        let nyquist = 0.5 / h;
        let f = self.max_frequency();
        if f < nyquist {
            return None;
        }
        // Every time the integrator evaluates the input lies on a grid of spacing
        // h / (points per step): that grid's rate is what the sampled input has.
        let rate = scheme.grid_points_per_step() as f64 / h;
        let cycles = f / rate;
        let folded = (cycles - cycles.round()).abs() * rate;
        let seen = match self {
            Noise::Tone {
                amplitude, phase, ..
            } => {
                if folded <= 1e-9 * rate {
                    let level = amplitude * phase.sin();
                    if level.abs() <= 1e-12 * amplitude.abs().max(f64::MIN_POSITIVE) {
                        "zero at every stage time: the run sees no noise at all".to_string()
                    } else {
                        format!("a constant {level:.6} at every stage time (folded to 0 Hz)")
                    }
                } else {
                    format!(
                        "a tone of amplitude ≤ {} folded to {folded:.6} Hz",
                        amplitude.abs()
                    )
                }
            }
        };
        Some(AliasReport {
            index,
            description: self.describe(),
            frequency: f,
            nyquist,
            stage_rate: rate,
            folded_frequency: folded,
            seen,
        })
    }
}

/// A noise component the step cannot resolve, and what the sampled input holds instead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AliasReport {
    /// Index of the component in the scenario's `noise` list.
    pub index: usize,
    /// The component as configured.
    pub description: String,
    /// Its frequency in Hz.
    pub frequency: f64,
    /// The step's Nyquist frequency 1/(2h) in Hz.
    pub nyquist: f64,
    /// Rate of the grid of stage times the input is evaluated on, in Hz.
    pub stage_rate: f64,
    /// The frequency the component folds to on that grid, in Hz.
    pub folded_frequency: f64,
    /// What the sampled input actually contains of it, in words.
    pub seen: String,
}

impl std::fmt::Display for AliasReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "noise[{}] {} is at or above the Nyquist frequency {} Hz of the step; on the \
             stage grid ({} Hz) it is {}",
            self.index, self.description, self.nyquist, self.stage_rate, self.seen
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(f: f64, phase: f64) -> Noise {
        Noise::Tone {
            amplitude: 0.1,
            frequency: f,
            phase,
        }
    }

    #[test]
    fn resolved_tone_has_no_report() {
        assert!(tone(10.0, 0.0).aliasing(0, Scheme::Rk4, 0.002).is_none());
        assert!(tone(249.0, 0.0).aliasing(0, Scheme::Rk4, 0.002).is_none());
    }

    #[test]
    fn paper_case2_tone_vanishes_at_every_stage() {
        let r = tone(16000.0, 0.0).aliasing(0, Scheme::Rk4, 0.002).unwrap();
        assert_eq!(r.nyquist, 250.0);
        assert_eq!(r.stage_rate, 1000.0);
        assert!(r.folded_frequency < 1e-6);
        assert!(r.seen.starts_with("zero at every stage time"), "{}", r.seen);
        // and the samples really are (numerically) zero
        for j in 0..2001 {
            assert!(tone(16000.0, 0.0).value(j as f64 * 0.001).abs() < 1e-9);
        }
    }

    #[test]
    fn off_grid_tone_folds() {
        let r = tone(1300.0, 0.0).aliasing(0, Scheme::Rk4, 0.002).unwrap();
        assert!((r.folded_frequency - 300.0).abs() < 1e-9);
        let r = tone(16000.0, 1.0).aliasing(0, Scheme::Rk4, 0.002).unwrap();
        assert!(r.seen.contains("constant"), "{}", r.seen);
    }
}
