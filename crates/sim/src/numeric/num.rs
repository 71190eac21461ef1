//! The one number type every model and every integrator is written in, [`Real`], over
//! `f64` (the simulation), `f32` (the single-precision sampled path of `sond eval --f32`),
//! SIMD lanes of `f64` (the batch path, [`crate::lanes::Lane`]) and the code generators'
//! tracing number (`sond export`). A model written over [`Real`] is one definition for
//! all of them; each operation is the same IEEE operation on each type, so a lane
//! computes what the scalar code computes, bit for bit, and a trace prints what it
//! computes. [`Num`] is the part an integrator needs (arithmetic and constants).

use std::ops::{Add, Div, Mul, Neg, Sub};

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

impl Num for f64 {
    #[inline(always)]
    fn of(v: f64) -> Self {
        v
    }
}

/// The operations a model is written in, once for every number that runs or prints it:
/// `f32` and `f64` (the simulation and the sampled paths), SIMD lanes of `f64` (the batch
/// path, [`crate::lanes::Lane`]) and the code generators' tracing number (`sond export`),
/// which records each operation in order instead of computing it. So a model's branches
/// are values too: a comparison gives a [`Real::Cond`] and [`Real::choose`] takes both
/// arms as closures, of which `f32` and `f64` evaluate only the one taken (the same
/// operations, bit for bit, as an `if`), a vector of lanes evaluates both and selects
/// lane by lane, and a tracer records both as the two arms of one `if`.
pub trait Real: Num + Neg<Output = Self> + std::fmt::Debug {
    /// The truth value of a comparison (`bool` for `f32` and `f64`).
    type Cond: Copy;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Cond;
    /// `self < o`.
    fn lt(self, o: Self) -> Self::Cond;
    /// `self ≤ o`.
    fn le(self, o: Self) -> Self::Cond;
    /// `c ? then() : other()`, for `N` values that share the condition.
    fn choose<const N: usize>(
        c: Self::Cond,
        then: impl FnOnce() -> [Self; N],
        other: impl FnOnce() -> [Self; N],
    ) -> [Self; N];
    /// `c ? then() : other()` for one value.
    #[inline(always)]
    fn pick(c: Self::Cond, then: impl FnOnce() -> Self, other: impl FnOnce() -> Self) -> Self {
        let [v] = Self::choose(c, || [then()], || [other()]);
        v
    }
    /// The value, named `name` in generated code (a no-op for a number that computes).
    #[inline(always)]
    fn named(self, _name: &'static str) -> Self {
        self
    }
    /// Hyperbolic tangent, the platform's libm `tanh`/`tanhf`.
    fn tanh(self) -> Self;
    /// Hyperbolic tangent as the SOND and the INLSEF compute it: in f64 the simulation's own
    /// [`crate::fast_tanh::tanh`] (within 8 ulp of libm's, bit for bit with its SIMD
    /// lanes), in f32 the platform's `tanhf`. Exported code calls the platform's `tanh`.
    fn fast_tanh(self) -> Self;
    /// `e^self` (the platform's libm `exp`/`expf`).
    fn exp(self) -> Self;
    /// `e^self` as a batch kernel can compute it: in f64 the simulation's own
    /// [`crate::fast_exp::exp`] (within 1 ulp of libm's, bit for bit with its SIMD lanes),
    /// in f32 the platform's `expf`. Exported code calls the platform's `exp`.
    fn fast_exp(self) -> Self;
    /// `self` limited to `[−m, m]` (`m > 0`): an actuator's saturation.
    fn sat(self, m: Self) -> Self;
    /// Han's `fal(self, α, δ)` ([`crate::nonlinear::fal`]); a code generator may print it
    /// as a call of its own helper.
    #[inline]
    fn fal(self, alpha: Self, delta: Self) -> Self {
        crate::nonlinear::fal_body(self, alpha, delta)
    }
    /// Han's `fhan(x1, x2, r, h0)` ([`crate::nonlinear::fhan`]); a code generator may
    /// print it as a call of its own helper.
    #[inline]
    fn fhan(x1: Self, x2: Self, r: Self, h0: Self) -> Self {
        crate::nonlinear::fhan_body(x1, x2, r, h0)
    }
    /// `self^p` (the platform's libm `pow`/`powf`).
    fn powf(self, p: Self) -> Self;
    /// `self^p` for `self ≥ 0` as a batch kernel can compute it: in f64 the simulation's
    /// own [`crate::fast_pow::pow`] (within 1 ulp of libm's for |p| ≤ 16, bit for bit
    /// with its SIMD lanes; NaN for a negative `self`), in f32 the platform's `powf`.
    /// Exported code calls the platform's `pow`.
    fn fast_powf(self, p: Self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self·a + b`: in f64 rounded once, as `Sond::deriv` computes it (the platform's
    /// `fma` where the CPU has none); in f32 rounded twice, as the exported float C
    /// writes it (`a*b + c`; a float target that contracts it to an FMA differs by
    /// float rounding, which `sond eval --f32` shows the size of).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Square root (correctly rounded).
    fn sqrt(self) -> Self;
    /// `sign(self)` with `sign(0) = 0` (unlike `f64::signum`, which gives ±1 at ±0); a
    /// NaN gives 0.
    fn sign(self) -> Self;
    /// `sig(self, p) = |self|^p·sign(self)` (methods.md's notation).
    #[inline]
    fn sig(self, p: Self) -> Self {
        self.sign() * self.abs().powf(p)
    }
    /// `sig(self, p)` through [`Real::fast_powf`]: what the ADRC blocks compute (in f64
    /// and in lanes the simulation's own pow, bit for bit the same; in f32 the platform's
    /// `powf`). A code generator prints it as `sig` (the platform's `pow`), as [`Real::sig`].
    #[inline(always)]
    fn fast_sig(self, p: Self) -> Self {
        self.sign() * self.abs().fast_powf(p)
    }
}

/// A number that computes (`f32`, `f64`): comparisons are `bool`s, and a value can be
/// read back as an `f64`.
pub trait Float: Real<Cond = bool> + PartialOrd {
    /// As an `f64` (exact).
    fn to_f64(self) -> f64;
}

macro_rules! real {
    ($t:ty, $fast_tanh:path, $fast_exp:path, $fast_powf:path, $mul_add:expr) => {
        impl Real for $t {
            type Cond = bool;
            #[inline(always)]
            fn gt(self, o: Self) -> bool {
                self > o
            }
            #[inline(always)]
            fn lt(self, o: Self) -> bool {
                self < o
            }
            #[inline(always)]
            fn le(self, o: Self) -> bool {
                self <= o
            }
            #[inline(always)]
            fn choose<const N: usize>(
                c: bool,
                then: impl FnOnce() -> [Self; N],
                other: impl FnOnce() -> [Self; N],
            ) -> [Self; N] {
                if c {
                    then()
                } else {
                    other()
                }
            }
            #[inline]
            fn tanh(self) -> Self {
                <$t>::tanh(self)
            }
            #[inline]
            fn fast_tanh(self) -> Self {
                $fast_tanh(self)
            }
            #[inline]
            fn exp(self) -> Self {
                <$t>::exp(self)
            }
            #[inline(always)]
            fn fast_exp(self) -> Self {
                $fast_exp(self)
            }
            #[inline]
            fn sat(self, m: Self) -> Self {
                self.clamp(-m, m)
            }
            #[inline]
            fn powf(self, p: Self) -> Self {
                <$t>::powf(self, p)
            }
            #[inline(always)]
            fn fast_powf(self, p: Self) -> Self {
                $fast_powf(self, p)
            }
            #[inline]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $mul_add(self, a, b)
            }
            #[inline]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline]
            fn sign(self) -> Self {
                if self > 0.0 {
                    1.0
                } else if self < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }

        impl Float for $t {
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    };
}
real!(
    f32,
    f32::tanh,
    f32::exp,
    f32::powf,
    |x: f32, a: f32, b: f32| x * a + b
);
real!(
    f64,
    crate::fast_tanh::tanh,
    crate::fast_exp::exp,
    crate::fast_pow::pow,
    f64::mul_add
);
