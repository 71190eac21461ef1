//! The one loop that owns time for the open-loop (differentiator) scenarios.

use crate::differentiator::{Differentiator, State};
use crate::error::SimError;
use crate::input::InputGrid;
use crate::metrics::{Accumulator, MetricWindow, Metrics};

/// A state beyond this magnitude is taken as diverged.
pub const DIVERGENCE_LIMIT: f64 = 1e12;

/// What the loop hands its observer at every sample time `t_k`, before step k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Sample index k.
    pub k: usize,
    /// Sample time `t_k = k·h`.
    pub t: f64,
    /// The measured input (clean + noise).
    pub measured: f64,
    /// The clean input.
    pub clean: f64,
    /// The exact derivative of the clean input.
    pub truth: f64,
    /// The method's tracked signal.
    pub tracked: f64,
    /// The method's derivative estimate.
    pub estimate: f64,
}

impl Sample {
    /// The differentiation error `e = truth − estimate` (methods.md §1).
    #[inline]
    pub fn error(&self) -> f64 {
        self.truth - self.estimate
    }
}

/// Receives every sample of a run.
pub trait Observer {
    /// Called at every sample time, in order.
    fn observe(&mut self, s: &Sample);
}

impl Observer for Accumulator {
    #[inline(always)]
    fn observe(&mut self, s: &Sample) {
        self.push_sample(s.t, s.error(), s.measured, s.estimate);
    }
}

/// Keeps every sample, for plots and time series (not for cost evaluations).
impl Observer for Vec<Sample> {
    fn observe(&mut self, s: &Sample) {
        self.push(*s);
    }
}

/// Run differentiator `d` over the whole grid, from its initial state.
///
/// On x86-64 CPUs with fused multiply-add the loop is compiled with it (detected at run
/// time), so that the `f64::mul_add` of the SOND (`Sond::deriv`, `crate::fast_tanh`) is
/// one instruction rather than a libm call; the results are the same bits either way.
#[allow(unsafe_code)] // the FMA dispatch
pub fn run<D: Differentiator, O: Observer>(
    d: &D,
    grid: &InputGrid,
    obs: &mut O,
) -> Result<(), SimError> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA, the only feature the function enables.
        return unsafe { run_fma(d, grid, obs) };
    }
    run_loop(d, grid, obs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
#[allow(unsafe_code)]
unsafe fn run_fma<D: Differentiator, O: Observer>(
    d: &D,
    grid: &InputGrid,
    obs: &mut O,
) -> Result<(), SimError> {
    run_loop(d, grid, obs)
}

#[inline(always)]
fn run_loop<D: Differentiator, O: Observer>(
    d: &D,
    grid: &InputGrid,
    obs: &mut O,
) -> Result<(), SimError> {
    let h = grid.step();
    d.check_step(h)?;
    let mut x = d.initial_state();
    for k in 0..grid.steps() {
        let t = grid.time(k);
        obs.observe(&Sample {
            k,
            t,
            measured: grid.measured(k),
            clean: grid.clean(k),
            truth: grid.truth(k),
            tracked: d.tracked_signal(&x),
            estimate: d.derivative_estimate(&x),
        });
        d.advance(grid.scheme(), t, &mut x, h, grid.stage_inputs(k));
        if !x.within(DIVERGENCE_LIMIT) {
            return Err(SimError::Diverged {
                what: D::NAME,
                t: grid.time(k + 1),
                limit: DIVERGENCE_LIMIT,
            });
        }
    }
    Ok(())
}

/// The indices of `d` on `grid`: one cost evaluation, nothing allocated.
pub fn evaluate<D: Differentiator>(
    d: &D,
    grid: &InputGrid,
    window: MetricWindow,
) -> Result<Metrics, SimError> {
    let mut acc = Accumulator::new(window, grid.step());
    run(d, grid, &mut acc)?;
    Ok(acc.finish())
}
