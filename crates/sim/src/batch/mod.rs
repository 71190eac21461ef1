//! Batch evaluation: several candidates of one method stepped in lockstep over the
//! same input (structure of arrays, [`LANES`] lanes), for tuning.
//!
//! The arithmetic of each lane is the scalar path's, operation for operation (the SOND's
//! tanh is [`crate::fast_tanh::tanh`] on both paths, so that the lanes vectorise), so the
//! results are bit-identical to the scalar path's.

mod sond;

pub use sond::sond_batch;

/// The widest batch: candidates stepped in lockstep by one kernel call. Narrower kernels
/// (8 and 4 lanes) take the remainder, so a batch of any size wastes at most 3 lanes.
pub const LANES: usize = 16;
