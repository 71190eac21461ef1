//! Sampled-data mode against truth computed independently: the one-step matrices of
//! the linear TD and the HGTD under RK4 and Euler with the input held, built with
//! nalgebra, and the discrete-time transfer function `C·(zI − Φ)⁻¹·Γ` they give.

use std::f64::consts::TAU;

use nalgebra::{Complex, Matrix2, Vector2};
use sim::run::Sample;
use sim::spec::ScenarioSpec;

const WN: f64 = 200.0;
const ZETA: f64 = 0.7;
const TS: f64 = 0.002;

/// The HGTD of Table I: x1' = x2 − (a1/τ)(x1 − r), x2' = −(a2/τ)(x1 − r).
const HGTD: (f64, f64, f64) = (1.599, 280.8875, 0.0111);

fn scenario_of(method: &str, scheme: &str, frequency: f64, phase: f64) -> sim::Scenario {
    let spec: ScenarioSpec = serde_json::from_str(&format!(
        r#"{{ "name": "sampled", "signal": {{ "kind": "sine", "amplitude": 1, "frequency": {frequency} }},
             "mode": {{ "kind": "sampled", "ts": {TS}, "phase": {phase} }},
             "integrator": "{scheme}", "horizon": 1.0,
             "methods": [{{ "method": {method} }}] }}"#
    ))
    .expect("parses");
    spec.validate().expect("valid")
}

fn scenario(scheme: &str, frequency: f64, phase: f64) -> sim::Scenario {
    let m = format!(r#"{{ "kind": "linear_td", "wn": {WN}, "zeta": {ZETA} }}"#);
    scenario_of(&m, scheme, frequency, phase)
}

/// A and B of the linear TD.
fn linear_td() -> (Matrix2<f64>, Vector2<f64>) {
    (
        Matrix2::new(0.0, 1.0, -WN * WN, -2.0 * ZETA * WN),
        Vector2::new(0.0, WN * WN),
    )
}

/// A and B of the HGTD.
fn hgtd() -> (Matrix2<f64>, Vector2<f64>) {
    let (a1, a2, tau) = HGTD;
    let (g1, g2) = (a1 / tau, a2 / tau);
    (Matrix2::new(-g1, 1.0, -g2, 0.0), Vector2::new(g1, g2))
}

/// Φ and Γ of one step of `scheme` for the linear TD with r held over the step.
fn one_step(scheme: &str, h: f64) -> (Matrix2<f64>, Vector2<f64>) {
    one_step_of(linear_td(), scheme, h)
}

/// Φ and Γ of one step of `scheme` for x' = A·x + B·r with r held over the step.
fn one_step_of(
    (a, b): (Matrix2<f64>, Vector2<f64>),
    scheme: &str,
    h: f64,
) -> (Matrix2<f64>, Vector2<f64>) {
    let i = Matrix2::identity();
    let ha = a * h;
    match scheme {
        // RK4 on a linear system with a constant input is the 4th-order Taylor
        // polynomial of the exponential: Φ = Σ (hA)^k/k!, Γ = h·Σ (hA)^k/(k+1)! · B.
        "rk4" => {
            let ha2 = ha * ha;
            let ha3 = ha2 * ha;
            let phi = i + ha + ha2 / 2.0 + ha3 / 6.0 + ha3 * ha / 24.0;
            let gamma = (i + ha / 2.0 + ha2 / 6.0 + ha3 / 24.0) * b * h;
            (phi, gamma)
        }
        _ => (i + ha, b * h),
    }
}

fn run(s: &sim::Scenario) -> Vec<Sample> {
    let mut out = Vec::new();
    s.methods[0]
        .method
        .run(&s.grid(0), &mut out)
        .expect("bounded");
    out
}

#[test]
fn the_sampled_hgtd_is_the_recursion_of_its_one_step_matrices() {
    let (a1, a2, tau) = HGTD;
    let m = format!(r#"{{ "kind": "hgtd", "a1": {a1}, "a2": {a2}, "tau": {tau} }}"#);
    for scheme in ["rk4", "euler"] {
        let t0 = 1.1e-3;
        let s = scenario_of(&m, scheme, 3.0, t0);
        let (phi, gamma) = one_step_of(hgtd(), scheme, TS);
        let mut x: Vector2<f64> = Vector2::zeros();
        for q in &run(&s) {
            let tk = t0 + q.k as f64 * TS;
            assert!(
                (q.estimate - x[1]).abs() < 1e-9 * a2 / tau,
                "{scheme} k = {}",
                q.k
            );
            assert!((q.tracked - x[0]).abs() < 1e-9, "{scheme} k = {}", q.k);
            x = phi * x + gamma * (TAU * 3.0 * tk).sin();
        }
    }
}

#[test]
fn the_sampled_linear_td_is_the_recursion_of_its_one_step_matrices() {
    for scheme in ["rk4", "euler"] {
        let t0 = 0.37e-3;
        let s = scenario(scheme, 7.0, t0);
        let (phi, gamma) = one_step(scheme, TS);
        let mut x: Vector2<f64> = Vector2::zeros();
        let samples = run(&s);
        assert_eq!(samples.len(), 500);
        for q in &samples {
            let tk = t0 + q.k as f64 * TS;
            assert!((q.t - tk).abs() < 1e-15);
            assert!(
                (q.estimate - x[1]).abs() < 1e-9 * WN,
                "{scheme} k = {}",
                q.k
            );
            assert!((q.tracked - x[0]).abs() < 1e-9, "{scheme} k = {}", q.k);
            x = phi * x + gamma * (TAU * 7.0 * tk).sin();
        }
    }
}

/// In steady state the estimate on r_k = sin(ω·t_k) is Im(H(e^{jωTs})·e^{jω·t_k}),
/// H(z) = C·(zI − Φ)⁻¹·Γ with C = [0 1]: to 1e-9 of the derivative's scale ω·|H|.
#[test]
fn the_sampled_linear_td_has_the_discrete_transfer_function_of_its_scheme() {
    for scheme in ["rk4", "euler"] {
        let (phi, gamma) = one_step(scheme, TS);
        for f in [1.0, 10.0, 31.8, 100.0, 240.0] {
            let s = scenario(scheme, f, 0.0);
            let w = TAU * f;
            let z = Complex::new((w * TS).cos(), (w * TS).sin());
            let m = Matrix2::from_fn(|r, c| {
                Complex::new(if r == c { 1.0 } else { 0.0 }, 0.0) * z
                    - Complex::new(phi[(r, c)], 0.0)
            });
            let inv = m.try_inverse().expect("z is not an eigenvalue of Φ");
            let g = gamma.map(|v| Complex::new(v, 0.0));
            let hz = (inv * g)[1];
            for q in run(&s).iter().filter(|q| q.t >= 0.5) {
                let want = (hz * Complex::new((w * q.t).cos(), (w * q.t).sin())).im;
                assert!(
                    (q.estimate - want).abs() < 1e-9 * WN.max(hz.norm()),
                    "{scheme} {f} Hz t = {}: {} vs {want}",
                    q.t,
                    q.estimate
                );
            }
        }
    }
}

/// Random sampling phase: seeded, in [0, Ts), and the indices are taken at t0 + k·Ts.
#[test]
fn a_seeded_random_phase_is_reproducible_and_within_the_period() {
    let make = |seed: u64| -> sim::Scenario {
        let spec: ScenarioSpec = serde_json::from_str(&format!(
            r#"{{ "name": "p", "signal": {{ "kind": "sine", "amplitude": 1, "frequency": 1 }},
                 "mode": {{ "kind": "sampled", "ts": {TS}, "random_phase_seed": {seed} }},
                 "horizon": 1.0,
                 "methods": [{{ "method": {{ "kind": "linear_td", "wn": {WN}, "zeta": {ZETA} }} }}] }}"#
        ))
        .unwrap();
        spec.validate().unwrap()
    };
    let phase = |s: &sim::Scenario| match s.mode {
        sim::stepping::Mode::Sampled { phase, .. } => phase,
        sim::stepping::Mode::Continuous => panic!("sampled"),
    };
    let (a, b, c) = (make(5), make(5), make(6));
    assert_eq!(phase(&a), phase(&b));
    assert_ne!(phase(&a), phase(&c));
    for s in [&a, &c] {
        assert!((0.0..TS).contains(&phase(s)));
        assert_eq!(s.grid(0).time(0), phase(s));
    }
}
