//! An ADRC controller: tracking differentiator + nominal law + extended state observer
//! + `u = (u0 − z3)/b0`, as one pure state-space block.

use super::choice::{Law, Observer, Tracking};
use super::control_law::control_law_of;
use crate::integrate::{step, Scheme, StageInputs};
use crate::num::Real;
use crate::System;

/// Number of controller states: TD (2), observer z1 z2 z3 (3), integral of e0 (1).
pub const CONTROLLER_STATES: usize = 6;

/// The controller state `[td1, td2, z1, z2, z3, I]`.
pub type ControllerState = [f64; CONTROLLER_STATES];

/// A validated ADRC controller. Gains only; the running state is a [`ControllerState`]
/// held by the loop (start: all zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// The tracking differentiator on the set-point.
    pub tracking: Tracking,
    /// The nominal control law.
    pub law: Law,
    /// The extended state observer.
    pub observer: Observer,
    /// The input gain b0 the observer and the control law assume, rad/(V·s³).
    pub b0: f64,
    /// Actuator limit |u| ≤ u_max in V, if any.
    pub u_max: Option<f64>,
}

/// Where a controller's gains come from, in the number type `T` of its state: each
/// block's constants as the `k(name, value)` its computation reads them with
/// ([`super::Block`]'s module documentation). The f64 [`Controller`] is its own (`|_, v|
/// v`: the value itself); a batch of candidates gives each constant as a lane of their
/// values (`batch::control`'s gathered gains).
pub trait Gains<T: Real> {
    /// The controller whose blocks run (their kinds, and the values of the f64 path).
    fn controller(&self) -> &Controller;
    /// The tracking differentiator's constants in its `deriv`.
    fn tracking(&self) -> impl Fn(&'static str, f64) -> T;
    /// The tracking differentiator's constants in its `reference`.
    fn reference(&self) -> impl Fn(&'static str, f64) -> T;
    /// The nominal law's constants.
    fn law(&self) -> impl Fn(&'static str, f64) -> T;
    /// The observer's constants.
    fn observer(&self) -> impl Fn(&'static str, f64) -> T;
    /// The input gain b0.
    fn b0(&self) -> T;
    /// The actuator limit, if any.
    fn u_max(&self) -> Option<T>;
}

impl Gains<f64> for Controller {
    #[inline(always)]
    fn controller(&self) -> &Controller {
        self
    }
    #[inline(always)]
    fn tracking(&self) -> impl Fn(&'static str, f64) -> f64 {
        |_, v| v
    }
    #[inline(always)]
    fn reference(&self) -> impl Fn(&'static str, f64) -> f64 {
        |_, v| v
    }
    #[inline(always)]
    fn law(&self) -> impl Fn(&'static str, f64) -> f64 {
        |_, v| v
    }
    #[inline(always)]
    fn observer(&self) -> impl Fn(&'static str, f64) -> f64 {
        |_, v| v
    }
    #[inline(always)]
    fn b0(&self) -> f64 {
        self.b0
    }
    #[inline(always)]
    fn u_max(&self) -> Option<f64> {
        self.u_max
    }
}

/// The controller's computation, written once over the number type of its state and
/// its gains ([`Gains`]): the f64 [`Controller`]'s methods and the batch closed loop
/// run these.
pub mod generic {
    use super::*;

    /// The reference (v1, v2) for set-point `r`.
    #[inline(always)]
    pub fn reference<T: Real, G: Gains<T>>(g: &G, c: &[T; CONTROLLER_STATES], r: T) -> [T; 2] {
        g.controller()
            .tracking
            .reference_of(g.reference(), &[c[0], c[1]], r)
    }

    /// The errors e0 = v1 − z1 and e1 = v2 − z2.
    #[inline(always)]
    pub fn errors<T: Real, G: Gains<T>>(g: &G, c: &[T; CONTROLLER_STATES], r: T) -> (T, T) {
        let [v1, v2] = reference(g, c, r);
        (v1 - c[2], v2 - c[3])
    }

    /// The control u = (u0 − z3)/b0 (after the actuator limit) the state calls for.
    #[inline(always)]
    pub fn control<T: Real, G: Gains<T>>(g: &G, c: &[T; CONTROLLER_STATES], r: T) -> T {
        let (e0, e1) = errors(g, c, r);
        let u0 = g.controller().law.u0_of(g.law(), e0, e1, c[5]);
        control_law_of(u0, c[4], g.b0(), g.u_max())
    }

    /// The controller state's time derivative ([`Controller::deriv`]).
    #[inline(always)]
    pub fn deriv<T: Real, G: Gains<T>>(
        g: &G,
        c: &[T; CONTROLLER_STATES],
        r: T,
        y: T,
        u: T,
    ) -> [T; CONTROLLER_STATES] {
        let ctl = g.controller();
        let td = ctl.tracking.deriv_of(g.tracking(), &[c[0], c[1]], r);
        let z = ctl
            .observer
            .deriv_of(g.observer(), &[c[2], c[3], c[4]], y, u, g.b0());
        let (e0, _) = errors(g, c, r);
        [td[0], td[1], z[0], z[1], z[2], e0]
    }

    /// One sample of the sampled-data controller ([`Controller::sample_step`]).
    #[inline(always)]
    pub fn sample_step<T: Real, G: Gains<T>>(
        g: &G,
        c: &[T; CONTROLLER_STATES],
        r: T,
        y: T,
        ts: T,
        scheme: Scheme,
    ) -> (T, [T; CONTROLLER_STATES]) {
        let u = control(g, c, r);
        let held = HeldInputs { g, r, y, u };
        (u, step(scheme, &held, T::of(0.0), c, ts, NO_INPUT))
    }

    /// The controller alone with r, y and u held over one sample period.
    struct HeldInputs<'a, T, G> {
        g: &'a G,
        r: T,
        y: T,
        u: T,
    }

    impl<T: Real, G: Gains<T>> System<CONTROLLER_STATES, T> for HeldInputs<'_, T, G> {
        type Input = ();

        #[inline(always)]
        fn deriv(&self, _t: T, c: &[T; CONTROLLER_STATES], _: ()) -> [T; CONTROLLER_STATES] {
            deriv(self.g, c, self.r, self.y, self.u)
        }
    }

    const NO_INPUT: StageInputs<()> = StageInputs {
        start: (),
        mid: (),
        end: (),
    };
}

impl Controller {
    /// The reference (v1, v2) for set-point `r`.
    #[inline(always)]
    pub fn reference(&self, c: &ControllerState, r: f64) -> (f64, f64) {
        let [v1, v2] = generic::reference(self, c, r);
        (v1, v2)
    }

    /// The errors e0 = v1 − z1 and e1 = v2 − z2.
    #[inline(always)]
    pub fn errors(&self, c: &ControllerState, r: f64) -> (f64, f64) {
        generic::errors(self, c, r)
    }

    /// The control u = (u0 − z3)/b0 (after the actuator limit) the state calls for.
    #[inline(always)]
    pub fn control(&self, c: &ControllerState, r: f64) -> f64 {
        generic::control(self, c, r)
    }

    /// The controller state's time derivative, for set-point `r`, measured output `y`
    /// and the control `u` actually applied (at any time: no block reads it).
    #[inline(always)]
    pub fn deriv(&self, _t: f64, c: &ControllerState, r: f64, y: f64, u: f64) -> ControllerState {
        generic::deriv(self, c, r, y, u)
    }

    /// One sample of the sampled-data controller, as [`crate::closed_loop::ClosedLoop`]
    /// runs it in sampled mode and as `sond export` writes it: from state `c`, with the
    /// set-point `r` and the measurement `y` sampled, the control `u = control(c, r)`
    /// (applied and held until the next sample), then the state advanced by one step of
    /// `scheme` over `ts` with `r`, `y` and `u` held at every stage. Returns `(u, next)`.
    ///
    /// No block reads the time (the controller is time-invariant), so no time is taken.
    #[inline(always)]
    pub fn sample_step(
        &self,
        c: &ControllerState,
        r: f64,
        y: f64,
        ts: f64,
        scheme: Scheme,
    ) -> (f64, ControllerState) {
        generic::sample_step(self, c, r, y, ts, scheme)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adrc::{Inlsef, InlsefParams, Smeso, SmesoParams};
    use crate::differentiator::{Sond, SondParams};

    fn iadrc() -> Controller {
        Controller {
            tracking: Tracking::Sond(
                Sond::new(SondParams {
                    a: 0.1055,
                    b: 4.5528,
                    c: 12.7228,
                    rho: 13.2749,
                })
                .unwrap(),
            ),
            law: Law::Inlsef(Inlsef::new(InlsefParams::PAPER).unwrap()),
            observer: Observer::Smeso(Smeso::new(SmesoParams::PAPER).unwrap()),
            b0: 1.7551,
            u_max: Some(12.0),
        }
    }

    /// u comes from the state before the step; Euler is one forward step of `deriv`
    /// with that u held; RK4 is another scheme (it differs).
    #[test]
    fn a_sample_is_the_control_then_one_step_with_the_inputs_held() {
        let ctl = iadrc();
        let c = [0.01, 0.2, 0.3, -0.1, 0.5, 0.02];
        let (r, y, ts) = (1.0, 0.35, 1e-3);
        let (u, next) = ctl.sample_step(&c, r, y, ts, Scheme::Euler);
        assert_eq!(u, ctl.control(&c, r));
        let d = ctl.deriv(0.0, &c, r, y, u);
        let euler: ControllerState = std::array::from_fn(|i| c[i] + ts * d[i]);
        assert_eq!(next, euler);
        let (u4, rk4) = ctl.sample_step(&c, r, y, ts, Scheme::Rk4);
        assert_eq!(u4, u);
        assert_ne!(rk4, euler);
        // the actuator limit is applied to the u the observer sees
        let (big, _) = ctl.sample_step(&[0.0, 0.0, 0.0, 0.0, -50.0, 0.0], r, y, ts, Scheme::Euler);
        assert_eq!(big, 12.0);
    }
}
