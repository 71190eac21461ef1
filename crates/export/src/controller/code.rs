//! The blocks of a sampled ADRC controller as small statement lists that each code
//! generator prints in its own syntax. The statements are traced from the Rust blocks'
//! own generic computations (`sim::adrc::TrackingBlock`, `LawBlock`, `ObserverBlock`,
//! reached through the registry's choices `sim::adrc::{Tracking, Law, Observer}`) run on
//! the tracing number (`crate::trace`), so they are the Rust operations in their order
//! and double precision repeats Rust's arithmetic; each block's constants and comments
//! are the block's own (`sim::adrc::Block`). What is written here is the interface of
//! the five functions, and the control law `u = (u0 − z3)/b0`.
//!
//! Expressions use the tokens of `crate::law_code` (`tanh(`, `pow(`, `fabs(`,
//! `sqrt(`, `sig(`, `sign(`, literals `#1.0#`) and also `exp(`, and the helpers
//! `fal(` (Han's fal), `sat(` (the actuator limit, `clamp(−m, m)`) and `fhan(` (Han's
//! synthesis function), which every generator defines with the operations of
//! `sim::nonlinear`. Every other identifier is a block input or a constant of
//! [`Code::constants`] (names unique across blocks: `td_…`, `law_…`, `eso_…`, `b0`,
//! `u_max`).

use sim::adrc;

use super::ControllerSet;
use crate::law_code::Stmt;
use crate::trace::{record_with, Traced};

/// One named constant of the generated code.
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    /// Its identifier in the expressions.
    pub name: &'static str,
    /// Its value, derived in Rust (double) as the Rust block derives it.
    pub value: f64,
    /// How it comes from the parameters, for the comment beside it.
    pub from: String,
}

/// One block: a function of its inputs that assigns its outputs.
#[derive(Debug, Clone)]
pub struct Block {
    /// The function's name (after the set's identifier prefix): `td_deriv`.
    pub func: &'static str,
    /// What it computes, for the comment above it.
    pub doc: String,
    /// The arguments, in order.
    pub inputs: &'static [&'static str],
    /// The results, in order (assigned by the statements).
    pub outputs: &'static [&'static str],
    /// `(name, expression)`, in order; each name is assigned once.
    pub stmts: Vec<(String, String)>,
}

impl Block {
    /// The constants among `all` that the statements use, in `all`'s order.
    pub fn constants<'a>(&self, all: &'a [Constant]) -> Vec<&'a Constant> {
        let used = self.identifiers();
        all.iter().filter(|c| used.contains(&c.name)).collect()
    }

    /// The inputs the statements never read (C marks them `(void)`).
    pub fn unused_inputs(&self) -> Vec<&'static str> {
        let used = self.identifiers();
        self.inputs
            .iter()
            .copied()
            .filter(|i| !used.contains(i))
            .collect()
    }

    fn identifiers(&self) -> Vec<&str> {
        let mut out = Vec::new();
        for (_, e) in &self.stmts {
            out.extend(idents(e));
        }
        out
    }

    /// Whether a statement calls helper `name` (`fal`, `sat`, `fhan`, `sig`, `sign`).
    pub fn calls(&self, name: &str) -> bool {
        let call = format!("{name}(");
        self.stmts.iter().any(|(_, e)| {
            e.match_indices(&call).any(|(i, _)| {
                i == 0
                    || !e.as_bytes()[i - 1].is_ascii_alphanumeric() && e.as_bytes()[i - 1] != b'_'
            })
        })
    }
}

/// The identifiers of an expression (calls included; literals `#…#` skipped).
fn idents(e: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut in_literal = false;
    let mut start = None;
    for (i, ch) in e.char_indices().chain(std::iter::once((e.len(), ' '))) {
        if ch == '#' {
            in_literal = !in_literal;
        }
        let part = ch.is_ascii_alphanumeric() || ch == '_';
        match (start, part && !in_literal) {
            (None, true) if !ch.is_ascii_digit() => start = Some(i),
            (Some(s), false) => {
                out.push(&e[s..i]);
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The whole controller: its constants and its five blocks.
#[derive(Debug, Clone)]
pub struct Code {
    /// Every constant, block by block.
    pub constants: Vec<Constant>,
    /// The tracking differentiator's state derivative: `(td1, td2, r) → (d_td1, d_td2)`.
    pub td: Block,
    /// The TD's output: `(td1, td2, r) → (v1, v2)`.
    pub reference: Block,
    /// The nominal law: `(e0, e1, integral) → u0`.
    pub law: Block,
    /// The observer's derivative: `(z1, z2, z3, y, u) → (d_z1, d_z2, d_z3)`.
    pub observer: Block,
    /// The control law: `(u0, z3) → u`.
    pub control_law: Block,
}

impl Code {
    /// The blocks in the order the generated code defines them.
    pub fn blocks(&self) -> [&Block; 5] {
        [
            &self.td,
            &self.reference,
            &self.law,
            &self.observer,
            &self.control_law,
        ]
    }

    /// Whether any block calls helper `name`.
    pub fn calls(&self, name: &str) -> bool {
        self.blocks().iter().any(|b| b.calls(name))
    }

    /// The helpers the code needs, with those they call, in definition order.
    pub fn helpers(&self) -> Vec<&'static str> {
        let fal = self.calls("fal");
        let fhan = self.calls("fhan");
        let sig = fal || self.calls("sig");
        let sign = sig || fhan || self.calls("sign");
        [
            ("sign", sign),
            ("sig", sig),
            ("fal", fal),
            ("fhan", fhan),
            ("sat", self.calls("sat")),
        ]
        .into_iter()
        .filter_map(|(n, on)| on.then_some(n))
        .collect()
    }
}

const TD_IN: &[&str] = &["td1", "td2", "r"];

/// The helpers a controller's code calls instead of tracing through them.
const HELPERS: &[&str] = &["fal", "fhan"];

/// The statements assigning `outs` as `model` computes them, traced (a controller block
/// has no branch outside its helpers: a test checks every block set).
fn traced<const N: usize>(
    outs: [&'static str; N],
    model: impl FnOnce() -> [Traced; N],
) -> Vec<(String, String)> {
    record_with(HELPERS, outs, model)
        .into_iter()
        .map(|s| match s {
            Stmt::Let(n, e) => (n, e),
            Stmt::If { cond, .. } => panic!("a controller block branches on `{cond}`"),
        })
        .collect()
}

/// A helper the controller's code calls (`fal`, `fhan`), traced from its one definition
/// (`sim::nonlinear::fal_body`, `fhan_body`): its parameters, its statements, the local it
/// returns and what it computes.
pub struct Helper {
    /// The parameters, in order.
    pub params: &'static [&'static str],
    /// The body (it calls the `sign` and `sig` helpers).
    pub stmts: Vec<Stmt>,
    /// The local it returns.
    pub result: &'static str,
    /// What it computes, for the comment above it.
    pub doc: &'static str,
}

/// The traced helper `name`, or `None` for the dialects' own primitives (`sign`, `sig`,
/// `sat`).
pub fn helper(name: &str) -> Option<Helper> {
    match name {
        "fal" => Some(Helper {
            params: &["e", "alpha", "delta"],
            stmts: crate::trace::record(["y"], || {
                let [e, alpha, delta] = vars(["e", "alpha", "delta"]);
                [sim::nonlinear::fal_body(e, alpha, delta)]
            }),
            result: "y",
            doc: "Han's fal: e/delta^(1 - alpha) inside |e| <= delta, sig(e, alpha) outside.",
        }),
        "fhan" => Some(Helper {
            params: &["x1", "x2", "r", "h0"],
            stmts: crate::trace::record(["fh"], || {
                let [x1, x2, r, h0] = vars(["x1", "x2", "r", "h0"]);
                [sim::nonlinear::fhan_body(x1, x2, r, h0)]
            }),
            result: "fh",
            doc: "Han's time-optimal synthesis function fhan(x1, x2, r, h0).",
        }),
        _ => None,
    }
}

/// The inputs of a block, as traced values.
fn vars<const N: usize>(names: [&'static str; N]) -> [Traced; N] {
    names.map(Traced::var)
}

fn c(name: &'static str, value: f64, from: impl Into<String>) -> Constant {
    Constant {
        name,
        value,
        from: from.into(),
    }
}

/// A block's constants as the generated code lists them.
fn listed(constants: Vec<sim::adrc::Constant>) -> impl Iterator<Item = Constant> {
    constants.into_iter().map(|k| c(k.name, k.value, k.from))
}

/// A constant read by its generated name (the block's name for it).
fn named(name: &'static str, _: f64) -> Traced {
    Traced::var(name)
}

/// The code of `set`'s controller: each block's constants, comments and statements from
/// the block itself (`sim::adrc::Block` and its kind's trait, through the registry's
/// choices), traced from its one generic computation.
pub fn code(set: &ControllerSet) -> Code {
    let ctl = &set.controller;
    let (tracking, law, observer) = (ctl.tracking, ctl.law, ctl.observer);
    let mut constants: Vec<Constant> = listed(tracking.constants())
        .chain(listed(law.constants()))
        .chain(listed(observer.constants()))
        .collect();
    let td = Block {
        func: "td_deriv",
        doc: tracking.deriv_doc().into(),
        inputs: TD_IN,
        outputs: &["d_td1", "d_td2"],
        stmts: traced(["d_td1", "d_td2"], || {
            let [td1, td2, r] = vars(["td1", "td2", "r"]);
            tracking.deriv_of(named, &[td1, td2], r)
        }),
    };
    let reference = Block {
        func: "td_reference",
        doc: tracking.reference_doc().into(),
        inputs: TD_IN,
        outputs: &["v1", "v2"],
        stmts: traced(["v1", "v2"], || {
            let [td1, td2, r] = vars(["td1", "td2", "r"]);
            tracking.reference_of(named, &[td1, td2], r)
        }),
    };
    let law = Block {
        func: "law_u0",
        doc: law.doc().into(),
        inputs: &["e0", "e1", "integral"],
        outputs: &["u0"],
        stmts: traced(["u0"], || {
            let [e0, e1, integral] = vars(["e0", "e1", "integral"]);
            [law.u0_of(named, e0, e1, integral)]
        }),
    };
    let observer = Block {
        func: "observer_deriv",
        doc: observer.doc().into(),
        inputs: &["z1", "z2", "z3", "y", "u"],
        outputs: &["d_z1", "d_z2", "d_z3"],
        stmts: traced(["d_z1", "d_z2", "d_z3"], || {
            let [z1, z2, z3, y, u, b0] = vars(["z1", "z2", "z3", "y", "u", "b0"]);
            observer.deriv_of(named, &[z1, z2, z3], y, u, b0)
        }),
    };
    constants.push(c("b0", ctl.b0, set.b0_from.clone()));
    let control_law = match ctl.u_max {
        Some(m) => {
            constants.push(c("u_max", m, "u_max"));
            Block {
                func: "control_law",
                doc: "Control law: u = (u0 - z3)/b0, limited to [-u_max, u_max]".into(),
                inputs: &["u0", "z3"],
                outputs: &["u"],
                stmts: traced(["u"], || {
                    let [u0, z3, b0, m] = vars(["u0", "z3", "b0", "u_max"]);
                    [adrc::control_law_of(u0, z3, b0, Some(m))]
                }),
            }
        }
        None => Block {
            func: "control_law",
            doc: "Control law: u = (u0 - z3)/b0 (no actuator limit)".into(),
            inputs: &["u0", "z3"],
            outputs: &["u"],
            stmts: traced(["u"], || {
                let [u0, z3, b0] = vars(["u0", "z3", "b0"]);
                [adrc::control_law_of(u0, z3, b0, None)]
            }),
        },
    };
    Code {
        constants,
        td,
        reference,
        law,
        observer,
        control_law,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::adrc::{Controller, Law, Observer, Tracking};
    use sim::plant::{Plant, Pmdc};
    use sim::Scheme;

    fn set(controller: Controller) -> ControllerSet {
        ControllerSet {
            name: "t".into(),
            kind: super::super::kinds(&controller).join("+"),
            label: "t".into(),
            params: vec![],
            controller,
            b0_from: "controller.b0".into(),
            signals: <Pmdc as Plant>::SIGNALS,
            ts: 1e-3,
            ts_from: "--ts",
            scheme: Scheme::Rk4,
            scheme_from: "--scheme",
            schema_version: 1,
            tool_version: "0".into(),
        }
    }

    /// Every combination of the registered blocks (each from its example), with and
    /// without an actuator limit.
    fn every_kind() -> Vec<Controller> {
        let mut out = vec![];
        for tracking in Tracking::examples() {
            for law in Law::examples() {
                for observer in Observer::examples() {
                    for u_max in [None, Some(12.0)] {
                        out.push(Controller {
                            tracking,
                            law,
                            observer,
                            b0: 1.7,
                            u_max,
                        });
                    }
                }
            }
        }
        out
    }

    /// Every identifier a statement reads is an input, a constant, an earlier local or a
    /// call; no block reads its own outputs (the C code writes them through pointers);
    /// constant names are unique.
    #[test]
    fn every_name_is_defined_for_every_block_set() {
        const CALLS: &[&str] = &[
            "tanh", "exp", "pow", "fabs", "sqrt", "sig", "sign", "fal", "sat", "fhan",
        ];
        for ctl in every_kind() {
            let code = code(&set(ctl));
            let names: Vec<&str> = code.constants.iter().map(|c| c.name).collect();
            for (i, n) in names.iter().enumerate() {
                assert!(!names[..i].contains(n), "{n} twice");
            }
            for b in code.blocks() {
                let mut known: Vec<&str> = b.inputs.to_vec();
                for (n, e) in &b.stmts {
                    for id in idents(e) {
                        assert!(
                            known.contains(&id) || names.contains(&id) || CALLS.contains(&id),
                            "{}: `{id}` in `{e}` is undefined",
                            b.func
                        );
                        assert!(!b.outputs.contains(&id), "{}: reads output {id}", b.func);
                    }
                    known.push(n.as_str());
                }
                for out in b.outputs {
                    assert!(
                        b.stmts.iter().any(|(n, _)| n == out),
                        "{}: {out} unset",
                        b.func
                    );
                }
            }
        }
    }

    #[test]
    fn identifiers_skip_literals_and_numbers() {
        assert_eq!(
            idents("law_k11 + law_k12/(#1.0# + exp(law_mu1*e0*e0))"),
            ["law_k11", "law_k12", "exp", "law_mu1", "e0", "e0"]
        );
        let b = Block {
            func: "f",
            doc: String::new(),
            inputs: &["a", "b"],
            outputs: &["x"],
            stmts: vec![("x".into(), "sig(a, #0.5#) + signal".into())],
        };
        assert!(b.calls("sig") && !b.calls("sign") && !b.calls("nal"));
        assert_eq!(b.unused_inputs(), ["b"]);
    }
}
