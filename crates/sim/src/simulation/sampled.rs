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

use crate::differentiator::Differentiator;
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
            $params:ident, [$($field:ident),+] , $shape:ident $(($law:ident))? ;)+) => {
            match method {
                $( Method::$variant(_d) => step_arms!(@arm _d, $shape), )+
            }
        };
        (@arm $m:ident, law) => { $m.advance(scheme, t, &mut y, ts, u) };
        (@arm $m:ident, ts) => { return None };
    }
    crate::differentiator::differentiators!(step_arms $);
    Some(y)
}

pub use crate::differentiator::law::TwoNumberLaw;
pub use crate::num::{Float, Real};

/// `Law` from the registry ([`crate::differentiator`]'s table): a variant for each
/// method with a `law(…)` (its law's type, in its own file), none for a discrete-time
/// filter (`ts`). A muncher keeps the two-number lines, then writes the enum and its
/// dispatch.
macro_rules! law_enum {
    ($d:tt $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident,
        $params:ident, [$($field:ident),+], $shape:ident $(($law:ident))? ;)+) => {
        law_enum!(@keep [] $( [$(#[$attr])* $variant $kind $shape $(($law))?] )+);
    };
    (@keep [$($done:tt)*] [$(#[$attr:meta])* $variant:ident $kind:literal ts] $($rest:tt)*) => {
        law_enum!(@keep [$($done)*] $($rest)*);
    };
    (@keep [$($done:tt)*] [$(#[$attr:meta])* $variant:ident $kind:literal law($law:ident)]
        $($rest:tt)*) => {
        law_enum!(@keep [$($done)* [$(#[$attr])* $variant $kind $law]] $($rest)*);
    };
    (@keep [$([$(#[$attr:meta])* $variant:ident $kind:literal $law:ident])+]) => {
        /// A two-number method's sampled step with its constants derived exactly as the
        /// Rust model derives them (in `f64`, then rounded to `T`): each variant is the
        /// method's own law (`crate::differentiator::<Method>Law`, in the method's file),
        /// whose step is the model's generic `ode`.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum Law<T> {
            $( $(#[$attr])* $variant(crate::differentiator::$law<T>), )+
        }

        impl Law<f64> {
            /// Validate the parameters (the model's rules) and derive the constants.
            pub fn new(params: &MethodParams) -> Result<Self, ParamError> {
                if params.needs_sample_period() {
                    return Err(ParamError {
                        name: "kind",
                        value: f64::NAN,
                        rule: "is a discrete-time filter: its code is its taps or \
                               state-space matrices, not a two-state law",
                    });
                }
                params.build()?;
                Ok(match params {
                    $( MethodParams::$variant(p) => Law::$variant(crate::differentiator::$law::of(p)), )+
                    _ => unreachable!("refused above: a filter has no two-state law"),
                })
            }
        }

        impl<T: Copy> Law<T> {
            /// The same law with each constant replaced by `f(name, value)`, in the order
            /// the method's law lists them (the names the exported code uses):
            /// [`Law::cast`] rounds them, a code generator replaces them by their names.
            pub fn map<U>(&self, f: impl FnMut(&'static str, T) -> U) -> Law<U> {
                match self { $( Law::$variant(l) => Law::$variant(l.map(f)), )+ }
            }

            /// Whether the step is a discrete algorithm (Han TD) rather than an ODE step.
            pub fn is_discrete(&self) -> bool {
                match self {
                    $( Law::$variant(_) => <crate::differentiator::$law<f64> as TwoNumberLaw<f64>>::DISCRETE, )+
                }
            }
        }

        impl<T: Real> Law<T> {
            /// The method's kind, as written in configs.
            pub fn kind(&self) -> &'static str {
                match self { $( Law::$variant(_) => $kind, )+ }
            }

            /// The output scale that turns the state into the tracked signal and the
            /// estimate, if it is not 1 (the SOND's `b/(1 − a)`).
            #[inline]
            pub fn scale(&self) -> Option<T> {
                match self { $( Law::$variant(l) => l.scale(), )+ }
            }

            /// The ODE's right-hand side at `(t, x)` with input `r` (not for Han TD, whose
            /// step is [`Law::step`]'s discrete update; it returns zeros).
            #[inline]
            pub fn deriv(&self, t: T, x: &[T; 2], r: T) -> [T; 2] {
                match self { $( Law::$variant(l) => l.deriv(t, x, r), )+ }
            }

            /// A discrete algorithm's own update (`None` for an ODE).
            #[inline]
            fn update(&self, x: &[T; 2], r: T, ts: T) -> Option<[T; 2]> {
                match self { $( Law::$variant(l) => l.update(x, r, ts), )+ }
            }
        }
    };
}
crate::differentiator::differentiators!(law_enum $);

impl Law<f64> {
    /// The same law with every constant rounded to `T`.
    pub fn cast<T: Real>(&self) -> Law<T> {
        self.map(|_, v| T::of(v))
    }
}

impl<T: Copy> Law<T> {
    /// Every constant by name, in the order the method's law lists them (the names the
    /// exported code uses).
    pub fn constants(&self) -> Vec<(&'static str, T)> {
        let mut out = Vec::new();
        self.map(|n, v| out.push((n, v)));
        out
    }
}

impl<T: Real> Law<T> {
    /// One sampled step from `x` at time `t` with the input `r` held over `ts`.
    #[inline]
    pub fn step(&self, scheme: Scheme, t: T, x: &[T; 2], r: T, ts: T) -> [T; 2] {
        if let Some(next) = self.update(x, r, ts) {
            return next;
        }
        integrate::step(scheme, self, t, x, ts, StageInputs::held(r))
    }

    /// The derivative estimate held in `x`.
    #[inline]
    pub fn estimate(&self, x: &[T; 2]) -> T {
        match self.scale() {
            Some(scale) => scale * x[1],
            None => x[1],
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

    /// `every_kind` is every two-number method of the registry, so that a new method's
    /// law cannot miss the bit-for-bit tests below.
    #[test]
    fn every_kind_is_every_two_number_method_of_the_registry() {
        let listed: Vec<&str> = every_kind().iter().map(|p| p.kind()).collect();
        let registry: Vec<&str> = MethodParams::KINDS
            .iter()
            .filter(|(_, _, filter)| !filter)
            .map(|(kind, _, _)| *kind)
            .collect();
        assert_eq!(listed, registry);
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
