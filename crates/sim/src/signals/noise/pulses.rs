//! Outliers: rectangular pulses at seeded random times, exact at any time t.

use crate::rng::SplitMix64;

/// Outliers as a continuous-time signal: pulse i is `s_i·A` on `[t_i, t_i + w)` and 0
/// elsewhere, with start times `t_i` of a Poisson process of rate λ on `[0, horizon)`
/// and signs `s_i = ±1` equally likely. Overlapping pulses add.
///
/// A sample at time t sees pulse i exactly when `t_i ≤ t < t_i + w`: a pulse at least
/// as wide as the sample spacing is seen by one sample or more, a narrower one may
/// fall between samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulses {
    starts: Vec<f64>,
    signs: Vec<f64>,
    amplitude: f64,
    width: f64,
}

impl Pulses {
    /// Draw the pulses of rate `rate` (1/s) on `[0, horizon)` from `rng`.
    pub fn draw(rate: f64, amplitude: f64, width: f64, horizon: f64, rng: &mut SplitMix64) -> Self {
        let mut starts = Vec::new();
        let mut signs = Vec::new();
        let mut t = 0.0;
        loop {
            // exponential gap by inversion; 1 − U is in (0, 1]
            t += -(1.0 - rng.uniform()).ln() / rate;
            if t >= horizon {
                break;
            }
            starts.push(t);
            signs.push(if rng.uniform() < 0.5 { -1.0 } else { 1.0 });
        }
        Self {
            starts,
            signs,
            amplitude,
            width,
        }
    }

    /// Start times of the pulses, ascending.
    pub fn starts(&self) -> &[f64] {
        &self.starts
    }

    /// Pulse width in s.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Value at time `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        // pulses with t − w < t_i ≤ t
        let hi = self.starts.partition_point(|s| *s <= t);
        let lo = self.starts[..hi].partition_point(|s| *s <= t - self.width);
        self.amplitude * self.signs[lo..hi].iter().sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn count_matches_the_rate_and_pulses_have_their_width() {
        let mut rng = SplitMix64::new(11);
        let p = Pulses::draw(50.0, 2.0, 1e-3, 200.0, &mut rng);
        // Poisson: mean 10000, sd 100
        let n = p.starts().len() as f64;
        assert!((n - 10_000.0).abs() < 400.0, "{n}");
        let t0 = p.starts()[5];
        assert_eq!(p.value(t0).abs(), 2.0);
        assert_eq!(p.value(t0 + 0.999e-3).abs(), 2.0);
        if p.starts()[6] > t0 + 1e-3 && p.starts()[4] < t0 - 1e-3 {
            assert_eq!(p.value(t0 + 1.0001e-3), 0.0);
            assert_eq!(p.value(t0 - 1e-9), 0.0);
        }
        // both signs occur, about equally
        let pos = (0..p.starts().len()).filter(|i| p.signs[*i] > 0.0).count() as f64;
        assert!((pos / n - 0.5).abs() < 0.03);
    }
}
