//! Han's nonlinear state error feedback (NLSEF) with `fal`, the classic ADRC's control law.

use serde::{Deserialize, Serialize};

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

/// Linear ADRC's PD by bandwidth (Gao 2003): `u0 = ωc²·e0 + 2ωc·e1`.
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

/// Han's NLSEF written once over the number type (the f64 block and the code
/// generators' tracer); each gain read as `c(name, value)`.
#[inline(always)]
pub fn nlsef_u0<T: Real>(p: &NlsefParams, c: impl Fn(&'static str, f64) -> T, e0: T, e1: T) -> T {
    let delta = c("delta", p.delta);
    c("beta1", p.beta1) * fal(e0, c("alpha1", p.alpha1), delta)
        + c("beta2", p.beta2) * fal(e1, c("alpha2", p.alpha2), delta)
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
        let pd = PdParams { omega_c: 10.0 };
        assert_eq!(pd.u0(0.1, 0.5), 100.0 * 0.1 + 20.0 * 0.5);
        assert_eq!(PdParams { omega_c: 0.0 }.problems()[0].name, "omega_c");
        let bad = NlsefParams {
            delta: 0.0,
            ..c.params()
        };
        assert_eq!(Nlsef::problems(&bad)[0].name, "delta");
    }
}
