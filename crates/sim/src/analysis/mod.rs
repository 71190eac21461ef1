//! Analysis of what a run gives: the error indices ([`metrics`]) and the control figures
//! ([`control_metrics`]) accumulated while it runs, step-halving convergence ([`refine`]),
//! the frequency response of the continuous models ([`frequency`], [`linearised`]) and of
//! the sampled update ([`discrete_response`]), the lag/noise split ([`tradeoff`]), and the
//! analysis of measured noise ([`noise_analysis`]).

pub mod control_metrics;
pub mod discrete_response;
pub mod frequency;
pub mod linearised;
pub mod metrics;
pub mod noise_analysis;
pub mod refine;
pub mod tradeoff;
