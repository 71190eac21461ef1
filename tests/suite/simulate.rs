//! `sond simulate` end to end: files written, errors reported, results table current (docs/results.md).

use std::process::{Command, Output};

const BUNDLED: [&str; 3] = [
    "configs/iadrc/paper_pmdc.json",
    "configs/adrc/classic_pmdc.json",
    "configs/adrc/linear_pmdc.json",
];

fn sond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("run sond")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn writes_the_time_series_the_metrics_and_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let plots = dir.path().join("plots");
    let o = sond(&[
        "simulate",
        BUNDLED[0],
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(out.join("iadrc-paper-pmdc.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,setpoint,v1,v2,y,y_measured,ydot,z1,z2,z3,total_disturbance,u,torque,e_setpoint,e0,e1"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10_001); // t = 0, 0.001, …, 10
    assert_eq!(rows.last().unwrap()[0], 10.0);
    assert!((rows.last().unwrap()[4] - 1.0).abs() < 1e-3);

    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("iadrc-paper-pmdc.metrics.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["converged"], true);
    assert_eq!(json["mode"], "continuous");
    assert!((json["b0"].as_f64().unwrap() - 1.7551).abs() < 1e-4);
    let m = &json["metrics"];
    for key in [
        "itae",
        "iae",
        "ise",
        "isu",
        "max_abs_u",
        "overshoot_percent",
    ] {
        assert!(m[key].as_f64().unwrap() >= 0.0, "{key}");
    }
    assert!(m["settling_time"].as_f64().unwrap() < 1.5);
    assert!(m["recovery_time"].as_f64().unwrap() < 1.0);
    for ext in ["svg", "png"] {
        let f = plots.join(format!("iadrc-paper-pmdc_fig9.{ext}"));
        assert!(
            std::fs::metadata(&f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
}

#[test]
fn invalid_configs_name_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "simulate",
        BUNDLED[0],
        "--out",
        dir.path().to_str().unwrap(),
        "--set",
        "plant.jeq=0",
        "--set",
        "controller.law.delta=-1",
        "--set",
        "mode={\"kind\":\"sampled\",\"period\":0.0015}",
    ]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    for want in [
        "3 problems",
        "plant.jeq: 0: must be > 0 kg·m²",
        "controller.law.delta: -1: must be > 0",
        "mode.period: 0.0015 s is not an integer multiple of step = 0.001 s",
    ] {
        assert!(err.contains(want), "{want} not in {err}");
    }
    let o = sond(&["simulate", BUNDLED[0], "--set", "controller.law.k13=1"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("controller.law"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_diverging_loop_is_reported_with_its_time_not_as_nan() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "simulate",
        BUNDLED[2],
        "--out",
        dir.path().to_str().unwrap(),
        "--set",
        "controller.observer.omega_o=5000",
    ]);
    assert!(!o.status.success());
    let out = text(&o.stdout);
    assert!(
        out.contains("FAILED: closed loop diverged at t = "),
        "{out}"
    );
    // the only NaN is the word in the message, never a figure
    assert!(!out.replace("became NaN", "").contains("NaN"), "{out}");
    let json = std::fs::read_to_string(dir.path().join("adrc-linear-pmdc.metrics.json")).unwrap();
    assert!(json.contains("diverged at t = "), "{json}");
}

#[test]
fn results_page_holds_the_current_controller_table() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["simulate"];
    args.extend(BUNDLED);
    args.extend(["--markdown", "--out", dir.path().to_str().unwrap()]);
    let o = sond(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    let results =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    assert!(
        results.contains(&table),
        "docs/results.md's controller table is stale; replace it with:\n{table}"
    );
}

/// simulate takes a tuned controller record: its scenario with the tuned gains (and with
/// `--reference` the config's own), whose figures give the record's costs.
#[test]
fn a_tuned_controller_record_runs_with_its_reference_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "simulate",
        "tuned/iadrc_pmdc.json",
        "--reference",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tuned/iadrc_pmdc.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let w = &record["config"]["objective"]["weights"];
    for (which, side) in [("tuned", "tuned"), ("ref", "reference")] {
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(
                dir.path()
                    .join(format!("iadrc-paper-pmdc_iadrc_pmdc_{which}.metrics.json")),
            )
            .unwrap(),
        )
        .unwrap();
        let m = &m["metrics"];
        let cost = w["itae"].as_f64().unwrap() * m["itae"].as_f64().unwrap()
            + w["isu"].as_f64().unwrap() * m["isu"].as_f64().unwrap();
        let want = record[side]["cost"].as_f64().unwrap();
        assert!(
            (cost - want).abs() <= 1e-9 * want,
            "{side}: {cost} vs {want}"
        );
    }
    assert!(
        text(&o.stdout).contains("IADRC (paper) tuned"),
        "{}",
        text(&o.stdout)
    );
    // a differentiator record is refused with the commands that run it
    let o = sond(&[
        "simulate",
        "tuned/sond_paper_case1.json",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("tunes a differentiator: `sond compare`"),
        "{}",
        text(&o.stderr)
    );
}

/// A config on the second plant (the mass–spring–damper) runs with its own units in the
/// table and the metrics record states no PMDC fields; configs on plants with other
/// signals are refused together, naming both files, before anything is written.
#[test]
fn a_second_plant_is_labelled_in_its_units_and_not_mixed_with_the_pmdc() {
    let msd = "configs/iadrc/mass_spring_damper.json";
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = sond(&["simulate", msd, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    for label in [
        "ITAE [m·s²]",
        "ISU [N²·s]",
        "max abs(u) [N]",
        "disturbance peak abs(r − y) [m]",
    ] {
        assert!(table.contains(label), "{label} in\n{table}");
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("iadrc-mass-spring-damper.metrics.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["converged"], true);
    assert_eq!(json["b0"], 1.0);
    assert!(
        json.get("fc").is_none() && json.get("dtl_dt").is_none(),
        "{json}"
    );

    let mixed = dir.path().join("mixed");
    let o = sond(&[
        "simulate",
        BUNDLED[0],
        msd,
        "--out",
        mixed.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    assert!(e.contains(msd) && e.contains(BUNDLED[0]), "{e}");
    assert!(e.contains("simulate them separately"), "{e}");
    assert!(!mixed.exists(), "nothing written");
}
