//! The SOND, the paper's second-order nonlinear differentiator (its eq. 1).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::lanes::Lane;
use crate::linearised::SecondOrder;
use crate::num::Real;
use crate::System;

/// SOND parameters (the paper's eq. 1). Table I: a = 0.958128, b = 128.13044,
/// c = 0.03758384, ρ = 19.159814.
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `a` | – | 0 < a < 1 |
/// | `b` | – | b > 0 |
/// | `c` | signal units | c > 0 |
/// | `rho` | rad/s | ρ > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SondParams {
    /// Input scaling: the tanh argument weighs the input by (1 − a).
    pub a: f64,
    /// State scaling: the tanh argument weighs x1 by b.
    pub b: f64,
    /// Width of the tanh's linear region.
    pub c: f64,
    /// Gain ρ: ρ² on the tanh term, ρ on the velocity damping.
    pub rho: f64,
}

impl SondParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] =
        &[("c", "signal units"), ("rho", "rad/s")];

    /// Table I of the paper.
    pub const PAPER: SondParams = SondParams {
        a: 0.958128,
        b: 128.13044,
        c: 0.03758384,
        rho: 19.159814,
    };
}

/// A validated SOND:
///
/// ```text
/// x1' = x2
/// x2' = −ρ²·tanh((b·x1 − (1−a)·r)/c) − ρ·x2
/// tracked signal = b/(1−a)·x1,  derivative estimate = b/(1−a)·x2
/// ```
///
/// ```
/// use sim::{Differentiator, Sond, SondParams};
/// let sond = Sond::new(SondParams::PAPER).unwrap();
/// let lin = sond.linearisation().unwrap();
/// assert!((lin.wn - 1118.7).abs() < 0.1); // the paper rounds it to "ωn = 1120 rad/s"
/// assert!(Sond::new(SondParams { a: 1.0, ..SondParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sond {
    params: SondParams,
    scale: f64,
    k: SondConstants,
}

/// The constants of the SOND's ODE in number type `T` (`f64` for the simulation, SIMD
/// lanes for the batch path, `f32` or a tracer for the sampled law and its export), with
/// the signs folded in: derived once ([`SondConstants::of`]), used by the one ODE
/// ([`SondConstants::ode`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SondConstants<T = f64> {
    /// b.
    pub b: T,
    /// −(1 − a).
    pub neg_g: T,
    /// 1/c.
    pub inv_c: T,
    /// −ρ².
    pub neg_rho2: T,
    /// −ρ.
    pub neg_rho: T,
}

impl Sond {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &SondParams) -> Vec<ParamError> {
        broken([
            check("a", p.a, p.a > 0.0 && p.a < 1.0, "must satisfy 0 < a < 1"),
            check("b", p.b, p.b > 0.0, "must be > 0"),
            check("c", p.c, p.c > 0.0, "must be > 0"),
            check("rho", p.rho, p.rho > 0.0, "must be > 0"),
        ])
    }

    /// Validate the parameters: 0 < a < 1, b > 0, c > 0, ρ > 0, all finite.
    pub fn new(p: SondParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            scale: p.b / (1.0 - p.a),
            k: SondConstants::of(&p),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> SondParams {
        self.params
    }

    /// The output scale b/(1−a) that turns x1, x2 into the tracked signal and the estimate.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The constants of `deriv`, for the batch path and the SOND tracking block.
    pub(crate) fn constants(&self) -> SondConstants {
        self.k
    }
}

impl SondConstants {
    /// The constants of `p`'s ODE (for the simulation and, rounded, for the sampled law).
    pub fn of(p: &SondParams) -> Self {
        SondConstants {
            b: p.b,
            neg_g: -(1.0 - p.a),
            inv_c: 1.0 / p.c,
            neg_rho2: -(p.rho * p.rho),
            neg_rho: -p.rho,
        }
    }
}

impl<T: Real> SondConstants<T> {
    /// The SOND's ODE, written once for every number type:
    /// `x1' = x2`, `x2' = −ρ²·tanh((b·x1 − (1−a)·r)·(1/c)) − ρ·x2`, with two fused
    /// multiply-adds in f64 and in lanes (the chain from x1 to x2' is what an RK4 stage
    /// waits for) and no negation left to compute. The tanh is [`Real::fast_tanh`]: in
    /// f64 and in lanes [`crate::fast_tanh`]'s (within 8 ulp of libm's), so that the
    /// scalar path and the batch path (`crate::batch`) compute the same bits. (`b·x1 −
    /// (1−a)·r` nearly cancels, so it is formed before the division by c, as the
    /// exported code does.)
    #[inline(always)]
    pub fn ode(&self, x: &[T; 2], r: T) -> [T; 2] {
        let s = (self.b.mul_add(x[0], self.neg_g * r) * self.inv_c).named("s");
        [
            x[1],
            self.neg_rho2.mul_add(s.fast_tanh(), self.neg_rho * x[1]),
        ]
    }
}

law_constants! {
    /// The SOND's sampled law: `x2' = −ρ²·tanh((b·x1 − (1−a)·r)·(1/c)) − ρ·x2` (as
    /// `SondConstants::ode` computes it, with two fused multiply-adds), estimate
    /// `scale·x2`. The exported names carry the signs the model folds in.
    SondLaw {
        /// `b`.
        b,
        /// `1 − a`.
        one_minus_a,
        /// `1/c`.
        inv_c,
        /// `ρ²`.
        rho2,
        /// `ρ`.
        rho,
        /// `b/(1 − a)`.
        scale,
    }
}

impl SondLaw<f64> {
    /// The model's constants, the signs taken out for the exported names.
    pub fn of(p: &SondParams) -> Self {
        let k = SondConstants::of(p);
        SondLaw {
            b: k.b,
            one_minus_a: -k.neg_g,
            inv_c: k.inv_c,
            rho2: -k.neg_rho2,
            rho: -k.neg_rho,
            scale: p.b / (1.0 - p.a),
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for SondLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        SondConstants {
            b: self.b,
            neg_g: -self.one_minus_a,
            inv_c: self.inv_c,
            neg_rho2: -self.rho2,
            neg_rho: -self.rho,
        }
        .ode(x, r)
    }
    #[inline]
    fn scale(&self) -> Option<T> {
        Some(self.scale)
    }
}

impl<T: Lane> SondConstants<T> {
    /// Lane `i` from `k[i]` (`T::LANES` ≤ `N`): one SOND per lane.
    #[inline(always)]
    pub(crate) fn gather<const N: usize>(k: &[SondConstants; N]) -> Self {
        SondConstants {
            b: T::load(&k.map(|k| k.b)),
            neg_g: T::load(&k.map(|k| k.neg_g)),
            inv_c: T::load(&k.map(|k| k.inv_c)),
            neg_rho2: T::load(&k.map(|k| k.neg_rho2)),
            neg_rho: T::load(&k.map(|k| k.neg_rho)),
        }
    }
}

/// The SOND's ODE over lanes (`f64` is one lane): the scalar run and the batch kernel
/// step this with the one stepper, lane `i` computing what the scalar path computes.
impl<T: Lane> System<2, T> for SondConstants<T> {
    type Input = f64;

    #[inline(always)]
    fn deriv(&self, _t: T, x: &[T; 2], r: f64) -> [T; 2] {
        self.ode(x, T::splat(r))
    }
}

impl System<2> for Sond {
    type Input = f64;

    #[inline(always)]
    fn deriv(&self, t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        self.k.deriv(t, x, r)
    }
}

impl Differentiator for Sond {
    const NAME: &'static str = "SOND";
    const PROVENANCE: Provenance = Provenance {
        source:
            "I. K. Ibraheem, W. R. Abdul-Adheem, \"A novel second-order nonlinear \
                 differentiator with application to active disturbance rejection control\", eq. (1)",
        approximation: None,
    };

    continuous_advance!();

    #[inline]
    fn derivative_estimate(&self, x: &[f64; 2]) -> f64 {
        self.scale * x[1]
    }

    #[inline]
    fn tracked_signal(&self, x: &[f64; 2]) -> f64 {
        self.scale * x[0]
    }

    /// Near zero tanh argument: `s² + ρ·s + ρ²·b/c`, so ωn = ρ√(b/c), ξ = ½√(c/b).
    /// tanh's argument `(b·x1 − (1−a)·r)/c = (1−a)·(y − r)/c`, y = b/(1−a)·x1 the tracked
    /// signal.
    fn saturation(&self, tracked: f64, measured: f64) -> Option<super::Saturation> {
        let p = self.params;
        Some(super::Saturation {
            argument: (1.0 - p.a) * (tracked - measured) / p.c,
            linear_below: super::TANH_LINEAR_1PCT,
            what: "tanh",
        })
    }

    fn linearisation(&self) -> Option<SecondOrder> {
        let p = self.params;
        Some(SecondOrder::from_polynomial(
            p.rho,
            p.rho * p.rho * p.b / p.c,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_linearisation_matches_the_closed_forms() {
        let s = Sond::new(SondParams::PAPER).unwrap();
        let l = s.linearisation().unwrap();
        let p = SondParams::PAPER;
        assert!((l.wn - p.rho * (p.b / p.c).sqrt()).abs() < 1e-9);
        assert!((l.zeta - 0.5 * (p.c / p.b).sqrt()).abs() < 1e-12);
        assert!((l.roots[0].re + p.rho / 2.0).abs() < 1e-12);
    }

    /// Noise-free sin(2πt) at a resolved step. The linearisation has ξ ≈ 0.0086, so the
    /// peaking rings down as e^(−ρt/2) (≈ 7e-5 of its start by t = 1 s); after it the
    /// estimate b/(1−a)·x2 is the derivative up to the linear lag 2π·ρω/ωn² ≈ 6e-4.
    #[test]
    fn converges_to_the_true_derivative_after_its_transient() {
        let d = Sond::new(SondParams::PAPER).unwrap();
        let err = crate::differentiator::testing::max_error_after(&d, 1e-4, 2.0, 1.0);
        assert!(err < 0.01, "{err}");
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = SondParams::PAPER;
        let bad = [
            ("a", SondParams { a: 0.0, ..p }),
            ("a", SondParams { a: 1.0, ..p }),
            ("a", SondParams { a: f64::NAN, ..p }),
            ("b", SondParams { b: 0.0, ..p }),
            ("c", SondParams { c: -1.0, ..p }),
            (
                "c",
                SondParams {
                    c: f64::INFINITY,
                    ..p
                },
            ),
            ("rho", SondParams { rho: 0.0, ..p }),
        ];
        for (name, q) in bad {
            let e = Sond::new(q).unwrap_err();
            assert_eq!(e.name, name, "{q:?}");
        }
    }
}
