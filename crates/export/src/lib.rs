//! The code generator of `sond export`: a tuned record's parameters in other tools'
//! formats, and its sampled-data implementation as code (C, Python, MATLAB/Octave): the
//! update of a tuned differentiator ([`ExportSet`]) or the sampled ADRC controller of a
//! tuned controller set ([`controller::ControllerSet`]). Text in, text out: the caller
//! reads the record and writes the result.
//!
//! Every generator writes the step of the Rust reference ([`sim::sampled::Law`] and
//! [`sim::sampled::sampled_step`] for differentiators,
//! [`sim::adrc::Controller::sample_step`] for controllers) with the same operations in
//! the same order and its constants derived in Rust and printed in shortest round-trip
//! form, so that the double-precision code reproduces Rust bit for bit where the C
//! library's `tanh`, `exp` and `pow` are the ones Rust calls, and to ~1e-12 where Rust
//! uses its own tanh and fused multiply-adds (the SOND's `sim::fast_tanh`, within 8 ulp
//! of libm's) (tested:
//! tests/suite/export.rs, tests/suite/export_controller.rs).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod controller;
pub mod filter;
mod format;
mod law_code;
mod set;
mod step_plan;
mod trace;

pub use format::Format;
use set::{check_record, code_text, ident_of, printable_constants};
pub use set::{lit, lit32, wrap, Export, ExportSet, EXPORT_VERSION};
