//! How a scenario steps: the continuous ODE at a chosen step (explicit, or `"auto"`
//! from the fastest dynamics and the highest noise frequency), or the sampled-data
//! algorithm an embedded target runs at its sample period.

use serde::{Deserialize, Serialize};

use crate::integrate::Scheme;
use crate::noise::Noise;
use crate::scenario::MethodEntry;
use crate::signal::Signal;

/// The `step` field: a number of seconds or `"auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum StepSpec {
    /// An explicit step in s.
    Seconds(f64),
    /// `"auto"`: see [`auto_step`].
    Word(AutoWord),
}

impl<'de> Deserialize<'de> for StepSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = StepSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a step in s (a number) or the string \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<StepSpec, E> {
                Ok(StepSpec::Seconds(v))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<StepSpec, E> {
                Ok(StepSpec::Seconds(v as f64))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<StepSpec, E> {
                Ok(StepSpec::Seconds(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<StepSpec, E> {
                match v {
                    "auto" => Ok(StepSpec::Word(AutoWord::Auto)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// The word `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum AutoWord {
    /// Choose the step from the scenario.
    Auto,
}

/// The `mode` field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModeSpec {
    /// The ODE integrated at `step` (default).
    #[default]
    Continuous,
    /// Sampled-data: one step of length `ts` per sample, the measurement held over it.
    Sampled {
        /// Sample period Ts in s.
        ts: f64,
        /// Time of the first sample in s, 0 ≤ phase < ts (default 0).
        #[serde(default)]
        phase: Option<f64>,
        /// Draw the phase uniformly from [0, ts) with this seed instead.
        #[serde(default)]
        random_phase_seed: Option<u64>,
    },
}

/// A validated mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Mode {
    /// The continuous ODE.
    Continuous,
    /// Sampled-data at period `ts` (the scenario's step) with the first sample at `phase`.
    Sampled {
        /// Sample period in s.
        ts: f64,
        /// Time of the first sample in s.
        phase: f64,
    },
}

/// How the step of a scenario was fixed, for the report.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StepChoice {
    /// Given in the config.
    Explicit,
    /// Chosen by [`auto_step`]; `reason` names the bound that decided it.
    Auto {
        /// The bound that decided, in words.
        reason: String,
    },
    /// The sample period of sampled-data mode.
    SamplePeriod,
}

/// Steps per period of the highest noise (or signal) frequency that `auto` asks for:
/// 10 steps, 20 RK4 stage points per period; the error RK4 makes on a forcing of that
/// frequency is then filtered by the differentiator, and refinement measures the rest.
pub const STEPS_PER_NOISE_PERIOD: f64 = 10.0;

/// Steps per period of the clean signal's highest frequency.
pub const STEPS_PER_SIGNAL_PERIOD: f64 = 100.0;

/// The step `auto` takes for a method without a linearisation (RED, HCND*, RCND*,
/// REUCAOD*, Han TD) when nothing else is smaller: 10⁻⁴ s, 20 times finer than the
/// paper's 0.002 s. It is a documented guess, not a property of the method; the
/// refinement that follows says whether it converged.
pub const FALLBACK_STEP: f64 = 1e-4;

/// The step `"auto"` chooses, and the bound that decided it: the smallest of
/// - `wn_step/ωn` (the scheme's, [`crate::integrate::Info::wn_step`]) over the methods with a
///   linearisation, and `FALLBACK_STEP` if any method has none;
/// - `1/(STEPS_PER_NOISE_PERIOD·f)` for the highest frequency f of each tone or
///   multisine, and half the width of an outlier pulse;
/// - `1/(STEPS_PER_SIGNAL_PERIOD·f)` for each tone of the clean signal;
///
/// rounded down to `horizon/n` for the smallest whole n.
pub fn auto_step(
    methods: &[MethodEntry],
    signal: &Signal,
    noise: &[Noise],
    scheme: Scheme,
    horizon: f64,
) -> (f64, String) {
    let per_wn = scheme.info().wn_step;
    let mut bounds: Vec<(f64, String)> = Vec::new();
    for m in methods {
        match m.method.linearisation() {
            Some(lin) => bounds.push((
                per_wn / lin.wn,
                format!(
                    "{}: ωn = {:.4} rad/s, ωn·h ≤ {per_wn} ({})",
                    m.label,
                    lin.wn,
                    scheme.name()
                ),
            )),
            None => bounds.push((
                FALLBACK_STEP,
                format!(
                    "{}: no linearisation, fallback step {FALLBACK_STEP} s",
                    m.label
                ),
            )),
        }
    }
    for (i, n) in noise.iter().enumerate() {
        match n {
            Noise::Outliers { width, .. } => bounds.push((
                0.5 * width,
                format!("noise[{i}]: outlier width {width} s, h ≤ width/2"),
            )),
            _ => {
                let f = n.max_frequency();
                bounds.push((
                    1.0 / (STEPS_PER_NOISE_PERIOD * f),
                    format!("noise[{i}]: {f} Hz, {STEPS_PER_NOISE_PERIOD} steps per period"),
                ));
            }
        }
    }
    for f in signal.frequencies() {
        bounds.push((
            1.0 / (STEPS_PER_SIGNAL_PERIOD * f),
            format!("signal: {f} Hz, {STEPS_PER_SIGNAL_PERIOD} steps per period"),
        ));
    }
    let (h, why) = bounds
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((FALLBACK_STEP, "no bound: fallback".to_string()));
    let n = (horizon / h).ceil().max(1.0);
    (horizon / n, why)
}
