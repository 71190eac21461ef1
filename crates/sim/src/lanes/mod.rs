//! Lanes: the arithmetic that the SOND's tanh ([`crate::fast_tanh`]) and the batch kernel
//! ([`crate::batch`]) are written in, for one `f64` (the scalar path) or a SIMD vector of
//! them (the batch path, x86-64 only, chosen at run time).
//!
//! Every operation is the same IEEE operation on every lane type, fused multiply-add
//! included (`f64::mul_add` rounds once, as `vfmadd` does, in hardware or in libm), so a
//! lane of a vector computes what the scalar code computes, bit for bit.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)] // the SIMD intrinsics
pub(crate) mod x86;

/// `1.5·2⁵²`: adding it to `|v| < 2⁵¹` rounds `v` to an integer held in the low
/// mantissa bits (round half to even).
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// One or several `f64` lanes.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Per-lane truth values of a comparison.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Number of lanes.
    const LANES: usize;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lanes `v[0..LANES]`.
    fn load(v: &[f64]) -> Self;
    /// Write the lanes to `out[0..LANES]`.
    fn store(self, out: &mut [f64]);
    /// `self·a + b`, rounded once.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `|self|` (the sign bit cleared).
    fn abs(self) -> Self;
    /// `self < o ? self : o` (so a NaN in `o` is returned, as `minpd` does).
    fn min(self, o: Self) -> Self;
    /// `self` with the sign bit of `x` or-ed in.
    fn or_sign_of(self, x: Self) -> Self;
    /// `2^k` for `self = k + ROUND_MAGIC`, an integer `k` in `[−1022, 1023]`.
    fn pow2_of_rounded(self) -> Self;
    /// `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self` is NaN.
    fn is_nan(self) -> Self::Mask;
    /// `m ? a : b`, lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

impl Lane for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        v[0]
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        out[0] = self;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn or_sign_of(self, x: Self) -> Self {
        f64::from_bits(self.to_bits() | (x.to_bits() & (1 << 63)))
    }
    #[inline(always)]
    fn pow2_of_rounded(self) -> Self {
        let k = self.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
        f64::from_bits(k.wrapping_add(1023) << 52)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}
