//! One SOND case-1 cost evaluation: 1000 RK4 steps on the shared, precomputed input,
//! streaming the indices only (no trace). Criterion prints evaluations per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sim::measurement::Measurement;
use sim::metrics::MetricWindow;
use sim::noise::Noise;
use sim::signal::Signal;
use sim::{InputGrid, Scheme, Sond, SondParams};

fn sond_case1(c: &mut Criterion) {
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
    let noise = Measurement::new(&noise, 1, 2.0, None);
    let grid = InputGrid::sample(&signal, &noise, Scheme::Rk4, 0.002, 1000);
    let window = MetricWindow {
        start: 0.0,
        end: 2.0,
        settle_time: 0.5,
        arrival_band: 0.05,
    };
    let sond = Sond::new(SondParams::PAPER).expect("Table I is valid");
    let mut g = c.benchmark_group("sond_case1");
    g.throughput(Throughput::Elements(1));
    g.bench_function("evaluation", |b| {
        b.iter(|| sim::run::evaluate(std::hint::black_box(&sond), &grid, window).unwrap())
    });
    g.finish();

    // the batch path: one call of its widest kernel, reported per evaluation
    let lanes = sim::batch::Simd::Auto.widest();
    let sonds = vec![sond; lanes];
    let mut g = c.benchmark_group("sond_case1_batch");
    g.throughput(Throughput::Elements(lanes as u64));
    g.bench_function("evaluations", |b| {
        b.iter(|| sim::batch::sond_batch(std::hint::black_box(&sonds), &grid, window))
    });
    g.finish();
}

criterion_group!(benches, sond_case1);
criterion_main!(benches);
