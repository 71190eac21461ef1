//! A linear second-order tracking differentiator (ωn, ξ): the linear baseline.

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{continuous_advance, Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::linearised::SecondOrder;
use crate::num::Real;
use crate::System;

/// Linear TD parameters (not in the paper: a baseline).
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `wn` | rad/s | 200 | ωn > 0 |
/// | `zeta` | – | 0.7071 (1/√2) | ξ > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearTdParams {
    /// Natural frequency ωn in rad/s.
    pub wn: f64,
    /// Damping ratio ξ.
    pub zeta: f64,
}

impl LinearTdParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] = &[("wn", "rad/s")];

    /// The bundled default: ωn = 200 rad/s, ξ = 1/√2 (Butterworth).
    pub const DEFAULT: LinearTdParams = LinearTdParams {
        wn: 200.0,
        zeta: std::f64::consts::FRAC_1_SQRT_2,
    };
}

/// A validated linear TD:
///
/// ```text
/// x1' = x2
/// x2' = ωn²·(r − x1) − 2ξωn·x2
/// tracked signal = x1,  derivative estimate = x2
/// ```
///
/// `X2/(s·R) = ωn²/(s² + 2ξωn·s + ωn²)`: unit gain at DC, a lag that grows with
/// frequency, attenuation of 40 dB/decade above ωn.
///
/// ```
/// use sim::{Differentiator, LinearTd, LinearTdParams};
/// let lin = LinearTd::new(LinearTdParams::DEFAULT).unwrap().linearisation().unwrap();
/// assert!((lin.wn - 200.0).abs() < 1e-9);
/// assert!(LinearTd::new(LinearTdParams { zeta: 0.0, ..LinearTdParams::DEFAULT }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTd {
    params: LinearTdParams,
    wn2: f64,
    two_zeta_wn: f64,
}

impl LinearTd {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &LinearTdParams) -> Vec<ParamError> {
        broken([
            check("wn", p.wn, p.wn > 0.0, "must be > 0 rad/s"),
            check("zeta", p.zeta, p.zeta > 0.0, "must be > 0"),
        ])
    }

    /// Validate: ωn > 0, ξ > 0, both finite.
    pub fn new(p: LinearTdParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            wn2: p.wn * p.wn,
            two_zeta_wn: 2.0 * p.zeta * p.wn,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> LinearTdParams {
        self.params
    }
}

/// The linear TD's ODE, written once over the number type: [`LinearTd`]'s `System` (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
pub(crate) fn ode<T: Real>(wn2: T, two_zeta_wn: T, x: &[T; 2], r: T) -> [T; 2] {
    [x[1], wn2 * (r - x[0]) - two_zeta_wn * x[1]]
}

law_constants! {
    /// The linear TD's sampled law: `x2' = ωn²·(r − x1) − 2ζωn·x2`.
    LinearTdLaw {
        /// `ωn²`.
        wn2,
        /// `2ζωn`.
        two_zeta_wn,
    }
}

impl LinearTdLaw<f64> {
    /// The constants of `p`'s ODE.
    pub fn of(p: &LinearTdParams) -> Self {
        LinearTdLaw {
            wn2: p.wn * p.wn,
            two_zeta_wn: 2.0 * p.zeta * p.wn,
        }
    }
}

impl<T: Real> TwoNumberLaw<T> for LinearTdLaw<T> {
    #[inline]
    fn deriv(&self, _t: T, x: &[T; 2], r: T) -> [T; 2] {
        ode(self.wn2, self.two_zeta_wn, x, r)
    }
}

impl System<2> for LinearTd {
    type Input = f64;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        ode(self.wn2, self.two_zeta_wn, x, r)
    }
}

impl Differentiator for LinearTd {
    const NAME: &'static str = "linear TD";
    const PROVENANCE: Provenance = Provenance {
        source: "the textbook linear second-order filter s·ωn²/(s² + 2ξωn·s + ωn²) (baseline, \
                 not in the paper)",
        approximation: None,
    };

    continuous_advance!();

    fn linearisation(&self) -> Option<SecondOrder> {
        Some(SecondOrder::from_polynomial(self.two_zeta_wn, self.wn2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::testing::{max_error_after, trace};
    use crate::signal::Signal;

    #[test]
    fn every_rule_is_enforced() {
        let p = LinearTdParams::DEFAULT;
        for (name, q) in [
            ("wn", LinearTdParams { wn: 0.0, ..p }),
            ("wn", LinearTdParams { wn: f64::NAN, ..p }),
            ("zeta", LinearTdParams { zeta: -0.1, ..p }),
        ] {
            assert_eq!(LinearTd::new(q).unwrap_err().name, name);
        }
    }

    /// Step of height A from rest: x2(t) = A·ωn/√(1−ξ²)·e^(−ξωn t)·sin(ωd t).
    #[test]
    fn step_response_matches_the_closed_form() {
        let p = LinearTdParams {
            wn: 50.0,
            zeta: 0.3,
        };
        let d = LinearTd::new(p).unwrap();
        let a = 2.0;
        let s = trace(
            &d,
            &Signal::Step {
                amplitude: a,
                time: 0.0,
            },
            1e-4,
            0.3,
        );
        let wd = p.wn * (1.0 - p.zeta * p.zeta).sqrt();
        for q in s.iter().step_by(97) {
            let exact = a * p.wn / (1.0 - p.zeta * p.zeta).sqrt()
                * (-p.zeta * p.wn * q.t).exp()
                * (wd * q.t).sin();
            assert!(
                (q.estimate - exact).abs() < 1e-6 * a * p.wn,
                "t = {}: {} vs {exact}",
                q.t,
                q.estimate
            );
        }
    }

    /// After the transient, the error on sin(2πt) is 2π·|1 − H(jω)|, ω = 2π.
    #[test]
    fn sine_error_matches_the_frequency_response() {
        let p = LinearTdParams::DEFAULT;
        let d = LinearTd::new(p).unwrap();
        let w = 2.0 * std::f64::consts::PI;
        let (re, im) = (p.wn * p.wn - w * w, 2.0 * p.zeta * p.wn * w);
        let n2 = re * re + im * im;
        let (hre, him) = (p.wn * p.wn * re / n2, -p.wn * p.wn * im / n2);
        let steady = w * ((1.0 - hre).powi(2) + him.powi(2)).sqrt();
        let err = max_error_after(&d, 1e-4, 2.0, 0.5);
        assert!((err - steady).abs() < 0.01 * steady, "{err} vs {steady}");
    }
}
