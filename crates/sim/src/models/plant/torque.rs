//! The external load torque as a function of time: a step (with an optional rise time)
//! or any piecewise-linear profile.

use serde::{Deserialize, Serialize};

/// The external torque Text(t) as written in configs, in N·m over s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TorqueSpec {
    /// No external torque.
    #[default]
    None,
    /// 0 before `time`, then a linear rise over `rise_time` to `torque`.
    Step {
        /// Start of the step in s (≥ 0).
        time: f64,
        /// Final torque in N·m.
        torque: f64,
        /// Rise time in s (default 0: an ideal step, ≥ 0).
        #[serde(default)]
        rise_time: f64,
    },
    /// Linear between the points `[t, T]` (s, N·m), constant before the first and after
    /// the last; two points at the same time make a jump.
    PiecewiseLinear {
        /// The points, times non-decreasing, at most two at one time.
        points: Vec<[f64; 2]>,
    },
}

/// A validated piecewise-linear torque profile: value, slope and jumps.
///
/// ```
/// use sim::plant::{TorqueProfile, TorqueSpec};
/// let p = TorqueProfile::new(&TorqueSpec::Step { time: 5.0, torque: 2.0, rise_time: 0.5 }).unwrap();
/// assert_eq!(p.value(4.0), 0.0);
/// assert_eq!(p.value(5.25), 1.0);
/// assert_eq!(p.slope(5.25), 4.0);
/// assert_eq!(p.value(9.0), 2.0);
/// assert_eq!(p.first_change(), Some(5.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueProfile {
    points: Vec<(f64, f64)>,
}

impl TorqueProfile {
    /// Build the profile, or name the rule broken (field name relative to the spec).
    pub fn new(spec: &TorqueSpec) -> Result<Self, (String, String)> {
        let points = match spec {
            TorqueSpec::None => Vec::new(),
            TorqueSpec::Step {
                time,
                torque,
                rise_time,
            } => {
                for (name, v, ok) in [
                    ("time", *time, *time >= 0.0),
                    ("torque", *torque, true),
                    ("rise_time", *rise_time, *rise_time >= 0.0),
                ] {
                    if !v.is_finite() {
                        return Err((name.into(), format!("{v} is not a finite number")));
                    }
                    if !ok {
                        return Err((name.into(), format!("{v}: must be ≥ 0 s")));
                    }
                }
                vec![(*time, 0.0), (time + rise_time, *torque)]
            }
            TorqueSpec::PiecewiseLinear { points } => {
                if points.is_empty() {
                    return Err(("points".into(), "must list at least one point".into()));
                }
                for (i, [t, v]) in points.iter().enumerate() {
                    if !t.is_finite() || !v.is_finite() {
                        return Err((format!("points[{i}]"), "must be finite numbers".into()));
                    }
                    if i > 0 && *t < points[i - 1][0] {
                        return Err((
                            format!("points[{i}]"),
                            format!("time {t} s is before the previous point's"),
                        ));
                    }
                    if i > 1 && *t == points[i - 2][0] {
                        return Err((
                            format!("points[{i}]"),
                            format!("a third point at t = {t} s: at most two at one time"),
                        ));
                    }
                }
                points.iter().map(|[t, v]| (*t, *v)).collect()
            }
        };
        Ok(Self { points })
    }

    /// Index of the segment holding `t`: `[p_i, p_{i+1})` for the value at t (right limit),
    /// `(p_i, p_{i+1}]` for the left limit; `None` before the first or after the last point.
    #[inline]
    fn segment(&self, t: f64, left: bool) -> Option<usize> {
        let n = self.points.len();
        if n < 2 {
            return None;
        }
        let (first, last) = (self.points[0].0, self.points[n - 1].0);
        // Profiles hold a handful of points: a linear scan is cheapest.
        if left {
            if t <= first || t > last {
                return None;
            }
            (0..n - 1).rev().find(|&i| t > self.points[i].0)
        } else {
            if t < first || t >= last {
                return None;
            }
            (0..n - 1).rev().find(|&i| t >= self.points[i].0)
        }
    }

    #[inline]
    fn eval(&self, t: f64, left: bool) -> (f64, f64) {
        let Some(&(t0, v0)) = self.points.first() else {
            return (0.0, 0.0);
        };
        match self.segment(t, left) {
            Some(i) => {
                let (ta, va) = self.points[i];
                let (tb, vb) = self.points[i + 1];
                if tb > ta {
                    let slope = (vb - va) / (tb - ta);
                    (va + slope * (t - ta), slope)
                } else {
                    (vb, 0.0)
                }
            }
            None if t < t0 || (left && t == t0) => (v0, 0.0),
            None => (self.points[self.points.len() - 1].1, 0.0),
        }
    }

    /// Text(t) in N·m (right-continuous: the value after a jump at t).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.eval(t, false).0
    }

    /// dText/dt in N·m/s, excluding the impulses at jumps (see [`TorqueProfile::jumps`]).
    #[inline]
    pub fn slope(&self, t: f64) -> f64 {
        self.eval(t, false).1
    }

    /// The left limits (value, slope) at `t`: what a step that ends at `t` must see, so that
    /// a jump or a kink at `t` belongs to the next step.
    #[inline]
    pub fn left_limit(&self, t: f64) -> (f64, f64) {
        self.eval(t, true)
    }

    /// The jumps `(time, ΔT)` of the profile, in time order.
    pub fn jumps(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.points
            .windows(2)
            .filter(|w| w[0].0 == w[1].0 && w[1].1 != w[0].1)
            .map(|w| (w[0].0, w[1].1 - w[0].1))
    }

    /// The first time after which the torque differs from its initial value.
    pub fn first_change(&self) -> Option<f64> {
        let v0 = self.points.first()?.1;
        self.points
            .windows(2)
            .find(|w| w[1].1 != v0 || w[0].1 != v0)
            .map(|w| w[0].0)
    }

    /// The profile's breakpoints (s, N·m).
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_step_jumps_once() {
        let p = TorqueProfile::new(&TorqueSpec::Step {
            time: 5.0,
            torque: 2.0,
            rise_time: 0.0,
        })
        .unwrap();
        assert_eq!(p.value(4.999), 0.0);
        assert_eq!(p.value(5.0), 2.0);
        assert_eq!(p.slope(5.0), 0.0);
        assert_eq!(p.jumps().collect::<Vec<_>>(), [(5.0, 2.0)]);
        assert_eq!(p.left_limit(5.0), (0.0, 0.0));
        assert_eq!(p.left_limit(5.1), (2.0, 0.0));
    }

    #[test]
    fn piecewise_profile() {
        let spec = TorqueSpec::PiecewiseLinear {
            points: vec![[1.0, 0.0], [2.0, 1.0], [2.0, -1.0], [4.0, 0.0]],
        };
        let p = TorqueProfile::new(&spec).unwrap();
        assert_eq!(p.value(0.0), 0.0);
        assert_eq!(p.value(1.5), 0.5);
        assert_eq!(p.slope(1.5), 1.0);
        assert_eq!(p.value(2.0), -1.0);
        assert_eq!(p.slope(3.0), 0.5);
        assert_eq!(p.value(10.0), 0.0);
        assert_eq!(p.jumps().collect::<Vec<_>>(), [(2.0, -2.0)]);
        assert_eq!(p.left_limit(2.0), (1.0, 1.0));
        assert_eq!(p.left_limit(1.0), (0.0, 0.0));
        assert_eq!(p.left_limit(4.0), (0.0, 0.5));
        assert_eq!(p.first_change(), Some(1.0));
    }

    #[test]
    fn bad_profiles_are_named() {
        let bad = |points: Vec<[f64; 2]>| {
            TorqueProfile::new(&TorqueSpec::PiecewiseLinear { points })
                .unwrap_err()
                .0
        };
        assert_eq!(bad(vec![]), "points");
        assert_eq!(bad(vec![[1.0, 0.0], [0.5, 1.0]]), "points[1]");
        assert_eq!(bad(vec![[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]]), "points[2]");
        let e = TorqueProfile::new(&TorqueSpec::Step {
            time: -1.0,
            torque: 2.0,
            rise_time: 0.0,
        })
        .unwrap_err();
        assert_eq!(e.0, "time");
    }
}
