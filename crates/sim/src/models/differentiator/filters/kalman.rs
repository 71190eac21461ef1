//! The steady-state Kalman filter of a constant-velocity (α-β) or constant-acceleration
//! (α-β-γ) model, parameterised by the ratio of process to measurement noise.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{filter_differentiator, whole_in, LinearFilter, Realisation, StateSpace};
use crate::error::{broken, check, first, ParamError};

/// Steady-state Kalman parameters (a baseline, not in the paper).
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `states` | – | 3 | 2 (constant velocity, α-β) or 3 (constant acceleration, α-β-γ) |
/// | `q_over_r` | see below | 1e6 | 1e-30 ≤ q/r ≤ 1e30 |
///
/// `q_over_r` is σ_w²/σ_v²: σ_v the measurement noise's standard deviation, σ_w that of
/// the process noise, which is the acceleration held over each sample (2 states, units/s²)
/// or the change of acceleration over each sample (3 states, units/s²) — Bar-Shalom's
/// discrete white noise acceleration and Wiener process acceleration models. Larger is
/// faster and noisier; it is a ratio, so tune it on a log scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KalmanParams {
    /// Model order: 2 (position, velocity) or 3 (and acceleration).
    pub states: f64,
    /// Process over measurement noise variance.
    pub q_over_r: f64,
}

impl KalmanParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[];

    /// The bundled default: constant acceleration, q/r = 1e6.
    pub const DEFAULT: KalmanParams = KalmanParams {
        states: 3.0,
        q_over_r: 1e6,
    };
}

/// A designed steady-state Kalman filter (R. E. Kalman, "A new approach to linear
/// filtering and prediction problems", J. Basic Eng. 82, 1960; the α-β(-γ) tracker of
/// Y. Bar-Shalom, X. R. Li, T. Kirubarajan, *Estimation with Applications to Tracking and
/// Navigation*, 2001, §6.5): with `F` the model's transition over Ts, `G` its noise gain,
/// `H = [1 0 (0)]`, P the prediction covariance solving the Riccati equation
///
/// ```text
/// P = F·P·Fᵀ − F·P·Hᵀ·(H·P·Hᵀ + 1)⁻¹·H·P·Fᵀ + (q/r)·G·Gᵀ,   K = P·Hᵀ/(H·P·Hᵀ + 1)
/// x̂_{k|k} = x̂_{k|k−1} + K·(r_k − H·x̂_{k|k−1}),   x̂_{k+1|k} = F·x̂_{k|k}
/// tracked = x̂_{k|k}[0],  estimate = x̂_{k|k}[1]
/// ```
///
/// P is found by the structured doubling algorithm (quadratic convergence at any ratio).
///
/// ```
/// use sim::{Kalman, KalmanParams};
/// let k = Kalman::new(KalmanParams::DEFAULT, 1e-4).unwrap();
/// assert_eq!(k.gains().len(), 3);
/// assert!(Kalman::new(KalmanParams { states: 4.0, ..KalmanParams::DEFAULT }, 1e-4).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Kalman {
    params: KalmanParams,
    gains: Vec<f64>,
    filter: LinearFilter,
}

impl Kalman {
    /// Every rule `p` breaks (all of them).
    pub fn problems(p: &KalmanParams, _ts: f64) -> Vec<ParamError> {
        broken([
            check(
                "states",
                p.states,
                whole_in(p.states, 2.0, 3.0),
                "must be 2 (constant velocity) or 3 (constant acceleration)",
            ),
            check(
                "q_over_r",
                p.q_over_r,
                (1e-30..=1e30).contains(&p.q_over_r),
                "must satisfy 1e-30 ≤ q_over_r ≤ 1e30",
            ),
        ])
    }

    /// Validate and design for sample period `ts`.
    pub fn new(p: KalmanParams, ts: f64) -> Result<Self, ParamError> {
        first(Self::problems(&p, ts))?;
        let (f, g) = model(p.states as usize, ts);
        let q = &g * g.transpose() * p.q_over_r;
        let pr = riccati(&f, &q).ok_or(ParamError {
            name: "q_over_r",
            value: p.q_over_r,
            rule: "gives a Riccati equation the doubling algorithm does not solve in 100 \
                   iterations: try a ratio nearer 1",
        })?;
        let n = f.nrows();
        let s = pr[(0, 0)] + 1.0;
        let k: Vec<f64> = (0..n).map(|i| pr[(i, 0)] / s).collect();
        // I − K·H
        let mut ikh = DMatrix::<f64>::identity(n, n);
        for (i, ki) in k.iter().enumerate() {
            ikh[(i, 0)] -= ki;
        }
        let a = &f * &ikh;
        let kv = nalgebra::DVector::from_column_slice(&k);
        let b = &f * &kv;
        let ss = StateSpace {
            a: (0..n * n).map(|i| a[(i / n, i % n)]).collect(),
            b: b.iter().copied().collect(),
            ce: (0..n).map(|j| ikh[(1, j)]).collect(),
            de: k[1],
            cp: (0..n).map(|j| ikh[(0, j)]).collect(),
            dp: k[0],
        };
        Ok(Self {
            params: p,
            gains: k,
            filter: LinearFilter {
                realisation: Realisation::StateSpace(ss),
                ts,
                latency_samples: 0.0,
            },
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> KalmanParams {
        self.params
    }

    /// The steady-state gain K: `(α, β/Ts)` or `(α, β/Ts, γ/(2·Ts²))`.
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }
}

/// `F` and `G` of the `states`-state model at period `ts`.
fn model(states: usize, ts: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    if states == 2 {
        (
            DMatrix::from_row_slice(2, 2, &[1.0, ts, 0.0, 1.0]),
            DMatrix::from_column_slice(2, 1, &[ts * ts / 2.0, ts]),
        )
    } else {
        (
            DMatrix::from_row_slice(3, 3, &[1.0, ts, ts * ts / 2.0, 0.0, 1.0, ts, 0.0, 0.0, 1.0]),
            DMatrix::from_column_slice(3, 1, &[ts * ts / 2.0, ts, 1.0]),
        )
    }
}

/// The prediction covariance of the filter's Riccati equation with `H = e1ᵀ`, `R = 1`, by
/// the structured doubling algorithm (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, "A structure-
/// preserving doubling algorithm for continuous-time algebraic Riccati equations", Linear
/// Algebra Appl. 396, 2005, and its discrete form): the filter's equation is the control
/// one with `A = Fᵀ`, `B = Hᵀ`. `None` if it has not converged in 100 doublings.
fn riccati(f: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = f.nrows();
    let mut a = f.transpose();
    let mut g = DMatrix::<f64>::zeros(n, n);
    g[(0, 0)] = 1.0; // B·R⁻¹·Bᵀ
    let mut h = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    for _ in 0..100 {
        let w = (&eye + &g * &h).try_inverse()?;
        let a_next = &a * &w * &a;
        let g_next = &g + &a * &w * &g * a.transpose();
        let h_next = &h + a.transpose() * &h * &w * &a;
        let change = (&h_next - &h).norm();
        let done = change <= 1e-15 * h_next.norm();
        (a, g, h) = (a_next, g_next, h_next);
        if !h.iter().all(|v| v.is_finite()) {
            return None;
        }
        if done {
            // symmetric to rounding
            return Some((&h + h.transpose()) * 0.5);
        }
    }
    None
}

filter_differentiator!(
    Kalman,
    "Kalman (steady state)",
    "R. E. Kalman, \"A new approach to linear filtering and prediction problems\", J. Basic \
     Eng. 82, 35–45, 1960; steady-state α-β(-γ) form: Y. Bar-Shalom, X. R. Li, T. \
     Kirubarajan, Estimation with Applications to Tracking and Navigation, 2001, §6.5 \
     (baseline, not in the paper)"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::filters::tests::response_is_the_impulse_responses_transform;

    /// The α-β filter's gains in closed form (Kalata's tracking index, Bar-Shalom et al.
    /// eq. 6.5.3-11/12): λ = √(q/r)·Ts², α = −(λ² + 8λ − (λ + 4)·√(λ² + 8λ))/8,
    /// β = (λ² + 4λ − λ·√(λ² + 8λ))/4, K = (α, β/Ts), to 1e-9, over ten decades of λ.
    #[test]
    fn the_alpha_beta_gains_are_the_closed_form() {
        let ts = 1e-3;
        for q_over_r in [1e-2, 1.0, 1e3, 1e6, 1e9, 1e12, 1e14] {
            let k = Kalman::new(
                KalmanParams {
                    states: 2.0,
                    q_over_r,
                },
                ts,
            )
            .unwrap();
            let l = q_over_r.sqrt() * ts * ts;
            let root = (l * l + 8.0 * l).sqrt();
            let alpha = -(l * l + 8.0 * l - (l + 4.0) * root) / 8.0;
            let beta = (l * l + 4.0 * l - l * root) / 4.0;
            let g = k.gains();
            assert!(
                (g[0] - alpha).abs() <= 1e-9 * alpha,
                "q/r {q_over_r}: α {} vs {alpha}",
                g[0]
            );
            assert!(
                (g[1] * ts - beta).abs() <= 1e-9 * beta,
                "q/r {q_over_r}: β {} vs {beta}",
                g[1] * ts
            );
        }
    }

    /// The constant-acceleration design solves its Riccati equation: the residual of P is
    /// below 1e-9 of P, and the gain is P·Hᵀ/(H·P·Hᵀ + 1).
    #[test]
    fn the_alpha_beta_gamma_covariance_solves_the_riccati_equation() {
        let ts = 1e-4;
        for q_over_r in [1e-6, 1.0, 1e6, 1e12, 1e20] {
            let (f, g) = model(3, ts);
            let q = &g * g.transpose() * q_over_r;
            let p = riccati(&f, &q).unwrap();
            let s = p[(0, 0)] + 1.0;
            let ph = p.column(0).into_owned();
            let next = &f * (&p - &ph * ph.transpose() / s) * f.transpose() + &q;
            assert!(
                (&next - &p).norm() <= 1e-9 * p.norm(),
                "q/r {q_over_r}: residual {} of {}",
                (&next - &p).norm(),
                p.norm()
            );
            let k = Kalman::new(
                KalmanParams {
                    states: 3.0,
                    q_over_r,
                },
                ts,
            )
            .unwrap();
            for i in 0..3 {
                assert!((k.gains()[i] - p[(i, 0)] / s).abs() <= 1e-12 * k.gains()[i].abs());
            }
            assert!(k.filter().is_stable());
        }
    }

    #[test]
    fn its_response_is_its_impulse_responses_transform() {
        let k = Kalman::new(KalmanParams::DEFAULT, 1e-4).unwrap();
        response_is_the_impulse_responses_transform(&k, k.filter(), 40_000, 1e-9);
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = KalmanParams::DEFAULT;
        for (name, q) in [
            ("states", KalmanParams { states: 1.0, ..p }),
            ("states", KalmanParams { states: 2.5, ..p }),
            ("q_over_r", KalmanParams { q_over_r: 0.0, ..p }),
            (
                "q_over_r",
                KalmanParams {
                    q_over_r: 1e31,
                    ..p
                },
            ),
            (
                "q_over_r",
                KalmanParams {
                    q_over_r: f64::NAN,
                    ..p
                },
            ),
        ] {
            assert_eq!(Kalman::new(q, 1e-4).unwrap_err().name, name, "{q:?}");
        }
    }
}
