//! What a tuned set says about itself beyond its cost: a parameter on its bound (the
//! optimum may lie outside the box), a nonlinear method that never leaves its linear region
//! (it is in effect a linear filter), and freed parameters that enter the model only
//! together (the optimum is a ridge, and the point returned is one of many).

use serde::{Deserialize, Serialize};
use sim::spec::MethodParams;

use crate::job::{Job, JobObjective};

/// Relative distance to a bound, in the search coordinate (log where the parameter is
/// searched on a log scale), within which a parameter counts as on it.
pub const ON_BOUND: f64 = 0.01;

/// One verdict on a parameter set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Verdict {
    /// `on_bound`, `linear_region` or `redundant`.
    pub kind: String,
    /// The parameters it is about.
    pub parameters: Vec<String>,
    /// What it means, in words.
    pub message: String,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Every verdict on the tuned free-parameter values `x` of `job`.
pub fn verdicts(job: &Job, x: &[f64]) -> Vec<Verdict> {
    let mut out = bounds(job, x);
    if let JobObjective::Differentiator(o) = &job.objective {
        out.extend(redundancy(&o.params(x), o.names()));
    }
    out.extend(linear_region(job, x));
    out
}

/// The verdicts that mean something for the reference set too (it need not lie inside the
/// bounds): whether it stays in its linear region.
pub fn reference_verdicts(job: &Job) -> Vec<Verdict> {
    linear_region(job, &job.reference).into_iter().collect()
}

/// Whether the method at `x` stays in the linear region of its saturation over the run.
fn linear_region(job: &Job, x: &[f64]) -> Option<Verdict> {
    let mut out = None;
    if let JobObjective::Differentiator(o) = &job.objective {
        if let Ok(method) = o.method(x) {
            // on the scenario's own noise realisation, every sample of the run
            let grid = o.scenario().grid(0);
            if let (Ok(Some(s)), Some(lin)) =
                (method.largest_saturation(&grid), method.linearisation())
            {
                if s.argument <= s.linear_below {
                    out = Some(Verdict {
                        kind: "linear_region".into(),
                        parameters: Vec::new(),
                        message: format!(
                            "in effect linear: the largest |argument| of its {} at the run's sample \
                             times is {:.3e}, inside {:.4} where {} is linear to 1 %, so it never leaves its \
                             linear region and acts as the linear second-order filter ωn = {:.4} \
                             rad/s, ζ = {:.4} (a linear TD with these gains does the same)",
                            s.what, s.argument, s.linear_below, s.what, lin.wn, lin.zeta
                        ),
                    });
                }
            }
        }
    }
    out
}

/// The free parameters within [`ON_BOUND`] of a bound.
fn bounds(job: &Job, x: &[f64]) -> Vec<Verdict> {
    let unit = job.space.to_unit(x);
    job.space
        .free()
        .iter()
        .zip(x.iter().zip(unit))
        .filter_map(|(p, (v, u))| {
            let (side, bound) = if u <= ON_BOUND {
                ("lower", p.lower)
            } else if u >= 1.0 - ON_BOUND {
                ("upper", p.upper)
            } else {
                return None;
            };
            let scale = if p.log { "log " } else { "" };
            Some(Verdict {
                kind: "on_bound".into(),
                parameters: vec![p.name.clone()],
                message: format!(
                    "{} = {v} is on its {side} bound {bound} (within {} % of its {scale}range): \
                     the optimum may lie beyond it; widen the bound",
                    p.name,
                    ON_BOUND * 100.0
                ),
            })
        })
        .collect()
}

/// Freed parameters that enter the model only in combination.
fn redundancy(params: &MethodParams, free: &[String]) -> Option<Verdict> {
    let freed = |n: &str| free.iter().any(|f| f == n);
    match params {
        MethodParams::Sond(_) if freed("a") && freed("b") && freed("c") => Some(Verdict {
            kind: "redundant".into(),
            parameters: vec!["a".into(), "b".into(), "c".into()],
            message: "a, b and c are all free, but the SOND's output depends on them only through \
                      b/(1−a) and (1−a)/c (with y = b/(1−a)·x1: y'' = −(bρ²/(1−a))·tanh((1−a)(y − r)/c) \
                      − ρ·y'): one of the three is redundant, the optimum is a ridge and the point \
                      returned is one of many on it; fix one of them (a, say)"
                .into(),
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::TuneSpec;

    fn job(signal: &str, free: &str) -> Job {
        let spec: TuneSpec = serde_json::from_str(&format!(
            r#"{{ "name": "v", "objective": {{ "kind": "differentiator", "weights": {{ "mse": 1 }},
                "scenario": {{ "name": "s", "signal": {signal}, "step": 0.0005, "horizon": 1.0,
                  "methods": [{{ "method": {{ "kind": "sond", "a": 0.958128, "b": 128.13044,
                                "c": 0.03758384, "rho": 19.159814 }} }}] }} }},
                "free": [{free}] }}"#
        ))
        .unwrap();
        spec.validate().unwrap()
    }

    const SINE: &str = r#"{ "kind": "sine", "amplitude": 1, "frequency": 1 }"#;
    const BC: &str = r#"{ "name": "b", "lower": 1, "upper": 1000, "log": true },
                        { "name": "c", "lower": 0.001, "upper": 10, "log": true }"#;

    fn kinds(v: &[Verdict]) -> Vec<&str> {
        v.iter().map(|v| v.kind.as_str()).collect()
    }

    #[test]
    fn a_parameter_on_its_bound_is_flagged_and_one_inside_is_not() {
        let j = job(SINE, BC);
        // b at its upper bound, c inside: only b (a log range: 1 % of 3 decades)
        let v = bounds(&j, &[1000.0, 0.03758384]);
        assert_eq!(v.len(), 1, "{v:?}");
        assert_eq!(v[0].parameters, ["b"]);
        assert!(v[0].message.contains("upper bound 1000"), "{}", v[0]);
        // 1.5 % of the log range above the lower bound of c: not on it
        let c = (0.001f64.ln() + 0.015 * (10f64.ln() - 0.001f64.ln())).exp();
        assert!(bounds(&j, &[128.0, c]).is_empty());
        let c = (0.001f64.ln() + 0.005 * (10f64.ln() - 0.001f64.ln())).exp();
        assert_eq!(bounds(&j, &[128.0, c])[0].parameters, ["c"]);
    }

    #[test]
    fn a_sond_that_never_saturates_is_called_linear_and_one_that_does_is_not() {
        // Table I's SOND on a 1 Hz sine: the tracking error is tiny, tanh stays linear
        let j = job(SINE, BC);
        let v = reference_verdicts(&j);
        assert_eq!(kinds(&v), ["linear_region"], "{v:?}");
        assert!(v[0].message.contains("ωn = 1118.7083"), "{}", v[0]);
        // a unit step at t = 0.1 s: the error jumps to 1 and tanh's argument to about 1.1
        let j = job(r#"{ "kind": "step", "amplitude": 1, "time": 0.1 }"#, BC);
        assert!(reference_verdicts(&j).is_empty());
    }

    #[test]
    fn freeing_a_b_and_c_together_is_reported_as_redundant() {
        let abc = format!(r#"{{ "name": "a", "lower": 0.5, "upper": 0.99 }}, {BC}"#);
        let j = job(SINE, &abc);
        let v = verdicts(&j, &[0.9, 100.0, 0.05]);
        assert!(kinds(&v).contains(&"redundant"), "{v:?}");
        let j = job(SINE, BC);
        assert!(!kinds(&verdicts(&j, &[100.0, 0.05])).contains(&"redundant"));
    }
}
