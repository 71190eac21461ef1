//! Scenario configs as written in JSON, and their validation into a [`Scenario`].
//!
//! The types here only describe and check; reading files and parsing JSON is the
//! caller's business. Every field is documented in `docs/configs.md`.

use serde::{Deserialize, Serialize};

use crate::checker::Checker;
use crate::integrate::Scheme;
use crate::limits::{self, Limits, RunSize};
use crate::measurement::{Measurement, Quantisation};
use crate::metrics::MetricWindow;
use crate::noise::Noise;
use crate::refine::RefinementSettings;
use crate::rng::SplitMix64;
use crate::scenario::{MethodEntry, PaperFigures, Scenario};
use crate::signal::Signal;
use crate::stepping::{auto_step, Mode, ModeSpec, StepChoice, StepSpec};

/// The config schema version this build reads.
pub const SCHEMA_VERSION: u32 = 1;

/// A differentiator scenario as written in a config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Config schema version (default and only value: 1).
    #[serde(default = "default_schema_version")]
    pub schema_version: u32,
    /// Short name, used in tables and file names.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The clean signal.
    pub signal: Signal,
    /// Noise components added to the clean signal (default none).
    #[serde(default)]
    pub noise: Vec<Noise>,
    /// Seed of every random noise component (default 1).
    #[serde(default = "default_noise_seed")]
    pub noise_seed: u64,
    /// Quantisation of the measurement (default none).
    #[serde(default)]
    pub quantisation: Option<Quantisation>,
    /// Continuous (default) or sampled-data.
    #[serde(default)]
    pub mode: ModeSpec,
    /// Integration step h in s, or `"auto"`; required in continuous mode, absent in
    /// sampled-data mode.
    #[serde(default)]
    pub step: Option<StepSpec>,
    /// Simulated time in s; an integer multiple of `step`.
    pub horizon: f64,
    /// Integration scheme (default `rk4`).
    #[serde(default)]
    pub integrator: Scheme,
    /// Which samples the indices cover.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// Step-halving convergence check.
    #[serde(default)]
    pub refinement: RefinementSpec,
    /// Run even if a noise component is at or above the step's Nyquist frequency.
    #[serde(default)]
    pub allow_aliasing: bool,
    /// The methods to run.
    pub methods: Vec<MethodSpec>,
}

fn default_schema_version() -> u32 {
    SCHEMA_VERSION
}

fn default_noise_seed() -> u64 {
    1
}

/// The metric window (all times in s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSpec {
    /// First sample time included (default 0).
    pub start: f64,
    /// Samples with t < end are included (default: the horizon).
    pub end: Option<f64>,
    /// Peak |e| is taken from this time on (default 0.5).
    pub settle_time: f64,
    /// Band for the arrival time, in units of the derivative (default 0.05).
    pub arrival_band: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            start: 0.0,
            end: None,
            settle_time: 0.5,
            arrival_band: 0.05,
        }
    }
}

/// The step-halving check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RefinementSpec {
    /// Most halvings of the step (default 6, range 1–16).
    pub max_halvings: u32,
    /// Relative change of every index that counts as converged (default 0.01).
    pub tolerance: f64,
}

impl Default for RefinementSpec {
    fn default() -> Self {
        Self {
            max_halvings: 6,
            tolerance: 0.01,
        }
    }
}

/// One method of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MethodSpec {
    /// Label in tables (default: the method's name).
    #[serde(default)]
    pub label: Option<String>,
    /// The method and its parameters.
    pub method: MethodParams,
    /// The paper's published figures for this method and scenario.
    #[serde(default)]
    pub paper: Option<PaperFigures>,
}

/// `MethodParams` from the registry ([`crate::differentiator`]'s table).
macro_rules! params_enum {
    ($d:tt $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident,
        [$($field:ident),+] , $shape:ident $(($law:ident))? ;)+) => {
        /// A method and its parameters, tagged by `kind`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
        #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
        pub enum MethodParams {
            $( $(#[$attr])* $variant(crate::differentiator::$params), )+
        }
    };
}
crate::differentiator::differentiators!(params_enum $);

/// One broken rule, with the JSON path of the field that breaks it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Problem {
    /// Path of the field, e.g. `methods[0].method.a`.
    pub path: String,
    /// What is wrong, naming the rule.
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// Every problem found in a spec.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.0.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; "))]
pub struct Problems(pub Vec<Problem>);

impl ScenarioSpec {
    /// The sample period of a sampled-data scenario (`None` in continuous mode).
    pub fn sample_period(&self) -> Option<f64> {
        match self.mode {
            ModeSpec::Sampled { ts, .. } => Some(ts),
            ModeSpec::Continuous => None,
        }
    }

    /// Check every rule under the commands' limits and build the scenario, or list
    /// every problem found.
    pub fn validate(&self) -> Result<Scenario, Problems> {
        self.validate_within(&Limits::CLI)
    }

    /// What a run of this scenario asks for, with `steps` base steps (from the fields:
    /// nothing is realised) in `mode`.
    pub fn run_size(&self, steps: f64, h: f64, sampled: bool) -> RunSize {
        let per_step = if sampled {
            1.0
        } else {
            self.integrator.grid_points_per_step() as f64
        };
        // an FIR's work grows with its taps
        let runs = self
            .methods
            .iter()
            .map(|m| m.method.work_weight(self.sample_period()))
            .sum::<f64>();
        RunSize {
            steps,
            halvings: if sampled {
                0
            } else {
                self.refinement.max_halvings
            },
            per_step,
            runs,
            noise_terms: limits::noise_terms(&self.noise),
            noise_in_loop: false,
            noise_bytes: limits::noise_bytes(&self.noise, self.horizon + h),
            grid_bytes_per_step: (per_step + 2.0) * 8.0,
            trace_bytes: steps * runs * limits::SAMPLE_BYTES,
        }
    }

    /// Check every rule, the resource limits first of all (before the noise is
    /// realised), and build the scenario, or list every problem found.
    pub fn validate_within(&self, limits: &Limits) -> Result<Scenario, Problems> {
        let mut c = Checker::default();
        c.header(self.schema_version, &self.name);
        self.signal.check(&mut c, "signal");
        let mut noise_ok = true;
        for (i, n) in self.noise.iter().enumerate() {
            for (path, message) in n.problems(&format!("noise[{i}]")) {
                noise_ok = false;
                c.fail(path, message);
            }
        }
        let mut quantisation = None;
        if let Some(q) = self.quantisation {
            c.number("quantisation.step", q.step, q.step > 0.0, "must be > 0");
            quantisation = Some(q.step);
        }
        c.number("horizon", self.horizon, self.horizon > 0.0, "must be > 0 s");

        // The methods first: `"step": "auto"` needs their linearisations.
        if self.methods.is_empty() {
            c.fail("methods", "must list at least one method");
        }
        let mut methods = Vec::new();
        // a discrete-time filter is designed for the sample period
        let ts = match self.mode {
            ModeSpec::Sampled { ts, .. } if ts > 0.0 && ts.is_finite() => Some(ts),
            _ => None,
        };
        for (i, spec) in self.methods.iter().enumerate() {
            let prefix = format!("methods[{i}].method");
            if ts.is_none() && spec.method.needs_sample_period() {
                if !matches!(self.mode, ModeSpec::Sampled { .. }) {
                    c.fail(
                        format!("{prefix}.kind"),
                        format!(
                            "\"{}\" is a discrete-time filter, designed for one sample period: \
                             it runs only in sampled-data mode (\"mode\": {{\"kind\": \
                             \"sampled\", \"ts\": …}})",
                            spec.method.kind()
                        ),
                    );
                }
                continue; // a bad mode.ts is reported below
            }
            let method = spec.method.build_at(ts);
            if let Some(p) = &spec.paper {
                for (name, v) in [
                    ("mse", p.mse),
                    ("iae", p.iae),
                    ("itae", p.itae),
                    ("itse", p.itse),
                ] {
                    c.number(
                        format!("methods[{i}].paper.{name}"),
                        v,
                        v >= 0.0,
                        "must be ≥ 0",
                    );
                }
            }
            match method {
                Ok(method) => {
                    // An approximation carries its `*` whatever label the config gives.
                    let mut label = spec.label.clone().unwrap_or_else(|| method.label());
                    if method.provenance().approximation.is_some() && !label.ends_with('*') {
                        label.push('*');
                    }
                    methods.push(MethodEntry {
                        label,
                        method,
                        paper: spec.paper,
                    })
                }
                Err(e) => {
                    // every rule broken; the constructor's own error if none is listed
                    let all = spec.method.problems_at(ts);
                    if all.is_empty() {
                        c.param(&prefix, e);
                    } else {
                        c.params(&prefix, all);
                    }
                }
            }
        }

        let horizon_ok = self.horizon > 0.0 && self.horizon.is_finite();
        let (mut h, mut mode, mut step_choice) = (f64::NAN, Mode::Continuous, StepChoice::Explicit);
        match (self.mode, self.step) {
            (ModeSpec::Continuous, None) => c.fail(
                "step",
                "is required in continuous mode: a step in s, or \"auto\"",
            ),
            (ModeSpec::Continuous, Some(StepSpec::Seconds(v))) => {
                c.number("step", v, v > 0.0, "must be > 0 s");
                h = v;
            }
            (ModeSpec::Continuous, Some(StepSpec::Word(_))) => {
                if noise_ok && horizon_ok && methods.len() == self.methods.len() {
                    let (v, reason) = auto_step(
                        &methods,
                        &self.signal,
                        &self.noise,
                        self.integrator,
                        self.horizon,
                    );
                    h = v;
                    step_choice = StepChoice::Auto { reason };
                }
            }
            (ModeSpec::Sampled { .. }, Some(_)) => c.fail(
                "step",
                "must be absent in sampled-data mode: the run takes one step per sample, of \
                 length mode.ts",
            ),
            (
                ModeSpec::Sampled {
                    ts,
                    phase,
                    random_phase_seed,
                },
                None,
            ) => {
                c.number("mode.ts", ts, ts > 0.0, "must be > 0 s");
                let drawn = match (phase, random_phase_seed) {
                    (Some(_), Some(_)) => {
                        c.fail(
                            "mode.phase",
                            "give at most one of phase and random_phase_seed",
                        );
                        0.0
                    }
                    (Some(p), None) => {
                        c.number(
                            "mode.phase",
                            p,
                            p >= 0.0 && p < ts,
                            "must satisfy 0 ≤ phase < mode.ts",
                        );
                        p
                    }
                    (None, Some(seed)) => ts * SplitMix64::new(seed).uniform(),
                    (None, None) => 0.0,
                };
                h = ts;
                mode = Mode::Sampled { ts, phase: drawn };
                step_choice = StepChoice::SamplePeriod;
            }
        }
        // Base steps as a float: compared with the limits before it is ever cast.
        let mut base_steps = None;
        if h > 0.0 && h.is_finite() && horizon_ok {
            let n = (self.horizon / h).round();
            if n < 1.0 || (n * h - self.horizon).abs() > 1e-9 * self.horizon {
                c.fail(
                    "horizon",
                    format!(
                        "{} s is not an integer multiple of step = {h} s",
                        self.horizon
                    ),
                );
            } else {
                base_steps = Some(n);
            }
        }

        let r = self.refinement;
        let halvings_ok = (1..=16).contains(&r.max_halvings);
        if !halvings_ok {
            c.fail(
                "refinement.max_halvings",
                format!("{}: must be from 1 to 16", r.max_halvings),
            );
        }
        // Admission: the run's size from the fields, before any noise is realised.
        let mut steps = 0;
        let mut admitted = false;
        if let (Some(n), true, true) = (base_steps, halvings_ok, noise_ok) {
            let size = self.run_size(n, h, mode != Mode::Continuous);
            let refused = size.problems(limits, &self.noise, self.horizon + h, "");
            if refused.is_empty() {
                steps = n as usize; // ≤ max_steps: exact
                admitted = true;
            }
            c.0.extend(refused);
        }
        if admitted && noise_ok {
            c.0.extend(trace_problems(&self.noise, mode, steps, self.noise_seed));
        }
        if admitted {
            c.0.extend(recorded_signal_problems(&self.signal, mode, steps));
        }
        c.number(
            "refinement.tolerance",
            r.tolerance,
            r.tolerance > 0.0 && r.tolerance < 1.0,
            "must satisfy 0 < tolerance < 1",
        );

        let m = self.metrics;
        let end = m.end.unwrap_or(self.horizon);
        c.number("metrics.start", m.start, m.start >= 0.0, "must be ≥ 0 s");
        c.number(
            "metrics.end",
            end,
            end > m.start && end <= self.horizon * (1.0 + 1e-12),
            "must satisfy metrics.start < end ≤ horizon",
        );
        c.number(
            "metrics.settle_time",
            m.settle_time,
            m.settle_time >= 0.0,
            "must be ≥ 0 s",
        );
        c.number(
            "metrics.arrival_band",
            m.arrival_band,
            m.arrival_band > 0.0,
            "must be > 0",
        );

        // The realised noise (tones and line frequencies do not depend on the seed).
        let measurement = if admitted {
            Some(Measurement::new(
                &self.noise,
                self.noise_seed,
                self.horizon + h,
                quantisation,
            ))
        } else {
            None
        };
        // In sampled-data mode aliasing is physical: it is reported, not refused.
        if let (Some(m), Mode::Continuous, false) = (&measurement, mode, self.allow_aliasing) {
            let grid = crate::noise::SampleGrid {
                rate: self.integrator.grid_points_per_step() as f64 / h,
                t0: 0.0,
                nyquist: 0.5 / h,
                sampled: false,
            };
            for a in m.aliasing(grid) {
                let n = &self.noise[a.index];
                let field = match n {
                    Noise::Tone { .. } => "frequency",
                    Noise::BandLimited { .. } => "f_high",
                    Noise::Coloured { .. } => "psd",
                    Noise::Outliers { .. } => "width",
                    Noise::Trace { .. } | Noise::Recorded { .. } => "kind",
                };
                c.fail(
                    format!("noise[{}].{field}", a.index),
                    format!(
                        "{} ({} Hz) is not resolved by step = {h} s (Nyquist frequency 1/(2h) = \
                         {} Hz, stage grid {} Hz): the integrator would see {}; use a step \
                         below {:e} s or \"step\": \"auto\", run it in sampled-data mode, or \
                         set allow_aliasing: true to run it anyway",
                        a.description,
                        a.frequency,
                        a.nyquist,
                        a.stage_rate,
                        a.seen,
                        n.largest_resolving_step(self.integrator.grid_points_per_step())
                    ),
                );
            }
        }

        let Some(measurement) = measurement.filter(|_| c.0.is_empty()) else {
            if c.0.is_empty() {
                c.fail("step", "no valid step could be determined");
            }
            return Err(Problems(c.0));
        };
        Ok(Scenario {
            name: self.name.clone(),
            description: self.description.clone(),
            signal: self.signal.clone(),
            noise: self.noise.clone(),
            noise_seed: self.noise_seed,
            quantisation,
            measurement,
            mode,
            scheme: self.integrator,
            step: h,
            step_choice,
            steps,
            window: MetricWindow {
                start: m.start,
                end,
                settle_time: m.settle_time,
                arrival_band: m.arrival_band,
            },
            refinement: RefinementSettings {
                max_halvings: r.max_halvings,
                tolerance: r.tolerance,
            },
            allow_aliasing: self.allow_aliasing,
            methods,
        })
    }
}

/// Every rule a `trace` or `recorded` noise component breaks in `mode` for a run of
/// `steps` steps: sampled-data mode at a whole multiple of its period, a record long
/// enough for one window, and `seed` one of its windows.
fn trace_problems(noise: &[Noise], mode: Mode, steps: usize, seed: u64) -> Vec<Problem> {
    let mut out = Vec::new();
    for (i, n) in noise.iter().enumerate() {
        let Some(tr) = n.trace() else { continue };
        let (ts, phase) =
            match mode {
                Mode::Continuous => {
                    out.push(Problem {
                        path: format!("noise[{i}].kind"),
                        message: format!(
                        "a {} noise has a sample rate ({} Hz), so it runs in sampled-data mode \
                         only: set \"mode\": {{\"kind\": \"sampled\", \"ts\": {}}} (or a \
                         whole multiple of that period) and drop `step`; a continuous run would \
                         have to invent the noise between the record's samples. For a \
                         continuous run, describe the noise as a model instead (`sond noise` \
                         fits one: coloured + tones + quantisation)",
                        if matches!(n, Noise::Recorded { .. }) { "recorded" } else { "trace" },
                        tr.rate,
                        1.0 / tr.rate
                    ),
                    });
                    continue;
                }
                Mode::Sampled { ts, phase } => (ts, phase),
            };
        if tr.samples.is_none() {
            continue; // not attached: refused by the component's own rules
        }
        match crate::noise::plan(tr.len, tr.rate, (ts, steps, phase), tr.offset, tr.hop) {
            Err(e) => out.push(Problem {
                path: if e.field == "ts" {
                    "mode.ts".to_string()
                } else {
                    format!("noise[{i}].offset")
                },
                message: e.message,
            }),
            Ok(p) if !(1..=p.count).contains(&seed) => out.push(Problem {
                path: "noise_seed".into(),
                message: format!(
                    "{seed}: noise[{i}] is cut into {} window(s) of {} samples, {} apart from \
                     sample {} (seed k is window k): the seed must be from 1 to {}",
                    p.count, p.length, p.hop, p.offset, p.count
                ),
            }),
            Ok(_) => {}
        }
    }
    out
}

/// Every rule a measured signal breaks in `mode` for a run of `steps` steps: sampled-data
/// mode at a whole multiple of its period, and a record that covers the run.
fn recorded_signal_problems(signal: &Signal, mode: Mode, steps: usize) -> Vec<Problem> {
    let mut out = Vec::new();
    for (at, s) in signal.recorded() {
        let Signal::Recorded {
            data: Some(data), ..
        } = s
        else {
            continue; // not attached: refused by the signal's own rules
        };
        let Mode::Sampled { ts, phase } = mode else {
            out.push(Problem {
                path: format!("signal{at}.kind"),
                message: format!(
                    "a measured signal has a sample rate ({} Hz), so it runs in sampled-data \
                     mode only: set \"mode\": {{\"kind\": \"sampled\", \"ts\": {}}} (or a \
                     whole multiple of that period) and drop `step`",
                    data.rate,
                    1.0 / data.rate
                ),
            });
            continue;
        };
        if let Err(e) =
            crate::noise::plan(data.values.len(), data.rate, (ts, steps, phase), 0, None)
        {
            out.push(Problem {
                path: if e.field == "ts" {
                    "mode.ts".to_string()
                } else {
                    "horizon".to_string()
                },
                message: format!("signal{at} (a measured signal): {}", e.message),
            });
        }
    }
    out
}

/// The noise windows the scenario's records give (the fewest over its `trace` and
/// `recorded` components), if it has any: valid noise seeds are 1 … that number.
pub fn noise_windows(s: &Scenario) -> Option<u64> {
    noise_window_plans(s).iter().map(|p| p.count).min()
}

/// How each `trace` or `recorded` component of the scenario is cut into windows.
pub fn noise_window_plans(s: &Scenario) -> Vec<crate::noise::WindowPlan> {
    let Mode::Sampled { ts, phase } = s.mode else {
        return Vec::new();
    };
    s.noise
        .iter()
        .filter_map(|n| n.trace())
        .filter_map(|tr| {
            crate::noise::plan(tr.len, tr.rate, (ts, s.steps, phase), tr.offset, tr.hop).ok()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec_with(methods: &str) -> ScenarioSpec {
        serde_json::from_str(&format!(
            r#"{{ "name": "t", "signal": {{ "kind": "sine", "amplitude": 1, "frequency": 1 }},
                "step": 0.002, "horizon": 0.1, "methods": [{methods}] }}"#
        ))
        .expect("the spec parses")
    }

    /// The discrete-time baselines are designed for the sample period: they run in
    /// sampled-data mode, and a continuous scenario is refused naming each one's kind and
    /// the rule; their parameter rules that need Ts are listed all at once.
    #[test]
    fn discrete_time_filters_run_only_in_sampled_data_mode() {
        let filters = r#"{ "method": { "kind": "savgol", "window": 0.01, "order": 3 } },
               { "method": { "kind": "butterworth", "order": 2, "cutoff": 20 } },
               { "method": { "kind": "kalman", "states": 3, "q_over_r": 1e6 } }"#;
        let Err(Problems(list)) = spec_with(filters).validate() else {
            panic!("a continuous scenario with filters validated")
        };
        let paths: Vec<&str> = list.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "methods[0].method.kind",
                "methods[1].method.kind",
                "methods[2].method.kind"
            ]
        );
        assert!(
            list[0]
                .message
                .contains("\"savgol\" is a discrete-time filter")
                && list[0].message.contains("sampled-data mode"),
            "{}",
            list[0].message
        );
        let mut sampled = spec_with(filters);
        sampled.step = None;
        sampled.mode = ModeSpec::Sampled {
            ts: 0.002,
            phase: None,
            random_phase_seed: None,
        };
        let sc = sampled.validate().expect("valid in sampled-data mode");
        let labels: Vec<&str> = sc.methods.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "Savitzky–Golay",
                "Butterworth + difference",
                "Kalman (steady state)"
            ]
        );
        assert_eq!(sc.methods[0].method.filter().map(|f| f.size()), Some(6));
        // window/Ts + 1 = 501 taps is fine; a cut-off above Nyquist (250 Hz) is not, and a
        // cubic needs 4 taps: both listed
        sampled.methods[1].method = MethodParams::Butterworth(crate::ButterworthParams {
            order: 2.0,
            cutoff: 300.0,
        });
        sampled.methods[0].method = MethodParams::Savgol(crate::SavgolParams {
            window: 0.004,
            order: 3.0,
            delay: 0.0,
        });
        let Err(Problems(list)) = sampled.validate() else {
            panic!("validated")
        };
        let paths: Vec<&str> = list.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(
            paths,
            ["methods[0].method.window", "methods[1].method.cutoff"]
        );
        // an FIR's work counts by its taps: 0.5 s at 0.1 ms is 5001 taps, 312.6 models' work
        sampled.mode = ModeSpec::Sampled {
            ts: 1e-4,
            phase: None,
            random_phase_seed: None,
        };
        sampled.methods[0].method = MethodParams::Savgol(crate::SavgolParams {
            window: 0.5,
            order: 3.0,
            delay: 0.0,
        });
        let runs = sampled.run_size(1000.0, 1e-4, true).runs;
        assert_eq!(runs, 5001.0 / 16.0 + 2.0);
    }

    #[test]
    fn every_method_kind_parses_validates_and_labels_approximations() {
        let s = spec_with(
            r#"{ "method": { "kind": "sond", "a": 0.958128, "b": 128.13044, "c": 0.03758384, "rho": 19.159814 } },
               { "method": { "kind": "hgtd", "a1": 1.599, "a2": 280.8875, "tau": 0.0111 } },
               { "method": { "kind": "red", "c2": 39.4784, "lambda1": 9.4248, "lambda2": 43.4263 } },
               { "method": { "kind": "hcnd", "k1": 0.5, "k2": 150, "k3": 765, "k4": 150, "alpha": 0.55 } },
               { "method": { "kind": "rcnd", "epsilon": 0.10857, "alpha": 0.85077, "a10": 122.1329, "a11": 3.44665, "a20": 0.073733, "a21": 0.653865 } },
               { "method": { "kind": "reucaod", "c2": 39.4784, "k1": 3.1416, "k2": 3754.4, "kappa1": 120.05098, "kappa2": 119.31439, "alpha": 0.00604, "tu": 0.4 } },
               { "method": { "kind": "han_td", "r": 1000, "h0": 0.002 } },
               { "method": { "kind": "linear_td", "wn": 200, "zeta": 0.7 } },
               { "label": "mine", "method": { "kind": "hcnd", "k1": 0.5, "k2": 150, "k3": 765, "k4": 150, "alpha": 0.55 } }"#,
        );
        let sc = s.validate().expect("valid");
        let labels: Vec<&str> = sc.methods.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "SOND",
                "HGTD",
                "RED",
                "HCND*",
                "RCND*",
                "REUCAOD*",
                "Han TD",
                "linear TD",
                "mine*"
            ]
        );
        // Table I as the configs write it is each method's PAPER const.
        assert_eq!(
            s.methods[5].method,
            MethodParams::Reucaod(crate::ReucaodParams::PAPER)
        );
        assert_eq!(
            s.methods[1].method,
            MethodParams::Hgtd(crate::HgtdParams::PAPER)
        );
        // Every method runs through the one loop.
        let grid = sc.grid(0);
        for m in &sc.methods {
            m.method.evaluate(&grid, sc.window).expect("bounded");
        }
    }

    fn trace_spec(mode: &str, seed: u64, extra: &str) -> ScenarioSpec {
        // 200 samples at 1 kHz: sample j is j/1000
        let samples: Vec<String> = (0..200).map(|j| format!("{}", j as f64 / 1000.0)).collect();
        serde_json::from_str(&format!(
            r#"{{ "name": "t", "signal": {{ "kind": "offset", "value": 1 }}, "horizon": 0.02,
                {mode}, "noise_seed": {seed},
                "noise": [{{ "kind": "trace", "rate": 1000, "samples": [{}] {extra} }}],
                "methods": [{{ "method": {{ "kind": "linear_td", "wn": 200, "zeta": 0.7 }} }}] }}"#,
            samples.join(",")
        ))
        .expect("the spec parses")
    }

    #[test]
    fn a_trace_is_read_every_dth_sample_of_its_window_in_sampled_mode_only() {
        // Ts = 2 ms: d = 2, 10 steps, windows of 21 samples 22 apart: 9 windows in 200
        let s = trace_spec(r#""mode": {"kind": "sampled", "ts": 0.002}"#, 3, "")
            .validate()
            .expect("valid");
        assert_eq!(noise_windows(&s), Some(9));
        let g = s.grid(0);
        for k in 0..10 {
            // window 3 starts at sample 44
            let want = 1.0 + (44 + 2 * k) as f64 / 1000.0;
            assert_eq!(g.measured(k), want, "k = {k}");
        }
        // an explicit hop and offset
        let s = trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.001}"#,
            2,
            r#", "offset": 7, "hop": 5"#,
        )
        .validate()
        .expect("valid");
        assert_eq!(s.grid(0).measured(0), 1.0 + 12.0 / 1000.0);

        let problems = |spec: ScenarioSpec| -> Vec<String> {
            spec.validate()
                .unwrap_err()
                .0
                .iter()
                .map(|p| p.to_string())
                .collect()
        };
        let e = problems(trace_spec(r#""step": 0.001"#, 1, ""));
        assert!(
            e[0].starts_with("noise[0].kind: a trace noise has a sample rate (1000 Hz)"),
            "{e:?}"
        );
        let e = problems(trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.0025}"#,
            1,
            "",
        ));
        assert!(
            e[0].starts_with("mode.ts: 0.0025 s is not a whole multiple"),
            "{e:?}"
        );
        let e = problems(trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.002}"#,
            10,
            "",
        ));
        assert!(
            e[0].starts_with("noise_seed: 10: noise[0] is cut into 9 window(s)"),
            "{e:?}"
        );
        let e = problems(trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.002}"#,
            0,
            "",
        ));
        assert!(e[0].starts_with("noise_seed: 0:"), "{e:?}");
        let e = problems(trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.002}"#,
            1,
            r#", "offset": 190"#,
        ));
        assert!(
            e[0].starts_with("noise[0].offset: the record has 200 samples"),
            "{e:?}"
        );
        let e = problems(trace_spec(
            r#""mode": {"kind": "sampled", "ts": 0.002}"#,
            1,
            r#", "hop": 0"#,
        ));
        assert!(e[0].starts_with("noise[0].hop: 0"), "{e:?}");
    }

    #[test]
    fn a_recorded_noise_that_no_command_attached_is_refused_with_the_way_out() {
        let s: ScenarioSpec = serde_json::from_str(
            r#"{ "name": "t", "signal": { "kind": "offset", "value": 1 }, "horizon": 0.02,
                "mode": {"kind": "sampled", "ts": 0.001},
                "noise": [{ "kind": "recorded", "file": "n.csv" }],
                "methods": [{ "method": { "kind": "linear_td", "wn": 200, "zeta": 0.7 } }] }"#,
        )
        .unwrap();
        let e = s.validate().unwrap_err();
        assert_eq!(e.0[0].path, "noise[0].file");
        assert!(e.0[0].message.contains("\"kind\": \"trace\""), "{e}");
        // the samples are never serialised: a record names its file
        let text = serde_json::to_string(&s).unwrap();
        assert!(!text.contains("data"), "{text}");
    }

    #[test]
    fn a_broken_rule_names_its_path_and_unknown_fields_are_refused() {
        let s =
            spec_with(r#"{ "method": { "kind": "hgtd", "a1": 1.599, "a2": 280.8875, "tau": 0 } }"#);
        let e = s.validate().unwrap_err();
        assert_eq!(e.0[0].path, "methods[0].method.tau");
        assert!(e.0[0].message.contains("must be > 0"));
        let bad = serde_json::from_str::<MethodParams>(
            r#"{ "kind": "red", "c2": 1, "lambda1": 1, "lambda2": 2, "l3": 0 }"#,
        );
        assert!(bad.is_err());
    }
}
