//! The nominal control laws and the ADRC control law `u = (u0 − z3)/b0`.

use super::inlsef::Inlsef;
use super::nlsef::{Nlsef, PdParams};
use crate::num::Real;

/// A validated nominal control law u0(e0, e1, I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// The paper's INLSEF (uses the integral I).
    Inlsef(Inlsef),
    /// Han's NLSEF with `fal`.
    Nlsef(Nlsef),
    /// Linear PD by bandwidth.
    Pd(PdParams),
}

impl Law {
    /// Display name.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Inlsef(_) => "INLSEF",
            Law::Nlsef(_) => "NLSEF",
            Law::Pd(_) => "PD",
        }
    }

    /// The nominal control u0 from e0 = v1 − z1, e1 = v2 − z2 and I = ∫e0 dt.
    #[inline]
    pub fn u0(&self, e0: f64, e1: f64, integral: f64) -> f64 {
        match self {
            Law::Inlsef(c) => c.u0(e0, e1, integral),
            Law::Nlsef(c) => c.u0(e0, e1),
            Law::Pd(c) => c.u0(e0, e1),
        }
    }
}

/// The ADRC control law `u = (u0 − z3)/b0`, clamped to `±u_max` if a limit is given.
///
/// ```
/// use sim::adrc::control_law;
/// assert_eq!(control_law(3.0, 1.0, 2.0, None), 1.0);
/// assert_eq!(control_law(30.0, 0.0, 1.0, Some(12.0)), 12.0);
/// ```
#[inline]
pub fn control_law(u0: f64, z3: f64, b0: f64, u_max: Option<f64>) -> f64 {
    control_law_of(u0, z3, b0, u_max)
}

/// The control law written once over the number type (the f64 block and the code
/// generators' tracer).
#[inline(always)]
pub fn control_law_of<T: Real>(u0: T, z3: T, b0: T, u_max: Option<T>) -> T {
    let u = (u0 - z3) / b0;
    match u_max {
        Some(m) => u.named("u_free").sat(m),
        None => u,
    }
}
