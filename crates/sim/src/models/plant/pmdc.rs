//! The permanent-magnet DC motor of the paper's Section VI (its second eq. 10).

use serde::{Deserialize, Serialize};

use super::{Plant, PlantInput, Signals};
use crate::error::{broken, check, first, ParamError};
use crate::nonlinear::sign;
use crate::num::Real;
use crate::System;

/// PMDC parameters (the paper's values, from its ref. \[15\]). Units are SI as the paper's
/// equation implies; the paper itself prints none.
///
/// | field | unit | default | valid range |
/// |---|---|---|---|
/// | `ra` | Ω | 0.1557 | > 0 |
/// | `la` | H | 0.82 | > 0 |
/// | `kb` | V·s/rad | 1.185 | ≥ 0 |
/// | `kt` | N·m/A | 1.1882 | > 0 |
/// | `n` | – (gear ratio) | 3.0 | > 0 |
/// | `jeq` | kg·m² | 0.2752 | > 0 |
/// | `beq` | N·m·s/rad | 0.3922 | ≥ 0 |
/// | `fc` | N·m | 0 (not given by the paper) | ≥ 0 |
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PmdcParams {
    /// Armature resistance Ra in Ω.
    pub ra: f64,
    /// Armature inductance La in H.
    pub la: f64,
    /// Back-EMF (voltage) constant Kb in V·s/rad.
    pub kb: f64,
    /// Torque constant Kt in N·m/A.
    pub kt: f64,
    /// Gearbox ratio n.
    pub n: f64,
    /// Total equivalent inertia Jeq in kg·m².
    pub jeq: f64,
    /// Total equivalent viscous damping Beq in N·m·s/rad.
    pub beq: f64,
    /// Coulomb friction torque Fc in N·m (load torque gains Fc·sgn(y)).
    pub fc: f64,
}

impl PmdcParams {
    /// The paper's values, Fc = 0.
    pub const PAPER: PmdcParams = PmdcParams {
        ra: 0.1557,
        la: 0.82,
        kb: 1.185,
        kt: 1.1882,
        n: 3.0,
        jeq: 0.2752,
        beq: 0.3922,
        fc: 0.0,
    };
}

impl Default for PmdcParams {
    fn default() -> Self {
        Self::PAPER
    }
}

/// How the `(La/Kt)·dTL/dt` term of the equivalent input disturbance is treated.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema, Default,
)]
#[serde(rename_all = "snake_case")]
pub enum DtlHandling {
    /// Keep it: on a ramp of the torque profile the term is `(La/Kt)·slope`; at a jump
    /// of the profile it is a Dirac impulse of weight `(La/Kt)·ΔT`, whose exact effect
    /// is a jump of ẏ (= x2) by `b·(La/Kt)·ΔT`, applied by the loop at the jump time.
    #[default]
    Include,
    /// Drop the term: `d = (Ra/Kt)·TL`.
    Ignore,
}

/// A validated PMDC motor, in the paper's form
///
/// ```text
/// x1' = x2
/// x2' = −a1·x1 − a0·x2 + b·(va + d)
/// a1 = (Ra·Beq + Kt·Kb)/(La·Jeq),  a0 = (La·Beq + Ra·Jeq)/(La·Jeq),  b = Kt/(n·La·Jeq)
/// d  = (La/Kt)·dTL/dt + (Ra/Kt)·TL,  TL = Text + Fc·sgn(x1),  y = x1
/// ```
///
/// x1 is the shaft speed in rad/s and x2 its acceleration in rad/s²; va is the control u
/// and Text the scenario's load ([`PlantInput`]). The sign of `d` is the paper's (+); a
/// load that brakes the shaft is a negative `Text` in this convention.
/// The derivative of the friction term Fc·sgn(x1) (an impulse at each reversal of the
/// speed) is not included.
///
/// ```
/// use sim::plant::{Pmdc, PmdcParams};
/// let m = Pmdc::new(PmdcParams::PAPER).unwrap();
/// assert!((m.a1() - 6.5100).abs() < 1e-4);
/// assert!((m.a0() - 1.6150).abs() < 1e-4);
/// assert!((m.b() - 1.7551).abs() < 1e-4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pmdc {
    params: PmdcParams,
    a1: f64,
    a0: f64,
    b: f64,
    ra_kt: f64,
    la_kt: f64,
}

impl Pmdc {
    /// Validate the parameters (see [`PmdcParams`]).
    pub fn new(p: PmdcParams) -> Result<Self, ParamError> {
        first(Self::problems(&p))?;
        let lj = p.la * p.jeq;
        Ok(Self {
            params: p,
            a1: (p.ra * p.beq + p.kt * p.kb) / lj,
            a0: (p.la * p.beq + p.ra * p.jeq) / lj,
            b: p.kt / (p.n * lj),
            ra_kt: p.ra / p.kt,
            la_kt: p.la / p.kt,
        })
    }

    /// Every rule `p` breaks.
    pub fn problems(p: &PmdcParams) -> Vec<ParamError> {
        broken([
            check("ra", p.ra, p.ra > 0.0, "must be > 0 Ω"),
            check("la", p.la, p.la > 0.0, "must be > 0 H"),
            check("kb", p.kb, p.kb >= 0.0, "must be ≥ 0 V·s/rad"),
            check("kt", p.kt, p.kt > 0.0, "must be > 0 N·m/A"),
            check("n", p.n, p.n > 0.0, "must be > 0"),
            check("jeq", p.jeq, p.jeq > 0.0, "must be > 0 kg·m²"),
            check("beq", p.beq, p.beq >= 0.0, "must be ≥ 0 N·m·s/rad"),
            check("fc", p.fc, p.fc >= 0.0, "must be ≥ 0 N·m"),
        ])
    }

    /// The parameters it was built from.
    pub fn params(&self) -> PmdcParams {
        self.params
    }

    /// Coefficient of x1 (speed) in x2', in 1/s².
    pub fn a1(&self) -> f64 {
        self.a1
    }

    /// Coefficient of x2 (acceleration) in x2', in 1/s.
    pub fn a0(&self) -> f64 {
        self.a0
    }

    /// Input gain b = Kt/(n·La·Jeq), in rad/(V·s³).
    pub fn b(&self) -> f64 {
        self.b
    }

    /// Load torque TL = Text + Fc·sgn(speed), in N·m.
    #[inline]
    pub fn load_torque(&self, speed: f64, text: f64) -> f64 {
        self.load_of(speed, text)
    }

    /// [`Pmdc::load_torque`] over the number type (the scalar and the batch loops).
    #[inline(always)]
    fn load_of<T: Real>(&self, speed: T, text: T) -> T {
        text + T::of(self.params.fc) * sign(speed)
    }

    /// Equivalent input disturbance d = (La/Kt)·dTL/dt + (Ra/Kt)·TL, in V.
    #[inline]
    pub fn disturbance(&self, speed: f64, text: f64, dtext: f64) -> f64 {
        self.disturbance_of(speed, text, dtext)
    }

    /// [`Pmdc::disturbance`] over the number type (the scalar and the batch loops).
    #[inline(always)]
    fn disturbance_of<T: Real>(&self, speed: T, text: T, dtext: T) -> T {
        T::of(self.la_kt) * dtext + T::of(self.ra_kt) * self.load_of(speed, text)
    }

    /// The jump of x2 caused by a jump ΔT of the external torque (the exact effect of the
    /// impulse `(La/Kt)·ΔT·δ(t − t_j)` in d), in rad/s².
    pub fn impulse_jump(&self, delta_torque: f64) -> f64 {
        self.b * self.la_kt * delta_torque
    }
}

impl System<2> for Pmdc {
    type Input = PlantInput;

    #[inline]
    fn deriv(&self, _t: f64, x: &[f64; 2], u: PlantInput) -> [f64; 2] {
        self.dynamics(x, u)
    }
}

impl Plant for Pmdc {
    const NAME: &'static str = "PMDC motor";

    const SIGNALS: Signals = Signals {
        output: "speed",
        output_unit: "rad/s",
        rate: "acceleration",
        rate_unit: "rad/s²",
        accel_unit: "rad/s³",
        control: "armature voltage",
        control_unit: "V",
        gain: "Kt/(n·La·Jeq)",
        gain_unit: "rad/(V·s³)",
        itae_unit: "rad·s",
        iae_unit: "rad",
        ise_unit: "rad²/s",
        isu_unit: "V²·s",
    };

    /// The `(La/Kt)·dTL/dt` term of `d` (unless the scenario's `dtl_dt` is `ignore`).
    const LOAD_RATE: bool = true;

    #[inline(always)]
    fn dynamics<T: Real>(&self, x: &[T; 2], u: PlantInput<T>) -> [T; 2] {
        let d = self.disturbance_of(x[0], u.load, u.load_rate);
        let c = T::of;
        [
            x[1],
            -c(self.a1) * x[0] - c(self.a0) * x[1] + c(self.b) * (u.u + d),
        ]
    }

    fn input_gain(&self) -> f64 {
        self.b
    }

    fn impulse_jump(&self, delta_torque: f64) -> f64 {
        Pmdc::impulse_jump(self, delta_torque)
    }

    /// `f = −a1·y − a0·ẏ + b·d + (b − b0)·va`, term by term as the model reads (the
    /// figures were made so: ÿ − b0·va rounds differently in the last bit).
    #[inline]
    fn total_disturbance(&self, _t: f64, x: &[f64; 2], input: PlantInput, b0: f64) -> f64 {
        -self.a1 * x[0] - self.a0 * x[1]
            + self.b * self.disturbance(x[0], input.load, input.load_rate)
            + (self.b - b0) * input.u
    }

    fn coulomb_friction(&self) -> Option<f64> {
        Some(self.params.fc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{rk4_step, StageInputs};

    /// Open-loop step of va = V from rest against the closed form of the underdamped
    /// second-order system ωn² = a1, 2ζωn = a0 (the paper's motor has ζ ≈ 0.32).
    #[test]
    fn open_loop_step_matches_the_closed_form() {
        let m = Pmdc::new(PmdcParams::PAPER).unwrap();
        let (wn, zeta) = (m.a1().sqrt(), m.a0() / (2.0 * m.a1().sqrt()));
        assert!(zeta < 1.0);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let v = 2.0;
        let gain = v * m.b() / m.a1();
        let exact = |t: f64| {
            let s = zeta * wn;
            gain * (1.0 - (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin()))
        };
        let u = PlantInput {
            u: v,
            load: 0.0,
            load_rate: 0.0,
        };
        let stages = StageInputs {
            start: u,
            mid: u,
            end: u,
        };
        let h = 1e-3;
        let mut x = [0.0; 2];
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            x = rk4_step(&m, k as f64 * h, &x, h, stages);
            worst = worst.max((x[0] - exact((k + 1) as f64 * h)).abs());
        }
        assert!(worst < 1e-9, "{worst}");
        // steady state: va·b/a1 = V·Kt/(n·(Ra·Beq + Kt·Kb))
        let p = PmdcParams::PAPER;
        let ss = v * p.kt / (p.n * (p.ra * p.beq + p.kt * p.kb));
        assert!((gain - ss).abs() < 1e-12);
    }

    #[test]
    fn disturbance_and_friction() {
        let m = Pmdc::new(PmdcParams {
            fc: 0.5,
            ..PmdcParams::PAPER
        })
        .unwrap();
        let p = m.params();
        assert_eq!(m.load_torque(0.0, 2.0), 2.0);
        assert_eq!(m.load_torque(-1.0, 2.0), 1.5);
        let d = m.disturbance(1.0, 2.0, 4.0);
        assert!((d - (p.la / p.kt * 4.0 + p.ra / p.kt * 2.5)).abs() < 1e-12);
        assert!((m.impulse_jump(2.0) - m.b() * p.la / p.kt * 2.0).abs() < 1e-12);
    }

    #[test]
    fn every_rule_is_enforced() {
        let p = PmdcParams {
            ra: 0.0,
            la: -1.0,
            jeq: f64::NAN,
            fc: -0.1,
            ..PmdcParams::PAPER
        };
        let names: Vec<_> = Pmdc::problems(&p).iter().map(|e| e.name).collect();
        assert_eq!(names, ["ra", "la", "jeq", "fc"]);
        assert!(Pmdc::new(p).is_err());
    }
}
