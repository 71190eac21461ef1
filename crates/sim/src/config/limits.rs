//! The resource model: the work and memory a config asks for, computed from its fields
//! before anything is allocated or drawn (no noise realised, no pulse drawn, no grid
//! built), and the limits it must be under to be admitted.
//!
//! Every figure is computed in `f64` from the config's numbers and compared with its
//! limit before any count is cast to an integer, so no figure can wrap or saturate on
//! its way to the check (2^58 steps stay 2^58, 1e300 stays 1e300). The rules are listed
//! in `docs/configs.md` ("Limits"); a refusal is a [`Problem`] at the field that asks for
//! the size, stating the computed figure and the limit.
//!
//! Units of work: one **input sample** is one evaluation of the measured input (or of a
//! model's derivative) at one time; one **noise term** at one sample is one line of a
//! multisine or one tone evaluated there (an outlier component counts as one term: its
//! value is a binary search).

use serde::Serialize;

use crate::closed_loop::ControlSample;
use crate::noise::{Line, Noise};
use crate::run::Sample;
use crate::spec::Problem;

/// The limits every config is admitted under. [`Limits::CLI`] (the default) is what the
/// commands use; the server builds its own with [`Limits::server`] from its flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Limits {
    /// Steps of one simulation at its finest refinement level (a sampled-data run: its
    /// samples; `sond eval --f32` and `sond export`: the samples of `--ts`).
    pub max_steps: u64,
    /// Noise terms × input samples of the inputs a run samples (every level it refines
    /// to; a tuning job: every noise seed).
    pub max_noise_work: u64,
    /// Outlier pulses drawn, over every component: for each, the Poisson upper bound
    /// `m + 10·√m + 10` of its count, `m = rate × horizon`.
    pub max_pulses: u64,
    /// `solver.pso.particles`.
    pub max_particles: u64,
    /// `solver.starts` of `multistart_nm`.
    pub max_starts: u64,
    /// `objective.robust.samples`.
    pub max_robust_samples: u64,
    /// `objective.noise_seeds`.
    pub max_noise_seeds: u64,
    /// `free`: parameters tuned at once (each bound is validated on its own).
    pub max_free: u64,
    /// Work of one candidate evaluation of a tuning job, in input samples (noise terms
    /// included where the loop evaluates the noise).
    pub max_evaluation_work: u64,
    /// Work of a whole run: a `compare` or `simulate` over every refinement level, a
    /// tuning job's evaluations times their work plus its inputs and final assessment.
    pub max_job_work: u64,
    /// Bytes of the largest allocations of a run (input grids, realised noise, traces).
    pub max_memory_bytes: u64,
}

impl Limits {
    /// The commands' limits: generous, far above every bundled config, yet far below
    /// what would exhaust a workstation (a run at a limit takes minutes of CPU).
    pub const CLI: Limits = Limits {
        max_steps: 20_000_000,
        max_noise_work: 10_000_000_000,
        max_pulses: 1_000_000,
        max_particles: 10_000,
        max_starts: 10_000,
        max_robust_samples: 10_000,
        max_noise_seeds: 1_000,
        max_free: 64,
        max_evaluation_work: 10_000_000_000,
        max_job_work: 1_000_000_000_000,
        max_memory_bytes: 4 << 30,
    };

    /// The server's limits: [`Limits::CLI`] with the finest-level steps, the work of a
    /// job (which also caps the work of one evaluation and the noise work) and the
    /// memory set by its flags.
    pub fn server(max_steps: u64, max_work: u64, max_memory_bytes: u64) -> Limits {
        let cli = Limits::CLI;
        Limits {
            max_steps,
            max_noise_work: cli.max_noise_work.min(max_work),
            max_evaluation_work: cli.max_evaluation_work.min(max_work),
            max_job_work: max_work,
            max_memory_bytes,
            ..cli
        }
    }
}

/// The most jobs one sweep config (`sond sweep`) expands to, its grid's product of value
/// counts or its list's length, checked before any job is built: each job is a whole
/// tuning run, so ten thousand is far more than a cluster's day of them.
pub const MAX_SWEEP_JOBS: u64 = 10_000;

impl Default for Limits {
    fn default() -> Self {
        Limits::CLI
    }
}

/// A figure as the messages print it: a whole number in full up to 10^15, a number
/// from 10^-4 up in its shortest form, anything else in scientific notation.
pub fn figure(x: f64) -> String {
    if x.is_finite() && x.abs() < 1e15 && x == x.round() {
        format!("{x:.0}")
    } else if x.is_finite() && x.abs() < 1e15 && x.abs() >= 1e-4 {
        format!("{x}")
    } else {
        format!("{x:.4e}")
    }
}

/// Record a refusal at `path` if `value` (what `what` computes to) is above `limit`
/// (named by its field in [`Limits`]); NaN counts as above.
pub fn at_most(
    out: &mut Vec<Problem>,
    path: impl Into<String>,
    what: &str,
    value: f64,
    limit: u64,
    name: &str,
) {
    // NaN is refused too; the limit as f64 rounds by < 1 ulp.
    if value.is_nan() || value > limit as f64 {
        out.push(Problem {
            path: path.into(),
            message: format!(
                "{what} = {}, above the limit of {limit} (limits.{name}, docs/configs.md: Limits)",
                figure(value)
            ),
        });
    }
}

/// The Poisson upper bound of the pulse count of an outlier component: mean + 10·√mean
/// + 10 with mean = rate × horizon (exceeded with a probability far below 10⁻²⁰).
pub fn pulse_bound(rate: f64, horizon: f64) -> f64 {
    let mean = rate * horizon;
    mean + 10.0 * mean.sqrt() + 10.0
}

/// Noise terms evaluated at each input time (see the module's units).
pub fn noise_terms(noise: &[Noise]) -> f64 {
    noise.iter().map(terms).sum()
}

fn terms(n: &Noise) -> f64 {
    match n {
        Noise::BandLimited { lines, .. } | Noise::Coloured { lines, .. } => *lines as f64,
        Noise::Tone { .. }
        | Noise::Outliers { .. }
        | Noise::Trace { .. }
        | Noise::Recorded { .. } => 1.0,
    }
}

/// Numbers drawn to realise `noise` over `horizon`: a phase per line, a time and a sign
/// per pulse (counted as one).
pub fn noise_draws(noise: &[Noise], horizon: f64) -> f64 {
    noise
        .iter()
        .map(|n| match n {
            Noise::BandLimited { lines, .. } | Noise::Coloured { lines, .. } => *lines as f64,
            Noise::Outliers { rate, .. } => pulse_bound(*rate, horizon),
            // an inline trace is copied into each realisation; a record is shared
            Noise::Trace { samples, .. } => samples.len() as f64,
            Noise::Tone { .. } | Noise::Recorded { .. } => 0.0,
        })
        .sum()
}

/// Bytes of one realisation of `noise` over `horizon` (lines and pulses held).
pub fn noise_bytes(noise: &[Noise], horizon: f64) -> f64 {
    noise
        .iter()
        .map(|n| match n {
            Noise::BandLimited { lines, .. } | Noise::Coloured { lines, .. } => {
                *lines as f64 * std::mem::size_of::<Line>() as f64
            }
            Noise::Outliers { rate, .. } => pulse_bound(*rate, horizon) * 16.0,
            Noise::Trace { samples, .. } => samples.len() as f64 * 8.0,
            Noise::Tone { .. } | Noise::Recorded { .. } => 0.0,
        })
        .sum()
}

/// Bytes of one sample of a differentiator's plotted trace.
pub const SAMPLE_BYTES: f64 = std::mem::size_of::<Sample>() as f64;

/// Bytes of one sample of a controller's time series.
pub const CONTROL_SAMPLE_BYTES: f64 = std::mem::size_of::<ControlSample>() as f64;

/// What a scenario (differentiator or controller) asks for, from its fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSize {
    /// Steps at the base level, horizon / step (not yet cast).
    pub steps: f64,
    /// Halvings the refinement may go to (0 in sampled-data mode).
    pub halvings: u32,
    /// Input samples per step: stage-grid points of a differentiator's scheme, derivative
    /// evaluations of a closed loop's.
    pub per_step: f64,
    /// Models run on each input (a scenario's methods; 1 for a closed loop).
    pub runs: f64,
    /// Noise terms at each input sample.
    pub noise_terms: f64,
    /// Whether the models evaluate the noise themselves at each sample (a closed loop)
    /// rather than once on a shared grid.
    pub noise_in_loop: bool,
    /// Bytes of one realised noise.
    pub noise_bytes: f64,
    /// Bytes per input sample of a grid kept across the levels (0 for a closed loop).
    pub grid_bytes_per_step: f64,
    /// Bytes of the time series kept at the base level.
    pub trace_bytes: f64,
}

impl RunSize {
    /// Steps at the finest level.
    pub fn finest(&self) -> f64 {
        self.steps * 2f64.powi(self.halvings as i32)
    }

    /// Steps over every level: steps·(2^(H+1) − 1).
    pub fn all_levels(&self) -> f64 {
        self.steps * (2f64.powi(self.halvings as i32 + 1) - 1.0)
    }

    /// Noise terms × input samples of one realisation sampled at every level.
    pub fn noise_work(&self) -> f64 {
        self.all_levels() * self.per_step * self.noise_terms
    }

    /// Work of one model on one input at the base level (noise in it where the loop
    /// evaluates it).
    pub fn base_work(&self) -> f64 {
        let noise = if self.noise_in_loop {
            self.noise_terms
        } else {
            0.0
        };
        self.steps * self.per_step * (1.0 + noise)
    }

    /// Work of the whole run: every model at every level, and the input it samples.
    pub fn work(&self) -> f64 {
        let levels = self.all_levels() * self.per_step;
        if self.noise_in_loop {
            levels * self.runs * (1.0 + self.noise_terms)
        } else {
            levels * (self.runs + self.noise_terms)
        }
    }

    /// Bytes of the run: the grids of every level (kept for the methods to share), one
    /// realised noise and the base level's trace.
    pub fn memory(&self) -> f64 {
        self.all_levels() * self.grid_bytes_per_step + self.noise_bytes + self.trace_bytes
    }

    /// Every limit this run breaks. `horizon_path` names the horizon field (the figures
    /// that grow with it are reported there), `halvings_path` the refinement's,
    /// `noise_path` the list of noise components.
    pub fn problems(
        &self,
        limits: &Limits,
        noise: &[Noise],
        horizon: f64,
        prefix: &str,
    ) -> Vec<Problem> {
        let mut out = Vec::new();
        let at = |f: &str| format!("{prefix}{f}");
        at_most(
            &mut out,
            at("horizon"),
            "steps at the base level (horizon / step)",
            self.steps,
            limits.max_steps,
            "max_steps",
        );
        if !out.is_empty() {
            // Every other figure grows with the steps: the first refusal says it all.
            return out;
        }
        if self.halvings > 0 {
            at_most(
                &mut out,
                at("refinement.max_halvings"),
                &format!(
                    "steps at the finest level ({} · 2^{})",
                    figure(self.steps),
                    self.halvings
                ),
                self.finest(),
                limits.max_steps,
                "max_steps",
            );
        }
        // The component with the most terms carries the noise work; the largest pulse
        // count, the pulses.
        let by_terms = noise
            .iter()
            .enumerate()
            .max_by(|a, b| terms(a.1).total_cmp(&terms(b.1)));
        if let Some((i, n)) = by_terms {
            let field = match n {
                Noise::BandLimited { .. } | Noise::Coloured { .. } => "lines",
                Noise::Tone { .. } => "frequency",
                Noise::Outliers { .. } => "rate",
                Noise::Trace { .. } | Noise::Recorded { .. } => "kind",
            };
            at_most(
                &mut out,
                at(&format!("noise[{i}].{field}")),
                &format!(
                    "noise work ({} noise terms × {} input samples over every level)",
                    figure(self.noise_terms),
                    figure(self.all_levels() * self.per_step)
                ),
                self.noise_work(),
                limits.max_noise_work,
                "max_noise_work",
            );
        }
        let pulses: Vec<(usize, f64, f64)> = noise
            .iter()
            .enumerate()
            .filter_map(|(i, n)| match n {
                Noise::Outliers { rate, .. } => Some((i, *rate, pulse_bound(*rate, horizon))),
                _ => None,
            })
            .collect();
        let total: f64 = pulses.iter().map(|p| p.2).sum();
        if let Some(&(i, rate, _)) = pulses.iter().max_by(|a, b| a.2.total_cmp(&b.2)) {
            at_most(
                &mut out,
                at(&format!("noise[{i}].rate")),
                &format!(
                    "outlier pulses (Poisson bound m + 10·√m + 10 of m = rate × horizon = {} × \
                     {} s, over every outlier component)",
                    figure(rate),
                    figure(horizon)
                ),
                total,
                limits.max_pulses,
                "max_pulses",
            );
        }
        if out.is_empty() {
            at_most(
                &mut out,
                at("horizon"),
                &format!(
                    "work of the run ({} models and {} noise terms over {} input samples at \
                     every level)",
                    figure(self.runs),
                    figure(self.noise_terms),
                    figure(self.all_levels() * self.per_step)
                ),
                self.work(),
                limits.max_job_work,
                "max_job_work",
            );
            at_most(
                &mut out,
                at("horizon"),
                "memory of the run in bytes (input grids of every level, realised noise, \
                 trace)",
                self.memory(),
                limits.max_memory_bytes,
                "max_memory_bytes",
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn size(steps: f64, halvings: u32) -> RunSize {
        RunSize {
            steps,
            halvings,
            per_step: 2.0,
            runs: 1.0,
            noise_terms: 0.0,
            noise_in_loop: false,
            noise_bytes: 0.0,
            grid_bytes_per_step: 32.0,
            trace_bytes: 0.0,
        }
    }

    #[test]
    fn steps_that_would_wrap_a_shift_are_refused() {
        // 2^58 · 2^6 = 2^64 wraps a u64 shift to 0; in f64 it stays 2^64.
        let s = size(2f64.powi(58), 6);
        assert_eq!(s.finest(), 2f64.powi(64));
        let p = s.problems(&Limits::CLI, &[], 1.0, "");
        assert_eq!(p[0].path, "horizon");
        assert!(p[0].message.contains("2.8823e17"), "{}", p[0].message);
        assert!(p[0].message.contains("20000000 (limits.max_steps"));
    }

    #[test]
    fn the_finest_level_is_checked_exactly_at_the_limit() {
        let limit = Limits::CLI.max_steps as f64;
        // 312500 · 2^6 = 20 000 000: admitted; one more base step is not.
        assert!(size(limit / 64.0, 6)
            .problems(&Limits::CLI, &[], 1.0, "")
            .is_empty());
        let p = size(limit / 64.0 + 1.0, 6).problems(&Limits::CLI, &[], 1.0, "");
        assert_eq!(p[0].path, "refinement.max_halvings");
        assert!(p[0].message.contains("20000064"), "{}", p[0].message);
    }

    #[test]
    fn outlier_pulses_use_the_poisson_bound_and_nan_is_refused() {
        assert_eq!(pulse_bound(100.0, 1.0), 100.0 + 100.0 + 10.0);
        let rate = Noise::Outliers {
            rate: 1e9,
            amplitude: 1.0,
            width: 1e-3,
        };
        let p = size(1000.0, 0).problems(&Limits::CLI, &[rate], 2.0, "");
        assert_eq!(p[0].path, "noise[0].rate");
        assert!(
            p[0].message.contains("= 2000447223.5955,"),
            "{}",
            p[0].message
        );
        let mut out = Vec::new();
        at_most(&mut out, "x", "x", f64::NAN, 10, "max");
        assert_eq!(out.len(), 1);
    }
}
