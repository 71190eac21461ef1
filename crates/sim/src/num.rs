//! The number the integrators are written in: `f64` (the simulation), `f32` (the
//! single-precision sampled path of `sond eval --f32`) and SIMD lanes of `f64` (the batch
//! path, [`crate::lanes`]). A model or a scheme written over [`Num`] is one definition
//! for all three; each operation is the same IEEE operation on each type, so a lane
//! computes what the scalar code computes, bit for bit.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::lanes::Lane;

/// Arithmetic and constants: what a Runge–Kutta step needs of its number type.
pub trait Num:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The constant `v`, rounded to this type (every lane `v`).
    fn of(v: f64) -> Self;
}

impl Num for f32 {
    #[inline(always)]
    fn of(v: f64) -> Self {
        v as f32
    }
}

/// `f64` and every SIMD vector of `f64`.
impl<L: Lane> Num for L {
    #[inline(always)]
    fn of(v: f64) -> Self {
        L::splat(v)
    }
}

/// The float operations the sampled step needs (implemented for `f32` and `f64`).
pub trait Real: Num + PartialOrd + Neg<Output = Self> + std::fmt::Debug {
    /// As an `f64` (exact).
    fn to_f64(self) -> f64;
    /// Hyperbolic tangent: in f64 the simulation's own [`crate::fast_tanh::tanh`] (within
    /// 8 ulp of libm's, as `Sond::deriv` uses it), in f32 the platform's `tanhf`.
    fn tanh(self) -> Self;
    /// `self^p` (the platform's libm `pow`/`powf`).
    fn powf(self, p: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self·a + b`: in f64 rounded once, as `Sond::deriv` computes it (the platform's
    /// `fma` where the CPU has none); in f32 rounded twice, as the exported float C
    /// writes it (`a*b + c`; a float target that contracts it to an FMA differs by
    /// float rounding, which `sond eval --f32` shows the size of).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Square root (correctly rounded).
    fn sqrt(self) -> Self;
}

macro_rules! real {
    ($t:ty, $tanh:path, $mul_add:expr) => {
        impl Real for $t {
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline]
            fn tanh(self) -> Self {
                $tanh(self)
            }
            #[inline]
            fn powf(self, p: Self) -> Self {
                <$t>::powf(self, p)
            }
            #[inline]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $mul_add(self, a, b)
            }
            #[inline]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
        }
    };
}
real!(f32, f32::tanh, |x: f32, a: f32, b: f32| x * a + b);
real!(f64, crate::fast_tanh::tanh, f64::mul_add);
