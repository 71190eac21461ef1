//! HCND: hybrid continuous nonlinear differentiator (the paper's ref. [6]) — an
//! APPROXIMATION: the original's equations could not be read (methods.md §5).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::nonlinear::sig;
use crate::num::Real;
use crate::System;

/// HCND parameters. Table I: k1 = 0.5, k2 = 150, k3 = 765, k4 = 150, α = 0.55.
///
/// | field | unit | default (Table I) | valid range |
/// |---|---|---|---|
/// | `k1` | – | 0.5 | k1 > 0 |
/// | `k2` | 1/s | 150 | k2 > 0 |
/// | `k3` | – | 765 | k3 > 0 |
/// | `k4` | 1/s² | 150 | k4 > 0 |
/// | `alpha` | – | 0.55 | ½ < α < 1 (keeps 2α − 1 > 0) |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HcndParams {
    /// Gain on sig(e, α) in x1'.
    pub k1: f64,
    /// Gain on e in x1'.
    pub k2: f64,
    /// Gain on sig(e, 2α − 1) in x2'.
    pub k3: f64,
    /// Gain on e in x2'.
    pub k4: f64,
    /// Exponent α.
    pub alpha: f64,
}

impl HcndParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[("k2", "1/s"), ("k4", "1/s^2")];

    /// Table I of the paper.
    pub const PAPER: HcndParams = HcndParams {
        k1: 0.5,
        k2: 150.0,
        k3: 765.0,
        k4: 150.0,
        alpha: 0.55,
    };
}

/// A validated HCND in the stand-in form of methods.md §5 (a continuous generalised
/// super-twisting differentiator with linear correction terms), `e = x1 − r`:
///
/// ```text
/// x1' = x2 − k1·sig(e, α) − k2·e
/// x2' = −k3·sig(e, 2α − 1) − k4·e
/// tracked signal = x1,  derivative estimate = x2
/// ```
///
/// The original (X. Wang, H. Lin, IET CTA 5(11), 2011, arXiv:1103.4311) has a
/// perturbation parameter that Table I does not list; its equations were not
/// readable to us, so this form is labelled an approximation everywhere ("HCND*").
///
/// ```
/// use sim::{Hcnd, HcndParams};
/// assert!(Hcnd::new(HcndParams::PAPER).is_ok());
/// assert!(Hcnd::new(HcndParams { alpha: 0.5, ..HcndParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hcnd {
    params: HcndParams,
    beta: f64,
}

impl Hcnd {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &HcndParams) -> Vec<ParamError> {
        broken([
            check("k1", p.k1, p.k1 > 0.0, "must be > 0"),
            check("k2", p.k2, p.k2 > 0.0, "must be > 0"),
            check("k3", p.k3, p.k3 > 0.0, "must be > 0"),
            check("k4", p.k4, p.k4 > 0.0, "must be > 0"),
            check(
                "alpha",
                p.alpha,
                p.alpha > 0.5 && p.alpha < 1.0,
                "must satisfy 0.5 < alpha < 1 (so that 2·alpha − 1 > 0)",
            ),
        ])
    }

    /// Validate: k1..k4 > 0, ½ < α < 1, all finite.
    pub fn new(p: HcndParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            beta: 2.0 * p.alpha - 1.0,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> HcndParams {
        self.params
    }
}

/// HCND's ODE, written once over the number type: [`Hcnd`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
pub(crate) fn ode<T: Real>(k: [T; 4], alpha: T, beta: T, x: &[T; 2], r: T) -> [T; 2] {
    let [k1, k2, k3, k4] = k;
    let e = (x[0] - r).named("e");
    [
        x[1] - k1 * sig(e, alpha) - k2 * e,
        -k3 * sig(e, beta) - k4 * e,
    ]
}

law_constants! {
    /// HCND's sampled law (approximation): generalised super-twisting.
    HcndLaw {
        /// `k1`.
        k1,
        /// `k2`.
        k2,
        /// `k3`.
        k3,
        /// `k4`.
        k4,
        /// `α`.
        alpha,
        /// `2α − 1`.
        beta,
    }
}

impl HcndLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(p: &HcndParams) -> Self {
        HcndLaw {
            k1: p.k1,
            k2: p.k2,
            k3: p.k3,
            k4: p.k4,
            alpha: p.alpha,
            beta: 2.0 * p.alpha - 1.0,
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for HcndLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        ode(
            [self.k1, self.k2, self.k3, self.k4],
            self.alpha,
            self.beta,
            x,
            r,
        )
    }
}

impl System<2> for Hcnd {
    type Input = f64;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        let p = &self.params;
        ode([p.k1, p.k2, p.k3, p.k4], p.alpha, self.beta, x, r)
    }
}

impl Differentiator for Hcnd {
    const NAME: &'static str = "HCND";
    const PROVENANCE: Provenance = Provenance {
        source: "X. Wang, H. Lin, \"Design and analysis of continuous hybrid differentiator\", \
                 IET Control Theory Appl. 5(11), 2011, arXiv:1103.4311 (the paper's ref. [6])",
        approximation: Some(
            "the original's equations could not be read; implemented: the generalised \
             super-twisting form of methods.md §5 with Table I's gains; not the paper's row",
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
        let p = HcndParams::PAPER;
        for (name, q) in [
            ("k1", HcndParams { k1: 0.0, ..p }),
            ("k2", HcndParams { k2: -1.0, ..p }),
            ("k3", HcndParams { k3: 0.0, ..p }),
            ("k4", HcndParams { k4: f64::NAN, ..p }),
            ("alpha", HcndParams { alpha: 0.5, ..p }),
            ("alpha", HcndParams { alpha: 1.0, ..p }),
        ] {
            assert_eq!(Hcnd::new(q).unwrap_err().name, name);
        }
    }

    #[test]
    fn converges_to_the_true_derivative_after_its_transient() {
        let d = Hcnd::new(HcndParams::PAPER).unwrap();
        let err = max_error_after(&d, 1e-4, 2.0, 1.0);
        assert!(err < 0.03, "{err}");
    }
}
