//! `--format matlab`: a MATLAB/GNU Octave function file `<id>.m`. Called with no
//! argument it returns a struct with the tuned parameters (`P.params`), the update's
//! constants (`P.const`; a filter: its design), the sample period and the scheme, built
//! on the first call only ([`built_once`]); called with a state it steps it by one sample.
//!
//! - A differentiator: `s = <id>(s, u)` with `s = [x0; x1; k]`; `<id>('filter', r)`.
//! - A controller: `[u, s] = <id>(s, r, y)` with `s = [td1; td2; z1; z2; z3; integral]`,
//!   one subfunction per block.
//! - A filter: `s = <id>(s, u)` with a struct state from `<id>('init')`.

use std::fmt::Write;

use sim::differentiator::filters::Realisation;

use super::dialect::{block, helpers, stmts, Dialect};
use super::Exporter;
use crate::controller::code::{code, Block, Helper};
use crate::controller::ControllerSet;
use crate::filter::{arrays, FilterSet};
use crate::law_code::body;
use crate::step_plan::{described, StepPlan};
use crate::{lit, wrap, ExportSet};

/// The MATLAB/Octave format.
pub(crate) struct Matlab;

/// MATLAB's statements in the file of identifier `id` (its helpers are subfunctions
/// named after it).
struct Syntax<'a> {
    id: &'a str,
}

impl Dialect for Syntax<'_> {
    fn call(&self, name: &str) -> String {
        match name {
            "sig" | "sign" | "fal" | "sat" | "fhan" => format!("{}_{name}", self.id),
            "pow" => "power".into(),
            "fabs" => "abs".into(),
            m => m.into(),
        }
    }
    fn assign(&self, name: &str, expr: &str) -> String {
        format!("{name} = {expr};")
    }
    fn if_open(&self, cond: &str) -> String {
        format!("if {cond}")
    }
    fn else_line(&self) -> &'static str {
        "else"
    }
    fn if_close(&self) -> Option<&'static str> {
        Some("end")
    }
    fn indent(&self) -> &'static str {
        "  "
    }
    fn body_indent(&self) -> &'static str {
        ""
    }

    fn block_open(&self, b: &Block) -> String {
        let outs = match b.outputs {
            [one] => one.to_string(),
            many => format!("[{}]", many.join(", ")),
        };
        format!(
            "function {outs} = {}_{}(C, {})\n{}\n",
            self.id,
            b.func,
            b.inputs.join(", "),
            wrap(&format!("{}.", b.doc), 90, "% ")
        )
    }
    fn bind(&self, name: &str) -> String {
        format!("{name} = C.{name};")
    }
    fn block_assign(&self, _: &Block, name: &str, expr: &str) -> String {
        self.assign(name, expr)
    }
    fn block_close(&self, _: &Block) -> String {
        "end\n\n".into()
    }

    fn helper_open(&self, name: &str, h: &Helper) -> String {
        format!(
            "function {} = {}_{name}({})\n% {}\n",
            h.result,
            self.id,
            h.params.join(", "),
            h.doc
        )
    }
    fn helper_close(&self, _: &Helper) -> String {
        "end\n\n".into()
    }
    fn primitive(&self, name: &str) -> String {
        let id = self.id;
        let text = match name {
            "sign" => format!(
                "function y = {id}_sign(z)\n% sign(z), 0 at 0.\nif z > 0\n  y = 1.0;\nelseif z < 0\n  y = -1.0;\nelse\n  y = 0.0;\nend\nend\n"
            ),
            "sig" => format!(
                "function y = {id}_sig(z, p)\n% sig(z, p) = sign(z)*|z|^p.\ny = {id}_sign(z) * power(abs(z), p);\nend\n"
            ),
            "sat" => format!(
                "function u = {id}_sat(u, m)\n% The actuator limit: u clamped to [-m, m].\n\
                 if u < -m\n  u = -m;\nelseif u > m\n  u = m;\nend\nend\n"
            ),
            other => unreachable!("primitive {other}"),
        };
        format!("{text}\n")
    }
}

impl Exporter for Matlab {
    fn name(&self) -> &'static str {
        "matlab"
    }

    fn title(&self) -> &'static str {
        "A MATLAB/Octave function file that builds a struct (once) and steps the update"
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

/// The parameter struct `P` built by the lines `build`, wrapped so that it is built on
/// the function's first call only (a `persistent` variable), not at every sample.
fn built_once(o: &mut String, build: &str) {
    let _ = writeln!(
        o,
        "% P is built on the first call only.\npersistent P;\nif isempty(P)"
    );
    for line in build.lines() {
        let _ = writeln!(o, "  {line}");
    }
    let _ = writeln!(o, "end");
}

/// The first lines of `P`'s build: its name, method, scheme and sample period.
fn struct_head(b: &mut String, name: &str, kind: &str, scheme: &str, ts: f64) {
    let _ = writeln!(
        b,
        "P = struct();\nP.name = '{name}';\nP.method = '{kind}';\nP.scheme = '{scheme}';\nP.ts = {};",
        lit(ts)
    );
}

/// `P.params`: a method's tuned parameters.
fn params(b: &mut String, params: &[(&'static str, f64)]) {
    let _ = writeln!(b, "P.params = struct();");
    for (n, v) in params {
        let _ = writeln!(b, "P.params.{n} = {};", lit(*v));
    }
}

// ---- a differentiator ----

fn differentiator(set: &ExportSet) -> String {
    let id = set.ident();
    let d = Syntax { id: &id };
    let law = &set.law;
    let code = body(law);
    let mut o = String::new();
    let _ = writeln!(o, "function out = {id}(s, u)");
    let _ = writeln!(
        o,
        "% {id}: the tuned {} \"{}\" at sample period Ts = {} s, generated by\n\
         % `sond export --format matlab` (sond {}, tuned record schema_version {}).\n\
         % Step: {}.\n\
         % P = {id}() returns the parameter struct; s = {id}(s, u) steps the state\n\
         % s = [x0; x1; k] (start from [0; 0; 0]) by one sample with input u; the derivative\n\
         % estimate is P.out_scale * s(2), the tracked input P.out_scale * s(1).\n\
         % est = {id}('filter', r) gives the estimate after each sample of a whole vector r.",
        set.kind,
        set.name,
        set.ts,
        set.tool_version,
        set.schema_version,
        set.stepping()
    );
    let mut b = String::new();
    struct_head(&mut b, &set.name, &set.kind, set.scheme_name(), set.ts);
    params(&mut b, &set.params);
    let _ = writeln!(b, "P.const = struct();");
    for (n, v) in law.constants() {
        let _ = writeln!(b, "P.const.{n} = {};", lit(v));
    }
    let scale = match law.scale() {
        Some(scale) => lit(scale),
        None => "1".into(),
    };
    let _ = writeln!(b, "P.out_scale = {scale};");
    built_once(&mut o, &b);
    let _ = writeln!(o, "if nargin == 0\n  out = P;\n  return;\nend");
    let _ = writeln!(
        o,
        "if ischar(s) && strcmp(s, 'filter')\n  \
         % est = {id}('filter', r): the estimate after each sample of the vector r, from the\n  \
         % zero state (the per-sample update in a loop, so the same numbers)\n  \
         st = [0; 0; 0];\n  out = zeros(size(u));\n  \
         for j = 1:numel(u)\n    st = {id}(st, u(j));\n    out(j) = P.out_scale * st(2);\n  end\n  \
         return;\nend"
    );
    let _ = writeln!(
        o,
        "ts = P.ts;\nx0 = s(1); x1 = s(2); k = s(3);\nt = k * ts;"
    );
    let bind = |o: &mut String| {
        for (n, _) in law.constants() {
            let _ = writeln!(o, "{}", d.bind(n));
        }
    };
    if law.is_discrete() {
        let _ = writeln!(o, "C = P.const;");
        bind(&mut o);
        stmts(&mut o, &d, &code, "");
        let _ = writeln!(o, "out = [n0; n1; k + 1];\nend\n");
    } else {
        let plan = StepPlan::of(set.scheme);
        for (name, v) in &plan.fractions {
            let _ = writeln!(o, "{name} = {} * ts;", lit(*v));
        }
        for (i, stage) in plan.stages.iter().enumerate() {
            let state = |n: usize| {
                plan.stage_state(i, &format!("x{n}"), |j| format!("k{}({})", j + 1, n + 1))
            };
            let _ = writeln!(
                o,
                "k{} = {id}_deriv(P.const, {}, [{}; {}], u);",
                i + 1,
                stage.time,
                state(0),
                state(1)
            );
        }
        if let Some(den) = plan.den {
            let _ = writeln!(o, "w = ts / {};", lit(den));
        }
        let next = |n: usize| {
            plan.update(
                &format!("x{n}"),
                plan.w(),
                |j| format!("k{}({})", j + 1, n + 1),
                lit,
            )
        };
        let _ = writeln!(o, "out = [{}; {}; k + 1];\nend\n", next(0), next(1));
        let _ = writeln!(o, "function dx = {id}_deriv(C, t, x, u)");
        bind(&mut o);
        let _ = writeln!(o, "x0 = x(1); x1 = x(2);");
        stmts(&mut o, &d, &code, "");
        let _ = writeln!(o, "dx = [d0; d1];\nend\n");
    }
    let _ = writeln!(
        o,
        "function y = {id}_sign(z)\nif z > 0\n  y = 1.0;\nelseif z < 0\n  y = -1.0;\nelse\n  y = 0.0;\nend\nend\n\n\
         function y = {id}_sig(z, p)\ny = {id}_sign(z) * power(abs(z), p);\nend"
    );
    o
}

// ---- a controller ----

fn controller(set: &ControllerSet) -> String {
    let id = set.ident();
    let d = Syntax { id: &id };
    let code = code(set);
    let law = set.controller.law.name();
    let mut o = String::new();
    let _ = writeln!(o, "function [out, s_next] = {id}(s, r, y)");
    let intro = set.intro(&format!("{id}: the"), "Ts", "matlab");
    let _ = writeln!(
        o,
        "{}\n{}\n\
         % P = {id}() returns the parameter struct; [u, s] = {id}(s, r, y) runs one sample:\n\
         % u is the control to apply and hold until the next sample, s the state\n\
         % [td1; td2; z1; z2; z3; integral] (start from zeros(6, 1)). The same operations as\n\
         % the Rust reference (sim::adrc::Controller::sample_step) in the same order: it\n\
         % reproduces Rust to 1e-12 of u's scale (bit for bit without a SOND, whose tanh is\n\
         % sond's own in Rust, within 8 ulp of libm's, with fused multiply-adds).",
        wrap(&intro, 90, "% "),
        wrap(&format!("Every Ts: {}.", set.stepping()), 90, "% "),
    );
    let mut b = String::new();
    struct_head(&mut b, &set.name, &set.kind, set.scheme.name(), set.ts);
    let _ = writeln!(
        b,
        "% The tuned parameters by config path (b0 from {}).\nP.params = struct();",
        set.b0_from
    );
    for p in &set.params {
        let _ = writeln!(b, "P.params.{} = {}; % {}", p.path, lit(p.value), p.unit);
    }
    let _ = writeln!(
        b,
        "% The blocks' constants, derived in Rust (double) from the parameters.\nP.const = struct();"
    );
    for c in &code.constants {
        let _ = writeln!(b, "P.const.{} = {}; % {}", c.name, lit(c.value), c.from);
    }
    built_once(&mut o, &b);
    let _ = writeln!(o, "if nargin == 0\n  out = P;\n  return;\nend");
    let _ = writeln!(
        o,
        "C = P.const;\nts = P.ts;\ns = s(:);\nu = {id}_control(C, s, r);"
    );
    let plan = StepPlan::of(set.scheme);
    let _ = writeln!(
        o,
        "% {} with r, y and u held.",
        capitalised(&described(set.scheme))
    );
    for (name, v) in &plan.fractions {
        let _ = writeln!(o, "{name} = {} * ts;", lit(*v));
    }
    for i in 0..plan.stages.len() {
        let from = plan.stage_state(i, "s", |j| format!("k{}", j + 1));
        let _ = writeln!(o, "k{} = {id}_deriv(C, {from}, r, y, u);", i + 1);
    }
    if let Some(den) = plan.den {
        let _ = writeln!(o, "w = ts / {};", lit(den));
    }
    let next = plan.update("s", plan.w(), |j| format!("k{}", j + 1), lit);
    let _ = writeln!(o, "s_next = {next};");
    let _ = writeln!(o, "out = u;\nend\n");
    let _ = writeln!(
        o,
        "function u = {id}_control(C, s, r)\n\
         % The control the state calls for at set-point r: TD output, errors, {law}, control law.\n\
         [v1, v2] = {id}_td_reference(C, s(1), s(2), r);\n\
         e0 = v1 - s(3);\ne1 = v2 - s(4);\n\
         u0 = {id}_law_u0(C, e0, e1, s(6));\n\
         u = {id}_control_law(C, u0, s(5));\nend\n"
    );
    let _ = writeln!(
        o,
        "function d = {id}_deriv(C, s, r, y, u)\n\
         % The state's time derivative with r, y and u: TD, observer, I' = e0.\n\
         [d_td1, d_td2] = {id}_td_deriv(C, s(1), s(2), r);\n\
         [d_z1, d_z2, d_z3] = {id}_observer_deriv(C, s(3), s(4), s(5), y, u);\n\
         [v1, v2] = {id}_td_reference(C, s(1), s(2), r);\n\
         d = [d_td1; d_td2; d_z1; d_z2; d_z3; v1 - s(3)];\nend\n"
    );
    for b in code.blocks() {
        block(&mut o, &d, b, &code.constants);
    }
    helpers(&mut o, &d, &code);
    o.truncate(o.trim_end().len());
    o.push('\n');
    o
}

/// `text` with its first letter upper-case.
fn capitalised(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

// ---- a filter ----

fn filter(set: &FilterSet) -> String {
    let id = set.ident();
    let mut o = String::new();
    let _ = writeln!(o, "function out = {id}(s, u)");
    let _ = writeln!(
        o,
        "% {id}: the tuned {} \"{}\" designed for sample period Ts = {} s, generated by\n\
         % `sond export --format matlab` (sond {}, tuned record schema_version {}).\n\
         % Update: {}, the operations of the Rust reference in the same order.\n\
         % P = {id}() returns the parameter struct; s = {id}('init') the zero state;\n\
         % s = {id}(s, u) takes one sample u; s.estimate is the derivative estimate,\n\
         % s.tracked the tracked input. est = {id}('filter', r) gives the estimate after\n\
         % each sample of a whole vector r.",
        set.kind,
        set.name,
        set.filter.ts,
        set.tool_version,
        set.schema_version,
        set.stepping()
    );
    let mut b = String::new();
    struct_head(&mut b, &set.name, &set.kind, "discrete", set.filter.ts);
    params(&mut b, &set.params);
    for (n, v) in arrays(&set.filter) {
        let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
        let _ = writeln!(
            b,
            "P.{n} = [ ...\n{} ...\n];",
            wrap(&body.join(", "), 92, "  ")
                .lines()
                .collect::<Vec<_>>()
                .join(" ...\n")
        );
    }
    let (len, fir) = match &set.filter.realisation {
        Realisation::Fir { estimate, .. } => (estimate.len(), true),
        Realisation::StateSpace(s) => (s.order(), false),
    };
    let _ = writeln!(b, "P.n = {len};");
    built_once(&mut o, &b);
    let w = if fir { 2 * len } else { len };
    let _ = writeln!(
        o,
        "if nargin == 0\n  out = P;\n  return;\nend\n\
         if ischar(s) && strcmp(s, 'init')\n  out = struct('w', zeros({w}, 1), 'head', 0, 'tracked', 0, 'estimate', 0);\n  return;\nend\n\
         if ischar(s) && strcmp(s, 'filter')\n  \
         % the estimate after each sample of the vector u, from the zero state\n  \
         st = {id}('init');\n  out = zeros(size(u));\n  \
         for j = 1:numel(u)\n    st = {id}(st, u(j));\n    out(j) = st.estimate;\n  end\n  \
         return;\nend\nn = P.n;"
    );
    if fir {
        // head is 0-based as in Rust; MATLAB indices are head + 1 + j
        let _ = writeln!(
            o,
            "if s.head == 0\n  s.head = n - 1;\nelse\n  s.head = s.head - 1;\nend\n\
             s.w(s.head + 1) = u;\ns.w(s.head + n + 1) = u;\n\
             e = 0;\nfor j = 1:n\n  e = e + P.h_e(j) * s.w(s.head + j);\nend\n\
             p = 0;\nfor j = 1:n\n  p = p + P.h_p(j) * s.w(s.head + j);\nend\n\
             s.estimate = e;\ns.tracked = p;\nout = s;\nend"
        );
    } else {
        let _ = writeln!(
            o,
            "e = 0;\nfor j = 1:n\n  e = e + P.ce(j) * s.w(j);\nend\ne = e + P.de(1) * u;\n\
             p = 0;\nfor j = 1:n\n  p = p + P.cp(j) * s.w(j);\nend\np = p + P.dp(1) * u;\n\
             nxt = zeros(n, 1);\nfor i = 1:n\n  v = 0;\n  for j = 1:n\n    v = v + P.a((i - 1) * n + j) * s.w(j);\n  end\n  nxt(i) = v + P.b(i) * u;\nend\n\
             s.w = nxt;\ns.estimate = e;\ns.tracked = p;\nout = s;\nend"
        );
    }
    o
}
