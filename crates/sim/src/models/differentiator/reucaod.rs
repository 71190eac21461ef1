//! REUCAOD: robust exact uniformly convergent arbitrary-order differentiator, first
//! order (the paper's refs. [8][9]) — an APPROXIMATION: the original's equations could
//! not be read, and how Table I's k2 enters is not known (methods.md §7).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::nonlinear::{sig, sign};
use crate::num::Real;
use crate::System;

/// REUCAOD parameters. Table I: c2 = 39.4784, k1 = 3.1416, k2 = 3754.4,
/// κ1 = 120.05098, κ2 = 119.31439, α = 0.00604, Tu = 0.4.
///
/// | field | unit | default (Table I) | valid range |
/// |---|---|---|---|
/// | `c2` | 1/s² (signal units) | 39.4784 | c2 > 0 |
/// | `k1` | – | 3.1416 | k1 > 0 |
/// | `k2` | signal units/s² | 3754.4 | k2 > c2 |
/// | `kappa1` | – | 120.05098 | κ1 > 0 |
/// | `kappa2` | – | 119.31439 | κ2 > 0 |
/// | `alpha` | – | 0.00604 | 0 < α < 1 |
/// | `tu` | s | 0.4 | Tu ≥ 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReucaodParams {
    /// Lipschitz constant c2 of the input's derivative.
    pub c2: f64,
    /// Levant-phase gain: λ1 = k1·√c2 on sig(e, ½).
    pub k1: f64,
    /// Levant-phase gain on sign(e), used as given (the literal reading).
    pub k2: f64,
    /// Uniform-phase gain on sig(e, 1/(1−α)).
    pub kappa1: f64,
    /// Uniform-phase gain on sig(e, (1+α)/(1−α)).
    pub kappa2: f64,
    /// Homogeneity degree α of the uniform phase.
    pub alpha: f64,
    /// Switching time Tu in s.
    pub tu: f64,
}

impl ReucaodParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[
        ("c2", "signal units/s^2"),
        ("k2", "signal units/s^2"),
        ("tu", "s"),
    ];

    /// Table I of the paper.
    // Table I prints 3.1416 (½√c2 ≈ π to its digits); kept as printed, not as π.
    #[allow(clippy::approx_constant)]
    pub const PAPER: ReucaodParams = ReucaodParams {
        c2: 39.4784,
        k1: 3.1416,
        k2: 3754.4,
        kappa1: 120.05098,
        kappa2: 119.31439,
        alpha: 0.00604,
        tu: 0.4,
    };
}

/// A validated REUCAOD in the stand-in form of methods.md §7, `e = z0 − r`:
///
/// ```text
/// t <  Tu:  z0' = z1 − κ1·sig(e, 1/(1−α)),   z1' = −κ2·sig(e, (1+α)/(1−α))
/// t >= Tu:  z0' = z1 − k1·√c2·sig(e, ½),      z1' = −k2·sign(e)
/// tracked signal = z0,  derivative estimate = z1
/// ```
///
/// The first phase is homogeneous of positive degree (it converges uniformly in the
/// initial condition); at Tu the method becomes Levant's differentiator. Table I's
/// k2 = 3754.4 is used directly as the gain on sign(e) — the literal reading; the
/// original may scale it (by c2, for instance), which we could not check. With it
/// the estimate jumps by up to k2·h per step (≈ 7.5 at h = 0.002 s): it chatters
/// strongly at the paper's step. The time switch is evaluated at every RK4 stage
/// time, so a step that straddles Tu mixes both phases. Labelled an approximation
/// everywhere ("REUCAOD*").
///
/// ```
/// use sim::{Reucaod, ReucaodParams};
/// assert!(Reucaod::new(ReucaodParams::PAPER).is_ok());
/// assert!(Reucaod::new(ReucaodParams { tu: -1.0, ..ReucaodParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reucaod {
    params: ReucaodParams,
    lambda1: f64,
    p1: f64,
    p2: f64,
}

impl Reucaod {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &ReucaodParams) -> Vec<ParamError> {
        broken([
            check("c2", p.c2, p.c2 > 0.0, "must be > 0"),
            check("k1", p.k1, p.k1 > 0.0, "must be > 0"),
            check(
                "k2",
                p.k2,
                p.k2 > p.c2,
                "must be > c2 (Levant's condition on the gain of sign(e))",
            ),
            check("kappa1", p.kappa1, p.kappa1 > 0.0, "must be > 0"),
            check("kappa2", p.kappa2, p.kappa2 > 0.0, "must be > 0"),
            check(
                "alpha",
                p.alpha,
                p.alpha > 0.0 && p.alpha < 1.0,
                "must satisfy 0 < alpha < 1",
            ),
            check("tu", p.tu, p.tu >= 0.0, "must be ≥ 0 s"),
        ])
    }

    /// Validate: c2 > 0, k1 > 0, k2 > c2, κ1 > 0, κ2 > 0, 0 < α < 1, Tu ≥ 0, all finite.
    pub fn new(p: ReucaodParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            lambda1: p.k1 * p.c2.sqrt(),
            p1: 1.0 / (1.0 - p.alpha),
            p2: (1.0 + p.alpha) / (1.0 - p.alpha),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> ReucaodParams {
        self.params
    }
}

/// `sig(e, ½)` is written `sign(e)·√|e|`: the optimiser turns `pow(x, 0.5)` into a
/// correctly rounded `sqrt` in Rust, which the exported code's libm `pow` need not be.
/// REUCAOD's ODE, written once over the number type: [`Reucaod`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
/// `before = [κ1, κ2, p1, p2]` (the fixed-time law before `Tu`), `lambda1 = k1·√c2` and
/// `k2` (the super-twisting law after it).
pub(crate) fn ode<T: Real>(
    tu: T,
    before: [T; 4],
    lambda1: T,
    k2: T,
    t: T,
    x: &[T; 2],
    r: T,
) -> [T; 2] {
    let [kappa1, kappa2, p1, p2] = before;
    let e = (x[0] - r).named("e");
    T::choose(
        t.lt(tu),
        || [x[1] - kappa1 * sig(e, p1), -kappa2 * sig(e, p2)],
        || [x[1] - lambda1 * (sign(e) * e.abs().sqrt()), -k2 * sign(e)],
    )
}

law_constants! {
    /// REUCAOD's sampled law (approximation): switched at `t = Tu`.
    ReucaodLaw {
        /// `Tu`.
        tu,
        /// `κ1`.
        kappa1,
        /// `κ2`.
        kappa2,
        /// `1/(1 − α)`.
        p1,
        /// `(1 + α)/(1 − α)`.
        p2,
        /// `k1·√c2`.
        lambda1,
        /// `k2`.
        k2,
    }
}

impl ReucaodLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(p: &ReucaodParams) -> Self {
        ReucaodLaw {
            tu: p.tu,
            kappa1: p.kappa1,
            kappa2: p.kappa2,
            p1: 1.0 / (1.0 - p.alpha),
            p2: (1.0 + p.alpha) / (1.0 - p.alpha),
            lambda1: p.k1 * p.c2.sqrt(),
            k2: p.k2,
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for ReucaodLaw<T> {
    #[inline]
    fn deriv(&self, t: T, x: &[T; 2], r: T) -> [T; 2] {
        let before = [self.kappa1, self.kappa2, self.p1, self.p2];
        ode(self.tu, before, self.lambda1, self.k2, t, x, r)
    }
}

impl System<2> for Reucaod {
    type Input = f64;

    #[inline]
    fn deriv(&self, t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        let p = &self.params;
        let before = [p.kappa1, p.kappa2, self.p1, self.p2];
        ode(p.tu, before, self.lambda1, p.k2, t, x, r)
    }
}

impl Differentiator for Reucaod {
    const NAME: &'static str = "REUCAOD";
    const PROVENANCE: Provenance = Provenance {
        source: "M. T. Angulo, J. A. Moreno, L. Fridman, \"Robust exact uniformly convergent \
                 arbitrary order differentiator\", Automatica 49(8), 2489–2495, 2013; E. Cruz-Zavala, \
                 J. A. Moreno, L. Fridman, \"Uniform robust exact differentiator\", IEEE TAC 56(11), \
                 2011 (the paper's refs. [8][9])",
        approximation: Some(
            "the original's equations could not be read; implemented: the switched form of \
             methods.md §7 with k2 used directly on sign(e); not the paper's row",
        ),
    };

    continuous_advance!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::testing::max_error_after;

    #[test]
    fn every_rule_is_enforced() {
        let p = ReucaodParams::PAPER;
        for (name, q) in [
            ("c2", ReucaodParams { c2: 0.0, ..p }),
            ("k1", ReucaodParams { k1: 0.0, ..p }),
            ("k2", ReucaodParams { k2: 1.0, ..p }),
            ("kappa1", ReucaodParams { kappa1: 0.0, ..p }),
            ("kappa2", ReucaodParams { kappa2: -1.0, ..p }),
            ("alpha", ReucaodParams { alpha: 1.0, ..p }),
            ("tu", ReucaodParams { tu: f64::NAN, ..p }),
        ] {
            assert_eq!(Reucaod::new(q).unwrap_err().name, name);
        }
    }

    /// After Tu it is Levant's differentiator: exact up to a chattering of order k2·h.
    #[test]
    fn converges_to_the_true_derivative_after_its_transient() {
        let d = Reucaod::new(ReucaodParams::PAPER).unwrap();
        let coarse = max_error_after(&d, 1e-4, 2.0, 1.0);
        let fine = max_error_after(&d, 1e-5, 2.0, 1.0);
        assert!(fine < 0.05, "{fine}");
        assert!(fine < 0.5 * coarse, "{fine} vs {coarse}");
    }
}
