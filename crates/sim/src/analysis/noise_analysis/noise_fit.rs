//! A record's noise as scenario components: the background PSD as a `coloured` table (the
//! quantiser's own white noise taken out when a quantiser is found, since a scenario's
//! `quantisation` adds it back), each tone as a `tone`, the step as `quantisation`; and the
//! check that the model's band powers are the record's.

use serde::Serialize;

use super::quantisation::quantisation_step;
use super::tones::{find_tones, Tone};
use super::welch::{welch, Psd, WelchSettings};
use crate::noise::{loglog_interpolate, Noise, DEFAULT_LINES};

/// How a record's noise is analysed and fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseFitSettings {
    /// The PSD estimate.
    pub welch: WelchSettings,
    /// A tone must exceed the background by this factor (10 = 10 dB).
    pub tone_threshold: f64,
    /// Points of the fitted `coloured` table, log-spaced.
    pub psd_points: usize,
    /// Lines of the fitted `coloured` multisine.
    pub lines: usize,
    /// Relative tolerance of the band-power check.
    pub band_tolerance: f64,
}

impl NoiseFitSettings {
    /// The defaults for a record of `n` samples.
    pub fn default_for(n: usize) -> Self {
        Self {
            welch: WelchSettings::default_for(n),
            tone_threshold: 10.0,
            psd_points: 32,
            lines: DEFAULT_LINES,
            band_tolerance: 0.1,
        }
    }

    /// Every broken rule for a record of `n` samples, as (field, message).
    pub fn problems(&self, n: usize) -> Vec<(&'static str, String)> {
        let mut out = self.welch.problems(n);
        if !(self.tone_threshold.is_finite() && self.tone_threshold > 1.0) {
            out.push((
                "tone_threshold",
                format!(
                    "{}: must be > 1 (a factor over the background)",
                    self.tone_threshold
                ),
            ));
        }
        if !(2..=1000).contains(&self.psd_points) {
            out.push((
                "psd_points",
                format!("{}: must be from 2 to 1000", self.psd_points),
            ));
        }
        if !(1..=crate::noise::MAX_LINES).contains(&self.lines) {
            out.push((
                "lines",
                format!(
                    "{}: must be from 1 to {}",
                    self.lines,
                    crate::noise::MAX_LINES
                ),
            ));
        }
        if !(self.band_tolerance.is_finite() && self.band_tolerance > 0.0) {
            out.push((
                "band_tolerance",
                format!("{}: must be > 0", self.band_tolerance),
            ));
        }
        out
    }
}

/// One octave's power, in the record and in the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandCheck {
    /// Lower edge in Hz.
    pub f_low: f64,
    /// Upper edge in Hz.
    pub f_high: f64,
    /// The record's power in the band (units²).
    pub record: f64,
    /// The model's power in the band (units²).
    pub model: f64,
    /// Whether they agree to the tolerance.
    pub ok: bool,
}

/// What a record's noise is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseAnalysis {
    /// Samples analysed.
    pub samples: usize,
    /// Sample rate in Hz.
    pub rate: f64,
    /// Mean (signal units); not part of the noise model.
    pub mean: f64,
    /// RMS about the mean (signal units).
    pub rms: f64,
    /// How it was analysed.
    pub settings: NoiseFitSettings,
    /// The Welch PSD.
    pub psd: Psd,
    /// The PSD's background (running median), units²/Hz.
    pub background: Vec<f64>,
    /// The tones found, strongest first.
    pub tones: Vec<Tone>,
    /// The quantisation step found, if the values lie on a lattice.
    pub quantisation: Option<f64>,
    /// The fitted components: a `coloured` table, then the tones.
    pub model: Vec<Noise>,
    /// The octave band check of the model against the record.
    pub bands: Vec<BandCheck>,
    /// What a reader of the model must know.
    pub notes: Vec<String>,
}

impl NoiseAnalysis {
    /// Whether every band agrees to the tolerance.
    pub fn model_matches(&self) -> bool {
        self.bands.iter().all(|b| b.ok)
    }

    /// The one-sided density of the model (coloured table plus the quantiser's white noise;
    /// tones are lines, not densities) at `f`.
    pub fn model_density(&self, f: f64) -> f64 {
        let q_level = self.quantisation.map_or(0.0, |q| q * q / (6.0 * self.rate));
        let coloured = self.model.iter().find_map(|m| match m {
            Noise::Coloured { psd, .. } => Some(psd),
            _ => None,
        });
        let c = coloured.map_or(0.0, |p| {
            if f >= p[0][0] && f <= p[p.len() - 1][0] {
                loglog_interpolate(p, f)
            } else {
                0.0
            }
        });
        c + q_level
    }
}

/// Analyse `x` sampled at `rate` Hz. The settings must have passed
/// [`NoiseFitSettings::problems`] for `x.len()`.
pub fn fit(x: &[f64], rate: f64, settings: NoiseFitSettings) -> NoiseAnalysis {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let psd = welch(x, rate, settings.welch);
    let (tones, background) = find_tones(&psd, settings.tone_threshold);
    let quantisation = quantisation_step(x);
    let q_level = quantisation.map_or(0.0, |q| q * q / (6.0 * rate));
    let mut notes = Vec::new();

    // The coloured table: log-spaced points from the 4th bin to just below Nyquist, each the
    // geometric mean of the background (less the quantiser's level) over its own log band.
    let bw = psd.bin_width;
    let bins = psd.frequency.len();
    let (f_first, f_last) = (4.0 * bw, psd.frequency[bins - 2]);
    let m = settings.psd_points;
    let ratio = (f_last / f_first).powf(1.0 / (m - 1) as f64);
    let mut floored = false;
    let table: Vec<[f64; 2]> = (0..m)
        .map(|i| {
            let f = f_first * ratio.powi(i as i32);
            let (lo, hi) = (f / ratio.sqrt(), f * ratio.sqrt());
            let in_band: Vec<f64> = (4..bins - 1)
                .filter(|&k| psd.frequency[k] >= lo && psd.frequency[k] < hi)
                .map(|k| background[k])
                .collect();
            let level = if in_band.is_empty() {
                // fewer bins than points at the bottom: the nearest bin's background
                let k = ((f / bw).round() as usize).clamp(4, bins - 2);
                background[k]
            } else {
                (in_band.iter().map(|v| v.ln()).sum::<f64>() / in_band.len() as f64).exp()
            };
            let less_q = level - q_level;
            let s = if less_q < 1e-3 * level {
                floored = true;
                1e-3 * level
            } else {
                less_q
            };
            [f, s]
        })
        .collect();
    let mut model = vec![Noise::Coloured {
        psd: table,
        lines: settings.lines,
    }];
    model.extend(tones.iter().map(|t| Noise::Tone {
        amplitude: t.amplitude,
        frequency: t.frequency,
        phase: 0.0,
    }));
    if let Some(q) = quantisation {
        notes.push(format!(
            "the values lie on a lattice of step {q:.6e}: a quantiser, whose white noise \
             (q²/12 = {:.4e} units², {q_level:.4e} units²/Hz) is taken out of the coloured table; \
             the scenario's `quantisation` adds it back, which holds while the noise spans \
             several steps (RMS here {:.1} steps)",
            q * q / 12.0,
            rms / q
        ));
    }
    if floored {
        notes.push(
            "in places the background is at the quantiser's own level: the coloured table is \
             held at 1e-3 of the background there"
                .to_string(),
        );
    }
    if !tones.is_empty() {
        notes.push(
            "a PSD does not tell a tone's phase: each tone is written with phase 0".to_string(),
        );
    }
    notes.push(format!(
        "the mean {mean:.6e} is not part of the noise model (a constant offset of the signal)"
    ));

    let mut out = NoiseAnalysis {
        samples: x.len(),
        rate,
        mean,
        rms,
        settings,
        psd,
        background,
        tones,
        quantisation,
        model,
        bands: Vec::new(),
        notes,
    };
    out.bands = bands(&out);
    out
}

/// Octaves from 32 bins up to Nyquist (below, a band holds too few bins for a 10 % check):
/// the record's power against the model's.
fn bands(a: &NoiseAnalysis) -> Vec<BandCheck> {
    let psd = &a.psd;
    let nyquist = a.rate / 2.0;
    let mut out = Vec::new();
    let mut lo = 32.0 * psd.bin_width;
    while lo < nyquist {
        let hi = (2.0 * lo).min(nyquist);
        let record = psd.band_power(lo, hi);
        let continuous: f64 = psd
            .frequency
            .iter()
            .filter(|f| **f >= lo && **f < hi)
            .map(|f| a.model_density(*f) * psd.bin_width)
            .sum();
        let lines: f64 = a
            .tones
            .iter()
            .filter(|t| t.frequency >= lo && t.frequency < hi)
            .map(|t| t.amplitude * t.amplitude / 2.0)
            .sum();
        let model = continuous + lines;
        out.push(BandCheck {
            f_low: lo,
            f_high: hi,
            record,
            model,
            ok: (model / record - 1.0).abs() <= a.settings.band_tolerance,
        });
        lo = hi;
    }
    out
}
