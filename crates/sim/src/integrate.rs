//! Fixed-step explicit integrators, generic over the state size.
//!
//! The integrators never evaluate the input themselves: the caller hands them
//! the input at every stage time (see [`crate::input::InputGrid`]), so that the
//! input of a scenario is computed once and shared by every evaluation.

use serde::{Deserialize, Serialize};

use crate::System;

/// The integration scheme of a scenario.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema, Default,
)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Classical 4th-order Runge–Kutta: stages at t, t + h/2, t + h/2, t + h.
    #[default]
    Rk4,
    /// Forward Euler (1st order), for order tests and as the crudest embedded scheme.
    Euler,
}

impl Scheme {
    /// Number of input samples per step on the stage grid: RK4 needs t and t + h/2
    /// (t + h is the next step's t), Euler only t.
    pub fn grid_points_per_step(self) -> usize {
        match self {
            Scheme::Rk4 => 2,
            Scheme::Euler => 1,
        }
    }

    /// Order of accuracy of the scheme on smooth problems.
    pub fn order(self) -> u32 {
        match self {
            Scheme::Rk4 => 4,
            Scheme::Euler => 1,
        }
    }

    /// Name as written in configs.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Rk4 => "rk4",
            Scheme::Euler => "euler",
        }
    }
}

/// The inputs one step needs: at t, at t + h/2 and at t + h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageInputs<U> {
    /// Input at the start of the step.
    pub start: U,
    /// Input at the midpoint (used by RK4 only).
    pub mid: U,
    /// Input at the end of the step (used by RK4 only).
    pub end: U,
}

#[inline(always)]
fn axpy<const N: usize>(x: &[f64; N], a: f64, d: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| x[i] + a * d[i])
}

/// One classical RK4 step of length `h` from `(t, x)`.
///
/// At a discontinuity of the right-hand side (a `sign` in a sliding-mode method)
/// each of the four stages evaluates the function where it stands; nothing is
/// located or smoothed.
#[inline(always)]
pub fn rk4_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &[f64; N],
    h: f64,
    u: StageInputs<S::Input>,
) -> [f64; N] {
    let half = 0.5 * h;
    let k1 = sys.deriv(t, x, u.start);
    let k2 = sys.deriv(t + half, &axpy(x, half, &k1), u.mid);
    let k3 = sys.deriv(t + half, &axpy(x, half, &k2), u.mid);
    let k4 = sys.deriv(t + h, &axpy(x, h, &k3), u.end);
    let w = h / 6.0;
    std::array::from_fn(|i| x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// One forward-Euler step of length `h` from `(t, x)`.
#[inline(always)]
pub fn euler_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &[f64; N],
    h: f64,
    u: S::Input,
) -> [f64; N] {
    axpy(x, h, &sys.deriv(t, x, u))
}

/// One step of `scheme`.
#[inline(always)]
pub fn step<S: System<N>, const N: usize>(
    scheme: Scheme,
    sys: &S,
    t: f64,
    x: &[f64; N],
    h: f64,
    u: StageInputs<S::Input>,
) -> [f64; N] {
    match scheme {
        Scheme::Rk4 => rk4_step(sys, t, x, h, u),
        Scheme::Euler => euler_step(sys, t, x, h, u.start),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Damped oscillator x'' + 2ζω x' + ω² x = 0, with a closed-form solution.
    struct Oscillator {
        w: f64,
        z: f64,
    }
    impl System<2> for Oscillator {
        type Input = ();
        fn deriv(&self, _t: f64, x: &[f64; 2], _u: ()) -> [f64; 2] {
            [x[1], -self.w * self.w * x[0] - 2.0 * self.z * self.w * x[1]]
        }
    }
    impl Oscillator {
        /// x(t) from x(0) = 1, x'(0) = 0 (underdamped).
        fn exact(&self, t: f64) -> f64 {
            let wd = self.w * (1.0 - self.z * self.z).sqrt();
            let s = self.z * self.w;
            (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin())
        }
    }

    fn error_at_end(scheme: Scheme, h: f64) -> f64 {
        let sys = Oscillator { w: 3.0, z: 0.2 };
        let n = (2.0 / h).round() as usize;
        let mut x = [1.0, 0.0];
        let u = StageInputs {
            start: (),
            mid: (),
            end: (),
        };
        for k in 0..n {
            x = step(scheme, &sys, k as f64 * h, &x, h, u);
        }
        (x[0] - sys.exact(2.0)).abs()
    }

    fn ratios(scheme: Scheme) -> Vec<f64> {
        let errs: Vec<f64> = (0..4)
            .map(|k| error_at_end(scheme, 0.02 / f64::powi(2.0, k)))
            .collect();
        errs.windows(2).map(|w| w[0] / w[1]).collect()
    }

    #[test]
    fn rk4_error_falls_sixteenfold_per_halving() {
        for r in ratios(Scheme::Rk4) {
            assert!((14.5..17.5).contains(&r), "RK4 halving ratio {r}");
        }
    }

    #[test]
    fn euler_error_falls_twofold_per_halving() {
        for r in ratios(Scheme::Euler) {
            assert!((1.8..2.3).contains(&r), "Euler halving ratio {r}");
        }
    }
}
