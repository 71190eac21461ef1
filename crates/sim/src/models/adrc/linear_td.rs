//! A linear second-order tracking differentiator on the set-point (`"kind": "linear"`):
//! the differentiator's linear TD ([`crate::differentiator::LinearTd`]: its parameters,
//! rules and ODE) as the controller's TD.

use super::block::{self, Block, Constant, Parameter, TrackingBlock, Unit};
use crate::differentiator::linear_td::ode;
use crate::differentiator::{LinearTd, LinearTdParams};
use crate::error::ParamError;
use crate::num::Real;

/// A validated linear TD on the set-point r:
///
/// ```text
/// v1' = v2,   v2' = ωn²·(r − v1) − 2ζωn·v2
/// ```
///
/// so that `V1/R = ωn²/(s² + 2ζωn·s + ωn²)` and v2 = v1'. Its state is (v1, v2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTracking {
    p: LinearTdParams,
    wn2: f64,
    two_zeta_wn: f64,
}

impl LinearTracking {
    /// Validate (the linear TD's rules: ωn > 0, ζ > 0, both finite) and derive ωn² and
    /// 2ζωn as [`LinearTd::new`] does.
    pub fn new(p: LinearTdParams) -> Result<Self, ParamError> {
        LinearTd::new(p)?;
        Ok(Self {
            p,
            wn2: p.wn * p.wn,
            two_zeta_wn: 2.0 * p.zeta * p.wn,
        })
    }
}

impl Block for LinearTracking {
    type Params = LinearTdParams;
    const NAME: &'static str = "linear TD";
    const EXAMPLE: LinearTdParams = LinearTdParams::DEFAULT;

    fn problems(p: &LinearTdParams) -> Vec<ParamError> {
        LinearTd::problems(p)
    }

    fn validate(p: &LinearTdParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, LinearTd::problems, LinearTracking::new)
    }

    fn parameters(&self) -> Vec<Parameter> {
        block::parameters([
            ("wn", self.p.wn, Unit::Fixed("rad/s")),
            ("zeta", self.p.zeta, Unit::Fixed("-")),
        ])
    }

    fn constants(&self) -> Vec<Constant> {
        block::constants([
            ("td_wn2", self.wn2, "wn^2"),
            ("td_two_zeta_wn", self.two_zeta_wn, "2*zeta*wn"),
        ])
    }
}

impl TrackingBlock for LinearTracking {
    const DERIV_DOC: &'static str = "TD (linear, second order) on the set-point r: v1' = v2, \
                                     v2' = wn^2*(r - v1) - 2*zeta*wn*v2";
    const REFERENCE_DOC: &'static str =
        "TD output: the reference v1 and its derivative v2 are its state";

    #[inline(always)]
    fn deriv<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], r: T) -> [T; 2] {
        ode(
            k("td_wn2", self.wn2),
            k("td_two_zeta_wn", self.two_zeta_wn),
            x,
            r,
        )
    }

    #[inline(always)]
    fn reference<T: Real>(&self, _: impl Fn(&'static str, f64) -> T, x: &[T; 2], _: T) -> [T; 2] {
        *x
    }
}

#[cfg(test)]
mod tests {
    use crate::adrc::Tracking;
    use crate::control_spec::TrackingSpec;
    use crate::integrate::{rk4_step, StageInputs};
    use crate::System;

    struct Td(Tracking);
    impl System<2> for Td {
        type Input = f64;
        fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
            self.0.deriv(x, r)
        }
    }

    /// A unit step from rest: v1 = 1 − e^{−ζωn t}·(cos ωd t + ζ/√(1−ζ²)·sin ωd t) and
    /// v2 = ωn/√(1−ζ²)·e^{−ζωn t}·sin ωd t, ωd = ωn√(1−ζ²) (the underdamped second-order
    /// step response), integrated with RK4 from the config's JSON.
    #[test]
    fn the_step_response_is_the_closed_form() {
        let (wn, zeta) = (20.0, 0.5);
        let spec: TrackingSpec =
            serde_json::from_str(r#"{ "kind": "linear", "wn": 20, "zeta": 0.5 }"#).unwrap();
        let td = spec.build().unwrap();
        assert_eq!((td.kind(), td.name()), ("linear", "linear TD"));
        let sys = Td(td);
        let (h, s) = (1e-4, (1.0f64 - zeta * zeta).sqrt());
        let wd = wn * s;
        let mut x = [0.0; 2];
        let mut worst: f64 = 0.0;
        for k in 1..=5000 {
            x = rk4_step(&sys, 0.0, &x, h, StageInputs::held(1.0));
            let t = k as f64 * h;
            let decay = (-zeta * wn * t).exp();
            let v1 = 1.0 - decay * ((wd * t).cos() + zeta / s * (wd * t).sin());
            let v2 = wn / s * decay * (wd * t).sin();
            let (r1, r2) = td.reference(&x, 1.0);
            worst = worst.max((r1 - v1).abs()).max((r2 - v2).abs() / wn);
        }
        assert!(worst < 1e-10, "{worst}");
        // the rules are the linear TD's, every one listed with its field
        let bad: TrackingSpec =
            serde_json::from_str(r#"{ "kind": "linear", "wn": 0, "zeta": -1 }"#).unwrap();
        let names: Vec<_> = bad.build().unwrap_err().iter().map(|e| e.name).collect();
        assert_eq!(names, ["wn", "zeta"]);
    }
}
