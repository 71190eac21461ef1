//! The one loop that advances time for the controller scenarios: an ADRC controller on
//! a [`Plant`] (the PMDC motor by default), run continuously (one ODE of plant and
//! controller) or sampled (the controller stepped once per period Ts, its output held
//! between samples). The loop is generic over the plant, so that each plant's run is
//! compiled for it: no dynamic dispatch in the per-step loop.

use serde::{Deserialize, Serialize};

use crate::adrc::{Controller, ControllerState, CONTROLLER_STATES};
use crate::error::SimError;
use crate::integrate::{step, Scheme, StageInputs};
use crate::measurement::Measurement;
use crate::plant::{DtlHandling, OnPlant, Plant, PlantInput, Pmdc, TorqueProfile, WithPlant};
use crate::run::DIVERGENCE_LIMIT;
use crate::System;

/// Number of loop states in continuous mode: plant (2) + controller (6).
pub const LOOP_STATES: usize = 2 + CONTROLLER_STATES;

/// The set-point: 0 before `time`, `value` from `time` on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Setpoint {
    /// Set-point of the plant's output y (a speed in rad/s for the PMDC), ≠ 0.
    pub value: f64,
    /// Time of the step in s (default 0, ≥ 0).
    #[serde(default)]
    pub time: f64,
}

impl Setpoint {
    /// r(t), or its left limit r(t⁻) if `left`.
    #[inline]
    pub fn at(&self, t: f64, left: bool) -> f64 {
        if t > self.time || (!left && t == self.time) {
            self.value
        } else {
            0.0
        }
    }
}

/// How the controller runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Plant and controller form one ODE, integrated together; u is evaluated at every
    /// stage from the current controller state (the paper's reading).
    Continuous,
    /// Every `period_steps` steps the controller samples y, computes u, holds it (ZOH)
    /// and advances its own state by one step of `scheme` over the period Ts
    /// ([`Controller::sample_step`], the step `sond export` writes as code).
    Sampled {
        /// Ts in integration steps (Ts = period_steps·h at the base step).
        period_steps: usize,
        /// The controller's own discretisation.
        scheme: Scheme,
    },
}

/// Everything the loop reports at one sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSample {
    /// Step index k (t = k·h).
    pub k: usize,
    /// Time in s.
    pub t: f64,
    /// Set-point r, in the unit of y.
    pub r: f64,
    /// Reference v1 from the tracking differentiator, in the unit of y.
    pub v1: f64,
    /// Its derivative estimate v2, in the unit of ẏ.
    pub v2: f64,
    /// Plant output y = x1 (the PMDC's shaft speed, rad/s).
    pub y: f64,
    /// What the controller measures: y + noise.
    pub y_measured: f64,
    /// ẏ = x2 (the PMDC's acceleration, rad/s²).
    pub ydot: f64,
    /// Observer estimate of y.
    pub z1: f64,
    /// Observer estimate of ẏ.
    pub z2: f64,
    /// Observer estimate of the total disturbance.
    pub z3: f64,
    /// The actual total disturbance f = ÿ − b0·u from the plant model (impulses excluded).
    pub total_disturbance: f64,
    /// Applied control (the PMDC's armature voltage, V).
    pub u: f64,
    /// External load from the `torque` profile (the PMDC's torque, N·m).
    pub text: f64,
}

impl ControlSample {
    /// Set-point error r − y.
    #[inline]
    pub fn error(&self) -> f64 {
        self.r - self.y
    }

    /// The law's first error e0 = v1 − z1.
    #[inline]
    pub fn e0(&self) -> f64 {
        self.v1 - self.z1
    }

    /// The law's second error e1 = v2 − z2.
    #[inline]
    pub fn e1(&self) -> f64 {
        self.v2 - self.z2
    }
}

/// Receives every sample of a run.
pub trait ControlObserver {
    /// Called at every step time t_k, k = 0 … steps (the end included), in order.
    fn observe(&mut self, s: &ControlSample);
}

/// Keeps every `every`-th sample, for time series and plots.
#[derive(Debug, Clone)]
pub struct Trace {
    /// Keep samples whose step index is a multiple of this.
    pub every: usize,
    /// The kept samples.
    pub samples: Vec<ControlSample>,
}

impl ControlObserver for Trace {
    fn observe(&mut self, s: &ControlSample) {
        if s.k.is_multiple_of(self.every.max(1)) {
            self.samples.push(*s);
        }
    }
}

/// A validated closed loop: plant, controller, inputs and mode. `P` is a [`Plant`]
/// (the PMDC by default) or the registry's [`crate::plant::AnyPlant`], as a validated
/// scenario holds it ([`WithPlant`]: its run matches it once, then runs the concrete
/// plant's loop).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop<P = Pmdc> {
    /// The plant.
    pub plant: P,
    /// The controller.
    pub controller: Controller,
    /// The set-point.
    pub setpoint: Setpoint,
    /// The external load (the `torque` profile).
    pub torque: TorqueProfile,
    /// Whether the load's rate enters (the PMDC's dTL/dt), for a plant whose dynamics see it.
    pub dtl: DtlHandling,
    /// Measurement noise on y.
    pub noise: Measurement,
    /// Continuous or sampled controller.
    pub mode: Mode,
    /// The plant's (and in continuous mode the whole loop's) integration scheme.
    pub scheme: Scheme,
}

/// The loop's parts and the concrete plant it runs on, borrowed for one run: every step
/// of the run is compiled for the plant type `Q`.
struct On<'a, P, Q> {
    l: &'a ClosedLoop<P>,
    plant: &'a Q,
}

impl<P, Q> Clone for On<'_, P, Q> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P, Q> Copy for On<'_, P, Q> {}

/// The whole loop as one system (continuous mode): `[x1, x2, td1, td2, z1, z2, z3, I]`.
struct Continuous<'a, P, Q>(On<'a, P, Q>);

impl<P, Q: Plant> System<LOOP_STATES> for Continuous<'_, P, Q> {
    /// Whether to take the left limits of the inputs at `t` (see [`STAGES`]).
    type Input = bool;

    #[inline(always)]
    fn deriv(&self, t: f64, x: &[f64; LOOP_STATES], left: bool) -> [f64; LOOP_STATES] {
        let on = self.0;
        let l = on.l;
        let c = controller_state(x);
        let r = l.setpoint.at(t, left);
        let u = l.controller.control(&c, r);
        let p = on.plant.deriv(t, &[x[0], x[1]], l.plant_input(t, u, left));
        let dc = l.controller.deriv(t, &c, r, l.measure(t, x[0]), u);
        let mut d = [0.0; LOOP_STATES];
        d[0] = p[0];
        d[1] = p[1];
        d[2..].copy_from_slice(&dc);
        d
    }
}

/// The plant alone under a held control (sampled mode).
struct Held<'a, P, Q>(On<'a, P, Q>, f64);

impl<P, Q: Plant> System<2> for Held<'_, P, Q> {
    /// Whether to take the left limits of the inputs at `t` (see [`STAGES`]).
    type Input = bool;

    #[inline]
    fn deriv(&self, t: f64, x: &[f64; 2], left: bool) -> [f64; 2] {
        let on = self.0;
        on.plant.deriv(t, x, on.l.plant_input(t, self.1, left))
    }
}

#[inline]
fn controller_state(x: &[f64; LOOP_STATES]) -> ControllerState {
    std::array::from_fn(|i| x[i + 2])
}

/// The stage at the end of a step takes the inputs' left limits: a set-point or torque jump
/// (or a kink) that falls on a step boundary then belongs entirely to the next step, and
/// the step before it stays smooth (otherwise one stage would see the jump: an O(h) error).
const STAGES: StageInputs<bool> = StageInputs {
    start: false,
    mid: false,
    end: true,
};

fn finite<const N: usize>(x: &[f64; N]) -> bool {
    // `!(a < L)` is also true for NaN.
    x.iter().all(|v| v.abs() < DIVERGENCE_LIMIT)
}

fn diverged(t: f64) -> SimError {
    SimError::Diverged {
        what: "closed loop",
        t,
        limit: DIVERGENCE_LIMIT,
    }
}

impl<P: WithPlant> ClosedLoop<P> {
    /// Run `steps` steps of length `h` from rest, handing every sample to `obs`.
    ///
    /// In sampled mode `h` is the plant's step and Ts = `period_steps`·`h_base`, so
    /// callers that halve `h` pass `period_steps` scaled accordingly (see
    /// [`ClosedLoop::with_halvings`]).
    pub fn run<O: ControlObserver>(
        &self,
        h: f64,
        steps: usize,
        obs: &mut O,
    ) -> Result<(), SimError> {
        self.plant.with(Run {
            l: self,
            h,
            steps,
            obs,
        })
    }
}

/// A run's arguments, waiting for the concrete plant ([`WithPlant::with`]).
struct Run<'a, P, O> {
    l: &'a ClosedLoop<P>,
    h: f64,
    steps: usize,
    obs: &'a mut O,
}

impl<P, O: ControlObserver> OnPlant for Run<'_, P, O> {
    type Out = Result<(), SimError>;

    #[inline]
    fn on<Q: Plant>(self, plant: &Q) -> Self::Out {
        On { l: self.l, plant }.run(self.h, self.steps, self.obs)
    }
}

impl<P: Clone> ClosedLoop<P> {
    /// The same loop for the base step halved `halvings` times (a sampled controller
    /// keeps its period Ts: it spans twice as many plant steps per halving).
    pub fn with_halvings(&self, halvings: u32) -> ClosedLoop<P> {
        let mut l = self.clone();
        if let Mode::Sampled { period_steps, .. } = &mut l.mode {
            *period_steps <<= halvings;
        }
        l
    }
}

impl<P> ClosedLoop<P> {
    #[inline]
    fn plant_input(&self, t: f64, u: f64, left: bool) -> PlantInput {
        let (load, slope) = if left {
            self.torque.left_limit(t)
        } else {
            (self.torque.value(t), self.torque.slope(t))
        };
        PlantInput {
            u,
            load,
            load_rate: match self.dtl {
                DtlHandling::Include => slope,
                DtlHandling::Ignore => 0.0,
            },
        }
    }

    /// y as measured: y + Σ noise(t).
    #[inline]
    fn measure(&self, t: f64, y: f64) -> f64 {
        self.noise.measure(y, t)
    }
}

impl<P, Q: Plant> On<'_, P, Q> {
    /// The actual total disturbance f = ÿ − b0·u ([`Plant::total_disturbance`]).
    #[inline]
    fn total_disturbance(&self, t: f64, x: &[f64; 2], u: f64) -> f64 {
        let input = self.l.plant_input(t, u, false);
        self.plant
            .total_disturbance(t, x, input, self.l.controller.b0)
    }

    fn sample(&self, k: usize, t: f64, x: &[f64; 2], c: &ControllerState, u: f64) -> ControlSample {
        let l = self.l;
        let r = l.setpoint.at(t, false);
        let (v1, v2) = l.controller.reference(c, r);
        ControlSample {
            k,
            t,
            r,
            v1,
            v2,
            y: x[0],
            y_measured: l.measure(t, x[0]),
            ydot: x[1],
            z1: c[2],
            z2: c[3],
            z3: c[4],
            total_disturbance: self.total_disturbance(t, x, u),
            u,
            text: l.torque.value(t),
        }
    }

    /// Apply the impulses of the load's rate at load jumps with time ≤ t (exact effect: a
    /// jump of x2), starting from jump `next`; returns the next pending jump.
    fn apply_jumps(&self, mut next: usize, t: f64, h: f64, x2: &mut f64) -> usize {
        if !Q::LOAD_RATE || self.l.dtl == DtlHandling::Ignore {
            return next;
        }
        while let Some((tj, dt)) = self.l.torque.jumps().nth(next) {
            if tj > t + 1e-9 * h {
                break;
            }
            *x2 += self.plant.impulse_jump(dt);
            next += 1;
        }
        next
    }

    #[allow(unsafe_code)] // the FMA dispatch
    fn run<O: ControlObserver>(self, h: f64, steps: usize, obs: &mut O) -> Result<(), SimError> {
        // as `run::run`: compiled with FMA where the CPU has it, so that the SOND TD's
        // `mul_add`s are instructions, not libm calls (the same bits either way)
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has FMA, the only feature the function enables.
            return unsafe { self.run_fma(h, steps, obs) };
        }
        self.run_modes(h, steps, obs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    #[allow(unsafe_code)]
    unsafe fn run_fma<O: ControlObserver>(
        self,
        h: f64,
        steps: usize,
        obs: &mut O,
    ) -> Result<(), SimError> {
        self.run_modes(h, steps, obs)
    }

    #[inline(always)]
    fn run_modes<O: ControlObserver>(
        self,
        h: f64,
        steps: usize,
        obs: &mut O,
    ) -> Result<(), SimError> {
        match self.l.mode {
            Mode::Continuous => self.run_continuous(h, steps, obs),
            Mode::Sampled {
                period_steps,
                scheme,
            } => self.run_sampled(h, steps, period_steps, scheme, obs),
        }
    }

    #[inline(always)]
    fn run_continuous<O: ControlObserver>(
        self,
        h: f64,
        steps: usize,
        obs: &mut O,
    ) -> Result<(), SimError> {
        let l = self.l;
        let sys = Continuous(self);
        let mut x = [0.0; LOOP_STATES];
        let mut next_jump = 0;
        for k in 0..=steps {
            let t = k as f64 * h;
            next_jump = self.apply_jumps(next_jump, t, h, &mut x[1]);
            let c = controller_state(&x);
            let u = l.controller.control(&c, l.setpoint.at(t, false));
            obs.observe(&self.sample(k, t, &[x[0], x[1]], &c, u));
            if k == steps {
                break;
            }
            x = step(l.scheme, &sys, t, &x, h, STAGES);
            if !finite(&x) {
                return Err(diverged((k + 1) as f64 * h));
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn run_sampled<O: ControlObserver>(
        self,
        h: f64,
        steps: usize,
        period_steps: usize,
        ctrl_scheme: Scheme,
        obs: &mut O,
    ) -> Result<(), SimError> {
        let l = self.l;
        let ts = period_steps as f64 * h;
        let mut x = [0.0; 2];
        let mut c: ControllerState = [0.0; CONTROLLER_STATES];
        // What the controller acted on at the last sampling instant (shown between samples).
        let mut held = c;
        let mut u = 0.0;
        let mut next_jump = 0;
        for k in 0..=steps {
            let t = k as f64 * h;
            next_jump = self.apply_jumps(next_jump, t, h, &mut x[1]);
            if k % period_steps == 0 {
                // Sample, compute and hold u, then advance the controller over Ts.
                let r = l.setpoint.at(t, false);
                let y = l.measure(t, x[0]);
                held = c;
                (u, c) = l.controller.sample_step(&held, r, y, ts, ctrl_scheme);
                obs.observe(&self.sample(k, t, &x, &held, u));
                if !finite(&c) {
                    return Err(diverged(t + ts));
                }
            } else {
                obs.observe(&self.sample(k, t, &x, &held, u));
            }
            if k == steps {
                break;
            }
            x = step(l.scheme, &Held(self, u), t, &x, h, STAGES);
            if !finite(&x) {
                return Err(diverged((k + 1) as f64 * h));
            }
        }
        Ok(())
    }
}
