//! Plants driven by the controllers, all behind [`Plant`]: the paper's PMDC motor and a
//! mass–spring–damper, and the load profile a controller scenario applies to its plant.
//!
//! A plant is a second-order system in the form an ADRC assumes: its state is `[y, ẏ]`
//! (the output and its rate), its dynamics `ÿ = φ(t, y, ẏ, load) + b·u` are pure
//! ([`crate::System`]`<2>` with a [`PlantInput`]), and its parameters are a plain serde
//! struct apart from the running state, which the loop holds. The loop
//! ([`crate::closed_loop::ClosedLoop`]) integrates its `deriv` with the scenario's scheme
//! and asks it the few things the controller's figures need: the input gain `b` (the
//! default `b0`), the total disturbance `f = ÿ − b0·u` the observer should estimate, and
//! the jump of `ẏ` at a jump of the load if its dynamics see the load's rate.
//!
//! A new plant goes in its own file here: a plain serde parameter struct (each field's
//! unit, default and valid range in its doc table, `deny_unknown_fields`), a validated
//! model built from it (`new(params)`, and `problems(&params)` listing every broken rule),
//! its pure dynamics (`Plant::dynamics`, written once over [`Real`], which its `System<2>`
//! with `Input = PlantInput` calls) and a [`Plant`] impl; then its
//! `mod`/`pub use` lines below and one line in the registry (`plants!` below), from which
//! the config's choice [`PlantParams`] (and so the config schema), the validated
//! [`AnyPlant`] and the dispatch of a run to the concrete plant's loop follow.

mod choice;
mod mass_spring_damper;
mod pmdc;
mod torque;

pub use mass_spring_damper::{MassSpringDamper, MassSpringDamperParams};
pub use pmdc::{DtlHandling, Pmdc, PmdcParams};
pub use torque::{TorqueProfile, TorqueSpec};

use crate::num::Real;
use crate::System;

// The registry of plants, the one list of them: each line a variant of `PlantParams` (its
// doc comment is the config schema's description of the kind) and of `AnyPlant`, its
// config `kind`, its model and its parameter type (in this module). What it derives is in
// `choice.rs`.
choice::plants! {
    /// The paper's PMDC motor (Section VI): y is the shaft speed in rad/s, u the armature
    /// voltage in V, the load a torque in N·m.
    Pmdc => "pmdc", Pmdc, PmdcParams;
    /// A mass–spring–damper: y is the position in m, u the actuator's force in N, the load
    /// a force in N.
    MassSpringDamper => "mass_spring_damper", MassSpringDamper, MassSpringDamperParams;
}

/// The kind of a `plant` without `kind`: every config written before plants were a choice
/// holds a PMDC so. A plant of this kind is also written without `kind`, so that those
/// configs' canonical form (and the config hash of their runs) stays what it was.
pub const DEFAULT_KIND: &str = "pmdc";

impl Default for PlantParams {
    /// The paper's PMDC motor.
    fn default() -> Self {
        PlantParams::Pmdc(PmdcParams::PAPER)
    }
}

/// Something done with a plant, whatever its type: [`WithPlant::with`] calls it with the
/// concrete plant (as `integrate::OnTableau` is called with a scheme's tableau).
pub trait OnPlant {
    /// What it gives.
    type Out;
    /// Do it with `plant`.
    fn on<P: Plant>(self, plant: &P) -> Self::Out;
}

/// A plant, or the registry's choice of one ([`AnyPlant`]): what a
/// [`crate::closed_loop::ClosedLoop`] holds. `with(f)` calls `f` with the concrete plant:
/// directly for a plant, after one `match` for an [`AnyPlant`], so that a run dispatches
/// once and every step after is compiled for the plant.
pub trait WithPlant {
    /// `f` applied to the concrete plant.
    fn with<F: OnPlant>(&self, f: F) -> F::Out;
}

impl<P: Plant> WithPlant for P {
    #[inline(always)]
    fn with<F: OnPlant>(&self, f: F) -> F::Out {
        f.on(self)
    }
}

/// What drives a plant at one instant, in the number type of the dynamics (`f64`, or a
/// batch's lanes: [`Plant::dynamics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput<T = f64> {
    /// The control u (the PMDC's armature voltage va, in V).
    pub u: T,
    /// The external load of the scenario's `torque` profile (the PMDC's torque Text, in N·m).
    pub load: T,
    /// Its rate d(load)/dt (0 when the scenario's `dtl_dt` is `ignore`).
    pub load_rate: T,
}

/// What a plant's signals are, for the tables, figures and exported code that show them:
/// names, and units written as in the docs (`rad/s²`, `N·m`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signals {
    /// What y is, e.g. `speed`.
    pub output: &'static str,
    /// Unit of y (and of r, v1, z1 and the errors r − y, e0), e.g. `rad/s`.
    pub output_unit: &'static str,
    /// What ẏ is, e.g. `acceleration`.
    pub rate: &'static str,
    /// Unit of ẏ (and of v2, z2, e1), e.g. `rad/s²`.
    pub rate_unit: &'static str,
    /// Unit of ÿ (and of the total disturbance f, z3 and u0), e.g. `rad/s³`.
    pub accel_unit: &'static str,
    /// What u is, e.g. `armature voltage`.
    pub control: &'static str,
    /// Unit of u, e.g. `V`.
    pub control_unit: &'static str,
    /// The input gain b in the parameters' symbols, e.g. `Kt/(n·La·Jeq)`.
    pub gain: &'static str,
    /// Unit of b and b0, e.g. `rad/(V·s³)`.
    pub gain_unit: &'static str,
    /// Unit of ITAE = ∫t·|r − y|dt, e.g. `rad·s`.
    pub itae_unit: &'static str,
    /// Unit of IAE = ∫|r − y|dt, e.g. `rad`.
    pub iae_unit: &'static str,
    /// Unit of ISE = ∫(r − y)²dt, e.g. `rad²/s`.
    pub ise_unit: &'static str,
    /// Unit of ISU = ∫u²dt, e.g. `V²·s`.
    pub isu_unit: &'static str,
}

/// A validated plant: pure second-order dynamics on the state `[y, ẏ]`, driven by the
/// control and the external load ([`PlantInput`]).
pub trait Plant: System<2, Input = PlantInput> {
    /// Display name.
    const NAME: &'static str;

    /// Its signals' names and units.
    const SIGNALS: Signals;

    /// Whether the dynamics see the load's rate (the PMDC's `(La/Kt)·dTL/dt`): a jump of
    /// the load is then an impulse, applied by the loop as a jump of `ẏ`
    /// ([`Plant::impulse_jump`]), and a scenario must put the load's jumps on its step grid.
    const LOAD_RATE: bool;

    /// Its dynamics `[ẏ, ÿ]` written once over the number type: its `System<2>` impl
    /// (`f64`) calls it, and the batch closed loop runs it on SIMD lanes
    /// ([`crate::lanes::Lane`]), so a lane computes the scalar bits.
    fn dynamics<T: Real>(&self, x: &[T; 2], input: PlantInput<T>) -> [T; 2];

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
