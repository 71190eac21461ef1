//! The sampled-data step of a differentiator: what an embedded implementation runs
//! once per sample period `ts` with the input held over the sample (zero-order hold).
//!
//! [`sampled_step`] is the reference: the method's own [`Differentiator::advance`] with
//! the same input at every stage (`StageInputs { start = mid = end = r_k }`), so one
//! step of the ODE per sample by the scheme (RK4, Euler, Heun), or Han TD's native discrete update.
//!
//! [`Law`] is the same step written once, generic over the float type ([`Real`]):
//! `Law<f64>` reproduces [`sampled_step`] bit for bit (tested), `Law<f32>` is the
//! single-precision path of `sond eval --f32`, and its constants ([`Law::constants`])
//! are what `sond export` bakes into the C, Python and MATLAB code, which repeat its
//! operations in the same order.

use crate::differentiator::sond::SondConstants;
use crate::differentiator::Differentiator;
use crate::differentiator::{han_td, hcnd, hgtd, linear_td, rcnd, red, reucaod};
use crate::error::ParamError;
use crate::integrate::{self, Scheme, StageInputs};
use crate::scenario::Method;
use crate::spec::MethodParams;
use crate::System;

/// One sampled step of a two-number `method` from state `x` at time `t`, with the input
/// `r_k` held over the sample period `ts`; `None` for a discrete-time filter, whose state
/// is its delay line (it runs through [`crate::run::run`] like every method).
pub fn sampled_step(
    method: &Method,
    scheme: Scheme,
    t: f64,
    x: &[f64; 2],
    r_k: f64,
    ts: f64,
) -> Option<[f64; 2]> {
    let u = StageInputs::held(r_k);
    let mut y = *x;
    /// The match over the registry ([`crate::differentiator`]'s table): a two-number
    /// method advances, a filter has no two-number step.
    macro_rules! step_arms {
        ($d:tt $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident,
            $params:ident, [$($field:ident),+] $(, $at:ident)? ;)+) => {
            match method {
                $( Method::$variant(_d) => step_arms!(@arm _d $(, $at)?), )+
            }
        };
        (@arm $m:ident) => { $m.advance(scheme, t, &mut y, ts, u) };
        (@arm $m:ident, ts) => { return None };
    }
    crate::differentiator::differentiators!(step_arms $);
    Some(y)
}

pub use crate::num::{Float, Real};

/// A method's sampled step with its constants derived exactly as the Rust model
/// derives them (in `f64`, then rounded to `T`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law<T> {
    /// SOND: `x2' = −ρ²·tanh((b·x1 − (1−a)·r)·(1/c)) − ρ·x2` (as `Sond::deriv` computes it,
    /// with two fused multiply-adds), estimate `scale·x2`.
    Sond {
        /// `b`.
        b: T,
        /// `1 − a`.
        one_minus_a: T,
        /// `1/c`.
        inv_c: T,
        /// `ρ²`.
        rho2: T,
        /// `ρ`.
        rho: T,
        /// `b/(1 − a)`.
        scale: T,
    },
    /// HGTD: `x1' = x2 − g1·e`, `x2' = −g2·e`.
    Hgtd {
        /// `a1/τ`.
        g1: T,
        /// `a2/τ`.
        g2: T,
    },
    /// RED: `x1' = x2 − λ1·sig(e, ½)`, `x2' = −λ2·sign(e)`.
    Red {
        /// `λ1`.
        lambda1: T,
        /// `λ2`.
        lambda2: T,
    },
    /// HCND (approximation): generalised super-twisting.
    Hcnd {
        /// `k1`.
        k1: T,
        /// `k2`.
        k2: T,
        /// `k3`.
        k3: T,
        /// `k4`.
        k4: T,
        /// `α`.
        alpha: T,
        /// `2α − 1`.
        beta: T,
    },
    /// RCND (approximation): singular perturbation form.
    Rcnd {
        /// `ε`.
        epsilon: T,
        /// `α`.
        alpha: T,
        /// `a10`.
        a10: T,
        /// `a11`.
        a11: T,
        /// `a20`.
        a20: T,
        /// `a21`.
        a21: T,
        /// `α/(2 − α)`.
        p: T,
        /// `1/ε²`.
        inv_eps2: T,
    },
    /// REUCAOD (approximation): switched at `t = Tu`.
    Reucaod {
        /// `Tu`.
        tu: T,
        /// `κ1`.
        kappa1: T,
        /// `κ2`.
        kappa2: T,
        /// `1/(1 − α)`.
        p1: T,
        /// `(1 + α)/(1 − α)`.
        p2: T,
        /// `k1·√c2`.
        lambda1: T,
        /// `k2`.
        k2: T,
    },
    /// Han TD: the discrete update with fhan.
    HanTd {
        /// Speed factor `r`.
        r: T,
        /// Filter factor `h0`.
        h0: T,
    },
    /// Linear TD: `x2' = ωn²·(r − x1) − 2ζωn·x2`.
    LinearTd {
        /// `ωn²`.
        wn2: T,
        /// `2ζωn`.
        two_zeta_wn: T,
    },
}

impl Law<f64> {
    /// Validate the parameters (the model's rules) and derive the constants.
    pub fn new(params: &MethodParams) -> Result<Self, ParamError> {
        if params.needs_sample_period() {
            return Err(ParamError {
                name: "kind",
                value: f64::NAN,
                rule: "is a discrete-time filter: its code is its taps or state-space \
                       matrices, not a two-state law",
            });
        }
        params.build()?;
        Ok(match *params {
            MethodParams::Sond(p) => {
                // the model's constants, the signs taken out for the exported names
                let k = SondConstants::of(&p);
                Law::Sond {
                    b: k.b,
                    one_minus_a: -k.neg_g,
                    inv_c: k.inv_c,
                    rho2: -k.neg_rho2,
                    rho: -k.neg_rho,
                    scale: p.b / (1.0 - p.a),
                }
            }
            MethodParams::Hgtd(p) => Law::Hgtd {
                g1: p.a1 / p.tau,
                g2: p.a2 / p.tau,
            },
            MethodParams::Red(p) => Law::Red {
                lambda1: p.lambda1,
                lambda2: p.lambda2,
            },
            MethodParams::Hcnd(p) => Law::Hcnd {
                k1: p.k1,
                k2: p.k2,
                k3: p.k3,
                k4: p.k4,
                alpha: p.alpha,
                beta: 2.0 * p.alpha - 1.0,
            },
            MethodParams::Rcnd(p) => Law::Rcnd {
                epsilon: p.epsilon,
                alpha: p.alpha,
                a10: p.a10,
                a11: p.a11,
                a20: p.a20,
                a21: p.a21,
                p: p.alpha / (2.0 - p.alpha),
                inv_eps2: 1.0 / (p.epsilon * p.epsilon),
            },
            MethodParams::Reucaod(p) => Law::Reucaod {
                tu: p.tu,
                kappa1: p.kappa1,
                kappa2: p.kappa2,
                p1: 1.0 / (1.0 - p.alpha),
                p2: (1.0 + p.alpha) / (1.0 - p.alpha),
                lambda1: p.k1 * p.c2.sqrt(),
                k2: p.k2,
            },
            MethodParams::HanTd(p) => Law::HanTd { r: p.r, h0: p.h0 },
            MethodParams::LinearTd(p) => Law::LinearTd {
                wn2: p.wn * p.wn,
                two_zeta_wn: 2.0 * p.zeta * p.wn,
            },
            MethodParams::Savgol(_) | MethodParams::Butterworth(_) | MethodParams::Kalman(_) => {
                unreachable!("refused above: a filter has no two-state law")
            }
        })
    }

    /// The same law with every constant rounded to `T`.
    pub fn cast<T: Real>(&self) -> Law<T> {
        self.map(|_, v| T::of(v))
    }
}

/// `Law::map`'s arms: each variant rebuilt field by field, in the variant's order.
macro_rules! map_arms {
    ($law:expr, $f:ident; $( $v:ident { $($field:ident),+ } ),+ $(,)?) => {
        match $law {
            $( Law::$v { $($field),+ } => Law::$v { $( $field: $f(stringify!($field), $field) ),+ }, )+
        }
    };
}

impl<T: Copy> Law<T> {
    /// The same law with each constant replaced by `f(name, value)`, in the order the
    /// variant lists them (the names the exported code uses): [`Law::cast`] rounds them,
    /// a code generator replaces them by their names.
    pub fn map<U>(&self, mut f: impl FnMut(&'static str, T) -> U) -> Law<U> {
        map_arms!(*self, f;
            Sond { b, one_minus_a, inv_c, rho2, rho, scale },
            Hgtd { g1, g2 },
            Red { lambda1, lambda2 },
            Hcnd { k1, k2, k3, k4, alpha, beta },
            Rcnd { epsilon, alpha, a10, a11, a20, a21, p, inv_eps2 },
            Reucaod { tu, kappa1, kappa2, p1, p2, lambda1, k2 },
            HanTd { r, h0 },
            LinearTd { wn2, two_zeta_wn },
        )
    }

    /// Every constant by name, in the order the variant lists them (the names the
    /// exported code uses).
    pub fn constants(&self) -> Vec<(&'static str, T)> {
        let mut out = Vec::new();
        self.map(|n, v| out.push((n, v)));
        out
    }
}

impl<T: Real> Law<T> {
    /// The method's kind, as written in configs.
    pub fn kind(&self) -> &'static str {
        match self {
            Law::Sond { .. } => "sond",
            Law::Hgtd { .. } => "hgtd",
            Law::Red { .. } => "red",
            Law::Hcnd { .. } => "hcnd",
            Law::Rcnd { .. } => "rcnd",
            Law::Reucaod { .. } => "reucaod",
            Law::HanTd { .. } => "han_td",
            Law::LinearTd { .. } => "linear_td",
        }
    }

    /// Whether the step is a discrete algorithm (Han TD) rather than an ODE step.
    pub fn is_discrete(&self) -> bool {
        matches!(self, Law::HanTd { .. })
    }

    /// The ODE's right-hand side at `(t, x)` with input `r` (not for Han TD, whose
    /// step is [`Law::step`]'s discrete update; it returns zeros).
    #[inline]
    pub fn deriv(&self, t: T, x: &[T; 2], r: T) -> [T; 2] {
        match *self {
            Law::Sond {
                b,
                one_minus_a,
                inv_c,
                rho2,
                rho,
                ..
            } => SondConstants {
                b,
                neg_g: -one_minus_a,
                inv_c,
                neg_rho2: -rho2,
                neg_rho: -rho,
            }
            .ode(x, r),
            Law::Hgtd { g1, g2 } => hgtd::ode(g1, g2, x, r),
            Law::Red { lambda1, lambda2 } => red::ode(lambda1, lambda2, x, r),
            Law::Hcnd {
                k1,
                k2,
                k3,
                k4,
                alpha,
                beta,
            } => hcnd::ode([k1, k2, k3, k4], alpha, beta, x, r),
            Law::Rcnd {
                epsilon,
                alpha,
                a10,
                a11,
                a20,
                a21,
                p,
                inv_eps2,
            } => rcnd::ode(epsilon, alpha, [a10, a11, a20, a21], p, inv_eps2, x, r),
            Law::Reucaod {
                tu,
                kappa1,
                kappa2,
                p1,
                p2,
                lambda1,
                k2,
            } => reucaod::ode(tu, [kappa1, kappa2, p1, p2], lambda1, k2, t, x, r),
            Law::HanTd { .. } => [T::of(0.0); 2],
            Law::LinearTd { wn2, two_zeta_wn } => linear_td::ode(wn2, two_zeta_wn, x, r),
        }
    }

    /// One sampled step from `x` at time `t` with the input `r` held over `ts`.
    #[inline]
    pub fn step(&self, scheme: Scheme, t: T, x: &[T; 2], r: T, ts: T) -> [T; 2] {
        if let Law::HanTd { r: speed, h0 } = *self {
            return han_td::update(speed, h0, x, r, ts);
        }
        integrate::step(scheme, self, t, x, ts, StageInputs::held(r))
    }

    /// The derivative estimate held in `x`.
    #[inline]
    pub fn estimate(&self, x: &[T; 2]) -> T {
        match *self {
            Law::Sond { scale, .. } => scale * x[1],
            _ => x[1],
        }
    }

    /// The tracked signal held in `x`.
    #[inline]
    pub fn tracked(&self, x: &[T; 2]) -> T {
        match *self {
            Law::Sond { scale, .. } => scale * x[0],
            _ => x[0],
        }
    }
}

/// The ODE of a law, for the one stepper ([`integrate::step`]).
impl<T: Real> System<2, T> for Law<T> {
    type Input = T;
    #[inline]
    fn deriv(&self, t: T, x: &[T; 2], r: T) -> [T; 2] {
        Law::deriv(self, t, x, r)
    }
}

/// A run of the sampled step over input samples `r[k]` (at `t_k = k·ts`) from the
/// zero state: the derivative estimate before each step, as the loop of
/// [`crate::run`] observes it. `None` if the state leaves
/// [`crate::run::DIVERGENCE_LIMIT`] or becomes NaN.
pub fn run_law<T: Float>(law: &Law<T>, scheme: Scheme, ts: f64, r: &[f64]) -> Option<Vec<T>> {
    let h = T::of(ts);
    let limit = T::of(crate::run::DIVERGENCE_LIMIT);
    let mut x = [T::of(0.0); 2];
    let mut out = Vec::with_capacity(r.len());
    for (k, &rk) in r.iter().enumerate() {
        out.push(law.estimate(&x));
        x = law.step(scheme, T::of(k as f64 * ts), &x, T::of(rk), h);
        if !(x[0].abs() < limit && x[1].abs() < limit) {
            return None;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::*;

    pub(crate) fn every_kind() -> Vec<MethodParams> {
        vec![
            MethodParams::Sond(SondParams::PAPER),
            MethodParams::Hgtd(HgtdParams::PAPER),
            MethodParams::Red(RedParams::PAPER),
            MethodParams::Hcnd(HcndParams::PAPER),
            MethodParams::Rcnd(RcndParams::PAPER),
            MethodParams::Reucaod(ReucaodParams::PAPER),
            MethodParams::HanTd(HanTdParams::DEFAULT),
            MethodParams::LinearTd(LinearTdParams::DEFAULT),
        ]
    }

    /// `Law<f64>` is the model's own `advance` with the input held, bit for bit, for
    /// every method under both schemes, through REUCAOD's switch at Tu.
    #[test]
    fn the_generic_law_is_the_models_advance_bit_for_bit() {
        let ts = 0.001;
        for p in every_kind() {
            let m = p.build().unwrap();
            let law = Law::new(&p).unwrap();
            for &scheme in Scheme::ALL {
                let mut a = [0.0; 2];
                let mut b = [0.0; 2];
                for k in 0..1000 {
                    let t = k as f64 * ts;
                    let r = (2.0 * std::f64::consts::PI * t).sin() + 0.01 * (700.0 * t).sin();
                    a = sampled_step(&m, scheme, t, &a, r, ts).unwrap();
                    b = law.step(scheme, t, &b, r, ts);
                    assert_eq!(a, b, "{} {scheme:?} k = {k}", p.kind());
                }
                let est = match &m {
                    Method::Sond(d) => d.derivative_estimate(&a),
                    _ => a[1],
                };
                assert_eq!(law.estimate(&a), est);
                assert!(a[0] != 0.0 && a[1] != 0.0, "{} moved", p.kind());
            }
        }
    }

    /// The held input is what makes it a sampled step: with a varying input it differs
    /// from the scenario's step, which sees the input at the stage times.
    #[test]
    fn the_input_is_held_over_the_sample() {
        let m = MethodParams::LinearTd(LinearTdParams::DEFAULT)
            .build()
            .unwrap();
        let x = [0.0, 0.0];
        let held = sampled_step(&m, Scheme::Rk4, 0.0, &x, 1.0, 0.01).unwrap();
        let Method::LinearTd(d) = &m else {
            unreachable!()
        };
        let mut ramp = x;
        d.advance(
            Scheme::Rk4,
            0.0,
            &mut ramp,
            0.01,
            StageInputs {
                start: 1.0,
                mid: 1.5,
                end: 2.0,
            },
        );
        assert_ne!(held, ramp);
    }

    #[test]
    fn single_precision_follows_double_to_float_accuracy() {
        let ts = 0.001;
        let r: Vec<f64> = (0..2000)
            .map(|k| (2.0 * std::f64::consts::PI * k as f64 * ts).sin())
            .collect();
        for p in every_kind() {
            let law = Law::new(&p).unwrap();
            let a = run_law(&law, Scheme::Rk4, ts, &r).unwrap();
            let b = run_law(&law.cast::<f32>(), Scheme::Rk4, ts, &r).unwrap();
            let worst = a
                .iter()
                .zip(&b)
                .skip(1000)
                .map(|(x, y)| (x - y.to_f64()).abs())
                .fold(0.0, f64::max);
            // The derivative's scale is 2π; sliding-mode methods chatter in f32 too.
            // A smooth method drifts by float rounding; a sliding-mode one (a sign(e)
            // or a small power of e) chatters from step to step in f64 already, and f32
            // flips the sign on other steps: its drift is of the order of that chatter
            // (measured: RED and REUCAOD below 2×, HCND 2.8×, whose sig(e, 2α − 1 = 0.1)
            // is steep near e = 0).
            let chatter = a[1000..]
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            match p.kind() {
                "red" | "hcnd" | "reucaod" => {
                    assert!(worst < 4.0 * chatter, "{}: {worst} vs {chatter}", p.kind())
                }
                _ => assert!(worst < 1e-3, "{}: {worst}", p.kind()),
            }
            assert!(a.iter().zip(&b).any(|(x, y)| *x != y.to_f64()));
        }
    }

    #[test]
    fn invalid_parameters_are_refused() {
        let e = Law::new(&MethodParams::Sond(SondParams {
            a: 1.5,
            ..SondParams::PAPER
        }))
        .unwrap_err();
        assert_eq!(e.name, "a");
    }
}
