//! The linear extended state observer with Gao's bandwidth parameterisation
//! (`"kind": "leso"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, ObserverBlock, Parameter, Unit};
use crate::error::{check, first, ParamError};
use crate::num::Real;

/// LESO parameters: β1 = 3ωo, β2 = 3ωo², β3 = ωo³ (Gao 2003; methods.md §8).
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `omega_o` | rad/s (observer bandwidth: all three poles at −ωo) | > 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LesoParams {
    /// Observer bandwidth ωo.
    pub omega_o: f64,
}

/// A validated LESO, innovation `ỹ = y − z1`:
///
/// ```text
/// z1' = z2 + β1·ỹ,   z2' = z3 + b0·u + β2·ỹ,   z3' = β3·ỹ
/// ```
///
/// ```
/// use sim::adrc::{Leso, LesoParams};
/// let o = Leso::new(LesoParams { omega_o: 10.0 }).unwrap();
/// assert_eq!(o.gains(), [30.0, 300.0, 1000.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leso {
    p: LesoParams,
    beta: [f64; 3],
}

impl Leso {
    /// Validate ωo > 0.
    pub fn new(p: LesoParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        let w = p.omega_o;
        Ok(Self {
            p,
            beta: [3.0 * w, 3.0 * w * w, w * w * w],
        })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &LesoParams) -> Vec<ParamError> {
        check("omega_o", p.omega_o, p.omega_o > 0.0, "must be > 0 rad/s")
            .err()
            .into_iter()
            .collect()
    }

    /// The parameters it was built from.
    pub fn params(&self) -> LesoParams {
        self.p
    }

    /// [β1, β2, β3].
    pub fn gains(&self) -> [f64; 3] {
        self.beta
    }

    /// z' for measurement `y`, applied control `u` and input gain `b0`.
    #[inline]
    pub fn deriv(&self, z: &[f64; 3], y: f64, u: f64, b0: f64) -> [f64; 3] {
        leso_deriv(self.beta, z, y, u, b0)
    }
}

impl Block for Leso {
    type Params = LesoParams;
    const NAME: &'static str = "LESO";
    const EXAMPLE: LesoParams = LesoParams { omega_o: 50.0 };

    fn problems(p: &LesoParams) -> Vec<ParamError> {
        Leso::problems(p)
    }

    fn validate(p: &LesoParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, Leso::problems, Leso::new)
    }

    fn parameters(&self) -> Vec<Parameter> {
        block::parameters([("omega_o", self.p.omega_o, Unit::Fixed("rad/s"))])
    }

    /// The gains as [`Leso::new`] derives them.
    fn constants(&self) -> Vec<Constant> {
        let [b1, b2, b3] = self.beta;
        block::constants([
            ("eso_beta1", b1, "3*omega_o"),
            ("eso_beta2", b2, "3*omega_o^2"),
            ("eso_beta3", b3, "omega_o^3"),
        ])
    }
}

impl ObserverBlock for Leso {
    const DOC: &'static str = "LESO: innovation e = y - z1, z1' = z2 + beta1*e, \
                               z2' = z3 + b0*u + beta2*e, z3' = beta3*e";

    #[inline(always)]
    fn deriv<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        z: &[T; 3],
        y: T,
        u: T,
        b0: T,
    ) -> [T; 3] {
        let [b1, b2, b3] = self.beta;
        let beta = [k("eso_beta1", b1), k("eso_beta2", b2), k("eso_beta3", b3)];
        leso_deriv(beta, z, y, u, b0)
    }
}

/// LESO's z' written once over the number type (the f64 block and the code generators'
/// tracer), with gains `beta`.
#[inline(always)]
pub fn leso_deriv<T: Real>(beta: [T; 3], z: &[T; 3], y: T, u: T, b0: T) -> [T; 3] {
    eso_deriv(beta, (y - z[0]).named("e"), z, u, b0)
}

/// The extended state observer's z' with innovation `g` (the error itself for LESO, its
/// nonlinear function for SMESO): `[z2 + β1·g, z3 + b0·u + β2·g, β3·g]`.
#[inline(always)]
pub(crate) fn eso_deriv<T: Real>(beta: [T; 3], g: T, z: &[T; 3], u: T, b0: T) -> [T; 3] {
    [z[1] + beta[0] * g, z[2] + b0 * u + beta[1] * g, beta[2] * g]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{rk4_step, StageInputs};
    use crate::System;

    struct Free(Leso);
    impl System<3> for Free {
        type Input = ();
        fn deriv(&self, _t: f64, z: &[f64; 3], _: ()) -> [f64; 3] {
            self.0.deriv(z, 0.0, 0.0, 1.0)
        }
    }

    /// y ≡ 0, z(0) = [1, 0, 0]: the error dynamics have the triple pole −ωo, so
    /// z1(t) = e^{−ωo t}·(1 − 2ωo t + ωo² t²/2).
    #[test]
    fn error_dynamics_have_a_triple_pole_at_minus_omega_o() {
        let w = 20.0;
        let sys = Free(Leso::new(LesoParams { omega_o: w }).unwrap());
        let h = 1e-4;
        let u = StageInputs {
            start: (),
            mid: (),
            end: (),
        };
        let mut z = [1.0, 0.0, 0.0];
        let mut worst: f64 = 0.0;
        for k in 1..=5000 {
            z = rk4_step(&sys, 0.0, &z, h, u);
            let t = k as f64 * h;
            let exact = (-w * t).exp() * (1.0 - 2.0 * w * t + 0.5 * w * w * t * t);
            worst = worst.max((z[0] - exact).abs());
        }
        assert!(worst < 1e-9, "{worst}");
    }
}
