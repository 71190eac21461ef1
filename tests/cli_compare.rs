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
