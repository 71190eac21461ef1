//! The paper's sliding-mode extended state observer (SMESO, its first eq. 10;
//! `"kind": "smeso"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, ObserverBlock, Parameter, Unit};
use crate::error::{broken, check, first, ParamError};
use crate::num::Real;

use super::leso::eso_deriv;

/// SMESO parameters (the paper's Section VI values in [`SmesoParams::PAPER`]).
///
/// | field | unit | valid range | paper |
/// |---|---|---|---|
/// | `k_alpha` | – | > 0 | 0.7511 |
/// | `alpha` | – | 0 < α < 1 | 0.7490 |
/// | `k_beta` | – | > 0 | 1.8629 |
/// | `beta` | – | ≥ 0 | 0.0331 |
/// | `beta1` | 1/s | > 0 | 19.403 |
/// | `beta2` | 1/s² | > 0 | 1084.9393 |
/// | `beta3` | 1/s³ | > 0 | 1880.1690 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SmesoParams {
    /// Weight Kα of the fractional-power term.
    pub k_alpha: f64,
    /// Power α of the fractional-power term `sig(ỹ, α)`.
    pub alpha: f64,
    /// Weight Kβ of the near-linear term.
    pub k_beta: f64,
    /// Power β of the near-linear term `|ỹ|^β·ỹ`.
    pub beta: f64,
    /// Injection gain into z1.
    pub beta1: f64,
    /// Injection gain into z2.
    pub beta2: f64,
    /// Injection gain into z3.
    pub beta3: f64,
}

impl SmesoParams {
    /// The paper's Section VI values.
    pub const PAPER: SmesoParams = SmesoParams {
        k_alpha: 0.7511,
        alpha: 0.7490,
        k_beta: 1.8629,
        beta: 0.0331,
        beta1: 19.403,
        beta2: 1084.9393,
        beta3: 1880.1690,
    };
}

/// A validated SMESO, innovation `ỹ = y − z1`:
///
/// ```text
/// g(ỹ) = Kα·sig(ỹ, α) + Kβ·|ỹ|^β·ỹ
/// z1' = z2 + β1·g,   z2' = z3 + b0·u + β2·g,   z3' = β3·g
/// ```
///
/// With α < 1 the slope of g is unbounded at ỹ = 0, so near convergence the observer is
/// stiff: a fixed step settles into a chatter whose size shrinks with the step.
///
/// ```
/// use sim::adrc::{Smeso, SmesoParams};
/// let o = Smeso::new(SmesoParams::PAPER).unwrap();
/// assert_eq!(o.deriv(&[0.0; 3], 0.0, 0.0, 1.0), [0.0; 3]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smeso {
    p: SmesoParams,
}

impl Smeso {
    /// Validate (see [`SmesoParams`]).
    pub fn new(p: SmesoParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self { p })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &SmesoParams) -> Vec<ParamError> {
        broken([
            check("k_alpha", p.k_alpha, p.k_alpha > 0.0, "must be > 0"),
            check(
                "alpha",
                p.alpha,
                p.alpha > 0.0 && p.alpha < 1.0,
                "must satisfy 0 < alpha < 1",
            ),
            check("k_beta", p.k_beta, p.k_beta > 0.0, "must be > 0"),
            check("beta", p.beta, p.beta >= 0.0, "must be ≥ 0"),
            check("beta1", p.beta1, p.beta1 > 0.0, "must be > 0"),
            check("beta2", p.beta2, p.beta2 > 0.0, "must be > 0"),
            check("beta3", p.beta3, p.beta3 > 0.0, "must be > 0"),
        ])
    }

    /// The parameters it was built from.
    pub fn params(&self) -> SmesoParams {
        self.p
    }

    /// The innovation function g(ỹ).
    #[inline]
    pub fn g(&self, e: f64) -> f64 {
        smeso_g(&self.p, |_, v| v, e)
    }

    /// z' for measurement `y`, applied control `u` and input gain `b0`.
    #[inline]
    pub fn deriv(&self, z: &[f64; 3], y: f64, u: f64, b0: f64) -> [f64; 3] {
        smeso_deriv(&self.p, |_, v| v, z, y, u, b0)
    }
}

impl Block for Smeso {
    type Params = SmesoParams;
    const NAME: &'static str = "SMESO";
    const EXAMPLE: SmesoParams = SmesoParams::PAPER;

    fn problems(p: &SmesoParams) -> Vec<ParamError> {
        Smeso::problems(p)
    }

    fn validate(p: &SmesoParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, Smeso::problems, Smeso::new)
    }

    fn parameters(&self) -> Vec<Parameter> {
        let p = self.p;
        block::parameters([
            ("k_alpha", p.k_alpha, Unit::Fixed("-")),
            ("alpha", p.alpha, Unit::Fixed("-")),
            ("k_beta", p.k_beta, Unit::Fixed("-")),
            ("beta", p.beta, Unit::Fixed("-")),
            ("beta1", p.beta1, Unit::Fixed("1/s")),
            ("beta2", p.beta2, Unit::Fixed("1/s^2")),
            ("beta3", p.beta3, Unit::Fixed("1/s^3")),
        ])
    }

    fn constants(&self) -> Vec<Constant> {
        let p = self.p;
        block::constants([
            ("eso_k_alpha", p.k_alpha, "k_alpha"),
            ("eso_alpha", p.alpha, "alpha"),
            ("eso_k_beta", p.k_beta, "k_beta"),
            ("eso_beta", p.beta, "beta"),
            ("eso_beta1", p.beta1, "beta1"),
            ("eso_beta2", p.beta2, "beta2"),
            ("eso_beta3", p.beta3, "beta3"),
        ])
    }
}

impl ObserverBlock for Smeso {
    const DOC: &'static str = "SMESO (eq. 10): innovation e = y - z1, \
                               g = Ka*sig(e, alpha) + Kb*|e|^beta*e, z1' = z2 + beta1*g, \
                               z2' = z3 + b0*u + beta2*g, z3' = beta3*g";

    #[inline(always)]
    fn deriv<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        z: &[T; 3],
        y: T,
        u: T,
        b0: T,
    ) -> [T; 3] {
        smeso_deriv(&self.p, k, z, y, u, b0)
    }
}

/// SMESO's innovation function written once over the number type (the f64 block and the
/// code generators' tracer); each gain read as `c(name, value)` under its generated name
/// (`eso_k_alpha`).
#[inline(always)]
pub fn smeso_g<T: Real>(p: &SmesoParams, c: impl Fn(&'static str, f64) -> T, e: T) -> T {
    c("eso_k_alpha", p.k_alpha) * e.fast_sig(c("eso_alpha", p.alpha))
        + c("eso_k_beta", p.k_beta) * e.abs().fast_powf(c("eso_beta", p.beta)) * e
}

/// SMESO's z' written once over the number type: the extended observer driven by g(y − z1).
#[inline(always)]
pub fn smeso_deriv<T: Real>(
    p: &SmesoParams,
    c: impl Fn(&'static str, f64) -> T,
    z: &[T; 3],
    y: T,
    u: T,
    b0: T,
) -> [T; 3] {
    let g = smeso_g(p, &c, (y - z[0]).named("e")).named("g");
    let beta = [
        c("eso_beta1", p.beta1),
        c("eso_beta2", p.beta2),
        c("eso_beta3", p.beta3),
    ];
    eso_deriv(beta, g, z, u, b0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{rk4_step, StageInputs};
    use crate::System;

    /// The observer alone, fed the output of ÿ = f0 (u = 0): y = f0·t²/2.
    struct Fed(Smeso, f64);
    impl System<3> for Fed {
        type Input = ();
        fn deriv(&self, t: f64, z: &[f64; 3], _: ()) -> [f64; 3] {
            self.0.deriv(z, 0.5 * self.1 * t * t, 0.0, 1.0)
        }
    }

    #[test]
    fn estimates_a_constant_total_disturbance() {
        let f0 = -3.0;
        let sys = Fed(Smeso::new(SmesoParams::PAPER).unwrap(), f0);
        let h = 1e-3;
        let mut z = [0.0; 3];
        let u = StageInputs {
            start: (),
            mid: (),
            end: (),
        };
        for k in 0..8000 {
            z = rk4_step(&sys, k as f64 * h, &z, h, u);
        }
        let t = 8.0;
        assert!((z[0] - 0.5 * f0 * t * t).abs() < 1e-4, "{z:?}");
        assert!((z[1] - f0 * t).abs() < 1e-2, "{z:?}");
        assert!((z[2] - f0).abs() < 2e-2, "{z:?}");
    }

    #[test]
    fn g_by_hand_and_rules() {
        let o = Smeso::new(SmesoParams::PAPER).unwrap();
        let e: f64 = 0.04;
        let g = 0.7511 * e.powf(0.7490) + 1.8629 * e.powf(0.0331) * e;
        assert!((o.g(e) - g).abs() < 1e-15);
        assert_eq!(o.g(-e), -g);
        let bad = SmesoParams {
            alpha: 1.0,
            beta3: 0.0,
            ..SmesoParams::PAPER
        };
        let names: Vec<_> = Smeso::problems(&bad).iter().map(|e| e.name).collect();
        assert_eq!(names, ["alpha", "beta3"]);
    }
}
