//! The one abstraction every model implements: pure dynamics.

/// A continuous-time system `x' = f(t, x, u)` with a fixed-size state.
///
/// Implementations are pure: the constants live in `self`, the state and the
/// input come in as arguments, and nothing is mutated. Time is owned by the
/// loop that calls [`crate::integrate`]; a model only sees `t` as an argument.
///
/// ```
/// use sim::System;
/// /// x' = -k·x + u
/// struct Lag { k: f64 }
/// impl System<1> for Lag {
///     type Input = f64;
///     fn deriv(&self, _t: f64, x: &[f64; 1], u: f64) -> [f64; 1] { [-self.k * x[0] + u] }
/// }
/// assert_eq!(Lag { k: 2.0 }.deriv(0.0, &[1.0], 0.5), [-1.5]);
/// ```
///
/// The number type `T` is `f64` unless said otherwise: the single-precision sampled
/// path and the SIMD batch path implement it over `f32` and over lanes
/// ([`crate::Num`]), and every integrator ([`crate::integrate::Tableau::step`]) is one
/// definition for all of them.
pub trait System<const N: usize, T = f64> {
    /// What the system is driven by at one instant (a scalar signal for a differentiator).
    type Input: Copy;

    /// The time derivative of the state at `(t, x)` under input `u`.
    fn deriv(&self, t: T, x: &[T; N], u: Self::Input) -> [T; N];
}
