//! Batch evaluation: several candidates of one method stepped in lockstep over the
//! same input (structure of arrays in SIMD registers, [`Simd`]), for tuning.
//!
//! The arithmetic of each lane is the scalar path's, operation for operation (the SOND's
//! `deriv` and tanh are written once over [`crate::lanes::Lane`]), so the results are
//! bit-identical to the scalar path's.

mod math;
mod sond;

pub use math::MathFn;
pub use sond::{sond_batch, sond_batch_with, Simd};
