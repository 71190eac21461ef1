//! The SOND stepped in lockstep: up to [`super::LANES`] candidates, one input, RK4.

use crate::error::SimError;
use crate::fast_tanh;
use crate::input::InputGrid;
use crate::integrate::Scheme;
use crate::metrics::{MetricWindow, Metrics};
use crate::run::DIVERGENCE_LIMIT;
use crate::Sond;

/// Evaluate SONDs on an RK4 grid, up to [`super::LANES`] at a time; the result `i` belongs to
/// `sonds[i]`. Per lane, the same operations in the same order as `run::evaluate`
/// (the SOND's `deriv`, RK4's stages, the indices' sums): the results are bit-identical.
///
/// # Panics
/// If the grid is not an RK4 grid (callers fall back to the scalar path otherwise).
pub fn sond_batch(
    sonds: &[Sond],
    grid: &InputGrid,
    window: MetricWindow,
) -> Vec<Result<Metrics, SimError>> {
    assert_eq!(
        grid.scheme(),
        Scheme::Rk4,
        "the batch path integrates by RK4 only"
    );
    let mut out = Vec::with_capacity(sonds.len());
    let mut rest = sonds;
    while !rest.is_empty() {
        let n = if rest.len() > 4 { 8 } else { 4 };
        let (chunk, tail) = rest.split_at(rest.len().min(n));
        if n == 8 {
            out.extend(padded::<8>(chunk, grid, window));
        } else {
            out.extend(padded::<4>(chunk, grid, window));
        }
        rest = tail;
    }
    out
}

/// One kernel call on `chunk` padded to `L` lanes with copies of its first candidate
/// (lanes are independent, so the padding changes no other lane's result).
fn padded<const L: usize>(
    chunk: &[Sond],
    grid: &InputGrid,
    w: MetricWindow,
) -> impl Iterator<Item = Result<Metrics, SimError>> {
    let lanes: [Sond; L] = std::array::from_fn(|i| chunk.get(i).copied().unwrap_or(chunk[0]));
    kernel::<L>(&lanes, grid, w).into_iter().take(chunk.len())
}

fn kernel<const L: usize>(
    s: &[Sond; L],
    grid: &InputGrid,
    w: MetricWindow,
) -> [Result<Metrics, SimError>; L] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, the only feature the function enables.
        return unsafe { kernel_avx2::<L>(s, grid, w) };
    }
    kernel_generic::<L>(s, grid, w)
}

/// The same code compiled for AVX2 (4 f64 lanes per instruction). No FMA is enabled, so
/// the results are bit-identical to the generic version on any CPU.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn kernel_avx2<const L: usize>(
    s: &[Sond; L],
    grid: &InputGrid,
    w: MetricWindow,
) -> [Result<Metrics, SimError>; L] {
    kernel_generic::<L>(s, grid, w)
}

#[inline(always)]
fn lanes<const L: usize>(f: impl FnMut(usize) -> f64) -> [f64; L] {
    std::array::from_fn(f)
}

#[inline(always)]
fn kernel_generic<const L: usize>(
    s: &[Sond; L],
    grid: &InputGrid,
    w: MetricWindow,
) -> [Result<Metrics, SimError>; L] {
    let c: [[f64; 5]; L] = std::array::from_fn(|i| s[i].constants());
    let b: [f64; L] = lanes(|i| c[i][0]);
    let g: [f64; L] = lanes(|i| c[i][1]);
    let inv_c: [f64; L] = lanes(|i| c[i][2]);
    let rho2: [f64; L] = lanes(|i| c[i][3]);
    let rho: [f64; L] = lanes(|i| c[i][4]);
    let scale: [f64; L] = lanes(|i| s[i].scale());
    // x2' of the SOND, lane by lane, as Sond::deriv: −ρ²·tanh((b·x1 − (1−a)·r)/c) − ρ·x2
    let f = |x1: &[f64; L], x2: &[f64; L], r: f64| -> [f64; L] {
        lanes(|i| -rho2[i] * fast_tanh::tanh((b[i] * x1[i] - g[i] * r) * inv_c[i]) - rho[i] * x2[i])
    };

    let h = grid.step();
    let half = 0.5 * h;
    let sixth = h / 6.0;
    let eps = 1e-9 * h;
    let (mut x1, mut x2) = ([0.0; L], [0.0; L]);
    // the indices' accumulators (as metrics::Accumulator, in structure-of-arrays form)
    let (mut se2, mut sa, mut sta, mut ste2, mut peak) =
        ([0.0; L], [0.0; L], [0.0; L], [0.0; L], [0.0; L]);
    let mut inside = [f64::NAN; L]; // NaN = not inside the band
    let mut n = 0usize;
    let mut diverged = [f64::NAN; L];
    for k in 0..grid.steps() {
        let t = grid.time(k);
        if t >= w.start - eps && t < w.end - eps {
            let truth = grid.truth(k);
            let settled = t >= w.settle_time - eps;
            for i in 0..L {
                let e = truth - scale[i] * x2[i];
                let a = e.abs();
                let e2 = e * e;
                se2[i] += e2;
                sa[i] += a;
                sta[i] += t * a;
                ste2[i] += t * e2;
                if settled && a > peak[i] {
                    peak[i] = a;
                }
                inside[i] = if a > w.arrival_band {
                    f64::NAN
                } else if inside[i].is_nan() {
                    t
                } else {
                    inside[i]
                };
            }
            n += 1;
        }
        let u = grid.stage_inputs(k);
        let k1 = (x2, f(&x1, &x2, u.start));
        let y: ([f64; L], [f64; L]) = (
            lanes(|i| x1[i] + half * k1.0[i]),
            lanes(|i| x2[i] + half * k1.1[i]),
        );
        let k2 = (y.1, f(&y.0, &y.1, u.mid));
        let y: ([f64; L], [f64; L]) = (
            lanes(|i| x1[i] + half * k2.0[i]),
            lanes(|i| x2[i] + half * k2.1[i]),
        );
        let k3 = (y.1, f(&y.0, &y.1, u.mid));
        let y: ([f64; L], [f64; L]) = (
            lanes(|i| x1[i] + h * k3.0[i]),
            lanes(|i| x2[i] + h * k3.1[i]),
        );
        let k4 = (y.1, f(&y.0, &y.1, u.end));
        x1 = lanes(|i| x1[i] + sixth * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]));
        x2 = lanes(|i| x2[i] + sixth * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i]));
        let t1 = grid.time(k + 1);
        for i in 0..L {
            if !(x1[i].abs() < DIVERGENCE_LIMIT && x2[i].abs() < DIVERGENCE_LIMIT)
                && diverged[i].is_nan()
            {
                diverged[i] = t1;
            }
        }
    }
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

    /// 27 candidates (8-lane and padded 4-lane kernels) around Table I, the last ones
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
        let batch = sond_batch(&sonds, &g, window());
        assert_eq!(batch.len(), sonds.len());
        for (s, b) in sonds.iter().zip(batch) {
            let scalar = Method::Sond(*s).evaluate(&g, window());
            assert_eq!(scalar, b, "{:?}", s.params());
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
