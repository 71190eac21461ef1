//! No tracking differentiator (`"kind": "none"`): the reference is the set-point itself,
//! as the linear ADRC has it.

use serde::{Deserialize, Serialize};

use super::block::{Block, Constant, Parameter, TrackingBlock};
use crate::error::ParamError;
use crate::num::Real;

/// No parameters: the config's object is `{"kind": "none"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoTdParams {}

/// No TD: `v1 = r`, `v2 = 0`; its state stays 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoTd;

impl Block for NoTd {
    type Params = NoTdParams;
    const NAME: &'static str = "none";
    const EXAMPLE: NoTdParams = NoTdParams {};

    fn problems(_: &NoTdParams) -> Vec<ParamError> {
        Vec::new()
    }

    fn validate(_: &NoTdParams) -> Result<Self, Vec<ParamError>> {
        Ok(NoTd)
    }

    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }

    fn constants(&self) -> Vec<Constant> {
        Vec::new()
    }
}

impl TrackingBlock for NoTd {
    const DERIV_DOC: &'static str = "No TD: its state stays 0";
    const REFERENCE_DOC: &'static str =
        "No TD: the reference is the set-point itself, v1 = r, v2 = 0";

    #[inline(always)]
    fn deriv<T: Real>(&self, _: impl Fn(&'static str, f64) -> T, _: &[T; 2], _: T) -> [T; 2] {
        [T::of(0.0), T::of(0.0)]
    }

    #[inline(always)]
    fn reference<T: Real>(&self, _: impl Fn(&'static str, f64) -> T, _: &[T; 2], r: T) -> [T; 2] {
        [r, T::of(0.0)]
    }
}

#[cfg(test)]
mod tests {
    use crate::adrc::{NoTd, Tracking};

    #[test]
    fn the_reference_is_the_setpoint() {
        let td = Tracking::None(NoTd);
        assert_eq!(td.reference(&[9.0, 9.0], 2.0), (2.0, 0.0));
        assert_eq!(td.deriv(&[9.0, 9.0], 2.0), [0.0, 0.0]);
        let p: crate::control_spec::TrackingSpec =
            serde_json::from_str(r#"{"kind": "none"}"#).unwrap();
        assert_eq!(serde_json::to_string(&p).unwrap(), r#"{"kind":"none"}"#);
        assert!(serde_json::from_str::<crate::control_spec::TrackingSpec>(
            r#"{"kind": "none", "r": 1}"#
        )
        .is_err());
    }
}
