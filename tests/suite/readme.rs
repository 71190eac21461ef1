//! The tables of docs/results.md are the commands' output, never typed by hand.

use std::process::Command;

fn results() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap()
}

/// The text between `<!-- {tag}:start -->` and `<!-- {tag}:end -->`.
fn section(text: &str, tag: &str) -> String {
    let start = format!("<!-- {tag}:start -->\n");
    let end = format!("<!-- {tag}:end -->");
    let a = text
        .find(&start)
        .unwrap_or_else(|| panic!("docs/results.md lacks {start}"))
        + start.len();
    let b = text[a..]
        .find(&end)
        .unwrap_or_else(|| panic!("docs/results.md lacks {end}"))
        + a;
    text[a..b].to_string()
}

#[test]
fn tuning_table_is_the_output_of_sond_eval() {
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "eval",
            "tuned/sond_paper_case1.json",
            "tuned/sond_converged_case1.json",
            "tuned/sond_noise_spectrum.json",
            "tuned/iadrc_pmdc.json",
            "tuned/iadrc_pmdc_robust.json",
            "--markdown",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        section(&results(), "eval-table"),
        table,
        "docs/results.md is stale: paste the output of the command above it"
    );
}

#[test]
fn honest_case2_tables_are_the_output_of_sond_compare() {
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "compare",
            "--markdown",
            "configs/honest/case2_resolved.json",
            "configs/honest/case2_sampled_500hz.json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        section(&results(), "honest-case2"),
        table,
        "docs/results.md is stale: paste the output of the command above it"
    );
}

/// The `sond design` tables are its output from the stored summaries, and every stored cost
/// is what `sond eval` gets by simulating that family's record again.
#[test]
fn design_tables_are_the_output_of_sond_design_and_their_costs_true() {
    for (tag, name) in [
        ("design-noise-spectrum", "design_noise_spectrum"),
        ("design-recorded-noise", "sond_recorded_noise"),
    ] {
        let summary = format!("tuned/design/{name}.design.json");
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(["design", "--summary", &summary, "--markdown"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            section(&results(), tag),
            String::from_utf8(o.stdout).unwrap(),
            "docs/results.md is stale: paste `sond design --summary {summary} --markdown`"
        );
        let text =
            std::fs::read_to_string(format!("{}/{summary}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        let families = s["families"].as_array().unwrap();
        assert_eq!(families.len(), 11, "{summary}");
        let records: Vec<&str> = families
            .iter()
            .map(|f| f["record"].as_str().unwrap())
            .collect();
        let mut args = vec!["eval", "--json"];
        args.extend(&records);
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let evals: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for (f, e) in families.iter().zip(evals.as_array().unwrap()) {
            let (stored, again) = (
                f["cost"].as_f64().unwrap(),
                e["tuned"]["cost"].as_f64().unwrap(),
            );
            assert!(
                (stored - again).abs() <= 1e-12 * stored,
                "{}: stored cost {stored}, simulated again {again}",
                f["family"]
            );
        }
    }
}

/// Every point of the bundled front is its record's lag and noise error, simulated again by
/// `sond eval`.
#[test]
fn the_bundled_front_is_its_records_simulated_again() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text =
        std::fs::read_to_string(format!("{root}/tuned/front/sond_recorded_noise.front.json"))
            .unwrap();
    let f: serde_json::Value = serde_json::from_str(&text).unwrap();
    let points: Vec<&serde_json::Value> = f["families"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|fam| fam["points"].as_array().unwrap())
        .collect();
    assert_eq!(points.len(), 35);
    let mut args = vec!["eval", "--json"];
    args.extend(points.iter().map(|p| p["record"].as_str().unwrap()));
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(&args)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let evals: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (p, e) in points.iter().zip(evals.as_array().unwrap()) {
        for k in ["lag", "noise"] {
            let (stored, again) = (
                p[k].as_f64().unwrap(),
                e["tuned"]["breakdown"][k].as_f64().unwrap(),
            );
            assert!(
                (stored - again).abs() <= 1e-12 * stored,
                "{}: {k} stored {stored}, simulated again {again}",
                p["record"]
            );
        }
    }
}
