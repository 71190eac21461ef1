//! What differs between the programming languages the code is exported in
//! ([`Dialect`]), and the printing written once over it: expressions ([`expr`]),
//! statement lists with their branches ([`stmts`]), a controller's blocks ([`block`])
//! and helpers ([`helpers`]). Each language's file implements [`Dialect`] (C once per
//! precision) and lays out its documents with these printers, keeping in itself only
//! its own idioms (a C header's structs and guards, a Python module's lists, a MATLAB
//! function file's persistent struct).
//!
//! Expressions arrive in the tokens of [`crate::law_code`]: C-like infix, the calls
//! [`CALLS`] and literals `#0.5#`.

use std::fmt::Write;

use crate::controller::code::{helper, Block, Code, Constant, Helper};
use crate::law_code::Stmt;

/// The calls an expression may hold, which every dialect spells (`tanh` → `math.tanh`).
pub(crate) const CALLS: [&str; 10] = [
    "sig", "sign", "fal", "sat", "fhan", "tanh", "exp", "pow", "fabs", "sqrt",
];

/// How one language writes what the shared printers print.
pub(crate) trait Dialect {
    /// The spelling of call `name`, one of [`CALLS`] (`tanh` → `math.tanh`).
    fn call(&self, name: &str) -> String;
    /// The suffix of numeric literals (`f` for C's float).
    fn literal_suffix(&self) -> &'static str {
        ""
    }
    /// `name = expr` as a statement.
    fn assign(&self, name: &str, expr: &str) -> String;
    /// The line opening `if cond`.
    fn if_open(&self, cond: &str) -> String;
    /// The line between the two branches.
    fn else_line(&self) -> &'static str;
    /// The line closing the branches, if the language has one.
    fn if_close(&self) -> Option<&'static str>;
    /// One level of indentation inside a branch.
    fn indent(&self) -> &'static str;
    /// The indentation of a function's body.
    fn body_indent(&self) -> &'static str;

    /// A controller block's comment and signature, up to its body (lines with their
    /// newlines).
    fn block_open(&self, b: &Block) -> String;
    /// The body line that reads constant `name`.
    fn bind(&self, name: &str) -> String;
    /// The body line that marks an input the block does not read, if the language needs one.
    fn unused(&self, _input: &str) -> Option<String> {
        None
    }
    /// The body line assigning `name` (an output of `b` or a local).
    fn block_assign(&self, b: &Block, name: &str, expr: &str) -> String;
    /// What ends a block: its return and close, and the blank lines after it.
    fn block_close(&self, b: &Block) -> String;

    /// A traced helper's comment and signature (and declarations), up to its statements.
    fn helper_open(&self, name: &str, h: &Helper) -> String;
    /// What ends a traced helper.
    fn helper_close(&self, h: &Helper) -> String;
    /// The language's own primitive `name` (`sign`, `sig`, `sat`), whole.
    fn primitive(&self, name: &str) -> String;
}

/// `e` in dialect `d`: literals `#0.5#` → `0.5<suffix>`, each call of [`CALLS`] spelt.
pub(crate) fn expr(d: &(impl Dialect + ?Sized), e: &str) -> String {
    let mut out = String::new();
    for (i, part) in e.split('#').enumerate() {
        out.push_str(part);
        if i % 2 == 1 {
            out.push_str(d.literal_suffix());
        }
    }
    let chars: Vec<char> = out.chars().collect();
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut result = String::new();
    let mut i = 0;
    while i < chars.len() {
        if !word(chars[i]) {
            result.push(chars[i]);
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && word(chars[i]) {
            i += 1;
        }
        let name: String = chars[start..i].iter().collect();
        if chars.get(i) == Some(&'(') && CALLS.contains(&name.as_str()) {
            result.push_str(&d.call(&name));
        } else {
            result.push_str(&name);
        }
    }
    result
}

/// The statements `list` at indentation `indent`, branches nested one level deeper.
pub(crate) fn stmts(out: &mut String, d: &(impl Dialect + ?Sized), list: &[Stmt], indent: &str) {
    for s in list {
        match s {
            Stmt::Let(n, e) => {
                let _ = writeln!(out, "{indent}{}", d.assign(n, &expr(d, e)));
            }
            Stmt::If {
                cond, then, other, ..
            } => {
                let inner = format!("{indent}{}", d.indent());
                let _ = writeln!(out, "{indent}{}", d.if_open(&expr(d, cond)));
                stmts(out, d, then, &inner);
                let _ = writeln!(out, "{indent}{}", d.else_line());
                stmts(out, d, other, &inner);
                if let Some(close) = d.if_close() {
                    let _ = writeln!(out, "{indent}{close}");
                }
            }
        }
    }
}

/// A controller block as a function: its constants read, unread inputs marked, its
/// statements, its outputs returned.
pub(crate) fn block(o: &mut String, d: &impl Dialect, b: &Block, constants: &[Constant]) {
    let ind = d.body_indent();
    o.push_str(&d.block_open(b));
    for c in b.constants(constants) {
        let _ = writeln!(o, "{ind}{}", d.bind(c.name));
    }
    for i in b.unused_inputs() {
        if let Some(line) = d.unused(i) {
            let _ = writeln!(o, "{ind}{line}");
        }
    }
    for (n, e) in &b.stmts {
        let _ = writeln!(o, "{ind}{}", d.block_assign(b, n, &expr(d, e)));
    }
    o.push_str(&d.block_close(b));
}

/// Every helper the controller's code calls, in definition order: the traced ones
/// (`fal`, `fhan`) printed from their statements, the primitives as the dialect writes them.
pub(crate) fn helpers(o: &mut String, d: &impl Dialect, code: &Code) {
    for name in code.helpers() {
        match helper(name) {
            Some(h) => {
                o.push_str(&d.helper_open(name, &h));
                stmts(o, d, &h.stmts, d.body_indent());
                o.push_str(&d.helper_close(&h));
            }
            None => o.push_str(&d.primitive(name)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dialect that spells every call `<name>_` and writes `f` after literals.
    struct Probe;

    impl Dialect for Probe {
        fn call(&self, name: &str) -> String {
            format!("{name}_")
        }
        fn literal_suffix(&self) -> &'static str {
            "f"
        }
        fn assign(&self, name: &str, expr: &str) -> String {
            format!("{name} := {expr}")
        }
        fn if_open(&self, cond: &str) -> String {
            format!("when {cond}")
        }
        fn else_line(&self) -> &'static str {
            "otherwise"
        }
        fn if_close(&self) -> Option<&'static str> {
            Some("done")
        }
        fn indent(&self) -> &'static str {
            ".."
        }
        fn body_indent(&self) -> &'static str {
            ""
        }
        fn block_open(&self, b: &Block) -> String {
            format!("{}\n", b.func)
        }
        fn bind(&self, name: &str) -> String {
            format!("read {name}")
        }
        fn block_assign(&self, _: &Block, name: &str, expr: &str) -> String {
            self.assign(name, expr)
        }
        fn block_close(&self, _: &Block) -> String {
            "end\n".into()
        }
        fn helper_open(&self, name: &str, _: &Helper) -> String {
            format!("{name}\n")
        }
        fn helper_close(&self, _: &Helper) -> String {
            "end\n".into()
        }
        fn primitive(&self, name: &str) -> String {
            format!("primitive {name}\n")
        }
    }

    #[test]
    fn calls_and_literals_are_spelt_and_nothing_else() {
        assert_eq!(
            expr(&Probe, "-rho2*tanh(s) + fabs(y)*#8.0# - sig(e, #0.5#)"),
            "-rho2*tanh_(s) + fabs_(y)*8.0f - sig_(e, 0.5f)"
        );
        // a name that merely contains a call, a call's name not called, a prefix
        assert_eq!(
            expr(&Probe, "xtanh(a) + exp + signal(b) + pow (c)"),
            "xtanh(a) + exp + signal(b) + pow (c)"
        );
    }

    #[test]
    fn branches_nest_in_the_dialects_forms() {
        let list = vec![
            Stmt::Let("a".into(), "fabs(x)".into()),
            Stmt::If {
                cond: "a > #1.0#".into(),
                outs: vec!["b".into()],
                then: vec![Stmt::Let("b".into(), "a".into())],
                other: vec![Stmt::Let("b".into(), "#0.0#".into())],
            },
        ];
        let mut o = String::new();
        stmts(&mut o, &Probe, &list, "  ");
        assert_eq!(
            o,
            "  a := fabs_(x)\n  when a > 1.0f\n  ..b := a\n  otherwise\n  ..b := 0.0f\n  done\n"
        );
    }
}
