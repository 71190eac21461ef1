//! The lag/noise split of a method's error, for the trade-off a designer picks from:
//!
//! ```text
//! lag   = mean over the window of (truth − estimate on the clean input)²
//! noise = mean over the window of (estimate on the noisy input − estimate on the clean input)²
//! ```
//!
//! the clean input being the scenario's signal without its noise or quantiser. For a linear
//! method the second is exactly the mean square of its response to the noise alone, and the
//! MSE on the noisy input is `lag + noise` plus a cross term that averages out for noise
//! independent of the signal; for a nonlinear one it is what the noise adds to the estimate
//! at this signal, which is the honest figure (its response to noise alone, at a zero signal,
//! would be another operating point).

use crate::error::SimError;
use crate::input::InputGrid;
use crate::metrics::{Accumulator, MetricWindow, Metrics};
use crate::run::{Observer, Sample};
use crate::scenario::Method;

/// A run's error split into what the lag costs and what the noise costs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LagNoise {
    /// Mean square error on the clean input.
    pub lag: f64,
    /// Mean square of the estimate's change when the noise is added.
    pub noise: f64,
}

/// A method's run on the clean input: its estimate at every sample and its lag error.
#[derive(Debug, Clone, PartialEq)]
pub struct CleanRun {
    estimates: Vec<f64>,
    /// The lag error (mean square error over the window on the clean input).
    pub lag: f64,
}

/// The clean run of `m` (once per parameter set: it does not depend on the noise seed).
pub fn clean_run(
    m: &Method,
    clean: &InputGrid,
    window: MetricWindow,
) -> Result<CleanRun, SimError> {
    let eps = 1e-9 * clean.step();
    struct Clean {
        estimates: Vec<f64>,
        window: MetricWindow,
        eps: f64,
        sum: f64,
        n: usize,
    }
    impl Observer for Clean {
        fn observe(&mut self, s: &Sample) {
            self.estimates.push(s.estimate);
            if self.window.contains(s.t, self.eps) {
                self.sum += s.error() * s.error();
                self.n += 1;
            }
        }
    }
    let mut c = Clean {
        estimates: Vec::with_capacity(clean.steps()),
        window,
        eps,
        sum: 0.0,
        n: 0,
    };
    m.run(clean, &mut c)?;
    Ok(CleanRun {
        lag: c.sum / c.n.max(1) as f64,
        estimates: c.estimates,
    })
}

/// One run of `m` on `noisy` (the same times as `clean`'s): its indices, exactly as
/// [`Method::evaluate`] gives them (the same accumulator sees the same samples), and the split
/// against the clean run.
pub fn noisy_run(
    m: &Method,
    noisy: &InputGrid,
    window: MetricWindow,
    clean: &CleanRun,
) -> Result<(Metrics, LagNoise), SimError> {
    struct Noisy<'a> {
        acc: Accumulator,
        clean: &'a [f64],
        window: MetricWindow,
        eps: f64,
        sum: f64,
        n: usize,
    }
    impl Observer for Noisy<'_> {
        fn observe(&mut self, s: &Sample) {
            self.acc.observe(s);
            if self.window.contains(s.t, self.eps) {
                // grids of one scenario have the same samples; NaN (a failed cost) if not
                let d = s.estimate - self.clean.get(s.k).copied().unwrap_or(f64::NAN);
                self.sum += d * d;
                self.n += 1;
            }
        }
    }
    debug_assert_eq!(
        clean.estimates.len(),
        noisy.steps(),
        "grids of one scenario"
    );
    let mut n = Noisy {
        acc: Accumulator::new(window, noisy.step()),
        clean: &clean.estimates,
        window,
        eps: 1e-9 * noisy.step(),
        sum: 0.0,
        n: 0,
    };
    m.run(noisy, &mut n)?;
    let split = LagNoise {
        lag: clean.lag,
        noise: n.sum / n.n.max(1) as f64,
    };
    Ok((n.acc.finish(), split))
}

/// The split of `m` on `noisy` against `clean` (the same times, the clean input), over the
/// window: the clean run, then the noisy one.
pub fn lag_and_noise(
    m: &Method,
    clean: &InputGrid,
    noisy: &InputGrid,
    window: MetricWindow,
) -> Result<LagNoise, SimError> {
    let c = clean_run(m, clean, window)?;
    Ok(noisy_run(m, noisy, window, &c)?.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::ScenarioSpec;

    /// For a linear method the split is exact superposition: the noise part equals the
    /// mean square of the response to the noise alone (the same method on a zero signal),
    /// the lag part the MSE on the clean input, and the two add up to the noisy MSE within
    /// the cross term; for a slow filter the lag dominates, for a fast one the noise.
    #[test]
    fn for_a_linear_method_the_split_is_superposition() {
        let spec = |wn: f64, amplitude: f64| -> ScenarioSpec {
            serde_json::from_str(&format!(
                r#"{{ "name": "t", "signal": {{ "kind": "sine", "amplitude": {amplitude}, "frequency": 1 }},
                    "noise": [{{ "kind": "band_limited", "rms": 0.01, "f_low": 0, "f_high": 400, "lines": 400 }}],
                    "mode": {{ "kind": "sampled", "ts": 0.001 }}, "horizon": 2.0,
                    "metrics": {{ "start": 0.5 }},
                    "methods": [{{ "method": {{ "kind": "linear_td", "wn": {wn}, "zeta": 0.7 }} }}] }}"#
            ))
            .unwrap()
        };
        let mut seen = Vec::new();
        for wn in [20.0, 300.0] {
            let s = spec(wn, 1.0).validate().unwrap();
            let m = &s.methods[0].method;
            let clean = s.clean_grid();
            let noisy = s.grid(0);
            let split = lag_and_noise(m, &clean, &noisy, s.window).unwrap();
            // the response to the noise alone: the same scenario with a zero-amplitude sine
            let z = spec(wn, 0.0).validate().unwrap();
            let alone = z.methods[0]
                .method
                .evaluate(&z.grid(0), z.window)
                .unwrap()
                .mse;
            assert!(
                (split.noise - alone).abs() <= 1e-12 * alone,
                "ωn {wn}: noise part {} vs noise alone {alone}",
                split.noise
            );
            let lag = m.evaluate(&clean, s.window).unwrap().mse;
            assert_eq!(split.lag, lag);
            // the one noisy run gives the indices evaluate gives, bit for bit
            let c = clean_run(m, &clean, s.window).unwrap();
            let (metrics, again) = noisy_run(m, &noisy, s.window, &c).unwrap();
            assert_eq!(metrics, m.evaluate(&noisy, s.window).unwrap());
            assert_eq!(again, split);
            let total = m.evaluate(&noisy, s.window).unwrap().mse;
            assert!(
                (total - split.lag - split.noise).abs() < 0.2 * total,
                "{total} vs {split:?}"
            );
            seen.push(split);
        }
        assert!(
            seen[0].lag > seen[1].lag && seen[0].noise < seen[1].noise,
            "{seen:?}"
        );
    }
}
