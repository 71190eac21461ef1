//! The SOND stepped in lockstep: several candidates, one input, RK4.

use crate::differentiator::sond::LaneConstants;
use crate::error::SimError;
use crate::input::InputGrid;
use crate::integrate::{Scheme, RK4};
use crate::lanes::Lane;
use crate::metrics::{MetricWindow, Metrics};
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
#[allow(unsafe_code)] // the kernels' target_feature dispatch
mod x86 {
    use super::*;
    use crate::lanes::x86::{Pair, F4, F8, V4};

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
            let mut lanes = [piece[0]; MAX_LANES];
            lanes[..piece.len()].copy_from_slice(piece);
            let l = &lanes[..width];
            // SAFETY: `Simd::resolve` checked the CPU for each kernel's features.
            let r = unsafe {
                match (isa, width) {
                    (_, 4) => on_avx2::<F4>(l, grid, w),
                    (Simd::Avx512, 8) => on_avx512::<F8>(l, grid, w),
                    (Simd::Avx512, 12) => on_avx512::<F12>(l, grid, w),
                    (Simd::Avx512, 16) => on_avx512::<F16>(l, grid, w),
                    (Simd::Avx512, 20) => on_avx512::<F20>(l, grid, w),
                    (Simd::Avx512, _) => on_avx512::<F24>(l, grid, w),
                    _ => on_avx2::<A8>(l, grid, w),
                }
            };
            out.extend(r.into_iter().take(piece.len()));
        }
        out
    }

    #[target_feature(enable = "avx2,fma")]
    unsafe fn on_avx2<T: Lane>(s: &[Sond], grid: &InputGrid, w: MetricWindow) -> Lanes {
        kernel::<T>(s, grid, w)
    }

    #[target_feature(enable = "avx512f,avx512vl,fma")]
    unsafe fn on_avx512<T: Lane>(s: &[Sond], grid: &InputGrid, w: MetricWindow) -> Lanes {
        kernel::<T>(s, grid, w)
    }
}

/// One kernel call's results (the first `T::LANES` are the lanes').
type Lanes = [Result<Metrics, SimError>; MAX_LANES];

/// The widest kernel.
const MAX_LANES: usize = 24;

/// `T::LANES` SONDs (`s.len()`) over the grid, lane `i` computing exactly what
/// `run::evaluate` computes for `s[i]`.
#[inline(always)]
fn kernel<T: Lane>(s: &[Sond], grid: &InputGrid, w: MetricWindow) -> Lanes {
    debug_assert!(s.len() == T::LANES && T::LANES <= MAX_LANES);
    let k = LaneConstants::<T>::gather(&std::array::from_fn::<_, MAX_LANES, _>(|i| {
        s[i.min(s.len() - 1)].constants()
    }));
    let scale = T::load(&std::array::from_fn::<_, MAX_LANES, _>(|i| {
        s[i.min(s.len() - 1)].scale()
    }));
    let c = T::splat;
    let h = grid.step();
    let hv = c(h);
    let eps = 1e-9 * h;
    let mut x = [c(0.0); 2];
    // the indices' accumulators (as metrics::Accumulator, lane by lane)
    let (mut se2, mut sa, mut sta, mut ste2, mut peak) = (c(0.0), c(0.0), c(0.0), c(0.0), c(0.0));
    let mut inside = c(f64::NAN); // NaN = not inside the band
    let mut diverged = c(f64::NAN); // NaN = not diverged
    let (band, limit, nan) = (c(w.arrival_band), c(DIVERGENCE_LIMIT), c(f64::NAN));
    let mut n = 0usize;
    // the ground-truth-free sums (as metrics::Accumulator::push_sample)
    let (mut integral, mut previous, mut first) = (c(0.0), c(0.0), c(0.0));
    let (mut sd, mut sd2, mut stv) = (c(0.0), c(0.0), c(0.0));
    let half_h = c(0.5 * h);
    for step in 0..grid.steps() {
        let t = grid.time(step);
        if t >= w.start - eps && t < w.end - eps {
            let tv = c(t);
            let e = c(grid.truth(step)) - scale * x[1];
            let a = e.abs();
            let e2 = e * e;
            se2 = se2 + e2;
            sa = sa + a;
            sta = sta + tv * a;
            ste2 = ste2 + tv * e2;
            if t >= w.settle_time - eps {
                peak = T::select(a.gt(peak), a, peak);
            }
            inside = T::select(a.gt(band), nan, T::select(inside.is_nan(), tv, inside));
            let (y, estimate) = (c(grid.measured(step)), scale * x[1]);
            if n == 0 {
                first = y;
            } else {
                integral = integral + half_h * (previous + estimate);
                stv = stv + (estimate - previous).abs();
            }
            let d = (y - integral) - first;
            sd = sd + d;
            sd2 = sd2 + d * d;
            previous = estimate;
            n += 1;
        }
        // the one stepper, on the SOND's ODE over lanes (every call `inline(always)`
        // down to the lane operations, so all of it is compiled with the kernel's SIMD
        // features)
        x = RK4.step(&k, c(t), &x, hv, grid.stage_inputs(step));
        // `!(|x| < L)` is also true for NaN
        let bad = !(x[0].abs().lt(limit) & x[1].abs().lt(limit)) & diverged.is_nan();
        diverged = T::select(bad, c(grid.time(step + 1)), diverged);
    }
    let mut out = [[0.0; MAX_LANES]; 10];
    for (v, o) in [se2, sa, sta, ste2, peak, inside, diverged, sd, sd2, stv]
        .into_iter()
        .zip(&mut out)
    {
        v.store(o);
    }
    let [se2, sa, sta, ste2, peak, inside, diverged, sd, sd2, stv] = out;
    std::array::from_fn(|i| {
        if !diverged[i].is_nan() {
            return Err(SimError::Diverged {
                what: "SOND",
                t: diverged[i],
                limit: DIVERGENCE_LIMIT,
            });
        }
        Ok(Metrics {
            mse: if n == 0 { 0.0 } else { se2[i] / n as f64 },
            iae: sa[i] * h,
            itae: sta[i] * h,
            itse: ste2[i] * h,
            peak_after_settle: peak[i],
            arrival_time: (!inside[i].is_nan()).then_some(inside[i]),
            samples: n,
            fidelity: crate::metrics::free_fidelity(n, sd[i], sd2[i]),
            total_variation: crate::metrics::free_tv(n, stv[i]),
        })
    })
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
