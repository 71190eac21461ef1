//! The tracking differentiator in front of the controller: it shapes the set-point r
//! into a reference v1 and its derivative v2.

use serde::{Deserialize, Serialize};

use crate::differentiator::Sond;
use crate::error::{broken, check, ParamError};
use crate::nonlinear::fhan;
use crate::num::Real;
use crate::System;

/// Han's tracking differentiator as an ODE: `v1' = v2`, `v2' = fhan(v1 − r, v2, r0, h0)`.
///
/// Han's TD is a discrete algorithm (`v ← v + h·…` with `fhan`'s own `h0`); in continuous
/// mode this is its continuous form, integrated like every other state; in sampled mode
/// with forward Euler at period Ts and `h0 = Ts` it is exactly Han's discrete TD.
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `r` | rad/s³ (bound on the reference's acceleration v2') | > 0 |
/// | `h0` | s (filter factor of `fhan`) | > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HanTdParams {
    /// Speed factor r0 of `fhan`.
    pub r: f64,
    /// Filter factor h0 of `fhan`.
    pub h0: f64,
}

impl HanTdParams {
    /// Every rule the parameters break.
    pub fn problems(&self) -> Vec<ParamError> {
        broken([
            check("r", self.r, self.r > 0.0, "must be > 0"),
            check("h0", self.h0, self.h0 > 0.0, "must be > 0 s"),
        ])
    }
}

/// A validated tracking differentiator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tracking {
    /// The paper's SOND: v1 = b/(1−a)·x1, v2 = b/(1−a)·x2.
    Sond(Sond),
    /// Han's TD (see [`HanTdParams`]).
    Han(HanTdParams),
    /// No TD: v1 = r, v2 = 0 (the linear ADRC acts on the set-point itself).
    None,
}

impl Tracking {
    /// Display name.
    pub fn name(&self) -> &'static str {
        match self {
            Tracking::Sond(_) => "SOND",
            Tracking::Han(_) => "Han TD",
            Tracking::None => "none",
        }
    }

    /// The state's time derivative for set-point `r`.
    #[inline(always)]
    pub fn deriv(&self, t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        match self {
            Tracking::Sond(s) => s.deriv(t, x, r),
            Tracking::Han(p) => han_deriv(p.r, p.h0, x, r),
            Tracking::None => [0.0, 0.0],
        }
    }

    /// (v1, v2) held in state `x`, for set-point `r`.
    #[inline(always)]
    pub fn reference(&self, x: &[f64; 2], r: f64) -> (f64, f64) {
        match self {
            Tracking::Sond(s) => (s.scale() * x[0], s.scale() * x[1]),
            Tracking::Han(_) => (x[0], x[1]),
            Tracking::None => (r, 0.0),
        }
    }
}

/// Han's TD as an ODE, written once over the number type (the f64 block and the code
/// generators' tracer): `v1' = v2`, `v2' = fhan(v1 − r, v2, r0, h0)`.
#[inline(always)]
pub fn han_deriv<T: Real>(r0: T, h0: T, x: &[T; 2], r: T) -> [T; 2] {
    [x[1], fhan(x[0] - r, x[1], r0, h0)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::SondParams;

    #[test]
    fn references() {
        let s = Sond::new(SondParams {
            a: 0.1055,
            b: 4.5528,
            c: 12.7228,
            rho: 13.2749,
        })
        .unwrap();
        let td = Tracking::Sond(s);
        let (v1, v2) = td.reference(&[0.5, 1.0], 3.0);
        assert!((v1 - 0.5 * 4.5528 / 0.8945).abs() < 1e-12);
        assert!((v2 - 4.5528 / 0.8945).abs() < 1e-12);
        // at rest on the set-point the SOND does not move: b·x1 = (1−a)·r
        let x1 = 0.8945 / 4.5528;
        assert!(td.deriv(0.0, &[x1, 0.0], 1.0)[1].abs() < 1e-12);
        assert_eq!(Tracking::None.reference(&[9.0, 9.0], 2.0), (2.0, 0.0));
        let han = Tracking::Han(HanTdParams { r: 1.0, h0: 0.1 });
        assert_eq!(han.deriv(0.0, &[0.0, 0.0], 1.0), [0.0, 1.0]);
        assert_eq!(HanTdParams { r: 0.0, h0: -1.0 }.problems().len(), 2);
    }
}
