//! `--format c` for a controller set: a header-only sampled ADRC controller, parameters
//! baked in as `static const`, in double (`<id>_step`) and in float (`<id>_step_f`).
//! One `static inline` function per block (TD, its output, the nominal law, the
//! observer, the control law), then `control`, `deriv` and `step` composing them.

use std::fmt::Write;

use super::code::{code, helper, Block, Code};
use super::{ascii, ControllerSet};
use crate::c::stmts;
use crate::law_code::locals;
use crate::law_code::Dialect;
use crate::step_plan::{described, StepPlan};
use crate::{lit, lit32, wrap};

/// The state's fields, in the order of `sim::adrc::ControllerState`.
pub const FIELDS: [&str; 6] = ["td1", "td2", "z1", "z2", "z3", "integral"];

struct Precision {
    ty: &'static str,
    /// Suffix of every name of this precision (`_f` for float).
    sfx: &'static str,
    /// Suffix of the libm functions (`f` for float).
    libm: &'static str,
}

const DOUBLE: Precision = Precision {
    ty: "double",
    sfx: "",
    libm: "",
};
const FLOAT: Precision = Precision {
    ty: "float",
    sfx: "_f",
    libm: "f",
};

impl Precision {
    fn dialect(&self, id: &str) -> Dialect {
        let mut calls: Vec<(&'static str, String)> = ["sig(", "sign(", "fal(", "sat(", "fhan("]
            .into_iter()
            .map(|t| (t, format!("{id}_{}{}(", &t[..t.len() - 1], self.sfx)))
            .collect();
        for t in ["tanh(", "exp(", "pow(", "fabs(", "sqrt("] {
            calls.push((t, format!("{}{}(", &t[..t.len() - 1], self.libm)));
        }
        Dialect {
            calls,
            literal_suffix: if self.sfx.is_empty() { "" } else { "f" },
        }
    }

    /// A small exact literal of this precision (`0.5`, `2.0f`).
    fn small(&self, v: f64) -> String {
        if self.sfx.is_empty() {
            format!("{v:?}")
        } else {
            format!("{:?}f", v as f32)
        }
    }

    /// A constant of this precision in shortest round-trip form.
    fn lit(&self, v: f64) -> String {
        if self.sfx.is_empty() {
            lit(v)
        } else {
            format!("{}f", lit32(v))
        }
    }
}

fn helpers(o: &mut String, code: &Code, id: &str, p: &Precision) {
    let (t, s, m) = (p.ty, p.sfx, p.libm);
    let l = |v: f64| p.small(v);
    for h in code.helpers() {
        if let Some(traced) = helper(h) {
            let params: Vec<String> = traced.params.iter().map(|n| format!("{t} {n}")).collect();
            let _ = writeln!(
                o,
                "/* {} */\nstatic inline {t} {id}_{h}{s}({}) {{\n    {t} {};",
                traced.doc,
                params.join(", "),
                locals(&traced.stmts).join(", ")
            );
            stmts(o, &p.dialect(id), &traced.stmts, "    ");
            let _ = writeln!(o, "    return {};\n}}", traced.result);
            continue;
        }
        match h {
            "sign" => {
                let _ = writeln!(
                    o,
                    "/* sign(z), 0 at 0. */\nstatic inline {t} {id}_sign{s}({t} z) {{ return z > {z} ? {one} : (z < {z} ? -{one} : {z}); }}",
                    z = l(0.0),
                    one = l(1.0)
                );
            }
            "sig" => {
                let _ = writeln!(
                    o,
                    "/* sig(z, p) = sign(z)*|z|^p. */\nstatic inline {t} {id}_sig{s}({t} z, {t} p) {{ return {id}_sign{s}(z) * pow{m}(fabs{m}(z), p); }}"
                );
            }
            "sat" => {
                let _ = writeln!(
                    o,
                    "/* The actuator limit: u clamped to [-m, m]. */\nstatic inline {t} {id}_sat{s}({t} u, {t} m) {{ return u < -m ? -m : (u > m ? m : u); }}"
                );
            }
            other => unreachable!("helper {other}"),
        }
    }
    o.push('\n');
}

fn block(o: &mut String, b: &Block, code: &Code, id: &str, p: &Precision) {
    let (t, s) = (p.ty, p.sfx);
    let d = p.dialect(id);
    let single = b.outputs.len() == 1;
    let mut args: Vec<String> = b.inputs.iter().map(|i| format!("{t} {i}")).collect();
    if !single {
        args.extend(b.outputs.iter().map(|n| format!("{t} *{n}")));
    }
    let _ = writeln!(
        o,
        "/* {} */",
        wrap(&format!("{}.", b.doc), 90, " * ").trim_start_matches(" * ")
    );
    let _ = writeln!(
        o,
        "static inline {} {id}_{}{s}({}) {{",
        if single { t } else { "void" },
        b.func,
        args.join(", ")
    );
    for c in b.constants(&code.constants) {
        let _ = writeln!(o, "    const {t} {n} = {id}_{n}{s};", n = c.name);
    }
    for i in b.unused_inputs() {
        let _ = writeln!(o, "    (void){i};");
    }
    for (n, e) in &b.stmts {
        if !single && b.outputs.contains(&n.as_str()) {
            let _ = writeln!(o, "    *{n} = {};", d.expr(e));
        } else {
            let _ = writeln!(o, "    const {t} {n} = {};", d.expr(e));
        }
    }
    if single {
        let _ = writeln!(o, "    return {};", b.outputs[0]);
    }
    let _ = writeln!(o, "}}\n");
}

fn precision(o: &mut String, set: &ControllerSet, code: &Code, id: &str, p: &Precision) {
    let (t, s) = (p.ty, p.sfx);
    let st = format!("{id}_state{s}");
    let l = |v: f64| p.small(v);
    let ctl = &set.controller;
    let (tracking, law, observer) = (ctl.tracking.name(), ctl.law.name(), ctl.observer.name());
    let _ = writeln!(o, "/* ======== {t} ======== */\n");
    let _ = writeln!(
        o,
        "/* The controller's state (start: all zero, {id}_init{s}). */\ntypedef struct {{\n\
         \x20   {t} td1, td2;   /* TD ({tracking}): its state */\n\
         \x20   {t} z1, z2, z3; /* observer ({observer}): estimates of y, dy/dt and the total disturbance */\n\
         \x20   {t} integral;   /* I, the integral of e0 = v1 - z1 */\n}} {st};\n"
    );
    let _ = writeln!(o, "/* Sample period Ts, s. */");
    let _ = writeln!(o, "static const {t} {id}_ts{s} = {};", p.lit(set.ts));
    let _ = writeln!(
        o,
        "/* The blocks' constants, derived in Rust (double) from the tuned parameters. */"
    );
    for c in &code.constants {
        let _ = writeln!(
            o,
            "static const {t} {id}_{n}{s} = {v}; /* {f} */",
            n = c.name,
            v = p.lit(c.value),
            f = c.from
        );
    }
    o.push('\n');
    helpers(o, code, id, p);
    for b in code.blocks() {
        block(o, b, code, id, p);
    }
    let _ = writeln!(
        o,
        "static inline void {id}_init{s}({st} *s) {{\n\
         {}}}\n",
        FIELDS
            .iter()
            .map(|f| format!("    s->{f} = {};\n", l(0.0)))
            .collect::<String>()
    );
    let _ = writeln!(
        o,
        "/* The control the state calls for at set-point r: TD output, errors, {law}, control law. */\n\
         static inline {t} {id}_control{s}(const {st} *s, {t} r) {{\n\
         \x20   {t} v1, v2;\n\
         \x20   {id}_td_reference{s}(s->td1, s->td2, r, &v1, &v2);\n\
         \x20   const {t} e0 = v1 - s->z1;\n\
         \x20   const {t} e1 = v2 - s->z2;\n\
         \x20   const {t} u0 = {id}_law_u0{s}(e0, e1, s->integral);\n\
         \x20   return {id}_control_law{s}(u0, s->z3);\n}}\n"
    );
    let _ = writeln!(
        o,
        "/* The state's time derivative with set-point r, measurement y and control u: TD, observer, I' = e0. */\n\
         static inline {st} {id}_deriv{s}(const {st} *s, {t} r, {t} y, {t} u) {{\n\
         \x20   {st} d;\n\
         \x20   {t} v1, v2;\n\
         \x20   {id}_td_deriv{s}(s->td1, s->td2, r, &d.td1, &d.td2);\n\
         \x20   {id}_observer_deriv{s}(s->z1, s->z2, s->z3, y, u, &d.z1, &d.z2, &d.z3);\n\
         \x20   {id}_td_reference{s}(s->td1, s->td2, r, &v1, &v2);\n\
         \x20   (void)v2;\n\
         \x20   d.integral = v1 - s->z1;\n\
         \x20   return d;\n}}\n"
    );
    let _ = writeln!(
        o,
        "/* x + a*d, field by field. */\nstatic inline {st} {id}_axpy{s}(const {st} *x, {t} a, const {st} *d) {{\n\
         \x20   {st} o;\n{}    return o;\n}}\n",
        FIELDS
            .iter()
            .map(|f| format!("    o.{f} = x->{f} + a * d->{f};\n"))
            .collect::<String>()
    );
    let _ = writeln!(
        o,
        "/* One sample: the control u for set-point r and measurement y (apply it and hold it\n\
         \x20* until the next sample), then the state advanced over Ts with r, y and u held\n\
         \x20* ({}). Returns u. */\n\
         static inline {t} {id}_step{s}({st} *s, {t} r, {t} y) {{\n\
         \x20   const {t} u = {id}_control{s}(s, r);\n\
         \x20   const {t} ts = {id}_ts{s};",
        described(set.scheme)
    );
    let plan = StepPlan::of(set.scheme);
    for (name, v) in &plan.fractions {
        let _ = writeln!(o, "    const {t} {name} = {} * ts;", l(*v));
    }
    for (i, stage) in plan.stages.iter().enumerate() {
        // x + c1·k1 + c2·k2 ...: one axpy per term, in that order
        let mut from = "s".to_string();
        for (n, (c, j)) in stage.terms.iter().enumerate() {
            let x = format!("x{}{}", i + 1, "_".repeat(stage.terms.len() - 1 - n));
            let _ = writeln!(
                o,
                "    const {st} {x} = {id}_axpy{s}({from}, {c}, &k{});",
                j + 1
            );
            from = format!("&{x}");
        }
        let _ = writeln!(
            o,
            "    const {st} k{} = {id}_deriv{s}({from}, r, y, u);",
            i + 1
        );
    }
    if let Some(den) = plan.den {
        let _ = writeln!(o, "    const {t} w = ts / {};", l(den));
    }
    for f in FIELDS {
        let next = plan.update(
            &format!("s->{f}"),
            plan.w(),
            |j| format!("k{}.{f}", j + 1),
            l,
        );
        let _ = writeln!(o, "    s->{f} = {next};");
    }
    let _ = writeln!(o, "    return u;\n}}\n");
}

/// The header.
pub fn render(set: &ControllerSet) -> String {
    let id = set.ident();
    let guard = format!("{}_H", id.to_ascii_uppercase());
    let code = code(set);
    let mut o = String::new();
    let intro = set.intro(&format!("{id}.h: the"), "Ts", "c");
    let accuracy = "Double reproduces the Rust reference (sim::adrc::Controller::sample_step) to \
        1e-12 of the control's scale: the same operations in the same order with libm's tanh, \
        exp and pow (bit for bit without a SOND; the SOND's tanh is sond's own in Rust, within \
        8 ulp of libm's, with fused multiply-adds). Compile without -ffast-math and with \
        -ffp-contract=off (GCC's default under -std=c99; clang's default is on) to keep the \
        order of operations. Float: the same operations in single \
        precision (its drift from double: docs/export.md, `sond export`).";
    let sig = &set.signals;
    let (y, what, u) = (ascii(sig.output_unit), sig.output, ascii(sig.control_unit));
    let _ = writeln!(
        o,
        "/* {}\n *\n{}\n *\n\
         \x20* Use (double; the float variant adds _f to every name):\n\
         \x20*   {id}_state s; {id}_init(&s);\n\
         \x20*   every Ts: u = {id}_step(&s, r, y);\n\
         \x20* r: set-point, y: measured output ({y} for the {what} loop), u: control ({u}).\n\
         \x20*\n{}\n *\n\
         \x20* Tuned parameters (config path = value, unit):",
        wrap(&intro, 90, " * ").trim_start_matches(" * "),
        wrap(&format!("Every Ts: {}.", set.stepping()), 90, " * "),
        wrap(accuracy, 90, " * "),
    );
    for p in &set.params {
        let _ = writeln!(o, " *   {} = {} [{}]", p.path, lit(p.value), p.unit);
    }
    let _ = writeln!(o, " * b0 from {}.\n */", set.b0_from);
    let _ = writeln!(o, "#ifndef {guard}\n#define {guard}\n\n#include <math.h>\n");
    precision(&mut o, set, &code, &id, &DOUBLE);
    precision(&mut o, set, &code, &id, &FLOAT);
    let _ = writeln!(o, "#endif /* {guard} */");
    o
}
