//! Batch evaluation: several candidates stepped in lockstep over the same input
//! (structure of arrays in SIMD registers, [`Simd`]), for tuning: SONDs on an input grid
//! (`sond.rs`), controllers on one closed loop (`control.rs`).
//!
//! The arithmetic of each lane is the scalar path's, operation for operation (the models
//! are written once over [`crate::lanes::Lane`]), so the results are bit-identical to the
//! scalar path's.

mod control;
mod math;
mod sond;

pub use control::control_batch;
pub use math::MathFn;
pub use sond::{sond_batch, sond_batch_with, Simd};
