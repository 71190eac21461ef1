//! Tracking differentiators: one file per method, all behind [`Differentiator`].
//!
//! A new method goes in its own file here: a plain serde parameter struct, a
//! validated model built from it, its step rule ([`Differentiator::advance`]:
//! the shared integrator for an ODE, its own update for a discrete algorithm) and a
//! [`Differentiator`] impl; then one line in the registry (`differentiators!` below),
//! from which [`crate::Method`], [`crate::spec::MethodParams`] and their dispatch follow.
//!
//! Continuous methods implement [`crate::System`] (pure dynamics) and advance with
//! [`crate::integrate::step`], so that the scheme of the scenario (RK4, Euler, Heun)
//! applies to them. A discrete algorithm (Han's TD) has no dynamics for an integrator:
//! its `advance` is its own update `x ← update(x, r_k, h)`. Either way the one loop in
//! [`crate::run`] owns time, and the input comes from the same [`crate::InputGrid`].

pub mod filters;
pub(crate) mod han_td;
pub(crate) mod hcnd;
pub(crate) mod hgtd;
pub(crate) mod law;
pub(crate) mod linear_td;
pub(crate) mod rcnd;
pub(crate) mod red;
pub(crate) mod reucaod;
pub(crate) mod sond;

pub use filters::{Butterworth, ButterworthParams, Kalman, KalmanParams, Savgol, SavgolParams};
pub use han_td::{HanTd, HanTdLaw, HanTdParams};
pub use hcnd::{Hcnd, HcndLaw, HcndParams};
pub use hgtd::{Hgtd, HgtdLaw, HgtdParams};
pub use linear_td::{LinearTd, LinearTdLaw, LinearTdParams};
pub use rcnd::{Rcnd, RcndLaw, RcndParams};
pub use red::{Red, RedLaw, RedParams};
pub use reucaod::{Reucaod, ReucaodLaw, ReucaodParams};
pub use sond::{Sond, SondLaw, SondParams};

use crate::integrate::{Scheme, StageInputs};

/// The registry of differentiators, the one list of them: each line a variant of
/// [`crate::Method`] and of [`crate::spec::MethodParams`] (its doc comment is the config
/// schema's description of the kind), its config `kind`, its model and parameter types
/// (in this module), its parameter fields in config order, and `ts` for a discrete-time
/// filter designed for one sample period (built with `Model::new(params, ts)` and run in
/// sampled-data mode only; the others' state is two numbers).
///
/// A new differentiator is its own file here (parameters, model, [`Differentiator`]
/// impl), its `mod`/`pub use` lines above, and one line here. Each consumer is a macro
/// that takes the table: `differentiators!(consumer $)` (the `$` lets a consumer define a
/// macro of its own). What it derives: the `Method` and `MethodParams` enums and
/// `with_method!` (scenario.rs, spec.rs), the named parameter access and the builders
/// (params.rs), the sampled step and the two-number estimate (sampled.rs, scenario.rs).
macro_rules! differentiators {
    ($consumer:ident $d:tt) => {
        $consumer! { $d
            /// The SOND (eq. 1).
            Sond => "sond", Sond, SondParams, [a, b, c, rho], law(SondLaw);
            /// Linear high-gain differentiator.
            Hgtd => "hgtd", Hgtd, HgtdParams, [a1, a2, tau], law(HgtdLaw);
            /// Levant's robust exact differentiator.
            Red => "red", Red, RedParams, [c2, lambda1, lambda2], law(RedLaw);
            /// Hybrid continuous nonlinear differentiator (approximation).
            Hcnd => "hcnd", Hcnd, HcndParams, [k1, k2, k3, k4, alpha], law(HcndLaw);
            /// Rapid-convergent nonlinear differentiator (approximation).
            Rcnd => "rcnd", Rcnd, RcndParams, [epsilon, alpha, a10, a11, a20, a21], law(RcndLaw);
            /// Robust exact uniformly convergent differentiator (approximation).
            Reucaod => "reucaod", Reucaod, ReucaodParams, [c2, k1, k2, kappa1, kappa2, alpha, tu], law(ReucaodLaw);
            /// Han's discrete tracking differentiator.
            HanTd => "han_td", HanTd, HanTdParams, [r, h0], law(HanTdLaw);
            /// Linear second-order tracking differentiator.
            LinearTd => "linear_td", LinearTd, LinearTdParams, [wn, zeta], law(LinearTdLaw);
            /// Causal Savitzky–Golay FIR differentiator (sampled-data mode only).
            Savgol => "savgol", Savgol, SavgolParams, [window, order, delay], ts;
            /// Butterworth low-pass and backward difference (sampled-data mode only).
            Butterworth => "butterworth", Butterworth, ButterworthParams, [order, cutoff], ts;
            /// Steady-state Kalman filter, α-β or α-β-γ (sampled-data mode only).
            Kalman => "kalman", Kalman, KalmanParams, [states, q_over_r], ts;
        }
    };
}
use crate::linearised::SecondOrder;
pub(crate) use differentiators;

/// What is known of a method's equations: the source they come from, and whether
/// they are the original's or a stand-in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Provenance {
    /// Bibliographic reference of the method.
    pub source: &'static str,
    /// `Some(note)` if the equations implemented are not the original's (the
    /// original could not be read): the note says what was implemented instead.
    pub approximation: Option<&'static str>,
}

/// The running state of a differentiator: two numbers for the ODE methods and Han's TD
/// (`[f64; 2]`, on the stack), a delay line for a discrete-time filter
/// ([`filters::FilterState`]). Parameters never live here.
pub trait State: Clone + std::fmt::Debug {
    /// The tracked (filtered) input the state holds, before any output scale
    /// (`[f64; 2]`: `x[0]`).
    fn first(&self) -> f64;
    /// The derivative estimate the state holds, before any output scale (`x[1]`).
    fn second(&self) -> f64;
    /// Whether every value the divergence check watches is below `limit` in magnitude
    /// (false for NaN).
    fn within(&self, limit: f64) -> bool;
}

impl State for [f64; 2] {
    #[inline]
    fn first(&self) -> f64 {
        self[0]
    }
    #[inline]
    fn second(&self) -> f64 {
        self[1]
    }
    #[inline]
    fn within(&self, limit: f64) -> bool {
        // `!(a < L)` is also true for NaN.
        self[0].abs() < limit && self[1].abs() < limit
    }
}

/// A differentiator: a model driven by the measured input `r(t)`, with its running
/// state apart from its parameters.
pub trait Differentiator {
    /// Display name, as in the paper's tables.
    const NAME: &'static str;

    /// Where the equations come from.
    const PROVENANCE: Provenance;

    /// Whether the method is a discrete algorithm whose `advance` ignores the
    /// scenario's integration scheme.
    const DISCRETE: bool = false;

    /// Its running state.
    type State: State;

    /// Initial state (the paper starts every state at 0).
    fn initial_state(&self) -> Self::State;

    /// Advance `x` by one step of length `h` from time `t`, given the input at the stage
    /// times of that step. Continuous methods call [`crate::integrate::step`] with
    /// `scheme`; a discrete algorithm applies its own update and says so in its
    /// documentation.
    fn advance(&self, scheme: Scheme, t: f64, x: &mut Self::State, h: f64, u: StageInputs<f64>);

    /// Whether the method can run at step `h`: a discrete-time filter is designed for one
    /// sample period and refuses any other (default: any step).
    fn check_step(&self, _h: f64) -> Result<(), crate::SimError> {
        Ok(())
    }

    /// The estimate of the input's derivative held in state `x` (default: `x[1]`).
    #[inline]
    fn derivative_estimate(&self, x: &Self::State) -> f64 {
        x.second()
    }

    /// The tracked (filtered) input held in state `x` (default: `x[0]`).
    #[inline]
    fn tracked_signal(&self, x: &Self::State) -> f64 {
        x.first()
    }

    /// The linear second-order system the method reduces to near zero error, if any.
    fn linearisation(&self) -> Option<SecondOrder> {
        None
    }

    /// The argument of the method's saturating nonlinearity at a sample (its tracked
    /// signal and the measured input), and the |argument| up to which that nonlinearity
    /// is linear to 1 %; `None` for a method without one (or not assessed).
    fn saturation(&self, _tracked: f64, _measured: f64) -> Option<Saturation> {
        None
    }
}

/// Where a method's saturating nonlinearity stands at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// The nonlinearity's argument.
    pub argument: f64,
    /// The |argument| below which it is linear to 1 %.
    pub linear_below: f64,
    /// The nonlinearity, e.g. `tanh`.
    pub what: &'static str,
}

/// The |z| up to which tanh z is within 1 % of z: tanh(z)/z = 0.99 at z = 0.17425.
pub const TANH_LINEAR_1PCT: f64 = 0.174_25;

/// The state of a two-number method: `[f64; 2]`, starting at 0.
macro_rules! two_state {
    () => {
        type State = [f64; 2];

        #[inline]
        fn initial_state(&self) -> [f64; 2] {
            [0.0; 2]
        }
    };
}
pub(crate) use two_state;

/// The `advance` of a continuous method: one step of the scenario's scheme.
macro_rules! continuous_advance {
    () => {
        $crate::differentiator::two_state!();

        // always: so that it is compiled with the features of the loop that calls it
        // (`run::run` enables FMA where the CPU has it)
        #[inline(always)]
        fn advance(
            &self,
            scheme: $crate::integrate::Scheme,
            t: f64,
            x: &mut [f64; 2],
            h: f64,
            u: $crate::integrate::StageInputs<f64>,
        ) {
            *x = $crate::integrate::step(scheme, self, t, x, h, u);
        }
    };
}
pub(crate) use continuous_advance;

#[cfg(test)]
pub(crate) mod testing;
