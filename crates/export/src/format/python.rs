//! `--format python`: a module in pure Python (`math`), the operations of the Rust
//! reference in the same order.
//!
//! - A differentiator: `PARAMS` (the tuned parameters), the update's `CONSTANTS`,
//!   `init()`, `update(state, u, ts=TS)`, `estimate`, `tracked` and `filter(samples)`.
//! - A controller: `PARAMS` by config path, `CONSTANTS`, one function per block and
//!   `step(state, r, y) -> (u, state)`.
//! - A filter: its design as lists and `update` as loops over them.

use std::fmt::Write;

use sim::differentiator::filters::Realisation;

use super::dialect::{block, helpers, stmts, Dialect};
use super::Exporter;
use crate::controller::code::{code, Block, Helper};
use crate::controller::{ControllerSet, FIELDS};
use crate::filter::{arrays, FilterSet};
use crate::law_code::body;
use crate::step_plan::{described, StepPlan};
use crate::{lit, wrap, ExportSet};

/// The Python format.
pub(crate) struct Python;

/// Python's statements. `guarded`: `exp` and `pow` through helpers that return `inf`
/// where `math` raises OverflowError (a controller: the Rust reference gets inf, as from
/// exp(mu*I^2) of a large integral, which makes its gain 0).
struct Syntax {
    guarded: bool,
}

impl Dialect for Syntax {
    fn call(&self, name: &str) -> String {
        match name {
            "exp" | "pow" if self.guarded => format!("_{name}"),
            "sig" | "sign" | "fal" | "sat" | "fhan" => format!("_{name}"),
            "fabs" => "abs".into(),
            m => format!("math.{m}"),
        }
    }
    fn assign(&self, name: &str, expr: &str) -> String {
        format!("{name} = {expr}")
    }
    fn if_open(&self, cond: &str) -> String {
        format!("if {cond}:")
    }
    fn else_line(&self) -> &'static str {
        "else:"
    }
    fn if_close(&self) -> Option<&'static str> {
        None
    }
    fn indent(&self) -> &'static str {
        "    "
    }
    fn body_indent(&self) -> &'static str {
        "    "
    }

    fn block_open(&self, b: &Block) -> String {
        format!(
            "def {}({}):\n    \"\"\"{}\"\"\"\n",
            b.func,
            b.inputs.join(", "),
            wrap(&format!("{}.", b.doc), 90, "    ").trim_start()
        )
    }
    fn bind(&self, name: &str) -> String {
        format!("{name} = CONSTANTS[{name:?}]")
    }
    fn block_assign(&self, _: &Block, name: &str, expr: &str) -> String {
        self.assign(name, expr)
    }
    fn block_close(&self, b: &Block) -> String {
        format!("    return {}\n\n\n", b.outputs.join(", "))
    }

    fn helper_open(&self, name: &str, h: &Helper) -> String {
        format!(
            "def _{name}({}):\n    \"\"\"{}\"\"\"\n",
            h.params.join(", "),
            h.doc
        )
    }
    fn helper_close(&self, h: &Helper) -> String {
        format!("    return {}\n\n\n", h.result)
    }
    fn primitive(&self, name: &str) -> String {
        let pow = self.call("pow");
        let text = match name {
            "sign" => "def _sign(z):\n    \"\"\"sign(z), 0 at 0.\"\"\"\n    return 1.0 if z > 0.0 else (-1.0 if z < 0.0 else 0.0)\n".to_string(),
            "sig" => format!("def _sig(z, p):\n    \"\"\"sig(z, p) = sign(z)*|z|^p.\"\"\"\n    return _sign(z) * {pow}(abs(z), p)\n"),
            "sat" => "def _sat(u, m):\n    \"\"\"The actuator limit: u clamped to [-m, m].\"\"\"\n    \
                      if u < -m:\n        return -m\n    if u > m:\n        return m\n    return u\n".to_string(),
            other => unreachable!("primitive {other}"),
        };
        format!("{text}\n\n")
    }
}

impl Exporter for Python {
    fn name(&self) -> &'static str {
        "python"
    }

    fn title(&self) -> &'static str {
        "A Python module: `PARAMS` and `update(state, u, ts)` (a controller: `step(state, r, y)`)"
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

/// The module's `filter(samples, state=None)`: `update` then `estimate` per sample;
/// `note` ends its docstring.
fn filter_function(note: &str) -> String {
    format!(
        "def filter(samples, state=None):\n    \"\"\"The estimate after each sample of a whole record: `update` then `estimate` per\n    \
         sample from `state` (default the zero state), so the same numbers as the loop. A list\n    \
         (or any iterable) in, a list out; a numpy array in, a numpy array out (numpy is\n    \
         optional){note}\"\"\"\n    \
         s = init() if state is None else state\n    out = []\n    for u in samples:\n        \
         s = update(s, float(u))\n        out.append(estimate(s))\n    \
         if type(samples).__module__ == \"numpy\":\n        import numpy\n        return numpy.asarray(out)\n    \
         return out"
    )
}

/// `PARAMS = {...}`: a method's tuned parameters.
fn params(o: &mut String, params: &[(&'static str, f64)]) {
    let _ = writeln!(o, "PARAMS = {{");
    for (n, v) in params {
        let _ = writeln!(o, "    {n:?}: {},", lit(*v));
    }
}

// ---- a differentiator ----

fn differentiator(set: &ExportSet) -> String {
    let d = Syntax { guarded: false };
    let law = &set.law;
    let code = body(law);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\"\"\"The tuned {kind} \"{name}\" at sample period TS = {ts} s, generated by\n\
         `sond export --format python` (sond {tool}, tuned record schema_version {sv}).\n\n\
         Step: {stepping}.\n\
         The same operations as the Rust reference (sim::sampled::sampled_step) in the same\n\
         order, in double precision: it reproduces Rust to 1e-12.\n\n\
         Use: s = init(); for each sample r_k: s = update(s, r_k); estimate(s), tracked(s).\n\
         The state is [x0, x1, k] (k counts the samples: t_k = k*ts).\n\"\"\"\n\nimport math\n",
        kind = set.kind,
        name = set.name,
        ts = set.ts,
        tool = set.tool_version,
        sv = set.schema_version,
        stepping = set.stepping(),
    );
    let _ = writeln!(o, "NAME = {:?}\nMETHOD = {:?}", set.name, set.kind);
    let _ = writeln!(
        o,
        "SCHEME = {:?}\nTS = {}\n",
        set.scheme_name(),
        lit(set.ts)
    );
    params(&mut o, &set.params);
    let _ = writeln!(
        o,
        "}}\n\n# The update's constants, derived from PARAMS in Rust (double)."
    );
    let _ = writeln!(o, "CONSTANTS = {{");
    for (n, v) in law.constants() {
        let _ = writeln!(o, "    {n:?}: {},", lit(v));
    }
    let _ = writeln!(o, "}}\n");
    let bind = |o: &mut String| {
        for (n, _) in law.constants() {
            let _ = writeln!(o, "    {}", d.bind(n));
        }
    };
    let _ = writeln!(
        o,
        "\ndef _sign(z):\n    return 1.0 if z > 0.0 else (-1.0 if z < 0.0 else 0.0)\n\n\n\
         def _sig(z, p):\n    return _sign(z) * math.pow(abs(z), p)\n\n\n\
         def init():\n    \"\"\"The zero state.\"\"\"\n    return [0.0, 0.0, 0]\n\n"
    );
    if law.is_discrete() {
        let _ = writeln!(
            o,
            "def update(state, u, ts=TS):\n    \"\"\"One sample of Han TD's discrete update with input u.\"\"\"\n    x0, x1, k = state"
        );
        bind(&mut o);
        stmts(&mut o, &d, &code, "    ");
        let _ = writeln!(o, "    return [n0, n1, k + 1]\n\n");
    } else {
        let _ = writeln!(
            o,
            "def deriv(t, x0, x1, u):\n    \"\"\"The ODE's right-hand side.\"\"\""
        );
        bind(&mut o);
        stmts(&mut o, &d, &code, "    ");
        let _ = writeln!(o, "    return d0, d1\n\n");
        let _ = writeln!(
            o,
            "def update(state, u, ts=TS):\n    \"\"\"One sample: the input u held over ts.\"\"\"\n    x0, x1, k = state\n    t = k * ts"
        );
        let plan = StepPlan::of(set.scheme);
        for (name, v) in &plan.fractions {
            let _ = writeln!(o, "    {name} = {} * ts", lit(*v));
        }
        for (i, stage) in plan.stages.iter().enumerate() {
            let state =
                |n: usize| plan.stage_state(i, &format!("x{n}"), |j| format!("k{}[{n}]", j + 1));
            let _ = writeln!(
                o,
                "    k{} = deriv({}, {}, {}, u)",
                i + 1,
                stage.time,
                state(0),
                state(1)
            );
        }
        if let Some(den) = plan.den {
            let _ = writeln!(o, "    w = ts / {}", lit(den));
        }
        let next = |n: usize| {
            plan.update(
                &format!("x{n}"),
                plan.w(),
                |j| format!("k{}[{n}]", j + 1),
                lit,
            )
        };
        let _ = writeln!(
            o,
            "    return [{},\n            {}, k + 1]\n\n",
            next(0),
            next(1)
        );
    }
    let scale = if law.scale().is_some() {
        "CONSTANTS[\"scale\"] * "
    } else {
        ""
    };
    let _ = writeln!(
        o,
        "def estimate(state):\n    \"\"\"The derivative estimate held in the state.\"\"\"\n    return {scale}state[1]\n\n\n\
         def tracked(state):\n    \"\"\"The tracked input held in the state.\"\"\"\n    return {scale}state[0]\n\n\n{}",
        filter_function(
            ". The update is a recursion, so this is the per-sample loop, not vectorised."
        )
    );
    o
}

// ---- a controller ----

fn controller(set: &ControllerSet) -> String {
    let d = Syntax { guarded: true };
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
    let _ = writeln!(
        o,
        "def _exp(x):\n    try:\n        return math.exp(x)\n    except OverflowError:\n        return math.inf\n\n\n\
         def _pow(x, p):\n    try:\n        return math.pow(x, p)\n    except OverflowError:\n        return math.inf\n\n"
    );
    helpers(&mut o, &d, &code);
    for b in code.blocks() {
        block(&mut o, &d, b, &code.constants);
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

// ---- a filter ----

fn filter(set: &FilterSet) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "\"\"\"The tuned {kind} \"{name}\" designed for sample period TS = {ts} s, generated by\n\
         `sond export --format python` (sond {tool}, tuned record schema_version {sv}).\n\n\
         Update: {stepping}, the operations of the Rust reference in the same order, in double\n\
         precision: it reproduces Rust bit for bit.\n\n\
         Use: s = init(); for each sample r_k: s = update(s, r_k); estimate(s), tracked(s).\n\
         update changes the state in place and returns it.\n\"\"\"\n",
        kind = set.kind,
        name = set.name,
        ts = set.filter.ts,
        tool = set.tool_version,
        sv = set.schema_version,
        stepping = set.stepping(),
    );
    let _ = writeln!(
        o,
        "NAME = {:?}\nMETHOD = {:?}\nSCHEME = \"discrete\"\nTS = {}\n",
        set.name,
        set.kind,
        lit(set.filter.ts)
    );
    params(&mut o, &set.params);
    let _ = writeln!(o, "}}\n\n# The design, computed in Rust (double).");
    for (n, v) in arrays(&set.filter) {
        let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
        let _ = writeln!(
            o,
            "{} = [\n{}\n]",
            n.to_ascii_uppercase(),
            wrap(&body.join(", "), 96, "    ")
        );
    }
    match &set.filter.realisation {
        Realisation::Fir { estimate, .. } => {
            let n = estimate.len();
            let _ = writeln!(
                o,
                "N = {n}\n\n\n\
                 def init():\n    \"\"\"The zero state: [delay line (twice over), head, tracked, estimate].\"\"\"\n    return [[0.0] * (2 * N), 0, 0.0, 0.0]\n\n\n\
                 def update(state, u, ts=TS):\n    \"\"\"One sample u (ts is the design's: the filter is designed for TS).\"\"\"\n    \
                 w = state[0]\n    head = N - 1 if state[1] == 0 else state[1] - 1\n    w[head] = u\n    w[head + N] = u\n    \
                 e = 0.0\n    for j in range(N):\n        e = e + H_E[j] * w[head + j]\n    \
                 p = 0.0\n    for j in range(N):\n        p = p + H_P[j] * w[head + j]\n    \
                 state[1] = head\n    state[2] = p\n    state[3] = e\n    return state\n"
            );
        }
        Realisation::StateSpace(s) => {
            let n = s.order();
            let _ = writeln!(
                o,
                "N = {n}\n\n\n\
                 def init():\n    \"\"\"The zero state: [state vector, 0, tracked, estimate].\"\"\"\n    return [[0.0] * N, 0, 0.0, 0.0]\n\n\n\
                 def update(state, u, ts=TS):\n    \"\"\"One sample u (ts is the design's: the filter is designed for TS).\"\"\"\n    \
                 w = state[0]\n    e = 0.0\n    for j in range(N):\n        e = e + CE[j] * w[j]\n    e = e + DE[0] * u\n    \
                 p = 0.0\n    for j in range(N):\n        p = p + CP[j] * w[j]\n    p = p + DP[0] * u\n    \
                 nxt = []\n    for i in range(N):\n        v = 0.0\n        for j in range(N):\n            v = v + A[i * N + j] * w[j]\n        nxt.append(v + B[i] * u)\n    \
                 state[0] = nxt\n    state[2] = p\n    state[3] = e\n    return state\n"
            );
        }
    }
    let _ = writeln!(
        o,
        "\ndef estimate(state):\n    \"\"\"The derivative estimate after the last sample.\"\"\"\n    return state[3]\n\n\n\
         def tracked(state):\n    \"\"\"The tracked input after the last sample.\"\"\"\n    return state[2]\n\n\n{}",
        filter_function(".")
    );
    o
}
