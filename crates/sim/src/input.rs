//! The input of a scenario, sampled once at every time the stepper needs.

use crate::integrate::{Scheme, StageInputs};
use crate::noise::Noise;
use crate::signal::Signal;

/// The measured input `r = clean + noise` on the stage grid of one step size, and
/// the clean signal and its exact derivative at the sample times `t_k = k·h`.
///
/// Built once per scenario and step, then shared (immutably) by every evaluation:
/// no candidate ever calls `sin` in its loop.
#[derive(Debug, Clone, PartialEq)]
pub struct InputGrid {
    scheme: Scheme,
    step: f64,
    steps: usize,
    /// `r` at `j·h/p`, `j = 0 … steps·p`, with `p` grid points per step.
    measured: Vec<f64>,
    /// Clean signal at `t_k`, `k = 0 … steps − 1`.
    clean: Vec<f64>,
    /// Exact derivative of the clean signal at `t_k`.
    truth: Vec<f64>,
}

impl InputGrid {
    /// Sample `signal + Σ noise` for `steps` steps of length `step` under `scheme`.
    pub fn sample(
        signal: &Signal,
        noise: &[Noise],
        scheme: Scheme,
        step: f64,
        steps: usize,
    ) -> Self {
        let p = scheme.grid_points_per_step();
        let dt = step / p as f64;
        let measured = (0..=steps * p)
            .map(|j| {
                let t = j as f64 * dt;
                signal.value(t) + noise.iter().map(|n| n.value(t)).sum::<f64>()
            })
            .collect();
        let times = (0..steps).map(|k| k as f64 * step);
        Self {
            scheme,
            step,
            steps,
            measured,
            clean: times.clone().map(|t| signal.value(t)).collect(),
            truth: times.map(|t| signal.derivative(t)).collect(),
        }
    }

    /// The integration scheme the grid was laid for.
    #[inline]
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// Step length h in s.
    #[inline]
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Number of steps.
    #[inline]
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Sample time `t_k = k·h`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.step
    }

    /// The measured input at the stage times of step `k`.
    #[inline]
    pub fn stage_inputs(&self, k: usize) -> StageInputs<f64> {
        match self.scheme {
            Scheme::Rk4 => StageInputs {
                start: self.measured[2 * k],
                mid: self.measured[2 * k + 1],
                end: self.measured[2 * k + 2],
            },
            Scheme::Euler => {
                let r = self.measured[k];
                StageInputs {
                    start: r,
                    mid: r,
                    end: r,
                }
            }
        }
    }

    /// The measured input at `t_k`.
    #[inline]
    pub fn measured(&self, k: usize) -> f64 {
        self.measured[k * self.scheme.grid_points_per_step()]
    }

    /// The clean signal at `t_k`.
    #[inline]
    pub fn clean(&self, k: usize) -> f64 {
        self.clean[k]
    }

    /// The exact derivative of the clean signal at `t_k`.
    #[inline]
    pub fn truth(&self, k: usize) -> f64 {
        self.truth[k]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_stages_sit_on_the_half_step_grid() {
        let s = Signal::Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
        };
        let g = InputGrid::sample(&s, &[], Scheme::Rk4, 0.01, 10);
        let u = g.stage_inputs(3);
        assert_eq!(u.start, s.value(0.03));
        assert_eq!(u.mid, s.value(0.035));
        assert_eq!(u.end, s.value(0.04));
        assert_eq!(g.stage_inputs(4).start, u.end);
        assert_eq!(g.truth(3), s.derivative(0.03));
    }
}
