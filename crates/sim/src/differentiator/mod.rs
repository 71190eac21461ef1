//! Tracking differentiators: one file per method, all behind [`Differentiator`].
//!
//! A new method goes in its own file here: a plain serde parameter struct, a
//! validated model built from it, a [`crate::System`] impl with pure dynamics and a
//! [`Differentiator`] impl; then one variant in [`crate::Method`].

mod sond;

pub use sond::{Sond, SondParams};

use crate::linearised::SecondOrder;
use crate::System;

/// A differentiator: a 2-state system driven by the measured input `r(t)`.
pub trait Differentiator: System<2, Input = f64> {
    /// Display name, as in the paper's tables.
    const NAME: &'static str;

    /// Initial state (the paper starts every state at 0).
    fn initial_state(&self) -> [f64; 2] {
        [0.0; 2]
    }

    /// The estimate of the input's derivative held in state `x`.
    fn derivative_estimate(&self, x: &[f64; 2]) -> f64;

    /// The tracked (filtered) input held in state `x`.
    fn tracked_signal(&self, x: &[f64; 2]) -> f64;

    /// The linear second-order system the method reduces to near zero error, if any.
    fn linearisation(&self) -> Option<SecondOrder> {
        None
    }
}
