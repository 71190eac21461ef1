//! A Butterworth low-pass, designed by the bilinear transform with the cut-off
//! pre-warped, followed by a backward difference.

use serde::{Deserialize, Serialize};

use super::{filter_differentiator, whole_in, LinearFilter, Realisation, StateSpace};
use crate::error::{broken, check, first, ParamError};

/// Butterworth + difference parameters (a baseline, not in the paper).
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `order` | – | 2 | whole number 1–4 |
/// | `cutoff` | Hz | 20 | 1e-5/Ts ≤ cutoff < 0.49/Ts (below Nyquist) |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ButterworthParams {
    /// Order of the low-pass.
    pub order: f64,
    /// Cut-off (−3 dB) frequency in Hz.
    pub cutoff: f64,
}

impl ButterworthParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[("cutoff", "Hz")];

    /// The bundled default: second order, 20 Hz.
    pub const DEFAULT: ButterworthParams = ButterworthParams {
        order: 2.0,
        cutoff: 20.0,
    };
}

/// A designed Butterworth low-pass and backward difference (S. Butterworth, "On the theory
/// of filter amplifiers", Wireless Engineer 7, 1930; bilinear design as in Oppenheim &
/// Schafer, *Discrete-Time Signal Processing*, §7.1): with `K = tan(π·fc·Ts)`,
///
/// ```text
/// |L(e^{jωTs})|² = 1 / (1 + (tan(ωTs/2)/K)^{2n})      (the low-pass, y = L·r)
/// tracked = y_k,  estimate = (y_k − y_{k−1})/Ts
/// ```
///
/// realised as a cascade of second-order sections (one first-order section for an odd
/// order) in transposed direct form II, never as one high-order polynomial, whose roots a
/// low cut-off would make ill-conditioned. The sections and the difference are written as
/// one state-space system of order n + 1.
///
/// ```
/// use sim::{Butterworth, ButterworthParams};
/// assert!(Butterworth::new(ButterworthParams::DEFAULT, 1e-4).is_ok());
/// assert!(Butterworth::new(ButterworthParams { cutoff: 6000.0, ..ButterworthParams::DEFAULT }, 1e-4).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    params: ButterworthParams,
    filter: LinearFilter,
}

impl Butterworth {
    /// Every rule `p` breaks at sample period `ts` (all of them).
    pub fn problems(p: &ButterworthParams, ts: f64) -> Vec<ParamError> {
        broken([
            check(
                "order",
                p.order,
                whole_in(p.order, 1.0, 4.0),
                "must be a whole number from 1 to 4",
            ),
            check(
                "cutoff",
                p.cutoff,
                p.cutoff >= MIN_CUTOFF_TS / ts && p.cutoff < 0.49 / ts,
                "must satisfy 1e-5/Ts ≤ cutoff < 0.49/Ts Hz (below the Nyquist frequency; \
                 below 1e-5 of the sample rate, rounding the sections' coefficients costs more \
                 than 3e-7 of the DC gain)",
            ),
        ])
    }

    /// Validate and design for sample period `ts`.
    pub fn new(p: ButterworthParams, ts: f64) -> Result<Self, ParamError> {
        first(Self::problems(&p, ts))?;
        let filter = LinearFilter {
            realisation: Realisation::StateSpace(design(p.order as usize, p.cutoff, ts)),
            ts,
            latency_samples: 0.0,
        };
        if !filter.is_stable() {
            return Err(ParamError {
                name: "cutoff",
                value: p.cutoff,
                rule: "gives a design whose rounded coefficients put a pole on or outside the \
                       unit circle",
            });
        }
        Ok(Self { params: p, filter })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> ButterworthParams {
        self.params
    }
}

/// The least cut-off, as a fraction of the sample rate: K = tan(π·fc·Ts) ≥ 3.1e-5, so that
/// the ε/K² a direct-form section's DC gain keeps of rounding stays below 3e-7 (at 1e-4 of the
/// rate it would be 4.6 %: the design falls apart).
pub const MIN_CUTOFF_TS: f64 = 1e-5;

/// One section `(b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)` (b2 = a2 = 0 for first order).
struct Section {
    b: [f64; 3],
    a: [f64; 2],
    first_order: bool,
}

/// The sections of the order-`n` low-pass at `fc` Hz, period `ts`.
fn sections(n: usize, fc: f64, ts: f64) -> Vec<Section> {
    let k = (std::f64::consts::PI * fc * ts).tan();
    let k2 = k * k;
    let mut out = Vec::new();
    // analog pairs s² + q·s + 1, q = 2·sin((2i + 1)π/(2n)); then s → (z − 1)/(K·(z + 1))
    for i in 0..n / 2 {
        let q = 2.0 * ((2 * i + 1) as f64 * std::f64::consts::PI / (2 * n) as f64).sin();
        let a0 = 1.0 + q * k + k2;
        out.push(Section {
            b: [k2 / a0, 2.0 * k2 / a0, k2 / a0],
            a: [(2.0 * k2 - 2.0) / a0, (1.0 - q * k + k2) / a0],
            first_order: false,
        });
    }
    if n % 2 == 1 {
        let a0 = 1.0 + k;
        out.push(Section {
            b: [k / a0, k / a0, 0.0],
            a: [(k - 1.0) / a0, 0.0],
            first_order: true,
        });
    }
    out
}

/// The cascade and the difference as one state-space system: states `(s1, s2)` of each
/// section, then `y_{k−1}`. Rows are built by carrying each signal as (row over the
/// state, coefficient of r).
fn design(n: usize, fc: f64, ts: f64) -> StateSpace {
    let secs = sections(n, fc, ts);
    let order = 2 * (n / 2) + n % 2 + 1;
    let mut a = vec![0.0; order * order];
    let mut b = vec![0.0; order];
    // the signal entering the next section: (coefficients over the state, of r)
    let (mut cx, mut dx) = (vec![0.0; order], 1.0);
    let mut at = 0;
    let unit = |i: usize| {
        let mut v = vec![0.0; order];
        v[i] = 1.0;
        v
    };
    for s in &secs {
        let first_order = s.first_order;
        // y = b0·x + s1
        let s1 = unit(at);
        let cy: Vec<f64> = cx.iter().zip(&s1).map(|(c, e)| s.b[0] * c + e).collect();
        let dy = s.b[0] * dx;
        // s1' = b1·x − a1·y + s2 ;  s2' = b2·x − a2·y
        let s2 = if first_order {
            vec![0.0; order]
        } else {
            unit(at + 1)
        };
        for j in 0..order {
            a[at * order + j] = s.b[1] * cx[j] - s.a[0] * cy[j] + s2[j];
        }
        b[at] = s.b[1] * dx - s.a[0] * dy;
        if !first_order {
            for j in 0..order {
                a[(at + 1) * order + j] = s.b[2] * cx[j] - s.a[1] * cy[j];
            }
            b[at + 1] = s.b[2] * dx - s.a[1] * dy;
            at += 2;
        } else {
            at += 1;
        }
        (cx, dx) = (cy, dy);
    }
    // y_{k−1} is the last state: it becomes y_k
    let prev = order - 1;
    a[prev * order..(prev + 1) * order].copy_from_slice(&cx);
    b[prev] = dx;
    let ce: Vec<f64> = cx
        .iter()
        .enumerate()
        .map(|(j, c)| (c - if j == prev { 1.0 } else { 0.0 }) / ts)
        .collect();
    StateSpace {
        a,
        b,
        ce,
        de: dx / ts,
        cp: cx,
        dp: dx,
    }
}

filter_differentiator!(
    Butterworth,
    "Butterworth + difference",
    "S. Butterworth, \"On the theory of filter amplifiers\", Wireless Engineer 7, 536–541, \
     1930; bilinear transform with pre-warping (Oppenheim & Schafer, Discrete-Time Signal \
     Processing, §7.1), then a backward difference (baseline, not in the paper)"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::filters::tests::response_is_the_impulse_responses_transform;
    use nalgebra::Complex;

    /// The design is its bilinear closed form: |L|² = 1/(1 + (tan(ωTs/2)/K)^{2n}) to 1e-12
    /// (or, for a cut-off so low that K² < 4ε·1e12, to the ε/K² that rounding the section
    /// coefficients leaves near DC in any direct form: 4e-8 at fc = 0.5 Hz, 10 kHz), and the
    /// estimate the low-pass times (1 − z⁻¹)/Ts, for every order, from a cut-off far below
    /// the sample rate (poles crowding z = 1) to near Nyquist.
    #[test]
    fn the_design_matches_its_bilinear_closed_form() {
        let ts = 1e-4;
        for n in 1..=4 {
            for fc in [0.5, 20.0, 1000.0, 4000.0] {
                let d = Butterworth::new(
                    ButterworthParams {
                        order: n as f64,
                        cutoff: fc,
                    },
                    ts,
                )
                .unwrap();
                let f = d.filter();
                assert!(f.is_stable());
                let k = (std::f64::consts::PI * fc * ts).tan();
                for frac in [0.0, 1e-5, 1e-3, 0.01, 0.1, 0.3, 0.49] {
                    let w = std::f64::consts::TAU * frac;
                    let z = Complex::from_polar(1.0, w);
                    let l = f.filter_response(z, true);
                    let want = 1.0 / (1.0 + ((w / 2.0).tan() / k).powi(2 * n));
                    // a section's gain near DC is 1 + a1 + a2 ~ 4K², found by cancellation
                    // of O(1) coefficients: rounding of ε/K² relative, in any direct form
                    let tol = 1e-12_f64.max(4.0 * f64::EPSILON / (k * k));
                    assert!(
                        (l.norm_sqr() - want).abs() <= tol,
                        "n {n}, fc {fc}, {frac}·fs: |L|² {} vs {want}",
                        l.norm_sqr()
                    );
                    let e = f.filter_response(z, false);
                    let diff = l * (Complex::new(1.0, 0.0) - z.inv()) / ts;
                    // relative to the terms the difference subtracts, about |L|/Ts
                    assert!(
                        (e - diff).norm() <= 1e-12 * (l.norm() + 1e-3) / ts,
                        "n {n}, fc {fc}, {frac}·fs: {e} vs {diff}"
                    );
                }
            }
        }
    }

    #[test]
    fn its_response_is_its_impulse_responses_transform() {
        let d = Butterworth::new(
            ButterworthParams {
                order: 4.0,
                cutoff: 200.0,
            },
            1e-4,
        )
        .unwrap();
        response_is_the_impulse_responses_transform(&d, d.filter(), 20_000, 1e-9);
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = ButterworthParams::DEFAULT;
        for (name, q) in [
            ("order", ButterworthParams { order: 0.0, ..p }),
            ("order", ButterworthParams { order: 5.0, ..p }),
            ("order", ButterworthParams { order: 1.5, ..p }),
            ("cutoff", ButterworthParams { cutoff: 0.0, ..p }),
            ("cutoff", ButterworthParams { cutoff: 0.05, ..p }), // below 1e-5 of 10 kHz
            (
                "cutoff",
                ButterworthParams {
                    cutoff: 4900.0,
                    ..p
                },
            ),
            (
                "cutoff",
                ButterworthParams {
                    cutoff: f64::INFINITY,
                    ..p
                },
            ),
        ] {
            assert_eq!(Butterworth::new(q, 1e-4).unwrap_err().name, name, "{q:?}");
        }
        assert_eq!(
            Butterworth::problems(
                &ButterworthParams {
                    order: 9.0,
                    cutoff: -1.0
                },
                1e-4
            )
            .len(),
            2
        );
    }
}
