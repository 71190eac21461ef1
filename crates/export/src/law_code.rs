//! The sampled step of each method as a small statement list that every code
//! generator prints in its own syntax. The statements are not typed here: they are the
//! trace of the one generic model, `sim::sampled::Law<T>` run on the tracing number
//! ([`super::trace`]), so the operations are those of the Rust model in its order (and
//! double precision reproduces Rust bit for bit).
//!
//! Expressions use C-like infix syntax with these tokens, which each dialect maps:
//! `tanh(`, `pow(`, `fabs(`, `sqrt(`, `exp(`, `sig(`, `sign(` and numeric literals written
//! `#0.5#`. Variables: the state `x0`, `x1`, the held input `u`, the time `t`, the
//! sample period `ts`; every other name is a constant of [`sim::sampled::Law::constants`].

use sim::sampled::Law;
use sim::Scheme;

use super::trace::{record, Traced};

/// One statement.
#[derive(Debug, Clone, PartialEq)]
pub enum Stmt {
    /// `name = expr`.
    Let(String, String),
    /// `if cond { then } else { other }`, both branches assigning the names in `outs`.
    If {
        cond: String,
        outs: Vec<String>,
        then: Vec<Stmt>,
        other: Vec<Stmt>,
    },
}

use Stmt::{If, Let};

/// The right-hand side `(d0, d1)` of the ODE at `(t, x0, x1)` with input `u`, or for
/// a discrete method (Han TD) its whole update `(n0, n1)` with period `ts`.
pub fn body<T: Copy>(law: &Law<T>) -> Vec<Stmt> {
    let discrete = law.is_discrete();
    let outs = if discrete { ["n0", "n1"] } else { ["d0", "d1"] };
    record(outs, || {
        let law = law.map(|name, _| Traced::var(name));
        let x = [Traced::var("x0"), Traced::var("x1")];
        let (t, u) = (Traced::var("t"), Traced::var("u"));
        if discrete {
            // the scheme does not apply to a discrete update
            law.step(Scheme::Euler, t, &x, u, Traced::var("ts"))
        } else {
            law.deriv(t, &x, u)
        }
    })
}

/// Every local name the statements assign, in first-assignment order.
pub fn locals(stmts: &[Stmt]) -> Vec<String> {
    let mut out = Vec::new();
    fn walk(stmts: &[Stmt], out: &mut Vec<String>) {
        for s in stmts {
            match s {
                Let(n, _) => {
                    if !out.contains(n) {
                        out.push(n.clone())
                    }
                }
                If {
                    outs, then, other, ..
                } => {
                    for n in outs.iter() {
                        if !out.contains(n) {
                            out.push(n.clone())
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
