//! The step-halving report says what it sees: the change per halving, the observed
//! order, and a verdict that does not force convergence on a method that does not
//! converge in the classical sense.

use std::process::Command;

use serde_json::Value;

fn rows(config: &str) -> Vec<Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["compare", "--json", config])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["rows"].as_array().unwrap().clone()
}

fn row<'a>(rows: &'a [Value], method: &str) -> &'a Value {
    rows.iter().find(|r| r["method"] == method).unwrap()
}

#[test]
fn a_linear_method_converges_at_first_order_of_the_rectangle_rule() {
    // HGTD is linear and smooth: RK4 is 4th order, but the indices are rectangle-rule
    // sums over t_k, so they change by half as much on each halving (order ≈ 1).
    let rows = rows("configs/paper/case1.json");
    let rf = &row(&rows, "HGTD")["refinement"];
    assert_eq!(rf["trend_kind"], "converged_finer");
    let mse = rf["trend"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["index"] == "mse")
        .unwrap();
    for p in mse["orders"].as_array().unwrap() {
        let p = p.as_f64().unwrap();
        assert!((0.9..1.1).contains(&p), "observed order {p}");
    }
}

#[test]
fn the_sliding_mode_row_of_case_2_is_not_called_converged() {
    // Case 2: the finest steps begin to sample the 16 kHz tone, and RED's indices jump.
    let rows = rows("configs/paper/case2.json");
    let r = row(&rows, "RED");
    assert_eq!(r["converged"], false);
    let rf = &r["refinement"];
    assert_eq!(rf["trend_kind"], "not_shrinking");
    assert!(rf["converged_step"].is_null());
    let verdict = rf["verdict"].as_str().unwrap();
    assert!(verdict.starts_with("no classical convergence"), "{verdict}");
    assert!(
        verdict.contains("samples the noise differently"),
        "{verdict}"
    );
    let changes = rf["max_change_per_halving"].as_array().unwrap();
    assert_eq!(changes.len(), 6, "one change per halving");
}
