//! Batch evaluation: several candidates of one method stepped in lockstep over the
//! same input (structure of arrays, [`LANES`] lanes), for tuning.
//!
//! The arithmetic of each lane is the scalar path's, operation for operation (the SOND's
//! tanh is [`crate::fast_tanh::tanh`] on both paths, so that the lanes vectorise), so the
//! results are bit-identical to the scalar path's.

mod sond;

pub use sond::{sond_batch, sond_batch_width};

/// The widest batch: candidates stepped in lockstep by one kernel call; a 4-lane kernel
/// takes a remainder of up to 4. Measured here (AMD EPYC, AVX2): 4 lanes take about as
/// long as 1 (the RK4 stages are a latency chain), 8 lanes 1.6× as long, 16 lanes 3.8×
/// (register spills), so 8 gives the most evaluations per second.
pub const LANES: usize = 8;
