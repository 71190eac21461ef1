//! The paper's improved nonlinear state error feedback (INLSEF, its eqs. 7–9;
//! `"kind": "inlsef"`).

use serde::{Deserialize, Serialize};

use super::block::{self, Block, Constant, LawBlock, Parameter, Unit};
use crate::error::{check, first, ParamError};
use crate::num::Real;

/// INLSEF gains (the paper's Section VI values in [`InlsefParams::PAPER`]).
///
/// u0 is an acceleration (rad/s³ for the speed loop: ÿ ≈ u0); the gains carry whatever
/// unit makes `k·|e|^α` one, which the paper does not state. Every field must be > 0.
///
/// | field | role | paper |
/// |---|---|---|
/// | `k11`, `k12`, `mu1`, `alpha1` | gain and power on e0 = v1 − z1 | 144.2110, 4.7661, 22.6214, 0.5940 |
/// | `k21`, `k22`, `mu2`, `alpha2` | gain and power on e1 = v2 − z2 | 41.3437, 2.3836, 29.4288, 1.1272 |
/// | `k3`, `mu3`, `alpha3` | gain and power on I = ∫e0 dt | 176.3737, 20.6845, 5.6162 |
/// | `delta` | bound of u0 (rad/s³) | 8.8945 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InlsefParams {
    /// Constant part of the gain on e0.
    pub k11: f64,
    /// Error-dependent part of the gain on e0: k12/(1 + exp(μ1·e0²)).
    pub k12: f64,
    /// Constant part of the gain on e1.
    pub k21: f64,
    /// Error-dependent part of the gain on e1.
    pub k22: f64,
    /// Gain of the integral term.
    pub k3: f64,
    /// Bound of the nominal control, rad/s³: u0 = δ·tanh(un/δ).
    pub delta: f64,
    /// Width parameter of the e0 gain.
    pub mu1: f64,
    /// Width parameter of the e1 gain.
    pub mu2: f64,
    /// Width parameter of the integral gain.
    pub mu3: f64,
    /// Power on e0.
    pub alpha1: f64,
    /// Power on e1.
    pub alpha2: f64,
    /// Power on the integral of e0.
    pub alpha3: f64,
}

impl InlsefParams {
    /// The paper's Section VI gains.
    pub const PAPER: InlsefParams = InlsefParams {
        k11: 144.2110,
        k12: 4.7661,
        k21: 41.3437,
        k22: 2.3836,
        k3: 176.3737,
        delta: 8.8945,
        mu1: 22.6214,
        mu2: 29.4288,
        mu3: 20.6845,
        alpha1: 0.5940,
        alpha2: 1.1272,
        alpha3: 5.6162,
    };
}

/// A validated INLSEF:
///
/// ```text
/// k_i(e) = k_i1 + k_i2/(1 + exp(μ_i·e²))
/// un = k1(e0)·sig(e0, α1) + k2(e1)·sig(e1, α2) + k3·sig(I, α3)/(1 + exp(μ3·I²))
/// u0 = δ·tanh(un/δ)
/// ```
///
/// with `e0 = v1 − z1`, `e1 = v2 − z2` and `I = ∫e0 dt`. Eq. 8 as printed ends its
/// components with `sign(e)` and `sign(e^(n))`; each is read as the sign of its own
/// component (methods.md §9).
///
/// ```
/// use sim::adrc::{Inlsef, InlsefParams};
/// let c = Inlsef::new(InlsefParams::PAPER).unwrap();
/// assert_eq!(c.u0(0.0, 0.0, 0.0), 0.0);
/// assert!(c.u0(10.0, 10.0, 10.0) <= InlsefParams::PAPER.delta);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inlsef {
    p: InlsefParams,
}

impl Inlsef {
    /// Validate: every gain, width and power > 0, all finite.
    pub fn new(p: InlsefParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self { p })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &InlsefParams) -> Vec<ParamError> {
        [
            ("k11", p.k11),
            ("k12", p.k12),
            ("k21", p.k21),
            ("k22", p.k22),
            ("k3", p.k3),
            ("delta", p.delta),
            ("mu1", p.mu1),
            ("mu2", p.mu2),
            ("mu3", p.mu3),
            ("alpha1", p.alpha1),
            ("alpha2", p.alpha2),
            ("alpha3", p.alpha3),
        ]
        .into_iter()
        .filter_map(|(name, v)| check(name, v, v > 0.0, "must be > 0").err())
        .collect()
    }

    /// The parameters it was built from.
    pub fn params(&self) -> InlsefParams {
        self.p
    }

    /// The nominal control u0 from the errors e0, e1 and the integral I of e0.
    #[inline]
    pub fn u0(&self, e0: f64, e1: f64, integral: f64) -> f64 {
        inlsef_u0(&self.p, |_, v| v, e0, e1, integral)
    }
}

impl Block for Inlsef {
    type Params = InlsefParams;
    const NAME: &'static str = "INLSEF";
    const EXAMPLE: InlsefParams = InlsefParams::PAPER;

    fn problems(p: &InlsefParams) -> Vec<ParamError> {
        Inlsef::problems(p)
    }

    fn validate(p: &InlsefParams) -> Result<Self, Vec<ParamError>> {
        block::validated(p, Inlsef::problems, Inlsef::new)
    }

    /// The gains carry no stated unit; δ bounds u0 (ÿ's unit).
    fn parameters(&self) -> Vec<Parameter> {
        let p = self.p;
        block::parameters([
            ("k11", p.k11, Unit::Fixed("-")),
            ("k12", p.k12, Unit::Fixed("-")),
            ("k21", p.k21, Unit::Fixed("-")),
            ("k22", p.k22, Unit::Fixed("-")),
            ("k3", p.k3, Unit::Fixed("-")),
            ("delta", p.delta, Unit::Accel),
            ("mu1", p.mu1, Unit::Fixed("-")),
            ("mu2", p.mu2, Unit::Fixed("-")),
            ("mu3", p.mu3, Unit::Fixed("-")),
            ("alpha1", p.alpha1, Unit::Fixed("-")),
            ("alpha2", p.alpha2, Unit::Fixed("-")),
            ("alpha3", p.alpha3, Unit::Fixed("-")),
        ])
    }

    fn constants(&self) -> Vec<Constant> {
        let p = self.p;
        block::constants([
            ("law_k11", p.k11, "k11"),
            ("law_k12", p.k12, "k12"),
            ("law_k21", p.k21, "k21"),
            ("law_k22", p.k22, "k22"),
            ("law_k3", p.k3, "k3"),
            ("law_delta", p.delta, "delta"),
            ("law_mu1", p.mu1, "mu1"),
            ("law_mu2", p.mu2, "mu2"),
            ("law_mu3", p.mu3, "mu3"),
            ("law_alpha1", p.alpha1, "alpha1"),
            ("law_alpha2", p.alpha2, "alpha2"),
            ("law_alpha3", p.alpha3, "alpha3"),
        ])
    }
}

impl LawBlock for Inlsef {
    const DOC: &'static str = "INLSEF (eqs. 7-9): gains k_i(e) = k_i1 + k_i2/(1 + exp(mu_i*e^2)), \
                               u0 = delta*tanh(un/delta)";

    #[inline(always)]
    fn u0<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, e0: T, e1: T, integral: T) -> T {
        inlsef_u0(&self.p, k, e0, e1, integral)
    }
}

/// The INLSEF's law written once over the number type: the f64 block ([`Inlsef::u0`]) and
/// the code generators' tracer both run it. Each gain is read as `c(name, value)` under
/// its generated name (`law_k11`): the value itself, or the generated code's constant.
#[inline(always)]
pub fn inlsef_u0<T: Real>(
    p: &InlsefParams,
    c: impl Fn(&'static str, f64) -> T,
    e0: T,
    e1: T,
    integral: T,
) -> T {
    let one = T::of(1.0);
    let k1 = (c("law_k11", p.k11)
        + c("law_k12", p.k12) / (one + (c("law_mu1", p.mu1) * e0 * e0).fast_exp()))
    .named("k1");
    let k2 = (c("law_k21", p.k21)
        + c("law_k22", p.k22) / (one + (c("law_mu2", p.mu2) * e1 * e1).fast_exp()))
    .named("k2");
    let ki = (c("law_k3", p.k3) / (one + (c("law_mu3", p.mu3) * integral * integral).fast_exp()))
        .named("ki");
    let un = (k1 * e0.fast_sig(c("law_alpha1", p.alpha1))
        + k2 * e1.fast_sig(c("law_alpha2", p.alpha2))
        + ki * integral.fast_sig(c("law_alpha3", p.alpha3)))
    .named("un");
    let delta = c("law_delta", p.delta);
    delta * (un / delta).fast_tanh()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// By hand, with the paper's gains: e0 = 0.1, e1 = 0, I = 0:
    /// k1 = 144.2110 + 4.7661/(1 + e^{0.226214}) = 146.32565…, sig = 0.1^0.594 = 0.254683…,
    /// un = 37.26666…, u0 = 8.8945·tanh(4.189854…) = 8.890419…
    #[test]
    fn by_hand() {
        let c = Inlsef::new(InlsefParams::PAPER).unwrap();
        let k1 = 144.2110 + 4.7661 / (1.0 + 0.226214f64.exp());
        let un = k1 * 0.1f64.powf(0.594);
        let expect = 8.8945 * (un / 8.8945).tanh();
        assert!((c.u0(0.1, 0.0, 0.0) - expect).abs() < 1e-12);
        assert!((expect - 8.890419).abs() < 1e-6, "{expect}");
        assert_eq!(c.u0(-0.1, 0.0, 0.0), -c.u0(0.1, 0.0, 0.0));
        // the integral term: I = 0.5 → 176.3737·0.5^5.6162/(1 + e^{5.171125})
        let ui = 176.3737 * 0.5f64.powf(5.6162) / (1.0 + 5.171125f64.exp());
        let u = c.u0(0.0, 0.0, 0.5);
        assert!((u - 8.8945 * (ui / 8.8945).tanh()).abs() < 1e-12);
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = InlsefParams {
            k12: 0.0,
            mu3: -1.0,
            alpha2: f64::NAN,
            ..InlsefParams::PAPER
        };
        let names: Vec<_> = Inlsef::problems(&p).iter().map(|e| e.name).collect();
        assert_eq!(names, ["k12", "mu3", "alpha2"]);
    }
}
