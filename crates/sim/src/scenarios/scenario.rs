//! A validated differentiator scenario, and its evaluation with the convergence check.

use serde::{Deserialize, Serialize};

use crate::differentiator::filters::LinearFilter;
use crate::differentiator::{Differentiator, Provenance, Saturation};
use crate::error::SimError;
use crate::input::InputGrid;
use crate::integrate::Scheme;
use crate::linearised::SecondOrder;
use crate::measurement::Measurement;
use crate::metrics::{MetricWindow, Metrics};
use crate::noise::{AliasReport, Noise, SampleGrid};
use crate::refine::{refine, Level, Refinement, RefinementSettings};
use crate::run::{self, Observer};
use crate::signal::Signal;
use crate::stepping::{Mode, StepChoice};

/// `Method` and `with_method!` from the registry ([`crate::differentiator`]'s table).
macro_rules! method_enum {
    ($d:tt $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident,
        [$($field:ident),+] , $shape:ident $(($law:ident))? ;)+) => {
        /// A validated differentiator, ready to run.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Method {
            $( $(#[$attr])* $variant(crate::differentiator::$model), )+
        }

        /// Call `$body` with `$d` bound to the concrete differentiator inside `$method`.
        macro_rules! with_method {
            ($d method:expr, $d x:ident => $d body:expr) => {
                match $d method {
                    $( Method::$variant($d x) => $d body, )+
                }
            };
        }

        impl Method {
            /// The derivative estimate held in state `x` of a two-number method (`None` for
            /// a discrete-time filter, whose state is its delay line).
            pub fn estimate(&self, x: &[f64; 2]) -> Option<f64> {
                match self {
                    $( Method::$variant(_d) => method_enum!(@estimate _d, x , $shape), )+
                }
            }

            /// The designed filter of a discrete-time baseline (`None` for the other methods).
            pub fn filter(&self) -> Option<&LinearFilter> {
                match self {
                    $( Method::$variant(_d) => method_enum!(@filter _d , $shape), )+
                }
            }
        }
    };
    (@estimate $m:ident, $x:ident, law) => { Some($m.derivative_estimate($x)) };
    (@estimate $m:ident, $x:ident, ts) => { None };
    (@filter $m:ident, law) => { None };
    (@filter $m:ident, ts) => { Some($m.filter()) };
}
crate::differentiator::differentiators!(method_enum $);

impl Method {
    /// Display name, as in the paper's tables.
    pub fn name(&self) -> &'static str {
        fn name_of<D: Differentiator>(_: &D) -> &'static str {
            D::NAME
        }
        with_method!(self, d => name_of(d))
    }

    /// Where the method's equations come from, and whether they are an approximation.
    pub fn provenance(&self) -> Provenance {
        fn of<D: Differentiator>(_: &D) -> Provenance {
            D::PROVENANCE
        }
        with_method!(self, d => of(d))
    }

    /// Whether the method is a discrete algorithm (the scenario's scheme does not apply).
    pub fn is_discrete(&self) -> bool {
        fn of<D: Differentiator>(_: &D) -> bool {
            D::DISCRETE
        }
        with_method!(self, d => of(d))
    }

    /// How the method is stepped under `scheme`: the scheme's name, or `discrete`.
    pub fn stepping(&self, scheme: crate::Scheme) -> &'static str {
        if self.is_discrete() {
            "discrete"
        } else {
            scheme.name()
        }
    }

    /// The default table label: the name, with a `*` if the equations are an
    /// approximation of the original.
    pub fn label(&self) -> String {
        match self.provenance().approximation {
            Some(_) => format!("{}*", self.name()),
            None => self.name().to_string(),
        }
    }

    /// The indices on `grid` (one cost evaluation).
    pub fn evaluate(&self, grid: &InputGrid, window: MetricWindow) -> Result<Metrics, SimError> {
        with_method!(self, d => run::evaluate(d, grid, window))
    }

    /// Run on `grid`, handing every sample to `obs`.
    pub fn run<O: Observer>(&self, grid: &InputGrid, obs: &mut O) -> Result<(), SimError> {
        with_method!(self, d => run::run(d, grid, obs))
    }

    /// The linear second-order system the method reduces to near zero error, if any.
    pub fn linearisation(&self) -> Option<SecondOrder> {
        with_method!(self, d => d.linearisation())
    }

    /// The largest |argument| of the method's saturating nonlinearity over every sample of
    /// a run on `grid` (with what is linear to 1 %), if it has one.
    pub fn largest_saturation(&self, grid: &InputGrid) -> Result<Option<Saturation>, SimError> {
        fn of<D: Differentiator>(d: &D, grid: &InputGrid) -> Result<Option<Saturation>, SimError> {
            struct Largest<'a, D>(&'a D, Option<Saturation>);
            impl<D: Differentiator> Observer for Largest<'_, D> {
                fn observe(&mut self, s: &run::Sample) {
                    if let Some(now) = self.0.saturation(s.tracked, s.measured) {
                        let a = now.argument.abs();
                        if self.1.is_none_or(|b| a > b.argument) {
                            self.1 = Some(Saturation { argument: a, ..now });
                        }
                    }
                }
            }
            let mut obs = Largest(d, None);
            run::run(d, grid, &mut obs)?;
            Ok(obs.1)
        }
        with_method!(self, d => of(d, grid))
    }
}

/// The figures a paper published for one method in one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PaperFigures {
    /// Published MSE.
    pub mse: f64,
    /// Published IAE.
    pub iae: f64,
    /// Published ITAE.
    pub itae: f64,
    /// Published ITSE.
    pub itse: f64,
}

/// One method of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodEntry {
    /// Label in tables (the method's name unless the config gives one).
    pub label: String,
    /// The method.
    pub method: Method,
    /// The published figures to compare with, if the config carries them.
    pub paper: Option<PaperFigures>,
}

/// A validated scenario: input, numerics, indices, methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The clean signal.
    pub signal: Signal,
    /// Noise added to it.
    pub noise: Vec<Noise>,
    /// The seed every random noise component is drawn from.
    pub noise_seed: u64,
    /// Quantisation step of the measurement, if any.
    pub quantisation: Option<f64>,
    /// The noise realised from `noise_seed`, with the quantiser.
    pub measurement: Measurement,
    /// Continuous or sampled-data.
    pub mode: Mode,
    /// Integration scheme (in sampled-data mode: the scheme of the one step per sample).
    pub scheme: Scheme,
    /// Base step h in s (in sampled-data mode the sample period Ts).
    pub step: f64,
    /// How the step was fixed.
    pub step_choice: StepChoice,
    /// Number of steps of length `step` (horizon / step).
    pub steps: usize,
    /// Samples the indices cover.
    pub window: MetricWindow,
    /// Step-halving settings.
    pub refinement: RefinementSettings,
    /// Whether unresolved noise components were allowed.
    pub allow_aliasing: bool,
    /// The methods compared.
    pub methods: Vec<MethodEntry>,
}

impl Scenario {
    /// Horizon in s.
    pub fn horizon(&self) -> f64 {
        self.steps as f64 * self.step
    }

    /// Step after `halvings` halvings of the base step.
    pub fn step_at(&self, halvings: u32) -> f64 {
        self.step / f64::powi(2.0, halvings as i32)
    }

    /// Whether the scenario runs in sampled-data mode.
    pub fn is_sampled(&self) -> bool {
        matches!(self.mode, Mode::Sampled { .. })
    }

    /// The sample period in sampled-data mode (what a discrete-time filter is designed
    /// for), `None` in continuous mode.
    pub fn sample_period(&self) -> Option<f64> {
        match self.mode {
            Mode::Sampled { ts, .. } => Some(ts),
            Mode::Continuous => None,
        }
    }

    /// The noise realised from `seed` (the scenario's own seed gives `measurement`).
    pub fn measurement_for(&self, seed: u64) -> Measurement {
        if seed == self.noise_seed {
            return self.measurement.clone();
        }
        Measurement::new(
            &self.noise,
            seed,
            self.horizon() + self.step,
            self.quantisation,
        )
    }

    /// The input sampled for the base step halved `halvings` times, with the noise of
    /// the scenario's own seed.
    pub fn grid(&self, halvings: u32) -> InputGrid {
        self.grid_on(halvings, &self.measurement)
    }

    /// The clean input at the base step: the signal without noise or quantiser, sampled as
    /// [`Scenario::grid`] samples it (for the lag/noise split, [`crate::tradeoff`]).
    pub fn clean_grid(&self) -> InputGrid {
        self.grid_on(0, &Measurement::clean())
    }

    /// The input sampled for the base step halved `halvings` times, with the noise
    /// drawn from `seed` instead (to average a figure over seeds).
    pub fn grid_with_seed(&self, halvings: u32, seed: u64) -> InputGrid {
        self.grid_on(halvings, &self.measurement_for(seed))
    }

    fn grid_on(&self, halvings: u32, m: &Measurement) -> InputGrid {
        let (h, n) = (self.step_at(halvings), self.steps << halvings);
        match self.mode {
            Mode::Continuous => InputGrid::sample(&self.signal, m, self.scheme, h, n),
            Mode::Sampled { phase, .. } => {
                InputGrid::sample_held(&self.signal, m, self.scheme, h, phase, n)
            }
        }
    }

    /// The times a run at `step` evaluates the input at.
    pub fn sample_grid(&self, step: f64) -> SampleGrid {
        match self.mode {
            Mode::Continuous => SampleGrid {
                rate: self.scheme.grid_points_per_step() as f64 / step,
                t0: 0.0,
                nyquist: 0.5 / step,
                sampled: false,
            },
            Mode::Sampled { phase, .. } => SampleGrid {
                rate: 1.0 / step,
                t0: phase,
                nyquist: 0.5 / step,
                sampled: true,
            },
        }
    }

    /// The noise components a step cannot resolve, and what it sees of them (in
    /// sampled-data mode: each component's folded frequencies at the sample rate).
    pub fn aliasing(&self, step: f64) -> Vec<AliasReport> {
        self.measurement.aliasing(self.sample_grid(step))
    }

    /// Evaluate every method at the base step and its halvings.
    ///
    /// The input of each level is sampled once and shared by all methods. In
    /// sampled-data mode the sample period is part of the system, not a numerical
    /// step: each method is evaluated once, at Ts, and that level is its result
    /// (`converged_level = Some(0)` with no finer level).
    pub fn assess(&self) -> Vec<Result<Refinement<Metrics>, SimError>> {
        if self.is_sampled() {
            let grid = self.grid(0);
            return self
                .methods
                .iter()
                .map(|entry| {
                    Ok(Refinement {
                        settings: self.refinement,
                        levels: vec![Level {
                            halvings: 0,
                            step: self.step,
                            result: entry.method.evaluate(&grid, self.window)?,
                            change_to_finer: None,
                        }],
                        converged_level: Some(0),
                    })
                })
                .collect();
        }
        let mut grids: Vec<InputGrid> = Vec::new();
        self.methods
            .iter()
            .map(|entry| {
                refine(self.refinement, self.step, |halvings, _| {
                    let level = halvings as usize;
                    while grids.len() <= level {
                        grids.push(self.grid(grids.len() as u32));
                    }
                    entry.method.evaluate(&grids[level], self.window)
                })
            })
            .collect()
    }
}
