//! Lanes: a [`Real`] held in SIMD registers, one `f64` per lane (the batch path, x86-64
//! only, chosen at run time), or one `f64` (the scalar path). [`Real`] is the one number
//! trait every model is written in (an integrator needs only its arithmetic, `Num`); a
//! [`Lane`] adds what the batch kernels
//! and the vectorised math ([`crate::fast_tanh`], [`crate::fast_exp`], [`crate::fast_log`],
//! [`crate::fast_pow`]) need beyond it: loading and storing lanes, per-lane selection, and
//! the bit tricks of a vector `2^k` and of a mantissa and exponent.
//!
//! Every operation is the same IEEE operation on every lane type, fused multiply-add
//! included (`f64::mul_add` rounds once, as `vfmadd` does, in hardware or in libm), so a
//! lane of a vector computes what the scalar code computes, bit for bit. What a vector has
//! no instruction for (libm's `tanh`, `exp`, `pow`) it computes lane by lane with the
//! same libm function ([`Lane::map`]): the same bits, not the speed. Their vectorised
//! forms (`Real::fast_tanh`, `fast_exp`, `fast_powf`) are written once over [`Lane`], so
//! a vector computes what `f64` computes there too, at vector speed, within a stated
//! ulp bound of libm's.

use std::ops::{BitAnd, BitOr, Not};

use crate::num::Real;

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)] // the SIMD intrinsics
pub(crate) mod x86;

/// `1.5·2⁵²`: adding it to `|v| < 2⁵¹` rounds `v` to an integer held in the low
/// mantissa bits (round half to even).
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// The 52 mantissa bits of an `f64`.
pub(crate) const MANTISSA_BITS: u64 = (1 << 52) - 1;

/// The bits of 1.0 (its exponent field, 1023).
pub(crate) const ONE_BITS: u64 = 0x3ff0_0000_0000_0000;

/// `2⁵²`: or-ing an integer `n < 2⁵²` into its mantissa bits gives `2⁵² + n`.
pub(crate) const TWO_52: f64 = 4_503_599_627_370_496.0;

/// The most lanes a [`Lane`] type holds (the widest batch kernel has 24).
pub const MAX_LANES: usize = 32;

/// A [`Real`] of one or several `f64` lanes, whose comparisons are per-lane masks.
pub trait Lane: Real<Cond = Self::Mask> {
    /// Per-lane truth values of a comparison (the [`Real::Cond`] of a lane type).
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Number of lanes (at most [`MAX_LANES`]).
    const LANES: usize;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lanes `v[0..LANES]`.
    fn load(v: &[f64]) -> Self;
    /// Write the lanes to `out[0..LANES]`.
    fn store(self, out: &mut [f64]);
    /// `self < o ? self : o` (so a NaN in `o` is returned, as `minpd` does).
    fn min(self, o: Self) -> Self;
    /// `self` with the sign bit of `x` or-ed in.
    fn or_sign_of(self, x: Self) -> Self;
    /// `2^k` for `self = k + ROUND_MAGIC`, an integer `k` in `[−1022, 1023]`.
    fn pow2_of_rounded(self) -> Self;
    /// `(m, e)` from the bits of `self`: `m` its 52 mantissa bits under the exponent of 1
    /// (in `[1, 2)`), `e` its exponent field less 1023 (an integer in `[−1023, 1024]`),
    /// so that a positive normal `self = m·2^e`; the same bits for any input (the sign
    /// is dropped; a subnormal, 0, inf or NaN gives the fields as they are).
    fn split_exponent(self) -> (Self, Self);
    /// `self` is NaN.
    fn is_nan(self) -> Self::Mask;
    /// `m ? a : b`, lane by lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;

    /// `f` applied to each lane: the scalar fallback of an operation a vector has no
    /// instruction for (the same bits as `f` on each `f64`).
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut v = [0.0; MAX_LANES];
        self.store(&mut v);
        for x in &mut v[..Self::LANES] {
            *x = f(*x);
        }
        Self::load(&v)
    }

    /// `f` applied to each pair of lanes of `self` and `o` (as [`Lane::map`]).
    #[inline(always)]
    fn zip_map(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (mut v, mut w) = ([0.0; MAX_LANES], [0.0; MAX_LANES]);
        self.store(&mut v);
        o.store(&mut w);
        for (x, y) in v[..Self::LANES].iter_mut().zip(&w) {
            *x = f(*x, *y);
        }
        Self::load(&v)
    }
}

/// [`Real::choose`] for a vector of lanes: both arms computed, each value selected lane
/// by lane (a lane of the result is the arm its condition takes, as in `f64`).
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn choose_lanes<L: Lane, const N: usize>(
    c: L::Mask,
    then: impl FnOnce() -> [L; N],
    other: impl FnOnce() -> [L; N],
) -> [L; N] {
    let (a, b) = (then(), other());
    std::array::from_fn(|i| L::select(c, a[i], b[i]))
}

/// [`Real::sign`] lane by lane: 1, −1, or 0 (for ±0 and NaN), as `f64`'s.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn sign_lanes<L: Lane>(x: L) -> L {
    let (zero, one) = (L::splat(0.0), L::splat(1.0));
    L::select(x.gt(zero), one, L::select(x.lt(zero), L::splat(-1.0), zero))
}

/// [`Real::sat`] lane by lane, as `f64::clamp(x, −m, m)` (a NaN stays NaN).
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn sat_lanes<L: Lane>(x: L, m: L) -> L {
    let lo = -m;
    let x = L::select(x.lt(lo), lo, x);
    L::select(x.gt(m), m, x)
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
    fn split_exponent(self) -> (Self, Self) {
        let b = self.to_bits();
        let m = f64::from_bits((b & MANTISSA_BITS) | ONE_BITS);
        let e = f64::from_bits(((b >> 52) & 0x7ff) | TWO_52.to_bits()) - (TWO_52 + 1023.0);
        (m, e)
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
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn zip_map(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        f(self, o)
    }
}
