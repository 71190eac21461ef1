//! The sampled step of each method as a small statement list that every code
//! generator prints in its own syntax. The statements are not typed here: they are the
//! trace of the one generic model, `sim::sampled::Law<T>` run on the tracing number
//! ([`super::trace`]), so the operations are those of the Rust model in its order (and
//! double precision reproduces Rust bit for bit).
//!
//! Expressions use C-like infix syntax with these tokens, which each dialect spells
//! (`crate::format::dialect`):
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
