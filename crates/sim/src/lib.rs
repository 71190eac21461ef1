//! Simulation core: tracking differentiators, fixed-step integrators, sampled
//! inputs, streaming error indices and step-halving convergence checks.
//!
//! Pure library: no I/O, no threads, no command line. See `ARCHITECTURE.md`.
#![warn(missing_docs)]
// `unsafe` only where the CPU's SIMD or FMA is used, each place allowed by name:
// lanes::x86 (the intrinsics, and the switches avx2/avx512 the batch kernels run in),
// run::run_fma and closed_loop's run_fma (FMA for a function with explicit parameters: a
// closure through a switch loses their noalias, measured 0.6 M more instructions in
// 12 M on a scalar SOND run).
#![deny(unsafe_code)]

// The source is grouped by concern (one folder each); the modules keep their flat
// public paths (`sim::plant`, `sim::metrics`, …), re-exported here.
mod analysis;
mod config;
mod models;
mod numeric;
mod scenarios;
mod signals;
mod simulation;

pub use analysis::{
    control_metrics, discrete_response, frequency, linearised, metrics, noise_analysis, refine,
    tradeoff,
};
pub use config::{checker, control_spec, error, limits, spec};
use models::system;
pub use models::{adrc, differentiator, nonlinear, plant};
pub use numeric::{fast_exp, fast_log, fast_pow, fast_tanh, lanes, num};
pub use scenarios::{control_scenario, scenario};
pub use signals::{measurement, noise, record, rng, signal};
pub use simulation::{batch, closed_loop, input, integrate, run, sampled, stepping};

// every differentiator, its parameters and its law at the root (`sim::Sond`), as the
// registry's modules declare them
pub use differentiator::*;
pub use error::{ParamError, SimError};
pub use input::InputGrid;
pub use integrate::Scheme;
pub use metrics::Metrics;
pub use num::Num;
pub use scenario::{Method, MethodEntry, PaperFigures, Scenario};
pub use system::System;
