//! ADRC building blocks: tracking differentiators, nominal laws (INLSEF, NLSEF, PD),
//! extended state observers (SMESO, LESO) and the control law `u = (u0 − z3)/b0`.
//!
//! Each block is a plain serde parameter struct and a validated value built from it;
//! [`Controller`] composes them into one pure block that [`crate::closed_loop`] runs.

mod control_law;
mod controller;
mod inlsef;
mod leso;
mod nlsef;
mod smeso;
mod tracking;

pub use control_law::{control_law, control_law_of, Law};
pub use controller::{Controller, ControllerState, Observer, CONTROLLER_STATES};
pub use inlsef::{inlsef_u0, Inlsef, InlsefParams};
pub use leso::{leso_deriv, Leso, LesoParams};
pub use nlsef::{nlsef_u0, pd_u0, Nlsef, NlsefParams, PdParams};
pub use smeso::{smeso_deriv, smeso_g, Smeso, SmesoParams};
pub use tracking::{han_deriv, HanTdParams, Tracking};
