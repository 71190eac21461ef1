//! A branch-free, vectorisable `x^p` for `x ≥ 0`, written once for every [`Lane`] type
//! (as [`crate::fast_tanh`]): what the fractional powers `sig(x, α) = sign(x)·|x|^α` and
//! `|x|^β` of the models need.
//!
//! ```text
//! x^p = e^(p·ln x),   p·ln x = y_hi + y_lo
//! ```
//!
//! Computed naively in double, `p·ln x` would carry an absolute error of about
//! `|p·ln x|·2⁻⁵³`, which `e^` turns into that relative error: up to 40 ulp where the
//! result is near the ends of the f64 range. So `ln x` comes as a double-double from
//! [`crate::fast_log`] (to about 2⁻⁵⁹ absolute), its product with `p` as an exact
//! product (TwoProd) plus `p·lo`, and the pair goes into [`crate::fast_exp`]'s core,
//! which takes a double-double argument. The error left is about `|p|·2⁻⁵⁹` relative from
//! the logarithm (0.1 ulp at |p| = 16; it grows with |p|, which is why the bound is
//! stated for |p| ≤ 16) plus the exponential's last rounding.
//!
//! Special values, as libm's `pow` for `x ≥ 0`: `x^0 = 1` and `1^p = 1` for every `x`,
//! `p` (NaN included); `0^p = +0` for `p > 0` and `+∞` for `p < 0`; `∞^p = ∞` for
//! `p > 0` and `+0` for `p < 0`; `x^∞` is `∞` for `x > 1` and `+0` for `x < 1` (`x^−∞`
//! the other way round); a NaN `x` or `p` gives NaN otherwise; results overflow to ∞ and
//! underflow through the subnormals to +0 as libm's do.
//!
//! Unlike libm's (the models never call it there, as their powers are of `|x|`): a
//! negative `x` gives NaN for every `p` (libm: `±|x|^p` for an integer `p`), and `−0`
//! is treated as `+0` (libm: `−0` or `−∞` for an odd integer `p`).
//!
//! Error bound, checked by the tests against libm's `pow` (correctly rounded in practice)
//! for x over every binade of [0, f64::MAX] (subnormal `x` and results included) and
//! p ∈ [−16, 16]: at most [`MAX_ULP_POW`].

use crate::fast_exp::exp_dd_lanes;
use crate::fast_log::log_dd_lanes;
use crate::lanes::Lane;
use crate::numeric::double_double::two_prod;

/// Beyond ±this, `e^y` is 0 or ∞ in f64 whatever `y`'s low part.
const EXP_RANGE: f64 = 746.0;

/// Largest difference from libm's `pow`, in units in the last place of libm's result,
/// for `x ≥ 0` and `p ∈ [−16, 16]` (measured by the test: 1 on 6.3 million points — every
/// binade of x for 138 powers, x near 1 to |p| = 16, results at the overflow threshold
/// and through the subnormals, 2 million random —, 98.7 % of them libm's bits; a
/// subnormal result is counted in units of the smallest subnormal). Beyond |p| = 16 the
/// logarithm's error grows with |p|: measured once (not a test) at 2 ulp for |p| ≤ 64, 5 for
/// |p| ≤ 256.
pub const MAX_ULP_POW: f64 = 1.0;

/// `x^p` lane by lane, within [`MAX_ULP_POW`] of libm's for `x ≥ 0`, `|p| ≤ 16`.
#[inline(always)]
pub fn pow_lanes<T: Lane>(x: T, p: T) -> T {
    let c = T::splat;
    let (l_hi, l_lo) = log_dd_lanes(x);
    let (y_hi, y_err) = two_prod(p, l_hi);
    let y_lo = p.mul_add(l_lo, y_err);
    // beyond the range of exp (where e^y is 0 or ∞, and an infinite or NaN y's TwoProd
    // error is NaN) the low part is dropped
    let y_lo = T::select(y_hi.abs().lt(c(EXP_RANGE)), y_lo, c(0.0));
    let r = exp_dd_lanes(y_hi, y_lo);
    let one = c(1.0);
    let p_zero = p.le(c(0.0)) & c(0.0).le(p);
    let x_one = x.le(one) & one.le(x);
    T::select(p_zero | x_one, one, r)
}

/// `x^p` for `x ≥ 0`, within [`MAX_ULP_POW`] of libm's `powf` for `|p| ≤ 16`.
///
/// ```
/// let (x, p) = (0.3, 0.75);
/// assert!((sim::fast_pow::pow(x, p) - x.powf(p)).abs() <= 2.0 * f64::EPSILON);
/// ```
#[inline(always)]
pub fn pow(x: f64, p: f64) -> f64 {
    pow_lanes(x, p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::accuracy::{same_bits, ulps, Rng, Worst};

    /// The largest power the bound is stated for.
    const P_MAX: f64 = 16.0;

    #[test]
    fn pow_is_within_the_stated_bound_of_libm() {
        let mut worst = Worst::default();
        let mut check = |x: f64, p: f64| worst.see(pow(x, p), x.powf(p), (x, p));
        // the models' fractional powers and a grid of others, over every binade of x
        let mut powers = vec![0.25, 0.5, 0.75, 1.0 / 3.0, 2.0 / 3.0, 1.25, 1.5, 2.0, -0.5];
        powers.extend((-64..=64).map(|i| i as f64 * 0.25));
        for &p in &powers {
            for e in -1074..=1023 {
                for v in [1.0, 1.1, std::f64::consts::SQRT_2, 1.7] {
                    check(v * 2f64.powi(e), p);
                }
            }
            for i in 0..=20_000 {
                check(i as f64 * 1e-4, p); // [0, 2], where the models' errors are
            }
        }
        // x near 1 with large powers, where p·ln x must keep its low bits
        for i in 1..=20_000 {
            let d = i as f64 * 1e-9;
            for p in [P_MAX, -P_MAX, 7.3, -3.1] {
                check(1.0 + d, p);
                check(1.0 - d, p);
            }
        }
        // results at the overflow and underflow thresholds and through the subnormals:
        // p·ln x ≈ 709.78 or ≈ −708.4 … −745.13, for several p
        for p in [1.5, 2.0, 3.7, P_MAX, -1.5, -4.0, -P_MAX] {
            for t in [
                709.782_712_893_384,
                -708.396_418_532_264,
                -745.133_219_101_941,
            ] {
                let x0 = (t / p).exp();
                for i in -3000..=3000 {
                    check(x0 * (1.0 + i as f64 * 1e-13), p);
                }
            }
            for i in 0..20_000 {
                let y = -708.4 - i as f64 * 1.9e-3; // subnormal results
                check((y / p).exp(), p);
            }
        }
        // random: x log-uniform over every binade (subnormals included), p uniform in
        // [−4, 4] and in [−16, 16]; and x uniform in [0, 4] with the fractional powers
        let mut rng = Rng(0xda94_2042_e4dd_58b5);
        for i in 0..2_000_000 {
            let (u, v) = (rng.uniform(), rng.uniform());
            let (x, p) = match i % 3 {
                0 => (
                    f64::from_bits(rng.next_u64() % f64::INFINITY.to_bits()),
                    8.0 * v - 4.0,
                ),
                1 => (
                    f64::from_bits(rng.next_u64() % f64::INFINITY.to_bits()),
                    (2.0 * v - 1.0) * P_MAX,
                ),
                _ => (4.0 * u, 0.1 + 1.9 * v),
            };
            check(x, p);
        }
        eprintln!("pow: {worst}");
        assert!(
            worst.ulp <= MAX_ULP_POW,
            "{} ulp at x = {:e}, p = {}",
            worst.ulp,
            worst.at.0,
            worst.at.1
        );
    }

    #[test]
    fn special_values_are_libms() {
        let xs = [
            0.0,
            1.0,
            2.0,
            0.5,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        let ps = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            2.0,
            3.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e300,
            -1e300,
            5e-324,
        ];
        // a special value (0, ∞, NaN, 1) exactly libm's, an ordinary result within the bound
        for &x in &xs {
            for &p in &ps {
                let (got, want) = (pow(x, p), x.powf(p));
                let ordinary = want.is_finite() && want != 0.0 && want != 1.0;
                assert!(
                    same_bits(got, want) || (ordinary && ulps(got, want) <= MAX_ULP_POW),
                    "pow({x:e}, {p:e}) = {got:e}, libm {want:e}"
                );
            }
        }
        // where it differs from libm's, as documented
        assert!(pow(-2.0, 2.0).is_nan() && pow(-2.0, 0.5).is_nan());
        assert_eq!(pow(-0.0, 3.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(pow(-0.0, -3.0), f64::INFINITY);
        assert_eq!(pow(-2.0, 0.0), 1.0);
    }
}
