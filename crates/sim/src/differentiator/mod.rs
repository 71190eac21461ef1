//! Tracking differentiators: one file per method, all behind [`Differentiator`].
//!
//! A new method goes in its own file here: a plain serde parameter struct, a
//! validated model built from it, its step rule ([`Differentiator::advance`]:
//! the shared integrator for an ODE, its own update for a discrete algorithm) and a
//! [`Differentiator`] impl; then one variant in [`crate::Method`].
//!
//! Continuous methods implement [`crate::System`] (pure dynamics) and advance with
//! [`crate::integrate::step`], so that the scheme of the scenario (RK4, Euler, Heun)
//! applies to them. A discrete algorithm (Han's TD) has no dynamics for an integrator:
//! its `advance` is its own update `x ← update(x, r_k, h)`. Either way the one loop in
//! [`crate::run`] owns time, and the input comes from the same [`crate::InputGrid`].

pub(crate) mod han_td;
pub(crate) mod hcnd;
pub(crate) mod hgtd;
pub(crate) mod linear_td;
pub(crate) mod rcnd;
pub(crate) mod red;
pub(crate) mod reucaod;
pub(crate) mod sond;

pub use han_td::{HanTd, HanTdParams};
pub use hcnd::{Hcnd, HcndParams};
pub use hgtd::{Hgtd, HgtdParams};
pub use linear_td::{LinearTd, LinearTdParams};
pub use rcnd::{Rcnd, RcndParams};
pub use red::{Red, RedParams};
pub use reucaod::{Reucaod, ReucaodParams};
pub use sond::{Sond, SondParams};

use crate::integrate::{Scheme, StageInputs};
use crate::linearised::SecondOrder;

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

/// A differentiator: a 2-state model driven by the measured input `r(t)`.
pub trait Differentiator {
    /// Display name, as in the paper's tables.
    const NAME: &'static str;

    /// Where the equations come from.
    const PROVENANCE: Provenance;

    /// Whether the method is a discrete algorithm whose `advance` ignores the
    /// scenario's integration scheme.
    const DISCRETE: bool = false;

    /// Initial state (the paper starts every state at 0).
    fn initial_state(&self) -> [f64; 2] {
        [0.0; 2]
    }

    /// The state one step of length `h` after `x` at time `t`, given the input at
    /// the stage times of that step. Continuous methods call
    /// [`crate::integrate::step`] with `scheme`; a discrete algorithm applies its own
    /// update and says so in its documentation.
    fn advance(
        &self,
        scheme: Scheme,
        t: f64,
        x: &[f64; 2],
        h: f64,
        u: StageInputs<f64>,
    ) -> [f64; 2];

    /// The estimate of the input's derivative held in state `x` (default: `x[1]`).
    #[inline]
    fn derivative_estimate(&self, x: &[f64; 2]) -> f64 {
        x[1]
    }

    /// The tracked (filtered) input held in state `x` (default: `x[0]`).
    #[inline]
    fn tracked_signal(&self, x: &[f64; 2]) -> f64 {
        x[0]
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

/// The `advance` of a continuous method: one step of the scenario's scheme.
macro_rules! continuous_advance {
    () => {
        // always: so that it is compiled with the features of the loop that calls it
        // (`run::run` enables FMA where the CPU has it)
        #[inline(always)]
        fn advance(
            &self,
            scheme: $crate::integrate::Scheme,
            t: f64,
            x: &[f64; 2],
            h: f64,
            u: $crate::integrate::StageInputs<f64>,
        ) -> [f64; 2] {
            $crate::integrate::step(scheme, self, t, x, h, u)
        }
    };
}
pub(crate) use continuous_advance;

#[cfg(test)]
pub(crate) mod testing;
