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

pub mod adrc;
pub mod analysis;
pub mod batch;
pub mod checker;
pub mod closed_loop;
pub mod control_metrics;
pub mod control_scenario;
pub mod control_spec;
pub mod differentiator;
pub mod discrete_response;
pub mod error;
pub mod fast_tanh;
pub mod frequency;
pub mod input;
pub mod integrate;
pub mod lanes;
pub mod limits;
pub mod linearised;
pub mod measurement;
pub mod metrics;
pub mod noise;
pub mod nonlinear;
pub mod num;
mod params;
pub mod plant;
pub mod record;
pub mod refine;
pub mod rng;
pub mod run;
pub mod sampled;
pub mod scenario;
pub mod signal;
pub mod spec;
pub mod stepping;
mod system;
pub mod tradeoff;

pub use differentiator::{
    Butterworth, ButterworthParams, Differentiator, HanTd, HanTdParams, Hcnd, HcndParams, Hgtd,
    HgtdParams, Kalman, KalmanParams, LinearTd, LinearTdParams, Provenance, Rcnd, RcndParams, Red,
    RedParams, Reucaod, ReucaodParams, Savgol, SavgolParams, Sond, SondParams,
};
pub use error::{ParamError, SimError};
pub use input::InputGrid;
pub use integrate::Scheme;
pub use metrics::Metrics;
pub use num::Num;
pub use scenario::{Method, MethodEntry, PaperFigures, Scenario};
pub use system::System;
