//! `--format c`: a header-only C implementation, parameters baked in as `static const`,
//! in double and in float (a filter: double only, see [`crate::filter`]).
//!
//! - A differentiator: one state struct and an `init`/`update`/`estimate`/`tracked`
//!   set per precision (`<id>_update`, `<id>_update_f`), the ODE's right-hand side as
//!   `<id>_deriv` stepped by the scheme's plan.
//! - A controller: one `static inline` function per block (TD, its output, the nominal
//!   law, the observer, the control law), then `control`, `deriv` and `step` (`<id>_step`,
//!   `<id>_step_f`) composing them.
//! - A filter: its design as arrays and its update as loops.

use std::fmt::Write;

use sim::differentiator::filters::Realisation;

use super::dialect::{block, helpers, stmts, Dialect};
use super::Exporter;
use crate::controller::code::{code, Block, Code, Helper};
use crate::controller::{ascii, ControllerSet, FIELDS};
use crate::filter::{arrays, FilterSet};
use crate::law_code::{body, locals};
use crate::step_plan::{described, StepPlan};
use crate::{lit, lit32, wrap, ExportSet};

/// The C format.
pub(crate) struct C;

/// One of the two precisions every header holds.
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

/// C in one precision, for the set whose identifier is `id` (the helpers carry it, so
/// that two headers can be included together).
struct Syntax<'a> {
    id: &'a str,
    p: &'a Precision,
}

impl Dialect for Syntax<'_> {
    fn call(&self, name: &str) -> String {
        match name {
            "sig" | "sign" | "fal" | "sat" | "fhan" => format!("{}_{name}{}", self.id, self.p.sfx),
            libm => format!("{libm}{}", self.p.libm),
        }
    }
    fn literal_suffix(&self) -> &'static str {
        if self.p.sfx.is_empty() {
            ""
        } else {
            "f"
        }
    }
    fn assign(&self, name: &str, expr: &str) -> String {
        format!("{name} = {expr};")
    }
    fn if_open(&self, cond: &str) -> String {
        format!("if ({cond}) {{")
    }
    fn else_line(&self) -> &'static str {
        "} else {"
    }
    fn if_close(&self) -> Option<&'static str> {
        Some("}")
    }
    fn indent(&self) -> &'static str {
        "    "
    }
    fn body_indent(&self) -> &'static str {
        "    "
    }

    fn block_open(&self, b: &Block) -> String {
        let (id, t, s) = (self.id, self.p.ty, self.p.sfx);
        let single = b.outputs.len() == 1;
        let mut args: Vec<String> = b.inputs.iter().map(|i| format!("{t} {i}")).collect();
        if !single {
            args.extend(b.outputs.iter().map(|n| format!("{t} *{n}")));
        }
        format!(
            "/* {} */\nstatic inline {} {id}_{}{s}({}) {{\n",
            wrap(&format!("{}.", b.doc), 90, " * ").trim_start_matches(" * "),
            if single { t } else { "void" },
            b.func,
            args.join(", ")
        )
    }
    fn bind(&self, name: &str) -> String {
        format!("const {} {name} = {}_{name}{};", self.p.ty, self.id, self.p.sfx)
    }
    fn unused(&self, input: &str) -> Option<String> {
        Some(format!("(void){input};"))
    }
    fn block_assign(&self, b: &Block, name: &str, expr: &str) -> String {
        if b.outputs.len() > 1 && b.outputs.contains(&name) {
            format!("*{name} = {expr};")
        } else {
            format!("const {} {name} = {expr};", self.p.ty)
        }
    }
    fn block_close(&self, b: &Block) -> String {
        match b.outputs {
            [one] => format!("    return {one};\n}}\n\n"),
            _ => "}\n\n".into(),
        }
    }

    fn helper_open(&self, name: &str, h: &Helper) -> String {
        let (id, t, s) = (self.id, self.p.ty, self.p.sfx);
        let params: Vec<String> = h.params.iter().map(|n| format!("{t} {n}")).collect();
        format!(
            "/* {} */\nstatic inline {t} {id}_{name}{s}({}) {{\n    {t} {};\n",
            h.doc,
            params.join(", "),
            locals(&h.stmts).join(", ")
        )
    }
    fn helper_close(&self, h: &Helper) -> String {
        format!("    return {};\n}}\n", h.result)
    }
    fn primitive(&self, name: &str) -> String {
        let (id, t, s, m) = (self.id, self.p.ty, self.p.sfx, self.p.libm);
        let (z, one) = (self.p.small(0.0), self.p.small(1.0));
        match name {
            "sign" => format!(
                "/* sign(z), 0 at 0. */\nstatic inline {t} {id}_sign{s}({t} z) {{ return z > {z} ? {one} : (z < {z} ? -{one} : {z}); }}\n"
            ),
            "sig" => format!(
                "/* sig(z, p) = sign(z)*|z|^p. */\nstatic inline {t} {id}_sig{s}({t} z, {t} p) {{ return {id}_sign{s}(z) * pow{m}(fabs{m}(z), p); }}\n"
            ),
            "sat" => format!(
                "/* The actuator limit: u clamped to [-m, m]. */\nstatic inline {t} {id}_sat{s}({t} u, {t} m) {{ return u < -m ? -m : (u > m ? m : u); }}\n"
            ),
            other => unreachable!("primitive {other}"),
        }
    }
}

impl Exporter for C {
    fn name(&self) -> &'static str {
        "c"
    }

    fn title(&self) -> &'static str {
        "A header-only C implementation, double and float"
    }

    fn differentiator(&self, set: &ExportSet) -> String {
        differentiator(set)
    }

    fn controller(&self, set: &ControllerSet) -> String {
        controller(set)
    }

    fn filter(&self, set: &FilterSet) -> String {
        filter(set)
    }
}

// ---- a differentiator ----

fn differentiator(set: &ExportSet) -> String {
    let id = set.ident();
    let guard = format!("{}_H", id.to_ascii_uppercase());
    let law = &set.law;
    let code = body(law);
    let vars = locals(&code);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "/* {id}.h: the tuned {kind} \"{name}\" at sample period Ts = {ts} s, generated by\n\
         \x20* `sond export --format c` (sond {tool}, tuned record schema_version {sv}).\n\
         \x20* Step: {stepping}.\n\
         \x20* Double: <id>_update reproduces the Rust reference (sim::sampled::sampled_step) to\n\
         \x20* 1e-12 (bit for bit where libm's tanh/pow are the ones Rust calls; sond's SOND uses its\n\
         \x20* own tanh, within 8 ulp of libm's, and fused multiply-adds, so the SOND agrees to\n\
         \x20* ~1e-12); compile without -ffast-math and with -ffp-contract=off (GCC's default under\n\
         \x20* -std=c99; clang's is on) to keep the order of operations. Float: <id>_update_f, the same operations in single precision.\n\
         \x20*\n\
         \x20* Use: {id}_state s; {id}_init(&s); each sample: {id}_update(&s, r_k);\n\
         \x20* then {id}_estimate(&s) is the derivative estimate, {id}_tracked(&s) the tracked input.\n\
         \x20*/",
        kind = set.kind,
        name = set.name,
        ts = set.ts,
        tool = set.tool_version,
        sv = set.schema_version,
        stepping = set.stepping(),
    );
    let _ = writeln!(o, "#ifndef {guard}\n#define {guard}\n\n#include <math.h>\n");
    let _ = writeln!(
        o,
        "/* Tuned parameters (for reference; the update uses the constants below). */"
    );
    let up = id.to_ascii_uppercase();
    for (n, v) in &set.params {
        let _ = writeln!(o, "#define {up}_PARAM_{} {}", n.to_ascii_uppercase(), lit(*v));
    }
    let _ = writeln!(o, "#define {up}_TS {}\n", lit(set.ts));
    for p in [&DOUBLE, &FLOAT] {
        let d = Syntax { id: &id, p };
        let (ty, sfx) = (p.ty, p.sfx);
        let litp = |v: f64| p.lit(v);
        let _ = writeln!(o, "/* ---- {ty} ---- */\n");
        let _ = writeln!(
            o,
            "typedef struct {{ {ty} x0, x1; unsigned long k; }} {id}_state{sfx};\n"
        );
        let _ = writeln!(o, "static const {ty} {id}_ts{sfx} = {};", litp(set.ts));
        for (n, v) in law.constants() {
            let _ = writeln!(o, "static const {ty} {id}_{n}{sfx} = {};", litp(v));
        }
        let (one, zero) = (litp(1.0), litp(0.0));
        let _ = writeln!(
            o,
            "\nstatic inline {ty} {id}_sign{sfx}({ty} z) {{ return z > {zero} ? {one} : (z < {zero} ? -{one} : {zero}); }}"
        );
        let (pow, fabs) = (d.call("pow"), d.call("fabs"));
        let _ = writeln!(
            o,
            "static inline {ty} {id}_sig{sfx}({ty} z, {ty} p) {{ return {id}_sign{sfx}(z) * {pow}({fabs}(z), p); }}\n"
        );
        let bind = |o: &mut String| {
            for (n, _) in law.constants() {
                let _ = writeln!(o, "    const {ty} {n} = {id}_{n}{sfx};");
                let _ = writeln!(o, "    (void){n};");
            }
            let _ = writeln!(o, "    {ty} {};", vars.join(", "));
        };
        let _ = writeln!(o, "static inline void {id}_init{sfx}({id}_state{sfx} *s) {{ s->x0 = {zero}; s->x1 = {zero}; s->k = 0; }}\n");
        // The sample time as Rust forms it: k·Ts in double, then rounded to the precision.
        let _ = writeln!(
            o,
            "static inline {ty} {id}_time{sfx}(const {id}_state{sfx} *s) {{ return ({ty})((double)s->k * {}); }}\n",
            lit(set.ts)
        );
        if law.is_discrete() {
            let _ = writeln!(
                o,
                "/* One sample of Han TD's discrete update with input u. */"
            );
            let _ = writeln!(
                o,
                "static inline void {id}_update{sfx}({id}_state{sfx} *s, {ty} u) {{"
            );
            bind(&mut o);
            let _ = writeln!(
                o,
                "    const {ty} ts = {id}_ts{sfx};\n    const {ty} x0 = s->x0, x1 = s->x1;"
            );
            stmts(&mut o, &d, &code, "    ");
            let _ = writeln!(o, "    s->x0 = n0; s->x1 = n1; s->k += 1;\n}}\n");
        } else {
            let _ = writeln!(
                o,
                "/* The ODE's right-hand side at time t, state x, input u. */"
            );
            let _ = writeln!(
                o,
                "static inline void {id}_deriv{sfx}({ty} t, const {ty} x[2], {ty} u, {ty} dx[2]) {{"
            );
            bind(&mut o);
            let _ = writeln!(
                o,
                "    const {ty} x0 = x[0], x1 = x[1];\n    (void)t; (void)x0; (void)x1; (void)u;"
            );
            stmts(&mut o, &d, &code, "    ");
            let _ = writeln!(o, "    dx[0] = d0;\n    dx[1] = d1;\n}}\n");
            let _ = writeln!(o, "/* One sample: the input u held over Ts. */");
            let _ = writeln!(
                o,
                "static inline void {id}_update{sfx}({id}_state{sfx} *s, {ty} u) {{"
            );
            let _ = writeln!(o, "    const {ty} ts = {id}_ts{sfx};\n    const {ty} t = {id}_time{sfx}(s);\n    const {ty} x[2] = {{ s->x0, s->x1 }};");
            let plan = StepPlan::of(set.scheme);
            for (name, v) in &plan.fractions {
                let _ = writeln!(o, "    const {ty} {name} = {} * ts;", litp(*v));
            }
            let mut arrays: Vec<String> = (1..=plan.stages.len())
                .map(|i| format!("k{i}[2]"))
                .collect();
            if plan.stages.iter().any(|s| !s.terms.is_empty()) {
                arrays.push("xa[2]".into());
            }
            let _ = writeln!(o, "    {ty} {};", arrays.join(", "));
            for (i, stage) in plan.stages.iter().enumerate() {
                let from = if stage.terms.is_empty() {
                    "x"
                } else {
                    for n in 0..2 {
                        let e =
                            plan.stage_state(i, &format!("x[{n}]"), |j| format!("k{}[{n}]", j + 1));
                        let _ = write!(o, "{}xa[{n}] = {e};", if n == 0 { "    " } else { " " });
                    }
                    let _ = writeln!(o);
                    "xa"
                };
                let _ = writeln!(
                    o,
                    "    {id}_deriv{sfx}({}, {from}, u, k{});",
                    stage.time,
                    i + 1
                );
            }
            if let Some(den) = plan.den {
                let _ = writeln!(o, "    const {ty} w = ts / {};", litp(den));
            }
            for n in 0..2 {
                let e = plan.update(
                    &format!("x[{n}]"),
                    plan.w(),
                    |j| format!("k{}[{n}]", j + 1),
                    litp,
                );
                let _ = writeln!(o, "    s->x{n} = {e};");
            }
            let _ = writeln!(o, "    s->k += 1;\n}}\n");
        }
        let scale = if law.scale().is_some() {
            format!("{id}_scale{sfx} * ")
        } else {
            String::new()
        };
        let _ = writeln!(
            o,
            "/* The derivative estimate and the tracked input held in the state. */"
        );
        let _ = writeln!(o, "static inline {ty} {id}_estimate{sfx}(const {id}_state{sfx} *s) {{ return {scale}s->x1; }}");
        let _ = writeln!(o, "static inline {ty} {id}_tracked{sfx}(const {id}_state{sfx} *s) {{ return {scale}s->x0; }}\n");
    }
    let _ = writeln!(o, "#endif /* {guard} */");
    o
}

// ---- a controller ----

fn precision(o: &mut String, set: &ControllerSet, code: &Code, id: &str, p: &Precision) {
    let d = Syntax { id, p };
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
    helpers(o, &d, code);
    o.push('\n');
    for b in code.blocks() {
        block(o, &d, b, &code.constants);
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

fn controller(set: &ControllerSet) -> String {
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

// ---- a filter ----

/// `v` as the body of a C array initialiser.
fn array_body(v: &[f64]) -> String {
    let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
    wrap(&body.join(", "), 96, "    ")
}

fn filter(set: &FilterSet) -> String {
    let id = set.ident();
    let guard = format!("{}_H", id.to_ascii_uppercase());
    let mut o = String::new();
    let _ = writeln!(
        o,
        "/* {id}.h: the tuned {kind} \"{name}\" designed for sample period Ts = {ts} s, generated\n\
         \x20* by `sond export --format c` (sond {tool}, tuned record schema_version {sv}).\n\
         \x20* Update: {stepping}, the operations of the Rust reference in the same order: it\n\
         \x20* reproduces Rust bit for bit in double; compile without -ffast-math and with\n\
         \x20* -ffp-contract=off. Double only (see docs/export.md).\n\
         \x20*\n\
         \x20* Use: {id}_state s; {id}_init(&s); each sample: {id}_update(&s, r_k);\n\
         \x20* then {id}_estimate(&s) is the derivative estimate, {id}_tracked(&s) the tracked input.\n\
         \x20*/",
        kind = set.kind,
        name = set.name,
        ts = set.filter.ts,
        tool = set.tool_version,
        sv = set.schema_version,
        stepping = set.stepping(),
    );
    let _ = writeln!(o, "#ifndef {guard}\n#define {guard}\n");
    let up = id.to_ascii_uppercase();
    for (n, v) in &set.params {
        let _ = writeln!(o, "#define {up}_PARAM_{} {}", n.to_ascii_uppercase(), lit(*v));
    }
    let _ = writeln!(o, "#define {up}_TS {}\n", lit(set.filter.ts));
    for (n, v) in arrays(&set.filter) {
        let _ = writeln!(
            o,
            "static const double {id}_{n}[{}] = {{\n{}\n}};",
            v.len(),
            array_body(&v)
        );
    }
    match &set.filter.realisation {
        Realisation::Fir { estimate, .. } => {
            let n = estimate.len();
            let _ = writeln!(
                o,
                "\ntypedef struct {{ double w[{w}]; int head; double tracked, estimate; }} {id}_state;\n\n\
                 static inline void {id}_init({id}_state *s) {{\n    int j;\n    for (j = 0; j < {w}; j++) s->w[j] = 0.0;\n    s->head = 0; s->tracked = 0.0; s->estimate = 0.0;\n}}\n\n\
                 /* One sample r: the window of the last {n} samples, newest first, then the sums. */\n\
                 static inline void {id}_update({id}_state *s, double r) {{\n    int j;\n    double e = 0.0, p = 0.0;\n    const double *win;\n\
                 \x20   s->head = s->head == 0 ? {last} : s->head - 1;\n    s->w[s->head] = r;\n    s->w[s->head + {n}] = r;\n    win = s->w + s->head;\n\
                 \x20   for (j = 0; j < {n}; j++) e = e + {id}_h_e[j] * win[j];\n\
                 \x20   for (j = 0; j < {n}; j++) p = p + {id}_h_p[j] * win[j];\n\
                 \x20   s->estimate = e; s->tracked = p;\n}}\n",
                w = 2 * n,
                last = n - 1,
            );
        }
        Realisation::StateSpace(s) => {
            let n = s.order();
            let _ = writeln!(
                o,
                "\ntypedef struct {{ double w[{n}]; double tracked, estimate; }} {id}_state;\n\n\
                 static inline void {id}_init({id}_state *s) {{\n    int j;\n    for (j = 0; j < {n}; j++) s->w[j] = 0.0;\n    s->tracked = 0.0; s->estimate = 0.0;\n}}\n\n\
                 /* One sample r: the outputs from the state and r, then the state for the next. */\n\
                 static inline void {id}_update({id}_state *s, double r) {{\n    int i, j;\n    double e = 0.0, p = 0.0, next[{n}];\n\
                 \x20   for (j = 0; j < {n}; j++) e = e + {id}_ce[j] * s->w[j];\n    e = e + {id}_de[0] * r;\n\
                 \x20   for (j = 0; j < {n}; j++) p = p + {id}_cp[j] * s->w[j];\n    p = p + {id}_dp[0] * r;\n\
                 \x20   for (i = 0; i < {n}; i++) {{\n        double v = 0.0;\n        for (j = 0; j < {n}; j++) v = v + {id}_a[i * {n} + j] * s->w[j];\n        next[i] = v + {id}_b[i] * r;\n    }}\n\
                 \x20   for (i = 0; i < {n}; i++) s->w[i] = next[i];\n    s->estimate = e; s->tracked = p;\n}}\n"
            );
        }
    }
    let _ = writeln!(
        o,
        "/* The derivative estimate and the tracked input after the last sample. */\n\
         static inline double {id}_estimate(const {id}_state *s) {{ return s->estimate; }}\n\
         static inline double {id}_tracked(const {id}_state *s) {{ return s->tracked; }}\n\n\
         #endif /* {guard} */"
    );
    o
}
