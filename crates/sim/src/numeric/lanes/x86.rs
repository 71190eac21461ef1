//! x86-64 vectors of [`Lane`]s: 4 lanes in an AVX2 register ([`F4`], with FMA), 8 in an
//! AVX-512 register ([`F8`]), four in an AVX2 register with AVX-512 masks ([`V4`]), and
//! two of any of them side by side ([`Pair`]).
//!
//! The methods are safe to call only on a CPU with the features named on each type: the
//! types are crate-private and built only inside the batch kernels, which run inside
//! [`avx2`] or [`avx512`] (the CPU checked first, the kernel compiled with the features),
//! and in the tests after a check of the CPU.
//! With `run::run_fma` and `closed_loop`'s `run_fma` (FMA switched on for one function with
//! explicit parameters, whose `noalias` a closure through [`avx2`]'s kind of switch
//! would lose), this module is the crate's only `unsafe` code: the intrinsics and the
//! switches [`avx2`] and [`avx512`].

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{Lane, MANTISSA_BITS, ONE_BITS, ROUND_MAGIC, TWO_52};
use crate::num::{Num, Real};

/// The arithmetic of a vector type `$t`, its negation (`|$x| $neg`: the sign bits
/// flipped) and its constants.
macro_rules! ops {
    ($t:ident: $add:ident, $sub:ident, $mul:ident, $div:ident, |$x:ident| $neg:expr) => {
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                let $x = self.0;
                unsafe { $t($neg) }
            }
        }
        impl Num for $t {
            #[inline(always)]
            fn of(v: f64) -> Self {
                <$t as Lane>::splat(v)
            }
        }
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                unsafe { $t($add(self.0, o.0)) }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, o: $t) -> $t {
                unsafe { $t($sub(self.0, o.0)) }
            }
        }
        impl Mul for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, o: $t) -> $t {
                unsafe { $t($mul(self.0, o.0)) }
            }
        }
        impl Div for $t {
            type Output = $t;
            #[inline(always)]
            fn div(self, o: $t) -> $t {
                unsafe { $t($div(self.0, o.0)) }
            }
        }
    };
}

/// `f()` compiled with the CPU features `$features`, so that every callee of `f`
/// inlined into it (`inline(always)` down to the lane operations) uses them: the one
/// place where a feature is switched on. `$on` checks the CPU (`$detect`), then calls
/// `$unchecked`, which `$features` are enabled in; without them `f` is handed back.
/// (`f` is taken and called by value: a closure called through a reference would be a
/// call the compiler need not inline, and so compiled without the features.)
macro_rules! with_features {
    ($(#[$doc:meta])* $on:ident, $unchecked:ident, $features:literal, $($detect:tt),+) => {
        $(#[$doc])*
        #[inline(always)]
        pub(crate) fn $on<R, F: FnOnce() -> R>(f: F) -> Result<R, F> {
            if $(std::is_x86_feature_detected!($detect))&&+ {
                // SAFETY: the CPU has every feature the function enables.
                Ok(unsafe { $unchecked(f) })
            } else {
                Err(f)
            }
        }

        #[target_feature(enable = $features)]
        unsafe fn $unchecked<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
    };
}

with_features!(
    /// `f()` compiled with AVX2 and FMA, for the [`F4`] lanes (`Err(f)`: the CPU lacks them).
    avx2, avx2_unchecked, "avx2,fma", "avx2", "fma"
);
with_features!(
    /// `f()` compiled with AVX-512F, AVX-512VL and FMA, for the [`F8`] and [`V4`] lanes
    /// (`Err(f)`: the CPU lacks them).
    avx512, avx512_unchecked, "avx512f,avx512vl,fma", "avx512f", "avx512vl", "fma"
);

/// The [`Real`] operations that every vector type computes the same way: a branch as a
/// per-lane selection of both arms, libm's functions lane by lane (the same bits as
/// `f64`'s, [`Lane::map`]), the fast tanh, exp and pow vectorised (the same bits as
/// `f64`'s, written once over [`Lane`]).
macro_rules! real_common {
    () => {
        #[inline(always)]
        fn choose<const N: usize>(
            c: Self::Cond,
            then: impl FnOnce() -> [Self; N],
            other: impl FnOnce() -> [Self; N],
        ) -> [Self; N] {
            super::choose_lanes(c, then, other)
        }
        #[inline(always)]
        fn tanh(self) -> Self {
            self.map(f64::tanh)
        }
        #[inline(always)]
        fn fast_tanh(self) -> Self {
            crate::fast_tanh::tanh_lanes(self)
        }
        #[inline(always)]
        fn exp(self) -> Self {
            self.map(f64::exp)
        }
        #[inline(always)]
        fn fast_exp(self) -> Self {
            crate::fast_exp::exp_lanes(self)
        }
        #[inline(always)]
        fn sat(self, m: Self) -> Self {
            super::sat_lanes(self, m)
        }
        #[inline(always)]
        fn powf(self, p: Self) -> Self {
            self.zip_map(p, f64::powf)
        }
        #[inline(always)]
        fn fast_powf(self, p: Self) -> Self {
            crate::fast_pow::pow_lanes(self, p)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            self.map(f64::sqrt)
        }
        #[inline(always)]
        fn sign(self) -> Self {
            super::sign_lanes(self)
        }
    };
}

/// Four lanes in an AVX2 register; needs AVX2 and FMA.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F4(__m256d);

/// The lanes' comparison results (all-ones or all-zeros per lane).
#[derive(Clone, Copy)]
pub(crate) struct M4(__m256d);

ops!(F4: _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd, |x| _mm256_xor_pd(
    x,
    _mm256_set1_pd(-0.0)
));

impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        unsafe { M4(_mm256_and_pd(self.0, o.0)) }
    }
}
impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        unsafe { M4(_mm256_or_pd(self.0, o.0)) }
    }
}
impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        unsafe {
            M4(_mm256_xor_pd(
                self.0,
                _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
            ))
        }
    }
}

/// The [`Lane`] impl of a type of four lanes in an AVX2 register (`$t`), its comparisons
/// made by `$cmp` into masks `$m`, its selection `$select`: the arithmetic is the same for
/// [`F4`] (AVX2 masks) and [`V4`] (AVX-512 masks).
macro_rules! lane_256 {
    ($t:ident, $m:ident, $cmp:ident, |$mm:ident, $a:ident, $b:ident| $select:expr) => {
        impl Real for $t {
            type Cond = $m;
            #[inline(always)]
            fn gt(self, o: Self) -> $m {
                unsafe { $m($cmp::<_CMP_GT_OQ>(self.0, o.0)) }
            }
            #[inline(always)]
            fn lt(self, o: Self) -> $m {
                unsafe { $m($cmp::<_CMP_LT_OQ>(self.0, o.0)) }
            }
            #[inline(always)]
            fn le(self, o: Self) -> $m {
                unsafe { $m($cmp::<_CMP_LE_OQ>(self.0, o.0)) }
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                unsafe { $t(_mm256_fmadd_pd(self.0, a.0, b.0)) }
            }
            #[inline(always)]
            fn abs(self) -> Self {
                unsafe { $t(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
            }
            real_common!();
        }

        impl Lane for $t {
            type Mask = $m;
            const LANES: usize = 4;

            #[inline(always)]
            fn splat(v: f64) -> Self {
                unsafe { $t(_mm256_set1_pd(v)) }
            }
            #[inline(always)]
            fn load(v: &[f64]) -> Self {
                assert!(v.len() >= 4);
                unsafe { $t(_mm256_loadu_pd(v.as_ptr())) }
            }
            #[inline(always)]
            fn store(self, out: &mut [f64]) {
                assert!(out.len() >= 4);
                unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                unsafe { $t(_mm256_min_pd(self.0, o.0)) }
            }
            #[inline(always)]
            fn or_sign_of(self, x: Self) -> Self {
                unsafe {
                    $t(_mm256_or_pd(
                        self.0,
                        _mm256_and_pd(x.0, _mm256_set1_pd(-0.0)),
                    ))
                }
            }
            #[inline(always)]
            fn pow2_of_rounded(self) -> Self {
                unsafe {
                    let magic = _mm256_castpd_si256(_mm256_set1_pd(ROUND_MAGIC));
                    let k = _mm256_sub_epi64(_mm256_castpd_si256(self.0), magic);
                    let e = _mm256_add_epi64(k, _mm256_set1_epi64x(1023));
                    $t(_mm256_castsi256_pd(_mm256_slli_epi64::<52>(e)))
                }
            }
            #[inline(always)]
            fn split_exponent(self) -> (Self, Self) {
                unsafe {
                    let b = _mm256_castpd_si256(self.0);
                    let bits = |v: u64| _mm256_set1_epi64x(v as i64);
                    let m =
                        _mm256_or_si256(_mm256_and_si256(b, bits(MANTISSA_BITS)), bits(ONE_BITS));
                    let field = _mm256_and_si256(_mm256_srli_epi64::<52>(b), bits(0x7ff));
                    let e = _mm256_castsi256_pd(_mm256_or_si256(field, bits(TWO_52.to_bits())));
                    let e = _mm256_sub_pd(e, _mm256_set1_pd(TWO_52 + 1023.0));
                    ($t(_mm256_castsi256_pd(m)), $t(e))
                }
            }
            #[inline(always)]
            fn is_nan(self) -> $m {
                unsafe { $m($cmp::<_CMP_UNORD_Q>(self.0, self.0)) }
            }
            #[inline(always)]
            fn select($mm: $m, $a: Self, $b: Self) -> Self {
                unsafe { $t($select) }
            }
        }
    };
}

lane_256!(F4, M4, _mm256_cmp_pd, |m, a, b| _mm256_blendv_pd(
    b.0, a.0, m.0
));

/// Eight lanes in an AVX-512 register; needs AVX-512F (and FMA, which every AVX-512
/// CPU has).
#[derive(Clone, Copy, Debug)]
pub(crate) struct F8(__m512d);

/// One bit per lane.
#[derive(Clone, Copy)]
pub(crate) struct M8(__mmask8);

ops!(F8: _mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd, _mm512_div_pd, |x| _mm512_castsi512_pd(
    _mm512_xor_si512(_mm512_castpd_si512(x), _mm512_set1_epi64(i64::MIN))
));

impl BitAnd for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitand(self, o: M8) -> M8 {
        M8(self.0 & o.0)
    }
}
impl BitOr for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitor(self, o: M8) -> M8 {
        M8(self.0 | o.0)
    }
}
impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(!self.0)
    }
}

impl Real for F8 {
    type Cond = M8;
    #[inline(always)]
    fn gt(self, o: Self) -> M8 {
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M8 {
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn le(self, o: Self) -> M8 {
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        unsafe { F8(_mm512_fmadd_pd(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        unsafe { F8(_mm512_abs_pd(self.0)) }
    }
    real_common!();
}

impl Lane for F8 {
    type Mask = M8;
    const LANES: usize = 8;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { F8(_mm512_set1_pd(v)) }
    }
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        assert!(v.len() >= 8);
        unsafe { F8(_mm512_loadu_pd(v.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        assert!(out.len() >= 8);
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        unsafe { F8(_mm512_min_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn or_sign_of(self, x: Self) -> Self {
        unsafe {
            let sign = _mm512_and_si512(_mm512_castpd_si512(x.0), _mm512_set1_epi64(i64::MIN));
            F8(_mm512_castsi512_pd(_mm512_or_si512(
                _mm512_castpd_si512(self.0),
                sign,
            )))
        }
    }
    #[inline(always)]
    fn pow2_of_rounded(self) -> Self {
        unsafe {
            let magic = _mm512_castpd_si512(_mm512_set1_pd(ROUND_MAGIC));
            let k = _mm512_sub_epi64(_mm512_castpd_si512(self.0), magic);
            let e = _mm512_add_epi64(k, _mm512_set1_epi64(1023));
            F8(_mm512_castsi512_pd(_mm512_slli_epi64::<52>(e)))
        }
    }
    #[inline(always)]
    fn split_exponent(self) -> (Self, Self) {
        unsafe {
            let b = _mm512_castpd_si512(self.0);
            let bits = |v: u64| _mm512_set1_epi64(v as i64);
            let m = _mm512_or_si512(_mm512_and_si512(b, bits(MANTISSA_BITS)), bits(ONE_BITS));
            let field = _mm512_and_si512(_mm512_srli_epi64::<52>(b), bits(0x7ff));
            let e = _mm512_castsi512_pd(_mm512_or_si512(field, bits(TWO_52.to_bits())));
            let e = _mm512_sub_pd(e, _mm512_set1_pd(TWO_52 + 1023.0));
            (F8(_mm512_castsi512_pd(m)), F8(e))
        }
    }
    #[inline(always)]
    fn is_nan(self) -> M8 {
        unsafe { M8(_mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0)) }
    }
    #[inline(always)]
    fn select(m: M8, a: Self, b: Self) -> Self {
        unsafe { F8(_mm512_mask_blend_pd(m.0, b.0, a.0)) }
    }
}

/// Four lanes in an AVX2 register, compared into AVX-512 mask registers; needs
/// AVX-512F and AVX-512VL. On a CPU that executes a 512-bit operation as two 256-bit
/// halves, a register of these should cost half a register of [`F8`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct V4(__m256d);

ops!(V4: _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd, |x| _mm256_xor_pd(
    x,
    _mm256_set1_pd(-0.0)
));

lane_256!(V4, M8, _mm256_cmp_pd_mask, |m, a, b| _mm256_mask_blend_pd(
    m.0, b.0, a.0
));

/// Two lane types side by side (8 lanes from two AVX2 registers, 12 from an AVX-512 and
/// an AVX2 one, …): independent chains, which the CPU overlaps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pair<A, B>(A, B);

macro_rules! pair_op {
    ($tr:ident, $f:ident) => {
        impl<A: Lane, B: Lane> $tr for Pair<A, B> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Pair(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
    };
}
pair_op!(Add, add);
pair_op!(Sub, sub);
pair_op!(Mul, mul);
pair_op!(Div, div);

/// The masks of a [`Pair`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairMask<M, N>(M, N);

impl<M: BitAnd<Output = M>, N: BitAnd<Output = N>> BitAnd for PairMask<M, N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        PairMask(self.0 & o.0, self.1 & o.1)
    }
}
impl<M: BitOr<Output = M>, N: BitOr<Output = N>> BitOr for PairMask<M, N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        PairMask(self.0 | o.0, self.1 | o.1)
    }
}
impl<M: Not<Output = M>, N: Not<Output = N>> Not for PairMask<M, N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        PairMask(!self.0, !self.1)
    }
}

impl<A: Lane, B: Lane> Neg for Pair<A, B> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Pair(-self.0, -self.1)
    }
}

impl<A: Lane, B: Lane> Num for Pair<A, B> {
    #[inline(always)]
    fn of(v: f64) -> Self {
        Pair(A::splat(v), B::splat(v))
    }
}

impl<A: Lane, B: Lane> Real for Pair<A, B> {
    type Cond = PairMask<A::Mask, B::Mask>;
    #[inline(always)]
    fn gt(self, o: Self) -> Self::Cond {
        PairMask(self.0.gt(o.0), self.1.gt(o.1))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Cond {
        PairMask(self.0.lt(o.0), self.1.lt(o.1))
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self::Cond {
        PairMask(self.0.le(o.0), self.1.le(o.1))
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Pair(self.0.mul_add(a.0, b.0), self.1.mul_add(a.1, b.1))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Pair(self.0.abs(), self.1.abs())
    }
    real_common!();
}

impl<A: Lane, B: Lane> Lane for Pair<A, B> {
    type Mask = PairMask<A::Mask, B::Mask>;
    const LANES: usize = A::LANES + B::LANES;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Pair(A::splat(v), B::splat(v))
    }
    #[inline(always)]
    fn load(v: &[f64]) -> Self {
        Pair(A::load(v), B::load(&v[A::LANES..]))
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        self.0.store(out);
        self.1.store(&mut out[A::LANES..]);
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Pair(self.0.min(o.0), self.1.min(o.1))
    }
    #[inline(always)]
    fn or_sign_of(self, x: Self) -> Self {
        Pair(self.0.or_sign_of(x.0), self.1.or_sign_of(x.1))
    }
    #[inline(always)]
    fn pow2_of_rounded(self) -> Self {
        Pair(self.0.pow2_of_rounded(), self.1.pow2_of_rounded())
    }
    #[inline(always)]
    fn split_exponent(self) -> (Self, Self) {
        let ((m0, e0), (m1, e1)) = (self.0.split_exponent(), self.1.split_exponent());
        (Pair(m0, m1), Pair(e0, e1))
    }
    #[inline(always)]
    fn is_nan(self) -> Self::Mask {
        PairMask(self.0.is_nan(), self.1.is_nan())
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Pair(A::select(m.0, a.0, b.0), B::select(m.1, a.1, b.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Awkward values: signed zeros, subnormals, infinities, NaN, near-ties, big and small.
    fn values() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            -f64::MIN_POSITIVE,
            1.0,
            -1.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e300,
            -1e-300,
            ROUND_MAGIC + 3.0,
            ROUND_MAGIC - 7.0,
            0.1,
            2.5,
            -3.75,
        ];
        let mut s = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..48 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            v.push(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 60.0);
        }
        v
    }

    /// The f64 operation a lane operation is checked against.
    type Scalar3 = fn(f64, f64, f64) -> f64;

    use crate::numeric::accuracy::same_bits as same;

    /// Every operation of lane type `T` equals the f64 operation, lane by lane, bit for bit.
    fn check<T: Lane>() {
        let v = values();
        let n = T::LANES;
        for i in 0..v.len() - 2 * n {
            let (a, b, c) = (&v[i..i + n], &v[i + 1..i + 1 + n], &v[i + 2..i + 2 + n]);
            let (va, vb, vc) = (T::load(a), T::load(b), T::load(c));
            let lanes = |x: T| {
                let mut o = vec![0.0; n];
                x.store(&mut o);
                o
            };
            let ops: [(&str, T, Scalar3); 28] = [
                ("add", va + vb, |a, b, _| a + b),
                ("sub", va - vb, |a, b, _| a - b),
                ("mul", va * vb, |a, b, _| a * b),
                ("div", va / vb, |a, b, _| a / b),
                ("mul_add", va.mul_add(vb, vc), |a, b, c| a.mul_add(b, c)),
                ("abs", va.abs(), |a, _, _| a.abs()),
                ("min", va.min(vb), |a, b, _| Lane::min(a, b)),
                ("or_sign_of", va.abs().or_sign_of(vb), |a, b, _| {
                    a.abs().or_sign_of(b)
                }),
                ("select lt", T::select(va.lt(vb), va, vc), |a, b, c| {
                    if a < b {
                        a
                    } else {
                        c
                    }
                }),
                (
                    "select gt|nan",
                    T::select(va.gt(vb) | vc.is_nan() & !va.is_nan(), vb, vc),
                    |a, b, c| {
                        if a > b || (c.is_nan() && !a.is_nan()) {
                            b
                        } else {
                            c
                        }
                    },
                ),
                // the rest of `Real`, as a model calls it
                ("neg", -va, |a, _, _| -a),
                ("of", T::of(0.1), |_, _, _| 0.1),
                (
                    "choose le",
                    {
                        let [x, y] = T::choose(va.le(vb), || [va, vb], || [vc, va * vb]);
                        x - y
                    },
                    |a, b, c| if a <= b { a - b } else { c - a * b },
                ),
                ("pick", T::pick(va.lt(vb), || va.abs(), || vb), |a, b, _| {
                    if a < b {
                        a.abs()
                    } else {
                        b
                    }
                }),
                ("sign", va.sign(), |a, _, _| Real::sign(a)),
                ("sat", va.sat(T::of(2.5)), |a, _, _| Real::sat(a, 2.5)),
                ("fal", va.fal(T::of(0.5), T::of(0.1)), |a, _, _| {
                    Real::fal(a, 0.5, 0.1)
                }),
                (
                    "fhan",
                    T::fhan(va, vb, T::of(30.0), T::of(0.01)),
                    |a, b, _| Real::fhan(a, b, 30.0, 0.01),
                ),
                ("tanh", va.tanh(), |a, _, _| a.tanh()),
                ("fast_tanh", va.fast_tanh(), |a, _, _| Real::fast_tanh(a)),
                ("exp", va.exp(), |a, _, _| a.exp()),
                ("fast_exp", va.fast_exp(), |a, _, _| Real::fast_exp(a)),
                ("powf", va.abs().powf(vb), |a, b, _| a.abs().powf(b)),
                ("fast_powf", va.abs().fast_powf(vb), |a, b, _| {
                    Real::fast_powf(a.abs(), b)
                }),
                ("log_lanes", crate::fast_log::log_lanes(va), |a, _, _| {
                    crate::fast_log::ln(a)
                }),
                ("split_exponent m", va.split_exponent().0, |a, _, _| {
                    a.split_exponent().0
                }),
                ("split_exponent e", va.split_exponent().1, |a, _, _| {
                    a.split_exponent().1
                }),
                ("sqrt", va.sqrt(), |a, _, _| a.sqrt()),
            ];
            for (name, got, want) in ops {
                for (k, g) in lanes(got).into_iter().enumerate() {
                    let w = want(a[k], b[k], c[k]);
                    assert!(
                        same(g, w),
                        "{name}({}, {}, {}) = {g}, want {w}",
                        a[k],
                        b[k],
                        c[k]
                    );
                }
            }
            // 2^k from k + ROUND_MAGIC, for the exponents the tanh uses
            let ks: Vec<f64> = (0..n).map(|k| ((i * 7 + k * 13) % 60) as f64).collect();
            let r = lanes(
                T::load(&ks.iter().map(|k| k + ROUND_MAGIC).collect::<Vec<_>>()).pow2_of_rounded(),
            );
            for (k, g) in ks.iter().zip(r) {
                assert_eq!(g, 2f64.powi(*k as i32));
            }
        }
    }

    /// The vectorised exp, ln and pow of lane type `T` equal f64's, lane by lane, bit for
    /// bit, over their whole ranges: exp over [−750, 720] (subnormal results, overflow),
    /// ln and pow over every binade of x (bit patterns, subnormals included) with p in
    /// [−20, 20], and the special values.
    fn check_math<T: Lane>() {
        let n = T::LANES;
        let mut s = 0x5851_f42d_4c95_7f2du64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let special = [
            0.0,
            -0.0,
            1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -2.0,
        ];
        let mut v = vec![0.0; crate::lanes::MAX_LANES];
        let mut w = vec![0.0; crate::lanes::MAX_LANES];
        for i in 0..4000 {
            for k in 0..n {
                let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
                v[k] = match (i + k) % 8 {
                    0 => special[(i / 8 + k) % special.len()],
                    1..=3 => -750.0 + 1470.0 * u,
                    _ => f64::from_bits(next() % f64::INFINITY.to_bits()),
                };
                w[k] = match (i + 2 * k) % 9 {
                    0 => special[(i / 9 + k) % special.len()],
                    _ => 40.0 * u - 20.0,
                };
            }
            let (x, p) = (T::load(&v), T::load(&w));
            let results = [
                (
                    "fast_exp",
                    x.fast_exp(),
                    v.iter().map(|&a| Real::fast_exp(a)).collect::<Vec<_>>(),
                ),
                (
                    "ln",
                    crate::fast_log::log_lanes(x),
                    v.iter().map(|&a| crate::fast_log::ln(a)).collect(),
                ),
                (
                    "fast_powf",
                    x.fast_powf(p),
                    v.iter()
                        .zip(&w)
                        .map(|(&a, &b)| Real::fast_powf(a, b))
                        .collect(),
                ),
            ];
            for (name, got, want) in results {
                let mut g = vec![0.0; crate::lanes::MAX_LANES];
                got.store(&mut g);
                for k in 0..n {
                    assert!(
                        same(g[k], want[k]),
                        "{name}({:e}, {:e}) = {:e} in a lane, {:e} in f64",
                        v[k],
                        w[k],
                        g[k],
                        want[k]
                    );
                }
            }
        }
    }

    #[test]
    fn vector_lanes_compute_what_f64_computes() {
        check::<f64>();
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            check::<F4>();
            check_math::<F4>();
            check::<Pair<F4, F4>>();
            check_math::<Pair<F4, F4>>();
        } else {
            eprintln!("NOTE: this CPU lacks AVX2+FMA: the F4 lanes are not checked");
        }
        if std::is_x86_feature_detected!("avx512f") {
            check::<F8>();
            check_math::<F8>();
            check::<Pair<Pair<F8, F8>, F8>>();
            check_math::<Pair<Pair<F8, F8>, F8>>();
            check::<Pair<F8, F4>>();
        } else {
            eprintln!("NOTE: this CPU lacks AVX-512F: the F8 lanes are not checked");
        }
        // V4 needs AVX2 and FMA too, which `Simd::Avx512` checks with VL
        if crate::batch::Simd::Avx512.resolve() == crate::batch::Simd::Avx512 {
            check::<V4>();
            check_math::<V4>();
            check::<Pair<Pair<F8, F8>, V4>>();
        } else {
            eprintln!("NOTE: this CPU lacks AVX-512VL: the V4 lanes are not checked");
        }
    }
}
