//! The new config fields: every broken rule names its field path; `"auto"` picks the
//! documented bound; sampled-data mode reports aliasing instead of refusing it; the
//! seed is the only source of the noise's randomness.

use sim::spec::ScenarioSpec;
use sim::stepping::StepChoice;

fn spec(extra: &str) -> ScenarioSpec {
    serde_json::from_str(&format!(
        r#"{{ "name": "t", "signal": {{ "kind": "sine", "amplitude": 1, "frequency": 1 }},
             "horizon": 1.0,
             "methods": [{{ "method": {{ "kind": "linear_td", "wn": 200, "zeta": 0.7 }} }}],
             {extra} }}"#
    ))
    .expect("parses")
}

fn paths(extra: &str) -> Vec<String> {
    spec(extra)
        .validate()
        .unwrap_err()
        .0
        .into_iter()
        .map(|p| p.path)
        .collect()
}

#[test]
fn broken_rules_name_their_paths() {
    let cases = [
        (
            r#""step": 0.001, "noise": [{ "kind": "band_limited", "f_high": 10 }]"#,
            "noise[0].rms",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "band_limited", "rms": 1, "psd": 1, "f_high": 10 }]"#,
            "noise[0].rms",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "band_limited", "rms": 1, "f_low": 20, "f_high": 10 }]"#,
            "noise[0].f_high",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "band_limited", "rms": 1, "f_high": 10, "lines": 0 }]"#,
            "noise[0].lines",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "coloured", "psd": [[10, 1], [5, 1]] }]"#,
            "noise[0].psd[1][0]",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "coloured", "psd": [[10, 1], [50, 0]] }]"#,
            "noise[0].psd[1][1]",
        ),
        (
            r#""step": 0.001, "noise": [{ "kind": "outliers", "rate": 0, "amplitude": 1, "width": 0.01 }]"#,
            "noise[0].rate",
        ),
        (
            r#""step": 0.001, "quantisation": { "step": 0 }"#,
            "quantisation.step",
        ),
        (
            r#""mode": { "kind": "sampled", "ts": 0.001, "phase": 0.002 }"#,
            "mode.phase",
        ),
        (
            r#""mode": { "kind": "sampled", "ts": 0.001, "phase": 0, "random_phase_seed": 3 }"#,
            "mode.phase",
        ),
        (
            r#""mode": { "kind": "sampled", "ts": 0.001 }, "step": 0.001"#,
            "step",
        ),
        (r#""mode": { "kind": "sampled", "ts": -1 }"#, "mode.ts"),
        (r#""noise": []"#, "step"),
        (
            r#""step": 0.01, "noise": [{ "kind": "band_limited", "rms": 1, "f_low": 10, "f_high": 100 }]"#,
            "noise[0].f_high",
        ),
        (
            r#""step": 0.01, "noise": [{ "kind": "outliers", "rate": 1, "amplitude": 1, "width": 0.001 }]"#,
            "noise[0].width",
        ),
    ];
    for (extra, path) in cases {
        let p = paths(extra);
        assert!(p.iter().any(|q| q == path), "{extra}: {p:?}");
    }
    assert!(serde_json::from_str::<ScenarioSpec>(
        r#"{ "name": "t", "signal": { "kind": "sine", "amplitude": 1, "frequency": 1 }, "horizon": 1,
             "step": 0.001, "noise": [{ "kind": "outliers", "rate": 1, "amplitude": 1, "width": 1, "x": 0 }],
             "methods": [] }"#
    )
    .is_err());
}

#[test]
fn auto_step_takes_the_smallest_documented_bound() {
    // ωn = 200: 0.1/200 = 5e-4 s; a 100 Hz tone: 1/(10·100) = 1e-3 s
    let s = spec(
        r#""step": "auto", "noise": [{ "kind": "tone", "amplitude": 0.1, "frequency": 100 }]"#,
    )
    .validate()
    .unwrap();
    assert!((s.step - 5e-4).abs() < 1e-15, "{}", s.step);
    assert!(matches!(&s.step_choice, StepChoice::Auto { reason } if reason.contains("ωn")));
    // a 16 kHz tone decides: 6.25e-6 s, and the guard is satisfied
    let s = spec(r#""step": "auto", "noise": [{ "kind": "tone", "amplitude": 0.1, "frequency": 16000 }], "refinement": { "max_halvings": 1 }"#)
        .validate()
        .unwrap();
    assert!((s.step - 6.25e-6).abs() < 1e-18, "{}", s.step);
    assert!(s.aliasing(s.step).is_empty());
}

#[test]
fn sampled_mode_reports_folding_instead_of_refusing() {
    let s = spec(r#""mode": { "kind": "sampled", "ts": 0.002, "phase": 0.0005 }, "noise": [{ "kind": "tone", "amplitude": 0.1, "frequency": 1300 }]"#)
        .validate()
        .expect("aliasing is physical in sampled mode");
    let a = s.aliasing(s.step);
    assert_eq!(a.len(), 1);
    assert!(a[0].sampled);
    assert!((a[0].folded_frequency - 200.0).abs() < 1e-9, "{a:?}");
    // the same tone in continuous mode at h = 0.002 is refused
    let p = paths(
        r#""step": 0.002, "noise": [{ "kind": "tone", "amplitude": 0.1, "frequency": 1300 }]"#,
    );
    assert_eq!(p, ["noise[0].frequency"]);
}

#[test]
fn the_noise_seed_is_the_only_randomness() {
    let s = spec(r#""step": 0.001, "noise_seed": 7, "noise": [{ "kind": "band_limited", "rms": 0.1, "f_high": 100, "lines": 50 }]"#)
        .validate()
        .unwrap();
    let (a, b) = (s.grid(0), s.grid_with_seed(0, 7));
    let c = s.grid_with_seed(0, 8);
    let same = (0..s.steps).all(|k| a.measured(k) == b.measured(k));
    let differ = (0..s.steps)
        .filter(|k| a.measured(*k) != c.measured(*k))
        .count();
    assert!(same);
    assert!(differ > s.steps / 2, "{differ}");
    // quantisation is applied to clean + noise at every sample
    let q = spec(r#""step": 0.001, "quantisation": { "step": 0.125 }"#)
        .validate()
        .unwrap();
    let g = q.grid(0);
    for k in 0..q.steps {
        let v = g.measured(k) / 0.125;
        assert_eq!(v, v.round());
        assert!((g.measured(k) - g.clean(k)).abs() <= 0.0625 + 1e-12);
    }
}
