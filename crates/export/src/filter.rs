//! The export of a discrete-time baseline (Savitzky–Golay FIR, Butterworth + difference,
//! steady-state Kalman): its design as numbers (FIR taps, or the matrices of a small
//! state-space system) and its update as code, C (double), Python and MATLAB/Octave, the
//! operations of [`sim::differentiator::filters::LinearFilter::advance`] in the same order:
//!
//! ```text
//! FIR:          head ← head − 1 (mod N); w[head] = w[head + N] = r;
//!               est = Σ_j h_e[j]·w[head + j],  trk = Σ_j h_p[j]·w[head + j]   (j = 0 … N−1)
//! state space:  est = Σ_j Ce[j]·w[j] + De·r,   trk = Σ_j Cp[j]·w[j] + Dp·r,
//!               w ← A·w + B·r   (each row Σ_j A[i][j]·w[j] + B[i]·r)
//! ```
//!
//! each sum from 0 left to right, so double precision reproduces Rust bit for bit
//! (tests/suite/export.rs). No float variant: a state-space section whose poles crowd z = 1 (a
//! low cut-off) loses about ε/K² of its DC gain, 6e-8/K² in float, too much to ship
//! without saying; an FIR in float would be fine but is not generated either.

use std::fmt::Write;

use anyhow::{bail, Result};
use sim::differentiator::filters::{LinearFilter, Realisation};

use super::lit;

/// A tuned discrete-time filter, ready to export.
#[derive(Debug, Clone)]
pub struct FilterSet {
    /// The record's name.
    pub name: String,
    /// The method's kind (`savgol`).
    pub kind: String,
    /// The tuned parameters, in config order.
    pub params: Vec<(&'static str, f64)>,
    /// The design at the export's sample period.
    pub filter: LinearFilter,
    /// The record's schema version.
    pub schema_version: u32,
    /// The tool version that wrote the record.
    pub tool_version: String,
}

/// The numbers of a design, by name, in the order the code uses them.
fn arrays(f: &LinearFilter) -> Vec<(&'static str, Vec<f64>)> {
    match &f.realisation {
        Realisation::Fir { estimate, tracked } => {
            vec![("h_e", estimate.clone()), ("h_p", tracked.clone())]
        }
        Realisation::StateSpace(s) => vec![
            ("a", s.a.clone()),
            ("b", s.b.clone()),
            ("ce", s.ce.clone()),
            ("de", vec![s.de]),
            ("cp", s.cp.clone()),
            ("dp", vec![s.dp]),
        ],
    }
}

impl FilterSet {
    /// Every number of the design must print as a finite double.
    pub fn check(&self) -> Result<()> {
        for (name, v) in arrays(&self.filter) {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                bail!("tuned.parameters: the design's `{name}` holds {x}, not a finite number");
            }
        }
        Ok(())
    }

    fn ident(&self) -> String {
        super::ident_of(&self.name, "td_")
    }

    /// The design's size and form, in words.
    pub fn stepping(&self) -> String {
        match &self.filter.realisation {
            Realisation::Fir { estimate, .. } => format!(
                "a {}-tap FIR (the last {} samples; latency {} sample(s))",
                estimate.len(),
                estimate.len(),
                self.filter.latency_samples
            ),
            Realisation::StateSpace(s) => {
                format!("a state-space filter of order {}", s.order())
            }
        }
    }

    /// The design as JSON: parameters, sample period, the arrays.
    pub fn json(&self) -> String {
        let params: std::collections::BTreeMap<&str, f64> = self.params.iter().copied().collect();
        let design: serde_json::Map<String, serde_json::Value> = arrays(&self.filter)
            .into_iter()
            .map(|(n, v)| (n.to_string(), v.into()))
            .collect();
        let v = serde_json::json!({
            "schema_version": super::EXPORT_VERSION,
            "name": self.name,
            "method": self.kind,
            "parameters": params,
            "sample_period_s": self.filter.ts,
            "scheme": "discrete",
            "realisation": match self.filter.realisation {
                Realisation::Fir { .. } => "fir",
                Realisation::StateSpace(_) => "state_space",
            },
            "latency_samples": self.filter.latency_samples,
            "design": design,
            "source": {
                "record_schema_version": self.schema_version,
                "tool_version": self.tool_version,
            },
        });
        serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
    }

    /// The C header (double).
    pub fn c(&self) -> String {
        let id = self.ident();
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
            kind = self.kind,
            name = self.name,
            ts = self.filter.ts,
            tool = self.tool_version,
            sv = self.schema_version,
            stepping = self.stepping(),
        );
        let _ = writeln!(o, "#ifndef {guard}\n#define {guard}\n");
        let up = id.to_ascii_uppercase();
        for (n, v) in &self.params {
            let _ = writeln!(
                o,
                "#define {up}_PARAM_{} {}",
                n.to_ascii_uppercase(),
                lit(*v)
            );
        }
        let _ = writeln!(o, "#define {up}_TS {}\n", lit(self.filter.ts));
        for (n, v) in arrays(&self.filter) {
            let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
            let _ = writeln!(
                o,
                "static const double {id}_{n}[{}] = {{\n{}\n}};",
                v.len(),
                super::wrap(&body.join(", "), 96, "    ")
            );
        }
        match &self.filter.realisation {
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

    /// The Python module.
    pub fn python(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "\"\"\"The tuned {kind} \"{name}\" designed for sample period TS = {ts} s, generated by\n\
             `sond export --format python` (sond {tool}, tuned record schema_version {sv}).\n\n\
             Update: {stepping}, the operations of the Rust reference in the same order, in double\n\
             precision: it reproduces Rust bit for bit.\n\n\
             Use: s = init(); for each sample r_k: s = update(s, r_k); estimate(s), tracked(s).\n\
             update changes the state in place and returns it.\n\"\"\"\n",
            kind = self.kind,
            name = self.name,
            ts = self.filter.ts,
            tool = self.tool_version,
            sv = self.schema_version,
            stepping = self.stepping(),
        );
        let _ = writeln!(
            o,
            "NAME = {:?}\nMETHOD = {:?}\nSCHEME = \"discrete\"\nTS = {}\n",
            self.name,
            self.kind,
            lit(self.filter.ts)
        );
        let _ = writeln!(o, "PARAMS = {{");
        for (n, v) in &self.params {
            let _ = writeln!(o, "    {n:?}: {},", lit(*v));
        }
        let _ = writeln!(o, "}}\n\n# The design, computed in Rust (double).");
        for (n, v) in arrays(&self.filter) {
            let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
            let _ = writeln!(
                o,
                "{} = [\n{}\n]",
                n.to_ascii_uppercase(),
                super::wrap(&body.join(", "), 96, "    ")
            );
        }
        match &self.filter.realisation {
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
             def tracked(state):\n    \"\"\"The tracked input after the last sample.\"\"\"\n    return state[2]\n\n\n\
             def filter(samples, state=None):\n    \"\"\"The estimate after each sample of a whole record: `update` then `estimate` per\n    \
             sample from `state` (default the zero state), so the same numbers as the loop. A list\n    \
             (or any iterable) in, a list out; a numpy array in, a numpy array out (numpy is\n    \
             optional).\"\"\"\n    \
             s = init() if state is None else state\n    out = []\n    for u in samples:\n        \
             s = update(s, float(u))\n        out.append(estimate(s))\n    \
             if type(samples).__module__ == \"numpy\":\n        import numpy\n        return numpy.asarray(out)\n    \
             return out"
        );
        o
    }

    /// The MATLAB/Octave function file.
    pub fn matlab(&self) -> String {
        let id = self.ident();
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
            self.kind,
            self.name,
            self.filter.ts,
            self.tool_version,
            self.schema_version,
            self.stepping()
        );
        let mut b = String::new();
        let _ = writeln!(
            b,
            "P = struct();\nP.name = '{}';\nP.method = '{}';\nP.scheme = 'discrete';\nP.ts = {};",
            self.name,
            self.kind,
            lit(self.filter.ts)
        );
        let _ = writeln!(b, "P.params = struct();");
        for (n, v) in &self.params {
            let _ = writeln!(b, "P.params.{n} = {};", lit(*v));
        }
        for (n, v) in arrays(&self.filter) {
            let body: Vec<String> = v.iter().map(|x| lit(*x)).collect();
            let _ = writeln!(
                b,
                "P.{n} = [ ...\n{} ...\n];",
                super::wrap(&body.join(", "), 92, "  ")
                    .lines()
                    .collect::<Vec<_>>()
                    .join(" ...\n")
            );
        }
        let (len, fir) = match &self.filter.realisation {
            Realisation::Fir { estimate, .. } => (estimate.len(), true),
            Realisation::StateSpace(s) => (s.order(), false),
        };
        let _ = writeln!(b, "P.n = {len};");
        super::matlab::built_once(&mut o, &b);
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
}
