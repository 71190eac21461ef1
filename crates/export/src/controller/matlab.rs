//! `--format matlab` for a controller set: a MATLAB/GNU Octave function file `<id>.m`.
//! Called with no argument it returns a struct with the tuned parameters
//! (`P.params.controller.law.k11`, …), the blocks' constants (`P.const`), the sample
//! period and the scheme; called as `[u, s] = <id>(s, r, y)` it runs one sample with the
//! state `s = [td1; td2; z1; z2; z3; integral]`. One subfunction per block.

use std::fmt::Write;

use super::code::{code, helper, Block, Code};
use super::ControllerSet;
use crate::law_code::Dialect;
use crate::matlab::{built_once, stmts};
use crate::step_plan::{described, StepPlan};
use crate::{lit, wrap};

fn dialect(id: &str) -> Dialect {
    let mut calls: Vec<(&'static str, String)> = ["sig(", "sign(", "fal(", "sat(", "fhan("]
        .into_iter()
        .map(|t| (t, format!("{id}_{t}")))
        .collect();
    calls.extend([
        ("tanh(", "tanh(".into()),
        ("exp(", "exp(".into()),
        ("pow(", "power(".into()),
        ("fabs(", "abs(".into()),
        ("sqrt(", "sqrt(".into()),
    ]);
    Dialect {
        calls,
        literal_suffix: "",
    }
}

fn helpers(o: &mut String, code: &Code, id: &str) {
    for h in code.helpers() {
        if let Some(traced) = helper(h) {
            let _ = writeln!(
                o,
                "function {} = {id}_{h}({})\n% {}",
                traced.result,
                traced.params.join(", "),
                traced.doc
            );
            stmts(o, &dialect(id), &traced.stmts, "");
            let _ = writeln!(o, "end\n");
            continue;
        }
        let text = match h {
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
            other => unreachable!("helper {other}"),
        };
        let _ = writeln!(o, "{text}");
    }
}

fn block(o: &mut String, b: &Block, code: &Code, id: &str) {
    let d = dialect(id);
    let outs = if b.outputs.len() == 1 {
        b.outputs[0].to_string()
    } else {
        format!("[{}]", b.outputs.join(", "))
    };
    let _ = writeln!(
        o,
        "function {outs} = {id}_{}(C, {})\n{}",
        b.func,
        b.inputs.join(", "),
        wrap(&format!("{}.", b.doc), 90, "% ")
    );
    for c in b.constants(&code.constants) {
        let _ = writeln!(o, "{n} = C.{n};", n = c.name);
    }
    for (n, e) in &b.stmts {
        let _ = writeln!(o, "{n} = {};", d.expr(e));
    }
    let _ = writeln!(o, "end\n");
}

/// The function file's text.
pub fn render(set: &ControllerSet) -> String {
    let id = set.ident();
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
    let _ = writeln!(
        b,
        "P = struct();\nP.name = '{}';\nP.method = '{}';\nP.scheme = '{}';\nP.ts = {};",
        set.name,
        set.kind,
        set.scheme.name(),
        lit(set.ts)
    );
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
        block(&mut o, b, &code, &id);
    }
    helpers(&mut o, &code, &id);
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
