//! Invariants of the closed loop that do not depend on the paper's figures.

use sim::control_spec::ControlScenarioSpec;
use sim::plant::{PlantParams, PmdcParams};

fn spec(config: &str) -> ControlScenarioSpec {
    let path = format!("{}/../../configs/{config}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

const PAPER: &str = "iadrc/paper_pmdc.json";

/// The reported total disturbance is ÿ − b0·u, checked against a central difference of the
/// simulated ẏ (so against the trajectory, not against the model's formula), with b0 ≠ b,
/// Coulomb friction and a torque ramp so that every term of f is exercised.
#[test]
fn total_disturbance_is_the_acceleration_not_explained_by_b0_u() {
    let mut sp = spec(PAPER);
    sp.step = 1e-4;
    sp.output_interval = 1e-4;
    assert_eq!(sp.plant, PlantParams::default(), "the paper's motor");
    sp.plant = PlantParams::Pmdc(PmdcParams {
        fc: 0.3,
        ..PmdcParams::PAPER
    });
    sp.controller.b0 = Some(2.5);
    sp.torque = serde_json::from_str(
        r#"{ "kind": "piecewise_linear", "points": [[2, 0], [3, 2], [4, 1]] }"#,
    )
    .unwrap();
    let s = sp.validate().unwrap();
    let (trace, _) = s.trace().unwrap();
    let q = &trace.samples;
    let h = s.step;
    let mut d: Vec<f64> = (1..q.len() - 1)
        .map(|k| {
            let ydd = (q[k + 1].ydot - q[k - 1].ydot) / (2.0 * h);
            (ydd - 2.5 * q[k].u - q[k].total_disturbance).abs()
        })
        .collect();
    d.sort_by(f64::total_cmp);
    // The central difference is O(h²) where ÿ is smooth; it is off only within a few steps
    // of a kink of ÿ (the torque breakpoints, sgn(y) at t = 0, and the instants where an
    // error of the INLSEF crosses 0 and sig(e, α < 1) has an infinite slope).
    let median = d[d.len() / 2];
    let p999 = d[d.len() * 999 / 1000];
    assert!(median < 1e-6, "median {median}");
    assert!(p999 < 2e-2, "99.9th percentile {p999}");
    let off = d.iter().filter(|v| **v > 1e-3).count();
    assert!(off < 50, "{off} of {} samples off by > 1e-3", d.len());
}

#[test]
fn the_actuator_limit_is_respected() {
    let mut sp = spec("adrc/linear_pmdc.json");
    sp.controller.u_max = Some(12.0);
    let (trace, m) = sp.validate().unwrap().trace().unwrap();
    assert!(m.max_abs_u <= 12.0);
    assert!(
        trace.samples.iter().any(|q| q.u == 12.0),
        "the limit is reached"
    );
    assert!(m.recovery_time.unwrap() < 1.0);
}

#[test]
fn measurement_noise_reaches_the_controller_only() {
    let mut sp = spec(PAPER);
    sp.noise = serde_json::from_str(r#"[{ "kind": "tone", "amplitude": 0.001, "frequency": 50 }]"#)
        .unwrap();
    let s = sp.validate().unwrap();
    let (trace, m) = s.trace().unwrap();
    let q = &trace.samples[1234];
    let n = 0.001 * (std::f64::consts::TAU * 50.0 * q.t).sin();
    assert!((q.y_measured - q.y - n).abs() < 1e-12);
    assert!(m.settling_time.unwrap() < 1.5 && m.recovery_time.unwrap() < 1.0);
    // a tone the step cannot resolve is refused, naming the field
    sp.noise = serde_json::from_str(r#"[{ "kind": "tone", "amplitude": 0.1, "frequency": 600 }]"#)
        .unwrap();
    let p = sp.validate().unwrap_err().0;
    assert_eq!(p[0].path, "noise[0].frequency", "{p:?}");
}

/// The impulse of dTL/dt at an ideal step is a jump of ẏ by b·(La/Kt)·ΔT; a fast ramp of the
/// same torque tends to the same trajectory, and dropping the term removes the jump.
#[test]
fn the_dtl_impulse_is_the_limit_of_a_fast_ramp() {
    let run = |torque: &str, dtl: &str| {
        let mut sp = spec(PAPER);
        sp.step = 1e-4;
        sp.output_interval = 1e-4;
        sp.torque = serde_json::from_str(torque).unwrap();
        sp.dtl_dt = serde_json::from_str(&format!("\"{dtl}\"")).unwrap();
        let (trace, _) = sp.validate().unwrap().trace().unwrap();
        // y at t = 5.2 s
        trace.samples[52_000].y
    };
    let step = r#"{ "kind": "step", "time": 5, "torque": 2 }"#;
    let ramp = r#"{ "kind": "step", "time": 5, "torque": 2, "rise_time": 0.001 }"#;
    let (with_jump, fast_ramp) = (run(step, "include"), run(ramp, "include"));
    let without = run(step, "ignore");
    assert!(
        (with_jump - fast_ramp).abs() < 2e-3,
        "{with_jump} vs {fast_ramp}"
    );
    assert!(
        (with_jump - without).abs() > 0.05,
        "{with_jump} vs {without}"
    );
}
