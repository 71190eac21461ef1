//! `sond eval --f32`: the sampled-data rerun in both precisions and its index drift.

use std::process::Command;

use sim::metrics::Accumulator;
use sim::sampled::sampled_step;
use sim::spec::MethodParams;

fn sond(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

/// The double-precision indices are those of the Rust sampled step (input held over
/// each sample) computed here independently; single precision drifts from them by
/// float rounding only (the bundled SOND set: below 1e-4 relative on every index).
#[test]
fn f32_parity_reports_every_index_against_the_sampled_reference() {
    let path = "tuned/sond_converged_case1.json";
    let o = sond(&["eval", "--f32", "--ts", "0.0005", "--json", path]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let p = &v[0];
    assert_eq!(p["ts"], 0.0005);
    assert_eq!(p["samples"], 4000);

    let record: tune::TunedRecord = serde_json::from_str(
        &std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path))
            .unwrap(),
    )
    .unwrap();
    let tune::spec::ObjectiveSpec::Differentiator { scenario, .. } = &record.config.objective
    else {
        panic!("a differentiator record")
    };
    let sc = scenario.validate().unwrap();
    let mut obj = serde_json::Map::new();
    obj.insert("kind".into(), record.method.clone().into());
    for (k, x) in &record.tuned.parameters {
        obj.insert(k.clone(), (*x).into());
    }
    let params: MethodParams = serde_json::from_value(obj.into()).unwrap();
    let m = params.build().unwrap();
    let law = sim::sampled::Law::new(&params).unwrap();
    let ts = 0.0005;
    let mut acc = Accumulator::new(sc.window, ts);
    let mut x = [0.0; 2];
    for k in 0..4000 {
        let t = k as f64 * ts;
        let r = sc.measurement.measure(sc.signal.value(t), t);
        acc.push(t, sc.signal.derivative(t) - law.estimate(&x));
        x = sampled_step(&m, sc.scheme, t, &x, r, ts).expect("a two-number method");
    }
    let want = acc.finish();
    let idx = p["indices"].as_array().unwrap();
    let names: Vec<&str> = idx.iter().map(|d| d["index"].as_str().unwrap()).collect();
    assert_eq!(names, ["mse", "iae", "itae", "itse", "peak"]);
    let w = [
        want.mse,
        want.iae,
        want.itae,
        want.itse,
        want.peak_after_settle,
    ];
    for (d, w) in idx.iter().zip(w) {
        assert_eq!(d["f64"].as_f64().unwrap(), w, "{d}");
        let f32 = d["f32"].as_f64().unwrap();
        assert_ne!(f32, w, "single precision is a different computation: {d}");
        assert!(d["rel"].as_f64().unwrap() < 1e-4, "{d}");
    }
    assert!(
        p["max_estimate_drift"].as_f64().unwrap() < 1e-4 * p["estimate_scale"].as_f64().unwrap()
    );
}

#[test]
fn a_period_that_does_not_divide_the_horizon_is_refused() {
    let o = sond(&[
        "eval",
        "--f32",
        "--ts",
        "0.0007",
        "tuned/sond_paper_case1.json",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--ts 0.0007"));
}
