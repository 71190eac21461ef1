//! Random-phase multisines: Gaussian-like noise with a prescribed one-sided PSD,
//! exact at any time t.

use std::f64::consts::TAU;

use crate::rng::SplitMix64;

/// One line of a multisine: `a·sin(2π·f·t + φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Frequency in Hz.
    pub frequency: f64,
    /// Amplitude (signal units).
    pub amplitude: f64,
    /// Phase in rad.
    pub phase: f64,
}

/// A sum of sinusoids with independent uniform random phases.
///
/// A line of amplitude `a` carries the power `a²/2`; spread over the width `Δf` of the
/// band it stands for, that is the one-sided PSD `S = a²/(2·Δf)`. So a band cut into
/// lines of width `Δf_i` at centres `f_i` is given the amplitudes `a_i = √(2·S(f_i)·Δf_i)`,
/// and the total power `Σ a_i²/2 = Σ S(f_i)·Δf_i` is the PSD's integral (exactly, for a
/// flat PSD). With many lines the value at a given t is close to Gaussian (central limit
/// theorem); the amplitude spectrum is exact, with no random scatter of the periodogram
/// beyond the lines' spacing.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    lines: Vec<Line>,
}

impl Multisine {
    /// Lines at the centres of `edges` (ascending band edges in Hz), each with the power
    /// `psd(centre)·width`; phases drawn from `rng`. `geometric` puts the centre at the
    /// geometric rather than the arithmetic mean of a line's edges.
    pub fn from_bands(
        edges: &[f64],
        geometric: bool,
        psd: impl Fn(f64) -> f64,
        rng: &mut SplitMix64,
    ) -> Self {
        let lines = edges
            .windows(2)
            .map(|e| {
                let f = if geometric {
                    (e[0] * e[1]).sqrt()
                } else {
                    0.5 * (e[0] + e[1])
                };
                Line {
                    frequency: f,
                    amplitude: (2.0 * psd(f) * (e[1] - e[0])).sqrt(),
                    phase: TAU * rng.uniform(),
                }
            })
            .collect();
        Self { lines }
    }

    /// The lines.
    pub fn lines(&self) -> &[Line] {
        &self.lines
    }

    /// Value at time `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.lines
            .iter()
            .map(|l| l.amplitude * (TAU * l.frequency * t + l.phase).sin())
            .sum()
    }

    /// The RMS value over a long time: `√(Σ a²/2)`.
    pub fn rms(&self) -> f64 {
        (self
            .lines
            .iter()
            .map(|l| 0.5 * l.amplitude * l.amplitude)
            .sum::<f64>())
        .sqrt()
    }

    /// The top line's frequency in Hz (0 for no lines).
    pub fn max_frequency(&self) -> f64 {
        self.lines.iter().map(|l| l.frequency).fold(0.0, f64::max)
    }
}

/// Edges of `n` equal bands from `lo` to `hi`.
pub fn linear_edges(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect()
}

/// Edges of `n` bands of equal frequency ratio from `lo` to `hi` (`lo > 0`).
pub fn log_edges(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect()
}

/// The PSD of a table `(f_i, S_i)` (ascending f, S > 0) at `f`: piecewise linear in
/// log f – log S, held at the end values outside the table.
pub fn loglog_interpolate(table: &[[f64; 2]], f: f64) -> f64 {
    let first = table[0];
    let last = table[table.len() - 1];
    if f <= first[0] {
        return first[1];
    }
    if f >= last[0] {
        return last[1];
    }
    let j = table.partition_point(|p| p[0] <= f);
    let (a, b) = (table[j - 1], table[j]);
    let w = (f / a[0]).ln() / (b[0] / a[0]).ln();
    (a[1].ln() + w * (b[1] / a[1]).ln()).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loglog_interpolation_is_a_power_law_between_points() {
        // S = 1e-2·(f/10)^-2 between 10 and 1000 Hz
        let t = [[10.0, 1e-2], [1000.0, 1e-6]];
        for f in [10.0, 31.6, 100.0, 500.0, 1000.0] {
            let exact = 1e-2 * (f / 10.0f64).powi(-2);
            assert!((loglog_interpolate(&t, f) / exact - 1.0).abs() < 1e-12);
        }
        assert_eq!(loglog_interpolate(&t, 1.0), 1e-2);
        assert_eq!(loglog_interpolate(&t, 1e4), 1e-6);
    }

    #[test]
    fn flat_band_power_is_exact() {
        let mut rng = SplitMix64::new(3);
        let m = Multisine::from_bands(&linear_edges(100.0, 300.0, 50), false, |_| 0.5, &mut rng);
        // power = S·B = 0.5·200
        assert!((m.rms() - 10.0).abs() < 1e-12);
        assert!((m.max_frequency() - 298.0).abs() < 1e-12);
    }
}
