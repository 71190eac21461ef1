//! Plants driven by the controllers, all behind [`Plant`]: the paper's PMDC motor, and
//! the load profile a controller scenario applies to its plant.
//!
//! A plant is a second-order system in the form an ADRC assumes: its state is `[y, ẏ]`
//! (the output and its rate), its dynamics `ÿ = φ(t, y, ẏ, load) + b·u` are pure
//! ([`crate::System`]`<2>` with a [`PlantInput`]), and its parameters are a plain serde
//! struct apart from the running state, which the loop holds. The loop
//! ([`crate::closed_loop::ClosedLoop`]) integrates its `deriv` with the scenario's scheme
//! and asks it the few things the controller's figures need: the input gain `b` (the
//! default `b0`), the total disturbance `f = ÿ − b0·u` the observer should estimate, and
//! the jump of `ẏ` at a jump of the load if its dynamics see the load's rate.

mod pmdc;
mod torque;

pub use pmdc::{DtlHandling, Pmdc, PmdcParams};
pub use torque::{TorqueProfile, TorqueSpec};

use crate::System;

/// What drives a plant at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput {
    /// The control u (the PMDC's armature voltage va, in V).
    pub u: f64,
    /// The external load of the scenario's `torque` profile (the PMDC's torque Text, in N·m).
    pub load: f64,
    /// Its rate d(load)/dt (0 when the scenario's `dtl_dt` is `ignore`).
    pub load_rate: f64,
}

/// A validated plant: pure second-order dynamics on the state `[y, ẏ]`, driven by the
/// control and the external load ([`PlantInput`]).
pub trait Plant: System<2, Input = PlantInput> {
    /// Display name.
    const NAME: &'static str;

    /// Whether the dynamics see the load's rate (the PMDC's `(La/Kt)·dTL/dt`): a jump of
    /// the load is then an impulse, applied by the loop as a jump of `ẏ`
    /// ([`Plant::impulse_jump`]), and a scenario must put the load's jumps on its step grid.
    const LOAD_RATE: bool;

    /// The input gain `b` of `ÿ = … + b·u`: the `b0` a controller assumes by default.
    fn input_gain(&self) -> f64;

    /// The jump of `ẏ` caused by a jump `delta_load` of the load (the exact effect of the
    /// impulse its rate carries); 0, the default, for dynamics that do not see the rate
    /// (the loop calls it only if [`Plant::LOAD_RATE`]).
    fn impulse_jump(&self, delta_load: f64) -> f64 {
        let _ = delta_load;
        0.0
    }

    /// The actual total disturbance `f = ÿ − b0·u` at `(t, x)` under `input` (impulses
    /// excluded): what the observer's `z3` estimates.
    #[inline]
    fn total_disturbance(&self, t: f64, x: &[f64; 2], input: PlantInput, b0: f64) -> f64 {
        self.deriv(t, x, input)[1] - b0 * input.u
    }

    /// The Coulomb friction the model includes, if it has such a term (a metrics record
    /// states it: the paper gives the PMDC's none).
    fn coulomb_friction(&self) -> Option<f64> {
        None
    }
}
