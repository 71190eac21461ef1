//! Welch's PSD estimate: the record cut into overlapping segments, each detrended (its mean
//! removed) and weighted by a periodic Hann window, their periodograms averaged. The density
//! is one-sided in units²/Hz, scaled so that its sum times the bin width is the record's
//! mean power (scipy.signal.welch's `scaling="density"`, `detrend="constant"`).

use std::f64::consts::TAU;

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;
use serde::Serialize;

/// How the record is cut.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WelchSettings {
    /// Samples per segment.
    pub segment: usize,
    /// Fraction of a segment shared with the next, in [0, 0.95].
    pub overlap: f64,
}

/// Most samples per segment.
pub const MAX_SEGMENT: usize = 1 << 20;

impl WelchSettings {
    /// The default for `n` samples: the largest power of two up to n/8 (so that about 15
    /// segments are averaged at half overlap), at least 16 and at most 65536; half overlap.
    pub fn default_for(n: usize) -> Self {
        let target = (n / 8).clamp(16, 1 << 16);
        Self {
            segment: 1 << target.ilog2(),
            overlap: 0.5,
        }
    }

    /// Samples from one segment's start to the next's (at least 1).
    pub fn hop(&self) -> usize {
        ((self.segment as f64 * (1.0 - self.overlap)).round() as usize).max(1)
    }

    /// Every broken rule for a record of `n` samples, as (field, message).
    pub fn problems(&self, n: usize) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        if !(16..=MAX_SEGMENT).contains(&self.segment) {
            out.push((
                "segment",
                format!("{}: must be from 16 to {MAX_SEGMENT} samples", self.segment),
            ));
        } else if self.segment > n {
            out.push((
                "segment",
                format!(
                    "{} samples: longer than the record's {n}; the record is too short for this window",
                    self.segment
                ),
            ));
        }
        if !(self.overlap.is_finite() && (0.0..=0.95).contains(&self.overlap)) {
            out.push((
                "overlap",
                format!("{}: must be from 0 to 0.95", self.overlap),
            ));
        }
        out
    }
}

/// A one-sided PSD on the bins k·fs/segment, k = 0 … segment/2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Psd {
    /// Bin frequencies in Hz.
    pub frequency: Vec<f64>,
    /// Density in units²/Hz.
    pub density: Vec<f64>,
    /// Bin width in Hz (fs / segment).
    pub bin_width: f64,
    /// How the record was cut.
    pub settings: WelchSettings,
    /// Segments averaged.
    pub segments: usize,
    /// The window's equivalent noise bandwidth in bins (1.5 for Hann).
    pub enbw_bins: f64,
    /// Equivalent degrees of freedom of a bin's estimate (Welch 1967: 2K reduced by the
    /// overlapping segments' correlation), for bias corrections of order statistics.
    pub dof: f64,
}

impl Psd {
    /// The power in `[f_lo, f_hi)`: the sum of the bins whose frequency lies in it, times
    /// the bin width.
    pub fn band_power(&self, f_lo: f64, f_hi: f64) -> f64 {
        self.frequency
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= f_lo && **f < f_hi)
            .map(|(_, s)| s * self.bin_width)
            .sum()
    }
}

/// The periodic Hann window of length n: w_k = sin²(π·k/n).
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (TAU * k as f64 / n as f64).cos())
        .collect()
}

/// Welch's estimate of `x` sampled at `fs` Hz. The settings must have passed
/// [`WelchSettings::problems`] for `x.len()` (a segment longer than `x` gives no segment).
pub fn welch(x: &[f64], fs: f64, settings: WelchSettings) -> Psd {
    let n = settings.segment;
    let hop = settings.hop();
    let w = hann(n);
    let power: f64 = w.iter().map(|v| v * v).sum();
    let sum: f64 = w.iter().sum();
    let fft = FftPlanner::new().plan_fft_forward(n);
    let bins = n / 2 + 1;
    let mut acc = vec![0.0; bins];
    let mut buf = vec![Complex::new(0.0, 0.0); n];
    let mut segments = 0;
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((b, v), wk) in buf.iter_mut().zip(seg).zip(&w) {
            *b = Complex::new((v - mean) * wk, 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
        segments += 1;
        start += hop;
    }
    let scale = 1.0 / (fs * power * segments.max(1) as f64);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            // one-sided: every bin but DC and Nyquist (even n) counts twice
            let twice = k != 0 && !(n.is_multiple_of(2) && k == n / 2);
            a * scale * if twice { 2.0 } else { 1.0 }
        })
        .collect();
    // Welch's equivalent dof: 2K / (1 + 2·Σ_j (1 − j/K)·ρ(j·hop)²), ρ the window's
    // normalised overlap correlation at a shift.
    let k = segments.max(1) as f64;
    let rho = |shift: usize| -> f64 {
        (0..n.saturating_sub(shift))
            .map(|i| w[i] * w[i + shift])
            .sum::<f64>()
            / power
    };
    let mut reduction = 1.0;
    let mut j = 1;
    while j < segments && j * hop < n {
        reduction += 2.0 * (1.0 - j as f64 / k) * rho(j * hop).powi(2);
        j += 1;
    }
    Psd {
        dof: 2.0 * k / reduction,
        frequency: (0..bins).map(|k| k as f64 * fs / n as f64).collect(),
        density,
        bin_width: fs / n as f64,
        settings,
        segments,
        enbw_bins: n as f64 * power / (sum * sum),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn white_noise_has_its_variance_over_the_band() {
        // uniform on [-0.5, 0.5): variance 1/12, one-sided density 2σ²/fs
        let mut rng = SplitMix64::new(7);
        let x: Vec<f64> = (0..1 << 16).map(|_| rng.uniform() - 0.5).collect();
        let fs = 1000.0;
        let p = welch(&x, fs, WelchSettings::default_for(x.len()));
        let level = 2.0 / 12.0 / fs;
        let inner = &p.density[1..p.density.len() - 1];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        assert!((mean / level - 1.0).abs() < 0.02, "{mean} vs {level}");
        let total = p.band_power(0.0, fs);
        assert!((total * 12.0 - 1.0).abs() < 0.02, "{total}");
        assert!((p.enbw_bins - 1.5).abs() < 1e-3, "{}", p.enbw_bins);
        assert_eq!(p.segments, 15);
        // Hann at half overlap: ρ(n/2) = Σ_{i<n/2} sin²·cos² / Σ_i sin⁴ = (n/16)/(3n/8) = 1/6
        // (Harris's 16.7 %), so ν = 2K / (1 + 2·(14/15)·(1/6)²)
        assert!(
            (p.dof - 30.0 / (1.0 + 28.0 / 15.0 / 36.0)).abs() < 1e-6,
            "{}",
            p.dof
        );
    }

    #[test]
    fn a_sine_puts_its_mean_power_in_its_bins() {
        let (fs, f, a) = (1000.0, 123.4, 0.3);
        let x: Vec<f64> = (0..1 << 14)
            .map(|k| a * (TAU * f * k as f64 / fs).sin())
            .collect();
        let p = welch(
            &x,
            fs,
            WelchSettings {
                segment: 1024,
                overlap: 0.5,
            },
        );
        let total = p.band_power(f - 5.0, f + 5.0);
        assert!((total / (a * a / 2.0) - 1.0).abs() < 1e-3, "{total}");
        let peak = p
            .density
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(y.1))
            .unwrap()
            .0;
        assert!((p.frequency[peak] - f).abs() <= p.bin_width);
    }

    #[test]
    fn the_rules_name_the_field() {
        let s = WelchSettings {
            segment: 4096,
            overlap: 0.5,
        };
        assert!(s.problems(4096).is_empty());
        assert_eq!(s.problems(4095)[0].0, "segment");
        let s = WelchSettings {
            segment: 8,
            overlap: 1.0,
        };
        let p = s.problems(100);
        assert_eq!(p.len(), 2);
        assert_eq!(WelchSettings::default_for(1 << 17).segment, 1 << 14);
        assert_eq!(WelchSettings::default_for(10).segment, 16);
    }
}
