//! The causal Savitzky–Golay differentiator: at every sample, the least-squares polynomial
//! through the last N samples, and its slope at the newest sample (or `delay` samples back).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{filter_differentiator, whole_in, LinearFilter, Realisation, MAX_TAPS};
use crate::error::{broken, check, first, ParamError};

/// Savitzky–Golay FIR parameters (a baseline, not in the paper).
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `window` | s | 0.065 | > 0; N = round(window/Ts) + 1 taps from order + 1 to 8192 |
/// | `order` | – | 3 | whole number 1–5 |
/// | `delay` | samples | 0 | whole number, 0 ≤ delay < N |
///
/// `window` is a duration so that a design carries over between sample rates (651 taps at
/// 10 kHz for the default); `delay` moves the evaluation point back into the window, which
/// trades latency for noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SavgolParams {
    /// Window length in s (the span of the N samples fitted).
    pub window: f64,
    /// Polynomial order.
    pub order: f64,
    /// Evaluation point, in samples before the newest.
    #[serde(default)]
    pub delay: f64,
}

impl SavgolParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] =
        &[("window", "s"), ("delay", "samples")];

    /// The bundled default: a cubic over 65 ms (651 taps at 10 kHz), at the newest sample.
    pub const DEFAULT: SavgolParams = SavgolParams {
        window: 0.065,
        order: 3.0,
        delay: 0.0,
    };

    /// Its number of taps at sample period `ts`.
    pub fn taps(&self, ts: f64) -> f64 {
        (self.window / ts).round() + 1.0
    }
}

/// A designed Savitzky–Golay differentiator (A. Savitzky, M. J. E. Golay, "Smoothing and
/// differentiation of data by simplified least squares procedures", Anal. Chem. 36(8),
/// 1964): with the last N samples at positions τ = 0, −1, …, −(N−1) (newest first), the
/// polynomial p of the given order that fits them in least squares gives
///
/// ```text
/// estimate = p'(−delay)/Ts,  tracked = p(−delay)
/// ```
///
/// a linear combination of the samples: taps from the QR factorisation of the (scaled)
/// Vandermonde matrix, `h = Q·R⁻ᵀ·ℓ` for the functional ℓ.
///
/// ```
/// use sim::{Savgol, SavgolParams};
/// let d = Savgol::new(SavgolParams::DEFAULT, 1e-4).unwrap();
/// assert_eq!(d.filter().size(), 651);
/// assert!(Savgol::new(SavgolParams { order: 2.5, ..SavgolParams::DEFAULT }, 1e-4).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Savgol {
    params: SavgolParams,
    filter: LinearFilter,
}

impl Savgol {
    /// Every rule `p` breaks at sample period `ts` (all of them).
    pub fn problems(p: &SavgolParams, ts: f64) -> Vec<ParamError> {
        let taps = p.taps(ts);
        let mut out = broken([
            check("window", p.window, p.window > 0.0, "must be > 0 s"),
            check(
                "order",
                p.order,
                whole_in(p.order, 1.0, 5.0),
                "must be a whole number from 1 to 5",
            ),
            check(
                "delay",
                p.delay,
                whole_in(p.delay, 0.0, f64::MAX),
                "must be a whole number ≥ 0 (samples)",
            ),
        ]);
        if out.is_empty() {
            out.extend(broken([
                check(
                    "window",
                    p.window,
                    taps >= p.order + 1.0 && taps <= MAX_TAPS as f64,
                    "must give N = round(window/Ts) + 1 taps from order + 1 to 8192",
                ),
                check(
                    "delay",
                    p.delay,
                    p.delay < taps,
                    "must be less than the number of taps N = round(window/Ts) + 1",
                ),
            ]));
        }
        out
    }

    /// Validate and design for sample period `ts`.
    pub fn new(p: SavgolParams, ts: f64) -> Result<Self, ParamError> {
        first(Self::problems(&p, ts))?;
        let (estimate, tracked) = taps(p.taps(ts) as usize, p.order as usize, p.delay, ts);
        Ok(Self {
            params: p,
            filter: LinearFilter {
                realisation: Realisation::Fir { estimate, tracked },
                ts,
                latency_samples: p.delay,
            },
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> SavgolParams {
        self.params
    }
}

/// The derivative and smoothing taps (newest sample first) of an order-`order` fit over
/// `n` samples, evaluated `delay` samples before the newest, at period `ts`.
fn taps(n: usize, order: usize, delay: f64, ts: f64) -> (Vec<f64>, Vec<f64>) {
    // positions τ_j = −j scaled to u ∈ [−1, 1] for a well-conditioned basis
    let c = (n as f64 - 1.0) / 2.0;
    let s = c.max(1.0);
    let u = |tau: f64| (tau + c) / s;
    let v = DMatrix::from_fn(n, order + 1, |j, m| u(-(j as f64)).powi(m as i32));
    let at = u(-delay);
    // d/dτ = (1/s)·d/du; per second: another 1/Ts
    let slope = DVector::from_fn(order + 1, |m, _| {
        if m == 0 {
            0.0
        } else {
            m as f64 * at.powi(m as i32 - 1) / (s * ts)
        }
    });
    let value = DVector::from_fn(order + 1, |m, _| at.powi(m as i32));
    let qr = v.qr();
    let (q, r) = (qr.q(), qr.r());
    let rt = r.transpose();
    let apply = |l: &DVector<f64>| {
        let y = rt
            .solve_lower_triangular(l)
            .expect("the Vandermonde matrix of distinct positions has full rank");
        (&q * y).iter().copied().collect::<Vec<f64>>()
    };
    (apply(&slope), apply(&value))
}

filter_differentiator!(
    Savgol,
    "Savitzky–Golay",
    "A. Savitzky, M. J. E. Golay, \"Smoothing and differentiation of data by simplified least \
     squares procedures\", Anal. Chem. 36(8), 1627–1639, 1964 (causal form: the fit's slope at \
     the newest sample; baseline, not in the paper)"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::filters::tests::{
        outputs, response_is_the_impulse_responses_transform,
    };

    /// Polynomial exactness: on samples of a polynomial of the fit's order, the estimate is
    /// the polynomial's derivative at the evaluation point, to 1e-9, for every order, a few
    /// window lengths and delays.
    #[test]
    fn the_derivative_of_a_polynomial_of_its_order_is_exact() {
        let ts = 1e-3;
        for order in 1..=5 {
            for (window, delay) in [(0.01, 0.0), (0.05, 0.0), (0.05, 7.0), (0.2, 100.0)] {
                let p = SavgolParams {
                    window,
                    order: order as f64,
                    delay,
                };
                let d = Savgol::new(p, ts).unwrap();
                // a polynomial of degree `order` in t with O(1) coefficients
                let coef: Vec<f64> = (0..=order).map(|i| 0.7 - 0.3 * i as f64).collect();
                let poly = |t: f64| coef.iter().rev().fold(0.0, |a, c| a * t + c);
                let slope = |t: f64| {
                    coef.iter()
                        .enumerate()
                        .skip(1)
                        .map(|(i, c)| i as f64 * c * t.powi(i as i32 - 1))
                        .sum::<f64>()
                };
                let r: Vec<f64> = (0..600).map(|k| poly(k as f64 * ts)).collect();
                let out = outputs(&d, &r);
                let n = d.filter().size();
                for k in [n + 5, 400, 599] {
                    let t = (k as f64 - delay) * ts;
                    let (trk, est) = out[k];
                    assert!(
                        (est - slope(t)).abs() <= 1e-9 * slope(t).abs().max(1.0),
                        "order {order}, window {window}, delay {delay}, k {k}: {est} vs {}",
                        slope(t)
                    );
                    assert!((trk - poly(t)).abs() <= 1e-9 * poly(t).abs().max(1.0));
                }
            }
        }
    }

    /// The classic 5-point quadratic's endpoint slope (Savitzky–Golay's tables, the
    /// derivative at the last point of a quadratic fit): (54, −13, −40, −27, 26)/70 from
    /// the newest sample back, here in 1/s at Ts = 1.
    #[test]
    fn the_five_point_quadratic_has_the_tabulated_endpoint_taps() {
        let d = Savgol::new(
            SavgolParams {
                window: 4.0,
                order: 2.0,
                delay: 0.0,
            },
            1.0,
        )
        .unwrap();
        let Realisation::Fir { estimate, .. } = &d.filter().realisation else {
            unreachable!()
        };
        let want = [54.0, -13.0, -40.0, -27.0, 26.0].map(|v| v / 70.0);
        for (got, want) in estimate.iter().zip(want) {
            assert!((got - want).abs() < 1e-13, "{estimate:?}");
        }
    }

    #[test]
    fn its_response_is_its_impulse_responses_transform() {
        let d = Savgol::new(SavgolParams::DEFAULT, 1e-4).unwrap();
        response_is_the_impulse_responses_transform(&d, d.filter(), 651, 1e-9);
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = SavgolParams::DEFAULT;
        let ts = 1e-4;
        for (name, q) in [
            ("window", SavgolParams { window: 0.0, ..p }),
            ("window", SavgolParams { window: 1.0, ..p }), // 10 001 taps
            ("window", SavgolParams { window: 2e-4, ..p }), // 3 taps for a cubic
            ("order", SavgolParams { order: 0.0, ..p }),
            ("order", SavgolParams { order: 6.0, ..p }),
            ("order", SavgolParams { order: 2.5, ..p }),
            ("delay", SavgolParams { delay: -1.0, ..p }),
            ("delay", SavgolParams { delay: 651.0, ..p }),
            (
                "delay",
                SavgolParams {
                    delay: f64::NAN,
                    ..p
                },
            ),
        ] {
            assert_eq!(Savgol::new(q, ts).unwrap_err().name, name, "{q:?}");
        }
        // every broken rule at once
        let all = Savgol::problems(
            &SavgolParams {
                window: -1.0,
                order: 9.0,
                delay: 0.5,
            },
            ts,
        );
        assert_eq!(all.len(), 3);
    }
}
