//! Controller scenario configs as written in JSON, and their validation into a
//! [`ControlScenario`]. Every field is documented in `docs/configs.md` ("Controller configs").

use serde::{Deserialize, Serialize};

use crate::adrc::{Controller, Law, Observer, Tracking};
use crate::checker::Checker;
use crate::closed_loop::{ClosedLoop, Mode, Setpoint};
use crate::control_scenario::ControlScenario;
use crate::integrate::Scheme;
use crate::limits::{self, Limits, RunSize};
use crate::measurement::Measurement;
use crate::noise::{Noise, SampleGrid};
use crate::plant::{DtlHandling, PlantParams, TorqueProfile, TorqueSpec};
use crate::refine::RefinementSettings;
use crate::spec::{Problems, SCHEMA_VERSION};
use crate::ParamError;

/// A controller scenario as written in a config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlScenarioSpec {
    /// Config schema version (default and only value: 1).
    #[serde(default = "default_schema_version")]
    pub schema_version: u32,
    /// Short name, used in tables and file names.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The plant, tagged by `kind` (default `pmdc`: a `plant` without `kind` is the PMDC
    /// motor); default: the paper's PMDC, Fc = 0.
    #[serde(default)]
    pub plant: PlantParams,
    /// The speed set-point step.
    pub setpoint: Setpoint,
    /// The external load (a torque for the PMDC; default none).
    #[serde(default)]
    pub torque: TorqueSpec,
    /// How the load's rate enters a plant whose dynamics see it, the PMDC's
    /// (La/Kt)·dTL/dt (default `include`).
    #[serde(default)]
    pub dtl_dt: DtlHandling,
    /// Measurement noise added to y (default none).
    #[serde(default)]
    pub noise: Vec<Noise>,
    /// Seed of every random noise component (default 1).
    #[serde(default = "default_noise_seed")]
    pub noise_seed: u64,
    /// The controller.
    pub controller: ControllerSpec,
    /// Continuous (default) or sampled controller.
    #[serde(default)]
    pub mode: ModeSpec,
    /// Integration step h in s.
    pub step: f64,
    /// Simulated time in s; an integer multiple of `step`.
    pub horizon: f64,
    /// Integration scheme of the plant (and of the whole loop in continuous mode).
    #[serde(default)]
    pub integrator: Scheme,
    /// Spacing of the samples written to the time series, s (default 0.001); a multiple
    /// of `step`.
    #[serde(default = "default_output_interval")]
    pub output_interval: f64,
    /// Settling band as a fraction of the set-point (default 0.02).
    #[serde(default = "default_band")]
    pub band: f64,
    /// Step-halving convergence check.
    #[serde(default)]
    pub refinement: crate::spec::RefinementSpec,
}

fn default_schema_version() -> u32 {
    SCHEMA_VERSION
}

fn default_noise_seed() -> u64 {
    1
}

fn default_output_interval() -> f64 {
    0.001
}

fn default_band() -> f64 {
    0.02
}

/// The controller: tracking differentiator, nominal law, observer, b0, actuator limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Label in tables (default: built from the parts, e.g. `SOND+INLSEF+SMESO`).
    #[serde(default)]
    pub label: Option<String>,
    /// The tracking differentiator on the set-point.
    pub tracking: TrackingSpec,
    /// The nominal control law.
    pub law: LawSpec,
    /// The extended state observer.
    pub observer: ObserverSpec,
    /// Input gain b0 (default: the plant's input gain b, the PMDC's Kt/(n·La·Jeq) in
    /// rad/(V·s³)); > 0.
    #[serde(default)]
    pub b0: Option<f64>,
    /// Actuator limit |u| ≤ u_max, in the unit of u (V for the PMDC; default: none); > 0.
    #[serde(default)]
    pub u_max: Option<f64>,
}

/// The registry's consumer (`adrc::blocks!`): per kind of block, the config's tagged
/// choice (its variants' doc comments are the config schema's descriptions) and its
/// validation into the validated choice.
macro_rules! spec_enums {
    ($d:tt $(
        $(#[$doc:meta])* $choice:ident: $kind_trait:ident, $with:ident;
        $spec:ident = $spec_doc:literal {
            $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident; )+
        }
    )+) => { $(
        #[doc = $spec_doc]
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
        #[serde(tag = "kind", deny_unknown_fields)]
        pub enum $spec {
            $( $(#[$attr])* #[serde(rename = $kind)] $variant(crate::adrc::$params), )+
        }

        impl $spec {
            /// Its config `kind`.
            pub fn kind(&self) -> &'static str {
                match self {
                    $( $spec::$variant(_) => $kind, )+
                }
            }

            /// The validated block, or every rule its parameters break (names as in the
            /// config, under the block).
            pub fn build(&self) -> Result<crate::adrc::$choice, Vec<crate::ParamError>> {
                match self {
                    $( $spec::$variant(p) => <crate::adrc::$model as crate::adrc::Block>::validate(p)
                        .map(crate::adrc::$choice::$variant), )+
                }
            }
        }
    )+ };
}
crate::adrc::blocks!(spec_enums $);

/// How the controller runs, tagged by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModeSpec {
    /// One ODE of plant and controller.
    #[default]
    Continuous,
    /// Sampled controller with zero-order hold.
    Sampled {
        /// Sampling period Ts in s; an integer multiple of `step`.
        period: f64,
        /// The controller's discretisation (default `euler`, as a drive runs it).
        #[serde(default = "default_controller_scheme")]
        scheme: Scheme,
    },
}

fn default_controller_scheme() -> Scheme {
    Scheme::Euler
}

impl ControlScenarioSpec {
    /// Check every rule under the commands' limits and build the scenario, or list
    /// every problem found.
    pub fn validate(&self) -> Result<ControlScenario, Problems> {
        self.validate_within(&Limits::CLI)
    }

    /// What a run of this closed loop asks for with `steps` base steps, from the fields
    /// (nothing is realised): the loop evaluates the noise at every derivative
    /// evaluation (4 per RK4 step, 1 per Euler step) and keeps one time-series sample
    /// per `output_every` steps.
    pub fn run_size(&self, steps: f64, output_every: f64) -> RunSize {
        let per_step = self.integrator.stages() as f64;
        RunSize {
            steps,
            halvings: self.refinement.max_halvings,
            per_step,
            runs: 1.0,
            noise_terms: limits::noise_terms(&self.noise),
            noise_in_loop: true,
            noise_bytes: limits::noise_bytes(&self.noise, self.horizon + self.step),
            grid_bytes_per_step: 0.0,
            trace_bytes: (steps / output_every.max(1.0) + 1.0) * limits::CONTROL_SAMPLE_BYTES,
        }
    }

    /// Check every rule, the resource limits first of all (before the noise is
    /// realised), and build the scenario, or list every problem found.
    pub fn validate_within(&self, limits: &Limits) -> Result<ControlScenario, Problems> {
        let mut c = Checker::default();
        c.header(self.schema_version, &self.name);
        c.params("plant", self.plant.problems());
        let sp = self.setpoint;
        c.number(
            "setpoint.value",
            sp.value,
            sp.value != 0.0,
            "must be ≠ 0 rad/s",
        );
        c.number("setpoint.time", sp.time, sp.time >= 0.0, "must be ≥ 0 s");
        let torque = match TorqueProfile::new(&self.torque) {
            Ok(p) => Some(p),
            Err((field, msg)) => {
                c.fail(format!("torque.{field}"), msg);
                None
            }
        };
        let mut noise_ok = true;
        for (i, n) in self.noise.iter().enumerate() {
            if n.trace().is_some() {
                noise_ok = false;
                c.fail(
                    format!("noise[{i}].kind"),
                    "a measured noise (trace, recorded) runs in differentiator scenarios, in \
                     sampled-data mode, only: a controller scenario evaluates its noise at every \
                     plant step; describe it as a model instead (`sond noise` fits one: \
                     coloured + tones + quantisation)",
                );
                continue;
            }
            for (path, message) in n.problems(&format!("noise[{i}]")) {
                noise_ok = false;
                c.fail(&path, message);
            }
        }

        let h = self.step;
        c.number("step", h, h > 0.0, "must be > 0 s");
        c.number("horizon", self.horizon, self.horizon > 0.0, "must be > 0 s");
        c.number(
            "output_interval",
            self.output_interval,
            self.output_interval > 0.0,
            "must be > 0 s",
        );
        c.number(
            "band",
            self.band,
            self.band > 0.0 && self.band < 1.0,
            "must satisfy 0 < band < 1",
        );
        let step_ok = h > 0.0 && h.is_finite();
        let horizon_ok = self.horizon > 0.0 && self.horizon.is_finite();
        let halvings_ok = (1..=16).contains(&self.refinement.max_halvings);
        let mut steps = 0;
        let mut every = 1;
        let mut mode = Mode::Continuous;
        let mut admitted = false;
        if step_ok {
            let mut base = None;
            if horizon_ok {
                base = c.multiple("horizon", self.horizon, h);
            }
            let mut every_f = 1.0;
            if self.output_interval > 0.0 && self.output_interval.is_finite() {
                every = c
                    .multiple("output_interval", self.output_interval, h)
                    .unwrap_or(1);
                every_f = (self.output_interval / h).round().max(1.0);
            }
            if let (Some(p), DtlHandling::Include, true) =
                (&torque, self.dtl_dt, self.plant.load_rate())
            {
                for (tj, _) in p.jumps() {
                    if (tj / h - (tj / h).round()).abs() > 1e-9 * (tj / h).max(1.0) {
                        c.fail(
                            "torque",
                            format!(
                                "the jump at t = {tj} s is not on the step grid (step = {h} s): \
                                 its impulse in dTL/dt would be applied late; move it, give it a \
                                 rise time, or set dtl_dt: ignore"
                            ),
                        );
                    }
                }
            }
            // Admission: the loop's size from the fields (steps as a float, never cast
            // before the check), before any noise is realised.
            if let (Some(_), true, true) = (base, halvings_ok, noise_ok) {
                let n = (self.horizon / h).round();
                let refused =
                    self.run_size(n, every_f)
                        .problems(limits, &self.noise, self.horizon + h, "");
                if refused.is_empty() {
                    steps = n as usize; // ≤ max_steps: exact
                    admitted = true;
                }
                c.0.extend(refused);
            }
            if admitted {
                let m = Measurement::new(&self.noise, self.noise_seed, self.horizon + h, None);
                let grid = SampleGrid {
                    rate: self.integrator.grid_points_per_step() as f64 / h,
                    t0: 0.0,
                    nyquist: 0.5 / h,
                    sampled: false,
                };
                for a in m.aliasing(grid) {
                    let step = self.noise[a.index]
                        .largest_resolving_step(self.integrator.grid_points_per_step());
                    c.fail(
                        format!("noise[{}].frequency", a.index),
                        format!("{a}; use a step below {step:e} s"),
                    );
                }
            }
        }
        match self.mode {
            ModeSpec::Continuous => {}
            ModeSpec::Sampled { period, scheme } => {
                // Ts ≤ horizon keeps period_steps ≤ steps, so that it scales with the
                // halvings (period_steps << halvings) within the step limit.
                let in_range = period > 0.0 && period <= self.horizon;
                c.number(
                    "mode.period",
                    period,
                    in_range,
                    "must satisfy 0 < period ≤ horizon",
                );
                if step_ok && in_range && period.is_finite() {
                    if let Some(m) = c.multiple("mode.period", period, h) {
                        mode = Mode::Sampled {
                            period_steps: m,
                            scheme,
                        };
                    }
                }
            }
        }
        let r = self.refinement;
        if !halvings_ok {
            c.fail(
                "refinement.max_halvings",
                format!("{}: must be from 1 to 16", r.max_halvings),
            );
        }
        c.number(
            "refinement.tolerance",
            r.tolerance,
            r.tolerance > 0.0 && r.tolerance < 1.0,
            "must satisfy 0 < tolerance < 1",
        );

        let ctrl = self.controller(&mut c);
        let plant = self.plant.build().ok();
        if !c.0.is_empty() {
            return Err(Problems(c.0));
        }
        let (plant, ((tracking, law, observer), label)) =
            (plant.expect("checked"), ctrl.expect("checked"));
        let controller = Controller {
            tracking,
            law,
            observer,
            b0: self.controller.b0.unwrap_or(plant.input_gain()),
            u_max: self.controller.u_max,
        };
        Ok(ControlScenario {
            name: self.name.clone(),
            description: self.description.clone(),
            label,
            closed_loop: ClosedLoop {
                plant,
                controller,
                setpoint: sp,
                torque: torque.expect("checked"),
                dtl: self.dtl_dt,
                noise: Measurement::new(&self.noise, self.noise_seed, self.horizon + h, None),
                mode,
                scheme: self.integrator,
            },
            step: h,
            steps,
            output_every: every,
            band: self.band,
            refinement: RefinementSettings {
                max_halvings: r.max_halvings,
                tolerance: r.tolerance,
            },
        })
    }

    /// The controller's parts and label, or their problems recorded in `c`.
    fn controller(&self, c: &mut Checker) -> Option<(Parts, String)> {
        let s = &self.controller;
        let parts = (s.tracking.build(), s.law.build(), s.observer.build());
        check_gains(s.b0, s.u_max, c);
        if let Some(l) = &s.label {
            if l.trim().is_empty() {
                c.fail("controller.label", "must not be empty");
            }
        }
        let (tracking, law, observer) = parts_of(parts, c)?;
        let label = s
            .label
            .clone()
            .unwrap_or_else(|| format!("{}+{}+{}", tracking.name(), law.name(), observer.name()));
        Some(((tracking, law, observer), label))
    }
}

/// The validated parts of a controller (b0 waits for the plant's gain).
type Parts = (Tracking, Law, Observer);

/// The three blocks as built, each validated or refused with its problems.
type Built = (
    Result<Tracking, Vec<ParamError>>,
    Result<Law, Vec<ParamError>>,
    Result<Observer, Vec<ParamError>>,
);

/// The rules of the controller's own numbers (its blocks' are the blocks').
fn check_gains(b0: Option<f64>, u_max: Option<f64>, c: &mut Checker) {
    if let Some(b0) = b0 {
        c.number("controller.b0", b0, b0 > 0.0, "must be > 0");
    }
    if let Some(m) = u_max {
        c.number("controller.u_max", m, m > 0.0, "must be > 0 V");
    }
}

/// The three blocks, or their problems recorded in `c` under their config paths.
fn parts_of(built: Built, c: &mut Checker) -> Option<Parts> {
    match built {
        (Ok(t), Ok(l), Ok(o)) => Some((t, l, o)),
        (t, l, o) => {
            for (prefix, r) in [
                ("controller.tracking", t.err()),
                ("controller.law", l.err()),
                ("controller.observer", o.err()),
            ] {
                c.params(prefix, r.unwrap_or_default());
            }
            None
        }
    }
}

/// Where a number of a controller config lives: in one of its blocks (by the block's
/// field name) or in the controller itself (`b0`, `u_max`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerField {
    /// `controller.tracking.<name>`.
    Tracking(&'static str),
    /// `controller.law.<name>`.
    Law(&'static str),
    /// `controller.observer.<name>`.
    Observer(&'static str),
    /// `controller.b0`.
    B0,
    /// `controller.u_max`.
    UMax,
}

impl ControllerField {
    /// The field at `path` (dot-separated, from the scenario's root: `controller.law.k11`)
    /// of `controller`, if it is one of its numbers (a block's parameter of its kind, b0,
    /// or u_max where it has a limit).
    pub fn at(controller: &Controller, path: &str) -> Option<Self> {
        let find = |params: Vec<crate::adrc::Parameter>, name: &str| {
            params.into_iter().find(|p| p.name == name).map(|p| p.name)
        };
        match path.strip_prefix("controller.")?.split_once('.') {
            Some(("tracking", n)) => find(controller.tracking.parameters(), n).map(Self::Tracking),
            Some(("law", n)) => find(controller.law.parameters(), n).map(Self::Law),
            Some(("observer", n)) => find(controller.observer.parameters(), n).map(Self::Observer),
            Some(_) => None,
            None => match path {
                "controller.b0" => Some(Self::B0),
                "controller.u_max" => controller.u_max.map(|_| Self::UMax),
                _ => None,
            },
        }
    }
}

/// `controller` with each number of `set` (a field and its value) replaced, checked by
/// the rules a config's controller is validated by (with the same messages): what
/// editing those fields in its scenario's config and validating the scenario again gives
/// for its controller, without the config. A field twice: the last value.
pub fn edited(
    controller: &Controller,
    set: &[(ControllerField, f64)],
) -> Result<Controller, Problems> {
    use ControllerField as F;
    let value = |field: fn(&'static str) -> F| {
        move |name: &'static str, v: f64| {
            set.iter()
                .rev()
                .find(|(f, _)| *f == field(name))
                .map_or(v, |(_, x)| *x)
        }
    };
    let own = |field: F, v: f64| {
        set.iter()
            .rev()
            .find(|(f, _)| *f == field)
            .map_or(v, |(_, x)| *x)
    };
    let b0 = own(F::B0, controller.b0);
    let u_max = controller.u_max.map(|m| own(F::UMax, m));
    let mut c = Checker::default();
    let parts = (
        controller.tracking.with_parameters(value(F::Tracking)),
        controller.law.with_parameters(value(F::Law)),
        controller.observer.with_parameters(value(F::Observer)),
    );
    // b0 as the config path checks it: only where it is written (here: set), not the
    // plant's input gain it defaults to
    let b0_set = set.iter().any(|(f, _)| *f == F::B0);
    check_gains(b0_set.then_some(b0), u_max, &mut c);
    let parts = parts_of(parts, &mut c);
    match parts {
        Some((tracking, law, observer)) if c.0.is_empty() => Ok(Controller {
            tracking,
            law,
            observer,
            b0,
            u_max,
        }),
        _ => Err(Problems(c.0)),
    }
}
