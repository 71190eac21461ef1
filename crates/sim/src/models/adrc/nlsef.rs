//! Han's nonlinear state error feedback (NLSEF) with `fal`, the classic ADRC's control law
//! (`"kind": "nlsef"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, LawBlock, Parameter, Unit};
use crate::error::{check, first, ParamError};
use crate::nonlinear::fal;
use crate::num::Real;

/// NLSEF gains: `u0 = β1·fal(e0, α1, δ) + β2·fal(e1, α2, δ)` (J. Han, IEEE TIE 56(3), 2009).
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `beta1` | 1/s² (on a speed error, for u0 in rad/s³) | > 0 |
/// | `beta2` | 1/s | > 0 |
/// | `alpha1`, `alpha2` | – | > 0 (Han: 0 < α1 < 1 < α2) |
/// | `delta` | rad/s | > 0: width of `fal`'s linear region |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NlsefParams {
    /// Gain on e0 = v1 − z1.
    pub beta1: f64,
    /// Gain on e1 = v2 − z2.
    pub beta2: f64,
    /// Power on e0.
    pub alpha1: f64,
    /// Power on e1.
    pub alpha2: f64,
    /// Linear-region half-width of `fal`.
    pub delta: f64,
}

/// A validated NLSEF.
///
/// ```
/// use sim::adrc::{Nlsef, NlsefParams};
/// let c = Nlsef::new(NlsefParams { beta1: 100.0, beta2: 20.0, alpha1: 0.75, alpha2: 1.25, delta: 0.05 }).unwrap();
/// assert_eq!(c.u0(0.0, 0.0), 0.0);
/// assert!((c.u0(1.0, 0.0) - 100.0).abs() < 1e-12); // fal(1, α, δ) = 1 outside |e| ≤ δ
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nlsef {
    p: NlsefParams,
}

impl Nlsef {
    /// Validate: every field > 0 and finite.
    pub fn new(p: NlsefParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self { p })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &NlsefParams) -> Vec<ParamError> {
        [
            ("beta1", p.beta1),
            ("beta2", p.beta2),
            ("alpha1", p.alpha1),
            ("alpha2", p.alpha2),
            ("delta", p.delta),
        ]
        .into_iter()
        .filter_map(|(name, v)| check(name, v, v > 0.0, "must be > 0").err())
        .collect()
    }

    /// The parameters it was built from.
    pub fn params(&self) -> NlsefParams {
        self.p
    }

    /// The nominal control u0 from e0 = v1 − z1 and e1 = v2 − z2.
    #[inline]
    pub fn u0(&self, e0: f64, e1: f64) -> f64 {
        nlsef_u0(&self.p, |_, v| v, e0, e1)
    }
}

impl Block for Nlsef {
    type Params = NlsefParams;
    const NAME: &'static str = "NLSEF";
    const EXAMPLE: NlsefParams = NlsefParams {
        beta1: 100.0,
        beta2: 20.0,
        alpha1: 0.75,
        alpha2: 1.25,
        delta: 0.05,
    };

    fn problems(p: &NlsefParams) -> Vec<ParamError> {
        Nlsef::problems(p)
    }

    fn validate(p: &NlsefParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, Nlsef::problems, Nlsef::new)
    }

    fn parameters(&self) -> Vec<Parameter> {
        let p = self.p;
        block::parameters([
            ("beta1", p.beta1, Unit::Fixed("1/s^2")),
            ("beta2", p.beta2, Unit::Fixed("1/s")),
            ("alpha1", p.alpha1, Unit::Fixed("-")),
            ("alpha2", p.alpha2, Unit::Fixed("-")),
            ("delta", p.delta, Unit::Output),
        ])
    }

    fn constants(&self) -> Vec<Constant> {
        let p = self.p;
        block::constants([
            ("law_beta1", p.beta1, "beta1"),
            ("law_beta2", p.beta2, "beta2"),
            ("law_alpha1", p.alpha1, "alpha1"),
            ("law_alpha2", p.alpha2, "alpha2"),
            ("law_delta", p.delta, "delta"),
        ])
    }
}

impl LawBlock for Nlsef {
    const DOC: &'static str =
        "NLSEF (Han): u0 = beta1*fal(e0, alpha1, delta) + beta2*fal(e1, alpha2, delta)";

    #[inline(always)]
    fn u0<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, e0: T, e1: T, _: T) -> T {
        nlsef_u0(&self.p, k, e0, e1)
    }
}

/// Han's NLSEF written once over the number type (the f64 block and the code
/// generators' tracer); each gain read as `c(name, value)` under its generated name
/// (`law_beta1`).
#[inline(always)]
pub fn nlsef_u0<T: Real>(p: &NlsefParams, c: impl Fn(&'static str, f64) -> T, e0: T, e1: T) -> T {
    let delta = c("law_delta", p.delta);
    c("law_beta1", p.beta1) * fal(e0, c("law_alpha1", p.alpha1), delta)
        + c("law_beta2", p.beta2) * fal(e1, c("law_alpha2", p.alpha2), delta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fal_regions_by_hand() {
        let c = Nlsef::new(NlsefParams {
            beta1: 2.0,
            beta2: 3.0,
            alpha1: 0.5,
            alpha2: 1.5,
            delta: 0.04,
        })
        .unwrap();
        // e0 = 0.01 inside δ: 0.01/0.04^0.5 = 0.05; e1 = 0.25 outside: 0.25^1.5 = 0.125
        assert!((c.u0(0.01, 0.25) - (2.0 * 0.05 + 3.0 * 0.125)).abs() < 1e-12);
        let bad = NlsefParams {
            delta: 0.0,
            ..c.params()
        };
        assert_eq!(Nlsef::problems(&bad)[0].name, "delta");
    }
}
