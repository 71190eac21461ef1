//! The vectorised functions ([`crate::fast_exp`], [`crate::fast_log`],
//! [`crate::fast_pow`]) applied over a slice in lockstep lanes, on the vector
//! instructions a [`Simd`] names: their speed in a kernel's setting (`cargo bench --bench
//! math`), and the bits of every lane type against the scalar function's.

use super::Simd;
use crate::lanes::Lane;

/// A function of one argument, computed lane by lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MathFn {
    /// [`Real::fast_exp`](crate::num::Real::fast_exp).
    Exp,
    /// [`crate::fast_log::log_lanes`].
    Ln,
    /// [`Real::fast_powf`](crate::num::Real::fast_powf) to this power.
    Pow(f64),
}

impl MathFn {
    /// The function of `x` on lanes `T`.
    #[inline(always)]
    fn of<T: Lane>(self, x: T) -> T {
        match self {
            MathFn::Exp => x.fast_exp(),
            MathFn::Ln => crate::fast_log::log_lanes(x),
            MathFn::Pow(p) => x.fast_powf(T::splat(p)),
        }
    }

    /// `xs[i] ← f(xs[i])`, on the widest lanes of `simd` (or the narrowest of its widths
    /// at least `lanes`; `lanes = 1`: one `f64` at a time, compiled with `simd`'s
    /// features, FMA included, as `run_fma` runs a scalar model — a loop the compiler may
    /// vectorise itself). Every choice gives the bits of the scalar function
    /// ([`crate::fast_exp::exp`], [`crate::fast_log::ln`], [`crate::fast_pow::pow`]).
    pub fn apply(self, xs: &mut [f64], simd: Simd, lanes: usize) {
        match simd.resolve() {
            #[cfg(target_arch = "x86_64")]
            isa @ (Simd::Avx512 | Simd::Avx2) => x86::apply(self, xs, isa, lanes),
            _ => over::<f64>(self, xs),
        }
    }
}

/// `xs[i] ← f(xs[i])` on lanes `T`, the remainder one `f64` at a time.
#[inline(always)]
fn over<T: Lane>(f: MathFn, xs: &mut [f64]) {
    let mut chunks = xs.chunks_exact_mut(T::LANES);
    for c in &mut chunks {
        f.of(T::load(c)).store(c);
    }
    for x in chunks.into_remainder() {
        *x = f.of(*x);
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use crate::lanes::x86::{avx2, avx512, Pair, F4, F8};

    pub(super) fn apply(f: MathFn, xs: &mut [f64], isa: Simd, lanes: usize) {
        let done = match (isa, lanes) {
            (_, 1) => avx2(call::<f64>(f, xs)).is_ok(),
            (_, 2..=4) => avx2(call::<F4>(f, xs)).is_ok(),
            (Simd::Avx512, 5..=8) => avx512(call::<F8>(f, xs)).is_ok(),
            (Simd::Avx512, 9..=16) => avx512(call::<Pair<F8, F8>>(f, xs)).is_ok(),
            (Simd::Avx512, _) => avx512(call::<Pair<Pair<F8, F8>, F8>>(f, xs)).is_ok(),
            _ => avx2(call::<Pair<F4, F4>>(f, xs)).is_ok(),
        };
        // `Simd::resolve` has checked the CPU; without the features, the plain scalar path
        if !done {
            over::<f64>(f, xs);
        }
    }

    /// [`over`] on lanes `T` as a closure that is inlined into the feature switch, and so
    /// compiled with its features (as the SOND kernel's `call`).
    #[inline(always)]
    fn call<T: Lane>(f: MathFn, xs: &mut [f64]) -> impl FnOnce() + '_ {
        #[inline(always)]
        move || over::<T>(f, xs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every set of instructions and width computes the scalar function's bits, the
    /// remainder of a slice that is no multiple of the lanes included.
    #[test]
    fn every_width_computes_the_scalar_bits() {
        let xs: Vec<f64> = (0..1001)
            .map(|i| match i % 5 {
                0 => (i as f64 - 500.0) * 1.49,
                1 => 1e-310 * i as f64,
                2 => f64::from_bits(0x3ff0_0000_0000_0000 + (i as u64) * 0x1_0000_0001),
                3 => [0.0, f64::INFINITY, f64::NAN, -1.0, 1.0][i / 5 % 5],
                _ => i as f64 * 1e280,
            })
            .collect();
        type Scalar = fn(f64) -> f64;
        let scalar: [(MathFn, Scalar); 4] = [
            (MathFn::Exp, crate::fast_exp::exp),
            (MathFn::Ln, crate::fast_log::ln),
            (MathFn::Pow(0.594), |x| crate::fast_pow::pow(x, 0.594)),
            (MathFn::Pow(-5.6162), |x| crate::fast_pow::pow(x, -5.6162)),
        ];
        for (f, want) in scalar {
            for simd in [Simd::Scalar, Simd::Avx2, Simd::Avx512] {
                for lanes in [1, 4, 8, 16, 24] {
                    let mut got = xs.clone();
                    f.apply(&mut got, simd, lanes);
                    for (x, g) in xs.iter().zip(&got) {
                        let w = want(*x);
                        assert!(
                            crate::numeric::accuracy::same_bits(*g, w),
                            "{f:?} on {simd:?} × {lanes} at {x:e}: {g:e}, scalar {w:e}"
                        );
                    }
                }
            }
        }
    }
}
