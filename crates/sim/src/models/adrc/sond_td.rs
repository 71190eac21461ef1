//! The paper's SOND as the controller's tracking differentiator (`"kind": "sond"`): the
//! differentiator's own model and ODE ([`crate::differentiator::Sond`]), the set-point as
//! its input, `v1 = b/(1−a)·x1` and `v2 = b/(1−a)·x2` its output.

use super::block::{self, Block, Constant, Parameter, TrackingBlock, Unit};
use crate::differentiator::sond::SondConstants;
use crate::differentiator::{Sond, SondParams};
use crate::error::ParamError;
use crate::num::Real;

impl Block for Sond {
    type Params = SondParams;
    const NAME: &'static str = "SOND";
    const EXAMPLE: SondParams = SondParams::PAPER;

    fn problems(p: &SondParams) -> Vec<ParamError> {
        Sond::problems(p)
    }

    fn validate(p: &SondParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, Sond::problems, Sond::new)
    }

    fn parameters(&self) -> Vec<Parameter> {
        let p = self.params();
        block::parameters([
            ("a", p.a, Unit::Fixed("-")),
            ("b", p.b, Unit::Fixed("-")),
            ("c", p.c, Unit::Output),
            ("rho", p.rho, Unit::Fixed("rad/s")),
        ])
    }

    /// The ODE's constants as the model derives them, the signs taken out for the
    /// exported names (as the differentiator's sampled law, `sim::sampled::Law`, names
    /// them), and the output scale.
    fn constants(&self) -> Vec<Constant> {
        let k = Sond::constants(self); // the model's inherent `SondConstants`
        block::constants([
            ("td_b", k.b, "b"),
            ("td_one_minus_a", -k.neg_g, "1 - a"),
            ("td_inv_c", k.inv_c, "1/c"),
            ("td_rho2", -k.neg_rho2, "rho^2"),
            ("td_rho", -k.neg_rho, "rho"),
            ("td_scale", self.scale(), "b/(1 - a): v = scale*x"),
        ])
    }
}

impl TrackingBlock for Sond {
    const DERIV_DOC: &'static str = "TD (SOND, eq. 1) on the set-point r: x1' = x2, \
                                     x2' = -rho^2*tanh((b*x1 - (1 - a)*r)/c) - rho*x2";
    const REFERENCE_DOC: &'static str =
        "TD output: the reference v1 = b/(1 - a)*x1 and its derivative v2 = b/(1 - a)*x2";

    /// The SOND's one ODE (`SondConstants::ode`); in f64 the negations of negated
    /// constants are exact, so this is the model's own `deriv` bit for bit.
    #[inline(always)]
    fn deriv<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], r: T) -> [T; 2] {
        let c = Sond::constants(self); // the model's inherent `SondConstants`
        SondConstants {
            b: k("td_b", c.b),
            neg_g: -k("td_one_minus_a", -c.neg_g),
            inv_c: k("td_inv_c", c.inv_c),
            neg_rho2: -k("td_rho2", -c.neg_rho2),
            neg_rho: -k("td_rho", -c.neg_rho),
        }
        .ode(x, r)
    }

    #[inline(always)]
    fn reference<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], _: T) -> [T; 2] {
        let scale = k("td_scale", self.scale());
        [scale * x[0], scale * x[1]]
    }
}

#[cfg(test)]
mod tests {
    use crate::adrc::Tracking;
    use crate::differentiator::{Sond, SondParams};
    use crate::System;

    #[test]
    fn references_and_the_models_own_ode() {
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
        assert!(td.deriv(&[x1, 0.0], 1.0)[1].abs() < 1e-12);
        // the block's ODE is the differentiator's, bit for bit
        for (x, r) in [([0.3, -2.0], 1.0), ([1e-3, 40.0], -0.7), ([x1, 0.0], 1.0)] {
            assert_eq!(td.deriv(&x, r), s.deriv(0.0, &x, r));
        }
    }
}
