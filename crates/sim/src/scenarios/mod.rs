//! Scenarios: a validated differentiator comparison ([`scenario`]: signal, noise, step,
//! window, methods) and a validated controller scenario ([`control_scenario`]: plant,
//! controller, load), the trusted values the loops run.

pub mod control_scenario;
pub mod scenario;
