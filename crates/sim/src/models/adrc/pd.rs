//! Linear ADRC's PD by bandwidth (Gao 2003) as a nominal law (`"kind": "pd"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, LawBlock, Parameter, Unit};
use crate::error::{check, ParamError};
use crate::num::Real;

/// Linear ADRC's PD by bandwidth (Gao 2003): `u0 = ωc²·e0 + 2ωc·e1`. The parameters are
/// the validated block.
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `omega_c` | rad/s (closed-loop bandwidth) | > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PdParams {
    /// Controller bandwidth ωc: kp = ωc², kd = 2ωc.
    pub omega_c: f64,
}

impl PdParams {
    /// Check ωc > 0.
    pub fn problems(&self) -> Vec<ParamError> {
        check(
            "omega_c",
            self.omega_c,
            self.omega_c > 0.0,
            "must be > 0 rad/s",
        )
        .err()
        .into_iter()
        .collect()
    }

    /// u0 = kp·e0 + kd·e1.
    #[inline]
    pub fn u0(&self, e0: f64, e1: f64) -> f64 {
        pd_u0(self.omega_c, e0, e1)
    }
}

impl Block for PdParams {
    type Params = PdParams;
    const NAME: &'static str = "PD";
    const EXAMPLE: PdParams = PdParams { omega_c: 10.0 };

    fn problems(p: &PdParams) -> Vec<ParamError> {
        p.problems()
    }

    fn validate(p: &PdParams) -> Result<Self, Vec<ParamError>> {
        let e = p.problems();
        if e.is_empty() {
            Ok(*p)
        } else {
            Err(e)
        }
    }

    fn parameters(&self) -> Vec<Parameter> {
        block::parameters([("omega_c", self.omega_c, Unit::Fixed("rad/s"))])
    }

    fn constants(&self) -> Vec<Constant> {
        block::constants([("law_omega_c", self.omega_c, "omega_c")])
    }
}

impl LawBlock for PdParams {
    const DOC: &'static str = "PD by bandwidth: u0 = wc^2*e0 + 2*wc*e1";

    #[inline(always)]
    fn u0<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, e0: T, e1: T, _: T) -> T {
        pd_u0(k("law_omega_c", self.omega_c), e0, e1)
    }
}

/// The PD by bandwidth written once over the number type: `ωc·(ωc·e0 + 2·e1)`.
#[inline(always)]
pub fn pd_u0<T: Real>(omega_c: T, e0: T, e1: T) -> T {
    omega_c * (omega_c * e0 + T::of(2.0) * e1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_hand() {
        let pd = PdParams { omega_c: 10.0 };
        assert_eq!(pd.u0(0.1, 0.5), 100.0 * 0.1 + 20.0 * 0.5);
        assert_eq!(PdParams { omega_c: 0.0 }.problems()[0].name, "omega_c");
    }
}
