//! Error-free transformations over [`Lane`]: a sum or a product as a rounded value and
//! its exact rounding error (a double-double `hi + lo`), for the extended-precision
//! logarithm of [`crate::fast_log`] and the argument reduction of [`crate::fast_exp`].

use crate::lanes::Lane;

/// `(s, e)` with `s = a + b` rounded and `s + e = a + b` exactly (Knuth's TwoSum: any
/// order of magnitude).
#[inline(always)]
pub(crate) fn two_sum<T: Lane>(a: T, b: T) -> (T, T) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// [`two_sum`] for `a` whose exponent is at least `b`'s, or `a = 0` (Dekker's
/// Fast2Sum: three operations).
#[inline(always)]
pub(crate) fn fast_two_sum<T: Lane>(a: T, b: T) -> (T, T) {
    let s = a + b;
    (s, b - (s - a))
}

/// `(p, e)` with `p = a·b` rounded and `p + e = a·b` exactly (no overflow or
/// underflow), the error by one fused multiply-add.
#[inline(always)]
pub(crate) fn two_prod<T: Lane>(a: T, b: T) -> (T, T) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sums and products are exact: checked in 128-bit integer arithmetic on values
    /// that are integers times a common power of two.
    #[test]
    fn sums_and_products_are_exact() {
        let mut s = 0x1234_5678_9abc_def1u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..100_000 {
            // x = a·2⁻⁴⁰ with |a| in [2⁵², 2⁵³) and y = b·2⁻⁶⁰ with |b| < 2⁵³: every sum
            // and error is on the 2⁻⁶⁰ grid, and |x| ≥ 4096 > |y| (Fast2Sum's condition)
            let sign = |v: u64| if v & 1 == 0 { 1 } else { -1 };
            let a = ((next() >> 11) | (1 << 52)) as i64 * sign(next());
            let b = (next() >> (11 + next() % 40)) as i64 * sign(next());
            let (x, y) = (a as f64 * 2f64.powi(-40), b as f64 * 2f64.powi(-60));
            let exact = ((a as i128) << 20) + b as i128;
            let grid = |v: f64| (v * 2f64.powi(60)) as i128;
            for (sum, err) in [two_sum(x, y), two_sum(y, x), fast_two_sum(x, y)] {
                assert_eq!(grid(sum) + grid(err), exact, "{x} + {y}");
            }
            // products of integers below 2⁵³ in magnitude, exact in i128
            let (p, q) = ((next() >> 11) as i64, (next() >> 11) as i64 - (1 << 52));
            let (pp, ee) = two_prod(p as f64, q as f64);
            assert_eq!(pp as i128 + ee as i128, p as i128 * q as i128);
        }
    }
}
