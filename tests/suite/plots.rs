//! `sond compare --plot DIR` writes one figure per method and one overlay per
//! scenario, as SVG and PNG of the expected size.

use std::process::Command;

/// Width and height from a PNG's IHDR chunk (big-endian, bytes 16..24).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG signature");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn figures_for_every_method_and_the_overlay() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "compare",
            "configs/paper/case1.json",
            "--set",
            "refinement.max_halvings=1",
            "--plot",
        ])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let methods = ["hgtd", "red", "hcnd", "rcnd", "reucaod", "sond"];
    for (stem, height) in methods
        .iter()
        // input, derivative, error and the start-up before the settle time (0.5 s)
        .map(|m| (format!("paper_case1_{m}"), 50 + 4 * 380))
        .chain([("paper_case1_overlay".to_string(), 50 + 2 * 380)])
    {
        let png = std::fs::read(dir.path().join(format!("{stem}.png"))).unwrap();
        assert_eq!(png_size(&png), (900, height), "{stem}.png");
        assert!(
            png.len() > 20_000,
            "{stem}.png has content: {} bytes",
            png.len()
        );
        let svg = std::fs::read_to_string(dir.path().join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with(&format!("<svg width=\"900\" height=\"{height}\"")),
            "{stem}.svg size"
        );
        assert!(
            svg.matches("<polyline").count() >= 2,
            "{stem}.svg has lines"
        );
        // the derivative's range is the settled samples', the start-up has its own panel
        assert!(
            svg.contains("(range from t ≥ 0.5 s)") && svg.contains("start-up, t ≤ 0.5 s"),
            "{stem}.svg: settled range and start-up panel"
        );
    }
    let svg = std::fs::read_to_string(dir.path().join("paper_case1_hcnd.svg")).unwrap();
    assert!(
        svg.contains("approximation"),
        "an approximation says so in its title"
    );
}

/// `eval --plot` draws a record's tuned set beside its reference: for a differentiator each
/// set's panels and their overlay (the legend in its own strip, the true derivative named in
/// it), for a controller each set's Fig. 9 panels and the overlay.
#[test]
fn eval_plot_draws_the_tuned_set_beside_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "eval",
            "tuned/sond_converged_case1.json",
            "tuned/iadrc_pmdc.json",
            "--plot",
        ])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stem = "paper_case1_converged__tuned_record_sond_converged_case1";
    for name in [
        format!("{stem}_sond_tuned"),
        format!("{stem}_sond_ref"),
        format!("{stem}_overlay"),
        "iadrc-paper-pmdc_iadrc_pmdc_tuned_fig9".into(),
        "iadrc-paper-pmdc_iadrc_pmdc_ref_fig9".into(),
        "controllers_overlay".into(),
    ] {
        let png = std::fs::read(dir.path().join(format!("{name}.png")))
            .unwrap_or_else(|e| panic!("{name}.png: {e}"));
        assert!(png.len() > 20_000, "{name}.png has content");
    }
    // every Fig. 9 axis names its quantity and its unit (the PMDC motor's signals)
    let fig9 = std::fs::read_to_string(
        dir.path()
            .join("iadrc-paper-pmdc_iadrc_pmdc_tuned_fig9.svg"),
    )
    .unwrap();
    for axis in [
        "speed [rad/s]",
        "acceleration [rad/s²]",
        "total disturbance f, z3 [rad/s³]",
        "errors r − y, e0 [rad/s]; e1 [rad/s²]",
        "u [V]",
    ] {
        assert!(fig9.contains(axis), "Fig. 9 has the axis `{axis}`");
    }
    let svg = std::fs::read_to_string(dir.path().join(format!("{stem}_overlay.svg"))).unwrap();
    for label in ["SOND tuned", "SOND ref", "true derivative", "[units/s]"] {
        assert!(svg.contains(label), "the overlay names `{label}`");
    }
    // each set's error panel shades the samples the indices cover, and no line of a panel
    // with a fixed range leaves it (each stretch inside the range is its own line)
    let one = std::fs::read_to_string(dir.path().join(format!("{stem}_sond_tuned.svg"))).unwrap();
    assert!(
        one.contains("metrics window"),
        "the error panel marks the metrics window"
    );
}

/// The tick labels of an SVG: the text elements' contents that are numbers.
fn numeric_labels(svg: &str) -> Vec<String> {
    svg.split("</text>")
        .filter_map(|t| t.rsplit('>').next())
        .map(|t| t.trim().to_string())
        .filter(|t| t.parse::<f64>().is_ok())
        .collect()
}

/// `plot-log` on iadrc_pmdc's log, whose best cost stays within one decade (0.46 … 0.64 with
/// the reference): the log cost axis has ticks inside the decade (it had none, the spread
/// axis's 1.0e-1 being the only label of the tenths), each label distinct.
#[test]
fn a_convergence_cost_axis_within_a_decade_is_labelled() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["plot-log", "tuned/iadrc_pmdc.log.ndjson", "--out"])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(dir.path().join("iadrc_pmdc.convergence.svg")).unwrap();
    let mut tenths: Vec<String> = numeric_labels(&svg)
        .into_iter()
        .filter(|l| l.ends_with("e-1"))
        .collect();
    tenths.sort();
    tenths.dedup();
    assert!(
        tenths.len() >= 4,
        "labels 1 … 9 × 10^-1 on the cost axis: {tenths:?}"
    );
}

/// A log line of `sond tune` with these parameters (and names, if any).
fn log_line(iteration: u64, stage: &str, params: &[f64], names: &[&str]) -> String {
    serde_json::json!({
        "iteration": iteration, "stage": stage, "evaluations": 10 * iteration,
        "best_cost": 1.0 / iteration as f64, "best_parameters": params,
        "parameter_names": names, "spread": 0.5 / iteration as f64, "elapsed_s": 0.1,
    })
    .to_string()
}

fn plot_log(log: &std::path::Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .arg("plot-log")
        .arg(log)
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

/// `plot-log --parameters` draws a panel per parameter, named from the log, on a log axis
/// where the values span decades (a: 1 … 1000) and a linear one where not (b: 2 … 3); a log
/// whose lines disagree on the parameters' count is refused with the iteration named.
#[test]
fn plot_log_parameters_draws_a_panel_per_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.log.ndjson");
    let lines = [
        log_line(1, "pso", &[1.0, 2.0], &["a", "b"]),
        log_line(2, "pso", &[30.0, 2.5], &["a", "b"]),
        log_line(3, "nelder_mead", &[1000.0, 3.0], &["a", "b"]),
    ];
    std::fs::write(&log, lines.join("\n")).unwrap();
    // without the flag, no parameter figure
    let out = plot_log(&log, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!dir.path().join("run.parameters.svg").exists());
    let out = plot_log(&log, &["--parameters"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(dir.path().join("run.parameters.svg")).unwrap();
    assert!(
        svg.contains("best a") && svg.contains("best b"),
        "a panel each"
    );
    let labels = numeric_labels(&svg);
    for decade in ["1.0e1", "1.0e2"] {
        assert!(
            labels.iter().any(|l| l == decade),
            "a's log axis: {labels:?}"
        );
    }
    assert!(
        labels.iter().any(|l| l == "2.5"),
        "b's linear axis: {labels:?}"
    );
    let png = std::fs::read(dir.path().join("run.parameters.png")).unwrap();
    assert_eq!(png_size(&png), (1800, 50 + 380));

    std::fs::write(
        &log,
        [lines[0].clone(), log_line(2, "pso", &[3.0], &[])].join("\n"),
    )
    .unwrap();
    let out = plot_log(&log, &["--parameters"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--parameters: iteration 2 has 1 parameters where the log names 2 (a, b)"),
        "{err}"
    );
}
