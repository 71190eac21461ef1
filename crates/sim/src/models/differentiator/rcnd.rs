//! RCND: rapid-convergent nonlinear differentiator (the paper's ref. [7]) — an
//! APPROXIMATION: the original's equations could not be read (methods.md §6).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::nonlinear::sig;
use crate::num::Real;
use crate::System;

/// RCND parameters. Table I: ε = 0.10857, α = 0.85077, a10 = 122.1329,
/// a11 = 3.44665, a20 = 0.073733, a21 = 0.653865.
///
/// | field | unit | default (Table I) | valid range |
/// |---|---|---|---|
/// | `epsilon` | s | 0.10857 | ε > 0 |
/// | `alpha` | – | 0.85077 | 0 < α < 1 |
/// | `a10` | – | 122.1329 | a10 > 0 |
/// | `a11` | – | 3.44665 | a11 ≥ 0 |
/// | `a20` | – | 0.073733 | a20 > 0 |
/// | `a21` | – | 0.653865 | a21 ≥ 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RcndParams {
    /// Perturbation parameter ε (time scale).
    pub epsilon: f64,
    /// Exponent α of the power terms.
    pub alpha: f64,
    /// Linear position gain.
    pub a10: f64,
    /// Power position gain.
    pub a11: f64,
    /// Linear velocity gain.
    pub a20: f64,
    /// Power velocity gain.
    pub a21: f64,
}

impl RcndParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[("epsilon", "s")];

    /// Table I of the paper.
    pub const PAPER: RcndParams = RcndParams {
        epsilon: 0.10857,
        alpha: 0.85077,
        a10: 122.1329,
        a11: 3.44665,
        a20: 0.073733,
        a21: 0.653865,
    };
}

/// A validated RCND in the stand-in form of methods.md §6 (singular perturbation,
/// linear plus power terms on the position error and on the scaled velocity),
/// `e = x1 − r`, p = α/(2 − α), q = α:
///
/// ```text
/// x1' = x2
/// x2' = −(1/ε²)·[a10·e + a11·sig(e, p) + a20·ε·x2 + a21·sig(ε·x2, q)]
/// tracked signal = x1,  derivative estimate = x2
/// ```
///
/// Where ε enters in the authors' own code is not known; this form rings far longer
/// than the paper's Fig. 5, so it is labelled an approximation everywhere ("RCND*").
///
/// ```
/// use sim::{Rcnd, RcndParams};
/// assert!(Rcnd::new(RcndParams::PAPER).is_ok());
/// assert!(Rcnd::new(RcndParams { alpha: 1.0, ..RcndParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rcnd {
    params: RcndParams,
    inv_eps2: f64,
    p: f64,
}

impl Rcnd {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &RcndParams) -> Vec<ParamError> {
        broken([
            check("epsilon", p.epsilon, p.epsilon > 0.0, "must be > 0 s"),
            check(
                "alpha",
                p.alpha,
                p.alpha > 0.0 && p.alpha < 1.0,
                "must satisfy 0 < alpha < 1",
            ),
            check("a10", p.a10, p.a10 > 0.0, "must be > 0"),
            check("a11", p.a11, p.a11 >= 0.0, "must be ≥ 0"),
            check("a20", p.a20, p.a20 > 0.0, "must be > 0"),
            check("a21", p.a21, p.a21 >= 0.0, "must be ≥ 0"),
        ])
    }

    /// Validate: ε > 0, 0 < α < 1, a10 > 0, a20 > 0, a11 ≥ 0, a21 ≥ 0, all finite.
    pub fn new(p: RcndParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            inv_eps2: 1.0 / (p.epsilon * p.epsilon),
            p: p.alpha / (2.0 - p.alpha),
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> RcndParams {
        self.params
    }
}

/// RCND's ODE, written once over the number type: [`Rcnd`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
/// `a = [a10, a11, a20, a21]`, `p = α/(2 − α)`.
pub(crate) fn ode<T: Real>(
    epsilon: T,
    alpha: T,
    a: [T; 4],
    p: T,
    inv_eps2: T,
    x: &[T; 2],
    r: T,
) -> [T; 2] {
    let [a10, a11, a20, a21] = a;
    let e = (x[0] - r).named("e");
    let v = (epsilon * x[1]).named("v");
    let f = (a10 * e + a11 * sig(e, p) + a20 * v + a21 * sig(v, alpha)).named("f");
    [x[1], -inv_eps2 * f]
}

law_constants! {
    /// RCND's sampled law (approximation): singular perturbation form.
    RcndLaw {
        /// `ε`.
        epsilon,
        /// `α`.
        alpha,
        /// `a10`.
        a10,
        /// `a11`.
        a11,
        /// `a20`.
        a20,
        /// `a21`.
        a21,
        /// `α/(2 − α)`.
        p,
        /// `1/ε²`.
        inv_eps2,
    }
}

impl RcndLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(q: &RcndParams) -> Self {
        RcndLaw {
            epsilon: q.epsilon,
            alpha: q.alpha,
            a10: q.a10,
            a11: q.a11,
            a20: q.a20,
            a21: q.a21,
            p: q.alpha / (2.0 - q.alpha),
            inv_eps2: 1.0 / (q.epsilon * q.epsilon),
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for RcndLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        let a = [self.a10, self.a11, self.a20, self.a21];
        ode(self.epsilon, self.alpha, a, self.p, self.inv_eps2, x, r)
    }
}

impl System<2> for Rcnd {
    type Input = f64;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        let q = &self.params;
        let a = [q.a10, q.a11, q.a20, q.a21];
        ode(q.epsilon, q.alpha, a, self.p, self.inv_eps2, x, r)
    }
}

impl Differentiator for Rcnd {
    const NAME: &'static str = "RCND";
    const PROVENANCE: Provenance = Provenance {
        source: "X. Wang, B. Shirinzadeh, \"Rapid-convergent nonlinear differentiator\", \
                 Mech. Syst. Signal Process. 28, 414–431, 2012, arXiv:1102.2599 (the paper's ref. [7])",
        approximation: Some(
            "the original's equations could not be read; implemented: the singular-perturbation \
             form of methods.md §6 with Table I's gains; not the paper's row",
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
        let p = RcndParams::PAPER;
        for (name, q) in [
            ("epsilon", RcndParams { epsilon: 0.0, ..p }),
            ("alpha", RcndParams { alpha: 0.0, ..p }),
            ("a10", RcndParams { a10: 0.0, ..p }),
            ("a11", RcndParams { a11: -1.0, ..p }),
            ("a20", RcndParams { a20: 0.0, ..p }),
            ("a21", RcndParams { a21: f64::NAN, ..p }),
        ] {
            assert_eq!(Rcnd::new(q).unwrap_err().name, name);
        }
    }

    #[test]
    fn converges_to_the_true_derivative_after_its_transient() {
        let d = Rcnd::new(RcndParams::PAPER).unwrap();
        let err = max_error_after(&d, 1e-4, 4.0, 3.0);
        assert!(err < 0.1, "{err}");
    }
}
