//! The batch closed loop (`ControlScenario::evaluate_many`, `sim::batch::control_batch`):
//! a lane of a batch equals the scalar `ControlScenario::evaluate` bit for bit, for every
//! block kind the tuning objectives tune, continuous and sampled, every integration
//! scheme, on every kernel the CPU has; a diverging lane leaves its neighbours alone; a
//! remainder (not a multiple of a kernel's width) and candidates of other block kinds
//! are right.

use serde_json::{json, Value};
use sim::adrc::{Controller, Law, Observer, Parameter, Tracking};
use sim::batch::Simd;
use sim::control_scenario::ControlScenario;
use sim::control_spec::ControlScenarioSpec;
use sim::Scheme;

/// The paper's loop as a document, shortened to 2 s (load step at 1 s), with a tone
/// on the measurement and a 20 % band (so that most candidates settle and recover), in
/// `mode` with the plant's scheme `scheme`.
fn document(mode: Value, scheme: Scheme) -> Value {
    let path = format!(
        "{}/../../configs/iadrc/paper_pmdc.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["horizon"] = json!(2.0);
    doc["torque"]["time"] = json!(1.0);
    doc["band"] = json!(0.2);
    doc["mode"] = mode;
    doc["integrator"] = json!(scheme.name());
    doc["noise"] = json!([{ "kind": "tone", "amplitude": 0.002, "frequency": 37.0, "phase": 0.3 }]);
    doc
}

fn build(doc: &Value) -> ControlScenario {
    let spec: ControlScenarioSpec = serde_json::from_value(doc.clone()).unwrap();
    spec.validate().unwrap()
}

/// A block's config object (`kind` and its parameters) with every parameter scaled by `f`.
fn scaled(kind: &str, params: Vec<Parameter>, f: f64) -> Value {
    let mut o = serde_json::Map::new();
    o.insert("kind".into(), json!(kind));
    for p in params {
        o.insert(p.name.into(), json!(p.value * f));
    }
    Value::Object(o)
}

/// `n` candidates of the given blocks, each the examples' gains scaled a little
/// differently (so that every lane has gains of its own), validated as a config is.
fn candidates(doc: &Value, t: &Tracking, l: &Law, o: &Observer, n: usize) -> Vec<Controller> {
    (0..n)
        .map(|j| {
            let f = 1.0 - 0.009 * j as f64;
            let mut d = doc.clone();
            d["controller"] = json!({
                "tracking": scaled(t.kind(), t.parameters(), f),
                "law": scaled(l.kind(), l.parameters(), f),
                "observer": scaled(o.kind(), o.parameters(), f),
                "b0": 1.7551 * (1.0 + 0.02 * j as f64),
                "u_max": 24.0,
            });
            build(&d).closed_loop.controller
        })
        .collect()
}

/// Results as their exact text: `{:?}` of an `f64` round-trips, so two results print
/// alike only if every figure has the same bits (−0 and 0 differ; a NaN prints alike).
fn bits<T: std::fmt::Debug>(r: &T) -> String {
    format!("{r:?}")
}

/// The scalar figures of each candidate: the scenario with its controller in place.
fn scalar(
    s: &ControlScenario,
    cs: &[Controller],
) -> Vec<Result<sim::control_metrics::ControlMetrics, sim::SimError>> {
    cs.iter()
        .map(|c| {
            let mut s = s.clone();
            s.closed_loop.controller = *c;
            s.evaluate(0)
        })
        .collect()
}

/// Every kernel of every instruction set the CPU has, each widest width (`Simd::Scalar`
/// last), saying which it lacks.
fn paths() -> Vec<(Simd, usize)> {
    let mut v = vec![];
    for simd in [Simd::Avx512, Simd::Avx2, Simd::Scalar] {
        if simd.resolve() != simd {
            eprintln!(
                "NOTE: this CPU lacks {simd:?}: its kernels are not compared here (they fall \
                 back to {:?})",
                simd.resolve()
            );
            continue;
        }
        // AVX-512's kernels are 4, 8 and 16 lanes wide, AVX2's 4 and 8
        let widths: &[usize] = match simd {
            Simd::Avx512 => &[4, 8, 16],
            Simd::Avx2 => &[4, 8],
            _ => &[4],
        };
        for &widest in widths {
            v.push((simd, widest));
        }
    }
    v
}

/// Every block kind, both modes, every scheme (of the plant, and of the sampled
/// controller): 19 candidates (a full piece and a remainder of each kernel), lane by lane
/// the scalar path's figures, bit for bit.
#[test]
fn every_lane_equals_the_scalar_path_bit_for_bit() {
    let schemes = Scheme::ALL;
    let mut case = 0;
    let (mut settled, mut recovered) = (0, 0);
    for t in Tracking::examples() {
        for l in Law::examples() {
            for o in Observer::examples() {
                let scheme = schemes[case % schemes.len()];
                let ctrl = schemes[(case / schemes.len() + 1) % schemes.len()];
                case += 1;
                for mode in [
                    json!({ "kind": "continuous" }),
                    json!({ "kind": "sampled", "period": 0.004, "scheme": ctrl.name() }),
                ] {
                    let doc = document(mode.clone(), scheme);
                    let s = build(&doc);
                    let cs = candidates(&doc, &t, &l, &o, 19);
                    let want = scalar(&s, &cs);
                    assert!(
                        want.iter().any(|m| m.is_ok()),
                        "{mode}: every candidate fails"
                    );
                    for m in want.iter().flatten() {
                        settled += m.settling_time.is_some() as usize;
                        recovered += m.recovery_time.is_some() as usize;
                    }
                    for (simd, widest) in paths() {
                        let got = s.evaluate_many_with(&cs, 0, simd, widest);
                        assert_eq!(
                            bits(&got),
                            bits(&want),
                            "{}+{}+{} {mode} {scheme:?}: {simd:?} ≤ {widest}",
                            t.kind(),
                            l.kind(),
                            o.kind()
                        );
                    }
                }
            }
        }
    }
    // the band's figures are compared where they are set, too
    assert!(settled > 100 && recovered > 100, "{settled} {recovered}");
}

/// A candidate that diverges (an observer far too fast for the step) is reported with
/// the scalar path's error and time; the candidates beside it keep their figures; one of
/// other block kinds in the batch goes alone and gets its own figures.
#[test]
fn a_diverging_lane_and_a_stranger_leave_their_neighbours_alone() {
    let doc = document(json!({ "kind": "continuous" }), Scheme::Rk4);
    let s = build(&doc);
    let [t, _, _, _] = &Tracking::examples()[..] else {
        panic!("four tracking kinds")
    };
    let law = &Law::examples()[0];
    let obs = &Observer::examples()[0];
    let mut cs = candidates(&doc, t, law, obs, 6);
    // the same block kinds and actuator limit as its neighbours, so that it runs in
    // their kernel (a lane that diverges while the others go on; 6 candidates also pad
    // the 8-lane kernel)
    let mut bad = doc.clone();
    bad["controller"]["u_max"] = json!(24.0);
    bad["controller"]["observer"]["beta1"] = json!(1e5);
    bad["controller"]["observer"]["beta2"] = json!(1e9);
    cs[2] = build(&bad).closed_loop.controller;
    let stranger = candidates(
        &doc,
        &Tracking::examples()[2],
        &Law::examples()[2],
        &Observer::examples()[1],
        1,
    );
    cs.push(stranger[0]);
    let want = scalar(&s, &cs);
    assert!(
        matches!(want[2], Err(sim::SimError::Diverged { .. })),
        "{:?}",
        want[2]
    );
    assert!(want.iter().enumerate().all(|(i, m)| i == 2 || m.is_ok()));
    for (simd, widest) in paths() {
        assert_eq!(
            bits(&s.evaluate_many_with(&cs, 0, simd, widest)),
            bits(&want),
            "{simd:?} ≤ {widest}"
        );
    }
    assert_eq!(bits(&s.evaluate_many(&cs, 0)), bits(&want));
    // alone, each is what it is in the batch
    for (c, w) in cs.iter().zip(&want) {
        assert_eq!(
            bits(&s.evaluate_many(std::slice::from_ref(c), 0)[0]),
            bits(w)
        );
    }
    assert!(s.evaluate_many(&[], 0).is_empty());
}
