//! `sond export` of a tuned controller set: the controller of the record's scenario
//! with the tuned parameters applied (the same path setting as the controller
//! objective, `tune::objectives::controller::set_path`), validated, and sampled at a
//! period Ts.
//!
//! The Rust reference is [`sim::adrc::Controller::sample_step`], what
//! `ClosedLoop::run_sampled` runs every period: u from the state before the sample
//! (`control`), then one step of the scheme (RK4, Euler, Heun) of the controller's ODE over Ts with r, y
//! and u held. The generated code repeats its operations in the same order.

pub mod code;

use anyhow::{anyhow, bail, Result};
use sim::adrc::Controller;
use sim::control_spec::{ControlScenarioSpec, ModeSpec};
use sim::plant::Signals;
use sim::Scheme;
use tune::objectives::controller::set_path;
use tune::spec::ObjectiveSpec;
use tune::TunedRecord;

/// The state's fields, in the order of `sim::adrc::ControllerState`.
pub const FIELDS: [&str; 6] = ["td1", "td2", "z1", "z2", "z3", "integral"];

/// Where the sample period comes from when `--ts` is not given.
pub const TS_FROM_MODE: &str = "config.objective.scenario.mode.period";

/// One parameter of the exported controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Its path in the controller scenario (`controller.law.k11`).
    pub path: String,
    /// Its value.
    pub value: f64,
    /// Its unit in ASCII (`rad/s^3`; `-` where dimensionless or unstated).
    pub unit: String,
}

/// A tuned controller set, ready to export.
#[derive(Debug, Clone)]
pub struct ControllerSet {
    /// The record's name (the identifier prefix of the generated code).
    pub name: String,
    /// The parts, as in configs: `sond+inlsef+smeso`.
    pub kind: String,
    /// The controller's label.
    pub label: String,
    /// Every parameter of the controller by config path, block by block (b0 included,
    /// also where the config leaves it to the plant).
    pub params: Vec<Param>,
    /// The validated controller with the tuned parameters.
    pub controller: Controller,
    /// Where b0 comes from: `controller.b0`, or the plant's input gain (the PMDC's
    /// Kt/(n·La·Jeq)).
    pub b0_from: String,
    /// The plant's signals: the units of y, of u and of the parameters that carry them.
    pub signals: Signals,
    /// Sample period in s.
    pub ts: f64,
    /// Where it comes from: `--ts` or [`TS_FROM_MODE`].
    pub ts_from: &'static str,
    /// The scheme of one sampled step.
    pub scheme: Scheme,
    /// Where it comes from: `--scheme`, `config.objective.scenario.mode.scheme` or
    /// `config.objective.scenario.integrator`.
    pub scheme_from: &'static str,
    /// The record's schema version.
    pub schema_version: u32,
    /// The tool version that wrote the record.
    pub tool_version: String,
}

/// The kinds of a controller's parts, as written in configs.
pub fn kinds(c: &Controller) -> [&'static str; 3] {
    [c.tracking.kind(), c.law.kind(), c.observer.kind()]
}

/// A unit as the docs write it (`rad/(V·s³)`) in ASCII, as code comments and CSV cells
/// write it (`rad/(V*s^3)`).
pub fn ascii(unit: &str) -> String {
    unit.replace('·', "*").replace('²', "^2").replace('³', "^3")
}

/// Every parameter of `c` by config path and unit, block by block in each block's order
/// ([`sim::adrc::Block::parameters`]); a unit that is the plant's comes from its signals
/// `sig` (y's for the SOND's `c` and the NLSEF's δ, ÿ's for Han's r and the INLSEF's δ,
/// b's for b0, u's for u_max).
fn parameters(c: &Controller, sig: &Signals) -> Vec<Param> {
    let param = |path: String, value: f64, unit: &str| Param {
        path,
        value,
        unit: ascii(unit),
    };
    let mut out = Vec::new();
    for (block, params) in [
        ("tracking", c.tracking.parameters()),
        ("law", c.law.parameters()),
        ("observer", c.observer.parameters()),
    ] {
        for p in params {
            out.push(param(
                format!("controller.{block}.{}", p.name),
                p.value,
                p.unit.of(sig),
            ));
        }
    }
    out.push(param("controller.b0".into(), c.b0, sig.gain_unit));
    if let Some(m) = c.u_max {
        out.push(param("controller.u_max".into(), m, sig.control_unit));
    }
    out
}

impl ControllerSet {
    /// The tuned controller of `record` (a controller record) sampled at `ts` with
    /// `scheme`: by default the scenario's `mode.period` and `mode.scheme` where the
    /// controller was tuned sampled; a continuous-time controller has no period, so
    /// `ts` is required, and its scheme defaults to the scenario's integrator (the
    /// scheme the tuned loop integrated the controller with).
    pub fn from_record(
        record: &TunedRecord,
        ts: Option<f64>,
        scheme: Option<Scheme>,
    ) -> Result<Self> {
        super::check_record(record)?;
        let ObjectiveSpec::Controller { scenario, .. } = &record.config.objective else {
            bail!("config.objective.kind: not `controller`: a differentiator set");
        };
        // The tuned numbers into the scenario, by path, as the objective sets them.
        let mut doc = serde_json::to_value(scenario).expect("specs serialise");
        for (path, v) in &record.tuned.parameters {
            if !path.starts_with("controller.") {
                bail!(
                    "tuned.parameters.{path}: not a controller parameter: a tuned controller \
                     set names the numbers of config.objective.scenario.controller by their \
                     path (e.g. controller.law.k11)"
                );
            }
            if !set_path(&mut doc, path, *v) {
                bail!(
                    "tuned.parameters.{path}: config.objective.scenario has no number at `{path}` \
                     (its controller is {}); the parameter does not belong to this controller",
                    tune::objectives::controller::parts(&doc)
                );
            }
        }
        let spec: ControlScenarioSpec = serde_json::from_value(doc)
            .map_err(|e| anyhow!("config.objective.scenario with the tuned parameters: {e}"))?;
        let valid = spec.validate().map_err(|p| {
            let list: Vec<String> =
                p.0.iter()
                    .map(|p| {
                        if record.tuned.parameters.contains_key(&p.path) {
                            format!("tuned.parameters.{}: {}", p.path, p.message)
                        } else {
                            format!("config.objective.scenario.{}: {}", p.path, p.message)
                        }
                    })
                    .collect();
            anyhow!("the tuned controller is invalid: {}", list.join("; "))
        })?;
        let (ts, ts_from) = match (ts, spec.mode) {
            (Some(ts), _) => (ts, "--ts"),
            (None, ModeSpec::Sampled { period, .. }) => (period, TS_FROM_MODE),
            (None, ModeSpec::Continuous) => bail!(
                "--ts: missing: config.objective.scenario.mode is `continuous` (the controller \
                 was tuned as a continuous-time block), so the record has no sample period; \
                 give the period of the sampled-data controller, e.g. --ts {} (the scenario's \
                 integration step)",
                spec.step
            ),
        };
        if !(ts.is_finite() && ts > 0.0) {
            bail!("--ts {ts}: the sample period must be a finite number > 0 s");
        }
        let (scheme, scheme_from) = match (scheme, spec.mode) {
            (Some(s), _) => (s, "--scheme"),
            (None, ModeSpec::Sampled { scheme, .. }) => {
                (scheme, "config.objective.scenario.mode.scheme")
            }
            (None, ModeSpec::Continuous) => {
                (spec.integrator, "config.objective.scenario.integrator")
            }
        };
        super::code_text("config.objective.scenario.controller.label", &valid.label)?;
        let controller = valid.closed_loop.controller;
        let signals = valid.closed_loop.plant.signals();
        let b0_from = match spec.controller.b0 {
            Some(_) => "controller.b0".to_string(),
            None => format!(
                "the plant, {}: controller.b0 is not set",
                ascii(signals.gain)
            ),
        };
        let set = Self {
            name: record.name.clone(),
            kind: kinds(&controller).join("+"),
            label: valid.label,
            params: parameters(&controller, &signals),
            controller,
            b0_from,
            signals,
            ts,
            ts_from,
            scheme,
            scheme_from,
            schema_version: record.schema_version,
            tool_version: record.tool_version.clone(),
        };
        let code = code::code(&set);
        super::printable_constants(code.constants.iter().map(|c| (c.name, c.value)))?;
        Ok(set)
    }

    /// An identifier made of the name: letters, digits and `_`, not starting with a digit.
    pub fn ident(&self) -> String {
        super::ident_of(&self.name, "ctl_")
    }

    /// The first sentences of a generated file's header: what it is and where it came
    /// from. `opening` is its first words (`name.h: the`, `The`), `ts` names the sample
    /// period as the file does, `format` is the `--format` it was made by.
    pub fn intro(&self, opening: &str, ts: &str, format: &str) -> String {
        format!(
            "{opening} tuned ADRC controller \"{name}\" ({label}: {kind}) sampled at {ts} = {v} s, \
             generated by `sond export --format {format}` (sond {tool}, tuned record \
             schema_version {sv}). {ts} from {ts_from}; scheme from {scheme_from}.",
            name = self.name,
            label = self.label,
            kind = self.kind,
            v = self.ts,
            tool = self.tool_version,
            sv = self.schema_version,
            ts_from = self.ts_from,
            scheme_from = self.scheme_from,
        )
    }

    /// How one sample is stepped, in words.
    pub fn stepping(&self) -> String {
        format!(
            "the controller samples r and y, computes u from its state (the control law) and \
             holds it until the next sample (zero-order hold), then advances its state by one {} \
             step of its ODE over Ts with r, y and u held",
            self.scheme.title()
        )
    }
}
