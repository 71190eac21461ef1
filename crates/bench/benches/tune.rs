//! Tuning costs: evaluations per second of each bundled objective, and the wall time
//! of a 40-particle × 200-iteration PSO on 1 and on 2 threads (its speed-up is the
//! ratio of the two figures criterion prints).

#[path = "../../../benches/common/mod.rs"]
mod common;

use common::{job, pso_run};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn objectives(c: &mut Criterion) {
    let mut g = c.benchmark_group("objective");
    g.throughput(Throughput::Elements(1));
    for name in ["sond_paper_case1", "sond_converged_case1", "iadrc_pmdc"] {
        let j = job(name);
        let x = j.reference.clone();
        g.bench_function(name, |b| {
            b.iter(|| tune::Objective::cost(&j.objective, std::hint::black_box(&x)))
        });
    }
    g.finish();
}

fn pso(c: &mut Criterion) {
    let j = job("sond_paper_case1");
    let mut g = c.benchmark_group("pso_40x200_sond_case1");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| pso_run(&j, 40, &pool))
        });
    }
    g.finish();
}

criterion_group!(benches, objectives, pso);
criterion_main!(benches);
