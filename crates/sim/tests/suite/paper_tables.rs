//! The bundled paper configs reproduce the SOND's ITAE and ITSE of Tables II and III
//! to the printed six digits (±1 in the last), and the plain MSE agrees with the C
//! reference program in benches/c (0.050122 for case 1).

use sim::spec::ScenarioSpec;
use sim::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../../configs/paper/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let spec: ScenarioSpec = serde_json::from_str(&text).unwrap();
    spec.validate().unwrap()
}

fn sond_at_paper_step(s: &Scenario) -> sim::Metrics {
    let entry = s.methods.iter().find(|m| m.label == "SOND").unwrap();
    entry.method.evaluate(&s.grid(0), s.window).unwrap()
}

#[test]
fn case1_sond_matches_table2() {
    let m = sond_at_paper_step(&load("case1.json"));
    assert!((m.itae - 0.081136).abs() <= 1e-6, "ITAE {}", m.itae);
    assert!((m.itse - 0.004204).abs() <= 1e-6, "ITSE {}", m.itse);
    assert!((m.mse - 0.050122).abs() <= 1e-6, "MSE {}", m.mse);
    assert_eq!(m.samples, 1000);
}

#[test]
fn case2_sond_matches_table3() {
    let m = sond_at_paper_step(&load("case2.json"));
    assert!((m.itae - 0.017900).abs() <= 1e-6, "ITAE {}", m.itae);
    assert!((m.itse - 0.000239).abs() <= 1e-6, "ITSE {}", m.itse);
}

/// The paper's MSE and IAE columns are not plain definitions: they look as if the
/// t = 0 sample (e(0) = 2π, the estimate starting at 0) were replaced by a term of
/// about 1 in Σe² and Σ|e|. Check that reading against both cases.
#[test]
fn paper_mse_and_iae_differ_by_the_first_sample() {
    for (file, paper_mse, paper_iae) in [
        ("case1.json", 0.011647, 0.091862),
        ("case2.json", 0.009227, 0.029341),
    ] {
        let m = sond_at_paper_step(&load(file));
        let e0 = std::f64::consts::TAU; // e(0) = 2π·cos 0 − 0
        let n = m.samples as f64;
        let h = 0.002;
        let mse_term = (paper_mse - (m.mse - e0 * e0 / n)) * n;
        let iae_term = (paper_iae - (m.iae - e0 * h)) / h;
        assert!(
            (0.9..1.1).contains(&mse_term),
            "{file}: Σe² term {mse_term}"
        );
        assert!(
            (0.9..1.2).contains(&iae_term),
            "{file}: Σ|e| term {iae_term}"
        );
    }
}

#[test]
fn paper_step_is_not_converged_and_the_converged_step_is_found() {
    let s = load("case1.json");
    let i = s.methods.iter().position(|m| m.label == "SOND").unwrap();
    let r = s.assess().remove(i).unwrap();
    assert!(!r.base_converged());
    let c = r.converged().expect("converges within six halvings");
    assert!(c.step < 0.002 && c.max_change().unwrap() <= 0.01);
    // at the converged step the SOND rings far longer than RK4 at h = 0.002 lets it
    assert!(c.result.mse > 5.0 * r.base().result.mse);
}
