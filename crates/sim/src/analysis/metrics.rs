//! Streaming error indices (methods.md §1), allocation-free per sample.

use serde::{Deserialize, Serialize};

use crate::lanes::{Lane, MAX_LANES};

/// Which samples the indices cover, and the settle time and band for peak and arrival.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricWindow {
    /// First sample time included, in s.
    pub start: f64,
    /// Samples with `t < end` are included, in s.
    pub end: f64,
    /// The peak |e| is taken over samples with `t ≥ settle_time`, in s.
    pub settle_time: f64,
    /// Arrival band: the arrival time is the first sample time after which |e| ≤ band.
    pub arrival_band: f64,
}

impl MetricWindow {
    /// Whether sample time `t` lies inside the window (`start ≤ t < end`, to `eps`).
    #[inline]
    pub fn contains(&self, t: f64, eps: f64) -> bool {
        t >= self.start - eps && t < self.end - eps
    }
}

/// The indices of one run, on the samples `t_k = k·h` inside the window, by the
/// rectangle rule:
/// `MSE = mean(e²)`, `IAE = Σ|e|·h`, `ITAE = Σ t|e|·h`, `ITSE = Σ t·e²·h`;
/// and two that need no true derivative (the ground-truth-free objective, in the spirit of
/// PyNumDiff's, van Breugel, Kutz & Brunton 2020): the `fidelity`, the RMS of
/// `y_k − I_k − c` where `y` is the measured input, `I` the trapezoidal integral of the
/// estimate from the window's first sample and `c` the best constant (their mean
/// difference), and the `total_variation` `Σ|x̂_k − x̂_{k−1}| / n` of the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Mean squared error.
    pub mse: f64,
    /// Integral of the absolute error.
    pub iae: f64,
    /// Integral of time times the absolute error.
    pub itae: f64,
    /// Integral of time times the squared error.
    pub itse: f64,
    /// Largest |e| at or after the settle time (0 if no sample is there).
    pub peak_after_settle: f64,
    /// First sample time after which |e| stays inside the band; `None` if the last
    /// sample is outside it.
    pub arrival_time: Option<f64>,
    /// Number of samples the indices cover.
    pub samples: usize,
    /// RMS of the measured input minus the integrated estimate and its best offset
    /// (signal units; NaN if the samples were not given).
    pub fidelity: f64,
    /// Total variation of the estimate per sample (units of the derivative; NaN if the
    /// samples were not given).
    pub total_variation: f64,
}

impl Metrics {
    /// The four indices the convergence check compares.
    pub fn indices(&self) -> [(&'static str, f64); 4] {
        [
            ("mse", self.mse),
            ("iae", self.iae),
            ("itae", self.itae),
            ("itse", self.itse),
        ]
    }
}

/// Accumulates the indices one sample at a time, for one run (`T = f64`) or for a batch of
/// runs in lockstep (`T` a vector of [`Lane`]s, one run per lane, all on the same sample
/// times): one definition, so that a lane of the batch computes the scalar run's sums bit
/// for bit.
///
/// ```
/// use sim::metrics::{Accumulator, MetricWindow};
/// let w = MetricWindow { start: 0.0, end: 1.0, settle_time: 0.5, arrival_band: 0.1 };
/// let mut acc = Accumulator::new(w, 0.5);
/// acc.push(0.0, 2.0);
/// acc.push(0.5, -1.0);
/// let m = acc.finish();
/// assert_eq!((m.mse, m.iae, m.itae, m.itse), (2.5, 1.5, 0.25, 0.25));
/// assert_eq!(m.peak_after_settle, 1.0);
/// assert_eq!(m.arrival_time, None);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Accumulator<T = f64> {
    window: MetricWindow,
    h: f64,
    eps: f64,
    sum_e2: T,
    sum_abs: T,
    sum_t_abs: T,
    sum_t_e2: T,
    n: usize,
    peak: T,
    /// The first sample time after which |e| stayed in the band; NaN: outside it now.
    inside_since: T,
    free: Free<T>,
}

/// The running sums of the ground-truth-free indices.
#[derive(Debug, Clone, Copy)]
struct Free<T> {
    n: usize,
    /// Trapezoidal integral of the estimate since the window's first sample.
    integral: T,
    /// The previous sample's estimate.
    previous: T,
    /// y − I at the first sample (subtracted from every difference, for precision).
    first: T,
    sum_d: T,
    sum_d2: T,
    sum_tv: T,
}

impl<T: Lane> Accumulator<T> {
    /// An empty accumulator for samples spaced `h` apart.
    #[inline(always)]
    pub fn new(window: MetricWindow, h: f64) -> Self {
        let zero = T::splat(0.0);
        Self {
            window,
            h,
            eps: 1e-9 * h,
            sum_e2: zero,
            sum_abs: zero,
            sum_t_abs: zero,
            sum_t_e2: zero,
            n: 0,
            peak: zero,
            inside_since: T::splat(f64::NAN),
            free: Free {
                n: 0,
                integral: zero,
                previous: zero,
                first: zero,
                sum_d: zero,
                sum_d2: zero,
                sum_tv: zero,
            },
        }
    }

    /// Add a whole sample: the error `e`, the measured input `y` and the estimate `x̂` at
    /// sample time `t` (ignored outside the window).
    #[inline(always)]
    pub fn push_sample(&mut self, t: f64, e: T, y: T, estimate: T) {
        if !self.inside(t) {
            return;
        }
        self.add_error(t, e);
        let half_h = T::splat(0.5 * self.h);
        let f = &mut self.free;
        if f.n == 0 {
            f.first = y;
        } else {
            f.integral = f.integral + half_h * (f.previous + estimate);
            f.sum_tv = f.sum_tv + (estimate - f.previous).abs();
        }
        let d = (y - f.integral) - f.first;
        f.sum_d = f.sum_d + d;
        f.sum_d2 = f.sum_d2 + d * d;
        f.previous = estimate;
        f.n += 1;
    }

    /// Add the error `e` at sample time `t` (ignored outside the window).
    #[inline(always)]
    pub fn push(&mut self, t: f64, e: T) {
        if self.inside(t) {
            self.add_error(t, e);
        }
    }

    /// Whether sample time `t` lies in the window.
    #[inline(always)]
    fn inside(&self, t: f64) -> bool {
        self.window.contains(t, self.eps)
    }

    /// The error indices' sums, for a sample inside the window.
    #[inline(always)]
    fn add_error(&mut self, t: f64, e: T) {
        let w = &self.window;
        let tv = T::splat(t);
        let a = e.abs();
        let e2 = e * e;
        self.sum_e2 = self.sum_e2 + e2;
        self.sum_abs = self.sum_abs + a;
        self.sum_t_abs = self.sum_t_abs + tv * a;
        self.sum_t_e2 = self.sum_t_e2 + tv * e2;
        self.n += 1;
        if t >= w.settle_time - self.eps {
            self.peak = T::select(a.gt(self.peak), a, self.peak);
        }
        // out of the band: not inside; in it: inside since now, unless already
        self.inside_since = T::select(
            a.gt(T::splat(w.arrival_band)),
            T::splat(f64::NAN),
            T::select(self.inside_since.is_nan(), tv, self.inside_since),
        );
    }

    /// The indices of the samples pushed so far, lane by lane: `out(i, metrics)` for
    /// each lane `i`.
    #[inline(always)]
    pub fn finish_lanes(&self, mut out: impl FnMut(usize, Metrics)) {
        let mut v = [[0.0; MAX_LANES]; 10];
        let f = &self.free;
        for (x, o) in [
            self.sum_e2,
            self.sum_abs,
            self.sum_t_abs,
            self.sum_t_e2,
            self.peak,
            self.inside_since,
            f.sum_d,
            f.sum_d2,
            f.sum_tv,
        ]
        .into_iter()
        .zip(&mut v)
        {
            x.store(o);
        }
        let [se2, sa, sta, ste2, peak, inside, sd, sd2, stv, _] = &v;
        let (h, n) = (self.h, self.n);
        for i in 0..T::LANES {
            out(
                i,
                Metrics {
                    mse: if n == 0 { 0.0 } else { se2[i] / n as f64 },
                    iae: sa[i] * h,
                    itae: sta[i] * h,
                    itse: ste2[i] * h,
                    peak_after_settle: peak[i],
                    arrival_time: (!inside[i].is_nan()).then_some(inside[i]),
                    samples: n,
                    fidelity: free_fidelity(f.n, sd[i], sd2[i]),
                    total_variation: free_tv(f.n, stv[i]),
                },
            )
        }
    }
}

impl Accumulator {
    /// The indices of the samples pushed so far.
    pub fn finish(&self) -> Metrics {
        let mut m = None;
        self.finish_lanes(|_, lane| m = Some(lane));
        m.expect("f64 has one lane")
    }
}

/// The fidelity from the sums of `n` differences `d` and of their squares: their
/// standard deviation (the best constant removes their mean).
#[inline]
pub fn free_fidelity(n: usize, sum_d: f64, sum_d2: f64) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    let mean = sum_d / n as f64;
    (sum_d2 / n as f64 - mean * mean).max(0.0).sqrt()
}

/// The total variation per sample from the sum of `|Δx̂|` over `n` samples.
#[inline]
pub fn free_tv(n: usize, sum_tv: f64) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        sum_tv / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(end: f64) -> MetricWindow {
        MetricWindow {
            start: 0.0,
            end,
            settle_time: 0.0,
            arrival_band: 0.5,
        }
    }

    /// e(t) = cos(2πt) over one period: ∫e² = 1/2, ∫|e| = 2/π, ∫t|e| = 1/π, ∫t e² = 1/4.
    #[test]
    fn indices_match_known_integrals() {
        let h = 1e-5;
        let mut acc = Accumulator::new(window(1.0), h);
        let n = (1.0 / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            acc.push(t, (std::f64::consts::TAU * t).cos());
        }
        let m = acc.finish();
        let pi = std::f64::consts::PI;
        assert_eq!(m.samples, n);
        assert!((m.mse - 0.5).abs() < 1e-4, "{}", m.mse);
        assert!((m.iae - 2.0 / pi).abs() < 1e-4, "{}", m.iae);
        assert!((m.itae - 1.0 / pi).abs() < 1e-4, "{}", m.itae);
        assert!((m.itse - 0.25).abs() < 1e-4, "{}", m.itse);
        assert!((m.peak_after_settle - 1.0).abs() < 1e-12);
    }

    /// e(t) = e^{−t}: ∫₀² t·e^{−t} = 1 − 3e^{−2}; the arrival in band 0.5 is at ln 2.
    #[test]
    fn decaying_error_and_arrival_time() {
        let h = 1e-4;
        let mut acc = Accumulator::new(window(2.0), h);
        for k in 0..20_000 {
            let t = k as f64 * h;
            acc.push(t, -(-t).exp());
        }
        let m = acc.finish();
        assert!((m.itae - (1.0 - 3.0 * (-2.0f64).exp())).abs() < 1e-4);
        let arrival = m.arrival_time.unwrap();
        assert!((arrival - 2f64.ln()).abs() <= h, "{arrival}");
    }

    /// y = sin t measured exactly: with x̂ = cos t the integrated estimate is y up to a
    /// constant (fidelity 0 to the trapezoid's O(h²)); with x̂ = cos t + 0.1 the residual
    /// is a ramp −0.1·t, whose standard deviation over [0, T] is 0.1·T/√12; the total
    /// variation of cos over one period is 4, per sample 4/n.
    #[test]
    fn ground_truth_free_indices_match_closed_forms() {
        let (h, n) = (1e-4, 62_832); // n·h ≈ 2π
        let period = n as f64 * h;
        let run = |bias: f64| {
            let mut acc = Accumulator::new(window(10.0), h);
            for k in 0..n {
                let t = k as f64 * h;
                acc.push_sample(t, 0.0, t.sin(), t.cos() + bias);
            }
            acc.finish()
        };
        let exact = run(0.0);
        assert!(exact.fidelity < 1e-8, "{}", exact.fidelity);
        assert!((exact.total_variation * n as f64 - 4.0).abs() < 1e-6);
        let biased = run(0.1);
        let want = 0.1 * period / 12f64.sqrt();
        assert!(
            (biased.fidelity - want).abs() < 1e-4 * want,
            "{} vs {want}",
            biased.fidelity
        );
        // no samples given: not computed
        let mut acc = Accumulator::new(window(1.0), h);
        acc.push(0.0, 1.0);
        assert!(acc.finish().fidelity.is_nan());
    }

    #[test]
    fn window_excludes_samples_outside_it() {
        let w = MetricWindow {
            start: 1.0,
            end: 2.0,
            settle_time: 1.5,
            arrival_band: 0.1,
        };
        let mut acc = Accumulator::new(w, 0.5);
        for (t, e) in [
            (0.0, 100.0),
            (0.5, 100.0),
            (1.0, 1.0),
            (1.5, 2.0),
            (2.0, 100.0),
        ] {
            acc.push(t, e);
        }
        let m = acc.finish();
        assert_eq!(m.samples, 2);
        assert_eq!(m.mse, 2.5);
        assert_eq!(m.peak_after_settle, 2.0);
    }
}
