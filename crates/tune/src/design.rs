//! `sond design`'s families: every differentiator a designer would try, each with its
//! starting parameters and the parameters it tunes within stated bounds, so that one
//! differentiator tuning config becomes one tuning config per family with the same
//! scenario, objective, seeds, solver budget and stopping rules.
//!
//! The bounds follow one rule per kind of parameter, written here once:
//! - a gain of one of the paper's methods (or Han's TD): two decades either side of its
//!   bundled value, on a log scale (RED's λ2 and REUCAOD's k2 from 1.01·c2 up: Levant's condition);
//! - the linear TD: ωn from 1 to 10⁵ rad/s, ξ from 0.05 to 5;
//! - the SOND: b, c, ρ as the bundled SOND tunes (a fixed: a, b, c enter through two
//!   ratios, methods.md §2);
//! - Savitzky–Golay: the window from the fewest samples a cubic allows to a quarter of the
//!   horizon, at most 2048 samples (a run costs taps multiply-adds a sample: a longer
//!   window is a config's explicit bound); Butterworth: the cut-off from 0.1 Hz (at least
//!   1e-5 of the sample rate) to 0.45/Ts; Kalman: q/r
//!   from 1e-3 to 1e18. Orders are fixed (cubic fit, second-order low-pass, constant
//!   acceleration): the tuner searches continuous parameters only.

use sim::differentiator::*;
use sim::spec::{MethodParams, ScenarioSpec};

use crate::space::FreeParam;
use crate::spec::{ObjectiveSpec, TuneSpec};

/// The families `sond design` tunes by default, in table order.
pub const FAMILIES: &[&str] = &[
    "sond",
    "hgtd",
    "red",
    "hcnd",
    "rcnd",
    "reucaod",
    "han_td",
    "linear_td",
    "savgol",
    "butterworth",
    "kalman",
];

/// One family's starting parameters and free parameters for `scenario`, or why it cannot
/// run there.
pub fn family(
    kind: &str,
    scenario: &ScenarioSpec,
) -> Result<(MethodParams, Vec<FreeParam>), String> {
    let decades = |p: &MethodParams, names: &[&str]| -> Vec<FreeParam> {
        names
            .iter()
            .map(|n| {
                let v = p.get(n).expect("a parameter the family names");
                FreeParam {
                    name: n.to_string(),
                    lower: v / 100.0,
                    upper: v * 100.0,
                    log: true,
                }
            })
            .collect()
    };
    let log = |name: &str, lower: f64, upper: f64| FreeParam {
        name: name.into(),
        lower,
        upper,
        log: true,
    };
    let ts = scenario.sample_period();
    let sampled = |what: &str| {
        ts.ok_or(format!(
            "{what} is a discrete-time filter: it runs only in sampled-data mode, and this \
             scenario is continuous"
        ))
    };
    Ok(match kind {
        "sond" => (
            MethodParams::Sond(SondParams::PAPER),
            vec![
                log("b", 1.0, 1e4),
                log("c", 1e-3, 1e3),
                log("rho", 1.0, 1e3),
            ],
        ),
        "hgtd" => {
            let p = MethodParams::Hgtd(HgtdParams::PAPER);
            let f = decades(&p, &["a1", "a2"]);
            (p, f)
        }
        "red" => {
            let p = MethodParams::Red(RedParams::PAPER);
            let mut f = decades(&p, &["lambda1", "lambda2"]);
            // Levant's condition λ2 > C (c2, the bound on |r̈| it is designed for)
            f[1].lower = 1.01 * RedParams::PAPER.c2;
            (p, f)
        }
        "hcnd" => {
            let p = MethodParams::Hcnd(HcndParams::PAPER);
            let f = decades(&p, &["k1", "k2", "k3", "k4"]);
            (p, f)
        }
        "rcnd" => {
            let p = MethodParams::Rcnd(RcndParams::PAPER);
            let f = decades(&p, &["epsilon", "a10", "a11", "a20", "a21"]);
            (p, f)
        }
        "reucaod" => {
            let p = MethodParams::Reucaod(ReucaodParams::PAPER);
            let mut f = decades(&p, &["k1", "k2", "kappa1", "kappa2"]);
            // Levant's condition on the gain of sign(e): k2 > c2
            f[1].lower = f[1].lower.max(1.01 * ReucaodParams::PAPER.c2);
            (p, f)
        }
        "han_td" => {
            let p = MethodParams::HanTd(HanTdParams::DEFAULT);
            let f = decades(&p, &["r", "h0"]);
            (p, f)
        }
        "linear_td" => (
            MethodParams::LinearTd(LinearTdParams::DEFAULT),
            vec![log("wn", 1.0, 1e5), log("zeta", 0.05, 5.0)],
        ),
        "savgol" => {
            let ts = sampled("savgol")?;
            let (order, lower) = (3.0, 3.0 * ts);
            let upper = (scenario.horizon / 4.0).min(2048.0 * ts).max(2.0 * lower);
            // 65 ms (651 taps at 10 kHz), inside the bounds
            let p = SavgolParams {
                window: 0.065_f64.clamp(lower, upper),
                order,
                delay: 0.0,
            };
            (MethodParams::Savgol(p), vec![log("window", lower, upper)])
        }
        "butterworth" => {
            let ts = sampled("butterworth")?;
            // from 0.1 Hz (or the least cut-off the design keeps accurate) to 0.45/Ts
            let lower = 0.1_f64.max(1.01 * sim::differentiator::filters::MIN_CUTOFF_TS / ts);
            let upper = 0.45 / ts;
            if lower >= upper {
                return Err(format!(
                    "butterworth: at Ts = {ts} s no cut-off from 0.1 Hz lies below 0.45/Ts"
                ));
            }
            let p = ButterworthParams {
                cutoff: 20.0_f64.clamp(lower, upper),
                ..ButterworthParams::DEFAULT
            };
            (
                MethodParams::Butterworth(p),
                vec![log("cutoff", lower, upper)],
            )
        }
        "kalman" => {
            sampled("kalman")?;
            (
                MethodParams::Kalman(KalmanParams::DEFAULT),
                vec![log("q_over_r", 1e-3, 1e18)],
            )
        }
        other => {
            return Err(format!(
                "`{other}` is not a family (the families: {})",
                FAMILIES.join(", ")
            ))
        }
    })
}

/// The tuning config of family `kind` made from `spec` (a differentiator tuning config):
/// the same scenario, objective, seeds, solver and stopping rules, its method replaced by
/// the family's (the config's own method keeps its parameters and free set), named
/// `<spec name>_<kind>`.
pub fn family_spec(spec: &TuneSpec, kind: &str) -> Result<TuneSpec, String> {
    let mut s = spec.clone();
    let ObjectiveSpec::Differentiator {
        scenario, method, ..
    } = &mut s.objective
    else {
        return Err("objective.kind: a design needs a differentiator objective".into());
    };
    let Some(entry) = scenario.methods.get(*method).cloned() else {
        return Err(format!(
            "objective.method: {method}: the scenario has {} method(s)",
            scenario.methods.len()
        ));
    };
    if entry.method.kind() != kind {
        let (params, free) = family(kind, scenario)?;
        let m = &mut scenario.methods[*method];
        m.method = params;
        m.label = None;
        m.paper = None;
        s.free = free;
    }
    s.name = format!("{}_{kind}", spec.name);
    s.description = format!(
        "{} (sond design: the {kind} family on this config's objective)",
        spec.description
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sond design` runs every differentiator of the registry, in its order.
    #[test]
    fn the_families_are_the_registrys_kinds() {
        let kinds: Vec<&str> = MethodParams::KINDS.iter().map(|(k, _, _)| *k).collect();
        assert_eq!(FAMILIES, kinds);
    }

    /// Every family's starting point lies inside its bounds and builds (where it can run),
    /// and a filter on a continuous scenario says why it cannot.
    #[test]
    fn every_family_starts_inside_its_bounds() {
        let sampled: ScenarioSpec = serde_json::from_str(
            r#"{ "name": "t", "signal": { "kind": "sine", "amplitude": 1, "frequency": 1 },
                 "mode": { "kind": "sampled", "ts": 0.0001 }, "horizon": 1,
                 "methods": [{ "method": { "kind": "linear_td", "wn": 100, "zeta": 1 } }] }"#,
        )
        .unwrap();
        for kind in FAMILIES {
            let (p, free) = family(kind, &sampled).unwrap();
            assert!(!free.is_empty(), "{kind}");
            for f in &free {
                let v = p.get(&f.name).unwrap();
                assert!(
                    f.lower <= v && v <= f.upper,
                    "{kind}.{}: {v} outside",
                    f.name
                );
                let mut q = p.clone();
                for (at, x) in [("lower", f.lower), ("upper", f.upper)] {
                    assert!(q.set(&f.name, x));
                    q.build_at(Some(1e-4))
                        .unwrap_or_else(|e| panic!("{kind}.{} at its {at} bound: {e}", f.name));
                }
            }
            p.build_at(Some(1e-4)).unwrap();
        }
        let mut continuous = sampled.clone();
        continuous.mode = sim::stepping::ModeSpec::Continuous;
        let e = family("kalman", &continuous).unwrap_err();
        assert!(e.contains("sampled-data mode"), "{e}");
        assert!(family("nope", &sampled)
            .unwrap_err()
            .contains("not a family"));
    }
}
