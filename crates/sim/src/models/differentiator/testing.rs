//! Test helpers shared by the methods' unit tests.

use super::Differentiator;
use crate::input::InputGrid;
use crate::integrate::Scheme;
use crate::run::{run, Sample};
use crate::signal::Signal;

/// The paper's clean input, sin(2πt).
pub fn unit_sine() -> Signal {
    Signal::Sine {
        amplitude: 1.0,
        frequency: 1.0,
        phase: 0.0,
    }
}

/// Every sample of `d` on `signal` (noise-free) with RK4 at step `h` up to `horizon`.
pub fn trace<D: Differentiator>(d: &D, signal: &Signal, h: f64, horizon: f64) -> Vec<Sample> {
    let steps = (horizon / h).round() as usize;
    let grid = InputGrid::sample(
        signal,
        &crate::measurement::Measurement::clean(),
        Scheme::Rk4,
        h,
        steps,
    );
    let mut samples = Vec::new();
    run(d, &grid, &mut samples).expect("the run stays bounded");
    samples
}

/// Largest |true derivative − estimate| from `settle` s on, on a noise-free sin(2πt).
pub fn max_error_after<D: Differentiator>(d: &D, h: f64, horizon: f64, settle: f64) -> f64 {
    trace(d, &unit_sine(), h, horizon)
        .iter()
        .filter(|s| s.t >= settle)
        .map(|s| s.error().abs())
        .fold(0.0, f64::max)
}
