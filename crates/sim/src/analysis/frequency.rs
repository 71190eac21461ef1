//! Frequency response of a differentiator's estimate against the true derivative:
//! the closed form of its linearisation, and the empirical response of any method by
//! sine-stream simulation through the one loop.
//!
//! For the three methods with a linearisation (SOND near zero tanh argument, HGTD,
//! linear TD) the derivative estimate over the true derivative `s·R(s)` is the same
//! form, `D(s) = ωn²/(s² + 2ξωn·s + ωn²)`: for the linear TD directly; for the HGTD
//! `x2 = g2·s/(s² + g1·s + g2)·R`; for the SOND `u = b·x1/(1−a)` obeys
//! `u'' = −ρ²(b/c)(u − r) − ρ·u'` and its estimate is `u'`.

use std::f64::consts::TAU;

use serde::Serialize;

use crate::error::SimError;
use crate::input::InputGrid;
use crate::integrate::Scheme;
use crate::integrate::RK4;
use crate::linearised::SecondOrder;
use crate::measurement::Measurement;
use crate::run::{Observer, Sample};
use crate::scenario::Method;
use crate::signal::Signal;
use crate::stepping::FALLBACK_STEP;

/// `D(jω)` of a linearisation, as (re, im).
pub fn analytic(lin: &SecondOrder, omega: f64) -> (f64, f64) {
    let p0 = lin.wn * lin.wn;
    let (re, im) = (p0 - omega * omega, 2.0 * lin.zeta * lin.wn * omega);
    let n2 = re * re + im * im;
    (p0 * re / n2, -p0 * im / n2)
}

/// The −3 dB bandwidth of `D` in rad/s: `ωn·√(1 − 2ξ² + √((1 − 2ξ²)² + 1))`.
pub fn bandwidth(lin: &SecondOrder) -> f64 {
    let q = 1.0 - 2.0 * lin.zeta * lin.zeta;
    lin.wn * (q + (q * q + 1.0).sqrt()).sqrt()
}

/// Highest harmonic in the distortion figure.
pub const HARMONICS: usize = 10;

/// One sine-stream measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EmpiricalPoint {
    /// Input amplitude.
    pub amplitude: f64,
    /// Frequency in Hz.
    pub frequency: f64,
    /// Fundamental of the estimate over that of the true derivative, real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// `√(Σ_{n=2..10} |E_n|²)/|E_1|` of the estimate.
    pub thd: f64,
    /// Step used, in s.
    pub step: f64,
}

impl EmpiricalPoint {
    /// |D|.
    pub fn gain(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// Projects the estimate and the truth onto the harmonics of ω over whole periods.
struct Fourier {
    from: usize,
    omega: f64,
    estimate: [(f64, f64); HARMONICS + 1],
    truth: (f64, f64),
}

impl Observer for Fourier {
    fn observe(&mut self, s: &Sample) {
        if s.k < self.from {
            return;
        }
        for n in 1..=HARMONICS {
            let (sn, cn) = (n as f64 * self.omega * s.t).sin_cos();
            self.estimate[n].0 += s.estimate * cn;
            self.estimate[n].1 -= s.estimate * sn;
        }
        let (s1, c1) = (self.omega * s.t).sin_cos();
        self.truth.0 += s.truth * c1;
        self.truth.1 -= s.truth * s1;
    }
}

/// Sine-stream settings: the run settles for `settle` s (at least `min_periods`
/// periods), then the fundamental is taken over `periods` whole periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SineStream {
    /// Settling time in s before the measurement.
    pub settle: f64,
    /// Fewest periods to settle.
    pub min_periods: usize,
    /// Periods measured.
    pub periods: usize,
    /// Fewest steps per period.
    pub steps_per_period: usize,
}

impl SineStream {
    /// Settle 20/(ξωn) for a linearised method (the envelope e^(−ξωn·t) down to 2·10⁻⁹),
    /// 1 s otherwise; 8 periods measured, 200 steps per period at least.
    pub fn for_method(m: &Method) -> Self {
        Self {
            settle: match (m.linearisation(), m.filter()) {
                (Some(l), _) => 20.0 / (l.zeta * l.wn).max(1e-9),
                (None, Some(f)) => f.settle_time(),
                (None, None) => 1.0,
            },
            min_periods: 5,
            periods: 8,
            steps_per_period: 200,
        }
    }

    /// The sine stream of `m` at `frequency`, from the settings alone and in f64 (for
    /// the resource limits, before anything is cast or allocated): (steps per period,
    /// settling periods, steps in all).
    pub fn size(&self, m: &Method, frequency: f64) -> (f64, f64, f64) {
        let hmax = m
            .linearisation()
            .map_or(FALLBACK_STEP, |l| RK4.info.wn_step / l.wn);
        let per = (self.steps_per_period as f64).max((1.0 / (frequency * hmax)).ceil());
        let settle_periods = (self.settle * frequency)
            .ceil()
            .max(self.min_periods as f64);
        (
            per,
            settle_periods,
            (settle_periods + self.periods as f64) * per,
        )
    }
}

/// The empirical response of `m` to `A·sin(2πft)` under RK4, through the one loop:
/// steps of `h = 1/(f·N)` with N the larger of `steps_per_period` and what
/// `ωn·h ≤ 0.1` (or the 10⁻⁴ s fallback) needs, so that the periods are whole.
pub fn empirical(
    m: &Method,
    amplitude: f64,
    frequency: f64,
    s: SineStream,
) -> Result<EmpiricalPoint, SimError> {
    let (per, settle_periods, steps) = s.size(m, frequency);
    let (per, settle_periods, steps) = (per as usize, settle_periods as usize, steps as usize);
    let h = 1.0 / (frequency * per as f64);
    let signal = Signal::Sine {
        amplitude,
        frequency,
        phase: 0.0,
    };
    let grid = InputGrid::sample(&signal, &Measurement::clean(), Scheme::Rk4, h, steps);
    let mut f = Fourier {
        from: settle_periods * per,
        omega: TAU * frequency,
        estimate: [(0.0, 0.0); HARMONICS + 1],
        truth: (0.0, 0.0),
    };
    m.run(&grid, &mut f)?;
    let (er, ei) = f.estimate[1];
    let (tr, ti) = f.truth;
    let t2 = tr * tr + ti * ti;
    let e1 = er.hypot(ei);
    let harmonics: f64 = f.estimate[2..]
        .iter()
        .map(|(a, b)| a * a + b * b)
        .sum::<f64>()
        .sqrt();
    Ok(EmpiricalPoint {
        amplitude,
        frequency,
        re: (er * tr + ei * ti) / t2,
        im: (ei * tr - er * ti) / t2,
        thd: harmonics / e1.max(f64::MIN_POSITIVE),
        step: h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::MethodParams;
    use crate::{LinearTdParams, SondParams};

    fn method(p: MethodParams) -> Method {
        p.build().unwrap()
    }

    /// The linear TD: empirical = closed form to 1e-6 at every frequency.
    #[test]
    fn linear_td_empirical_response_matches_its_transfer_function() {
        let m = method(MethodParams::LinearTd(LinearTdParams {
            wn: 200.0,
            zeta: 0.5,
        }));
        let lin = m.linearisation().unwrap();
        for f in [1.0, 10.0, 31.8, 100.0, 300.0] {
            let e = empirical(&m, 1.0, f, SineStream::for_method(&m)).unwrap();
            let (re, im) = analytic(&lin, TAU * f);
            let err = (e.re - re).hypot(e.im - im);
            assert!(
                err < 1e-6 * re.hypot(im).max(1e-3),
                "{f} Hz: {e:?} vs {re} {im}"
            );
            assert!(e.thd < 1e-9, "{f} Hz: linear, thd {}", e.thd);
        }
    }

    /// The SOND at small amplitude (tanh in its linear region): gain within 1 % of
    /// |D(jω)| below ωn/3; at large amplitude the tanh saturates and it departs.
    #[test]
    fn sond_gain_in_its_linear_region_matches_its_linearisation() {
        let m = method(MethodParams::Sond(SondParams::PAPER));
        let lin = m.linearisation().unwrap();
        for frac in [0.01, 0.05, 0.1, 0.2, 0.33] {
            let f = frac * lin.wn / TAU;
            let e = empirical(&m, 1e-4, f, SineStream::for_method(&m)).unwrap();
            let (re, im) = analytic(&lin, TAU * f);
            let want = re.hypot(im);
            assert!(
                (e.gain() / want - 1.0).abs() < 0.01,
                "ω = {frac}·ωn: gain {} vs {want}",
                e.gain()
            );
        }
    }

    #[test]
    fn bandwidth_is_the_minus_3_db_point() {
        for zeta in [0.1, 0.5, 0.7, 1.0, 2.0] {
            let lin = SecondOrder::from_polynomial(2.0 * zeta * 50.0, 2500.0);
            let (re, im) = analytic(&lin, bandwidth(&lin));
            assert!((re.hypot(im) - 0.5f64.sqrt()).abs() < 1e-12, "ξ = {zeta}");
        }
    }
}
