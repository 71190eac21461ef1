//! The integration step every code generator prints, made from the scheme's tableau
//! ([`sim::integrate::Scheme::butcher`]) rather than typed per scheme: the products
//! `a_ij·ts` and `c_i·ts` named once, each stage's state `x + Σ (a_ij·ts)·k_j` and time,
//! and the update `x + (ts/den)·Σ b_i·k_i`, in the operation order of
//! [`sim::integrate::Tableau::step`] (so the double-precision code takes Rust's step bit
//! for bit). A dialect prints a plan in its syntax; a new scheme needs no printer code.

use sim::integrate::{Butcher, Node};
use sim::Scheme;

/// One scheme's step, ready to print.
#[derive(Debug, Clone, PartialEq)]
pub struct StepPlan {
    /// The named fractions of the period, `name = value·ts`, in order of first use (a
    /// fraction of 1 is `ts` itself and is not listed).
    pub fractions: Vec<(String, f64)>,
    /// The stages, in order; stage `i` gives `k{i+1}`.
    pub stages: Vec<Stage>,
    /// `w = ts / den`, or `None` when `den` is 1 (`w` is `ts` itself).
    pub den: Option<f64>,
    /// Each stage's weight in the update, or `None` for a weight of 1.
    pub weights: Vec<Option<f64>>,
}

/// One stage: `k = f(time, x + Σ coefficient·k_j)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// The stage's time: `t`, or `t + <fraction>`.
    pub time: String,
    /// The terms added to the state: (the fraction's name or `ts`, stage index `j`).
    pub terms: Vec<(String, usize)>,
}

impl StepPlan {
    /// The plan of `scheme`.
    pub fn of(scheme: Scheme) -> StepPlan {
        StepPlan::from_butcher(&scheme.butcher())
    }

    fn from_butcher(b: &Butcher) -> StepPlan {
        let mut fractions: Vec<(String, f64)> = Vec::new();
        let mut name = |v: f64| -> String {
            if v == 1.0 {
                return "ts".into();
            }
            if let Some((n, _)) = fractions.iter().find(|(_, f)| *f == v) {
                return n.clone();
            }
            let n = if v == 0.5 {
                "half".to_string()
            } else {
                format!("h{}", fractions.len() + 1)
            };
            fractions.push((n.clone(), v));
            n
        };
        let mut stages = Vec::new();
        for (row, node) in b.a.iter().zip(&b.node) {
            let terms = row.iter().map(|&(j, a)| (name(a), j)).collect();
            let time = match node {
                Node::Start => "t".to_string(),
                n => format!("t + {}", name(n.fraction())),
            };
            stages.push(Stage { time, terms });
        }
        StepPlan {
            fractions,
            stages,
            den: (b.den != 1.0).then_some(b.den),
            weights: b.b.iter().map(|&w| (w != 1.0).then_some(w)).collect(),
        }
    }

    /// `x + c1 * k1 + c2 * k2 ...` for stage `i`, one element: `x` the state's element,
    /// `k(j)` stage `j`'s (`x` alone for the first stage).
    pub fn stage_state(&self, i: usize, x: &str, k: impl Fn(usize) -> String) -> String {
        let mut e = x.to_string();
        for (c, j) in &self.stages[i].terms {
            e = format!("{e} + {c} * {}", k(*j));
        }
        e
    }

    /// `x + w * (k1 + b2 * k2 + ...)`, one element, with `w` the name of `ts/den` and
    /// `lit` the dialect's literal (parentheses only around a sum of several terms).
    pub fn update(
        &self,
        x: &str,
        w: &str,
        k: impl Fn(usize) -> String,
        lit: impl Fn(f64) -> String,
    ) -> String {
        let terms: Vec<String> = self
            .weights
            .iter()
            .enumerate()
            .map(|(i, b)| match b {
                None => k(i),
                Some(b) => format!("{} * {}", lit(*b), k(i)),
            })
            .collect();
        if terms.len() == 1 && self.weights[0].is_none() {
            format!("{x} + {w} * {}", terms[0])
        } else {
            // a weighted term alone keeps its parentheses too: w·(b·k), as Rust forms it
            format!("{x} + {w} * ({})", terms.join(" + "))
        }
    }

    /// The name of `ts/den` in [`StepPlan::update`]: `w`, or `ts` when `den` is 1.
    pub fn w(&self) -> &'static str {
        if self.den.is_some() {
            "w"
        } else {
            "ts"
        }
    }
}

/// The scheme's name in a comment: "one classical RK4 step".
pub fn described(scheme: Scheme) -> String {
    format!("one {} step", scheme.title())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_prints_as_the_textbook_step() {
        let p = StepPlan::of(Scheme::Rk4);
        assert_eq!(p.fractions, [("half".to_string(), 0.5)]);
        let times: Vec<&str> = p.stages.iter().map(|s| s.time.as_str()).collect();
        assert_eq!(times, ["t", "t + half", "t + half", "t + ts"]);
        let k = |j: usize| format!("k{}[0]", j + 1);
        assert_eq!(p.stage_state(0, "x[0]", k), "x[0]");
        assert_eq!(p.stage_state(1, "x[0]", k), "x[0] + half * k1[0]");
        assert_eq!(p.stage_state(3, "x[0]", k), "x[0] + ts * k3[0]");
        assert_eq!(
            p.update("x[0]", p.w(), k, |v| format!("{v:?}")),
            "x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])"
        );
        assert_eq!(p.den, Some(6.0));
    }

    /// A lone weighted term is `w * (b * k)`, Rust's order, not `(w * b) * k`.
    #[test]
    fn a_lone_weighted_term_keeps_its_parentheses() {
        let p = StepPlan::from_butcher(&Butcher {
            node: vec![Node::Start],
            a: vec![vec![]],
            b: vec![3.0],
            den: 3.0,
        });
        assert_eq!(
            p.update("x", p.w(), |_| "k1".into(), |v| v.to_string()),
            "x + w * (3 * k1)"
        );
    }

    #[test]
    fn euler_prints_as_x_plus_ts_f() {
        let p = StepPlan::of(Scheme::Euler);
        assert!(p.fractions.is_empty());
        assert_eq!(p.w(), "ts");
        assert_eq!(
            p.update("x0", p.w(), |_| "d0".into(), |v| v.to_string()),
            "x0 + ts * d0"
        );
    }
}
