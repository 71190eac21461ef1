//! A branch-free, vectorisable `exp`, written once for every [`Lane`] type (as
//! [`crate::fast_tanh`]), so that a scalar model and a batch kernel compute the same bits;
//! its core takes its argument as a double-double `hi + lo`, which is how
//! [`crate::fast_pow`] keeps `e^(p·ln x)` accurate.
//!
//! With `k` the integer nearest `hi·log₂e` (rounded with the 1.5·2⁵² trick inside a fused
//! multiply-add) and `ln 2 = L₀ + L₁` (`L₀` the double nearest ln 2):
//!
//! ```text
//! r + ρ = (hi − k·L₀) + (lo − k·L₁)        (hi − k·L₀ exact in one FMA; |r| ≲ ln2/2)
//! e^(hi+lo) = 2^k · e^(r+ρ),   e^(r+ρ) ≈ (1 + r) + (r²·Q(r) + ρ·(1 + r))
//! ```
//!
//! `hi − k·L₀` is exact because both terms are multiples of 2⁻⁵⁴ where `k ≠ 0`, and the
//! difference is below ½; `r + ρ` is its sum with `lo − k·L₁` by TwoSum. `Q` is the Taylor
//! series of (e^r − 1 − r)/r² to r¹², i.e. e^r to r¹⁴ (truncation below 1.3e-19 relative
//! at |r| = 0.35), evaluated by Estrin's scheme; `1 + r` is kept exact (Fast2Sum), so
//! the one rounding that matters is the last addition. `2^k` is applied as two factors
//! `2^k₁·2^k₂` (k₁ = k/2 rounded), so that results that overflow, and results that
//! underflow into subnormals, are rounded once, from the full-precision `e^(r+ρ)·2^k₁`.
//! The argument is clamped to [−746, 710] (beyond which `e^x` is 0 or ∞ in f64).
//!
//! Special values, as libm's `exp`: `e^NaN = NaN`, `e^∞ = ∞`, `e^−∞ = 0`, `e^±0 = 1`,
//! `e^x = ∞` for `x > 709.78…` and `0` for `x < −745.13…`.
//!
//! Error bound, checked by the tests against libm's `exp` (correctly rounded in practice)
//! over the whole finite domain, subnormal results included: at most [`MAX_ULP_EXP`].

use crate::lanes::{Lane, ROUND_MAGIC};
use crate::numeric::double_double::{fast_two_sum, two_sum};

/// Largest difference from libm's `exp`, in units in the last place of libm's result
/// (measured by the test: 1 on 5.3 million points — 2 million random over [−746, 710]
/// and log-uniform magnitudes, a dense grid, every `k` boundary, the thresholds and
/// 100 000 subnormal results —, 98.7 % of them libm's bits; a subnormal result is counted
/// in units of the smallest subnormal).
pub const MAX_ULP_EXP: f64 = 1.0;

/// log₂e.
const LOG2E: f64 = std::f64::consts::LOG2_E;

/// The double nearest ln 2 (its last bit is 2⁻⁵³).
const LN2_HI: f64 = std::f64::consts::LN_2;

/// ln 2 − [`LN2_HI`].
const LN2_LO: f64 = 2.319_046_813_846_299_6e-17;

/// Below this, `e^x` is 0 in f64 (e^−746 < 2⁻¹⁰⁷⁵); the clamp keeps `2^k` in range.
const UNDERFLOW: f64 = -746.0;

/// Above this, `e^x` is ∞ in f64 (e^710 > f64::MAX).
const OVERFLOW: f64 = 710.0;

/// `1/(n+2)!`, n = 0 … 12: e^r = 1 + r + r²·Σ Q[n]·rⁿ.
const Q: [f64; 13] = {
    let mut q = [0.0; 13];
    let mut term = 0.5;
    let mut n = 0;
    while n < 13 {
        q[n] = term;
        term /= (n + 3) as f64;
        n += 1;
    }
    q
};

/// `e^(hi + lo)` lane by lane, for `|lo|` at most about an ulp of `hi` (a double-double
/// argument; `lo` = 0 is [`exp_lanes`]). A NaN `hi` gives NaN. `lo` must be finite, and
/// for |hi| > 746 (where the result is 0 or ∞) at most an ulp of 746: `hi` is clamped,
/// `lo` is not.
#[inline(always)]
pub(crate) fn exp_dd_lanes<T: Lane>(hi: T, lo: T) -> T {
    let c = T::splat;
    // clamped to [UNDERFLOW, OVERFLOW], a NaN kept (`min` returns its NaN argument)
    let hi = c(OVERFLOW).min(hi);
    let hi = -c(-UNDERFLOW).min(-hi);
    let rounded = hi.mul_add(c(LOG2E), c(ROUND_MAGIC)); // k + 1.5·2⁵²
    let k = rounded - c(ROUND_MAGIC);
    let r_hi = (-k).mul_add(c(LN2_HI), hi); // exact
    let (r, rho) = two_sum(r_hi, (-k).mul_add(c(LN2_LO), lo));
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a0 = r.mul_add(c(Q[1]), c(Q[0]));
    let a1 = r.mul_add(c(Q[3]), c(Q[2]));
    let a2 = r.mul_add(c(Q[5]), c(Q[4]));
    let a3 = r.mul_add(c(Q[7]), c(Q[6]));
    let a4 = r.mul_add(c(Q[9]), c(Q[8]));
    let a5 = r.mul_add(c(Q[11]), c(Q[10]));
    let b0 = r2.mul_add(a1, a0);
    let b1 = r2.mul_add(a3, a2);
    let b2 = r2.mul_add(a5, a4);
    let c0 = r4.mul_add(b1, b0);
    let c1 = r4.mul_add(c(Q[12]), b2);
    let q = r8.mul_add(c1, c0);
    let (one_r, one_r_err) = fast_two_sum(c(1.0), r); // 1 + r exactly
    let tail = r2.mul_add(q, rho.mul_add(r, rho)) + one_r_err;
    let m = one_r + tail; // e^(r+ρ), in [0.7, 1.42]
                          // 2^k = 2^k₁·2^k₂, both factors normal for k in [−1077, 1025]
    let k1_rounded = k.mul_add(c(0.5), c(ROUND_MAGIC));
    let k2 = k - (k1_rounded - c(ROUND_MAGIC));
    m * k1_rounded.pow2_of_rounded() * (k2 + c(ROUND_MAGIC)).pow2_of_rounded()
}

/// `e^x` lane by lane, within [`MAX_ULP_EXP`] of libm's `exp`.
#[inline(always)]
pub fn exp_lanes<T: Lane>(x: T) -> T {
    exp_dd_lanes(x, T::splat(0.0))
}

/// `e^x`, within [`MAX_ULP_EXP`] of libm's.
///
/// ```
/// let x = 0.3;
/// assert!((sim::fast_exp::exp(x) - x.exp()).abs() <= 2.0 * f64::EPSILON);
/// ```
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    exp_lanes(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::accuracy::{same_bits, Rng, Worst};

    /// The threshold below which libm's `exp` is 0 and above which it is ∞.
    const ZERO_BELOW: f64 = -745.133_219_101_941_2;
    const INF_ABOVE: f64 = 709.782_712_893_384;

    #[test]
    fn exp_is_within_the_stated_bound_of_libm() {
        let mut worst = Worst::default();
        let mut check = |x: f64| worst.see(exp(x), x.exp(), (x, 0.0));
        // dense over the whole finite domain
        for i in -1_500_000..=1_500_000 {
            check(i as f64 * 5e-4);
        }
        // tiny and huge magnitudes, both signs
        for e in -320..=2 {
            for m in [1.0, 1.2345, 3.3, 7.77] {
                check(m * 10f64.powi(e));
                check(-m * 10f64.powi(e));
            }
        }
        // where the rounded k steps (x·log₂e = k + ½), and where k₁ = k/2 steps
        for k in -1077..=1025 {
            let x0 = (k as f64 + 0.5) / LOG2E;
            for i in -50..=50 {
                check(x0 * (1.0 + i as f64 * 1e-15));
            }
        }
        // around the overflow and underflow thresholds, and through the subnormal results
        for t in [ZERO_BELOW, INF_ABOVE, -708.396_418_532_264_1, -744.44] {
            let mut x = t;
            for _ in 0..2000 {
                check(x);
                x = f64::from_bits(x.to_bits() + 1);
            }
            let mut x = t;
            for _ in 0..2000 {
                check(x);
                x = f64::from_bits(x.to_bits() - 1);
            }
        }
        for i in 0..=100_000 {
            check(-708.4 - i as f64 * 3.7e-4); // subnormal results
        }
        // random: uniform over the whole domain and log-uniform magnitudes 1e-12 … 745
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for i in 0..2_000_000 {
            let u = rng.uniform();
            check(match i % 2 {
                0 => UNDERFLOW + u * (OVERFLOW - UNDERFLOW),
                _ => (if i % 4 == 1 { -1.0 } else { 1.0 }) * 1e-12 * 7.45e14f64.powf(u),
            });
        }
        eprintln!("exp: {worst}");
        assert!(
            worst.ulp <= MAX_ULP_EXP,
            "{} ulp at x = {}",
            worst.ulp,
            worst.at.0
        );
    }

    #[test]
    fn special_values_are_libms() {
        for x in [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            ZERO_BELOW,
            ZERO_BELOW - 1e-13,
            INF_ABOVE,
            INF_ABOVE + 1e-13,
            710.0,
            -746.0,
            1.0,
        ] {
            let (got, want) = (exp(x), x.exp());
            assert!(same_bits(got, want), "exp({x}) = {got}, libm {want}");
        }
        assert_eq!(exp(1e-300), 1.0);
        assert_eq!(exp(-1e-300), 1.0);
    }
}
