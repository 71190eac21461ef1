//! `--format python` for a controller set: a module with `PARAMS` (by config path),
//! `CONSTANTS`, one function per block and `step(state, r, y) -> (u, state)`, in pure
//! Python (`math`), the operations of the Rust reference in the same order.

use std::fmt::Write;

use super::c::FIELDS;
use super::code::{code, helper, Block, Code};
use super::ControllerSet;
use crate::law_code::Dialect;
use crate::python::stmts;
use crate::step_plan::{described, StepPlan};
use crate::{lit, wrap};

fn dialect() -> Dialect {
    Dialect {
        calls: vec![
            ("sig(", "_sig(".into()),
            ("sign(", "_sign(".into()),
            ("fal(", "_fal(".into()),
            ("sat(", "_sat(".into()),
            ("fhan(", "_fhan(".into()),
            ("tanh(", "math.tanh(".into()),
            ("exp(", "_exp(".into()),
            ("pow(", "_pow(".into()),
            ("fabs(", "abs(".into()),
            ("sqrt(", "math.sqrt(".into()),
        ],
        literal_suffix: "",
    }
}

fn helpers(o: &mut String, code: &Code) {
    // math.exp and math.pow raise OverflowError where C returns inf; the Rust reference
    // gets inf (exp(mu*I^2) of a large integral makes its gain 0).
    let _ = writeln!(
        o,
        "def _exp(x):\n    try:\n        return math.exp(x)\n    except OverflowError:\n        return math.inf\n\n\n\
         def _pow(x, p):\n    try:\n        return math.pow(x, p)\n    except OverflowError:\n        return math.inf\n\n"
    );
    for h in code.helpers() {
        if let Some(traced) = helper(h) {
            let _ = writeln!(
                o,
                "def _{h}({}):\n    \"\"\"{}\"\"\"",
                traced.params.join(", "),
                traced.doc
            );
            stmts(o, &dialect(), &traced.stmts, "    ");
            let _ = writeln!(o, "    return {}\n\n", traced.result);
            continue;
        }
        let text = match h {
            "sign" => "def _sign(z):\n    \"\"\"sign(z), 0 at 0.\"\"\"\n    return 1.0 if z > 0.0 else (-1.0 if z < 0.0 else 0.0)\n",
            "sig" => "def _sig(z, p):\n    \"\"\"sig(z, p) = sign(z)*|z|^p.\"\"\"\n    return _sign(z) * _pow(abs(z), p)\n",
            "sat" => "def _sat(u, m):\n    \"\"\"The actuator limit: u clamped to [-m, m].\"\"\"\n    \
                      if u < -m:\n        return -m\n    if u > m:\n        return m\n    return u\n",
            other => unreachable!("helper {other}"),
        };
        let _ = writeln!(o, "{text}\n");
    }
}

fn block(o: &mut String, b: &Block, code: &Code) {
    let d = dialect();
    let _ = writeln!(
        o,
        "def {}({}):\n    \"\"\"{}\"\"\"",
        b.func,
        b.inputs.join(", "),
        wrap(&format!("{}.", b.doc), 90, "    ").trim_start()
    );
    for c in b.constants(&code.constants) {
        let _ = writeln!(o, "    {n} = CONSTANTS[{n:?}]", n = c.name);
    }
    for (n, e) in &b.stmts {
        let _ = writeln!(o, "    {n} = {}", d.expr(e));
    }
    let _ = writeln!(o, "    return {}\n\n", b.outputs.join(", "));
}

/// The module's text.
pub fn render(set: &ControllerSet) -> String {
    let code = code(set);
    let law = set.controller.law.name();
    let mut o = String::new();
    let intro = set.intro("The", "TS", "python");
    let _ = writeln!(
        o,
        "\"\"\"{}\n\n{}\n\n\
         Use: s = init(); every TS: u, s = step(s, r, y)  (r: set-point, y: measured output,\n\
         u: the control to apply and hold until the next sample). The state is a list\n\
         [td1, td2, z1, z2, z3, integral] (STATE names it).\n\n\
         The same operations as the Rust reference (sim::adrc::Controller::sample_step) in the\n\
         same order, in double precision: it reproduces Rust to 1e-12 of u's scale (bit for bit\n\
         without a SOND, whose tanh is sond's own in Rust, within 8 ulp of libm's, with fused
         multiply-adds).\n\"\"\"\n\nimport math\n",
        wrap(&intro, 90, ""),
        wrap(&format!("Every Ts: {}.", set.stepping()), 90, ""),
    );
    let _ = writeln!(
        o,
        "NAME = {:?}\nMETHOD = {:?}\nSCHEME = {:?}\nTS = {}\nSTATE = ({})\n",
        set.name,
        set.kind,
        set.scheme.name(),
        lit(set.ts),
        FIELDS
            .iter()
            .map(|f| format!("{f:?}, "))
            .collect::<String>()
            .trim_end()
    );
    let _ = writeln!(
        o,
        "# The tuned parameters by config path (b0 from {}).\nPARAMS = {{",
        set.b0_from
    );
    for p in &set.params {
        let _ = writeln!(o, "    {:?}: {},  # {}", p.path, lit(p.value), p.unit);
    }
    let _ = writeln!(
        o,
        "}}\n\n# The blocks' constants, derived from PARAMS in Rust (double).\nCONSTANTS = {{"
    );
    for c in &code.constants {
        let _ = writeln!(o, "    {:?}: {},  # {}", c.name, lit(c.value), c.from);
    }
    let _ = writeln!(o, "}}\n\n");
    helpers(&mut o, &code);
    for b in code.blocks() {
        block(&mut o, b, &code);
    }
    let _ = writeln!(
        o,
        "def init():\n    \"\"\"The zero state.\"\"\"\n    return [0.0] * 6\n\n\n\
         def control(state, r):\n    \"\"\"The control the state calls for at set-point r: TD output, errors, {law}, control law.\"\"\"\n    \
         td1, td2, z1, z2, z3, integral = state\n    v1, v2 = td_reference(td1, td2, r)\n    \
         e0 = v1 - z1\n    e1 = v2 - z2\n    u0 = law_u0(e0, e1, integral)\n    return control_law(u0, z3)\n\n\n\
         def deriv(state, r, y, u):\n    \"\"\"The state's time derivative with r, y and u: TD, observer, I' = e0.\"\"\"\n    \
         td1, td2, z1, z2, z3, integral = state\n    d_td1, d_td2 = td_deriv(td1, td2, r)\n    \
         d_z1, d_z2, d_z3 = observer_deriv(z1, z2, z3, y, u)\n    v1, _ = td_reference(td1, td2, r)\n    \
         return [d_td1, d_td2, d_z1, d_z2, d_z3, v1 - z1]\n\n\n\
         def _axpy(x, a, d):\n    return [xi + a * di for xi, di in zip(x, d)]\n\n"
    );
    let _ = writeln!(
        o,
        "def step(state, r, y, ts=TS):\n    \"\"\"One sample: the control u for set-point r and measurement y, then the state\n    \
         advanced over ts with r, y and u held ({}). Returns (u, next state).\"\"\"\n    \
         u = control(state, r)",
        described(set.scheme)
    );
    let plan = StepPlan::of(set.scheme);
    for (name, v) in &plan.fractions {
        let _ = writeln!(o, "    {name} = {} * ts", lit(*v));
    }
    for (i, stage) in plan.stages.iter().enumerate() {
        // x + c1·k1 + c2·k2 ...: one _axpy per term, in that order
        let mut from = "state".to_string();
        for (c, j) in &stage.terms {
            from = format!("_axpy({from}, {c}, k{})", j + 1);
        }
        let _ = writeln!(o, "    k{} = deriv({from}, r, y, u)", i + 1);
    }
    if let Some(den) = plan.den {
        let _ = writeln!(o, "    w = ts / {}", lit(den));
    }
    let ks: Vec<String> = (1..=plan.stages.len()).map(|i| format!("k{i}")).collect();
    let next = plan.update("x", plan.w(), |j| format!("a{}", j + 1), lit);
    let elems: Vec<String> = (1..=plan.stages.len()).map(|i| format!("a{i}")).collect();
    let _ = writeln!(
        o,
        "    return u, [{next}\n               for x, {} in zip(state, {})]",
        elems.join(", "),
        ks.join(", ")
    );
    o
}
