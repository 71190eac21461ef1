//! A branch-free, vectorisable natural logarithm, written once for every [`Lane`] type
//! (as [`crate::fast_tanh`]), computed as a double-double `hi + lo` so that
//! [`crate::fast_pow`]'s `p·ln x` keeps its accuracy where `|ln x|` is large.
//!
//! A subnormal `x` is scaled by 2⁵⁴ first (exact). Then `x = m·2^e` with `m` in
//! `[√2/2, √2]` (from the bits, [`Lane::split_exponent`], halved when above √2), and with
//! `s = (m − 1)/(m + 1)` (|s| ≤ 0.1716):
//!
//! ```text
//! ln x = e·ln 2 + 2·atanh s = e·ln 2 + 2s + s³·P(s²),   P(z) = Σ 2zⁿ/(2n + 3), n = 0 … 10
//! ```
//!
//! Every part that carries more than 2⁻⁵³ of the result is exact or carried as a pair:
//! `m − 1` is exact, `m + 1` is a Fast2Sum pair, `s` a quotient with its remainder from
//! one fused multiply-add, `e·ln 2` the exact product `e·L₀` (TwoProd) plus `e·L₁`
//! (`ln 2 = L₀ + L₁`), and the sum of `e·L₀` and `2s` a TwoSum. What is rounded in plain
//! double is `s³·P(s²)` (≤ 0.0034, so its error is a few 2⁻⁶² absolute) and the sum of
//! the low parts. The truncation of `P` is below 2e-20 relative. So `hi + lo` is `ln x`
//! to about 2⁻⁵⁹ absolute (and relative near x = 1, where `e = 0`; the tests measure
//! |ln x² − 2 ln x| ≤ 4.4e-18 over x in 2^±400): `hi` alone, the rounded sum, is within
//! [`MAX_ULP_LN`] of libm's `ln`.
//!
//! Special values, as libm's `log`: `ln 1 = +0`, `ln ±0 = −∞`, `ln ∞ = ∞`, `ln x = NaN`
//! for `x < 0` and for NaN.

use crate::lanes::Lane;
use crate::numeric::double_double::{fast_two_sum, two_prod, two_sum};

/// Largest difference from libm's `ln`, in units in the last place of libm's result
/// (measured by the test: 1 on 3.9 million points — 2 million random over every binade
/// and over (0, 4), dense around 1, both sides of every power of two and √2 step, the
/// largest doubles and the subnormals —, 99.9 % of them libm's bits).
pub const MAX_ULP_LN: f64 = 1.0;

/// The double nearest ln 2.
const LN2_HI: f64 = std::f64::consts::LN_2;

/// ln 2 − [`LN2_HI`].
const LN2_LO: f64 = 2.319_046_813_846_299_6e-17;

/// √2, above which the mantissa is halved.
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// 2⁵⁴, by which a subnormal is scaled.
const TWO_54: f64 = 18_014_398_509_481_984.0;

/// `2/(2n + 3)`, n = 0 … 10: 2·atanh s = 2s + s³·Σ P[n]·s²ⁿ.
const P: [f64; 11] = {
    let mut p = [0.0; 11];
    let mut n = 0;
    while n < 11 {
        p[n] = 2.0 / (2 * n + 3) as f64;
        n += 1;
    }
    p
};

/// `ln x` lane by lane as a double-double `(hi, lo)`: `hi` the rounded sum, `|lo|` at
/// most half an ulp of `hi`, `hi + lo` within about 2⁻⁵⁹ of `ln x` (absolute; relative
/// for x in [√2/2, √2]). For `x` zero, infinite, negative or NaN: `(ln x, 0)` with libm's
/// special value.
#[inline(always)]
pub(crate) fn log_dd_lanes<T: Lane>(x: T) -> (T, T) {
    let c = T::splat;
    let subnormal = x.lt(c(f64::MIN_POSITIVE));
    let scaled = T::select(subnormal, x * c(TWO_54), x);
    let (m, e) = scaled.split_exponent();
    let e = T::select(subnormal, e - c(54.0), e);
    let above = m.gt(c(SQRT2));
    let m = T::select(above, m * c(0.5), m);
    let e = T::select(above, e + c(1.0), e);
    // s = (m − 1)/(m + 1) as s_hi + s_lo
    let f = m - c(1.0); // exact
    let (d_hi, d_lo) = fast_two_sum(c(1.0), m);
    let s_hi = f / d_hi;
    let remainder = (-s_hi).mul_add(d_hi, f); // exact
    let s_lo = (-s_hi).mul_add(d_lo, remainder) / d_hi;
    // 2s + s³·P(s²)
    let z = s_hi * s_hi;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let a0 = z.mul_add(c(P[1]), c(P[0]));
    let a1 = z.mul_add(c(P[3]), c(P[2]));
    let a2 = z.mul_add(c(P[5]), c(P[4]));
    let a3 = z.mul_add(c(P[7]), c(P[6]));
    let a4 = z.mul_add(c(P[9]), c(P[8]));
    let b0 = z2.mul_add(a1, a0);
    let b1 = z2.mul_add(a3, a2);
    let b2 = z2.mul_add(c(P[10]), a4);
    let poly = z8.mul_add(b2, z4.mul_add(b1, b0));
    let small = (s_hi * z).mul_add(poly, c(2.0) * s_lo);
    // e·ln 2 + 2·s_hi + small
    let (e_hi, e_err) = two_prod(e, c(LN2_HI));
    let e_lo = e.mul_add(c(LN2_LO), e_err);
    let (h, h_err) = two_sum(e_hi, c(2.0) * s_hi);
    let (hi, lo) = fast_two_sum(h, h_err + (e_lo + small));
    // 0, ∞, negative, NaN
    let finite = x.gt(c(0.0)) & x.lt(c(f64::INFINITY));
    let special = T::select(
        x.lt(c(0.0)) | x.is_nan(),
        c(f64::NAN),
        T::select(x.gt(c(0.0)), c(f64::INFINITY), c(f64::NEG_INFINITY)),
    );
    (
        T::select(finite, hi, special),
        T::select(finite, lo, c(0.0)),
    )
}

/// `ln x` lane by lane, within [`MAX_ULP_LN`] of libm's.
#[inline(always)]
pub fn log_lanes<T: Lane>(x: T) -> T {
    log_dd_lanes(x).0
}

/// `ln x`, within [`MAX_ULP_LN`] of libm's.
///
/// ```
/// let x = 0.3;
/// assert!((sim::fast_log::ln(x) - x.ln()).abs() <= 2.0 * f64::EPSILON);
/// ```
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    log_lanes(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::accuracy::{same_bits, Rng, Worst};

    #[test]
    fn ln_is_within_the_stated_bound_of_libm() {
        let mut worst = Worst::default();
        let mut check = |x: f64| worst.see(ln(x), x.ln(), (x, 0.0));
        // dense around 1, where the result is small and relative accuracy matters
        for i in -200_000..=200_000 {
            check(1.0 + i as f64 * 2e-6);
        }
        for i in 1..=300_000 {
            check(1.0 + i as f64 * f64::EPSILON);
            check(1.0 - i as f64 * f64::EPSILON / 2.0);
        }
        // across the binades, both sides of every √2 step and power of two
        for e in -1074..=1023 {
            let p = 2f64.powi(e);
            for v in [1.0, SQRT2, 1.5, 1.9] {
                let x0 = v * p;
                let mut x = x0;
                for _ in 0..40 {
                    check(x);
                    x = f64::from_bits(x.to_bits() + 1);
                }
                let mut x = x0;
                for _ in 0..40 {
                    check(x);
                    x = f64::from_bits(x.to_bits().saturating_sub(1));
                }
            }
        }
        // the largest and the smallest
        for b in 0..100_000u64 {
            check(f64::from_bits(f64::MAX.to_bits() - b));
            check(f64::from_bits(1 + b * 997)); // subnormals
        }
        // random: every bit pattern of a positive finite double, and uniform in (0, 4)
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        for i in 0..2_000_000 {
            let x = match i % 2 {
                0 => f64::from_bits(rng.next_u64() % f64::INFINITY.to_bits()),
                _ => 4.0 * rng.uniform(),
            };
            if x > 0.0 {
                check(x);
            }
        }
        eprintln!("ln: {worst}");
        assert!(
            worst.ulp <= MAX_ULP_LN,
            "{} ulp at x = {:e}",
            worst.ulp,
            worst.at.0
        );
    }

    #[test]
    fn special_values_are_libms() {
        for x in [
            1.0,
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -1.0,
            -5e-324,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            2.0,
            0.5,
        ] {
            let (got, want) = (ln(x), x.ln());
            assert!(same_bits(got, want), "ln({x}) = {got}, libm {want}");
        }
    }

    /// `hi + lo` is `ln x` to far better than an ulp: checked against `ln` of `x` and
    /// of `x²` (exact squares), whose logarithms are exactly twice as large.
    #[test]
    fn the_double_double_carries_the_low_part() {
        let mut rng = Rng(0x853c_49e6_748f_ea9b);
        let mut worst = 0.0f64;
        for _ in 0..200_000 {
            // x with 26 significant bits (25 and the ½), so that x² is exact
            let x = ((rng.next_u64() >> 39) as f64 + 0.5) * 2f64.powi(-20);
            let x = x * 2f64.powi((rng.next_u64() % 800) as i32 - 400);
            let (h1, l1) = log_dd_lanes(x);
            let (h2, l2) = log_dd_lanes(x * x);
            // ln(x²) − 2 ln x, in double-double: (h2 − 2h1) is exact (Sterbenz) where
            // both are close, then the low parts
            let d = (h2 - 2.0 * h1) + (l2 - 2.0 * l1);
            worst = worst.max(d.abs());
        }
        eprintln!("ln double-double: |ln x² − 2 ln x| at most {worst:e}");
        assert!(worst < 2f64.powi(-57), "{worst:e}");
    }

    /// At every power of two, subnormal ones included, `hi + lo` is `k·ln 2` to within
    /// the rounding of the check itself: an error that grows with the exponent (a wrong
    /// low part of ln 2, a lost bit in the reduction) cancels in the test above, not here.
    /// The reference's low part is ln 2 − `LN_2` from ln 2's first 60 digits (Python's
    /// `decimal`: 2.3190468138462996154948554638754786504e-17), not the code's constant.
    #[test]
    fn powers_of_two_carry_k_ln2_in_both_parts() {
        const LN2_LO_REF: f64 = 2.319_046_813_846_299_615_494_855_463_875_478_650_4e-17;
        let mut worst = 0.0f64;
        for k in -1074i32..=1023 {
            let x = if k >= -1022 {
                2f64.powi(k)
            } else {
                f64::from_bits(1u64 << (k + 1074))
            };
            let (h, l) = log_dd_lanes(x);
            let kf = k as f64;
            // h − k·LN_2 rounded once (a few ulps of h, so nearly exact), then the low parts
            let d = (-kf).mul_add(std::f64::consts::LN_2, h) + (l - kf * LN2_LO_REF);
            worst = worst.max(d.abs());
        }
        eprintln!("ln double-double at 2^k: |hi + lo − k·ln 2| at most {worst:e}");
        assert!(worst < 1e-27, "{worst:e}");
    }
}
