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

/// On a sampled-data scenario freq gives the response of the update `sond export` writes
/// (the closed form in z, and sine streams through the sampled run that agree with it),
/// finds the SOND's lightly damped peak on its resonance-aware grid with the default 25
/// points, unwraps the phase and records each point's step, and writes the continuous and
/// discrete transfer functions.
#[test]
fn freq_on_a_sampled_scenario_gives_the_sampled_updates_response() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["freq", "configs/honest/case2_sampled_500hz.json", "--out"])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("freq.json")).unwrap())
            .unwrap();
    let sond = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["label"] == "SOND")
        .unwrap();
    // the peak of ωn²/(s² + 2ξωn·s + ωn²) is 1/(2ξ·√(1−ξ²)): 35.33 dB for Table I
    let (wn, zeta) = (
        sond["linearisation"]["wn_rad_s"].as_f64().unwrap(),
        sond["linearisation"]["zeta"].as_f64().unwrap(),
    );
    let peak = 20.0 * (1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt())).log10();
    let found = sond["peak"]["gain_db"].as_f64().unwrap();
    assert!((found - peak).abs() < 0.5, "peak {found} dB vs {peak} dB");
    assert!(wn > 1000.0);
    // the update's low-frequency gain: sine stream through the run = closed form in z
    let (d, s) = (&sond["discrete"], &sond["sampled"][0]);
    let gain = |f: &serde_json::Value| f["gain_db"][0].as_f64().unwrap();
    assert!(
        (gain(d) - gain(s)).abs() < 0.01,
        "{} vs {}",
        gain(d),
        gain(s)
    );
    assert!(
        gain(d) < -8.0,
        "the 500 Hz SOND update reads slow slopes at a third: {}",
        gain(d)
    );
    assert!(
        out.contains("sampled update (what `sond export` writes"),
        "{out}"
    );
    // steps recorded, phase unwrapped (no jump over 180°), transfer functions present
    assert!(s["step_s"][0].as_f64().unwrap() == 0.002);
    let ph: Vec<f64> = d["phase_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_f64().unwrap())
        .collect();
    assert!(
        ph.windows(2).all(|w| (w[1] - w[0]).abs() <= 180.0),
        "{ph:?}"
    );
    let tf = &sond["transfer_functions"];
    assert_eq!(tf["continuous"]["den"].as_array().unwrap().len(), 3);
    assert_eq!(tf["discrete"]["ts"], 0.002);
    assert_eq!(tf["discrete"]["den"][0], 1.0);
}

/// A discrete-time filter in `sond freq`: its closed-form response from its design, equal to
/// the sine streams through the run at each frequency both use, its design and transfer
/// function reported, and no continuous sine streams (it has no continuous form).
#[test]
fn freq_gives_a_filters_closed_form_response_and_transfer_function() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "freq",
            "configs/signals/encoder_speed_profile.json",
            "--set",
            r#"methods=[{"method": {"kind": "kalman", "states": 3, "q_over_r": 1e6}}, {"method": {"kind": "savgol", "window": 0.02, "order": 2}}]"#,
            "--points",
            "6",
            "--out",
        ])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.contains("discrete-time filter designed for Ts = 0.0001 s"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("freq.json")).unwrap())
            .unwrap();
    for m in v["methods"].as_array().unwrap() {
        assert!(
            m["empirical"].as_array().unwrap().is_empty(),
            "{}",
            m["label"]
        );
        let f = &m["filter"];
        let tf = &f["transfer_function"];
        assert_eq!(tf["den"][0], 1.0);
        let (d, s) = (&m["discrete"], &m["sampled"][0]);
        let col = |x: &serde_json::Value, k: &str| -> Vec<f64> {
            x[k].as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let (fd, gd) = (col(d, "frequency_hz"), col(d, "gain_db"));
        let (fs, gs) = (col(s, "frequency_hz"), col(s, "gain_db"));
        let mut shared = 0;
        for (i, f) in fs.iter().enumerate() {
            if let Some(j) = fd.iter().position(|g| (g - f).abs() < 1e-12 * f) {
                assert!((gd[j] - gs[i]).abs() < 1e-6, "{} at {f} Hz", m["label"]);
                shared += 1;
            }
        }
        assert!(shared >= 1, "{}: no shared frequency", m["label"]);
    }
    let sg = &v["methods"][1]["filter"];
    assert_eq!(sg["realisation"], "fir");
    assert_eq!(sg["size"], 201);
    assert_eq!(
        sg["transfer_function"]["num"].as_array().unwrap().len(),
        201
    );
}

/// On a sampled-data scenario the sampled update's grid ends at the Nyquist frequency
/// whatever `--f-max` is: at 10 kHz the default `--f-max 500` stopped it at 500 Hz (and a
/// larger one at the last log point below 5000 Hz); now the closed form in z is given at
/// f_N = 5000 Hz itself, the sine stream through the run just below it (the last whole
/// number of periods its window resolves), the log steps continued from 500 Hz up to it,
/// and the Bode plot marks f_N.
#[test]
fn freq_ends_the_sampled_grid_at_nyquist() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "freq",
            "configs/signals/encoder_speed_profile.json",
            "--set",
            r#"methods=[{"method": {"kind": "kalman", "states": 3, "q_over_r": 1e6}}]"#,
            "--points",
            "7",
            "--out",
        ])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("freq.json")).unwrap())
            .unwrap();
    let col = |x: &serde_json::Value, k: &str| -> Vec<f64> {
        x[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let m = &v["methods"][0];
    let (d, s) = (&m["discrete"], &m["sampled"][0]);
    let (fd, fs) = (col(d, "frequency_hz"), col(s, "frequency_hz"));
    // 0.5 … 500 Hz in 6 steps of 10^0.5: and on, 1581 Hz and 5000 Hz
    assert_eq!(fd.len(), 9, "{fd:?}");
    assert_eq!(*fd.last().unwrap(), 5000.0, "{fd:?}");
    assert!((fd[7] - 500.0 * 10f64.sqrt()).abs() < 1e-9, "{fd:?}");
    assert!(fd.windows(2).all(|w| w[0] < w[1]), "{fd:?}");
    let last = *fs.last().unwrap();
    assert!(last < 5000.0 && last > 4990.0, "{fs:?}");
    assert_eq!(fs.len(), fd.len());
    // the closed form at f_N and the stream just below it: finite, and the same gain
    // within what 5 Hz of a smooth roll-off changes (the Kalman filter's −76 dB there)
    let (gd, gs) = (col(d, "gain_db"), col(s, "gain_db"));
    let (a, b) = (*gd.last().unwrap(), *gs.last().unwrap());
    assert!(a.is_finite() && (a - b).abs() < 0.1, "{a} dB vs {b} dB");
    let svg = std::fs::read_to_string(dir.path().join("bode.svg")).unwrap();
    assert!(
        svg.contains("Nyquist f_N = 5000 Hz"),
        "the Bode plot marks f_N"
    );
}
