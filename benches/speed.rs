//! `cargo bench --bench speed`: the figures of the speed issue, measured in one run on
//! one machine, printed as a Markdown table (pasted into the README).
//!
//! SOND case-1 cost evaluations per second per core (one thread) on the scalar and the
//! batch path, beside the C reference `benches/c/sond_limit.c` built here with
//! `cc -O3 -march=native`; IADRC evaluations per second; the wall time of a
//! 40-particle × 200-iteration PSO on 1 and on 2 threads, and whether the two cores slow
//! each other down when both compute; the peak resident memory of `sond tune` on its
//! default.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use sim::batch::Simd;
use sim::metrics::MetricWindow;
use sim::noise::Noise;
use sim::signal::Signal;
use sim::{InputGrid, Method, Scheme, Sond, SondParams};

use common::{job, pso_run};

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

/// The C reference, built with the system compiler.
fn c_reference() -> Result<std::path::PathBuf, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("benches/c/sond_limit.c");
    let out_dir = root.join("target/speed");
    std::fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let exe = out_dir.join("sond_limit");
    let built = Command::new("cc")
        .args(["-O3", "-march=native", "-o"])
        .arg(&exe)
        .arg(&src)
        .arg("-lm")
        .status()
        .map_err(|e| format!("cc: {e}"))?;
    if !built.success() {
        return Err(format!("cc could not build {}", src.display()));
    }
    Ok(exe)
}

/// One run of the C reference (about a second): its printed rate.
fn c_rate(exe: &Path) -> Result<f64, String> {
    let o = Command::new(exe).output().map_err(|e| e.to_string())?;
    parse_c_rate(&String::from_utf8_lossy(&o.stdout))
}

/// The rate in the C reference's output.
fn parse_c_rate(text: &str) -> Result<f64, String> {
    // "C -O3 scalar limit: 16134 evals/s per core (...)"
    text.split("limit:")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("unexpected output: {text}"))
}

/// Two runs of the C reference at once (on two cores, if the machine has them): the
/// slower one's printed rate. Both are waited for before either is read.
fn c_rate_pair(exe: &Path) -> Result<f64, String> {
    let spawn = || {
        Command::new(exe)
            .stdout(std::process::Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())
    };
    let a = spawn()?;
    let b = spawn();
    let a = a.wait_with_output().map_err(|e| e.to_string())?;
    let b = b?.wait_with_output().map_err(|e| e.to_string())?;
    let (a, b) = (
        &String::from_utf8_lossy(&a.stdout),
        &String::from_utf8_lossy(&b.stdout),
    );
    Ok(parse_c_rate(a)?.min(parse_c_rate(b)?))
}

/// The rate (as [`rate`]) of two threads running at the same time, each its own copy of
/// the work from `make`: the slower thread's, since a 2-thread PSO iteration waits for
/// its slower half.
fn rate_pair<F: FnMut() + Send>(budget: Duration, n: usize, make: impl Fn() -> F) -> f64 {
    let barrier = std::sync::Barrier::new(2);
    let barrier = &barrier;
    let (f, g) = (make(), make());
    // one thread spawned, the other this one: a failed spawn leaves nobody at the barrier
    std::thread::scope(|s| {
        let b = s.spawn(move || {
            barrier.wait();
            rate(budget, n, g)
        });
        barrier.wait();
        let a = rate(budget, n, f);
        a.min(b.join().unwrap())
    })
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

/// Wall times of PSO runs (`particles` × 200 iterations, no early stop) on 1 and on 2
/// threads: `rounds` rounds, each a block of `block` timed runs on 1 thread and then on 2,
/// each block after one untimed run; the median and the best of each thread count.
///
/// In blocks, because a core left idle for a 1-thread run starts the next 2-thread run
/// slow: in five runs of 15 PSO runs per thread count, the 2-thread median was 0.59 and
/// 0.74 of the 1-thread one taken run by run in turns, 0.49, 0.60 and 0.62 in blocks. A tuning
/// job spends its whole run in the second state. The rounds take the thread counts in
/// turns, so that a load on the machine that comes and goes meets both alike.
struct PsoTimes {
    median: [f64; 2],
    best: [f64; 2],
}

fn pso_times(j: &tune::Job, particles: usize, rounds: usize, block: usize) -> PsoTimes {
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        })
        .collect();
    let once = |pool: &rayon::ThreadPool| {
        let t = Instant::now();
        pso_run(j, particles, pool);
        t.elapsed().as_secs_f64()
    };
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..rounds {
        for (k, pool) in pools.iter().enumerate() {
            once(pool);
            for _ in 0..block {
                times[k].push(once(pool));
            }
        }
    }
    let mut out = PsoTimes {
        median: [0.0; 2],
        best: [0.0; 2],
    };
    for (k, t) in times.iter_mut().enumerate() {
        out.median[k] = median(t); // sorts `t`
        out.best[k] = t[0];
    }
    out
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

/// Seconds one thread's kernels take for `n` candidates, pieced as `sim::batch` pieces
/// them (the widest kernel, a remainder in the narrowest that holds it), from the measured
/// rates of `simd`'s kernels (lanes, evaluations per second).
fn kernel_seconds(n: usize, rates: &[(usize, f64)]) -> f64 {
    let widest = rates.last().map_or(1, |r| r.0);
    let call = |piece: usize| {
        let &(w, r) = rates
            .iter()
            .find(|r| r.0 >= piece)
            .unwrap_or(rates.last().expect("a kernel"));
        w as f64 / r
    };
    (0..n.div_ceil(widest))
        .map(|i| call(widest.min(n - i * widest)))
        .sum()
}

/// The median (the upper one of an even count), sorting `v`. Panics on an empty slice.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn yes(ok: bool) -> &'static str {
    if ok {
        "yes"
    } else {
        "**no**"
    }
}

fn main() {
    // `cargo bench` passes --bench; a plain run needs no arguments either.
    let (grid, window) = case1();
    let sond = Sond::new(SondParams::PAPER).unwrap();
    let method = Method::Sond(sond);
    let simd = Simd::Auto.resolve();
    let widest = simd.widest();
    let eight = vec![sond; 8];
    let full = vec![sond; 240];

    // The C reference and the SOND rates, measured in turns (best of 5 rounds each), so
    // that a load on the machine that comes and goes meets them alike.
    let exe = c_reference();
    let (mut c, mut scalar, mut batch8, mut batch, mut libm) = (None, 0f64, 0f64, 0f64, 0f64);
    // One thread's share of a 40-particle swarm alone and on both cores at once, and the
    // C reference likewise: whether the cores slow each other down, which no code of
    // ours could remove. Taken as the median of paired measurements, each pair close in
    // time, since the machine's speed moves from minute to minute.
    let share = vec![sond; 20];
    let (mut share_slowdown, mut c_slowdown) = (Vec::new(), Vec::new());
    let share_run = || {
        || {
            std::hint::black_box(sim::batch::sond_batch(
                std::hint::black_box(&share),
                &grid,
                window,
            ));
        }
    };
    // and every kernel, on 240 candidates (a multiple of every width)
    let many = vec![sond; 240];
    let mut widths: Vec<(Simd, usize, f64)> = [Simd::Avx512, Simd::Avx2]
        .into_iter()
        .filter(|isa| isa.resolve() == *isa)
        .flat_map(|isa| isa.widths().iter().map(move |&w| (isa, w, 0.0)))
        .collect();
    let budget = Duration::from_millis(800);
    let two_cores = std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2;
    let share_window = budget / 8;
    for round in 0..5 {
        for (isa, w, best) in &mut widths {
            let r = rate(budget / 2, many.len(), || {
                std::hint::black_box(sim::batch::sond_batch_with(
                    std::hint::black_box(&many),
                    &grid,
                    window,
                    *isa,
                    *w,
                ));
            });
            *best = best.max(r);
        }
        if let Ok(exe) = &exe {
            let measured = if two_cores {
                slowdown(round % 2 == 1, || c_rate(exe), || c_rate_pair(exe))
            } else {
                c_rate(exe).map(|r| (r, f64::NAN))
            };
            match measured {
                Ok((alone, slower)) => {
                    c = Some(c.map_or(alone, |b: f64| b.max(alone)));
                    if two_cores {
                        c_slowdown.push(slower);
                    }
                }
                Err(e) => eprintln!("C reference: {e}"),
            }
        }
        if two_cores {
            for k in 0..3 {
                let (_, s) = slowdown(
                    (round + k) % 2 == 1,
                    || Ok(rate(share_window, share.len(), share_run())),
                    || Ok(rate_pair(share_window, share.len(), share_run)),
                )
                .expect("a rate is always measured");
                share_slowdown.push(s);
            }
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
    let c = c.ok_or_else(|| exe.err().unwrap_or_else(|| "no run succeeded".into()));

    let iadrc = job("iadrc_pmdc");
    let spec = match &iadrc.spec.objective {
        tune::spec::ObjectiveSpec::Controller { scenario, .. } => scenario.validate().unwrap(),
        _ => unreachable!("iadrc_pmdc is a controller objective"),
    };
    // in turns, best of 3 rounds of 1 s each (as the SOND rates)
    let (mut iadrc_direct, mut iadrc_objective) = (0f64, 0f64);
    for _ in 0..3 {
        iadrc_direct = iadrc_direct.max(rate(Duration::from_secs(1), 1, || {
            std::hint::black_box(spec.evaluate(0).unwrap());
        }));
        iadrc_objective = iadrc_objective.max(rate(Duration::from_secs(1), 1, || {
            std::hint::black_box(tune::Objective::cost(&iadrc.objective, &iadrc.reference));
        }));
    }

    let sj = job("sond_paper_case1");
    let (p40, p48) = (pso_times(&sj, 40, 3, 5), pso_times(&sj, 48, 3, 5));
    let peak = tune_peak_mb();

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("| figure | measured | target | met |");
    println!("|---|---|---|---|");
    match c {
        Ok(c) => {
            println!("| SOND case 1, C reference (`sond_limit.c`, scalar, libm tanh), evaluations/s per core | {c:.0} | – | – |");
            println!(
                "| SOND case 1, scalar path, evaluations/s per core | {scalar:.0} ({:.2}× C) | ≥ 1× C | {} |",
                scalar / c,
                yes(scalar >= c)
            );
            println!(
                "| SOND case 1, batch path, one kernel of 8 lanes ({simd:?}), evaluations/s per core | {batch8:.0} ({:.2}× C) | ≥ 5× C | {} |",
                batch8 / c,
                yes(batch8 >= 5.0 * c)
            );
            println!(
                "| SOND case 1, batch path, its widest kernels (240 candidates in pieces of {widest} lanes), evaluations/s per core | {batch:.0} ({:.2}× C) | ≥ 5× C | {} |",
                batch / c,
                yes(batch >= 5.0 * c)
            );
            println!(
                "| SOND case 1, the C loop in Rust with libm tanh (for reference) | {libm:.0} ({:.2}× C) | – | – |",
                libm / c
            );
        }
        Err(e) => println!("| SOND case 1, C reference | not measured: {e} | – | – |"),
    }
    if !c_slowdown.is_empty() {
        println!(
            "| SOND case 1, C reference: time per evaluation of the slower of two copies running at once, against one alone (median of {} pairs) | {:.3}× | – | – |",
            c_slowdown.len(),
            median(&mut c_slowdown)
        );
    }
    println!(
        "| IADRC on the PMDC (10 s, h = 1 ms), evaluations/s per core: tuning objective vs direct `ControlScenario::evaluate` | {iadrc_objective:.1} vs {iadrc_direct:.1} ({:.2}×) | – | – |",
        iadrc_objective / iadrc_direct
    );
    let [t1, t2] = p40.median;
    let [b1, b2] = p40.best;
    println!(
        "| PSO 40 particles × 200 iterations, SOND case 1: wall time on 1 / 2 threads, median of 15 | {t1:.4} s / {t2:.4} s ({:.2}×); best {b1:.4} s / {b2:.4} s ({:.2}×) | 2 threads ≤ 0.55× | {} |",
        t2 / t1,
        b2 / b1,
        yes(t2 <= 0.55 * t1)
    );
    let rates: Vec<(usize, f64)> = widths
        .iter()
        .filter(|w| w.0 == simd)
        .map(|w| (w.1, w.2))
        .collect();
    if !rates.is_empty() {
        let estimate = |n: usize| kernel_seconds(n.div_ceil(2), &rates) / kernel_seconds(n, &rates);
        println!(
            "| the kernels' estimate of that ratio: one thread's share of 40 against all 40, timed from the kernel table below (no serial part, no hand-over) | {:.2}× (48 particles: {:.2}×) | – | – |",
            estimate(40),
            estimate(48)
        );
    }
    if !share_slowdown.is_empty() {
        println!(
            "| one thread's share of that swarm ({} candidates): time on the slower of two cores running it at once, against one core alone (median of {} pairs of {} s) | {:.3}× | – | – |",
            share.len(),
            share_slowdown.len(),
            share_window.as_secs_f64(),
            median(&mut share_slowdown)
        );
    }
    let [u1, u2] = p48.median;
    println!(
        "| the same with 48 particles (for reference) | {u1:.4} s / {u2:.4} s ({:.2}×); best {:.4} s / {:.4} s ({:.2}×) | – | – |",
        u2 / u1,
        p48.best[0],
        p48.best[1],
        p48.best[1] / p48.best[0]
    );
    match peak {
        Ok(mb) => println!(
            "| peak resident memory of `sond tune` (default) | {mb:.1} MB | ≤ 30 MB | {} |",
            yes(mb <= 30.0)
        ),
        Err(e) => {
            println!("| peak resident memory of `sond tune` | not measured: {e} | ≤ 30 MB | – |")
        }
    }
    println!();
    println!("| batch kernel | lanes | evaluations/s per core |");
    println!("|---|---:|---:|");
    for (isa, w, r) in &widths {
        println!("| {isa:?} | {w} | {r:.0} |");
    }
    println!();
    println!(
        "Measured on {cores} core(s); the SOND rates, the kernels' and the C reference the \
         best of 5 rounds taken in turns, the IADRC's best of 3; the two-core rows the median of \
         pairs (one alone and two at once, in alternating order) taken in those rounds; PSO on 1 and 2 threads 15 \
         runs each, in 3 rounds of a block of 5 per thread count."
    );
}
