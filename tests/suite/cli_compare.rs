//! `sond compare` end to end: the paper rows, the JSON shape, the aliasing guard,
//! and config errors that name the file, the field and the rule.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn compare_prints_the_sond_rows_beside_the_paper() {
    let o = sond(&[
        "compare",
        "configs/paper/case1.json",
        "configs/paper/case2.json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    // ITAE and ITSE of Tables II and III, ours and the paper's, side by side
    assert!(out.contains("0.081136   0.081136"), "{out}");
    assert!(out.contains("0.004204   0.004204"), "{out}");
    assert!(out.contains("0.017900   0.017900"), "{out}");
    assert!(out.contains("not converged at h = 0.002 s"), "{out}");
    assert!(out.contains("← converged"), "{out}");
    assert!(out.contains("WARNING (allow_aliasing)"), "{out}");
    assert!(out.contains("zero at every stage time"), "{out}");
}

#[test]
fn compare_json_has_the_documented_shape() {
    let o = sond(&["compare", "--json", "configs/paper/case1.json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    let row = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == "SOND")
        .expect("a SOND row");
    for key in [
        "config",
        "method",
        "mse",
        "iae",
        "itae",
        "itse",
        "converged",
        "refinement",
    ] {
        assert!(row.get(key).is_some(), "missing {key} in {row}");
    }
    assert_eq!(row["method"], "SOND");
    assert_eq!(row["converged"], false);
    assert!((row["itae"].as_f64().unwrap() - 0.081136).abs() < 1e-6);
    let r = &row["refinement"];
    assert!(r["converged_step"].as_f64().unwrap() < 0.002);
    let levels = r["levels"].as_array().unwrap();
    assert!(levels.len() >= 2);
    assert_eq!(levels[0]["step"], 0.002);
    assert_eq!(levels[1]["step"], 0.001);
    assert!(levels[0]["change_to_finer"]["itae"].as_f64().unwrap() > 0.01);
}

#[test]
fn overrides_are_applied_and_validated() {
    // a finer step changes the figures
    let o = sond(&[
        "compare",
        "--json",
        "configs/paper/case1.json",
        "--set",
        "step=0.001",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"][0]["step"], 0.001);
    // and an override is validated like the file
    let set = format!("methods.{}.method.rho=-1", sond_index());
    let o = sond(&["compare", "configs/paper/case1.json", "--set", &set]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    let field = format!("methods[{}].method.rho", sond_index());
    assert!(err.contains(&field) && err.contains("must be > 0"), "{err}");
    // the path an error names is a path --set takes: the same override, written so,
    // gives the same figures as the dotted one
    let dotted = format!("methods.{}.method.rho=20", sond_index());
    let bracketed = format!("methods[{}].method.rho=20", sond_index());
    let run = |set: &str| {
        let o = sond(&[
            "compare",
            "--json",
            "configs/paper/case1.json",
            "--set",
            set,
        ]);
        assert!(o.status.success(), "{set}: {}", text(&o).1);
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (a, b) = (run(&dotted), run(&bracketed));
    assert_eq!(a["rows"], b["rows"]);
    let row = |v: &serde_json::Value| v["rows"][sond_index()]["itae"].clone();
    let plain = sond(&["compare", "--json", "configs/paper/case1.json"]);
    let plain: serde_json::Value = serde_json::from_slice(&plain.stdout).unwrap();
    assert_ne!(row(&a), row(&plain), "rho=20 changes the SOND's ITAE");
}

#[test]
fn aliasing_guard_refuses_case2_unless_allowed() {
    let o = sond(&[
        "compare",
        "configs/paper/case2.json",
        "--set",
        "allow_aliasing=false",
    ]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("configs/paper/case2.json"), "{err}");
    assert!(err.contains("noise[0].frequency"), "{err}");
    assert!(err.contains("16000 Hz") && err.contains("250 Hz"), "{err}");
    assert!(err.contains("allow_aliasing"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Write `content` as a config in a temporary directory.
fn temp_config(dir: &Path, name: &str, content: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, content).unwrap();
    p
}

fn case1() -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper/case1.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Index of the SOND in the bundled case 1.
fn sond_index() -> usize {
    case1()["methods"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["method"]["kind"] == "sond")
        .expect("case 1 runs the SOND")
}

/// Case 1 with `edit` applied to its SOND entry's method, or to the whole document.
fn case1_with(edit: impl Fn(&mut serde_json::Value)) -> String {
    let mut v = case1();
    edit(&mut v);
    serde_json::to_string_pretty(&v).unwrap()
}

/// Every bad config fails with a non-zero exit, no panic, and a message that names
/// the file, the field and the rule.
#[test]
fn config_errors_name_file_field_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, String, Vec<&str>, Vec<&str>)> = vec![
        (
            "unknown_field.json",
            case1_with(|v| v["methods"][sond_index()]["method"]["gamma"] = 1.0.into()),
            vec![],
            vec!["unknown field `gamma`"],
        ),
        (
            "unknown_top.json",
            case1_with(|v| v["stepsize"] = 0.001.into()),
            vec![],
            vec!["unknown field `stepsize`"],
        ),
        (
            "a_too_big.json",
            case1_with(|v| v["methods"][sond_index()]["method"]["a"] = 1.0.into()),
            vec![],
            vec![".method.a", "0 < a < 1"],
        ),
        (
            "c_zero.json",
            case1_with(|v| v["methods"][sond_index()]["method"]["c"] = 0.0.into()),
            vec![],
            vec![".method.c", "must be > 0"],
        ),
        (
            "nan.json",
            case1_with(|_| ()),
            vec!["--set", "methods.5.method.b=NaN"],
            vec!["methods.5.method.b", "not a finite number"],
        ),
        (
            "malformed.json",
            "{ \"name\": \"x\", \"step\": 0.002,, }".to_string(),
            vec![],
            vec!["malformed JSON at line 1", "column"],
        ),
        (
            "wrong_type.json",
            case1_with(|v| v["step"] = "fast".into()),
            vec![],
            vec!["step", "invalid value: string \"fast\", expected a step in s (a number) or the string \"auto\""],
        ),
        (
            "bad_horizon.json",
            case1_with(|v| v["horizon"] = 2.0005.into()),
            vec![],
            vec!["horizon", "integer multiple of step"],
        ),
    ];
    for (name, content, extra, needles) in cases {
        let file = temp_config(dir.path(), name, &content);
        let mut args = vec!["compare", file.to_str().unwrap()];
        args.extend(extra);
        let o = sond(&args);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{name} was accepted");
        assert!(!err.contains("panicked"), "{name}: {err}");
        let shown = if name == "nan.json" { "--set" } else { name };
        assert!(err.contains(shown), "{name}: the file is not named: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` missing from: {err}");
        }
    }
}

#[test]
fn a_missing_file_is_named() {
    let o = sond(&["compare", "configs/paper/no_such_case.json"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("cannot read configs/paper/no_such_case.json"),
        "{err}"
    );
    assert!(err.contains("No such file"), "{err}");
}

#[test]
fn plots_are_written_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let o = sond(&["compare", "configs/paper/case1.json", "--plot", d]);
    assert!(o.status.success(), "{}", text(&o).1);
    for f in [
        "paper_case1_sond.svg",
        "paper_case1_sond.png",
        "paper_case1_overlay.png",
    ] {
        let len = std::fs::metadata(dir.path().join(f))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 10_000, "{f}: {len} bytes");
    }
}

/// A linear TD's estimate of a ramp's and of a held speed profile's slope is exact once its
/// transient has died (its response to a constant derivative has DC gain 1, and RK4 integrates
/// the first-order polynomial solution exactly): the new signal kinds' derivatives are the truth.
#[test]
fn a_linear_td_differentiates_ramps_and_profiles_exactly_in_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    let config = |name: &str, signal: serde_json::Value, start: f64, end: f64| -> PathBuf {
        let c = serde_json::json!({
            "name": name,
            "signal": signal,
            "step": 0.0005,
            "horizon": 2.0,
            "metrics": {"start": start, "end": end},
            "refinement": {"max_halvings": 1},
            "methods": [{"method": {"kind": "linear_td", "wn": 200.0, "zeta": std::f64::consts::FRAC_1_SQRT_2}}]
        });
        let p = dir.path().join(format!("{name}.json"));
        std::fs::write(&p, c.to_string()).unwrap();
        p
    };
    let ramp = config(
        "ramp",
        serde_json::json!({"kind": "polynomial", "coefficients": [0.3, 2.5], "time": 0.1}),
        0.5,
        2.0,
    );
    // inside the ramp down [1.0, 1.75) (slope −8), 0.25 s after its kink: e^(−ξωn·0.25) ≈ 4e-16;
    // against a wrong truth (0) the MSE would be 64
    let profile = config(
        "profile",
        serde_json::json!({"kind": "sum", "signals": [
            {"kind": "offset", "value": 0.2},
            {"kind": "piecewise_linear", "points": [[0.0, 0.0], [0.25, 0.0], [0.75, 10.0], [1.0, 10.0], [1.75, 4.0]]}
        ]}),
        1.25,
        1.5,
    );
    for p in [ramp, profile] {
        let o = sond(&["compare", p.to_str().unwrap(), "--json"]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let mse = v["rows"][0]["mse"].as_f64().unwrap();
        assert!(mse < 1e-20, "{}: MSE {mse:e}", p.display());
    }
}

#[test]
fn the_bundled_signal_config_runs() {
    let o = sond(&["compare", "configs/signals/encoder_speed_profile.json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("0.2 + piecewise linear through 6 points"),
        "{out}"
    );
}

/// compare and freq take a tuned record: its scenario with the tuned parameters, and with
/// `--reference` the reference ones beside them; the figures are the record's own.
#[test]
fn a_tuned_record_runs_in_compare_and_freq_with_its_reference_beside_it() {
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tuned/sond_converged_case1.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let o = sond(&[
        "compare",
        "tuned/sond_converged_case1.json",
        "--reference",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["method"], "SOND tuned");
    assert_eq!(rows[1]["method"], "SOND ref");
    // the objective is 1·ITAE on the scenario's own seed: compare gives the record's costs
    for (row, side) in [(&rows[0], "tuned"), (&rows[1], "reference")] {
        let want = record[side]["cost"].as_f64().unwrap();
        let got = row["itae"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "{side}: {got} vs {want}"
        );
    }
    // --set paths are the scenario's
    let o = sond(&[
        "compare",
        "tuned/sond_converged_case1.json",
        "--set",
        "step=0.000125",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["rows"][0]["step"], 0.000125);
    // freq analyses the tuned set (and the reference)
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "freq",
        "tuned/sond_converged_case1.json",
        "--reference",
        "--points",
        "5",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let csv = std::fs::read_to_string(dir.path().join("freq.csv")).unwrap();
    assert!(
        csv.contains("SOND tuned") && csv.contains("SOND ref"),
        "{csv}"
    );
    // a controller record is refused with the command that runs it
    let o = sond(&["compare", "tuned/iadrc_pmdc.json"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("tunes a controller: `sond simulate`"), "{err}");
}
