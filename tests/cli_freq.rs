//! `sond freq` on a bundled config writes the frequency-response data (CSV, JSON) and
//! the Bode plots (SVG, PNG), and its data agree with the closed form where it exists.

use std::process::Command;

#[test]
fn freq_writes_data_and_bode_plots() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "freq",
            "configs/baselines/case1_baselines.json",
            "--points",
            "6",
            "--f-max",
            "100",
            "--amplitudes",
            "1,0.01",
            "--out",
        ])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("SOND: ωn = 1118.7083 rad/s"), "{out}");
    assert!(out.contains("Han TD: no linearisation"), "{out}");
    for f in ["freq.csv", "freq.json", "bode.svg", "bode.png"] {
        let len = std::fs::metadata(dir.path().join(f)).unwrap().len();
        assert!(len > 500, "{f}: {len} bytes");
    }
    let png = std::fs::read(dir.path().join("bode.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(dir.path().join("freq.csv")).unwrap();
    // 3 methods × 2 amplitudes × 6 empirical rows + 2 linearised methods × 6 analytic
    assert_eq!(csv.lines().count(), 1 + 36 + 12, "{csv}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("freq.json")).unwrap())
            .unwrap();
    // the linear TD's sine stream is its transfer function
    let lin = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["label"] == "linear TD")
        .expect("a linear TD row");
    let a = &lin["analytic"];
    let e = &lin["empirical"][0];
    for i in 0..6 {
        for k in ["re", "im"] {
            let (x, y) = (a[k][i].as_f64().unwrap(), e[k][i].as_f64().unwrap());
            assert!((x - y).abs() < 1e-6, "{k}[{i}]: {x} vs {y}");
        }
    }
}
