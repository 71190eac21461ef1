//! The vectorised exp, ln and pow (`sim::fast_exp`, `sim::fast_log`, `sim::fast_pow`)
//! against libm's, per element over 4096 arguments: libm one call at a time; ours one
//! `f64` at a time without FMA (`Simd::Scalar`: each fused multiply-add a call of libm's
//! `fma`), and in the widest lanes of AVX2 (8) and AVX-512 (24). Criterion prints elements
//! per second. (One `f64` at a time compiled with FMA, `MathFn::apply(…, Simd::Avx2, 1)`,
//! is left out: over a slice the compiler vectorises that loop itself, which a model's
//! scalar step, one dependent call at a time, does not get; callgrind's instruction
//! counts per element are the figure for it.)

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sim::batch::{MathFn, Simd};

const N: usize = 4096;

/// The arguments of each function: exp over ±700, ln over 2^±1000, pow of (0, 4] to the
/// INLSEF's α₁ = 0.594.
fn arguments(f: MathFn) -> Vec<f64> {
    (0..N)
        .map(|i| {
            let u = (i as f64 + 0.5) / N as f64;
            // a fixed shuffle, so that neighbouring lanes are not neighbouring arguments
            let u = (u * 7919.0).fract();
            match f {
                MathFn::Exp => 1400.0 * u - 700.0,
                MathFn::Ln => 2f64.powf(2000.0 * u - 1000.0),
                MathFn::Pow(_) => 4.0 * u + 1e-9,
            }
        })
        .collect()
}

fn libm(f: MathFn, x: f64) -> f64 {
    match f {
        MathFn::Exp => x.exp(),
        MathFn::Ln => x.ln(),
        MathFn::Pow(p) => x.powf(p),
    }
}

fn math(c: &mut Criterion) {
    for (name, f) in [
        ("exp", MathFn::Exp),
        ("ln", MathFn::Ln),
        ("pow", MathFn::Pow(0.594)),
    ] {
        let xs = arguments(f);
        let mut buf = xs.clone();
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(N as u64));
        g.bench_function("libm", |b| {
            b.iter(|| {
                for (o, x) in buf.iter_mut().zip(&xs) {
                    *o = libm(f, std::hint::black_box(*x));
                }
            })
        });
        let cases = [
            ("scalar, no FMA", Simd::Scalar, 1),
            ("AVX2 x8", Simd::Avx2, 8),
            ("AVX-512 x24", Simd::Avx512, 24),
        ];
        for (case, simd, lanes) in cases {
            if lanes > simd.widest().max(1) {
                eprintln!("{name}: {case} skipped, the CPU lacks it");
                continue;
            }
            g.bench_function(BenchmarkId::new("ours", case), |b| {
                b.iter(|| {
                    buf.copy_from_slice(&xs);
                    f.apply(std::hint::black_box(&mut buf), simd, lanes);
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, math);
criterion_main!(benches);
