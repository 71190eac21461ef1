//! The SOND stepped in lockstep: several candidates, one input, RK4.

use crate::differentiator::sond::SondConstants;
use crate::error::SimError;
use crate::input::InputGrid;
use crate::integrate::{Scheme, RK4};
use crate::lanes::Lane;
use crate::metrics::{Accumulator, MetricWindow, Metrics};
use crate::run::DIVERGENCE_LIMIT;
use crate::{Method, Sond};

/// The vector instructions a batch runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// The best the CPU has (detected at run time).
    Auto,
    /// AVX-512F and AVX-512VL: 8 lanes per register, or 4 with AVX-512's masks (x86-64).
    /// A CPU with AVX-512F but without VL runs the AVX2 kernels.
    Avx512,
    /// AVX2 with FMA: 4 lanes per register (x86-64).
    Avx2,
    /// None: the candidates one by one through the scalar path.
    Scalar,
}

impl Simd {
    /// What `self` resolves to on this CPU (a set the CPU lacks falls back to the next).
    pub fn resolve(self) -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 =
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
            let avx512 = avx2
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl");
            match self {
                Simd::Auto | Simd::Avx512 if avx512 => return Simd::Avx512,
                Simd::Auto | Simd::Avx512 | Simd::Avx2 if avx2 => return Simd::Avx2,
                _ => {}
            }
        }
        Simd::Scalar
    }

    /// The lane counts of its kernels, narrowest first. The widest is the one with the
    /// most evaluations per second (measured by `cargo bench --bench speed` on an AMD EPYC,
    /// best of 5 rounds, over seven runs: AVX-512 1.3–1.6× faster at 24 lanes, three
    /// registers, than at 8, and 1.08–1.11× faster than at 16; AVX2 no faster at 12 or 16
    /// lanes than at 8, two registers).
    ///
    /// AVX-512's 12 and 20 are one or two registers of 8 and one of 4 (`V4`), so that a
    /// piece of 20 (half a swarm of 40 on two threads) is not padded to 24. This EPYC
    /// executes a 512-bit operation as two 256-bit halves (an FMA or a division on 8 lanes
    /// takes 1.9–2.0× as long as on 4), so a register of 4 should cost half a register of
    /// 8. Measured there it does in some runs and builds, not in others: 116–146 µs per
    /// call at 20 lanes against 132–147 µs at 24, over seven runs.
    pub fn widths(self) -> &'static [usize] {
        match self.resolve() {
            Simd::Avx512 => &[4, 8, 12, 16, 20, 24],
            Simd::Avx2 => &[4, 8],
            _ => &[1],
        }
    }

    /// The lane count of its widest kernel.
    pub fn widest(self) -> usize {
        *self.widths().last().expect("every set has a kernel")
    }
}

/// Evaluate SONDs on an RK4 grid; the result `i` belongs to `sonds[i]`. Per lane, the same
/// operations in the same order as `run::evaluate` (the SOND's `deriv`, RK4's stages, the
/// indices' sums): the results are bit-identical to the scalar path's.
///
/// The candidates go in pieces through the widest kernel the CPU has (AVX-512: 24 lanes,
/// three registers of 8; AVX2: 8 lanes, two registers of 4), a remainder through the
/// narrowest that holds it; elsewhere one by one through the scalar path.
///
/// # Panics
/// If the grid is not an RK4 grid (callers fall back to the scalar path otherwise).
pub fn sond_batch(
    sonds: &[Sond],
    grid: &InputGrid,
    window: MetricWindow,
) -> Vec<Result<Metrics, SimError>> {
    sond_batch_with(sonds, grid, window, Simd::Auto, usize::MAX)
}

/// [`sond_batch`] on `simd`'s kernels, in pieces of at most `widest` lanes, each piece
/// padded to the narrowest kernel that holds it with copies of its first candidate (lanes
/// are independent, so the padding changes no other lane's result). For measuring and
/// testing the kernels; the results are the same for every choice.
pub fn sond_batch_with(
    sonds: &[Sond],
    grid: &InputGrid,
    window: MetricWindow,
    simd: Simd,
    widest: usize,
) -> Vec<Result<Metrics, SimError>> {
    assert_eq!(
        grid.scheme(),
        Scheme::Rk4,
        "the batch path integrates by RK4 only"
    );
    match simd.resolve() {
        #[cfg(target_arch = "x86_64")]
        isa @ (Simd::Avx512 | Simd::Avx2) => x86::batch(sonds, grid, window, isa, widest),
        _ => sonds
            .iter()
            .map(|s| Method::Sond(*s).evaluate(grid, window))
            .collect(),
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use crate::lanes::x86::{avx2, avx512, Pair, F4, F8, V4};

    type F16 = Pair<F8, F8>;
    type F24 = Pair<F16, F8>;
    type F12 = Pair<F8, V4>;
    type F20 = Pair<F16, V4>;
    type A8 = Pair<F4, F4>;

    pub(super) fn batch(
        sonds: &[Sond],
        grid: &InputGrid,
        w: MetricWindow,
        isa: Simd,
        widest: usize,
    ) -> Vec<Result<Metrics, SimError>> {
        let widths = isa.widths();
        let widest = widths
            .iter()
            .copied()
            .filter(|&n| n <= widest)
            .max()
            .unwrap_or(widths[0]);
        let mut out = Vec::with_capacity(sonds.len());
        for piece in sonds.chunks(widest) {
            let width = widths
                .iter()
                .copied()
                .find(|&n| n >= piece.len())
                .unwrap_or(widest);
            let mut lanes = [piece[0]; WIDEST];
            lanes[..piece.len()].copy_from_slice(piece);
            let l = &lanes[..width];
            // each kernel compiled with its lanes' features (a CPU without them, which
            // `Simd::resolve` has ruled out, would get the scalar path)
            let r = match (isa, width) {
                (_, 4) => avx2(call::<F4>(l, grid, w)).ok(),
                (Simd::Avx512, 8) => avx512(call::<F8>(l, grid, w)).ok(),
                (Simd::Avx512, 12) => avx512(call::<F12>(l, grid, w)).ok(),
                (Simd::Avx512, 16) => avx512(call::<F16>(l, grid, w)).ok(),
                (Simd::Avx512, 20) => avx512(call::<F20>(l, grid, w)).ok(),
                (Simd::Avx512, _) => avx512(call::<F24>(l, grid, w)).ok(),
                _ => avx2(call::<A8>(l, grid, w)).ok(),
            };
            match r {
                // a kernel fills its `width ≥ piece.len()` lanes
                Some(r) => out.extend(
                    r.into_iter()
                        .take(piece.len())
                        .map(|m| m.expect("a kernel fills each of its lanes")),
                ),
                None => out.extend(piece.iter().map(|s| Method::Sond(*s).evaluate(grid, w))),
            }
        }
        out
    }
}

/// The kernel on lanes `T` as a closure, for [`crate::lanes::x86`]'s feature switches to
/// compile it with their features.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn call<'a, T: Lane>(
    s: &'a [Sond],
    grid: &'a InputGrid,
    w: MetricWindow,
) -> impl FnOnce() -> Lanes + 'a {
    #[inline(always)]
    move || kernel::<T>(s, grid, w)
}

/// One kernel call's results: the first `T::LANES` are the lanes', the rest `None`.
type Lanes = [Option<Result<Metrics, SimError>>; WIDEST];

/// The widest kernel.
const WIDEST: usize = 24;

/// `T::LANES` SONDs (`s.len()`) over the grid, lane `i` computing exactly what
/// `run::evaluate` computes for `s[i]`.
#[inline(always)]
fn kernel<T: Lane>(s: &[Sond], grid: &InputGrid, w: MetricWindow) -> Lanes {
    debug_assert!(s.len() == T::LANES && T::LANES <= WIDEST);
    let k = SondConstants::<T>::gather(&std::array::from_fn::<_, WIDEST, _>(|i| {
        s[i.min(s.len() - 1)].constants()
    }));
    let scale = T::load(&std::array::from_fn::<_, WIDEST, _>(|i| {
        s[i.min(s.len() - 1)].scale()
    }));
    let c = T::splat;
    let h = grid.step();
    let hv = c(h);
    let mut x = [c(0.0); 2];
    // the indices, as the scalar run accumulates them (one accumulator, lane by lane)
    let mut acc = Accumulator::<T>::new(w, h);
    let mut diverged = c(f64::NAN); // NaN = not diverged
    let limit = c(DIVERGENCE_LIMIT);
    for step in 0..grid.steps() {
        let t = grid.time(step);
        let estimate = scale * x[1];
        acc.push_sample(
            t,
            c(grid.truth(step)) - estimate,
            c(grid.measured(step)),
            estimate,
        );
        // the one stepper, on the SOND's ODE over lanes (every call `inline(always)`
        // down to the lane operations, so all of it is compiled with the kernel's SIMD
        // features)
        x = RK4.step(&k, c(t), &x, hv, grid.stage_inputs(step));
        // `!(|x| < L)` is also true for NaN
        let bad = !(x[0].abs().lt(limit) & x[1].abs().lt(limit)) & diverged.is_nan();
        diverged = T::select(bad, c(grid.time(step + 1)), diverged);
    }
    let mut at = [0.0; WIDEST];
    diverged.store(&mut at);
    let mut out: Lanes = std::array::from_fn(|_| None);
    acc.finish_lanes(|i, m| {
        out[i] = Some(if at[i].is_nan() {
            Ok(m)
        } else {
            Err(SimError::Diverged {
                what: "SOND",
                t: at[i],
                limit: DIVERGENCE_LIMIT,
            })
        })
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::Noise;
    use crate::signal::Signal;
    use crate::{Method, SondParams};

    fn grid() -> InputGrid {
        let signal = Signal::Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
        };
        let noise = [Noise::Tone {
            amplitude: 0.001,
            frequency: 10.0,
            phase: 0.0,
        }];
        InputGrid::sample(
            &signal,
            &crate::measurement::Measurement::new(&noise, 1, 2.0, None),
            Scheme::Rk4,
            0.002,
            1000,
        )
    }

    fn window() -> MetricWindow {
        MetricWindow {
            start: 0.0,
            end: 2.0,
            settle_time: 0.5,
            arrival_band: 0.05,
        }
    }

    /// 27 candidates (full and padded pieces of every kernel) around Table I, the last ones
    /// beyond RK4's linear stability at this step (bounded by the tanh, chaotic, so any
    /// difference in the arithmetic would show): bit-identical to the scalar path.
    #[test]
    fn batch_equals_the_scalar_path_bit_for_bit() {
        let p = SondParams::PAPER;
        let sonds: Vec<Sond> = (0..27)
            .map(|i| {
                let f = 1.0 + 0.07 * (i as f64 - 5.0);
                Sond::new(SondParams {
                    rho: p.rho * f,
                    c: p.c / f,
                    b: p.b * (1.0 + 0.01 * i as f64),
                    ..p
                })
                .unwrap()
            })
            .collect();
        let g = grid();
        // every kernel of every instruction set the CPU has (27 candidates: full pieces
        // and a padded remainder for each width)
        let mut paths = vec![];
        for simd in [Simd::Avx512, Simd::Avx2, Simd::Scalar] {
            if simd.resolve() != simd {
                eprintln!(
                    "NOTE: this CPU lacks {simd:?}: its kernels are not compared here (they \
                     fall back to {:?})",
                    simd.resolve()
                );
            }
            for &widest in simd.widths() {
                let b = sond_batch_with(&sonds, &g, window(), simd, widest);
                paths.push((format!("{:?} ≤ {widest}", simd.resolve()), b));
            }
        }
        for (path, batch) in paths {
            assert_eq!(batch.len(), sonds.len());
            for (s, b) in sonds.iter().zip(batch) {
                let scalar = Method::Sond(*s).evaluate(&g, window());
                assert_eq!(scalar, b, "{path}: {:?}", s.params());
            }
        }
    }

    #[test]
    fn a_diverging_lane_is_reported_and_the_others_are_not() {
        let p = SondParams::PAPER;
        // ρ = 2000: h·ρ = 4, so even the linear damping term −ρ·x2 is outside RK4's
        // stability interval (−2.79, 0)
        let bad = Sond::new(SondParams { rho: 2000.0, ..p }).unwrap();
        let good = Sond::new(p).unwrap();
        let r = sond_batch(&[good, bad, good], &grid(), window());
        assert!(r[0].is_ok() && r[2].is_ok());
        let scalar = Method::Sond(bad).evaluate(&grid(), window()).unwrap_err();
        assert_eq!(r[1].clone().unwrap_err(), scalar);
    }
}
