//! The paper's Tables II and III against `sond compare --json` at the paper's step:
//! SOND and RED within 2e-4 relative in ITAE and ITSE, HGTD within 1e-3 (τ as printed),
//! or equal to the paper's figure to the 6 decimals it prints.

use std::process::Command;

use serde_json::Value;

fn rows() -> Vec<Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "compare",
            "--json",
            "configs/paper/case1.json",
            "configs/paper/case2.json",
            // The base step is what is checked here; one halving keeps the test fast.
            "--set",
            "refinement.max_halvings=1",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    v["rows"].as_array().expect("rows").clone()
}

fn rel(ours: f64, paper: f64) -> f64 {
    (ours - paper).abs() / paper.abs()
}

#[test]
fn sond_red_and_hgtd_reproduce_itae_and_itse() {
    let rows = rows();
    assert_eq!(rows.len(), 12, "six methods in each of two cases");
    let mut checked = 0;
    for r in &rows {
        let method = r["method"].as_str().unwrap();
        let tol = match method {
            "SOND" | "RED" => 2e-4,
            "HGTD" => 1e-3,
            _ => continue,
        };
        for index in ["itae", "itse"] {
            let ours = r[index].as_f64().unwrap();
            let paper = r["paper"][index].as_f64().unwrap();
            // The paper prints 6 decimals: a figure as small as 0.000239 carries only
            // three digits, so agreement to its printed digits (half a unit of the 6th
            // decimal) also counts.
            let printed = (ours - paper).abs() <= 5e-7;
            assert!(
                rel(ours, paper) <= tol || printed,
                "{} {method} {index}: ours {ours} vs paper {paper} (tolerance {tol})",
                r["config"]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}

#[test]
fn approximations_are_marked_in_the_json() {
    for r in rows() {
        let method = r["method"].as_str().unwrap();
        let approx = r["approximation"].as_bool().unwrap();
        let is_stand_in = ["HCND*", "RCND*", "REUCAOD*"].contains(&method);
        assert_eq!(approx, is_stand_in, "{method}");
        assert_eq!(r["approximation_note"].is_string(), is_stand_in, "{method}");
        assert!(
            r["source"].as_str().unwrap().len() > 10,
            "{method} names its source"
        );
        // The existing fields stay.
        for f in [
            "config",
            "method",
            "mse",
            "iae",
            "itae",
            "itse",
            "converged",
            "refinement",
        ] {
            assert!(r.get(f).is_some(), "{method} has {f}");
        }
        assert!(r["refinement"]["trend"].is_array());
    }
}
