//! The input of a scenario, sampled once at every time the stepper needs.

use crate::integrate::{Scheme, StageInputs};
use crate::measurement::Measurement;
use crate::signal::Signal;

/// The measured input `r = Q(clean + noise)` at every time a run evaluates it, and
/// the clean signal and its exact derivative at the sample times `t_k = t0 + k·h`.
///
/// Two layouts, one loop ([`crate::run`]):
/// - continuous (`t0 = 0`): `r` on the stage grid of the scheme, so that each RK4
///   stage sees the continuous signal at its own time;
/// - held (sampled-data mode, `h = Ts`, `t0` the sampling phase): `r` at the sample
///   times only, held over the sample period (zero-order hold), so that every stage of
///   step k sees `r_k = r(t0 + k·Ts)`, as a target that reads one sample per period.
///
/// Built once per scenario and step, then shared (immutably) by every evaluation:
/// no candidate ever calls `sin` in its loop.
#[derive(Debug, Clone, PartialEq)]
pub struct InputGrid {
    scheme: Scheme,
    /// The scheme's grid points per step (continuous mode; not used in sampled mode).
    points_per_step: usize,
    step: f64,
    steps: usize,
    t0: f64,
    held: bool,
    /// Continuous: `r` at `j·h/p`, `j = 0 … steps·p`, with `p` grid points per step.
    /// Held: `r` at `t0 + k·h`, `k = 0 … steps`.
    measured: Vec<f64>,
    /// Clean signal at `t_k`, `k = 0 … steps − 1`.
    clean: Vec<f64>,
    /// Exact derivative of the clean signal at `t_k`.
    truth: Vec<f64>,
}

impl InputGrid {
    /// Sample the measurement of `signal` on the stage grid of `steps` steps of length
    /// `step` under `scheme` (continuous mode).
    pub fn sample(
        signal: &Signal,
        noise: &Measurement,
        scheme: Scheme,
        step: f64,
        steps: usize,
    ) -> Self {
        let p = scheme.grid_points_per_step();
        let dt = step / p as f64;
        let measured = (0..=steps * p)
            .map(|j| {
                let t = j as f64 * dt;
                noise.measure(signal.value(t), t)
            })
            .collect();
        Self::with_measured(signal, scheme, step, steps, 0.0, false, measured)
    }

    /// Sample the measurement of `signal` at `t0 + k·ts`, `k = 0 … steps`, held over
    /// each period (sampled-data mode): one step of length `ts` per sample.
    pub fn sample_held(
        signal: &Signal,
        noise: &Measurement,
        scheme: Scheme,
        ts: f64,
        t0: f64,
        steps: usize,
    ) -> Self {
        let measured = (0..=steps)
            .map(|k| {
                let t = t0 + k as f64 * ts;
                noise.measure(signal.value(t), t)
            })
            .collect();
        Self::with_measured(signal, scheme, ts, steps, t0, true, measured)
    }

    fn with_measured(
        signal: &Signal,
        scheme: Scheme,
        step: f64,
        steps: usize,
        t0: f64,
        held: bool,
        measured: Vec<f64>,
    ) -> Self {
        let times = (0..steps).map(|k| t0 + k as f64 * step);
        Self {
            scheme,
            points_per_step: scheme.grid_points_per_step(),
            step,
            steps,
            t0,
            held,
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

    /// Sample time `t_k = t0 + k·h`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.step
    }

    /// Time of the first sample (the sampling phase; 0 in continuous mode).
    #[inline]
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// Whether the input is held over each step (sampled-data mode).
    #[inline]
    pub fn is_held(&self) -> bool {
        self.held
    }

    /// The measured input at the stage times of step `k`.
    #[inline]
    pub fn stage_inputs(&self, k: usize) -> StageInputs<f64> {
        if self.held {
            let r = self.measured[k];
            return StageInputs {
                start: r,
                mid: r,
                end: r,
            };
        }
        // p points per step: the start at p·k, the midpoint (if the scheme has one) at
        // p·k + 1, the end at p·(k + 1)
        let p = self.points_per_step;
        StageInputs {
            start: self.measured[p * k],
            mid: self.measured[p * k + p / 2],
            end: self.measured[p * (k + 1)],
        }
    }

    /// The measured input at `t_k`.
    #[inline]
    pub fn measured(&self, k: usize) -> f64 {
        if self.held {
            self.measured[k]
        } else {
            self.measured[k * self.points_per_step]
        }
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
        let g = InputGrid::sample(&s, &Measurement::clean(), Scheme::Rk4, 0.01, 10);
        let u = g.stage_inputs(3);
        assert_eq!(u.start, s.value(0.03));
        assert_eq!(u.mid, s.value(0.035));
        assert_eq!(u.end, s.value(0.04));
        assert_eq!(g.stage_inputs(4).start, u.end);
        assert_eq!(g.truth(3), s.derivative(0.03));
    }

    /// Every scheme's stages see the input at their own nodes, the last step included.
    #[test]
    fn every_schemes_stages_see_the_input_at_their_nodes() {
        use crate::integrate::Node;
        let s = Signal::Sine {
            amplitude: 1.0,
            frequency: 3.0,
            phase: 0.2,
        };
        let (h, n) = (0.01, 10);
        for &scheme in Scheme::ALL {
            let g = InputGrid::sample(&s, &Measurement::clean(), scheme, h, n);
            for k in 0..n {
                let u = g.stage_inputs(k);
                for node in scheme.butcher().node {
                    let p = scheme.grid_points_per_step() as f64;
                    // the grid's own time of that point: j·h/p
                    let j = (k as f64 + node.fraction()) * p;
                    let want = s.value(j * (h / p));
                    assert_eq!(u.at(node), want, "{scheme:?} step {k} {node:?}");
                }
                assert_eq!(g.measured(k), u.at(Node::Start));
            }
        }
    }

    #[test]
    fn held_grid_holds_each_sample_over_its_period() {
        let s = Signal::Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
        };
        let g = InputGrid::sample_held(&s, &Measurement::clean(), Scheme::Rk4, 0.01, 0.004, 10);
        let u = g.stage_inputs(3);
        assert_eq!(u.start, s.value(0.034));
        assert_eq!(u.mid, u.start);
        assert_eq!(u.end, u.start);
        assert_eq!(g.time(3), 0.004 + 3.0 * 0.01);
        assert_eq!(g.truth(3), s.derivative(0.034));
        assert_eq!(g.measured(3), u.start);
    }
}
