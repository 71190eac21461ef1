//! Plants driven by the controllers: the paper's PMDC motor and its load-torque profile.

mod pmdc;
mod torque;

pub use pmdc::{DtlHandling, Pmdc, PmdcInput, PmdcParams};
pub use torque::{TorqueProfile, TorqueSpec};
