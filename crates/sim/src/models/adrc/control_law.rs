//! The ADRC control law `u = (u0 − z3)/b0`.

use crate::num::Real;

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
