//! The IADRC on the registry's second plant, a mass–spring–damper
//! (`configs/iadrc/mass_spring_damper.json`): the paper's controller, its gains tuned for
//! the PMDC's speed loop, holds a position set-point on another plant through its
//! observer (b0 = the plant's 1/m), in continuous and in sampled mode; the loop run on the
//! registry's `AnyPlant` is the loop compiled for the plant's own type, bit for bit.

use sim::closed_loop::{ClosedLoop, ControlSample, Mode, Trace};
use sim::control_spec::ControlScenarioSpec;
use sim::plant::{AnyPlant, MassSpringDamper, MassSpringDamperParams, PlantParams};

fn spec() -> ControlScenarioSpec {
    let path = format!(
        "{}/../../configs/iadrc/mass_spring_damper.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// The bundled plant's parameters.
fn params(sp: &ControlScenarioSpec) -> MassSpringDamperParams {
    match &sp.plant {
        PlantParams::MassSpringDamper(p) => *p,
        other => panic!(
            "the config holds a mass–spring–damper, not {}",
            other.kind()
        ),
    }
}

/// The largest |f(sample)| over samples with from ≤ t < to.
fn worst(q: &[ControlSample], from: f64, to: f64, f: impl Fn(&ControlSample) -> f64) -> f64 {
    q.iter()
        .filter(|s| s.t >= from && s.t < to)
        .map(f)
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// It settles into the 2 % band and stays there before the load step and after its
/// recovery, and comes to rest where the static balance says: y = r, ẏ = 0 and
/// u = k·r − F (the spring's force and the load's, held by the controller's integral
/// action), with the observer's z3 on the actual total disturbance f = −(k/m)·r + F/m.
#[test]
fn the_iadrc_settles_the_position_to_its_set_point_and_rejects_the_load() {
    let sp = spec();
    let p = params(&sp);
    let s = sp.validate().unwrap();
    assert_eq!(
        s.closed_loop.controller.b0,
        1.0 / p.mass,
        "b0 is the plant's b"
    );
    let (trace, m) = s.trace().unwrap();
    let q = &trace.samples;
    let r = sp.setpoint.value;
    let load = s.closed_loop.torque.value(s.horizon());
    assert!(load < 0.0, "a load that pushes back");
    let band = s.band * r.abs();
    assert!(m.settling_time.unwrap() < 1.0, "{:?}", m.settling_time);
    assert!(worst(q, 1.0, 5.0, |s| s.error()) < band);
    assert!(worst(q, 5.0 + 1.0, 10.01, |s| s.error()) < band);
    assert!(m.recovery_time.is_some(), "back in the band after the load");
    let end = q.last().unwrap();
    assert!((end.y - r).abs() < 1e-4, "y = {}", end.y);
    assert!(end.ydot.abs() < 1e-4, "ẏ = {}", end.ydot);
    let u_static = p.stiffness * r - load;
    assert!(
        (end.u - u_static).abs() < 1e-2,
        "u = {} vs {u_static}",
        end.u
    );
    let f_static = -p.stiffness / p.mass * r + load / p.mass;
    assert!((end.total_disturbance - f_static).abs() < 1e-3);
    assert!((end.z3 - f_static).abs() < 1e-2, "z3 = {}", end.z3);
    // the step-halving check converges at the configured step
    assert!(s.assess().unwrap().base_converged());
}

/// The same, with the controller sampled at 1 kHz (Euler, zero-order hold).
#[test]
fn sampled_at_1_khz_it_settles_too() {
    let mut sp = spec();
    sp.mode = serde_json::from_str(r#"{ "kind": "sampled", "period": 0.001 }"#).unwrap();
    let s = sp.validate().unwrap();
    assert!(matches!(s.closed_loop.mode, Mode::Sampled { .. }));
    let (trace, m) = s.trace().unwrap();
    let r = sp.setpoint.value;
    assert!(m.settling_time.unwrap() < 1.0);
    assert!(worst(&trace.samples, 6.0, 10.01, |s| s.error()) < s.band * r.abs());
    let end = trace.samples.last().unwrap();
    assert!((end.y - r).abs() < 1e-3, "y = {}", end.y);
}

/// `ClosedLoop<MassSpringDamper>` (the plant's own type) and the scenario's
/// `ClosedLoop<AnyPlant>` (one match per run) give the same samples, bit for bit.
#[test]
fn the_registry_dispatch_runs_the_plants_own_loop() {
    let s = spec().validate().unwrap();
    let l = &s.closed_loop;
    let AnyPlant::MassSpringDamper(plant) = l.plant else {
        panic!("the config holds a mass–spring–damper");
    };
    let own: ClosedLoop<MassSpringDamper> = ClosedLoop {
        plant,
        controller: l.controller,
        setpoint: l.setpoint,
        torque: l.torque.clone(),
        dtl: l.dtl,
        noise: l.noise.clone(),
        mode: l.mode,
        scheme: l.scheme,
    };
    let run = |f: &dyn Fn(&mut Trace)| {
        let mut t = Trace {
            every: 1,
            samples: Vec::new(),
        };
        f(&mut t);
        t.samples
    };
    let a = run(&|t| l.run(s.step, s.steps, t).unwrap());
    let b = run(&|t| own.run(s.step, s.steps, t).unwrap());
    assert_eq!(a.len(), s.steps + 1);
    assert!(a == b, "the two runs differ");
}

/// Bad parameters are all named with the field under `plant`, and a missing one is a
/// parse error naming it.
#[test]
fn bad_parameters_are_named() {
    let mut sp = spec();
    sp.plant = PlantParams::MassSpringDamper(MassSpringDamperParams {
        mass: -1.0,
        damping: f64::NAN,
        stiffness: -2.0,
    });
    let problems = sp.validate().unwrap_err().0;
    let paths: Vec<_> = problems.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(
        paths,
        ["plant.mass", "plant.damping", "plant.stiffness"],
        "{problems:?}"
    );
    let e = serde_json::from_str::<PlantParams>(r#"{ "kind": "mass_spring_damper", "mass": 1 }"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing field `damping`"), "{e}");
}
