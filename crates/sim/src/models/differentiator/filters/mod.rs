//! Discrete-time linear baselines: the strongest simple alternatives a designer would try
//! before a nonlinear differentiator. Each is designed for one sample period `Ts` and runs
//! only in sampled-data mode:
//!
//! - [`Savgol`]: the causal least-squares polynomial FIR (Savitzky–Golay at the newest
//!   sample, or `delay` samples back);
//! - [`Butterworth`]: a Butterworth low-pass (bilinear, pre-warped) and a backward difference;
//! - [`Kalman`]: the steady-state Kalman filter of a constant-velocity or
//!   constant-acceleration model (the α-β and α-β-γ trackers).
//!
//! A design is a [`Realisation`]: FIR taps, or a small state-space system. Both are stepped
//! by [`LinearFilter::advance`] and give their closed-form frequency response from the same
//! numbers ([`LinearFilter::response`]).
//!
//! **Timing.** Like every method here, a filter's estimate seen at `t_k` is what it holds
//! after the samples before `t_k`: the filter output `y_{k−1}`, computed from
//! `r_0 … r_{k−1}`. Each method gets the same information (an ODE method's state at `t_k`
//! comes from `r_{k−1}` held over the last sample), so the comparison is fair; a filter's
//! own `delay` (the Savitzky–Golay evaluation point) is its stated latency on top of that.

mod butterworth;
mod kalman;
mod savgol;

pub use butterworth::{Butterworth, ButterworthParams, MIN_CUTOFF_TS};
pub use kalman::{Kalman, KalmanParams};
pub use savgol::{Savgol, SavgolParams};

use nalgebra::{Complex, DMatrix, DVector};

/// The longest FIR a design may ask for (taps): a run costs taps multiply-adds per sample.
pub const MAX_TAPS: usize = 8192;

/// A filter's running state: its delay line (FIR) or state vector (state space), and its
/// two outputs at the last sample it took.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterState {
    /// FIR: the last taps inputs, twice over (so the window is one contiguous slice);
    /// state space: the state vector.
    w: Vec<f64>,
    /// FIR: where the newest input sits in the first half of `w`.
    head: usize,
    /// The tracked signal after the last sample.
    tracked: f64,
    /// The derivative estimate after the last sample.
    estimate: f64,
}

impl super::State for FilterState {
    #[inline]
    fn first(&self) -> f64 {
        self.tracked
    }
    #[inline]
    fn second(&self) -> f64 {
        self.estimate
    }
    #[inline]
    fn within(&self, limit: f64) -> bool {
        // the outputs are what can grow (the designs are stable; the inputs are finite)
        self.tracked.abs() < limit && self.estimate.abs() < limit
    }
}

/// How a design is realised.
#[derive(Debug, Clone, PartialEq)]
pub enum Realisation {
    /// `y_k = Σ_j h_j·r_{k−j}`, `j = 0 … N−1`, for the estimate and the tracked signal.
    Fir {
        /// Derivative taps `h_j` (newest sample first), in 1/s.
        estimate: Vec<f64>,
        /// Smoothing taps (newest sample first).
        tracked: Vec<f64>,
    },
    /// `w_{k+1} = A·w_k + B·r_k`, `est_k = Ce·w_k + De·r_k`, `trk_k = Cp·w_k + Dp·r_k`.
    StateSpace(StateSpace),
}

/// A small discrete state-space system with two outputs (order ≤ 5 here).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// `A`, row-major, n×n.
    pub a: Vec<f64>,
    /// `B`.
    pub b: Vec<f64>,
    /// Read-out of the estimate.
    pub ce: Vec<f64>,
    /// Feed-through of the estimate.
    pub de: f64,
    /// Read-out of the tracked signal.
    pub cp: Vec<f64>,
    /// Feed-through of the tracked signal.
    pub dp: f64,
}

impl StateSpace {
    /// Its order n.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// The largest |eigenvalue| of `A`: below 1 for a stable design.
    pub fn spectral_radius(&self) -> f64 {
        let n = self.order();
        DMatrix::from_row_slice(n, n, &self.a)
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// `C·(zI − A)⁻¹·B + D` for the estimate (`tracked = false`) or the tracked signal.
    fn at(&self, z: Complex<f64>, tracked: bool) -> Complex<f64> {
        let n = self.order();
        let a = DMatrix::from_row_slice(n, n, &self.a).map(|v| Complex::new(v, 0.0));
        let m = DMatrix::<Complex<f64>>::identity(n, n) * z - a;
        let b = DVector::from_iterator(n, self.b.iter().map(|v| Complex::new(*v, 0.0)));
        let x = m.lu().solve(&b).unwrap_or_else(|| DVector::zeros(n));
        let (c, d) = if tracked {
            (&self.cp, self.dp)
        } else {
            (&self.ce, self.de)
        };
        c.iter()
            .zip(x.iter())
            .map(|(c, x)| x * *c)
            .sum::<Complex<f64>>()
            + d
    }
}

/// A designed discrete-time filter: its realisation, the sample period it was designed
/// for, and its stated latency.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFilter {
    /// The design.
    pub realisation: Realisation,
    /// The sample period it was designed for, in s.
    pub ts: f64,
    /// The latency its design states, in samples (the Savitzky–Golay delay; 0 otherwise).
    pub latency_samples: f64,
}

impl LinearFilter {
    /// The state before the first sample: everything at 0.
    pub fn initial_state(&self) -> FilterState {
        let w = match &self.realisation {
            Realisation::Fir { estimate, .. } => vec![0.0; 2 * estimate.len()],
            Realisation::StateSpace(s) => vec![0.0; s.order()],
        };
        FilterState {
            w,
            head: 0,
            tracked: 0.0,
            estimate: 0.0,
        }
    }

    /// Take sample `r`: the outputs at this sample, then the state for the next.
    #[inline]
    pub fn advance(&self, x: &mut FilterState, r: f64) {
        match &self.realisation {
            Realisation::Fir { estimate, tracked } => {
                let n = estimate.len();
                x.head = if x.head == 0 { n - 1 } else { x.head - 1 };
                x.w[x.head] = r;
                x.w[x.head + n] = r;
                // the window newest first: w[head], w[head + 1], … (contiguous)
                let window = &x.w[x.head..x.head + n];
                x.estimate = dot(estimate, window);
                x.tracked = dot(tracked, window);
            }
            Realisation::StateSpace(s) => {
                let n = s.order();
                x.estimate = dot(&s.ce, &x.w) + s.de * r;
                x.tracked = dot(&s.cp, &x.w) + s.dp * r;
                let mut next = [0.0; 8];
                for (i, v) in next.iter_mut().enumerate().take(n) {
                    *v = dot(&s.a[i * n..(i + 1) * n], &x.w) + s.b[i] * r;
                }
                x.w.copy_from_slice(&next[..n]);
            }
        }
    }

    /// The filter's own transfer function from `r` to the estimate (or the tracked signal)
    /// at `z`, with `y_k` computed from `r_0 … r_k`.
    pub fn filter_response(&self, z: Complex<f64>, tracked: bool) -> Complex<f64> {
        match &self.realisation {
            Realisation::Fir {
                estimate,
                tracked: smooth,
            } => {
                let taps = if tracked { smooth } else { estimate };
                let zinv = z.inv();
                // Horner in z⁻¹ from the oldest tap
                taps.iter()
                    .rev()
                    .fold(Complex::new(0.0, 0.0), |acc, h| acc * zinv + *h)
            }
            Realisation::StateSpace(s) => s.at(z, tracked),
        }
    }

    /// `D(ω)`: the estimate seen at the sample times over the true derivative of
    /// `e^{jωt}`, i.e. `z⁻¹·H(z)/(jω)` at `z = e^{jωTs}` (the one-sample hold every
    /// method's estimate has; see the module's note), as (re, im).
    pub fn response(&self, omega: f64) -> (f64, f64) {
        let z = Complex::from_polar(1.0, omega * self.ts);
        let d = self.filter_response(z, false) / z / Complex::new(0.0, omega);
        (d.re, d.im)
    }

    /// The transfer function from the input to the estimate seen at the sample times,
    /// `z⁻¹·H(z)` (the one-sample hold, as [`LinearFilter::response`]), as `(num, den)` in z,
    /// highest power first, for python-control's or MATLAB's `tf(num, den, ts)`. An FIR's is
    /// its taps over `z^N`; a state-space design's comes from the Faddeev–LeVerrier recursion
    /// (det(zI − A) and adj(zI − A)). The polynomial form is for loading into those tools: a
    /// design with poles crowding z = 1 is evaluated more accurately from its realisation
    /// (as `response` does) than from these coefficients.
    pub fn transfer_function(&self) -> (Vec<f64>, Vec<f64>) {
        match &self.realisation {
            Realisation::Fir { estimate, .. } => {
                let mut den = vec![0.0; estimate.len() + 1];
                den[0] = 1.0;
                (estimate.clone(), den)
            }
            Realisation::StateSpace(s) => {
                let n = s.order();
                let a = DMatrix::from_row_slice(n, n, &s.a);
                let b = DVector::from_column_slice(&s.b);
                let c = DVector::from_column_slice(&s.ce);
                // coefficients of det(zI − A), highest power first: p[0] = 1
                let mut p = vec![1.0];
                // C·M_k·B for adj(zI − A) = Σ_{k=1..n} M_k z^{n−k}
                let mut cmb = Vec::with_capacity(n);
                let mut m = DMatrix::<f64>::zeros(n, n);
                let eye = DMatrix::<f64>::identity(n, n);
                for k in 1..=n {
                    m = &a * &m + &eye * p[k - 1];
                    cmb.push(c.dot(&(&m * &b)));
                    p.push(-(&a * &m).trace() / k as f64);
                }
                // num = Σ_k cmb_k z^{n−k} + D·det: degree n, highest power first
                let mut num: Vec<f64> = p.iter().map(|v| v * s.de).collect();
                for (k, v) in cmb.iter().enumerate() {
                    num[k + 1] += v;
                }
                // the hold: one more power of z in the denominator
                let mut den = p;
                den.push(0.0);
                (num, den)
            }
        }
    }

    /// Whether the design is stable (an FIR always is).
    pub fn is_stable(&self) -> bool {
        match &self.realisation {
            Realisation::Fir { .. } => true,
            Realisation::StateSpace(s) => s.spectral_radius() < 1.0,
        }
    }

    /// How long its response to a start takes to die out, in s: an FIR's window, a
    /// state-space design's time for its slowest mode to fall to 1e-9.
    pub fn settle_time(&self) -> f64 {
        match &self.realisation {
            Realisation::Fir { estimate, .. } => estimate.len() as f64 * self.ts,
            Realisation::StateSpace(s) => {
                let rho = s.spectral_radius().clamp(1e-300, 1.0 - 1e-15);
                (1e-9_f64.ln() / rho.ln()).ceil() * self.ts
            }
        }
    }

    /// Its taps (FIR) or state order, for reports.
    pub fn size(&self) -> usize {
        match &self.realisation {
            Realisation::Fir { estimate, .. } => estimate.len(),
            Realisation::StateSpace(s) => s.order(),
        }
    }

    /// The run must be at the design's sample period.
    pub(crate) fn check_step(&self, what: &'static str, h: f64) -> Result<(), crate::SimError> {
        if (h - self.ts).abs() <= 1e-12 * self.ts {
            Ok(())
        } else {
            Err(crate::SimError::WrongStep {
                what,
                designed: self.ts,
                got: h,
            })
        }
    }
}

/// `Σ a_i·b_i`, left to right (the order the exported code repeats).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |acc, (a, b)| acc + a * b)
}

/// The [`super::Differentiator`] impl of a filter type holding a `filter: LinearFilter`.
macro_rules! filter_differentiator {
    ($ty:ty, $name:literal, $source:literal) => {
        impl $crate::differentiator::Differentiator for $ty {
            const NAME: &'static str = $name;
            const PROVENANCE: $crate::differentiator::Provenance =
                $crate::differentiator::Provenance {
                    source: $source,
                    approximation: None,
                };
            const DISCRETE: bool = true;

            type State = $crate::differentiator::filters::FilterState;

            fn initial_state(&self) -> Self::State {
                self.filter.initial_state()
            }

            /// The filter's update with the sample at `t` (the scheme does not apply).
            #[inline]
            fn advance(
                &self,
                _scheme: $crate::integrate::Scheme,
                _t: f64,
                x: &mut Self::State,
                _h: f64,
                u: $crate::integrate::StageInputs<f64>,
            ) {
                self.filter.advance(x, u.start);
            }

            fn check_step(&self, h: f64) -> Result<(), $crate::SimError> {
                self.filter.check_step($name, h)
            }
        }

        impl $ty {
            /// The designed filter.
            pub fn filter(&self) -> &$crate::differentiator::filters::LinearFilter {
                &self.filter
            }
        }
    };
}
pub(crate) use filter_differentiator;

/// Whether `v` is a whole number in `lo..=hi`.
pub(crate) fn whole_in(v: f64, lo: f64, hi: f64) -> bool {
    v.fract() == 0.0 && (lo..=hi).contains(&v)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::differentiator::{Differentiator, State};
    use crate::integrate::{Scheme, StageInputs};

    /// A filter runs at the sample period it was designed for and refuses any other step,
    /// naming both.
    #[test]
    fn a_filter_refuses_a_step_it_was_not_designed_for() {
        let d = crate::Savgol::new(crate::SavgolParams::DEFAULT, 1e-4).unwrap();
        let signal = crate::signal::Signal::Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
        };
        let clean = crate::measurement::Measurement::clean();
        let at = |h: f64| crate::InputGrid::sample_held(&signal, &clean, Scheme::Rk4, h, 0.0, 100);
        assert!(crate::run::run(&d, &at(1e-4), &mut Vec::new()).is_ok());
        let e = crate::run::run(&d, &at(2e-4), &mut Vec::new()).unwrap_err();
        assert_eq!(
            e,
            crate::SimError::WrongStep {
                what: "Savitzky–Golay",
                designed: 1e-4,
                got: 2e-4
            }
        );
        assert!(e.to_string().contains("sampled-data mode at its own Ts"));
    }

    /// The transfer function's polynomials give the closed-form response: num/den at
    /// z = e^{jω} equals z⁻¹·H(z) from the realisation, for each kind of design.
    #[test]
    fn the_transfer_function_is_the_response() {
        let ts = 1e-3;
        let designs = [
            crate::Savgol::new(
                crate::SavgolParams {
                    window: 0.02,
                    order: 3.0,
                    delay: 1.0,
                },
                ts,
            )
            .unwrap()
            .filter()
            .clone(),
            crate::Butterworth::new(
                crate::ButterworthParams {
                    order: 3.0,
                    cutoff: 40.0,
                },
                ts,
            )
            .unwrap()
            .filter()
            .clone(),
            crate::Kalman::new(crate::KalmanParams::DEFAULT, ts)
                .unwrap()
                .filter()
                .clone(),
        ];
        for f in &designs {
            let (num, den) = f.transfer_function();
            assert_eq!(den[0], 1.0);
            let poly = |c: &[f64], z: Complex<f64>| {
                c.iter().fold(Complex::new(0.0, 0.0), |acc, v| acc * z + *v)
            };
            for frac in [0.01, 0.1, 0.3, 0.45] {
                let z = Complex::from_polar(1.0, std::f64::consts::TAU * frac);
                let tf = poly(&num, z) / poly(&den, z);
                let want = f.filter_response(z, false) / z;
                assert!(
                    (tf - want).norm() <= 1e-8 * want.norm().max(1.0),
                    "{frac}: {tf} vs {want}"
                );
            }
        }
    }

    /// Run `d` on the samples `r`, returning (tracked, estimate) after each.
    pub fn outputs<D: Differentiator>(d: &D, r: &[f64]) -> Vec<(f64, f64)> {
        let mut x = d.initial_state();
        r.iter()
            .map(|&v| {
                d.advance(Scheme::Rk4, 0.0, &mut x, 0.0, StageInputs::held(v));
                (x.first(), x.second())
            })
            .collect()
    }

    /// The closed-form response is the filter's impulse response transformed: the DTFT
    /// of the first samples of the response to a unit impulse, for the estimate and the
    /// tracked signal, at a few frequencies up to Nyquist.
    pub fn response_is_the_impulse_responses_transform<D: Differentiator>(
        d: &D,
        f: &LinearFilter,
        samples: usize,
        tol: f64,
    ) {
        let mut r = vec![0.0; samples];
        r[0] = 1.0;
        let out = outputs(d, &r);
        for frac in [0.001, 0.01, 0.05, 0.2, 0.45] {
            let w = std::f64::consts::TAU * frac; // rad/sample
            for tracked in [false, true] {
                let dtft: Complex<f64> = out
                    .iter()
                    .enumerate()
                    .map(|(k, o)| {
                        let y = if tracked { o.0 } else { o.1 };
                        Complex::from_polar(y, -w * k as f64)
                    })
                    .sum();
                let closed = f.filter_response(Complex::from_polar(1.0, w), tracked);
                let err = (dtft - closed).norm();
                assert!(
                    err <= tol * closed.norm().max(1.0),
                    "{} at {frac}·fs (tracked {tracked}): impulse {dtft} vs closed form {closed}",
                    D::NAME
                );
            }
        }
    }
}
