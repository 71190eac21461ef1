//! HGTD: the linear high-gain differentiator (the paper's ref. [4]; methods.md §3).

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::linearised::SecondOrder;
use crate::num::Real;
use crate::System;

/// HGTD parameters. Table I: a1 = 1.5990, a2 = 280.8875, τ = 0.0111.
///
/// | field | unit | default (Table I) | valid range |
/// |---|---|---|---|
/// | `a1` | – | 1.5990 | a1 > 0 |
/// | `a2` | 1/s | 280.8875 | a2 > 0 |
/// | `tau` | s | 0.0111 | τ > 0 |
///
/// τ enters the gains to the first power (a1/τ, a2/τ): with Table I that gives
/// ωn = √(a2/τ) ≈ 159 rad/s and ξ ≈ 0.45. The textbook high-gain observer's a2/τ²
/// (ωn ≈ 1510 rad/s, ξ ≈ 0.05) is unstable under RK4 at h = 0.002 s, so it cannot be
/// what the paper ran. With τ as printed the paper's ITAE and ITSE reproduce to about
/// 1e-4 relative; τ ≈ 0.011176 (of which 0.0111 looks like a truncation) to about 2e-5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HgtdParams {
    /// Gain of the position correction, divided by τ.
    pub a1: f64,
    /// Gain of the velocity correction, divided by τ.
    pub a2: f64,
    /// Time constant τ in s.
    pub tau: f64,
}

impl HgtdParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[("a2", "1/s"), ("tau", "s")];

    /// Table I of the paper (τ as printed).
    pub const PAPER: HgtdParams = HgtdParams {
        a1: 1.5990,
        a2: 280.8875,
        tau: 0.0111,
    };
}

/// A validated HGTD, with `e = x1 − r`:
///
/// ```text
/// x1' = x2 − (a1/τ)·e
/// x2' = −(a2/τ)·e
/// tracked signal = x1,  derivative estimate = x2
/// ```
///
/// ```
/// use sim::{Differentiator, Hgtd, HgtdParams};
/// let lin = Hgtd::new(HgtdParams::PAPER).unwrap().linearisation().unwrap();
/// assert!((lin.wn - 159.07).abs() < 0.01 && (lin.zeta - 0.4525).abs() < 1e-3);
/// assert!(Hgtd::new(HgtdParams { tau: 0.0, ..HgtdParams::PAPER }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hgtd {
    params: HgtdParams,
    g1: f64,
    g2: f64,
}

impl Hgtd {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &HgtdParams) -> Vec<ParamError> {
        broken([
            check("a1", p.a1, p.a1 > 0.0, "must be > 0"),
            check("a2", p.a2, p.a2 > 0.0, "must be > 0"),
            check("tau", p.tau, p.tau > 0.0, "must be > 0 s"),
        ])
    }

    /// Validate the parameters: a1 > 0, a2 > 0, τ > 0, all finite.
    pub fn new(p: HgtdParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            g1: p.a1 / p.tau,
            g2: p.a2 / p.tau,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> HgtdParams {
        self.params
    }
}

/// HGTD's ODE, written once over the number type: [`Hgtd`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
pub(crate) fn ode<T: Real>(g1: T, g2: T, x: &[T; 2], r: T) -> [T; 2] {
    let e = (x[0] - r).named("e");
    [x[1] - g1 * e, -g2 * e]
}

law_constants! {
    /// HGTD's sampled law: `x1' = x2 − g1·e`, `x2' = −g2·e`.
    HgtdLaw {
        /// `a1/τ`.
        g1,
        /// `a2/τ`.
        g2,
    }
}

impl HgtdLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(p: &HgtdParams) -> Self {
        HgtdLaw {
            g1: p.a1 / p.tau,
            g2: p.a2 / p.tau,
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for HgtdLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        ode(self.g1, self.g2, x, r)
    }
}

impl System<2> for Hgtd {
    type Input = f64;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        ode(self.g1, self.g2, x, r)
    }
}

impl Differentiator for Hgtd {
    const NAME: &'static str = "HGTD";
    const PROVENANCE: Provenance = Provenance {
        source: "high-gain differentiator, the paper's ref. [4] (e.g. A. Dabroom, H. K. Khalil, \
                 \"Discrete-time implementation of high-gain observers for numerical \
                 differentiation\", Int. J. Control 72(17), 1999); gains a1/τ, a2/τ as methods.md §3",
        approximation: None,
    };

    continuous_advance!();

    /// Linear already: `s² + (a1/τ)·s + a2/τ`.
    fn linearisation(&self) -> Option<SecondOrder> {
        Some(SecondOrder::from_polynomial(self.g1, self.g2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::testing::max_error_after;

    #[test]
    fn every_rule_is_enforced() {
        let p = HgtdParams::PAPER;
        for (name, q) in [
            ("a1", HgtdParams { a1: 0.0, ..p }),
            ("a2", HgtdParams { a2: -1.0, ..p }),
            ("tau", HgtdParams { tau: 0.0, ..p }),
            ("tau", HgtdParams { tau: f64::NAN, ..p }),
        ] {
            assert_eq!(Hgtd::new(q).unwrap_err().name, name);
        }
    }

    /// A linear filter: after its transient the error on sin(2πt) is a sinusoid of
    /// amplitude 2π·|1 − H(jω)|, H(s) = g2/(s² + g1·s + g2), ω = 2π (closed form).
    #[test]
    fn tracks_a_clean_sine_within_its_closed_form_lag() {
        let d = Hgtd::new(HgtdParams::PAPER).unwrap();
        // x2/(s·R) = g2/(s² + g1 s + g2); at s = jω the error amplitude is
        // 2π·|1 − g2/(g2 − ω² + j g1 ω)|.
        let w = 2.0 * std::f64::consts::PI;
        let (g1, g2) = (d.g1, d.g2);
        let (re, im) = (g2 - w * w, g1 * w);
        let (hre, him) = (
            g2 * re / (re * re + im * im),
            -g2 * im / (re * re + im * im),
        );
        let steady = w * ((1.0 - hre).powi(2) + him.powi(2)).sqrt();
        let err = max_error_after(&d, 1e-4, 2.0, 0.5);
        assert!((err - steady).abs() < 0.02 * steady, "{err} vs {steady}");
        assert!(err < 0.6, "converges to within its lag: {err}");
    }
}
