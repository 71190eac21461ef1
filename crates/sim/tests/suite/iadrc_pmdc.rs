//! Acceptance tests of the IADRC on the PMDC motor, on the bundled configs.

use sim::closed_loop::ControlSample;
use sim::control_scenario::ControlScenario;
use sim::control_spec::ControlScenarioSpec;
use sim::plant::{AnyPlant, PlantParams, Pmdc, PmdcParams};
use sim::SimError;

fn spec(config: &str) -> ControlScenarioSpec {
    let path = format!("{}/../../configs/{config}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn scenario(config: &str) -> ControlScenario {
    spec(config).validate().unwrap()
}

fn worst(samples: &[ControlSample], from: f64, to: f64, f: impl Fn(&ControlSample) -> f64) -> f64 {
    samples
        .iter()
        .filter(|s| s.t >= from && s.t < to)
        .map(f)
        .fold(0.0, |m, v| m.max(v.abs()))
}

const PAPER: &str = "iadrc/paper_pmdc.json";

#[test]
fn paper_gains_settle_on_the_set_point_and_recover_from_the_torque_step() {
    let s = scenario(PAPER);
    let (trace, m) = s.trace().unwrap();
    let settle = m.settling_time.expect("settles before the disturbance");
    assert!(settle < 1.5, "settling time {settle}");
    // within 2 % from the settling time up to the torque step…
    assert!(worst(&trace.samples, settle, 5.0, |q| q.y - 1.0) <= 0.02);
    // …the step throws it out of the band…
    let peak = m.disturbance_peak.unwrap();
    assert!(peak > 0.02 && peak < 0.5, "disturbance peak {peak}");
    // …and it comes back within a bounded time and stays to the end.
    let rec = m.recovery_time.expect("recovers");
    assert!(rec < 1.0, "recovery time {rec}");
    assert!(worst(&trace.samples, 5.0 + rec, 10.01, |q| q.y - 1.0) <= 0.02);
    // no steady-state error at the end, with the torque on
    assert!(worst(&trace.samples, 9.0, 10.01, |q| q.y - 1.0) < 1e-4);
}

#[test]
fn the_observer_follows_the_plant_once_converged() {
    let s = scenario(PAPER);
    let (trace, _) = s.trace().unwrap();
    let q = &trace.samples;
    // z1 follows y from early on; z2 and z3 converge more slowly (the SMESO's slow pole).
    for (from, to) in [(1.0, 5.0), (6.0, 10.01)] {
        assert!(
            worst(q, from, to, |s| s.z1 - s.y) < 1e-3,
            "z1 on [{from}, {to})"
        );
    }
    for (from, to) in [(3.0, 5.0), (8.0, 10.01)] {
        assert!(
            worst(q, from, to, |s| s.z2 - s.ydot) < 2e-3,
            "z2 on [{from}, {to})"
        );
        let e3 = worst(q, from, to, |s| s.z3 - s.total_disturbance);
        assert!(e3 < 0.05, "z3 − f on [{from}, {to}): {e3}");
    }
    // …and the actual total disturbance is the plant model's: at rest on the set-point
    // before the torque, f = −a1·y + (b − b0)·u = −a1 (b0 = b).
    let p = Pmdc::new(PmdcParams::PAPER).unwrap();
    assert_eq!(s.closed_loop.plant, AnyPlant::Pmdc(p));
    assert!((q[4900].total_disturbance + p.a1()).abs() < 1e-3);
}

#[test]
fn the_default_step_is_converged() {
    let r = scenario(PAPER).assess().unwrap();
    assert!(r.base_converged(), "{:?}", r.levels[0].change_to_finer);
}

/// The figures converge at second order on halving (the trapezoidal quadrature of |e| and
/// the non-smooth sig terms cap RK4's fourth): each change is about a quarter of the last.
#[test]
fn step_halving_converges_at_second_order() {
    let s = scenario(PAPER);
    let itae: Vec<f64> = (0..4).map(|k| s.evaluate(k).unwrap().itae).collect();
    let d: Vec<f64> = itae.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
    for w in d.windows(2) {
        let ratio = w[0] / w[1];
        assert!((3.0..6.0).contains(&ratio), "ratio {ratio}, changes {d:?}");
    }
}

#[test]
fn baselines_settle_and_recover() {
    for config in ["adrc/classic_pmdc.json", "adrc/linear_pmdc.json"] {
        let (trace, m) = scenario(config).trace().unwrap();
        let settle = m.settling_time.unwrap();
        assert!(
            worst(&trace.samples, settle, 5.0, |q| q.y - 1.0) <= 0.02,
            "{config}"
        );
        let rec = m.recovery_time.unwrap();
        assert!(rec < 1.0, "{config}: {rec}");
        assert!(worst(&trace.samples, 9.0, 10.01, |q| q.z3 - q.total_disturbance) < 1e-2);
    }
}

#[test]
fn sampled_controller_with_zero_order_hold_also_works() {
    let mut sp = spec(PAPER);
    sp.step = 1e-4;
    sp.output_interval = 1e-4;
    sp.mode = serde_json::from_str(r#"{ "kind": "sampled", "period": 0.001 }"#).unwrap();
    let s = sp.validate().unwrap();
    let (trace, m) = s.trace().unwrap();
    assert!(m.settling_time.unwrap() < 1.5);
    assert!(m.recovery_time.unwrap() < 1.0);
    // u is held: constant across the ten plant steps of each period
    let held = trace.samples[..20]
        .windows(2)
        .filter(|w| w[0].u != w[1].u)
        .count();
    assert!(
        held <= 2,
        "u changed {held} times in 20 samples at Ts = 10 h"
    );
    let (_, cont) = scenario(PAPER).trace().unwrap();
    assert!(
        (m.iae - cont.iae).abs() < 0.05 * cont.iae,
        "{} vs {}",
        m.iae,
        cont.iae
    );
}

#[test]
fn invalid_parameters_are_all_named() {
    let mut sp = spec(PAPER);
    sp.plant = PlantParams::Pmdc(PmdcParams {
        ra: -1.0,
        ..PmdcParams::PAPER
    });
    sp.step = 0.003; // 10 s is not a multiple
    sp.controller.b0 = Some(0.0);
    sp.controller.observer = serde_json::from_str(
        r#"{ "kind": "smeso", "k_alpha": 0.75, "alpha": 1.5, "k_beta": 1.86, "beta": 0.03,
             "beta1": 19.4, "beta2": 1084.9, "beta3": 0 }"#,
    )
    .unwrap();
    sp.controller.tracking =
        serde_json::from_str(r#"{ "kind": "sond", "a": 1.5, "b": 4.5, "c": 12.7, "rho": -1 }"#)
            .unwrap();
    sp.controller.law = serde_json::from_str(r#"{ "kind": "pd", "omega_c": 0 }"#).unwrap();
    let problems = sp.validate().unwrap_err().0;
    let paths: Vec<_> = problems.iter().map(|p| p.path.as_str()).collect();
    for want in [
        "plant.ra",
        "horizon",
        "controller.b0",
        "controller.tracking.a",
        "controller.tracking.rho",
        "controller.law.omega_c",
        "controller.observer.alpha",
        "controller.observer.beta3",
    ] {
        assert!(paths.contains(&want), "{want} missing from {problems:?}");
    }
    let alpha = problems
        .iter()
        .find(|p| p.path == "controller.observer.alpha")
        .unwrap();
    assert!(alpha.message.contains("0 < alpha < 1"), "{}", alpha.message);
    // unknown fields are refused at parse time
    let typo = r#"{ "kind": "leso", "omega": 50 }"#;
    assert!(serde_json::from_str::<sim::control_spec::ObserverSpec>(typo).is_err());
}

#[test]
fn a_diverging_loop_is_reported_with_its_time() {
    let mut sp = spec("adrc/linear_pmdc.json");
    // The observer's error dynamics have a triple pole at −ωo; h·ωo = 5 lies outside RK4's
    // real stability interval (−2.785, 0), so the observer blows up.
    sp.controller.observer =
        serde_json::from_str(r#"{ "kind": "leso", "omega_o": 5000 }"#).unwrap();
    let s = sp.validate().unwrap();
    match s.trace() {
        Err(SimError::Diverged { t, .. }) => assert!(t > 0.0 && t < 10.0, "{t}"),
        Ok((_, m)) => panic!("expected divergence, got a finished run: {m:?}"),
        Err(e) => panic!("expected divergence, got {e}"),
    }
    assert!(matches!(s.assess(), Err(SimError::Diverged { .. })));
}
