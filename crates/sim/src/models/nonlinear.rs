//! The nonlinear functions the methods share: `sign`, `sig`, Han's `fal` and `fhan`.
//!
//! Notation of methods.md: `sig(z, p) = |z|^p·sign(z)` with `sign(0) = 0`.
//!
//! Written once over [`Real`]: the `f64` models and the `f32` sampled law
//! ([`crate::sampled::Law`]) call the same functions.

use crate::num::Real;

/// `sign(z)` with `sign(0) = 0` (unlike `f64::signum`, which gives ±1 at ±0).
#[inline]
pub fn sign<T: Real>(z: T) -> T {
    z.sign()
}

/// `sig(z, p) = |z|^p·sign(z)`.
///
/// ```
/// use sim::nonlinear::sig;
/// assert_eq!(sig(-4.0, 0.5), -2.0);
/// assert_eq!(sig(0.0, 0.5), 0.0);
/// ```
#[inline]
pub fn sig<T: Real>(z: T, p: T) -> T {
    z.sig(p)
}

/// Han's `fal(e, α, δ)`: linear `e/δ^(1−α)` inside `|e| ≤ δ`, `sig(e, α)` outside
/// (J. Han, IEEE TIE 56(3), 2009).
#[inline]
pub fn fal<T: Real>(e: T, alpha: T, delta: T) -> T {
    e.fal(alpha, delta)
}

/// `fal`'s definition ([`Real::fal`]'s default).
#[inline]
pub fn fal_body<T: Real>(e: T, alpha: T, delta: T) -> T {
    T::pick(
        e.abs().le(delta),
        || e / delta.fast_powf(T::of(1.0) - alpha),
        || e.fast_sig(alpha),
    )
}

/// Han's time-optimal synthesis function `fhan(x1, x2, r, h0)` (J. Han, IEEE TIE
/// 56(3), 2009, eq. 17; methods.md §8): the bounded "acceleration" that brings
/// `(x1, x2)` to the origin fastest under the limit `r`, discretised with step `h0`.
/// The names are those of the generated code.
///
/// ```
/// use sim::nonlinear::fhan;
/// assert_eq!(fhan(1.0, 0.0, 1.0, 0.1), -1.0);               // far away: full effort
/// assert!((fhan(0.001_f64, 0.0, 1.0, 0.1) + 0.1).abs() < 1e-12); // near: linear region
/// ```
#[inline]
pub fn fhan<T: Real>(x1: T, x2: T, r: T, h0: T) -> T {
    T::fhan(x1, x2, r, h0)
}

/// `fhan`'s definition ([`Real::fhan`]'s default).
#[inline]
pub fn fhan_body<T: Real>(x1: T, x2: T, r: T, h0: T) -> T {
    let d = (r * h0).named("d");
    let d0 = (h0 * d).named("dz");
    let y = (x1 + h0 * x2).named("y");
    let a0 = (d * d + T::of(8.0) * r * y.abs()).sqrt().named("a0");
    let a = T::pick(
        y.abs().gt(d0),
        || x2 + T::of(0.5) * (a0 - d) * sign(y),
        || x2 + y / h0,
    )
    .named("a");
    T::pick(a.abs().gt(d), || -r * sign(a), || -r * a / d).named("fh")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(-3.0), -1.0);
    }

    #[test]
    fn fal_is_continuous_at_delta() {
        for alpha in [0.25, 0.5, 0.75] {
            let d = 0.01;
            let inside = fal(d, alpha, d);
            let outside = fal(d * (1.0 + 1e-12), alpha, d);
            assert!(
                (inside - outside).abs() < 1e-9,
                "{alpha}: {inside} {outside}"
            );
            assert_eq!(fal(-0.5, alpha, d), -fal(0.5, alpha, d));
        }
    }

    /// Values worked out by hand from the formula, r = 1, h0 = 0.1 (d = 0.1, d0 = 0.01).
    #[test]
    fn fhan_by_hand() {
        // y = 1 > d0: a0 = √(0.01 + 8) = 2.8302; a = 1.3651 > d → −r
        assert_eq!(fhan(1.0, 0.0, 1.0, 0.1), -1.0);
        // y = 0.001 ≤ d0: a = 0.001/0.1 = 0.01 ≤ d → −r·a/d = −0.1
        assert!((fhan(0.001, 0.0, 1.0, 0.1) + 0.1).abs() < 1e-12);
        // y = 0.012 − 0.01 = 0.002 ≤ d0: a = −0.1 + 0.02 = −0.08 → +0.8
        assert!((fhan(0.012, -0.1, 1.0, 0.1) - 0.8).abs() < 1e-12);
        // y = 0.02 > d0: a0 = √(0.01 + 0.16) = 0.41231; a = (0.41231 − 0.1)/2 = 0.15616 > d → −1
        assert_eq!(fhan(0.02, 0.0, 1.0, 0.1), -1.0);
        // y = 0.015 > d0, x2 = −0.15: a0 = √(0.01 + 0.12) = 0.360555;
        // a = −0.15 + 0.130278 = −0.019722, |a| ≤ d → −a/d = 0.197224
        let v = fhan(0.03, -0.15, 1.0, 0.1);
        assert!((v - 0.197224).abs() < 1e-6, "{v}");
        // odd symmetry
        assert_eq!(fhan(-0.03, 0.15, 1.0, 0.1), -v);
    }
}
