//! Streaming figures of merit of a closed-loop run, allocation-free per sample.

use serde::Serialize;

use crate::closed_loop::{ControlObserver, ControlSample};
use crate::lanes::{Lane, MAX_LANES};

/// The figures of one closed-loop run. Integrals by the trapezoidal rule over every
/// step sample t_k = k·h, k = 0 … N, of the set-point error e = r − y.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlMetrics {
    /// ∫ t·|e| dt.
    pub itae: f64,
    /// ∫ |e| dt.
    pub iae: f64,
    /// ∫ e² dt.
    pub ise: f64,
    /// ∫ u² dt, V²·s.
    pub isu: f64,
    /// max |u| over the samples, V.
    pub max_abs_u: f64,
    /// Overshoot of y past the set-point before the disturbance, in % of the set-point.
    pub overshoot_percent: f64,
    /// Time from the set-point step after which |e| stays within the band until the
    /// disturbance (or the end); `None` if it is outside the band at that time.
    pub settling_time: Option<f64>,
    /// Time of the disturbance (the external torque's first change), s.
    pub disturbance_time: Option<f64>,
    /// max |e| from the disturbance on.
    pub disturbance_peak: Option<f64>,
    /// Time from the disturbance after which |e| stays within the band to the end;
    /// `None` if there is no disturbance or it has not recovered by the end.
    pub recovery_time: Option<f64>,
    /// The band, rad/s (band fraction × |set-point|).
    pub band: f64,
}

impl crate::refine::Checked for ControlMetrics {
    /// The figures the step-halving verdict is taken on: the integrals, max |u| and the
    /// disturbance peak. Settling/recovery times and overshoot are reported, not
    /// checked: they are quantised by the sample grid or may be exactly 0.
    fn checked(&self) -> Vec<(&'static str, f64)> {
        let mut v = vec![
            ("itae", self.itae),
            ("iae", self.iae),
            ("ise", self.ise),
            ("isu", self.isu),
            ("max_abs_u", self.max_abs_u),
        ];
        if let Some(p) = self.disturbance_peak {
            v.push(("disturbance_peak", p));
        }
        v
    }
}

/// Accumulates [`ControlMetrics`] sample by sample, written once over the number type of
/// the run (`f64`, or a batch's SIMD lanes, [`Lane`]: one candidate per lane, each lane's
/// sums the scalar run's bits); what every candidate shares (the time, the set-point, the
/// disturbance time, the band) is scalar.
///
/// ```
/// use sim::control_metrics::ControlAccumulator;
/// let mut acc = ControlAccumulator::new(1.0, 0.0, None, 0.02);
/// acc.push(0.0, 1.0, 0.0, 2.0); // t, r, y, u
/// acc.push(1.0, 1.0, 1.0, 0.0);
/// let m = acc.finish();
/// assert_eq!((m.iae, m.ise, m.isu, m.max_abs_u), (0.5, 0.5, 2.0, 2.0));
/// assert_eq!(m.settling_time, Some(1.0));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ControlAccumulator<T = f64> {
    target: f64,
    t_step: f64,
    t_dist: Option<f64>,
    band: f64,
    prev: Option<(f64, T, T)>, // (t, e, u)
    itae: T,
    iae: T,
    ise: T,
    isu: T,
    max_u: T,
    overshoot: T,
    /// Since when |e| has stayed within the band before the disturbance (NaN: not inside).
    inside_before: T,
    peak_after: T,
    /// Since when |e| has stayed within the band after the disturbance (NaN: not inside).
    inside_after: T,
}

impl ControlAccumulator {
    /// For a set-point step to `target` at `t_step`, a disturbance from `t_dist`, and a
    /// settling band of `band_fraction`·|target|.
    pub fn new(target: f64, t_step: f64, t_dist: Option<f64>, band_fraction: f64) -> Self {
        Self::splat(target, t_step, t_dist, band_fraction * target.abs())
    }

    /// The figures of the samples pushed so far.
    pub fn finish(&self) -> ControlMetrics {
        let mut out = None;
        self.finish_lanes(|_, m| out = Some(m));
        out.expect("f64 has one lane")
    }

    /// An empty accumulator with the same settings (target, step and load times, band) on
    /// lanes `T`: samples already pushed into `self` are not carried.
    pub(crate) fn lanes<T: Lane>(&self) -> ControlAccumulator<T> {
        ControlAccumulator::splat(self.target, self.t_step, self.t_dist, self.band)
    }
}

/// `max(a, b)` lane by lane, as `f64::max` (a NaN loses to a number).
#[inline(always)]
fn max<T: Lane>(a: T, b: T) -> T {
    T::select(a.lt(b) | a.is_nan(), b, a)
}

/// `t` where `|e|` is within the band and `since` is not yet set, NaN where `|e|` is out
/// of it, else `since`: the time since which `|e|` has stayed within the band.
#[inline(always)]
fn inside_since<T: Lane>(since: T, e_abs: T, band: f64, t: f64) -> T {
    let out = e_abs.gt(T::splat(band));
    let fresh = T::select(since.is_nan(), T::splat(t), since);
    T::select(out, T::splat(f64::NAN), fresh)
}

impl<T: Lane> ControlAccumulator<T> {
    fn splat(target: f64, t_step: f64, t_dist: Option<f64>, band: f64) -> Self {
        let zero = T::splat(0.0);
        Self {
            target,
            t_step,
            t_dist,
            band,
            prev: None,
            itae: zero,
            iae: zero,
            ise: zero,
            isu: zero,
            max_u: zero,
            overshoot: zero,
            inside_before: T::splat(f64::NAN),
            peak_after: zero,
            inside_after: T::splat(f64::NAN),
        }
    }

    /// Add the sample at time `t` with set-point `r`, output `y` and control `u`.
    #[inline(always)]
    pub fn push(&mut self, t: f64, r: f64, y: T, u: T) {
        let e = T::splat(r) - y;
        if let Some((t0, e0, u0)) = self.prev {
            let w = T::splat(0.5 * (t - t0));
            self.itae = self.itae + w * (T::splat(t0) * e0.abs() + T::splat(t) * e.abs());
            self.iae = self.iae + w * (e0.abs() + e.abs());
            self.ise = self.ise + w * (e0 * e0 + e * e);
            self.isu = self.isu + w * (u0 * u0 + u * u);
        }
        self.prev = Some((t, e, u));
        self.max_u = max(self.max_u, u.abs());
        let after = self.t_dist.is_some_and(|td| t >= td);
        if after {
            self.peak_after = max(self.peak_after, e.abs());
            self.inside_after = inside_since(self.inside_after, e.abs(), self.band, t);
        } else if t >= self.t_step {
            let past = (y - T::splat(self.target)) * T::splat(self.target.signum());
            self.overshoot = max(self.overshoot, past);
            self.inside_before = inside_since(self.inside_before, e.abs(), self.band, t);
        }
    }

    /// The figures of the samples pushed so far, lane by lane: `out(i, metrics)` for
    /// each lane `i`.
    pub fn finish_lanes(&self, mut out: impl FnMut(usize, ControlMetrics)) {
        let mut v = [[0.0; MAX_LANES]; 9];
        for (x, o) in [
            self.itae,
            self.iae,
            self.ise,
            self.isu,
            self.max_u,
            self.overshoot,
            self.inside_before,
            self.peak_after,
            self.inside_after,
        ]
        .into_iter()
        .zip(&mut v)
        {
            x.store(o);
        }
        let [itae, iae, ise, isu, max_u, over, before, peak, after] = &v;
        let set = |x: f64| (!x.is_nan()).then_some(x);
        for i in 0..T::LANES {
            let recovery = self
                .t_dist
                .and_then(|td| set(after[i]).map(|t| (t - td).max(0.0)));
            out(
                i,
                ControlMetrics {
                    itae: itae[i],
                    iae: iae[i],
                    ise: ise[i],
                    isu: isu[i],
                    max_abs_u: max_u[i],
                    overshoot_percent: 100.0 * over[i] / self.target.abs(),
                    settling_time: set(before[i]).map(|t| t - self.t_step),
                    disturbance_time: self.t_dist,
                    disturbance_peak: self.t_dist.map(|_| peak[i]),
                    recovery_time: recovery,
                    band: self.band,
                },
            );
        }
    }
}

impl ControlObserver for ControlAccumulator {
    #[inline]
    fn observe(&mut self, s: &ControlSample) {
        self.push(s.t, s.r, s.y, s.u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = 1 − e^{−t} toward r = 1: ∫e = 1 − e^{−T}, ∫e² = (1 − e^{−2T})/2, ∫t·e = 1 − (1+T)e^{−T};
    /// settling into a 2 % band at ln 50.
    #[test]
    fn first_order_response_by_closed_form() {
        let (h, n) = (1e-3, 10_000);
        let mut acc = ControlAccumulator::new(1.0, 0.0, None, 0.02);
        for k in 0..=n {
            let t = k as f64 * h;
            acc.push(t, 1.0, 1.0 - (-t).exp(), 0.0);
        }
        let m = acc.finish();
        let big_t: f64 = 10.0;
        assert!((m.iae - (1.0 - (-big_t).exp())).abs() < 1e-6);
        assert!((m.ise - 0.5 * (1.0 - (-2.0 * big_t).exp())).abs() < 1e-6);
        assert!((m.itae - (1.0 - (1.0 + big_t) * (-big_t).exp())).abs() < 1e-6);
        assert!((m.settling_time.unwrap() - 50f64.ln()).abs() <= h);
        assert_eq!(m.overshoot_percent, 0.0);
        assert_eq!(m.disturbance_peak, None);
    }

    #[test]
    fn overshoot_and_recovery() {
        let mut acc = ControlAccumulator::new(2.0, 0.0, Some(5.0), 0.02);
        for (t, y) in [
            (0.0, 0.0),
            (1.0, 2.5),
            (2.0, 2.0),
            (5.0, 1.0),
            (6.0, 1.99),
            (7.0, 2.0),
        ] {
            acc.push(t, 2.0, y, 0.0);
        }
        let m = acc.finish();
        assert_eq!(m.overshoot_percent, 25.0);
        assert_eq!(m.settling_time, Some(2.0));
        assert_eq!(m.disturbance_peak, Some(1.0));
        assert_eq!(m.recovery_time, Some(1.0));
    }
}
