//! A validated controller scenario, and its evaluation with the convergence check.

use crate::adrc::Controller;
use crate::batch::{control_batch, Simd};
use crate::closed_loop::{ClosedLoop, Trace};
use crate::control_metrics::{ControlAccumulator, ControlMetrics};
use crate::error::SimError;
use crate::plant::AnyPlant;
use crate::refine::{refine, Refinement, RefinementSettings};

/// A validated controller scenario (built by [`crate::control_spec::ControlScenarioSpec::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlScenario {
    /// Short name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The controller's label.
    pub label: String,
    /// Plant (any registered kind), controller, inputs and mode.
    pub closed_loop: ClosedLoop<AnyPlant>,
    /// Base step h in s.
    pub step: f64,
    /// Number of steps of length `step`.
    pub steps: usize,
    /// Keep every this many base steps in the time series.
    pub output_every: usize,
    /// Settling band as a fraction of the set-point.
    pub band: f64,
    /// Step-halving settings.
    pub refinement: RefinementSettings,
}

impl ControlScenario {
    /// Horizon in s.
    pub fn horizon(&self) -> f64 {
        self.steps as f64 * self.step
    }

    fn accumulator(&self) -> ControlAccumulator {
        let l = &self.closed_loop;
        ControlAccumulator::new(
            l.setpoint.value,
            l.setpoint.time,
            l.torque.first_change(),
            self.band,
        )
    }

    /// The figures at the base step halved `halvings` times (nothing allocated per step).
    pub fn evaluate(&self, halvings: u32) -> Result<ControlMetrics, SimError> {
        let mut acc = self.accumulator();
        self.closed_loop.with_halvings(halvings).figures(
            self.halved(halvings),
            self.steps << halvings,
            &mut acc,
        )?;
        Ok(acc.finish())
    }

    /// The base step halved `halvings` times.
    fn halved(&self, halvings: u32) -> f64 {
        self.step / f64::powi(2.0, halvings as i32)
    }

    /// [`ControlScenario::evaluate`] of this scenario with each of `controllers` in place
    /// of its own, in lockstep on the CPU's SIMD lanes where they share their block kinds
    /// ([`crate::batch::control_batch`]): result `i` is what `evaluate` gives with
    /// `controllers[i]`, bit for bit, whatever the lanes.
    pub fn evaluate_many(
        &self,
        controllers: &[Controller],
        halvings: u32,
    ) -> Vec<Result<ControlMetrics, SimError>> {
        self.evaluate_many_with(controllers, halvings, Simd::Auto, usize::MAX)
    }

    /// [`ControlScenario::evaluate_many`] on `simd`'s kernels, in pieces of at most
    /// `widest` lanes (for measuring and testing the kernels; the results are the same).
    pub fn evaluate_many_with(
        &self,
        controllers: &[Controller],
        halvings: u32,
        simd: Simd,
        widest: usize,
    ) -> Vec<Result<ControlMetrics, SimError>> {
        control_batch(
            &self.closed_loop.with_halvings(halvings),
            controllers,
            self.halved(halvings),
            self.steps << halvings,
            &self.accumulator(),
            simd,
            widest,
        )
    }

    /// The figures at the base step and its halvings, until they change by at most
    /// the tolerance.
    pub fn assess(&self) -> Result<Refinement<ControlMetrics>, SimError> {
        refine(self.refinement, self.step, |halvings, _| {
            self.evaluate(halvings)
        })
    }

    /// The time series at the base step (every `output_every`-th sample) and the figures.
    pub fn trace(&self) -> Result<(Trace, ControlMetrics), SimError> {
        struct Both<'a>(&'a mut Trace, &'a mut ControlAccumulator);
        impl crate::closed_loop::ControlObserver for Both<'_> {
            fn observe(&mut self, s: &crate::closed_loop::ControlSample) {
                self.0.observe(s);
                self.1.observe(s);
            }
        }
        let mut trace = Trace {
            every: self.output_every,
            samples: Vec::with_capacity(self.steps / self.output_every + 1),
        };
        let mut acc = self.accumulator();
        self.closed_loop
            .run(self.step, self.steps, &mut Both(&mut trace, &mut acc))?;
        Ok((trace, acc.finish()))
    }
}
