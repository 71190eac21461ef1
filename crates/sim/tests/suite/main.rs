//! The integration tests of `sond-sim`, one test binary (a module per area); its global
//! allocator counts allocations per thread for the no-allocation tests.

mod alloc_count;
mod closed_loop_invariants;
mod control_batch;
mod control_no_alloc;
mod iadrc_pmdc;
mod mass_spring_damper;
mod no_alloc;
mod paper_tables;
mod sampled_data;
mod sond_truth;
mod spec_noise_modes;
