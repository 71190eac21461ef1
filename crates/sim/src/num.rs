//! The number the integrators are written in: `f64` (the simulation), `f32` (the
//! single-precision sampled path of `sond eval --f32`) and SIMD lanes of `f64` (the batch
//! path, [`crate::lanes`]). A model or a scheme written over [`Num`] is one definition
//! for all three; each operation is the same IEEE operation on each type, so a lane
//! computes what the scalar code computes, bit for bit.

use std::ops::{Add, Div, Mul, Sub};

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
