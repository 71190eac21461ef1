//! A mass–spring–damper driven by a force, its position the output: the textbook
//! second-order position plant (a linear stage, an actuator against a spring), and with no
//! spring the first-order-plus-integrator (a mass against viscous friction).

use serde::{Deserialize, Serialize};

use super::{Plant, PlantInput, Signals};
use crate::error::{broken, check, first, ParamError};
use crate::num::Real;
use crate::System;

/// Mass–spring–damper parameters. There are no defaults: every field is given.
///
/// | field | unit | valid range |
/// |---|---|---|
/// | `mass` | kg | > 0 |
/// | `damping` | N·s/m | ≥ 0 |
/// | `stiffness` | N/m | ≥ 0 (0: no spring, an integrating plant) |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassSpringDamperParams {
    /// Moving mass m in kg.
    pub mass: f64,
    /// Viscous damping c in N·s/m.
    pub damping: f64,
    /// Spring stiffness k in N/m (0: no spring).
    pub stiffness: f64,
}

/// A validated mass–spring–damper
///
/// ```text
/// m·ÿ = −k·y − c·ẏ + u + F,   so   ÿ = −(k/m)·y − (c/m)·ẏ + (u + F)/m,   b = 1/m
/// ```
///
/// y is the position in m, ẏ the velocity in m/s, u the actuator's force and F the
/// scenario's external load (its `torque` profile, here a force), both in N; a load that
/// pushes the mass back is a negative F. The dynamics do not see the load's rate.
///
/// ```
/// use sim::plant::{MassSpringDamper, MassSpringDamperParams, Plant};
/// let p = MassSpringDamperParams { mass: 2.0, damping: 1.0, stiffness: 8.0 };
/// let m = MassSpringDamper::new(p).unwrap();
/// assert_eq!(m.input_gain(), 0.5);
/// assert_eq!(m.natural_frequency(), 2.0); // √(k/m) rad/s
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassSpringDamper {
    params: MassSpringDamperParams,
    /// k/m in 1/s².
    k_m: f64,
    /// c/m in 1/s.
    c_m: f64,
    /// b = 1/m in 1/kg.
    b: f64,
}

impl MassSpringDamper {
    /// Validate the parameters (see [`MassSpringDamperParams`]).
    pub fn new(p: MassSpringDamperParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        Ok(Self {
            params: p,
            k_m: p.stiffness / p.mass,
            c_m: p.damping / p.mass,
            b: 1.0 / p.mass,
        })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &MassSpringDamperParams) -> Vec<ParamError> {
        broken([
            check("mass", p.mass, p.mass > 0.0, "must be > 0 kg"),
            check("damping", p.damping, p.damping >= 0.0, "must be ≥ 0 N·s/m"),
            check(
                "stiffness",
                p.stiffness,
                p.stiffness >= 0.0,
                "must be ≥ 0 N/m",
            ),
        ])
    }

    /// The parameters it was built from.
    pub fn params(&self) -> MassSpringDamperParams {
        self.params
    }

    /// The undamped natural frequency √(k/m) in rad/s (0 without a spring).
    pub fn natural_frequency(&self) -> f64 {
        self.k_m.sqrt()
    }
}

impl System<2> for MassSpringDamper {
    type Input = PlantInput;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], u: PlantInput) -> [f64; 2] {
        self.dynamics(x, u)
    }
}

impl Plant for MassSpringDamper {
    const NAME: &'static str = "mass–spring–damper";

    const SIGNALS: Signals = Signals {
        output: "position",
        output_unit: "m",
        rate: "velocity",
        rate_unit: "m/s",
        accel_unit: "m/s²",
        control: "force",
        control_unit: "N",
        gain: "1/mass",
        gain_unit: "1/kg",
        itae_unit: "m·s²",
        iae_unit: "m·s",
        ise_unit: "m²·s",
        isu_unit: "N²·s",
    };

    const LOAD_RATE: bool = false;

    #[inline(always)]
    fn dynamics<T: Real>(&self, x: &[T; 2], u: PlantInput<T>) -> [T; 2] {
        let c = T::of;
        [
            x[1],
            -c(self.k_m) * x[0] - c(self.c_m) * x[1] + c(self.b) * (u.u + u.load),
        ]
    }

    fn input_gain(&self) -> f64 {
        self.b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{rk4_step, StageInputs};

    /// RK4 from rest under a constant force `u` and load `load` for `steps` steps of `h`;
    /// the largest deviation of y from `exact`.
    fn worst_error(
        m: &MassSpringDamper,
        u: f64,
        load: f64,
        h: f64,
        steps: usize,
        exact: impl Fn(f64) -> f64,
    ) -> f64 {
        let input = PlantInput {
            u,
            load,
            load_rate: 0.0,
        };
        let stages = StageInputs {
            start: input,
            mid: input,
            end: input,
        };
        let mut x = [0.0; 2];
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            x = rk4_step(m, k as f64 * h, &x, h, stages);
            worst = worst.max((x[0] - exact((k + 1) as f64 * h)).abs());
        }
        worst
    }

    /// Open-loop step of the force from rest, overdamped (two real poles s1, s2 of
    /// m·s² + c·s + k), against its closed form
    /// y = U/k + (U/m)·(e^{s1·t}/(s1·(s1 − s2)) − e^{s2·t}/(s2·(s1 − s2))); a constant
    /// load moves it as the same force does.
    #[test]
    fn overdamped_step_matches_the_closed_form() {
        let p = MassSpringDamperParams {
            mass: 2.0,
            damping: 10.0,
            stiffness: 8.0,
        };
        let m = MassSpringDamper::new(p).unwrap();
        let disc = (p.damping * p.damping - 4.0 * p.mass * p.stiffness).sqrt();
        let (s1, s2) = (
            (-p.damping + disc) / (2.0 * p.mass),
            (-p.damping - disc) / (2.0 * p.mass),
        );
        let u = 3.0;
        let exact = |t: f64| {
            u / p.stiffness
                + u / p.mass
                    * ((s1 * t).exp() / (s1 * (s1 - s2)) - (s2 * t).exp() / (s2 * (s1 - s2)))
        };
        assert!(exact(0.0).abs() < 1e-15);
        let worst = worst_error(&m, u, 0.0, 1e-3, 10_000, exact);
        assert!(worst < 1e-11, "{worst}");
        assert!(
            (exact(20.0) - u / p.stiffness).abs() < 1e-8,
            "settles at U/k"
        );
        assert_eq!(worst_error(&m, 0.0, u, 1e-3, 10_000, exact), worst);
    }

    /// Without a spring the plant integrates: from rest under a force U,
    /// y = (U/c)·(t − (m/c)·(1 − e^{−c·t/m})), a ramp of slope U/c after the lag m/c.
    #[test]
    fn without_a_spring_it_is_a_first_order_lag_and_an_integrator() {
        let p = MassSpringDamperParams {
            mass: 0.5,
            damping: 2.0,
            stiffness: 0.0,
        };
        let m = MassSpringDamper::new(p).unwrap();
        assert_eq!(m.natural_frequency(), 0.0);
        let u = 1.5;
        let tau = p.mass / p.damping;
        let exact = |t: f64| u / p.damping * (t - tau * (1.0 - (-t / tau).exp()));
        let worst = worst_error(&m, u, 0.0, 1e-3, 5_000, exact);
        assert!(worst < 1e-11, "{worst}");
    }

    /// f = ÿ − b0·u: what the plant's acceleration is beyond b0·u, for b0 ≠ b.
    #[test]
    fn the_total_disturbance_is_the_acceleration_not_explained_by_b0_u() {
        let p = MassSpringDamperParams {
            mass: 4.0,
            damping: 1.0,
            stiffness: 2.0,
        };
        let m = MassSpringDamper::new(p).unwrap();
        let (x, b0) = ([0.3, -0.7], 0.2);
        let input = PlantInput {
            u: 5.0,
            load: -1.0,
            load_rate: 100.0,
        };
        let f = m.total_disturbance(0.0, &x, input, b0);
        let want = (-2.0 * 0.3 + 0.7 - 1.0) / 4.0 + (0.25 - 0.2) * 5.0;
        assert!((f - want).abs() < 1e-14, "{f} vs {want}");
        assert_eq!(m.impulse_jump(2.0), 0.0, "the load's rate does not enter");
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = MassSpringDamperParams {
            mass: 0.0,
            damping: -1.0,
            stiffness: f64::NAN,
        };
        let problems = MassSpringDamper::problems(&p);
        let names: Vec<_> = problems.iter().map(|e| e.name).collect();
        assert_eq!(names, ["mass", "damping", "stiffness"]);
        assert_eq!(problems[0].rule, "must be > 0 kg");
        assert_eq!(problems[2].rule, "must be a finite number");
        assert!(MassSpringDamper::new(p).is_err());
        let fine = MassSpringDamperParams {
            mass: 1.0,
            damping: 0.0,
            stiffness: 0.0,
        };
        assert!(
            MassSpringDamper::problems(&fine).is_empty(),
            "a double integrator"
        );
    }
}
