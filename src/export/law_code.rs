//! The sampled step of each method as a small statement list that every code
//! generator prints in its own syntax, with the operations in the order of
//! [`sim::sampled::Law`] (so that double precision reproduces Rust bit for bit).
//!
//! Expressions use C-like infix syntax with these tokens, which each dialect maps:
//! `tanh(`, `pow(`, `fabs(`, `sqrt(`, `sig(`, `sign(` and numeric literals written
//! `#0.5#`. Variables: the state `x0`, `x1`, the held input `u`, the time `t`, the
//! sample period `ts`; every other name is a constant of [`sim::sampled::Law::constants`].

use sim::sampled::Law;

/// One statement.
pub enum Stmt {
    /// `name = expr`.
    Let(&'static str, &'static str),
    /// `if cond { then } else { other }`, both branches assigning the names in `outs`.
    If {
        cond: &'static str,
        outs: &'static [&'static str],
        then: Vec<Stmt>,
        other: Vec<Stmt>,
    },
}

use Stmt::{If, Let};

/// The right-hand side `(d0, d1)` of the ODE at `(t, x0, x1)` with input `u`, or for
/// a discrete method (Han TD) its whole update `(n0, n1)` with period `ts`.
pub fn body<T>(law: &Law<T>) -> Vec<Stmt> {
    match law {
        Law::Sond { .. } => vec![
            Let("s", "(b*x0 - one_minus_a*u)*inv_c"),
            Let("d0", "x1"),
            Let("d1", "-rho2*tanh(s) - rho*x1"),
        ],
        Law::Hgtd { .. } => vec![
            Let("e", "x0 - u"),
            Let("d0", "x1 - g1*e"),
            Let("d1", "-g2*e"),
        ],
        Law::Red { .. } => vec![
            Let("e", "x0 - u"),
            Let("d0", "x1 - lambda1*sig(e, #0.5#)"),
            Let("d1", "-lambda2*sign(e)"),
        ],
        Law::Hcnd { .. } => vec![
            Let("e", "x0 - u"),
            Let("d0", "x1 - k1*sig(e, alpha) - k2*e"),
            Let("d1", "-k3*sig(e, beta) - k4*e"),
        ],
        Law::Rcnd { .. } => vec![
            Let("e", "x0 - u"),
            Let("v", "epsilon*x1"),
            Let("f", "a10*e + a11*sig(e, p) + a20*v + a21*sig(v, alpha)"),
            Let("d0", "x1"),
            Let("d1", "-inv_eps2*f"),
        ],
        Law::Reucaod { .. } => vec![
            Let("e", "x0 - u"),
            If {
                cond: "t < tu",
                outs: &["d0", "d1"],
                then: vec![
                    Let("d0", "x1 - kappa1*sig(e, p1)"),
                    Let("d1", "-kappa2*sig(e, p2)"),
                ],
                other: vec![
                    Let("d0", "x1 - lambda1*sig(e, #0.5#)"),
                    Let("d1", "-k2*sign(e)"),
                ],
            },
        ],
        Law::HanTd { .. } => vec![
            Let("z", "x0 - u"),
            Let("d", "r*h0"),
            Let("dz", "h0*d"),
            Let("y", "z + h0*x1"),
            Let("a0", "sqrt(d*d + #8.0#*r*fabs(y))"),
            If {
                cond: "fabs(y) > dz",
                outs: &["a"],
                then: vec![Let("a", "x1 + #0.5#*(a0 - d)*sign(y)")],
                other: vec![Let("a", "x1 + y/h0")],
            },
            If {
                cond: "fabs(a) > d",
                outs: &["fh"],
                then: vec![Let("fh", "-r*sign(a)")],
                other: vec![Let("fh", "-r*a/d")],
            },
            Let("n0", "x0 + ts*x1"),
            Let("n1", "x1 + ts*fh"),
        ],
        Law::LinearTd { .. } => vec![Let("d0", "x1"), Let("d1", "wn2*(u - x0) - two_zeta_wn*x1")],
    }
}

/// Every local name the statements assign, in first-assignment order.
pub fn locals(stmts: &[Stmt]) -> Vec<&'static str> {
    let mut out = Vec::new();
    fn walk(stmts: &[Stmt], out: &mut Vec<&'static str>) {
        for s in stmts {
            match s {
                Let(n, _) => {
                    if !out.contains(n) {
                        out.push(n)
                    }
                }
                If {
                    outs, then, other, ..
                } => {
                    for n in outs.iter() {
                        if !out.contains(n) {
                            out.push(n)
                        }
                    }
                    walk(then, out);
                    walk(other, out);
                }
            }
        }
    }
    walk(stmts, &mut out);
    out
}

/// How a language spells the tokens of an expression.
pub struct Dialect {
    /// `(token, spelling)` pairs: `tanh(` → `math.tanh(`.
    pub calls: Vec<(&'static str, String)>,
    /// Suffix of numeric literals (`f` for C float).
    pub literal_suffix: &'static str,
}

impl Dialect {
    /// `expr` in this dialect.
    pub fn expr(&self, expr: &str) -> String {
        // Literals: `#0.5#` → `0.5<suffix>`.
        let mut out = String::new();
        let mut parts = expr.split('#');
        out.push_str(parts.next().unwrap_or(""));
        let mut inside = true;
        for p in parts {
            if inside {
                out.push_str(p);
                out.push_str(self.literal_suffix);
            } else {
                out.push_str(p);
            }
            inside = !inside;
        }
        // Calls: replace whole identifiers followed by `(`.
        let mut result = String::new();
        let bytes: Vec<char> = out.chars().collect();
        let mut i = 0;
        while i < bytes.len() {
            let at_word_start = i == 0 || !(bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_');
            let mut hit = false;
            if at_word_start {
                for (tok, spelt) in &self.calls {
                    let t: Vec<char> = tok.chars().collect();
                    if bytes[i..].starts_with(&t) {
                        result.push_str(spelt);
                        i += t.len();
                        hit = true;
                        break;
                    }
                }
            }
            if !hit {
                result.push(bytes[i]);
                i += 1;
            }
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_spelt_per_dialect() {
        let py = Dialect {
            calls: vec![("tanh(", "math.tanh(".into()), ("fabs(", "abs(".into())],
            literal_suffix: "",
        };
        assert_eq!(
            py.expr("-rho2*tanh(s) + fabs(y)*#8.0#"),
            "-rho2*math.tanh(s) + abs(y)*8.0"
        );
        let cf = Dialect {
            calls: vec![("sig(", "p_sig_f(".into()), ("sign(", "p_sign_f(".into())],
            literal_suffix: "f",
        };
        assert_eq!(
            cf.expr("sig(e, #0.5#) - sign(e)"),
            "p_sig_f(e, 0.5f) - p_sign_f(e)"
        );
    }
}
