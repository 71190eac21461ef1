//! Han's tracking differentiator as a controller block (`"kind": "han"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, Parameter, TrackingBlock, Unit};
use crate::error::{broken, check, ParamError};
use crate::nonlinear::fhan;
use crate::num::Real;

/// Han's tracking differentiator as an ODE: `v1' = v2`, `v2' = fhan(v1 − r, v2, r0, h0)`.
/// The parameters are the validated block (there is nothing to derive).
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

impl Block for HanTdParams {
    type Params = HanTdParams;
    const NAME: &'static str = "Han TD";
    const EXAMPLE: HanTdParams = HanTdParams { r: 20.0, h0: 0.01 };

    fn problems(p: &HanTdParams) -> Vec<ParamError> {
        p.problems()
    }

    fn validate(p: &HanTdParams) -> Result<Self, Vec<ParamError>> {
        let e = p.problems();
        if e.is_empty() {
            Ok(*p)
        } else {
            Err(e)
        }
    }

    fn parameters(&self) -> Vec<Parameter> {
        block::parameters([
            ("r", self.r, Unit::Accel),
            ("h0", self.h0, Unit::Fixed("s")),
        ])
    }

    fn constants(&self) -> Vec<Constant> {
        block::constants([("td_r", self.r, "r"), ("td_h0", self.h0, "h0")])
    }
}

impl TrackingBlock for HanTdParams {
    const DERIV_DOC: &'static str = "TD (Han's, as an ODE) on the set-point r: v1' = v2, \
                                     v2' = fhan(v1 - r, v2, r0, h0)";
    const REFERENCE_DOC: &'static str =
        "TD output: the reference v1 and its derivative v2 are its state";

    #[inline(always)]
    fn deriv<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], r: T) -> [T; 2] {
        han_deriv(k("td_r", self.r), k("td_h0", self.h0), x, r)
    }

    #[inline(always)]
    fn reference<T: Real>(&self, _: impl Fn(&'static str, f64) -> T, x: &[T; 2], _: T) -> [T; 2] {
        *x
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
    use crate::adrc::{HanTdParams, Tracking};

    #[test]
    fn by_hand() {
        let han = Tracking::Han(HanTdParams { r: 1.0, h0: 0.1 });
        assert_eq!(han.deriv(&[0.0, 0.0], 1.0), [0.0, 1.0]);
        assert_eq!(han.reference(&[0.25, -0.5], 3.0), (0.25, -0.5));
        assert_eq!(HanTdParams { r: 0.0, h0: -1.0 }.problems().len(), 2);
    }
}
