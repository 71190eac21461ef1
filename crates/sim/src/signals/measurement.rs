//! The measurement: clean signal plus realised noise, optionally quantised.

use serde::{Deserialize, Serialize};

use crate::lanes::Lane;
use crate::noise::{Noise, SampleGrid, Source};

/// Quantisation of the measurement (an ADC's resolution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Quantisation {
    /// Quantisation step q (signal units), q > 0: the measurement is rounded to the
    /// nearest multiple of q (mid-tread, halves away from zero), `q·round(r/q)`.
    pub step: f64,
}

/// The noise components of a scenario realised from one seed, and the quantiser.
///
/// The measured input at time t is `Q(clean(t) + Σ_i n_i(t))`: every component is a
/// function of t (exact at any t), and so is the measurement.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measurement {
    noise: Vec<Noise>,
    sources: Vec<Source>,
    quantisation: Option<f64>,
}

impl Measurement {
    /// No noise, no quantisation.
    pub fn clean() -> Self {
        Self::default()
    }

    /// `noise` realised from `seed` over `[0, horizon)`, quantised by `quantisation`.
    pub fn new(noise: &[Noise], seed: u64, horizon: f64, quantisation: Option<f64>) -> Self {
        Self {
            noise: noise.to_vec(),
            sources: noise
                .iter()
                .enumerate()
                .map(|(i, n)| n.realise(seed, i, horizon))
                .collect(),
            quantisation,
        }
    }

    /// The realised components, in the config's order.
    pub fn sources(&self) -> &[Source] {
        &self.sources
    }

    /// The sum of the noise components at `t` (before quantisation).
    #[inline]
    pub fn noise(&self, t: f64) -> f64 {
        self.sources.iter().map(|s| s.value(t)).sum()
    }

    /// The measured value of `clean` at time `t`.
    #[inline]
    pub fn measure(&self, clean: f64, t: f64) -> f64 {
        self.measure_of(clean, t)
    }

    /// [`Measurement::measure`] of each lane of `clean` (a batch's candidates at one time:
    /// the noise is shared, the rounding of a quantiser libm's, lane by lane).
    #[inline(always)]
    pub fn measure_of<T: Lane>(&self, clean: T, t: f64) -> T {
        let r = clean + T::splat(self.noise(t));
        match self.quantisation {
            Some(q) => T::splat(q) * (r / T::splat(q)).map(f64::round),
            None => r,
        }
    }

    /// What `grid` cannot resolve of each component.
    pub fn aliasing(&self, grid: SampleGrid) -> Vec<crate::noise::AliasReport> {
        self.sources
            .iter()
            .zip(&self.noise)
            .enumerate()
            .filter_map(|(i, (s, n))| s.aliasing(n, i, grid))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_rounds_to_the_nearest_level() {
        let m = Measurement::new(&[], 0, 1.0, Some(0.25));
        assert_eq!(m.measure(0.37, 0.0), 0.25);
        assert_eq!(m.measure(0.38, 0.0), 0.5);
        assert_eq!(m.measure(-0.13, 0.0), -0.25);
        assert_eq!(m.measure(0.1, 0.0), 0.0);
    }
}
