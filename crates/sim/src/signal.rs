//! Clean test signals and their exact derivatives.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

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
            Signal::Step { .. } => 0.0,
        }
    }

    /// The frequencies of its tones in Hz (none for a step).
    pub fn frequencies(&self) -> Vec<f64> {
        match self {
            Signal::Sine { frequency, .. } => vec![*frequency],
            Signal::Tones { tones } => tones.iter().map(|c| c.frequency).collect(),
            Signal::Step { .. } => Vec::new(),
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
