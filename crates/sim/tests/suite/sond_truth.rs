//! The SOND against truth it did not produce: the closed-form response of its
//! linearisation, and Lemma 1's Lyapunov function.

use rand::{rngs::StdRng, Rng, SeedableRng};
use sim::integrate::{rk4_step, StageInputs};
use sim::run::Sample;
use sim::signal::Signal;
use sim::{Differentiator, InputGrid, Method, Scheme, Sond, SondParams};

/// Closed-form derivative estimate of the *linearised* SOND driven by
/// r = A·sin(ωt) from rest:  x1'' + ρx1' + (ρ²b/c)x1 = (ρ²(1−a)/c)·r,
/// estimate = b/(1−a)·x1'. Particular solution from G(jω), homogeneous part fitted
/// to x1(0) = x1'(0) = 0.
fn linear_estimate(p: SondParams, amp: f64, w: f64, t: f64) -> f64 {
    let k = p.rho * p.rho * (1.0 - p.a) / p.c;
    let p1 = p.rho;
    let p0 = p.rho * p.rho * p.b / p.c;
    // G(jω) = k / (p0 − ω² + j·p1·ω)
    let (re, im) = (p0 - w * w, p1 * w);
    let mag = k / (re * re + im * im).sqrt();
    let phase = -im.atan2(re);
    let xp = |t: f64| amp * mag * (w * t + phase).sin();
    let dxp = |t: f64| amp * mag * w * (w * t + phase).cos();
    let sigma = -0.5 * p1;
    let wd = (p0 - 0.25 * p1 * p1).sqrt();
    let c1 = -xp(0.0);
    let c2 = (-dxp(0.0) - sigma * c1) / wd;
    // d/dt of e^{σt}(c1 cos ωd t + c2 sin ωd t)
    let e = (sigma * t).exp();
    let (s, c) = (wd * t).sin_cos();
    let dxh = e * (sigma * (c1 * c + c2 * s) + wd * (-c1 * s + c2 * c));
    p.b / (1.0 - p.a) * (dxp(t) + dxh)
}

#[test]
fn linear_region_matches_the_transfer_function() {
    let cases = [
        // (params, step, horizon): a well-damped set, and Table I (ωn ≈ 1119 rad/s, ξ ≈ 0.0086)
        (
            SondParams {
                a: 0.5,
                b: 1.0,
                c: 1.0,
                rho: 10.0,
            },
            1e-3,
            2.0,
        ),
        (SondParams::PAPER, 2e-5, 0.2),
    ];
    for (p, h, horizon) in cases {
        let (h, horizon): (f64, f64) = (h, horizon);
        let amp = 1e-6 * p.c; // keeps |tanh argument| ≪ 1
        let w = std::f64::consts::TAU;
        let signal = Signal::Sine {
            amplitude: amp,
            frequency: 1.0,
            phase: 0.0,
        };
        let steps = (horizon / h).round() as usize;
        let grid = InputGrid::sample(
            &signal,
            &sim::measurement::Measurement::clean(),
            Scheme::Rk4,
            h,
            steps,
        );
        let mut trace: Vec<Sample> = Vec::new();
        Method::Sond(Sond::new(p).unwrap())
            .run(&grid, &mut trace)
            .unwrap();
        let scale = amp * w; // amplitude of the true derivative
        let worst = trace
            .iter()
            .map(|s| (s.estimate - linear_estimate(p, amp, w, s.t)).abs() / scale)
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{p:?}: worst relative deviation {worst:e}");
        // and the transient is really there: the estimate starts at 0, the steady state at Aω
        assert!(trace[0].estimate == 0.0 && (trace[0].truth - scale).abs() < 1e-12 * scale);
    }
}

/// Lemma 1 with r = 0: V = ρ²(c/b)·ln cosh(b·x1/c) + ½·x2², V' = −ρ·x2² ≤ 0.
fn lyapunov(p: &SondParams, x: &[f64; 2]) -> f64 {
    let z = (p.b * x[0] / p.c).abs();
    // ln cosh z = z + ln(1 + e^{−2z}) − ln 2, without overflow
    let ln_cosh = z + (-2.0 * z).exp().ln_1p() - std::f64::consts::LN_2;
    p.rho * p.rho * (p.c / p.b) * ln_cosh + 0.5 * x[1] * x[1]
}

#[test]
fn lemma1_lyapunov_function_never_increases() {
    let mut rng = StdRng::seed_from_u64(20261212);
    let zero = StageInputs {
        start: 0.0,
        mid: 0.0,
        end: 0.0,
    };
    let mut sets = vec![SondParams::PAPER];
    for _ in 0..4 {
        sets.push(SondParams {
            a: rng.random_range(0.05..0.95),
            b: rng.random_range(0.5..200.0),
            c: rng.random_range(0.01..20.0),
            rho: rng.random_range(1.0..30.0),
        });
    }
    for p in sets {
        let sond = Sond::new(p).unwrap();
        let wn = sond.linearisation().unwrap().wn;
        let h = 0.01 / wn.max(p.rho); // resolves the fastest linear mode
        for _ in 0..8 {
            let mut x = [rng.random_range(-1.0..1.0), rng.random_range(-50.0..50.0)];
            let v0 = lyapunov(&p, &x);
            let mut v = v0;
            for k in 0..20_000 {
                x = rk4_step(&sond, k as f64 * h, &x, h, zero);
                let next = lyapunov(&p, &x);
                assert!(
                    next <= v + 1e-12 * v0,
                    "{p:?}: V rose from {v:e} to {next:e} at step {k}"
                );
                v = next;
            }
            assert!(v < 0.9 * v0, "{p:?}: V barely fell ({v0:e} → {v:e})");
        }
    }
}

/// The estimate y' with y = b/(1−a)·x1 obeys y'' = −(bρ²/(1−a))·tanh((1−a)(y − r)/c) − ρy',
/// so it depends on a, b, c only through b/(1−a) and (1−a)/c: a is redundant, and a
/// tuner cannot re-derive all of Table I. Two sets with the same combinations agree.
#[test]
fn sond_depends_on_a_b_c_only_through_two_combinations() {
    let p = SondParams::PAPER;
    let a2 = 0.5;
    let q = SondParams {
        a: a2,
        b: p.b / (1.0 - p.a) * (1.0 - a2),
        c: p.c / (1.0 - p.a) * (1.0 - a2),
        rho: p.rho,
    };
    let signal = Signal::Sine {
        amplitude: 1.0,
        frequency: 1.0,
        phase: 0.0,
    };
    let grid = InputGrid::sample(
        &signal,
        &sim::measurement::Measurement::clean(),
        Scheme::Rk4,
        1e-4,
        20_000,
    );
    let trace = |p: SondParams| {
        let mut t: Vec<Sample> = Vec::new();
        Method::Sond(Sond::new(p).unwrap())
            .run(&grid, &mut t)
            .unwrap();
        t
    };
    let (x, y) = (trace(p), trace(q));
    let worst = x
        .iter()
        .zip(&y)
        .map(|(s, t)| (s.estimate - t.estimate).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "{worst:e}");
    // and a set that changes one combination differs
    let z = trace(SondParams { c: p.c * 1.01, ..p });
    let moved = x
        .iter()
        .zip(&z)
        .map(|(s, t)| (s.estimate - t.estimate).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "{moved:e}");
}
