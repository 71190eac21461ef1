//! Tones in a PSD: lines that stand out of the background. The background is a running
//! median of the density (which a line a few bins wide does not move); a tone is a run of
//! bins above `threshold` × background, its power the excess over the background summed over
//! the window's main lobe, its frequency the power-weighted mean of those bins.

use serde::Serialize;

use super::welch::Psd;

/// A tone found in a PSD.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tone {
    /// Frequency in Hz.
    pub frequency: f64,
    /// Amplitude A of `A·sin(2π·f·t + φ)` (signal units): √(2·power).
    pub amplitude: f64,
    /// Its peak density over the background's there (how far it stands out).
    pub prominence: f64,
}

/// Half-width in bins of the running median.
const MEDIAN_HALF_WIDTH: usize = 16;

/// Half-width in bins over which a tone's power is summed (a Hann main lobe is ±2 bins).
const LOBE_HALF_WIDTH: usize = 3;

/// Bins at the bottom left out (the detrended DC and the window's leakage of it).
const SKIP_LOW_BINS: usize = 3;

/// The running median of the density (the background a tone stands on), divided by the
/// median-to-mean ratio of a χ² of the estimate's degrees of freedom (Wilson–Hilferty:
/// (1 − 2/(9ν))³, about 0.977 for 15 segments at half overlap), so that it estimates the
/// mean density and not its median.
pub fn background(psd: &Psd) -> Vec<f64> {
    let d = &psd.density;
    let median_over_mean = (1.0 - 2.0 / (9.0 * psd.dof)).powi(3);
    let mut window = Vec::with_capacity(2 * MEDIAN_HALF_WIDTH + 1);
    (0..d.len())
        .map(|k| {
            let lo = k.saturating_sub(MEDIAN_HALF_WIDTH);
            let hi = (k + MEDIAN_HALF_WIDTH + 1).min(d.len());
            window.clear();
            window.extend_from_slice(&d[lo..hi]);
            window.sort_by(f64::total_cmp);
            window[window.len() / 2] / median_over_mean
        })
        .collect()
}

/// The tones of `psd` that exceed `threshold` times the background, strongest first, and
/// the background.
pub fn find_tones(psd: &Psd, threshold: f64) -> (Vec<Tone>, Vec<f64>) {
    let bg = background(psd);
    let d = &psd.density;
    let above = |k: usize| d[k] > threshold * bg[k];
    let mut tones = Vec::new();
    let mut k = SKIP_LOW_BINS;
    while k < d.len() {
        if !above(k) {
            k += 1;
            continue;
        }
        let start = k;
        while k < d.len() && above(k) {
            k += 1;
        }
        let peak = (start..k)
            .max_by(|a, b| d[*a].total_cmp(&d[*b]))
            .expect("a run has a bin");
        let lo = peak.saturating_sub(LOBE_HALF_WIDTH).max(SKIP_LOW_BINS);
        let hi = (peak + LOBE_HALF_WIDTH + 1).min(d.len());
        let excess: Vec<(f64, f64)> = (lo..hi)
            .map(|j| (psd.frequency[j], (d[j] - bg[j]).max(0.0) * psd.bin_width))
            .collect();
        let power: f64 = excess.iter().map(|e| e.1).sum();
        if power > 0.0 {
            tones.push(Tone {
                frequency: excess.iter().map(|(f, p)| f * p).sum::<f64>() / power,
                amplitude: (2.0 * power).sqrt(),
                prominence: d[peak] / bg[peak],
            });
        }
        k = k.max(hi);
    }
    tones.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    (tones, bg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise_analysis::welch::{welch, WelchSettings};
    use crate::rng::SplitMix64;
    use std::f64::consts::TAU;

    #[test]
    fn two_tones_in_white_noise_are_found_with_their_amplitudes() {
        let fs = 10_000.0;
        let mut rng = SplitMix64::new(3);
        let x: Vec<f64> = (0..1 << 17)
            .map(|k| {
                let t = k as f64 / fs;
                2e-3 * (TAU * 50.0 * t + 0.3).sin()
                    + 5e-4 * (TAU * 1234.5 * t).sin()
                    + 1e-3 * (rng.uniform() - 0.5)
            })
            .collect();
        let psd = welch(&x, fs, WelchSettings::default_for(x.len()));
        let (tones, _) = find_tones(&psd, 10.0);
        assert_eq!(tones.len(), 2, "{tones:?}");
        let (a, b) = (tones[0], tones[1]);
        assert!((a.frequency - 50.0).abs() < 0.2 * psd.bin_width, "{a:?}");
        assert!((a.amplitude / 2e-3 - 1.0).abs() < 0.02, "{a:?}");
        assert!((b.frequency - 1234.5).abs() < 0.5, "{b:?}");
        assert!((b.amplitude / 5e-4 - 1.0).abs() < 0.03, "{b:?}");
    }

    #[test]
    fn white_noise_alone_has_no_tone() {
        let mut rng = SplitMix64::new(11);
        let x: Vec<f64> = (0..1 << 16).map(|_| rng.uniform() - 0.5).collect();
        let psd = welch(&x, 1000.0, WelchSettings::default_for(x.len()));
        assert!(find_tones(&psd, 10.0).0.is_empty());
    }
}
