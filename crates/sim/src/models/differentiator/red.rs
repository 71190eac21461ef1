//! RED: Levant's robust exact differentiator (the paper's ref. [2]; methods.md §4).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::nonlinear::sign;
use crate::num::Real;
use crate::System;

/// RED parameters. Table I: C2 = 39.4784 (= 4π²), λ1 = 9.4248 (= 1.5√C2),
/// λ2 = 43.4263 (= 1.1·C2).
///
/// | field | unit | default (Table I) | valid range |
/// |---|---|---|---|
/// | `c2` | 1/s² (signal units) | 39.4784 | C2 > 0 |
/// | `lambda1` | √(signal units)/s | 9.4248 | λ1 > 0 |
/// | `lambda2` | signal units/s² | 43.4263 | λ2 > C2 |
///
/// `c2` is the Lipschitz constant of ṙ (|r̈| ≤ C2; 4π² for sin(2πt)). It does not
/// enter the equations: λ1 and λ2 are used as given. It is kept to check
/// Levant's condition λ2 > C2, without which z1 cannot hold the sliding mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RedParams {
    /// Lipschitz constant C2 of the input's derivative.
    pub c2: f64,
    /// Gain λ1 on sig(e, ½).
    pub lambda1: f64,
    /// Gain λ2 on sign(e).
    pub lambda2: f64,
}

impl RedParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[
        ("c2", "signal units/s^2"),
        ("lambda1", "sqrt(signal units)/s"),
        ("lambda2", "signal units/s^2"),
    ];

    /// Table I of the paper.
    pub const PAPER: RedParams = RedParams {
        c2: 39.4784,
        lambda1: 9.4248,
        lambda2: 43.4263,
    };
}

/// A validated RED (A. Levant, "Robust exact differentiation via sliding mode
/// technique", Automatica 34(3), 1998), with `e = x0 − r`:
///
/// ```text
/// x0' = z1 − λ1·sig(e, ½)
/// z1' = −λ2·sign(e)
/// tracked signal = x0,  derivative estimate = z1 (not x0')
/// ```
///
/// The right-hand side is discontinuous at e = 0. Under RK4 each of the four stages
/// evaluates sign(e) where that stage stands (no event location, no smoothing): a
/// step in which e changes sign mixes stages of both signs, so z1 moves by a fraction
/// of λ2·h. The estimate therefore chatters with an amplitude of order λ2·h; the
/// convergence report measures how the indices change as h is halved instead of
/// assuming RK4's order.
///
/// ```
/// use sim::{Red, RedParams};
/// assert!(Red::new(RedParams::PAPER).is_ok());
/// assert!(Red::new(RedParams { lambda2: 30.0, ..RedParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Red {
    params: RedParams,
}

impl Red {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &RedParams) -> Vec<ParamError> {
        broken([
            check("c2", p.c2, p.c2 > 0.0, "must be > 0"),
            check("lambda1", p.lambda1, p.lambda1 > 0.0, "must be > 0"),
            check(
                "lambda2",
                p.lambda2,
                p.lambda2 > p.c2,
                "must be > c2 (Levant's condition λ2 > C)",
            ),
        ])
    }

    /// Validate: C2 > 0, λ1 > 0, λ2 > C2, all finite.
    pub fn new(p: RedParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self { params: p })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> RedParams {
        self.params
    }
}

/// `sig(e, ½)` is written `sign(e)·√|e|`: the optimiser turns `pow(x, 0.5)` into a
/// correctly rounded `sqrt` in Rust, which the exported code's libm `pow` need not be.
/// RED's ODE, written once over the number type: [`Red`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
pub(crate) fn ode<T: Real>(lambda1: T, lambda2: T, x: &[T; 2], r: T) -> [T; 2] {
    let e = (x[0] - r).named("e");
    [
        x[1] - lambda1 * (sign(e) * e.abs().sqrt()),
        -lambda2 * sign(e),
    ]
}

law_constants! {
    /// RED's sampled law: `x1' = x2 − λ1·sig(e, ½)`, `x2' = −λ2·sign(e)`.
    RedLaw {
        /// `λ1`.
        lambda1,
        /// `λ2`.
        lambda2,
    }
}

impl RedLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(p: &RedParams) -> Self {
        RedLaw {
            lambda1: p.lambda1,
            lambda2: p.lambda2,
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for RedLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        ode(self.lambda1, self.lambda2, x, r)
    }
}

impl System<2> for Red {
    type Input = f64;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        ode(self.params.lambda1, self.params.lambda2, x, r)
    }
}

impl Differentiator for Red {
    const NAME: &'static str = "RED";
    const PROVENANCE: Provenance = Provenance {
        source: "A. Levant, \"Robust exact differentiation via sliding mode technique\", \
                 Automatica 34(3), 379–384, 1998 (the paper's ref. [2])",
        approximation: None,
    };

    continuous_advance!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::testing::max_error_after;

    #[test]
    fn every_rule_is_enforced() {
        let p = RedParams::PAPER;
        for (name, q) in [
            ("c2", RedParams { c2: 0.0, ..p }),
            ("lambda1", RedParams { lambda1: 0.0, ..p }),
            ("lambda2", RedParams { lambda2: p.c2, ..p }),
            (
                "lambda2",
                RedParams {
                    lambda2: f64::INFINITY,
                    ..p
                },
            ),
        ] {
            assert_eq!(Red::new(q).unwrap_err().name, name);
        }
    }

    /// Exact in finite time: after the transient the error is the chattering only,
    /// which shrinks with h (of order λ2·h).
    #[test]
    fn converges_to_the_true_derivative_and_chatter_shrinks_with_h() {
        let d = Red::new(RedParams::PAPER).unwrap();
        let coarse = max_error_after(&d, 1e-3, 2.0, 1.0);
        let fine = max_error_after(&d, 1e-4, 2.0, 1.0);
        assert!(fine < 0.01, "{fine}");
        assert!(fine < 0.5 * coarse, "{fine} vs {coarse}");
    }
}
