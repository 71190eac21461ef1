//! Measured noise: a record's samples at their rate, cut into windows that serve as the
//! noise "seeds" (seed k is window k, counted from 1), and held between samples.
//!
//! A run in sampled-data mode at `Ts = d / rate` (d a whole number ≥ 1) reads every d-th
//! sample of its window: `n_k = samples[start + ⌊(phase + k·Ts)·rate⌋]` for
//! k = 0 … steps, so a window is `steps·d + 1` samples long. Window k starts at
//! `offset + (k − 1)·hop`; the default hop is the run's horizon plus one sample period in
//! record samples, `(horizon + Ts)·rate`, so that windows do not overlap.

use std::sync::Arc;

/// The samples of a record, as the caller that reads files attached them (the simulation
/// crate reads no files).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceData {
    /// Sample rate in Hz.
    pub rate: f64,
    /// The samples, shared by every realisation.
    pub samples: Arc<[f64]>,
}

/// Most samples a trace may hold (128 MB of f64).
pub const MAX_TRACE_SAMPLES: usize = 1 << 24;

/// Relative tolerance of `Ts·rate` being a whole number.
pub const RATE_TOLERANCE: f64 = 1e-9;

/// How a scenario's run reads a trace: decimation, window length, hop and how many
/// windows the record holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindowPlan {
    /// Record samples per sample period, d = Ts·rate.
    pub decimation: u64,
    /// Record samples one run reads, steps·d + 1.
    pub length: u64,
    /// Record samples from one window's start to the next one's.
    pub hop: u64,
    /// First sample of window 1.
    pub offset: u64,
    /// Whole windows in the record: the noise seeds 1 … count.
    pub count: u64,
}

/// The default hop for a realisation over `horizon` (the run's horizon plus one step).
pub fn default_hop(horizon: f64, rate: f64) -> u64 {
    (horizon * rate).round().max(1.0) as u64
}

/// Why a trace does not fit a run, naming the field it is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanError {
    /// `"ts"` (the sample period is not a multiple of the record's) or `"offset"` (the
    /// record is too short).
    pub field: &'static str,
    /// The rule.
    pub message: String,
}

/// The windows a record of `len` samples at `rate` gives a sampled-data run of `steps`
/// steps of `ts` from sampling phase `phase`, starting at `offset` and `hop` apart
/// (default [`default_hop`]).
pub fn plan(
    len: usize,
    rate: f64,
    (ts, steps, phase): (f64, usize, f64),
    offset: u64,
    hop: Option<u64>,
) -> Result<WindowPlan, PlanError> {
    let ratio = ts * rate;
    let d = ratio.round();
    if d < 1.0 || (ratio - d).abs() > RATE_TOLERANCE * d {
        return Err(PlanError {
            field: "ts",
            message: format!(
                "{ts} s is not a whole multiple of the record's sample period 1/{rate} s \
                 (Ts·rate = {ratio}): use mode.ts = {} s or a whole multiple of it",
                1.0 / rate
            ),
        });
    }
    let len = len as u64;
    // the phase (0 ≤ phase < ts) shifts every sample by ⌊phase·rate⌋ record samples; in
    // checked integers (an absurd rate or step must be refused, not overflow)
    let length = (d <= len as f64)
        .then_some(d as u64)
        .and_then(|d| (steps as u64).checked_mul(d))
        .and_then(|n| n.checked_add(1 + (phase * rate + 1e-6).floor().min(len as f64) as u64));
    let Some(length) = length else {
        return Err(PlanError {
            field: "offset",
            message: format!(
                "the record has {len} samples; a run of {steps} steps of {ts} s reads every \
                 {d}th of them, far more than it holds: shorten the horizon or record longer"
            ),
        });
    };
    let hop = hop.unwrap_or_else(|| default_hop((steps as f64 + 1.0) * ts, rate));
    if len < offset.saturating_add(length) {
        return Err(PlanError {
            field: "offset",
            message: format!(
                "the record has {len} samples; from offset {offset} a run of {steps} steps of \
                 {ts} s needs {length} (steps × {d} + 1): shorten the horizon, lower the \
                 offset or record longer"
            ),
        });
    }
    Ok(WindowPlan {
        decimation: d as u64,
        length,
        hop,
        offset,
        count: (len - offset - length) / hop + 1,
    })
}

/// The record sample held at time `t` of a record at `rate`: ⌊t·rate⌋, except that a time
/// within rounding of a sample instant is that sample (a run's times phase + k·Ts, with
/// Ts·rate a whole number to 1e-9, land on k·d even after 10⁷ samples).
#[inline]
pub fn sample_index(t: f64, rate: f64) -> f64 {
    let j = t * rate;
    let near = j.round();
    if (j - near).abs() <= 1e-6 + RATE_TOLERANCE * j.abs() {
        near
    } else {
        j.floor()
    }
}

/// A trace realised for one seed: its samples from the window's start.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    samples: Arc<[f64]>,
    start: u64,
    rate: f64,
}

impl Trace {
    /// Window `seed` (from 1) of `data`, windows starting at `offset` and `hop` apart;
    /// a seed outside the record gives a trace that is NaN everywhere (validation refuses
    /// such a seed first).
    pub fn window(data: &TraceData, seed: u64, offset: u64, hop: u64) -> Self {
        let start = seed
            .checked_sub(1)
            .and_then(|k| k.checked_mul(hop))
            .and_then(|s| s.checked_add(offset))
            .unwrap_or(u64::MAX);
        Self {
            samples: data.samples.clone(),
            start,
            rate: data.rate,
        }
    }

    /// The record's sample rate in Hz.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The sample held at time `t` (t ≥ 0 from the window's start), NaN outside the record.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        let j = sample_index(t, self.rate);
        if j.is_nan() || j < 0.0 {
            return f64::NAN;
        }
        (j as u64)
            .checked_add(self.start)
            .and_then(|i| usize::try_from(i).ok())
            .and_then(|i| self.samples.get(i))
            .copied()
            .unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize) -> TraceData {
        TraceData {
            rate: 1000.0,
            samples: (0..n).map(|i| i as f64).collect::<Vec<_>>().into(),
        }
    }

    #[test]
    fn windows_cover_the_record_without_overlap_by_default() {
        // 10 steps of 2 ms on a 1 kHz record: d = 2, 21 samples a run, hop 22.
        let p = plan(100, 1000.0, (0.002, 10, 0.0), 0, None).unwrap();
        assert_eq!((p.decimation, p.length, p.hop), (2, 21, 22));
        // windows start at 0, 22, 44, 66 (66 + 21 = 87 ≤ 100; 88 + 21 > 100)
        assert_eq!(p.count, 4);
        let d = data(100);
        let w = Trace::window(&d, 4, p.offset, p.hop);
        // the run's last sample, t = 10·Ts, is record sample 66 + 20
        assert_eq!(w.value(10.0 * 0.002), 86.0);
        assert_eq!(Trace::window(&d, 1, 0, 22).value(0.0), 0.0);
        // seed 0 and a seed past the record are NaN, not a panic
        assert!(Trace::window(&d, 0, 0, 22).value(0.0).is_nan());
        assert!(Trace::window(&d, u64::MAX, 5, u64::MAX).value(0.0).is_nan());
        assert!(Trace::window(&d, 5, 0, 22).value(0.02).is_nan());
        assert!(w.value(-1.0).is_nan());
    }

    #[test]
    fn a_period_that_is_not_a_multiple_or_a_short_record_is_refused() {
        let e = plan(100, 1000.0, (0.0015, 10, 0.0), 0, None).unwrap_err();
        assert_eq!(e.field, "ts");
        let e = plan(20, 1000.0, (0.002, 10, 0.0), 0, None).unwrap_err();
        assert_eq!(e.field, "offset");
        assert!(e.message.contains("needs 21"), "{}", e.message);
        let p = plan(100, 1000.0, (0.001, 10, 0.0), 50, Some(5)).unwrap();
        // starts 50, 55, …, 85 (85 + 11 = 96 ≤ 100; 90 + 11 > 100)
        assert_eq!(p.count, 8);
    }

    #[test]
    fn an_absurd_rate_is_refused_not_overflowed_and_a_near_whole_ratio_keeps_its_samples() {
        let e = plan(1000, 1e300, (1.0, 10, 0.5), 0, None).unwrap_err();
        assert_eq!(e.field, "offset", "{}", e.message);
        let e = plan(1000, 1e18, (1e3, usize::MAX / 2, 0.0), 0, None).unwrap_err();
        assert_eq!(e.field, "offset", "{}", e.message);
        // 44.1 kHz read at Ts = 2.267573696e-5 s: Ts·rate = 1 − 6.4e-11, accepted as d = 1;
        // every sample k stays sample k, also after 10⁶ of them
        let (rate, ts) = (44_100.0, 2.267573696e-5);
        assert_eq!(
            plan(2_000_000, rate, (ts, 1_000_000, 0.0), 0, None)
                .unwrap()
                .decimation,
            1
        );
        for k in [15_600u64, 100_000, 999_999] {
            assert_eq!(sample_index(k as f64 * ts, rate), k as f64, "k = {k}");
        }
        // between samples, the one before (the record is held)
        assert_eq!(sample_index(0.5e-3, 1000.0), 0.0);
        assert_eq!(sample_index(1.7e-3, 1000.0), 1.0);
    }

    #[test]
    fn a_sample_time_computed_with_rounding_lands_on_its_sample() {
        let d = data(20_000);
        let w = Trace::window(&d, 1, 0, 1);
        let ts = 0.003;
        for k in 0..6000 {
            let t = 0.0 + k as f64 * ts;
            assert_eq!(w.value(t), (3 * k) as f64, "k = {k}");
        }
    }
}
