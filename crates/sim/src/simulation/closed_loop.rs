//! The one loop that advances time for the controller scenarios: an ADRC controller on
//! a [`Plant`] (the PMDC motor by default), run continuously (one ODE of plant and
//! controller) or sampled (the controller stepped once per period Ts, its output held
//! between samples). The loop is generic over the plant, so that each plant's run is
//! compiled for it: no dynamic dispatch in the per-step loop.

use serde::{Deserialize, Serialize};

use crate::adrc::{generic, Controller, ControllerState, Gains, CONTROLLER_STATES};
use crate::control_metrics::ControlAccumulator;
use crate::error::SimError;
use crate::integrate::{step, Node, Scheme, StageInputs};
use crate::lanes::{Lane, MAX_LANES};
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
pub(crate) struct On<'a, P, Q> {
    l: &'a ClosedLoop<P>,
    plant: &'a Q,
}

impl<P, Q> Clone for On<'_, P, Q> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P, Q> Copy for On<'_, P, Q> {}

/// The inputs of one stage of a step: its time, and whether it takes the inputs' left
/// limits (the stage at the end of a step: a set-point or torque jump, or a kink, that
/// falls on a step boundary then belongs entirely to the next step, and the step before it
/// stays smooth; otherwise one stage would see the jump: an O(h) error). The time is
/// scalar, shared by every lane of a batch: the set-point, the load and the noise are
/// evaluated once per stage and splat.
#[derive(Debug, Clone, Copy)]
struct Stage {
    t: f64,
    left: bool,
}

/// The stages' inputs of the step from `t` (each stage time as the stepper computes it,
/// `t + c·h`).
#[inline(always)]
fn stages(t: f64, h: f64) -> StageInputs<Stage> {
    let at = |node: Node, left| Stage {
        t: match node {
            Node::Start => t,
            _ => t + node.fraction() * h,
        },
        left,
    };
    StageInputs {
        start: at(Node::Start, false),
        mid: at(Node::Mid, false),
        end: at(Node::End, true),
    }
}

/// The whole loop as one system (continuous mode): `[x1, x2, td1, td2, z1, z2, z3, I]`,
/// over the number type `T` of the state (`f64`, or a batch's lanes) with the gains `G`.
struct Continuous<'a, P, Q, G>(On<'a, P, Q>, &'a G);

impl<T: Lane, P, Q: Plant, G: Gains<T>> System<LOOP_STATES, T> for Continuous<'_, P, Q, G> {
    type Input = Stage;

    #[inline(always)]
    fn deriv(&self, _: T, x: &[T; LOOP_STATES], s: Stage) -> [T; LOOP_STATES] {
        let (on, g) = (self.0, self.1);
        let l = on.l;
        let c = controller_state(x);
        let r = T::splat(l.setpoint.at(s.t, s.left));
        let u = generic::control(g, &c, r);
        let p = on
            .plant
            .dynamics(&[x[0], x[1]], l.plant_input(s.t, u, s.left));
        let dc = generic::deriv(g, &c, r, l.noise.measure_of(x[0], s.t), u);
        let mut d = [T::splat(0.0); LOOP_STATES];
        d[0] = p[0];
        d[1] = p[1];
        d[2..].copy_from_slice(&dc);
        d
    }
}

/// The plant alone under a held control (sampled mode).
struct Held<'a, P, Q, T>(On<'a, P, Q>, T);

impl<T: Lane, P, Q: Plant> System<2, T> for Held<'_, P, Q, T> {
    type Input = Stage;

    #[inline(always)]
    fn deriv(&self, _: T, x: &[T; 2], s: Stage) -> [T; 2] {
        let on = self.0;
        on.plant.dynamics(x, on.l.plant_input(s.t, self.1, s.left))
    }
}

#[inline(always)]
fn controller_state<T: Copy>(x: &[T; LOOP_STATES]) -> [T; CONTROLLER_STATES] {
    std::array::from_fn(|i| x[i + 2])
}

/// Where each lane of `x` has left `|x| < DIVERGENCE_LIMIT` (`!(a < L)` is also true for NaN).
#[inline(always)]
fn beyond<T: Lane, const N: usize>(x: &[T; N]) -> T::Mask {
    let limit = T::splat(DIVERGENCE_LIMIT);
    let mut inside = x[0].abs().lt(limit);
    for v in &x[1..] {
        inside = inside & v.abs().lt(limit);
    }
    !inside
}

/// Each lane's time of divergence (NaN: none yet): the first time its state left the
/// limit, as the scalar loop reports it ([`SimError::Diverged`]) before it stops.
#[derive(Clone, Copy)]
struct Divergence<T>(T);

impl<T: Lane> Divergence<T> {
    /// Mark the lanes `bad` that have not diverged yet as diverged at `t`; whether every
    /// lane has diverged now (the loop then stops: the scalar loop at its first).
    #[inline(always)]
    fn mark(&mut self, bad: T::Mask, t: f64) -> bool {
        let fresh = bad & self.0.is_nan();
        self.0 = T::select(fresh, T::splat(t), self.0);
        let mut at = [0.0; MAX_LANES];
        self.0.store(&mut at);
        at[..T::LANES].iter().all(|t| !t.is_nan())
    }
}

fn diverged(t: f64) -> SimError {
    SimError::Diverged {
        what: "closed loop",
        t,
        limit: DIVERGENCE_LIMIT,
    }
}

/// A lane's outcome: its figures or its divergence.
pub(crate) fn outcome<M>(at: f64, m: M) -> Result<M, SimError> {
    if at.is_nan() {
        Ok(m)
    } else {
        Err(diverged(at))
    }
}

/// What the loop shows its watcher at every step time t_k: the state of the plant and of
/// the controller, and the control, in the loop's number type; the set-point (scalar).
pub(crate) trait Watch<T> {
    /// The sample at step `k`, time `t`.
    fn see(&mut self, k: usize, t: f64, r: f64, x: &[T; 2], c: &[T; CONTROLLER_STATES], u: T);
}

/// The figures alone (every lane's, no [`ControlSample`] built).
impl<T: Lane> Watch<T> for ControlAccumulator<T> {
    #[inline(always)]
    fn see(&mut self, _: usize, t: f64, r: f64, x: &[T; 2], _: &[T; CONTROLLER_STATES], u: T) {
        self.push(t, r, x[0], u);
    }
}

/// A [`ControlObserver`] shown each [`ControlSample`] of a scalar run.
struct Samples<'a, P, Q, O>(On<'a, P, Q>, &'a mut O);

impl<P, Q: Plant, O: ControlObserver> Watch<f64> for Samples<'_, P, Q, O> {
    #[inline(always)]
    fn see(&mut self, k: usize, t: f64, _: f64, x: &[f64; 2], c: &ControllerState, u: f64) {
        self.1.observe(&self.0.sample(k, t, x, c, u));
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

    /// [`ClosedLoop::run`] into the figures alone: the same run and the same figures as
    /// `run` with `acc` as its observer, without building each [`ControlSample`].
    pub fn figures(
        &self,
        h: f64,
        steps: usize,
        acc: &mut ControlAccumulator,
    ) -> Result<(), SimError> {
        self.plant.with(Figures {
            l: self,
            h,
            steps,
            acc,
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
        let on = On { l: self.l, plant };
        on.run(
            &self.l.controller,
            self.h,
            self.steps,
            &mut Samples(on, self.obs),
        )
    }
}

/// [`ClosedLoop::figures`]'s arguments, waiting for the concrete plant.
struct Figures<'a, P> {
    l: &'a ClosedLoop<P>,
    h: f64,
    steps: usize,
    acc: &'a mut ControlAccumulator,
}

impl<P> OnPlant for Figures<'_, P> {
    type Out = Result<(), SimError>;

    #[inline]
    fn on<Q: Plant>(self, plant: &Q) -> Self::Out {
        On { l: self.l, plant }.run(&self.l.controller, self.h, self.steps, self.acc)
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
    /// What drives the plant at `t` under the control `u` (the load and its rate shared,
    /// splat).
    #[inline(always)]
    fn plant_input<T: Lane>(&self, t: f64, u: T, left: bool) -> PlantInput<T> {
        let (load, slope) = if left {
            self.torque.left_limit(t)
        } else {
            (self.torque.value(t), self.torque.slope(t))
        };
        PlantInput {
            u,
            load: T::splat(load),
            load_rate: T::splat(match self.dtl {
                DtlHandling::Include => slope,
                DtlHandling::Ignore => 0.0,
            }),
        }
    }

    /// y as measured: y + Σ noise(t).
    #[inline]
    fn measure(&self, t: f64, y: f64) -> f64 {
        self.noise.measure(y, t)
    }
}

impl<'a, P, Q: Plant> On<'a, P, Q> {
    /// The loop `l` on its concrete plant `plant`.
    pub(crate) fn new(l: &'a ClosedLoop<P>, plant: &'a Q) -> Self {
        On { l, plant }
    }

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
    #[inline(always)]
    fn apply_jumps<T: Lane>(&self, mut next: usize, t: f64, h: f64, x2: &mut T) -> usize {
        if !Q::LOAD_RATE || self.l.dtl == DtlHandling::Ignore {
            return next;
        }
        while let Some((tj, dt)) = self.l.torque.jumps().nth(next) {
            if tj > t + 1e-9 * h {
                break;
            }
            *x2 = *x2 + T::splat(self.plant.impulse_jump(dt));
            next += 1;
        }
        next
    }

    /// The scalar run (the loop on `f64`) of the controller `ctl` (the loop's own, or a
    /// batch's candidate that goes alone), watched by `w`.
    #[allow(unsafe_code)] // the FMA dispatch
    pub(crate) fn run<W: Watch<f64>>(
        self,
        ctl: &Controller,
        h: f64,
        steps: usize,
        w: &mut W,
    ) -> Result<(), SimError> {
        // as `run::run`: compiled with FMA where the CPU has it, so that the SOND TD's
        // `mul_add`s are instructions, not libm calls (the same bits either way)
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has FMA, the only feature the function enables.
            return unsafe { self.run_fma(ctl, h, steps, w) };
        }
        outcome(self.lanes(ctl, h, steps, w), ())
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    #[allow(unsafe_code)]
    unsafe fn run_fma<W: Watch<f64>>(
        self,
        ctl: &Controller,
        h: f64,
        steps: usize,
        w: &mut W,
    ) -> Result<(), SimError> {
        outcome(self.lanes(ctl, h, steps, w), ())
    }

    /// THE loop: `steps` steps of `h` from rest, the state in lanes `T` (one candidate
    /// controller per lane, its gains from `g`; `f64`: the scalar run), what every
    /// candidate shares — time, set-point, load, noise, sampling instants, jumps — scalar
    /// and splat. Returns each lane's time of divergence (NaN: it did not diverge); the
    /// loop stops when every lane has diverged.
    #[inline(always)]
    pub(crate) fn lanes<T: Lane, G: Gains<T>, W: Watch<T>>(
        self,
        g: &G,
        h: f64,
        steps: usize,
        w: &mut W,
    ) -> T {
        match self.l.mode {
            Mode::Continuous => self.continuous(g, h, steps, w),
            Mode::Sampled {
                period_steps,
                scheme,
            } => self.sampled(g, h, steps, period_steps, scheme, w),
        }
    }

    #[inline(always)]
    fn continuous<T: Lane, G: Gains<T>, W: Watch<T>>(
        self,
        g: &G,
        h: f64,
        steps: usize,
        w: &mut W,
    ) -> T {
        let l = self.l;
        let sys = Continuous(self, g);
        let mut x = [T::splat(0.0); LOOP_STATES];
        let mut next_jump = 0;
        let mut div = Divergence(T::splat(f64::NAN));
        for k in 0..=steps {
            let t = k as f64 * h;
            next_jump = self.apply_jumps(next_jump, t, h, &mut x[1]);
            let c = controller_state(&x);
            let r = l.setpoint.at(t, false);
            let u = generic::control(g, &c, T::splat(r));
            w.see(k, t, r, &[x[0], x[1]], &c, u);
            if k == steps {
                break;
            }
            x = step(l.scheme, &sys, T::splat(t), &x, T::splat(h), stages(t, h));
            if div.mark(beyond(&x), (k + 1) as f64 * h) {
                break;
            }
        }
        div.0
    }

    #[inline(always)]
    fn sampled<T: Lane, G: Gains<T>, W: Watch<T>>(
        self,
        g: &G,
        h: f64,
        steps: usize,
        period_steps: usize,
        ctrl_scheme: Scheme,
        w: &mut W,
    ) -> T {
        let l = self.l;
        let ts = period_steps as f64 * h;
        let zero = T::splat(0.0);
        let mut x = [zero; 2];
        let mut c = [zero; CONTROLLER_STATES];
        // What the controller acted on at the last sampling instant (shown between samples).
        let mut held = c;
        let mut u = zero;
        let mut next_jump = 0;
        let mut div = Divergence(T::splat(f64::NAN));
        for k in 0..=steps {
            let t = k as f64 * h;
            next_jump = self.apply_jumps(next_jump, t, h, &mut x[1]);
            let r = l.setpoint.at(t, false);
            if k % period_steps == 0 {
                // Sample, compute and hold u, then advance the controller over Ts.
                let y = l.noise.measure_of(x[0], t);
                held = c;
                (u, c) = generic::sample_step(g, &held, T::splat(r), y, T::splat(ts), ctrl_scheme);
                w.see(k, t, r, &x, &held, u);
                if div.mark(beyond(&c), t + ts) {
                    break;
                }
            } else {
                w.see(k, t, r, &x, &held, u);
            }
            if k == steps {
                break;
            }
            x = step(
                l.scheme,
                &Held(self, u),
                T::splat(t),
                &x,
                T::splat(h),
                stages(t, h),
            );
            if div.mark(beyond(&x), (k + 1) as f64 * h) {
                break;
            }
        }
        div.0
    }
}
