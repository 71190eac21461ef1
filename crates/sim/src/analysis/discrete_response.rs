//! The frequency response of a method's sampled-data update, the one `sond export`
//! writes: one step of the scenario's scheme per sample with the input held.
//!
//! For a method with a linearisation the update is linear near the origin,
//! `x_{k+1} = Φ·x_k + Γ·r_k`, estimate `y_k = C·x_k` (the state before r_k is used). Φ, Γ
//! and C are read off the update by unit steps: the update itself for the linear TD and the
//! HGTD, whose updates are linear; for the SOND the same scheme step of its ODE with tanh
//! replaced by its slope at 0, which is its update's derivative at the origin. So the
//! response is the exported code's, not the continuous ODE's:
//! `H(z) = C·(zI − Φ)⁻¹·Γ`, and against the true derivative of `e^{jωt}` the estimate is
//! `D(ω) = H(e^{jωTs}) / (jω)`.

use crate::input::InputGrid;
use crate::integrate::{Scheme, StageInputs};
use crate::measurement::Measurement;
use crate::run::{Observer, Sample};
use crate::sampled::sampled_step;
use crate::scenario::Method;
use crate::signal::Signal;
use crate::SimError;

/// A sampled-data update linearised at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteLinear {
    /// State transition Φ (row-major).
    pub phi: [[f64; 2]; 2],
    /// Input gain Γ.
    pub gamma: [f64; 2],
    /// Read-out of the derivative estimate C.
    pub c: [f64; 2],
    /// Sample period in s.
    pub ts: f64,
}

/// The SOND's ODE with its tanh linearised: `x1' = x2`,
/// `x2' = −(ρ²b/c)·x1 + (ρ²(1−a)/c)·r − ρ·x2`.
struct LinearSond {
    k: f64,
    kr: f64,
    rho: f64,
}

impl crate::System<2> for LinearSond {
    type Input = f64;

    fn deriv(&self, _t: f64, x: &[f64; 2], r: f64) -> [f64; 2] {
        [x[1], -self.k * x[0] + self.kr * r - self.rho * x[1]]
    }
}

/// `H(z) = (n1·z + n0) / (z² + d1·z + d0)` of the estimate over the input.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Discrete2 {
    /// Numerator coefficients, highest power first: `[n1, n0]`.
    pub num: [f64; 2],
    /// Denominator coefficients, highest power first: `[1, d1, d0]`.
    pub den: [f64; 3],
    /// Sample period in s.
    pub ts: f64,
}

impl DiscreteLinear {
    /// The update of `m` under `scheme` at period `ts`, for a method with a
    /// linearisation; `None` for the others.
    pub fn of(m: &Method, scheme: Scheme, ts: f64) -> Option<Self> {
        m.linearisation()?;
        // The update is linear for the linear TD and the HGTD; the SOND's is the same scheme
        // step of its ODE with tanh replaced by its slope at 0 (tanh'(0) = 1), which is the
        // derivative of its update at the origin, exactly: unit steps either way.
        let step = |x: [f64; 2], r: f64| match m {
            Method::Sond(s) => {
                let p = s.params();
                let sys = LinearSond {
                    k: p.rho * p.rho * p.b / p.c,
                    kr: p.rho * p.rho * (1.0 - p.a) / p.c,
                    rho: p.rho,
                };
                crate::integrate::step(scheme, &sys, 0.0, &x, ts, StageInputs::held(r))
            }
            _ => sampled_step(m, scheme, 0.0, &x, r, ts).expect("a method with a linearisation"),
        };
        let col0 = step([1.0, 0.0], 0.0);
        let col1 = step([0.0, 1.0], 0.0);
        let gamma = step([0.0, 0.0], 1.0);
        Some(Self {
            phi: [[col0[0], col1[0]], [col0[1], col1[1]]],
            gamma,
            c: [m.estimate(&[1.0, 0.0])?, m.estimate(&[0.0, 1.0])?],
            ts,
        })
    }

    /// Its transfer function from the input to the estimate, in z.
    pub fn transfer_function(&self) -> Discrete2 {
        let [[a, b], [c, d]] = self.phi;
        let [g1, g2] = self.gamma;
        let [c1, c2] = self.c;
        // C·adj(zI − Φ)·Γ with adj = [[z − d, b], [c, z − a]]
        Discrete2 {
            num: [
                c1 * g1 + c2 * g2,
                c1 * (-d * g1 + b * g2) + c2 * (c * g1 - a * g2),
            ],
            den: [1.0, -(a + d), a * d - b * c],
            ts: self.ts,
        }
    }

    /// Whether both poles lie inside the unit circle (Jury: |d0| < 1 and |d1| < 1 + d0):
    /// only then has the update a steady response to a sine.
    pub fn is_stable(&self) -> bool {
        let [_, d1, d0] = self.transfer_function().den;
        d0.abs() < 1.0 && d1.abs() < 1.0 + d0
    }

    /// `D(ω)`: the estimate over the true derivative at ω rad/s, as (re, im).
    pub fn response(&self, omega: f64) -> (f64, f64) {
        let tf = self.transfer_function();
        let (zr, zi) = ((omega * self.ts).cos(), (omega * self.ts).sin());
        // z² = (zr² − zi², 2·zr·zi)
        let (z2r, z2i) = (zr * zr - zi * zi, 2.0 * zr * zi);
        let (nr, ni) = (tf.num[0] * zr + tf.num[1], tf.num[0] * zi);
        let (dr, di) = (z2r + tf.den[1] * zr + tf.den[2], z2i + tf.den[1] * zi);
        let d2 = dr * dr + di * di;
        let (hr, hi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
        // divided by jω
        (hi / omega, -hr / omega)
    }
}

/// The measured response of `m`'s sampled update to `A·sin(2πf·t)` sampled at `ts`: the
/// frequency is moved to the nearest whole number of periods in a window of `window`
/// samples (so the projection is exact), returned with the point; the run settles for
/// `settle` samples first.
pub fn sampled_stream(
    m: &Method,
    scheme: Scheme,
    ts: f64,
    (amplitude, frequency): (f64, f64),
    (settle, window): (usize, usize),
) -> Result<(f64, (f64, f64)), SimError> {
    let span = window as f64 * ts;
    // a whole number of periods, below the window's Nyquist bin (where sin(πk) = 0)
    let periods = (frequency * span)
        .round()
        .clamp(1.0, (window / 2).saturating_sub(1).max(1) as f64);
    let f = periods / span;
    let signal = Signal::Sine {
        amplitude,
        frequency: f,
        phase: 0.0,
    };
    let grid = InputGrid::sample_held(
        &signal,
        &Measurement::clean(),
        scheme,
        ts,
        0.0,
        settle + window,
    );
    struct Project {
        from: usize,
        omega: f64,
        est: (f64, f64),
        truth: (f64, f64),
    }
    impl Observer for Project {
        fn observe(&mut self, s: &Sample) {
            if s.k < self.from {
                return;
            }
            let (sn, cn) = (self.omega * s.t).sin_cos();
            self.est.0 += s.estimate * cn;
            self.est.1 -= s.estimate * sn;
            self.truth.0 += s.truth * cn;
            self.truth.1 -= s.truth * sn;
        }
    }
    let mut p = Project {
        from: settle,
        omega: std::f64::consts::TAU * f,
        est: (0.0, 0.0),
        truth: (0.0, 0.0),
    };
    m.run(&grid, &mut p)?;
    let ((er, ei), (tr, ti)) = (p.est, p.truth);
    let t2 = tr * tr + ti * ti;
    Ok((f, ((er * tr + ei * ti) / t2, (ei * tr - er * ti) / t2)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frequency::analytic;
    use crate::spec::MethodParams;
    use crate::{LinearTdParams, SondParams};
    use std::f64::consts::TAU;

    fn method(p: MethodParams) -> Method {
        p.build().unwrap()
    }

    /// The closed form in z is what the sampled update does: a sine stream through the
    /// one loop in sampled-data mode gives it to 1e-9, for the linear TD under RK4 and
    /// Euler and for the SOND at small amplitude (its tanh linear).
    #[test]
    fn the_closed_form_in_z_is_the_sampled_updates_response() {
        let ts = 1e-3;
        let mut checked = Vec::new();
        for (p, amplitude, tol) in [
            (
                MethodParams::LinearTd(LinearTdParams {
                    wn: 200.0,
                    zeta: 0.5,
                }),
                1.0,
                1e-9,
            ),
            (MethodParams::Sond(SondParams::PAPER), 1e-6, 1e-6),
        ] {
            let m = method(p);
            for scheme in [Scheme::Rk4, Scheme::Euler] {
                let Some(d) = DiscreteLinear::of(&m, scheme, ts) else {
                    panic!("{} has a linearisation", m.name())
                };
                if !d.is_stable() {
                    continue; // an unstable update has no steady sine response
                }
                checked.push((m.name(), scheme));
                for f in [1.0, 20.0, 100.0, 300.0] {
                    let (f, (re, im)) =
                        sampled_stream(&m, scheme, ts, (amplitude, f), (20_000, 4000)).unwrap();
                    let (zr, zi) = d.response(TAU * f);
                    let err = (re - zr).hypot(im - zi);
                    assert!(
                        err < tol * zr.hypot(zi).max(1e-3),
                        "{} {scheme:?} {f} Hz: stream ({re}, {im}) vs z ({zr}, {zi})",
                        m.name()
                    );
                }
            }
        }
        // the linear TD under both schemes, the SOND under RK4 (Euler leaves its ζ = 0.0086
        // unstable at ωn·Ts = 1.1)
        assert_eq!(
            checked,
            [
                ("linear TD", Scheme::Rk4),
                ("linear TD", Scheme::Euler),
                ("SOND", Scheme::Rk4)
            ]
        );
    }

    /// Jury's test against the poles themselves, and the stream never lands on Nyquist.
    #[test]
    fn stability_is_the_poles_inside_the_unit_circle() {
        let sond = method(MethodParams::Sond(SondParams::PAPER));
        // RK4 at ωn·Ts = 1.1 keeps the SOND (ζ = 0.0086) stable, Euler does not
        assert!(DiscreteLinear::of(&sond, Scheme::Rk4, 1e-3)
            .unwrap()
            .is_stable());
        assert!(!DiscreteLinear::of(&sond, Scheme::Euler, 1e-3)
            .unwrap()
            .is_stable());
        for ts in [1e-4, 1e-3, 3e-3, 1e-2] {
            let d = DiscreteLinear::of(&sond, Scheme::Rk4, ts).unwrap();
            let [_, d1, d0] = d.transfer_function().den;
            // |roots of z² + d1 z + d0| < 1
            let disc = d1 * d1 - 4.0 * d0;
            let radius = if disc < 0.0 {
                d0.sqrt()
            } else {
                let s = disc.sqrt();
                ((-d1 + s) / 2.0).abs().max(((-d1 - s) / 2.0).abs())
            };
            assert_eq!(d.is_stable(), radius < 1.0, "Ts = {ts}: radius {radius}");
        }
        let m = method(MethodParams::LinearTd(LinearTdParams {
            wn: 200.0,
            zeta: 0.7,
        }));
        let (f, _) = sampled_stream(&m, Scheme::Rk4, 2e-3, (1.0, 249.9), (1000, 2000)).unwrap();
        assert!(f < 249.9, "{f}");
    }

    /// As Ts → 0 the sampled update's response tends to the continuous one.
    #[test]
    fn the_discrete_response_tends_to_the_continuous_one() {
        let m = method(MethodParams::LinearTd(LinearTdParams {
            wn: 200.0,
            zeta: 0.7,
        }));
        let lin = m.linearisation().unwrap();
        let omega = TAU * 30.0;
        let (cr, ci) = analytic(&lin, omega);
        let mut last = f64::INFINITY;
        for ts in [1e-3, 5e-4, 2.5e-4, 1.25e-4] {
            let (re, im) = DiscreteLinear::of(&m, Scheme::Rk4, ts)
                .unwrap()
                .response(omega);
            let err = (re - cr).hypot(im - ci);
            assert!(err < 0.6 * last, "Ts = {ts}: error {err} after {last}");
            last = err;
        }
        assert!(last < 0.01, "{last}");
    }
}
