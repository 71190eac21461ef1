//! Han's discrete tracking differentiator built on `fhan` (methods.md §8): a
//! discrete algorithm, not an ODE.

use serde::{Deserialize, Serialize};

use super::law::{law_constants, TwoNumberLaw};
use super::{Differentiator, Provenance};
use crate::error::{broken, check, first, ParamError};
use crate::integrate::{Scheme, StageInputs};
use crate::nonlinear::fhan;
use crate::num::Real;

/// Han TD parameters (not in the paper: a baseline).
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `r` | signal units/s² | 1000 | r > 0 |
/// | `h0` | s | 0.002 | h0 > 0 |
///
/// `r` (speed factor) bounds the tracked signal's acceleration: it must exceed the
/// input's |r̈| (4π² ≈ 39.5 for sin(2πt)) to track it. `h0` (filter factor) is the
/// time scale of fhan's linear zone; it is a parameter, not the step, so that halving
/// the step converges to one continuous limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HanTdParams {
    /// Speed factor r.
    pub r: f64,
    /// Filter factor h0 in s.
    pub h0: f64,
}

impl HanTdParams {
    /// Each parameter's unit as the exported CSV writes it; a parameter not listed is
    /// dimensionless (`-`).
    pub const UNITS: &'static [(&'static str, &'static str)] =
        &[("r", "signal units/s^2"), ("h0", "s")];

    /// The bundled default: r = 1000, h0 = 0.002 s (the paper's step).
    pub const DEFAULT: HanTdParams = HanTdParams {
        r: 1000.0,
        h0: 0.002,
    };
}

/// A validated Han TD (J. Han, "From PID to active disturbance rejection control",
/// IEEE TIE 56(3), 2009): with the input sample `r_k` at `t_k` and step `h`,
///
/// ```text
/// fh = fhan(v1 − r_k, v2, r, h0)
/// v1 ← v1 + h·v2
/// v2 ← v2 + h·fh
/// tracked signal = v1,  derivative estimate = v2
/// ```
///
/// Its step is this update itself: the scenario's integrator (RK4, Euler) does not
/// apply, and only the input at the start of each step is used.
///
/// ```
/// use sim::{HanTd, HanTdParams};
/// assert!(HanTd::new(HanTdParams::DEFAULT).is_ok());
/// assert!(HanTd::new(HanTdParams { h0: 0.0, ..HanTdParams::DEFAULT }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HanTd {
    params: HanTdParams,
}

impl HanTd {
    /// Every rule `p` breaks (all of them, for a config's error list).
    pub fn problems(p: &HanTdParams) -> Vec<ParamError> {
        broken([
            check("r", p.r, p.r > 0.0, "must be > 0"),
            check("h0", p.h0, p.h0 > 0.0, "must be > 0 s"),
        ])
    }

    /// Validate: r > 0, h0 > 0, both finite.
    pub fn new(p: HanTdParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self { params: p })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> HanTdParams {
        self.params
    }

    /// One update of the discrete algorithm from `v` with input sample `r_k`.
    #[inline]
    pub fn update(&self, v: &[f64; 2], r_k: f64, h: f64) -> [f64; 2] {
        update(self.params.r, self.params.h0, v, r_k, h)
    }
}

/// Han TD's discrete update, written once over the number type: [`HanTd`] (f64) and the
/// sampled law ([`crate::sampled::Law`], f32 and f64) both take it.
#[inline]
pub(crate) fn update<T: Real>(r: T, h0: T, v: &[T; 2], r_k: T, h: T) -> [T; 2] {
    let fh = fhan((v[0] - r_k).named("z"), v[1], r, h0);
    [v[0] + h * v[1], v[1] + h * fh]
}

law_constants! {
    /// Han's TD as a sampled law: its own discrete update with `fhan`.
    HanTdLaw {
        /// Speed factor `r`.
        r,
        /// Filter factor `h0`.
        h0,
    }
}

impl HanTdLaw<f64> {
    /// The constants of `p`'s update.
    pub fn of(p: &HanTdParams) -> Self {
        HanTdLaw { r: p.r, h0: p.h0 }
    }
}

impl<T: Real> TwoNumberLaw<T> for HanTdLaw<T> {
    const DISCRETE: bool = true;
    #[inline]
    fn deriv(&self, _t: T, _x: &[T; 2], _r: T) -> [T; 2] {
        [T::of(0.0); 2]
    }
    #[inline]
    fn update(&self, x: &[T; 2], r: T, ts: T) -> Option<[T; 2]> {
        Some(update(self.r, self.h0, x, r, ts))
    }
}

impl Differentiator for HanTd {
    const NAME: &'static str = "Han TD";
    const PROVENANCE: Provenance = Provenance {
        source:
            "J. Han, \"From PID to active disturbance rejection control\", IEEE Trans. Ind. \
                 Electron. 56(3), 900–906, 2009 (discrete TD with fhan; baseline, not in the paper)",
        approximation: None,
    };
    const DISCRETE: bool = true;

    super::two_state!();

    /// The discrete update with the input at `t` (the scheme does not apply).
    #[inline]
    fn advance(&self, _scheme: Scheme, _t: f64, x: &mut [f64; 2], h: f64, u: StageInputs<f64>) {
        *x = self.update(x, u.start, h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::testing::max_error_after;

    #[test]
    fn every_rule_is_enforced() {
        let p = HanTdParams::DEFAULT;
        for (name, q) in [
            ("r", HanTdParams { r: 0.0, ..p }),
            ("h0", HanTdParams { h0: -0.1, ..p }),
            (
                "h0",
                HanTdParams {
                    h0: f64::INFINITY,
                    ..p
                },
            ),
        ] {
            assert_eq!(HanTd::new(q).unwrap_err().name, name);
        }
    }

    /// r = 100, h0 = h = 0.01, target 1 from rest: far from it, fhan saturates at +r.
    /// Step 1: y = −1, a0 = √801, a = −(√801 − 1)/2, |a| > d = 1 ⇒ fh = 100:
    /// v = (0, 1). Step 2: y = −0.99 ⇒ fh = 100: v = (0.01, 2). Step 3: v = (0.03, 3).
    #[test]
    fn saturated_steps_match_hand_computation() {
        let d = HanTd::new(HanTdParams { r: 100.0, h0: 0.01 }).unwrap();
        let mut v = [0.0, 0.0];
        let mut seen = Vec::new();
        for _ in 0..3 {
            v = d.update(&v, 1.0, 0.01);
            seen.push(v);
        }
        let want = [[0.0, 1.0], [0.01, 2.0], [0.03, 3.0]];
        for (got, want) in seen.iter().zip(want) {
            assert!(
                (got[0] - want[0]).abs() < 1e-15 && (got[1] - want[1]).abs() < 1e-12,
                "{got:?} vs {want:?}"
            );
        }
    }

    /// Target 0.001 from rest, r = 100, h0 = h = 0.01 (d = 1, d0 = 0.01): linear zone.
    /// Step 1: y = −0.001, a = y/h0 = −0.1, fh = −r·a/d = 10: v = (0, 0.1).
    /// Step 2: y = −0.001 + 0.01·0.1 = 0, a = 0.1, fh = −10: v = (0.001, 0).
    /// Step 3: at the target at rest, fh = 0: v stays (0.001, 0) — dead-beat in two steps.
    #[test]
    fn linear_zone_steps_match_hand_computation() {
        let d = HanTd::new(HanTdParams { r: 100.0, h0: 0.01 }).unwrap();
        let v1 = d.update(&[0.0, 0.0], 0.001, 0.01);
        assert!(
            (v1[0] - 0.0).abs() < 1e-18 && (v1[1] - 0.1).abs() < 1e-14,
            "{v1:?}"
        );
        let v2 = d.update(&v1, 0.001, 0.01);
        assert!(
            (v2[0] - 0.001).abs() < 1e-15 && v2[1].abs() < 1e-13,
            "{v2:?}"
        );
        let v3 = d.update(&v2, 0.001, 0.01);
        assert!(
            (v3[0] - 0.001).abs() < 1e-15 && v3[1].abs() < 1e-12,
            "{v3:?}"
        );
    }

    /// The update is what the shared loop runs: `advance` ignores the scheme.
    #[test]
    fn advance_is_the_update_under_any_scheme() {
        let d = HanTd::new(HanTdParams::DEFAULT).unwrap();
        let u = StageInputs {
            start: 0.3,
            mid: 9.0,
            end: -9.0,
        };
        let x = [0.1, -0.2];
        let want = d.update(&x, 0.3, 0.002);
        for scheme in [Scheme::Rk4, Scheme::Euler] {
            let mut y = x;
            d.advance(scheme, 0.0, &mut y, 0.002, u);
            assert_eq!(y, want);
        }
    }

    /// In fhan's linear zone the TD is critically damped with ωn = 1/h0 (500 rad/s), a
    /// lag of 2π·2ω/ωn ≈ 0.16 on sin(2πt); the tracking error leaves that zone
    /// (|y| > r·h0² = 0.004), where the square-root law lags a little more.
    #[test]
    fn converges_to_the_true_derivative_after_its_transient() {
        let d = HanTd::new(HanTdParams::DEFAULT).unwrap();
        let err = max_error_after(&d, 1e-4, 2.0, 0.5);
        assert!(err > 0.1 && err < 0.25, "{err}");
    }
}
