//! `cargo bench --bench speed [-- --json FILE]`: the figures of the speed issues, measured
//! in one run on one machine, printed as the Markdown tables of docs/performance.md and,
//! with `--json FILE`, written as JSON (every figure with its name, value, unit, target and
//! whether it is met, and the CPU, core count and date) for a script to read.
//!
//! Every rate is one thread's (per core), beside the C references of `benches/c/` built
//! here with their README's build lines:
//! - SOND case-1 cost evaluations on the scalar and the batch path, beside the scalar C
//!   (`sond_limit.c`) and the 8-lane C (`sond_limit8.c`), and every batch kernel's rate;
//! - IADRC-on-PMDC evaluations on the scalar path (`ControlScenario::evaluate`), the batch
//!   path (`evaluate_many_with`, a chunk of candidates of slightly different gains) and
//!   through the tuning objective, beside the scalar C (`iadrc_limit.c`) and the 8-lane C
//!   (`iadrc_limit8.c`);
//! - the scaling row: a PSO of `configs/tune/iadrc_pmdc_robust.json` of at least 2 s on a
//!   1-thread and on a 2-thread pool, and the slowdown of two copies of the scalar C
//!   running at once, as context for what two shared cores give;
//! - the peak resident memory of `sond tune` on its default.

#[path = "common/c_ref.rs"]
mod c_ref;
mod common;
#[path = "common/report.rs"]
mod report;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

use clap::Parser;
use sim::batch::Simd;
use sim::control_scenario::ControlScenario;
use sim::metrics::MetricWindow;
use sim::noise::Noise;
use sim::signal::Signal;
use sim::{InputGrid, Method, Scheme, Sond, SondParams};

use common::{job, pso_run, pso_run_for};
use report::{Figure, Report, Row, Target};

/// The speed bench's arguments (`cargo bench --bench speed -- --json out.json`).
#[derive(Parser)]
#[command(about = "The speed figures of docs/performance.md, measured in one run")]
struct Args {
    /// Measure (`cargo bench` gives it); without it, the bench runs its own checks, as
    /// `cargo test --bench speed` does.
    #[arg(long)]
    bench: bool,
    /// Also write every figure as JSON to FILE (atomically; relative to the repository
    /// root under `cargo bench`).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// Run `f` (which does `n` evaluations per call) for about `budget`; evaluations per second.
fn rate(budget: Duration, n: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm up
    let start = Instant::now();
    let mut calls = 0usize;
    while start.elapsed() < budget {
        f();
        calls += 1;
    }
    (calls * n) as f64 / start.elapsed().as_secs_f64()
}

/// The rate alone, and the time one core takes for work when both cores do it at once
/// against the time alone (`alone()` over `pair()`, both rates), taken in the order given
/// by `pair_first`, so that a drift in the machine's speed meets both alike over the rounds.
fn slowdown(
    pair_first: bool,
    mut alone: impl FnMut() -> Result<f64, String>,
    mut pair: impl FnMut() -> Result<f64, String>,
) -> Result<(f64, f64), String> {
    let (a, p) = if pair_first {
        let p = pair()?;
        (alone()?, p)
    } else {
        let a = alone()?;
        (a, pair()?)
    };
    Ok((a, a / p))
}

/// The median (the upper one of an even count), sorting `v`. Panics on an empty slice.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A C reference built, its best rate over the rounds, and its last printed line.
struct CRef {
    program: c_ref::Program,
    exe: Result<PathBuf, String>,
    best: Option<c_ref::Printed>,
}

impl CRef {
    fn build(p: c_ref::Program) -> Self {
        let exe = c_ref::build(p);
        if let Err(e) = &exe {
            eprintln!("{}: {e}", p.name);
        }
        Self {
            program: p,
            exe,
            best: None,
        }
    }

    /// One run, kept if it is the fastest so far; its rate.
    fn run(&mut self) -> Result<f64, String> {
        let exe = self.exe.as_ref().map_err(Clone::clone)?;
        let printed = c_ref::run(exe)?;
        let rate = printed.rate;
        if self.best.as_ref().is_none_or(|b| b.rate < rate) {
            self.best = Some(printed);
        }
        Ok(rate)
    }

    fn rate(&self) -> Option<f64> {
        self.best.as_ref().map(|b| b.rate)
    }

    /// "; **not the README's …**" (the README's figures it did not print), or nothing.
    fn mismatch(&self) -> String {
        let d = self
            .best
            .as_ref()
            .map_or(vec![], |b| self.program.differences(&b.line));
        if d.is_empty() {
            String::new()
        } else {
            format!("; **not the README's {}**", d.join(", "))
        }
    }

    /// Why it has no rate.
    fn why(&self) -> String {
        match &self.exe {
            Err(e) => e.clone(),
            Ok(_) => "no run succeeded".into(),
        }
    }
}

/// `x / of`, or NaN without `of`.
fn per(x: f64, of: Option<f64>) -> f64 {
    of.map_or(f64::NAN, |c| x / c)
}

/// "1.23× name" or "– × name" when not measured.
fn times(r: f64, name: &str) -> String {
    if r.is_finite() {
        format!("{r:.2}× {name}")
    } else {
        format!("– × {name} (not measured)")
    }
}

fn case1() -> (InputGrid, MetricWindow) {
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
    let grid = InputGrid::sample(
        &signal,
        &sim::measurement::Measurement::new(&noise, 1, 2.0, None),
        Scheme::Rk4,
        0.002,
        1000,
    );
    let window = MetricWindow {
        start: 0.0,
        end: 2.0,
        settle_time: 0.5,
        arrival_band: 0.05,
    };
    (grid, window)
}

/// The C reference's loop in Rust with libm's tanh (not the project's code path; shown so
/// that the effect of the tanh and of the rest can be told apart).
fn libm_loop(grid: &InputGrid, p: SondParams) -> f64 {
    let (h, g) = (grid.step(), 1.0 - p.a);
    let (k, rr, ic) = (p.b / g, p.rho * p.rho, 1.0 / p.c);
    let (mut x1, mut x2, mut s) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..grid.steps() {
        let u = grid.stage_inputs(i);
        let e = grid.truth(i) - k * x2;
        s += e * e;
        let a1 = x2;
        let a2 = -rr * ((p.b * x1 - g * u.start) * ic).tanh() - p.rho * x2;
        let (y1, y2) = (x1 + h / 2.0 * a1, x2 + h / 2.0 * a2);
        let b1 = y2;
        let b2 = -rr * ((p.b * y1 - g * u.mid) * ic).tanh() - p.rho * y2;
        let (y1, y2) = (x1 + h / 2.0 * b1, x2 + h / 2.0 * b2);
        let c1 = y2;
        let c2 = -rr * ((p.b * y1 - g * u.mid) * ic).tanh() - p.rho * y2;
        let (y1, y2) = (x1 + h * c1, x2 + h * c2);
        let d1 = y2;
        let d2 = -rr * ((p.b * y1 - g * u.end) * ic).tanh() - p.rho * y2;
        x1 += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1);
        x2 += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2);
    }
    s / grid.steps() as f64
}

/// The SOND rows: the C references and the SOND rates measured in turns (best of 5
/// rounds each), so that a load on the machine that comes and goes meets them alike, and
/// the kernel table's rows.
fn sond_rows(report: &mut Report) -> Vec<(Simd, usize, f64)> {
    let (grid, window) = case1();
    let sond = Sond::new(SondParams::PAPER).unwrap();
    let method = Method::Sond(sond);
    let simd = Simd::Auto.resolve();
    let widest = simd.widest();
    let eight = vec![sond; 8];
    let full = vec![sond; 240];
    let mut c = CRef::build(c_ref::SOND);
    let mut c8 = CRef::build(c_ref::SOND8);
    let (mut scalar, mut batch8, mut batch, mut libm) = (0f64, 0f64, 0f64, 0f64);
    // the C reference alone and two copies at once: whether the cores slow each other
    // down, which no code of ours could remove (the median of pairs close in time)
    let mut c_slowdown = Vec::new();
    let two_cores = std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2;
    // every kernel, on 240 candidates (a multiple of every width)
    let mut widths: Vec<(Simd, usize, f64)> = [Simd::Avx512, Simd::Avx2]
        .into_iter()
        .filter(|isa| isa.resolve() == *isa)
        .flat_map(|isa| isa.widths().iter().map(move |&w| (isa, w, 0.0)))
        .collect();
    let budget = Duration::from_millis(800);
    for round in 0..5 {
        for (isa, w, best) in &mut widths {
            let r = rate(budget / 4, full.len(), || {
                std::hint::black_box(sim::batch::sond_batch_with(
                    std::hint::black_box(&full),
                    &grid,
                    window,
                    *isa,
                    *w,
                ));
            });
            *best = best.max(r);
        }
        if let Ok(exe) = c.exe.clone() {
            let measured = if two_cores {
                slowdown(round % 2 == 1, || c.run(), || c_ref::run_pair(&exe))
            } else {
                c.run().map(|r| (r, f64::NAN))
            };
            match measured {
                Ok((_, slower)) if two_cores => c_slowdown.push(slower),
                Ok(_) => {}
                Err(e) => eprintln!("sond_limit: {e}"),
            }
        }
        if let Err(e) = c8.run() {
            eprintln!("sond_limit8: {e}");
        }
        scalar = scalar.max(rate(budget, 1, || {
            std::hint::black_box(
                method
                    .evaluate(std::hint::black_box(&grid), window)
                    .unwrap(),
            );
        }));
        batch8 = batch8.max(rate(budget, 8, || {
            std::hint::black_box(sim::batch::sond_batch_with(
                std::hint::black_box(&eight),
                &grid,
                window,
                Simd::Auto,
                8,
            ));
        }));
        batch = batch.max(rate(budget, full.len(), || {
            std::hint::black_box(sim::batch::sond_batch(
                std::hint::black_box(&full),
                &grid,
                window,
            ));
        }));
        libm = libm.max(rate(budget / 2, 1, || {
            std::hint::black_box(libm_loop(std::hint::black_box(&grid), SondParams::PAPER));
        }));
    }
    let ours = method.evaluate(&grid, window).unwrap().mse;
    let unit = "evaluations/s per core";
    let (cr, c8r) = (c.rate(), c8.rate());
    for (cref, name, what) in [
        (&c, "sond.c_scalar", "SOND case 1, C reference `sond_limit.c` (scalar, libm tanh), evaluations/s per core"),
        (&c8, "sond.c_8lane", "SOND case 1, C reference `sond_limit8.c` (8 lanes, `-ffast-math`, glibc's vector exp), evaluations/s per core"),
    ] {
        report.rows.push(match &cref.best {
            Some(b) => Row::new(
                what,
                format!(
                    "{:.0} (it prints MSE {}{}; our scalar path's MSE {ours:.6})",
                    b.rate,
                    c_ref::figure(&b.line, "cost")
                        .or_else(|| c_ref::figure(&b.line, "lane0"))
                        .map_or("?".into(), |v| format!("{v:.6}")),
                    cref.mismatch()
                ),
            )
            .figure(Figure::new(name, b.rate, unit)),
            None => Row::new(what, format!("not measured: {}", cref.why()))
                .figure(Figure::new(name, f64::NAN, unit)),
        });
    }
    report.rows.push(
        Row::new(
            "SOND case 1, scalar path, evaluations/s per core",
            format!("{scalar:.0} ({})", times(per(scalar, cr), "C")),
        )
        .target("≥ 1× C")
        .figure(Figure::new("sond.scalar", scalar, unit))
        .figure(
            Figure::new("sond.scalar.per_c", per(scalar, cr), "ratio").target(Target::AtLeast(1.0)),
        ),
    );
    for (r, name, what) in [
        (batch8, "sond.batch8", format!("SOND case 1, batch path, one kernel of 8 lanes ({simd:?}), evaluations/s per core")),
        (batch, "sond.batch", format!("SOND case 1, batch path, its widest kernels (240 candidates in pieces of {widest} lanes), evaluations/s per core")),
    ] {
        report.rows.push(
            Row::new(
                what,
                format!("{r:.0} ({}; {})", times(per(r, c8r), "C8"), times(per(r, cr), "C")),
            )
            .target("≥ 0.9× C8 (issue 17); ≥ 5× C")
            .figure(Figure::new(name, r, unit))
            .figure(
                Figure::new(&format!("{name}.per_c8"), per(r, c8r), "ratio")
                    .target(Target::AtLeast(0.9)),
            )
            .figure(
                Figure::new(&format!("{name}.per_c"), per(r, cr), "ratio")
                    .target(Target::AtLeast(5.0)),
            ),
        );
    }
    report.rows.push(
        Row::new(
            "SOND case 1, the C loop in Rust with libm tanh (for reference)",
            format!("{libm:.0} ({})", times(per(libm, cr), "C")),
        )
        .figure(Figure::new("sond.libm_loop", libm, unit)),
    );
    if !c_slowdown.is_empty() {
        let n = c_slowdown.len();
        let m = median(&mut c_slowdown);
        report.rows.push(
            Row::new(
                format!("SOND case 1, C reference: time per evaluation of the slower of two copies running at once, against one alone (median of {n} pairs)"),
                format!("{m:.3}×"),
            )
            .figure(Figure::new("sond.c_scalar.pair_slowdown", m, "ratio")),
        );
    }
    widths
}

/// The free gains of a controller job, as JSON pointers into its scenario
/// (`controller.law.k11` → `/controller/law/k11`).
fn pointers(j: &tune::Job) -> Vec<String> {
    j.space
        .free()
        .iter()
        .map(|p| format!("/{}", p.name.replace('.', "/")))
        .collect()
}

/// The job's scenario, validated, and `n` candidates: its controller with every free gain
/// scaled by 1 + 0.002·i (i = 0 … n−1), built from its config as a user's would be, with the
/// same points in the job's free coordinates.
fn candidates(
    j: &tune::Job,
    n: usize,
) -> (ControlScenario, Vec<sim::adrc::Controller>, Vec<Vec<f64>>) {
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &j.spec.objective else {
        panic!("{} is not a controller objective", j.spec.name)
    };
    let doc = serde_json::to_value(scenario).expect("specs serialise");
    let ptrs = pointers(j);
    let scale = |i: usize| 1.0 + 0.002 * i as f64;
    let controllers = (0..n)
        .map(|i| {
            let mut d = doc.clone();
            for p in &ptrs {
                let v = d.pointer_mut(p).expect("a free gain of the scenario");
                *v = (v.as_f64().expect("a number") * scale(i)).into();
            }
            let spec: sim::control_spec::ControlScenarioSpec =
                serde_json::from_value(d).expect("a scenario spec");
            spec.validate()
                .expect("a valid scenario")
                .closed_loop
                .controller
        })
        .collect();
    let xs = (0..n)
        .map(|i| j.reference.iter().map(|x| x * scale(i)).collect())
        .collect();
    (
        scenario.validate().expect("a valid scenario"),
        controllers,
        xs,
    )
}

/// The job's scenario as the IADRC C references simplify it (`dtl_dt: ignore`: no
/// dTL/dt term in d), validated.
fn without_dtl_dt(j: &tune::Job) -> ControlScenario {
    let tune::spec::ObjectiveSpec::Controller { scenario, .. } = &j.spec.objective else {
        panic!("{} is not a controller objective", j.spec.name)
    };
    let mut doc = serde_json::to_value(scenario).expect("specs serialise");
    doc["dtl_dt"] = "ignore".into();
    let spec: sim::control_spec::ControlScenarioSpec =
        serde_json::from_value(doc).expect("a scenario spec");
    spec.validate().expect("a valid scenario")
}

/// The IADRC rows: the C references and our paths, in turns, best of 3 rounds.
fn iadrc_rows(report: &mut Report) {
    const CHUNK: usize = 16;
    let j = job("iadrc_pmdc");
    let (s, controllers, xs) = candidates(&j, CHUNK);
    let xs: Vec<&[f64]> = xs.iter().map(Vec::as_slice).collect();
    let mut c = CRef::build(c_ref::IADRC);
    let mut c8 = CRef::build(c_ref::IADRC8);
    let second = Duration::from_secs(1);
    let (mut scalar, mut batch, mut cost, mut cost_many) = (0f64, 0f64, 0f64, 0f64);
    for _ in 0..3 {
        for (cref, name) in [(&mut c, "iadrc_limit"), (&mut c8, "iadrc_limit8")] {
            if let Err(e) = cref.run() {
                eprintln!("{name}: {e}");
            }
        }
        scalar = scalar.max(rate(second, 1, || {
            std::hint::black_box(s.evaluate(0).unwrap());
        }));
        batch = batch.max(rate(second, CHUNK, || {
            std::hint::black_box(s.evaluate_many_with(
                std::hint::black_box(&controllers),
                0,
                Simd::Auto,
                usize::MAX,
            ));
        }));
        cost = cost.max(rate(second, 1, || {
            std::hint::black_box(tune::Objective::cost(&j.objective, &j.reference));
        }));
        cost_many = cost_many.max(rate(second, CHUNK, || {
            std::hint::black_box(tune::Objective::cost_many(
                &j.objective,
                std::hint::black_box(&xs),
            ));
        }));
    }
    let ours = s.evaluate(0).unwrap();
    let like_c = without_dtl_dt(&j).evaluate(0).unwrap();
    let unit = "evaluations/s per core";
    let (cr, c8r) = (c.rate(), c8.rate());
    for (cref, name, what) in [
        (&c, "iadrc.c_scalar", "IADRC on the PMDC, C reference `iadrc_limit.c` (scalar, libm pow/exp/tanh), evaluations/s per core"),
        (&c8, "iadrc.c_8lane", "IADRC on the PMDC, C reference `iadrc_limit8.c` (8 lanes, `-ffast-math`, glibc's vector pow/exp), evaluations/s per core"),
    ] {
        report.rows.push(match &cref.best {
            Some(b) => {
                let f = |k| c_ref::figure(&b.line, k).unwrap_or(f64::NAN);
                Row::new(
                    what,
                    format!(
                        "{:.1} (it prints ITAE {:.6}, ISU {:.4}{}; our scenario without the dTL/dt term: ITAE {:.6}, ISU {:.4})",
                        b.rate,
                        f("ITAE"),
                        f("ISU"),
                        cref.mismatch(),
                        like_c.itae,
                        like_c.isu
                    ),
                )
                .figure(Figure::new(name, b.rate, unit))
                .figure(Figure::new(&format!("{name}.itae"), f("ITAE"), "rad·s"))
                .figure(Figure::new(&format!("{name}.isu"), f("ISU"), "V²·s"))
            }
            None => Row::new(what, format!("not measured: {}", cref.why()))
                .figure(Figure::new(name, f64::NAN, unit)),
        });
    }
    let simd = Simd::Auto.resolve();
    report.rows.push(
        Row::new(
            "IADRC on the PMDC (`configs/tune/iadrc_pmdc.json`'s scenario, 10 s, h = 1 ms, the dTL/dt impulse as a jump), scalar path `ControlScenario::evaluate`, evaluations/s per core",
            format!("{scalar:.1} ({}; ITAE {:.6}, ISU {:.4})", times(per(scalar, cr), "C"), ours.itae, ours.isu),
        )
        .target("≥ 1× C")
        .figure(Figure::new("iadrc.scalar", scalar, unit))
        .figure(Figure::new("iadrc.scalar.per_c", per(scalar, cr), "ratio").target(Target::AtLeast(1.0)))
        .figure(Figure::new("iadrc.scalar.itae", ours.itae, "rad·s"))
        .figure(Figure::new("iadrc.scalar.isu", ours.isu, "V²·s"))
        .figure(Figure::new("iadrc.scalar.itae_without_dtl_dt", like_c.itae, "rad·s"))
        .figure(Figure::new("iadrc.scalar.isu_without_dtl_dt", like_c.isu, "V²·s")),
    );
    report.rows.push(
        Row::new(
            format!("IADRC, batch path `evaluate_many_with` ({simd:?}), {CHUNK} candidates of slightly different gains, evaluations/s per core"),
            format!("{batch:.1} ({}; {})", times(per(batch, c8r), "C8"), times(per(batch, cr), "C")),
        )
        .target("≥ 1× C8")
        .figure(Figure::new("iadrc.batch", batch, unit))
        .figure(Figure::new("iadrc.batch.per_c8", per(batch, c8r), "ratio").target(Target::AtLeast(1.0)))
        .figure(Figure::new("iadrc.batch.per_scalar", batch / scalar, "ratio")),
    );
    report.rows.push(
        Row::new(
            format!("IADRC, the tuning objective: `cost` of one candidate / `cost_many` of the same {CHUNK}, evaluations/s per core"),
            format!(
                "{cost:.1} ({:.2}× the scalar path) / {cost_many:.1} ({:.2}× the batch path)",
                cost / scalar,
                cost_many / batch
            ),
        )
        .figure(Figure::new("iadrc.objective.cost", cost, unit))
        .figure(Figure::new("iadrc.objective.cost_many", cost_many, unit)),
    );
}

/// The swarm of the scaling row: 32 particles, so that each of two threads gets 16
/// candidates, the widest controller kernel's lanes on AVX-512 (`sim::batch::control`).
/// With the job's own 16, one thread runs them in one 16-lane kernel and each of two
/// threads its 8 in the 8-lane kernel, about 1.2× slower per evaluation: that run
/// measured 1.38× on 2 threads on an idle machine (docs/performance.md), the kernel
/// width's loss inside the thread count's gain.
const SCALING_PARTICLES: usize = 32;

/// The scaling row: the robust IADRC job's PSO ([`SCALING_PARTICLES`], no early stop),
/// its length chosen so that one thread takes at least 2 s, timed on a 1-thread and a
/// 2-thread pool in turns (the order swapped each round); the median and the best of 3
/// each.
fn scaling_row(report: &mut Report) {
    let j = job("iadrc_pmdc_robust");
    let particles = SCALING_PARTICLES;
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        })
        .collect();
    let time = |iterations: u64, pool: &rayon::ThreadPool| {
        let t = Instant::now();
        std::hint::black_box(pso_run_for(&j, particles, iterations, pool));
        t.elapsed().as_secs_f64()
    };
    // the length: from a 2-iteration run on one thread (its initial swarm counted as an
    // iteration, so that the estimate errs long), for 2.4 s
    let short = time(2, &pools[0]);
    let iterations = ((2.4 * 3.0 / short).ceil() as u64).clamp(3, 1000);
    // how much two shared cores give just then: two copies of the scalar C at once
    // against one alone, before and after the timed runs
    let pair = |program: c_ref::Program| {
        let exe = c_ref::build(program)?;
        slowdown(
            false,
            || Ok(c_ref::run(&exe)?.rate),
            || c_ref::run_pair(&exe),
        )
        .map(|p| p.1)
    };
    let pair_scalar = || pair(c_ref::SOND);
    // the vector units' share: the 8-lane IADRC C keeps them as busy as the batch path
    // does, and two cores of a virtual machine may not each have their own
    let vector_pair = pair(c_ref::IADRC8);
    let before = pair_scalar();
    let mut t = [Vec::new(), Vec::new()];
    for round in 0..3 {
        let order = if round % 2 == 0 { [0, 1] } else { [1, 0] };
        for k in order {
            t[k].push(time(iterations, &pools[k]));
        }
    }
    let after = pair_scalar();
    let context = match (before, after) {
        (Ok(b), Ok(a)) => Some(
            Row::new(
                "the same time: the slower of two copies of `sond_limit.c` running at once, against one alone, just before / after the scaling runs",
                format!("{b:.3}× / {a:.3}×"),
            )
            .figure(Figure::new("scaling.c_pair_slowdown_before", b, "ratio"))
            .figure(Figure::new("scaling.c_pair_slowdown_after", a, "ratio")),
        ),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("the C pair beside the scaling row: {e}");
            None
        }
    };
    let (m1, m2) = (median(&mut t[0]), median(&mut t[1]));
    let (b1, b2) = (t[0][0], t[1][0]);
    let plants = match &j.spec.objective {
        tune::spec::ObjectiveSpec::Controller { robust, .. } => {
            1 + robust.as_ref().map_or(0, |r| r.samples)
        }
        _ => 1,
    };
    report.rows.push(
        Row::new(
            format!("scaling: PSO of `iadrc_pmdc_robust` ({particles} particles × {iterations} iterations, {plants} plants each, no early stop): wall time on 1 / 2 threads, median of 3 (best)"),
            format!("{m1:.2} s / {m2:.2} s: {:.2}× faster (best {b1:.2} s / {b2:.2} s: {:.2}×)", m1 / m2, b1 / b2),
        )
        .target("≥ 1.85× on a run of ≥ 2 s")
        .figure(Figure::new("scaling.iterations", iterations as f64, "iterations"))
        .figure(Figure::new("scaling.one_thread", m1, "s").target(Target::AtLeast(2.0)))
        .figure(Figure::new("scaling.two_threads", m2, "s"))
        .figure(Figure::new("scaling.speedup", m1 / m2, "ratio").target(Target::AtLeast(1.85)))
        .figure(Figure::new("scaling.speedup_best", b1 / b2, "ratio")),
    );
    report.rows.extend(context);
    match vector_pair {
        Ok(v) => report.rows.push(
            Row::new(
                "the same, for vector work: the slower of two copies of `iadrc_limit8.c` (8 lanes, AVX-512) running at once, against one alone; 2 / this is what two copies of the C get from the two cores",
                format!("{v:.3}× ({:.2}× the throughput of one)", 2.0 / v),
            )
            .figure(Figure::new("scaling.c8_pair_slowdown", v, "ratio"))
            .figure(Figure::new("scaling.c8_pair_throughput", 2.0 / v, "ratio")),
        ),
        Err(e) => eprintln!("the 8-lane C pair beside the scaling row: {e}"),
    }
}

/// The retired target's row: a 40-particle × 200-iteration SOND PSO on 1 and 2 threads
/// (argmin's serial swarm update bounds it; docs/decisions/2026-12-12-pso-two-thread-ratio.md),
/// 5 runs each after one untimed run, the thread counts in blocks (a core left idle by a
/// 1-thread run starts the next 2-thread run slow).
fn retired_pso_row(report: &mut Report) {
    let j = job("sond_paper_case1");
    let mut t = [Vec::new(), Vec::new()];
    for (k, n) in [1, 2].into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pso_run(&j, 40, &pool);
        for _ in 0..5 {
            let s = Instant::now();
            pso_run(&j, 40, &pool);
            t[k].push(s.elapsed().as_secs_f64());
        }
    }
    let (t1, t2) = (median(&mut t[0]), median(&mut t[1]));
    report.rows.push(
        Row::new(
            "PSO 40 particles × 200 iterations, SOND case 1: wall time on 1 / 2 threads, median of 5",
            format!("{t1:.4} s / {t2:.4} s ({:.2}×)", t2 / t1),
        )
        .target("retired target (2 threads ≤ 0.55×)")
        .figure(Figure::new("retired.sond_pso.one_thread", t1, "s"))
        .figure(Figure::new("retired.sond_pso.two_threads", t2, "s"))
        .figure(Figure::new("retired.sond_pso.ratio", t2 / t1, "ratio")),
    );
}

/// Peak resident memory of `sond tune` on its default, as the command reports it.
fn tune_peak_mb() -> Result<f64, String> {
    let dir = std::env::temp_dir().join(format!("sond-speed-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .arg("tune")
        .arg("--out")
        .arg(&dir)
        .output()
        .map_err(|e| e.to_string())?;
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&o.stderr);
    err.lines()
        .find_map(|l| l.strip_prefix("peak resident memory: "))
        .and_then(|l| l.trim_end_matches(" MB").parse().ok())
        .ok_or_else(|| format!("sond tune did not report its memory: {err}"))
}

fn main() {
    let args = Args::parse();
    if !args.bench {
        // as a libtest bench binary does: without --bench (`cargo test --bench speed`),
        // its checks, not its measurements
        let mut names = report::checks::all();
        names.push(c_ref::check_parse());
        for n in &names {
            println!("check {n} ... ok");
        }
        println!(
            "{} checks passed; `cargo bench --bench speed` measures",
            names.len()
        );
        return;
    }
    if let Some(path) = &args.json {
        // refused now, not after the minutes of measuring
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        if dir.is_some_and(|d| !d.is_dir()) {
            eprintln!("--json {}: its directory does not exist", path.display());
            std::process::exit(2);
        }
    }
    let started = Instant::now();
    let mut report = Report {
        cpu: report::this_cpu(),
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        simd: format!("{:?}", Simd::Auto.resolve()),
        date: report::utc(SystemTime::now()),
        rows: Vec::new(),
    };
    let kernels = sond_rows(&mut report);
    iadrc_rows(&mut report);
    scaling_row(&mut report);
    retired_pso_row(&mut report);
    report.rows.push(match tune_peak_mb() {
        Ok(mb) => Row::new(
            "peak resident memory of `sond tune` (default)",
            format!("{mb:.1} MB"),
        )
        .target("≤ 30 MB")
        .figure(Figure::new("memory.tune_peak", mb, "MB").target(Target::AtMost(30.0))),
        Err(e) => Row::new(
            "peak resident memory of `sond tune`",
            format!("not measured: {e}"),
        )
        .target("≤ 30 MB")
        .figure(Figure::new("memory.tune_peak", f64::NAN, "MB").target(Target::AtMost(30.0))),
    });
    let mut table = Report::default();
    for (isa, w, r) in &kernels {
        table.rows.push(
            Row::new(
                format!("SOND batch kernel {isa:?}, {w} lanes, evaluations/s per core"),
                format!("{r:.0}"),
            )
            .figure(Figure::new(
                &format!("sond.kernel.{isa:?}.{w}").to_lowercase(),
                *r,
                "evaluations/s per core",
            )),
        );
    }
    print!("{}", report.markdown());
    println!();
    println!("| batch kernel | lanes | evaluations/s per core |");
    println!("|---|---:|---:|");
    for (isa, w, r) in &kernels {
        println!("| {isa:?} | {w} | {r:.0} |");
    }
    println!();
    println!(
        "Measured on {} ({} core(s), {}) on {}, in {:.0} s; the SOND rates, the kernels' and \
         its C references the best of 5 rounds taken in turns, the IADRC's and its C \
         references' the best of 3; the C pair row the median of pairs (one alone and two at \
         once, in alternating order) taken in those rounds; the scaling row 3 runs per thread \
         count in turns; the retired PSO row 5 runs per thread count in blocks.",
        report.cpu,
        report.cores,
        report.simd,
        report.date,
        started.elapsed().as_secs_f64()
    );
    println!();
    println!(
        "The IADRC C references compute their own simplification of the scenario \
         (benches/c/README.md): d = (Ra/Kt)·TL without the dTL/dt term, Fc = 0, u at every \
         RK4 stage, ITAE and ISU by the rectangle rule on t_k = k·h. Our scenario applies \
         the dTL/dt impulse as a jump of the acceleration and integrates by the trapezoidal \
         rule; without the dTL/dt term (`dtl_dt: ignore`) it gives the figures shown beside \
         the C's. Their rates are compared, not their figures."
    );
    if let Some(path) = &args.json {
        report.rows.append(&mut table.rows);
        match report.write_json(path) {
            Ok(()) => eprintln!("wrote {}", path.display()),
            Err(e) => {
                eprintln!("{e:#}");
                std::process::exit(1);
            }
        }
    }
}
