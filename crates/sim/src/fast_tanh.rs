//! A branch-free, vectorisable `tanh` (and the `expm1` it rests on).
//!
//! `tanh(x) = sign(x)·e/(e + 2)` with `e = expm1(2|x|)`, `|x|` clamped to 20 (where
//! tanh is 1 in f64). `expm1(y) = 2^k·p + (2^k − 1)` with `y = k·ln 2 + r`,
//! `|r| ≤ ln2/2` (Cody–Waite split of ln 2) and `p = expm1(r)` by its Taylor series to
//! r¹³ (truncation < 5e-18 relative), evaluated by Estrin's scheme. Rounding to k uses the 1.5·2⁵² trick and 2^k is
//! built from its bits, so no step needs a libm call or an f64→int conversion.
//!
//! Error bound, checked by the tests against libm's `tanh` on a dense grid and random
//! points: at most [`MAX_ULP`] units in the last place.

/// Largest difference from libm's `tanh`, in units in the last place of the result.
pub const MAX_ULP: f64 = 4.0;

const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²
const LOG2E: f64 = std::f64::consts::LOG2_E;
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // ln 2, upper 32 bits (fdlibm)
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // ln 2 − LN2_HI

/// `expm1(y)` for `0 ≤ y ≤ 40`.
#[inline(always)]
pub fn expm1_nonneg(y: f64) -> f64 {
    let shifted = y * LOG2E + MAGIC;
    let kf = shifted - MAGIC; // round(y·log2 e), exact
    let k = shifted.to_bits().wrapping_sub(MAGIC.to_bits()); // the same integer
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    // Taylor series of expm1(r) = r·q(r), q(r) = Σ rⁿ/(n+1)!, n = 0 … 12, by Estrin's
    // scheme: a third of Horner's latency, which is what one SOND stage waits for.
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a0 = 1.0 + r * 0.5;
    let a1 = 1.0 / 6.0 + r * (1.0 / 24.0);
    let a2 = 1.0 / 120.0 + r * (1.0 / 720.0);
    let a3 = 1.0 / 5_040.0 + r * (1.0 / 40_320.0);
    let a4 = 1.0 / 362_880.0 + r * (1.0 / 3_628_800.0);
    let a5 = 1.0 / 39_916_800.0 + r * (1.0 / 479_001_600.0);
    let a6 = 1.0 / 6_227_020_800.0;
    let b0 = a0 + r2 * a1;
    let b1 = a2 + r2 * a3;
    let b2 = a4 + r2 * a5;
    let c0 = b0 + r4 * b1;
    let c1 = b2 + r4 * a6;
    let q = c0 + r8 * c1;
    let p = r * q;
    let pow2 = f64::from_bits(k.wrapping_add(1023) << 52);
    pow2 * p + (pow2 - 1.0)
}

/// `tanh(x)`, within [`MAX_ULP`] of libm's.
///
/// ```
/// let x = 0.3;
/// assert!((sim::fast_tanh::tanh(x) - x.tanh()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let e = expm1_nonneg(2.0 * x.abs().min(20.0));
    let t = (e / (e + 2.0)).copysign(x);
    // `min` drops a NaN; keep it (a select, branch-free)
    if x.is_nan() {
        x
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / ulp
    }

    #[test]
    fn tanh_is_within_the_stated_bound_of_libm() {
        let mut worst = (0.0f64, 0.0f64);
        let mut check = |x: f64| {
            let u = ulps(tanh(x), x.tanh());
            if u > worst.0 {
                worst = (u, x);
            }
        };
        // dense near 0 (relative accuracy), across the knee, into saturation
        for i in -200_000..=200_000 {
            check(i as f64 * 1e-4);
        }
        for e in -300..=2 {
            let x = 10f64.powi(e) * 1.2345;
            check(x);
            check(-x);
        }
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            check(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 50.0);
        }
        assert!(worst.0 <= MAX_ULP, "{} ulp at x = {}", worst.0, worst.1);
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(25.0), 1.0);
        assert_eq!(tanh(-1e300), -1.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn expm1_matches_libm() {
        for i in 0..=40_000 {
            let y = i as f64 * 1e-3;
            let u = ulps(expm1_nonneg(y), y.exp_m1());
            assert!(u <= 3.0, "y = {y}: {u} ulp");
        }
    }
}
