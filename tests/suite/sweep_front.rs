//! The bundled IADRC ITAE–ISU sweep's committed outputs (`tuned/sweeps/iadrc_itae_isu/`):
//! `sond sweep merge` on them prints exactly what docs/results.md shows, and its verdict on
//! the paper's point agrees with the figures themselves (the records' reference figures,
//! the jobs' figures), checked here without the merge's own placement code.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

const DIR: &str = "tuned/sweeps/iadrc_itae_isu";
const COMMAND: &str =
    "cargo run --release -- sweep merge tuned/sweeps/iadrc_itae_isu --out out/iadrc_itae_isu/summary.json";

/// `sond sweep merge` on the committed outputs into `out`: its stdout and summary.
fn merge(out: &Path) -> (String, Value) {
    let summary = out.join("summary.json");
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["sweep", "merge", DIR, "--out"])
        .arg(&summary)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&summary).unwrap();
    (
        String::from_utf8(o.stdout).unwrap(),
        serde_json::from_str(&text).unwrap(),
    )
}

/// The text between `<!-- {tag}:start -->` and `<!-- {tag}:end -->` of docs/results.md,
/// which also shows the command that prints it.
fn section(tag: &str) -> String {
    let text = crate::readme::results();
    assert!(
        text.contains(COMMAND),
        "docs/results.md shows the command `{COMMAND}`"
    );
    crate::readme::section(&text, tag)
}

#[test]
fn the_results_page_holds_the_merge_verdict_on_the_papers_iadrc() {
    let tmp = tempfile::tempdir().unwrap();
    let (stdout, _) = merge(tmp.path());
    assert!(stdout.contains("reference (the base scenario's own gains"));
    assert_eq!(
        section("iadrc-front"),
        format!("```text\n{stdout}```\n"),
        "docs/results.md is stale: paste the output of `{COMMAND}`"
    );
}

fn f(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what}: {v}"))
}

#[test]
fn the_verdict_on_the_papers_point_agrees_with_the_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, s) = merge(tmp.path());
    let (fx, fy) = (
        s["front_figures"]["x"].as_str().unwrap(),
        s["front_figures"]["y"].as_str().unwrap(),
    );
    assert_eq!((fx, fy), ("itae", "isu"));
    // the reference is every record's own reference figures
    let r = &s["reference"];
    let (rx, ry) = (f(&r["x"], "reference x"), f(&r["y"], "reference y"));
    let jobs = s["jobs"].as_array().unwrap();
    assert!(jobs.len() >= 5, "{} jobs", jobs.len());
    let mut points = Vec::new();
    for j in jobs {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(DIR)
            .join(j["record"].as_str().unwrap());
        let rec: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let b = &rec["reference"]["breakdown"];
        assert_eq!((f(&b[fx], "ref itae"), f(&b[fy], "ref isu")), (rx, ry));
        let name = j["name"].as_str().unwrap().to_string();
        points.push((name, f(&j["figures"][fx], fx), f(&j["figures"][fy], fy)));
    }
    // dominated iff some job has both figures ≤ and one <, and by exactly those on the front
    let beats = |x: f64, y: f64| x <= rx && y <= ry && (x < rx || y < ry);
    let front: Vec<(String, f64, f64)> = s["front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["name"].as_str().unwrap().to_string(),
                f(&p["x"], "x"),
                f(&p["y"], "y"),
            )
        })
        .collect();
    let any_job = points.iter().any(|(_, x, y)| beats(*x, *y));
    let by: Vec<&str> = front
        .iter()
        .filter(|(_, x, y)| beats(*x, *y))
        .map(|(n, _, _)| n.as_str())
        .collect();
    let standing = r["standing"].as_str().unwrap();
    assert_eq!(standing == "dominated", any_job, "{standing}");
    let listed: Vec<&str> = r["dominated_by"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(listed, by);
    // each figure reached lies between its two neighbours, which are adjacent on the front
    // and bracket the reference's other figure
    for (key, at, own, xy) in [
        ("best_x_at_its_y", ry, rx, true),
        ("best_y_at_its_x", rx, ry, false),
    ] {
        let reach = &r[key];
        if reach["kind"] == "beyond_the_front" {
            let span = reach["span"].as_array().unwrap();
            let (lo, hi) = (f(&span[0], "span"), f(&span[1], "span"));
            assert!(at < lo || at > hi, "{key}: {at} within {lo} … {hi}");
            continue;
        }
        assert_eq!(reach["kind"], "on_front", "{key}");
        let value = f(&reach["value"], "value");
        assert!(
            (f(&reach["ratio"], "ratio") - value / own).abs() <= 1e-12 * (value / own),
            "{key}"
        );
        let between: Vec<&str> = reach["between"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let pos = |n: &str| front.iter().position(|p| p.0 == n).unwrap();
        let (i, k) = (pos(between[0]), pos(between[1]));
        assert!(k == i || k == i + 1, "{key}: neighbours {between:?}");
        let (a, b) = (&front[i], &front[k]);
        // (abscissa, ordinate) of the neighbours: y then x for the best x at the ref's y
        let (pa, pb) = if xy {
            ((a.2, a.1), (b.2, b.1))
        } else {
            ((a.1, a.2), (b.1, b.2))
        };
        let inside = |v: f64, p: f64, q: f64| p.min(q) <= v && v <= p.max(q);
        assert!(inside(at, pa.0, pb.0), "{key}: {at} outside {pa:?} {pb:?}");
        assert!(
            inside(value, pa.1, pb.1),
            "{key}: {value} outside {pa:?} {pb:?}"
        );
    }
}
