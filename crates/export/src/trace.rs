//! The code generators' number: a [`Real`] that records each operation instead of
//! computing it, so that the exported code is printed from the one generic model
//! (`sim::sampled::Law<T>`, the models' `ode`s, `sim::nonlinear`) rather than from a
//! second copy of its equations typed as strings.
//!
//! A trace is a list of nodes in the order the model performs its operations (a
//! topological order). [`record`] runs a model on named inputs and turns its trace into
//! the statements every dialect prints ([`Stmt`]): a value the model names
//! ([`Real::named`]) or uses twice becomes a local, everything else is printed inline
//! with only the parentheses the operation order needs, so that the printed expression
//! evaluates the same IEEE operations in the same order as the Rust model. A branch
//! ([`Real::choose`]) records both arms, each in its own scope, and prints as one `if`
//! whose arms assign the chosen values.
//!
//! Two rewrites are made in printing, both exact in IEEE arithmetic: `a + (−q)·s` prints
//! as `a - q*s` and `a + (−q)` as `a - q`. A multiply-add `a·b + c` prints as `a*b + c`
//! (rounded twice, as the exported code computes it; the f64 model fuses it, which is
//! why the SOND's double export agrees to 1e-12 rather than bit for bit).

use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap};
use std::ops::{Add, Div, Mul, Neg, Sub};

use sim::num::{Num, Real};

use super::law_code::Stmt;

/// A value in the trace being recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Traced(usize);

#[derive(Debug, Clone, PartialEq)]
enum Op {
    Var(String),
    Lit(f64),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    Div(usize, usize),
    Neg(usize),
    MulAdd(usize, usize, usize),
    /// A function every dialect spells (`tanh`, `pow`, `fabs`, `sqrt`, `sign`, `sig`,
    /// `exp`; and the controller helpers `sat`, `fal`, `fhan`).
    Call(&'static str, Vec<usize>),
    /// `a op b` for a branch's condition.
    Cmp(&'static str, usize, usize),
    /// `cond ? then : other`, the arms recorded in their own scopes.
    Select {
        cond: usize,
        then_scope: usize,
        other_scope: usize,
        then: Vec<usize>,
        other: Vec<usize>,
    },
    /// Value `i` of a select.
    Out(usize, usize),
}

#[derive(Debug)]
struct Node {
    op: Op,
    /// The scope the node was recorded in (0: the function's body).
    scope: usize,
    name: Option<&'static str>,
}

#[derive(Debug, Default)]
struct Tape {
    nodes: Vec<Node>,
    /// The functions printed as calls of the dialect's own helpers (`fal`, `fhan`)
    /// rather than traced through.
    helpers: &'static [&'static str],
    /// The open scopes, innermost last.
    open: Vec<usize>,
    scopes: usize,
}

thread_local! {
    static TAPE: RefCell<Option<Tape>> = const { RefCell::new(None) };
}

fn with_tape<R>(f: impl FnOnce(&mut Tape) -> R) -> R {
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        f(t.as_mut()
            .expect("a traced value is used only inside trace::record"))
    })
}

fn push(op: Op) -> Traced {
    with_tape(|t| {
        let scope = *t.open.last().unwrap_or(&0);
        t.nodes.push(Node {
            op,
            scope,
            name: None,
        });
        Traced(t.nodes.len() - 1)
    })
}

fn open_scope() -> usize {
    with_tape(|t| {
        t.scopes += 1;
        let s = t.scopes;
        t.open.push(s);
        s
    })
}

fn close_scope() {
    with_tape(|t| {
        t.open.pop();
    });
}

impl Traced {
    /// An input or a constant, printed by its name.
    pub fn var(name: impl Into<String>) -> Traced {
        push(Op::Var(name.into()))
    }
}

/// Whether `f` is printed as a call of the dialect's helper in the trace being recorded.
fn helper(f: &str) -> bool {
    with_tape(|t| t.helpers.contains(&f))
}

macro_rules! binary {
    ($tr:ident, $f:ident, $op:ident) => {
        impl $tr for Traced {
            type Output = Traced;
            fn $f(self, o: Traced) -> Traced {
                push(Op::$op(self.0, o.0))
            }
        }
    };
}
binary!(Add, add, Add);
binary!(Sub, sub, Sub);
binary!(Mul, mul, Mul);
binary!(Div, div, Div);

impl Neg for Traced {
    type Output = Traced;
    fn neg(self) -> Traced {
        push(Op::Neg(self.0))
    }
}

impl Num for Traced {
    fn of(v: f64) -> Self {
        push(Op::Lit(v))
    }
}

impl Real for Traced {
    type Cond = Traced;
    fn gt(self, o: Self) -> Traced {
        push(Op::Cmp(">", self.0, o.0))
    }
    fn lt(self, o: Self) -> Traced {
        push(Op::Cmp("<", self.0, o.0))
    }
    fn le(self, o: Self) -> Traced {
        push(Op::Cmp("<=", self.0, o.0))
    }
    fn choose<const N: usize>(
        c: Traced,
        then: impl FnOnce() -> [Self; N],
        other: impl FnOnce() -> [Self; N],
    ) -> [Self; N] {
        let then_scope = open_scope();
        let a = then();
        close_scope();
        let other_scope = open_scope();
        let b = other();
        close_scope();
        let sel = push(Op::Select {
            cond: c.0,
            then_scope,
            other_scope,
            then: a.iter().map(|v| v.0).collect(),
            other: b.iter().map(|v| v.0).collect(),
        });
        std::array::from_fn(|i| push(Op::Out(sel.0, i)))
    }
    fn named(self, name: &'static str) -> Self {
        with_tape(|t| {
            let n = &mut t.nodes[self.0];
            if !matches!(n.op, Op::Var(_) | Op::Lit(_)) {
                n.name = Some(name);
            }
        });
        self
    }
    fn tanh(self) -> Self {
        push(Op::Call("tanh", vec![self.0]))
    }
    /// The exported code calls the platform's `tanh` for both.
    fn fast_tanh(self) -> Self {
        self.tanh()
    }
    fn exp(self) -> Self {
        push(Op::Call("exp", vec![self.0]))
    }
    /// The exported code calls the platform's `exp` for both.
    fn fast_exp(self) -> Self {
        self.exp()
    }
    fn sat(self, m: Self) -> Self {
        push(Op::Call("sat", vec![self.0, m.0]))
    }
    fn fal(self, alpha: Self, delta: Self) -> Self {
        if helper("fal") {
            push(Op::Call("fal", vec![self.0, alpha.0, delta.0]))
        } else {
            sim::nonlinear::fal_body(self, alpha, delta)
        }
    }
    fn fhan(x1: Self, x2: Self, r: Self, h0: Self) -> Self {
        if helper("fhan") {
            push(Op::Call("fhan", vec![x1.0, x2.0, r.0, h0.0]))
        } else {
            sim::nonlinear::fhan_body(x1, x2, r, h0)
        }
    }
    fn powf(self, p: Self) -> Self {
        push(Op::Call("pow", vec![self.0, p.0]))
    }
    /// The exported code calls the platform's `pow` for both.
    fn fast_powf(self, p: Self) -> Self {
        self.powf(p)
    }
    fn abs(self) -> Self {
        push(Op::Call("fabs", vec![self.0]))
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        push(Op::MulAdd(self.0, a.0, b.0))
    }
    fn sqrt(self) -> Self {
        push(Op::Call("sqrt", vec![self.0]))
    }
    fn sign(self) -> Self {
        push(Op::Call("sign", vec![self.0]))
    }
    fn sig(self, p: Self) -> Self {
        push(Op::Call("sig", vec![self.0, p.0]))
    }
    /// The exported code calls its `sig` (the platform's `pow`) for both.
    fn fast_sig(self, p: Self) -> Self {
        self.sig(p)
    }
}

/// Run `model` on a fresh trace and print what it computes as statements that assign
/// `outs[i]` its `i`-th value. The inputs are [`Traced::var`]s the model makes.
pub fn record<const N: usize>(
    outs: [&'static str; N],
    model: impl FnOnce() -> [Traced; N],
) -> Vec<Stmt> {
    record_with(&[], outs, model)
}

/// [`record`], with the functions in `helpers` (`fal`, `fhan`) printed as calls of the
/// dialect's helpers of that name instead of traced through.
pub fn record_with<const N: usize>(
    helpers: &'static [&'static str],
    outs: [&'static str; N],
    model: impl FnOnce() -> [Traced; N],
) -> Vec<Stmt> {
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        assert!(t.is_none(), "trace::record inside another record");
        *t = Some(Tape {
            helpers,
            ..Tape::default()
        })
    });
    // The tape goes when this returns or unwinds, so that no later trace starts on it.
    struct Clear;
    impl Drop for Clear {
        fn drop(&mut self) {
            TAPE.with(|t| t.borrow_mut().take());
        }
    }
    let _clear = Clear;
    let values = model();
    let nodes = TAPE
        .with(|t| t.borrow_mut().take())
        .expect("the trace is still there")
        .nodes;
    // An output is assigned under its name: an input of that name would be overwritten
    // while the code may still read it.
    for n in &nodes {
        if let Op::Var(v) = &n.op {
            assert!(
                !outs.contains(&v.as_str()),
                "output `{v}` has the name of an input"
            );
        }
    }
    Printer::new(nodes, &values.map(|v| v.0), &outs).body()
}

/// Operator precedence in the printed expression: an operand is parenthesised when its
/// own is lower than its place needs.
const SUM: u8 = 0;
const PRODUCT: u8 = 1;
const UNARY: u8 = 2;
const ATOM: u8 = 3;

struct Printer {
    nodes: Vec<Node>,
    /// Reachable from the outputs.
    live: Vec<bool>,
    /// The local each bound node is assigned to.
    local: HashMap<usize, String>,
    outputs: Vec<(String, usize)>,
}

impl Printer {
    fn new(nodes: Vec<Node>, values: &[usize], outs: &[&'static str]) -> Printer {
        let n = nodes.len();
        let mut live = vec![false; n];
        let mut uses = vec![0usize; n];
        let mut stack: Vec<usize> = values.to_vec();
        for &v in values {
            uses[v] += 1;
        }
        while let Some(i) = stack.pop() {
            if live[i] {
                continue;
            }
            live[i] = true;
            for j in operands(&nodes, i) {
                uses[j] += 1;
                stack.push(j);
            }
        }
        // Names: the inputs' and the outputs' are taken; a select's value that is an
        // output takes the output's name, a named node its name, a value used twice
        // `tmpK`; a clash gets a suffix.
        let mut taken: BTreeSet<String> = outs.iter().map(|s| s.to_string()).collect();
        for node in nodes.iter() {
            if let Op::Var(v) = &node.op {
                taken.insert(v.clone());
            }
        }
        let mut local = HashMap::new();
        let fresh = |want: String, taken: &mut BTreeSet<String>| {
            let mut name = want.clone();
            let mut k = 2;
            while taken.contains(&name) {
                name = format!("{want}_{k}");
                k += 1;
            }
            taken.insert(name.clone());
            name
        };
        // An output's value takes the output's name when it is a select's value without a
        // name of its own, or when the model named it so.
        for (i, &v) in values.iter().enumerate() {
            let takes = match nodes[v].name {
                None => matches!(nodes[v].op, Op::Out(..)),
                Some(n) => n == outs[i],
            };
            if takes && !local.contains_key(&v) {
                local.insert(v, outs[i].to_string());
            }
        }
        let mut temps = 0;
        for i in 0..n {
            if !live[i] || local.contains_key(&i) {
                continue;
            }
            let node = &nodes[i];
            let bound = match node.op {
                Op::Var(_) | Op::Lit(_) | Op::Cmp(..) | Op::Select { .. } => false,
                Op::Out(..) => true,
                _ => node.name.is_some() || uses[i] > 1,
            };
            if bound {
                let want = match node.name {
                    Some(nm) => nm.to_string(),
                    None => {
                        temps += 1;
                        format!("tmp{temps}")
                    }
                };
                local.insert(i, fresh(want, &mut taken));
            }
        }
        let outputs = outs
            .iter()
            .zip(values)
            .map(|(o, &v)| (o.to_string(), v))
            .collect();
        Printer {
            nodes,
            live,
            local,
            outputs,
        }
    }

    fn body(&self) -> Vec<Stmt> {
        let mut out = self.scope(0);
        for (name, v) in &self.outputs {
            if self.local.get(v) != Some(name) {
                out.push(Stmt::Let(name.clone(), self.expr(*v, SUM)));
            }
        }
        out
    }

    /// The statements of one scope, in the order the model recorded them.
    fn scope(&self, scope: usize) -> Vec<Stmt> {
        let mut out = Vec::new();
        for (i, node) in self.nodes.iter().enumerate() {
            if !self.live[i] || node.scope != scope {
                continue;
            }
            match &node.op {
                Op::Select {
                    cond,
                    then_scope,
                    other_scope,
                    then,
                    other,
                } => {
                    // this select's live values, by index
                    let outs: Vec<(usize, &String)> = self
                        .nodes
                        .iter()
                        .enumerate()
                        .filter_map(|(j, n)| match n.op {
                            Op::Out(s, k) if s == i && self.live[j] => Some((k, &self.local[&j])),
                            _ => None,
                        })
                        .collect();
                    let arm = |scope: usize, values: &[usize]| {
                        let mut body = self.scope(scope);
                        for &(k, name) in &outs {
                            body.push(Stmt::Let(name.clone(), self.expr(values[k], SUM)));
                        }
                        body
                    };
                    out.push(Stmt::If {
                        cond: self.expr(*cond, SUM),
                        outs: outs.iter().map(|(_, n)| (*n).clone()).collect(),
                        then: arm(*then_scope, then),
                        other: arm(*other_scope, other),
                    });
                }
                Op::Out(..) => {}
                _ => {
                    if let Some(name) = self.local.get(&i) {
                        out.push(Stmt::Let(name.clone(), self.inline(i).0));
                    }
                }
            }
        }
        out
    }

    /// Node `i` where an operand of precedence at least `min` is needed.
    fn expr(&self, i: usize, min: u8) -> String {
        let (s, prec) = match self.local.get(&i) {
            Some(name) => (name.clone(), ATOM),
            None => self.inline(i),
        };
        if prec < min {
            format!("({s})")
        } else {
            s
        }
    }

    /// `l + r`, written `l - q*s` when `r = (−q)·s` and `l - q` when `r = −q` (both exact).
    fn sum(&self, l: String, r: usize) -> String {
        if !self.local.contains_key(&r) {
            match self.nodes[r].op {
                Op::Neg(q) => return format!("{l} - {}", self.expr(q, PRODUCT)),
                Op::Mul(a, s) if !self.local.contains_key(&a) => {
                    if let Op::Neg(q) = self.nodes[a].op {
                        return format!("{l} - {}*{}", self.expr(q, PRODUCT), self.expr(s, ATOM));
                    }
                }
                _ => {}
            }
        }
        format!("{l} + {}", self.expr(r, PRODUCT))
    }

    /// Node `i` written out, with its precedence.
    fn inline(&self, i: usize) -> (String, u8) {
        match &self.nodes[i].op {
            Op::Var(v) => (v.clone(), ATOM),
            Op::Lit(v) => {
                assert!(
                    v.is_finite(),
                    "a model's literal {v} has no spelling in C or Python"
                );
                (
                    format!("#{v:?}#"),
                    if v.is_sign_negative() { UNARY } else { ATOM },
                )
            }
            Op::Add(a, b) => (self.sum(self.expr(*a, SUM), *b), SUM),
            Op::Sub(a, b) => (
                format!("{} - {}", self.expr(*a, SUM), self.expr(*b, PRODUCT)),
                SUM,
            ),
            Op::Mul(a, b) => (
                format!("{}*{}", self.expr(*a, PRODUCT), self.expr(*b, ATOM)),
                PRODUCT,
            ),
            Op::Div(a, b) => (
                format!("{}/{}", self.expr(*a, PRODUCT), self.expr(*b, ATOM)),
                PRODUCT,
            ),
            Op::Neg(a) => (format!("-{}", self.expr(*a, ATOM)), UNARY),
            Op::MulAdd(a, b, c) => {
                let ab = format!("{}*{}", self.expr(*a, PRODUCT), self.expr(*b, ATOM));
                (self.sum(ab, *c), SUM)
            }
            Op::Call(f, args) => {
                let args: Vec<String> = args.iter().map(|&a| self.expr(a, SUM)).collect();
                (format!("{f}({})", args.join(", ")), ATOM)
            }
            Op::Cmp(op, a, b) => (
                format!("{} {op} {}", self.expr(*a, SUM), self.expr(*b, SUM)),
                SUM,
            ),
            Op::Select { .. } | Op::Out(..) => {
                unreachable!("a select's values are always assigned to locals")
            }
        }
    }
}

/// The nodes node `i` reads. A select's value `k` reads the select (its condition) and
/// the arms' values `k` only, so that a value no output uses is not computed.
fn operands(nodes: &[Node], i: usize) -> Vec<usize> {
    match &nodes[i].op {
        Op::Var(_) | Op::Lit(_) => vec![],
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) | Op::Cmp(_, a, b) => {
            vec![*a, *b]
        }
        Op::Neg(a) => vec![*a],
        Op::MulAdd(a, b, c) => vec![*a, *b, *c],
        Op::Call(_, args) => args.clone(),
        Op::Select { cond, .. } => vec![*cond],
        Op::Out(s, k) => match &nodes[*s].op {
            Op::Select { then, other, .. } => vec![*s, then[*k], other[*k]],
            _ => unreachable!("a select's value reads a select"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(stmts: &[Stmt]) -> String {
        let mut s = String::new();
        for st in stmts {
            match st {
                Stmt::Let(n, e) => s.push_str(&format!("{n} = {e}; ")),
                Stmt::If {
                    cond, then, other, ..
                } => s.push_str(&format!(
                    "if {cond} {{ {}}} else {{ {}}} ",
                    text(then),
                    text(other)
                )),
            }
        }
        s
    }

    /// The parentheses follow the operation order: a right operand of the same
    /// precedence is parenthesised, a left one is not.
    #[test]
    fn operation_order_is_kept_by_parentheses() {
        let got = record(["y"], || {
            let (a, b, c) = (Traced::var("a"), Traced::var("b"), Traced::var("c"));
            [(a - (b - c)) * (a / (b * c)) + -(a * b) - (a + b) * c]
        });
        assert_eq!(
            text(&got),
            "y = (a - (b - c))*(a/(b*c)) - a*b - (a + b)*c; "
        );
    }

    /// A value used twice becomes a local; a branch prints as one `if` that assigns the
    /// chosen values, with the statements of each arm inside it.
    #[test]
    fn shared_values_and_branches() {
        let got = record(["d0", "d1"], || {
            let (x, t) = (Traced::var("x"), Traced::var("t"));
            let e = x * x;
            let two = Traced::choose(
                t.lt(x),
                || {
                    let w = (e + x).named("w");
                    [w * w, e]
                },
                || [e.sqrt(), e.sign()],
            );
            [two[0], two[1] + e]
        });
        assert_eq!(
            text(&got),
            "tmp1 = x*x; if t < x { w = tmp1 + x; d0 = w*w; tmp2 = tmp1; } else \
             { d0 = sqrt(tmp1); tmp2 = sign(tmp1); } d1 = tmp2 + tmp1; "
        );
    }

    /// A name already taken (an input's, an output's or another value's) gets a suffix,
    /// so that no local overwrites a value still needed.
    #[test]
    fn a_taken_name_gets_a_suffix() {
        let got = record(["y"], || {
            let x = Traced::var("x");
            let a = (x * x).named("x");
            let b = (a + x).named("y");
            let c = (b * a).named("y");
            [c - b]
        });
        assert_eq!(
            text(&got),
            "x_2 = x*x; y_2 = x_2 + x; y_3 = y_2*x_2; y = y_3 - y_2; "
        );
    }
    /// A select's value no output uses is not computed, nor what only it reads (a C
    /// compiler under -Werror would refuse a local set but never used).
    #[test]
    fn an_unused_select_value_is_not_computed() {
        let got = record(["d0"], || {
            let (x, t) = (Traced::var("x"), Traced::var("t"));
            let [a, _] = Traced::choose(t.lt(x), || [x * x, (x + t).named("w")], || [x, t]);
            [a]
        });
        assert_eq!(text(&got), "if t < x { d0 = x*x; } else { d0 = x; } ");
    }

    /// Nested branches, a double negation and signed literals print so that they parse as
    /// the operations recorded (`-(-x)`, not the C decrement `--x`).
    #[test]
    fn nested_branches_negations_and_literals() {
        let got = record(["y"], || {
            let (x, t) = (Traced::var("x"), Traced::var("t"));
            let v = Traced::pick(
                t.gt(x),
                || Traced::pick(x.le(t), || -(-x), || x * Traced::of(-0.0)),
                || -Traced::of(-2.5),
            );
            [v]
        });
        assert_eq!(
            text(&got),
            "if t > x { if x <= t { tmp1 = -(-x); } else { tmp1 = x*(#-0.0#); } y = tmp1; } \
             else { y = -(#-2.5#); } "
        );
    }

    /// An output may not take an input's name: the code would overwrite the input while it
    /// may still read it.
    #[test]
    #[should_panic(expected = "has the name of an input")]
    fn an_output_named_as_an_input_is_refused() {
        record(["x0", "x1"], || {
            let (a, b) = (Traced::var("x0"), Traced::var("x1"));
            [a + b, a * b]
        });
    }
    /// The simulation's own tanh, exp and pow print as the platform's functions.
    #[test]
    fn fast_functions_print_as_the_platforms() {
        let got = record(["y"], || {
            let (x, p) = (Traced::var("x"), Traced::var("p"));
            [x.fast_tanh() + x.fast_exp() * x.fast_powf(p)]
        });
        assert_eq!(text(&got), "y = tanh(x) + exp(x)*pow(x, p); ");
    }
    /// A value the model names as the output it is assigned to keeps that name (no
    /// `fh_2 = …; fh = fh_2;`).
    #[test]
    fn a_value_named_as_its_output_keeps_the_name() {
        let got = record(["fh"], || {
            let x = Traced::var("x");
            [Traced::pick(x.gt(Traced::of(0.0)), || x * x, || -x).named("fh")]
        });
        assert_eq!(text(&got), "if x > #0.0# { fh = x*x; } else { fh = -x; } ");
    }
}
