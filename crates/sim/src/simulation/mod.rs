//! Simulation loops: the one loop that owns time for differentiators ([`run`]) and for
//! controllers ([`closed_loop`]), the integrators as Butcher tableaux ([`integrate`]), the
//! input sampled once per run ([`input`]), the step rule ([`stepping`]), the sampled-data
//! update an embedded target runs ([`sampled`]), and the SOND's batch kernel that steps
//! candidates in lockstep in SIMD lanes ([`batch`]).

pub mod batch;
pub mod closed_loop;
pub mod input;
pub mod integrate;
pub mod run;
pub mod sampled;
pub mod stepping;
