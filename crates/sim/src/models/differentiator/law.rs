//! A two-number method's sampled law: its constants in any number type, derived once from
//! its parameters as the model derives them, and its step written over [`Real`] by the
//! model's own generic `ode`. Each method's law lives in the method's file (declared with
//! [`law_constants!`], implementing [`TwoNumberLaw`]); [`crate::sampled::Law`] is the
//! enum of them, generated from the registry (`differentiators!`), so a new method adds
//! no arm anywhere else.

use crate::num::Real;

/// What a two-number method's law computes, in number type `T` (f64 and f32 for
/// `sond eval --f32`, the tracer for `sond export`).
pub trait TwoNumberLaw<T: Real>: Copy {
    /// Whether the step is a discrete algorithm ([`TwoNumberLaw::update`]) rather than
    /// one step of an ODE by the scenario's scheme.
    const DISCRETE: bool = false;

    /// The ODE's right-hand side at `(t, x)` with input `r` (zeros for a discrete
    /// algorithm, whose step is its update).
    fn deriv(&self, t: T, x: &[T; 2], r: T) -> [T; 2];

    /// A discrete algorithm's own update over `ts` with the input `r` held (Han's TD);
    /// `None` for an ODE, which the one stepper integrates.
    #[inline]
    fn update(&self, _x: &[T; 2], _r: T, _ts: T) -> Option<[T; 2]> {
        None
    }

    /// The output scale that turns the state into the tracked signal and the estimate,
    /// if it is not 1 (the SOND's `b/(1 − a)`).
    #[inline]
    fn scale(&self) -> Option<T> {
        None
    }
}

/// A law's constants as a struct generic over the number type, with `map` (each
/// constant replaced by `f(name, value)` in the order listed — the order and the names
/// of the exported code):
///
/// ```ignore
/// law_constants! {
///     /// HGTD: `x1' = x2 − g1·e`, `x2' = −g2·e`.
///     HgtdLaw {
///         /// `a1/τ`.
///         g1,
///         /// `a2/τ`.
///         g2,
///     }
/// }
/// ```
macro_rules! law_constants {
    ($(#[$attr:meta])* $name:ident { $( $(#[$fattr:meta])* $field:ident ),+ $(,)? }) => {
        $(#[$attr])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name<T> {
            $( $(#[$fattr])* pub $field: T, )+
        }

        impl<T: Copy> $name<T> {
            /// The same constants, each replaced by `f(name, value)` in the order listed.
            pub fn map<U>(&self, mut f: impl FnMut(&'static str, T) -> U) -> $name<U> {
                $name { $( $field: f(stringify!($field), self.$field), )+ }
            }
        }
    };
}
pub(crate) use law_constants;
