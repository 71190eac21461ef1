//! `sond freq`: the frequency response of each method's derivative estimate against
//! the true derivative, as CSV, JSON (frequency-response data for python-control's
//! `frd` and MATLAB's `frd`) and Bode plots.

use std::f64::consts::TAU;
use std::fmt::Write;
use std::process::ExitCode;

use anyhow::{bail, Result};
use serde::Serialize;
use sim::frequency::{self, EmpiricalPoint, SineStream};
use sim::linearised::SecondOrder;

use crate::cli::FreqArgs;
use crate::plot::{self, Figure, Panel, Series};
use app::config::load_scenario;
use app::fsutil::{ensure_dir, write_atomic};

#[derive(Debug, Serialize)]
struct Report {
    scenario: String,
    /// How to load: `frd(re + 1j·im, omega_rad_s)`.
    note: &'static str,
    methods: Vec<MethodReport>,
}

#[derive(Debug, Serialize)]
struct Linearisation {
    wn_rad_s: f64,
    zeta: f64,
    bandwidth_rad_s: f64,
    bandwidth_hz: f64,
}

#[derive(Debug, Serialize)]
struct Frd {
    amplitude: Option<f64>,
    frequency_hz: Vec<f64>,
    omega_rad_s: Vec<f64>,
    re: Vec<f64>,
    im: Vec<f64>,
    gain_db: Vec<f64>,
    /// Unwrapped: no jump of more than 180° from one frequency to the next.
    phase_deg: Vec<f64>,
    thd: Option<Vec<f64>>,
    /// The step each point ran at (a sine stream's h, or the sample period), in s.
    step_s: Option<Vec<f64>>,
    error: Option<String>,
}

/// `num(s)/den(s)` or `num(z)/den(z)`, highest power first, of the estimate over the input.
#[derive(Debug, Serialize)]
struct TransferFunctions {
    /// The linearisation: `ωn²·s / (s² + 2ξωn·s + ωn²)`.
    continuous: Tf,
    /// The sampled update (sampled-data scenarios): `(n1·z + n0)/(z² + d1·z + d0)`.
    discrete: Option<sim::discrete_response::Discrete2>,
    /// How to load them.
    load: &'static str,
}

#[derive(Debug, Serialize)]
struct Tf {
    num: Vec<f64>,
    den: Vec<f64>,
}

#[derive(Debug, Serialize)]
struct MethodReport {
    label: String,
    linearisation: Option<Linearisation>,
    /// The largest gain of the closed form and where (found on the resonance-aware grid).
    peak: Option<Peak>,
    analytic: Option<Frd>,
    empirical: Vec<Frd>,
    /// Sampled-data scenarios: the closed form in z of the update `sond export` writes.
    discrete: Option<Frd>,
    /// Sampled-data scenarios: sine streams through the sampled update, one per amplitude
    /// (each frequency moved to a whole number of periods in the measured window).
    sampled: Vec<Frd>,
    transfer_functions: Option<TransferFunctions>,
    /// A discrete-time baseline's design.
    filter: Option<FilterReport>,
}

/// What a discrete-time baseline is, for the report.
#[derive(Debug, Serialize)]
struct FilterReport {
    /// `fir` or `state_space`.
    realisation: &'static str,
    /// FIR taps, or the state-space order.
    size: usize,
    /// The sample period it was designed for, in s.
    ts: f64,
    /// The latency its design states, in samples (beyond the one-sample hold of every
    /// method's estimate).
    latency_samples: f64,
    /// `num(z)/den(z)` of the estimate seen at the sample times over the input (the hold
    /// included), highest power first.
    transfer_function: Tf,
    /// How to load it.
    load: &'static str,
}

impl FilterReport {
    fn of(f: &sim::differentiator::filters::LinearFilter) -> Self {
        use sim::differentiator::filters::Realisation;
        Self {
            realisation: match f.realisation {
                Realisation::Fir { .. } => "fir",
                Realisation::StateSpace(_) => "state_space",
            },
            size: f.size(),
            ts: f.ts,
            latency_samples: f.latency_samples,
            transfer_function: {
                let (num, den) = f.transfer_function();
                Tf { num, den }
            },
            load: "python-control: control.tf(num, den, ts); MATLAB: tf(num, den, ts). The \
                   polynomial form loses accuracy for poles crowding z = 1 (a low cut-off): \
                   the frd data beside it are evaluated from the realisation",
        }
    }

    fn describe(&self) -> String {
        let what = match self.realisation {
            "fir" => format!("a {}-tap FIR", self.size),
            _ => format!("a state-space filter of order {}", self.size),
        };
        format!(
            "discrete-time filter designed for Ts = {} s: {what}, latency {} sample(s) \
             beyond the one-sample hold every method has; response in closed form from its \
             design",
            self.ts, self.latency_samples
        )
    }
}

#[derive(Debug, Serialize)]
struct Peak {
    gain_db: f64,
    frequency_hz: f64,
}

const TF_LOAD: &str =
    "python-control: control.tf(num, den) (continuous), control.tf(num, den, ts) \
(discrete); MATLAB: tf(num, den), tf(num, den, ts)";

const NOTE: &str = "Each response is the derivative estimate over the true derivative. \
python-control: control.frd(np.array(re) + 1j*np.array(im), np.array(omega_rad_s)); \
MATLAB: frd(re + 1i*im, omega_rad_s) (rad/s).";

fn frd(amplitude: Option<f64>, f: &[f64], z: &[(f64, f64)], thd: Option<Vec<f64>>) -> Frd {
    Frd {
        amplitude,
        frequency_hz: f.to_vec(),
        omega_rad_s: f.iter().map(|f| TAU * f).collect(),
        re: z.iter().map(|z| z.0).collect(),
        im: z.iter().map(|z| z.1).collect(),
        gain_db: z.iter().map(|z| 20.0 * z.0.hypot(z.1).log10()).collect(),
        phase_deg: unwrap(z.iter().map(|z| z.1.atan2(z.0).to_degrees())),
        thd,
        step_s: None,
        error: None,
    }
}

/// Phases in degrees with every jump of more than 180° taken out.
fn unwrap(phases: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for p in phases {
        let mut q = p;
        if let Some(&last) = out.last() {
            q -= 360.0 * ((q - last) / 360.0).round();
        }
        out.push(q);
    }
    out
}

/// Frequencies around a lightly damped resonance (ξ < 0.3), ξωr/8 apart over ±5ξωr, so
/// that its peak is found to far better than 0.5 dB, inside [f_min, f_max].
fn resonance(l: &SecondOrder, f_min: f64, f_max: f64) -> Vec<f64> {
    if l.zeta >= 0.3 {
        return Vec::new();
    }
    let wr = l.wn * (1.0 - 2.0 * l.zeta * l.zeta).max(0.0).sqrt();
    (-40..=40)
        .map(|k| wr * (1.0 + k as f64 * l.zeta / 8.0) / TAU)
        .filter(|f| *f >= f_min && *f <= f_max)
        .collect()
}

/// `base` and `extra`, sorted, without repeats.
fn merged(base: &[f64], extra: &[f64]) -> Vec<f64> {
    let mut all: Vec<f64> = base.iter().chain(extra).copied().collect();
    all.sort_by(f64::total_cmp);
    all.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    all
}

fn linearisation(l: &SecondOrder) -> Linearisation {
    let b = frequency::bandwidth(l);
    Linearisation {
        wn_rad_s: l.wn,
        zeta: l.zeta,
        bandwidth_rad_s: b,
        bandwidth_hz: b / TAU,
    }
}

/// Samples a sampled sine stream settles for: the continuous stream's settling time (20/(ξωn)
/// for a linearised method, 1 s otherwise) in samples, at least 1000.
/// In f64, so that admission compares it with the limits before anything is cast.
fn sampled_settle(m: &sim::Method, ts: f64) -> f64 {
    (SineStream::for_method(m).settle / ts).ceil().max(1000.0)
}

/// Samples a sampled sine stream measures over: 8 periods, at least 2000 (in f64, as
/// [`sampled_settle`]).
fn sampled_window(f: f64, ts: f64) -> f64 {
    (8.0 / (f * ts)).ceil().max(2000.0)
}

/// The `--points` log-spaced frequencies from `--f-min` to `--f-max`.
fn log_grid(args: &FreqArgs) -> Vec<f64> {
    let n = args.points;
    (0..n)
        .map(|i| args.f_min * (args.f_max / args.f_min).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// The frequencies of a sampled update's response at `ts`: those of `base` below the
/// Nyquist frequency f_N = 1/(2·ts), the log grid's steps continued beyond `--f-max` up
/// to f_N where `--f-max` stops short of it (at most `--points` more), and f_N itself (a sampled sine stream
/// measures just below it, at the last whole number of periods its window resolves).
fn sampled_grid(base: &[f64], args: &FreqArgs, ts: f64) -> Vec<f64> {
    let nyquist = 0.5 / ts;
    // a point within rounding of f_N is f_N
    let below = nyquist * (1.0 - 1e-9);
    let mut f: Vec<f64> = base.iter().copied().filter(|f| *f < below).collect();
    if args.f_max < below {
        // the grid's own steps, or (were they to take more than --points of them) --points
        // steps evenly spread: the grid at most doubles, as admission counts
        let ratio = (args.f_max / args.f_min).powf(1.0 / (args.points - 1) as f64);
        let span = (nyquist / args.f_max).ln();
        let steps = (span / ratio.ln()).ceil().min(args.points as f64).max(1.0) as usize;
        let step = (span / steps as f64).max(ratio.ln());
        f.extend(
            (1..=steps)
                .map(|k| args.f_max * (step * k as f64).exp())
                .filter(|f| *f < below),
        );
    }
    if args.f_min < nyquist {
        f.push(nyquist);
    }
    f
}

/// The sine streams' size under the commands' limits, from the settings alone: each
/// stream's steps under `max_steps` (which bounds its grid), and all of them (every
/// method, frequency and amplitude) under `max_job_work`, before any frequency is
/// listed or any input sampled.
fn admit(s: &sim::Scenario, args: &FreqArgs) -> Result<()> {
    use sim::limits::{at_most, figure, Limits};
    let l = Limits::CLI;
    let mut problems = Vec::new();
    let (points, amplitudes) = (args.points as f64, args.amplitudes.len() as f64);
    // Every stream takes at least (min_periods + periods)·steps_per_period steps.
    let least = s.methods.iter().map(|e| {
        let st = SineStream::for_method(&e.method);
        ((st.min_periods + st.periods) * st.steps_per_period) as f64
    });
    let least: f64 = least.sum::<f64>() * amplitudes * 2.0;
    at_most(
        &mut problems,
        "(--points)",
        &format!(
            "work of the sine streams, at least {} input samples per point",
            figure(least)
        ),
        points * least,
        l.max_job_work,
        "max_job_work",
    );
    if problems.is_empty() {
        let mut work = 0.0;
        for (i, e) in s.methods.iter().enumerate() {
            let st = SineStream::for_method(&e.method);
            for k in 0..args.points {
                let f = args.f_min * (args.f_max / args.f_min).powf(k as f64 / (points - 1.0));
                let steps = st.size(&e.method, f).2;
                let at = format!("methods[{i}].method");
                let what = format!("steps of its sine stream at {} Hz", figure(f));
                at_most(&mut problems, &at, &what, steps, l.max_steps, "max_steps");
                work += steps * 2.0 * amplitudes;
            }
        }
        at_most(
            &mut problems,
            "(--points)",
            "work of the sine streams (input samples of every method, frequency and amplitude)",
            work,
            l.max_job_work,
            "max_job_work",
        );
        // sampled-data: the sine streams through the update, up to the Nyquist frequency
        if let sim::stepping::Mode::Sampled { ts, .. } = s.mode {
            for (i, e) in s.methods.iter().enumerate() {
                let settle = sampled_settle(&e.method, ts);
                for f in sampled_grid(&log_grid(args), args, ts) {
                    let steps = settle + sampled_window(f, ts);
                    let at = format!("methods[{i}].method");
                    let what = format!("samples of its sampled sine stream at {} Hz", figure(f));
                    at_most(&mut problems, &at, &what, steps, l.max_steps, "max_steps");
                    work += steps * 2.0 * amplitudes;
                }
            }
            at_most(
                &mut problems,
                "(--points)",
                "work of the sine streams, the sampled ones included",
                work,
                l.max_job_work,
                "max_job_work",
            );
        }
        problems.dedup_by(|a, b| a.path == b.path);
    }
    if problems.is_empty() {
        return Ok(());
    }
    Err(app::config::invalid(
        &args.config.display().to_string(),
        &sim::spec::Problems(problems),
    ))
}

pub fn run(args: &FreqArgs) -> Result<ExitCode> {
    let s = load_scenario(&args.config, &args.overrides.overrides, args.reference)?;
    if !(args.f_min > 0.0 && args.f_max > args.f_min && args.f_max.is_finite()) {
        bail!(
            "--f-min and --f-max: need 0 < f-min < f-max (got {} and {})",
            args.f_min,
            args.f_max
        );
    }
    if args.points < 2 {
        bail!("--points: need at least 2 (got {})", args.points);
    }
    if let Some(a) = args
        .amplitudes
        .iter()
        .find(|a| !(a.is_finite() && **a > 0.0))
    {
        bail!("--amplitudes: each must be > 0 (got {a})");
    }
    admit(&s, args)?;
    let freqs = log_grid(args);
    let sampled_ts = match s.mode {
        sim::stepping::Mode::Sampled { ts, .. } => Some(ts),
        sim::stepping::Mode::Continuous => None,
    };
    let mut methods = Vec::new();
    for entry in &s.methods {
        let m = &entry.method;
        let lin = m.linearisation();
        let dense = lin.map_or_else(
            || freqs.clone(),
            |l| merged(&freqs, &resonance(&l, args.f_min, args.f_max)),
        );
        let analytic = lin.map(|l| {
            let z: Vec<_> = dense
                .iter()
                .map(|f| frequency::analytic(&l, TAU * f))
                .collect();
            frd(None, &dense, &z, None)
        });
        let peak = analytic.as_ref().and_then(|a| {
            let i = (0..a.gain_db.len()).max_by(|&i, &j| a.gain_db[i].total_cmp(&a.gain_db[j]))?;
            Some(Peak {
                gain_db: a.gain_db[i],
                frequency_hz: a.frequency_hz[i],
            })
        });
        // Sampled-data: the update itself, up to the Nyquist frequency.
        let (mut discrete, mut sampled, mut discrete_tf) = (None, Vec::new(), None);
        if let Some(ts) = sampled_ts {
            let mut unstable = None;
            if let Some(d) = sim::discrete_response::DiscreteLinear::of(m, s.scheme, ts) {
                let fs = sampled_grid(&dense, args, ts);
                let mut f = if d.is_stable() {
                    let (fs, z) = closed_form(&fs, ts, |w| d.response(w));
                    let mut f = frd(None, &fs, &z, None);
                    f.step_s = Some(vec![ts; fs.len()]);
                    f
                } else {
                    frd(None, &[], &[], None)
                };
                if !d.is_stable() {
                    let why = format!(
                        "the sampled update ({} at Ts = {ts} s) is unstable: a pole of its z \
                         transfer function lies on or outside the unit circle, so it has no \
                         steady response to a sine (a smaller Ts or another scheme)",
                        s.scheme.name()
                    );
                    f.error = Some(why.clone());
                    unstable = Some(why);
                }
                discrete = Some(f);
                discrete_tf = Some(d.transfer_function());
            } else if let Some(filter) = m.filter() {
                // a discrete-time baseline: its closed form from its taps or matrices
                let (fs, z) =
                    closed_form(&sampled_grid(&dense, args, ts), ts, |w| filter.response(w));
                let mut f = frd(None, &fs, &z, None);
                f.step_s = Some(vec![ts; fs.len()]);
                discrete = Some(f);
            }
            let settle = sampled_settle(m, ts);
            for &a in &args.amplitudes {
                if let Some(why) = &unstable {
                    let mut f = frd(Some(a), &[], &[], None);
                    f.error = Some(why.clone());
                    sampled.push(f);
                    continue;
                }
                let points: Result<Vec<(f64, (f64, f64))>, _> = sampled_grid(&freqs, args, ts)
                    .iter()
                    .map(|f| {
                        sim::discrete_response::sampled_stream(
                            m,
                            s.scheme,
                            ts,
                            (a, *f),
                            // admitted: both under max_steps
                            (settle as usize, sampled_window(*f, ts) as usize),
                        )
                    })
                    .collect();
                sampled.push(match points {
                    Ok(p) => {
                        let fs: Vec<f64> = p.iter().map(|p| p.0).collect();
                        let z: Vec<_> = p.iter().map(|p| p.1).collect();
                        let mut f = frd(Some(a), &fs, &z, None);
                        f.step_s = Some(vec![ts; fs.len()]);
                        f
                    }
                    Err(e) => {
                        let mut f = frd(Some(a), &[], &[], None);
                        f.error = Some(e.to_string());
                        f
                    }
                });
            }
        }
        let transfer_functions = lin.map(|l| TransferFunctions {
            continuous: Tf {
                num: vec![l.wn * l.wn, 0.0],
                den: vec![1.0, 2.0 * l.zeta * l.wn, l.wn * l.wn],
            },
            discrete: discrete_tf,
            load: TF_LOAD,
        });
        let mut empirical = Vec::new();
        // a discrete-time filter has no continuous form to stream sines through
        for &a in args.amplitudes.iter().filter(|_| m.filter().is_none()) {
            let points: Result<Vec<EmpiricalPoint>, _> = freqs
                .iter()
                .map(|f| frequency::empirical(m, a, *f, SineStream::for_method(m)))
                .collect();
            empirical.push(match points {
                Ok(p) => {
                    let z: Vec<_> = p.iter().map(|p| (p.re, p.im)).collect();
                    let mut f = frd(Some(a), &freqs, &z, Some(p.iter().map(|p| p.thd).collect()));
                    f.step_s = Some(p.iter().map(|p| p.step).collect());
                    f
                }
                Err(e) => {
                    let mut f = frd(Some(a), &[], &[], None);
                    f.error = Some(e.to_string());
                    f
                }
            });
        }
        methods.push(MethodReport {
            label: entry.label.clone(),
            linearisation: lin.as_ref().map(linearisation),
            peak,
            analytic,
            empirical,
            discrete,
            sampled,
            transfer_functions,
            filter: m.filter().map(FilterReport::of),
        });
    }
    let report = Report {
        scenario: s.name.clone(),
        note: NOTE,
        methods,
    };
    ensure_dir(&args.out)?;
    let json = args.out.join("freq.json");
    write_atomic(&json, serde_json::to_string_pretty(&report)?.as_bytes())?;
    let csv = args.out.join("freq.csv");
    write_atomic(&csv, render_csv(&report).as_bytes())?;
    let [svg, png] = plot::save(&bode(&report), &args.out, "bode")?;
    for p in [&csv, &json, &svg, &png] {
        eprintln!("wrote {}", p.display());
    }
    for m in &report.methods {
        match &m.linearisation {
            Some(l) => println!(
                "{}: ωn = {:.4} rad/s, ξ = {:.5}, bandwidth {:.4} rad/s ({:.4} Hz){}",
                m.label,
                l.wn_rad_s,
                l.zeta,
                l.bandwidth_rad_s,
                l.bandwidth_hz,
                m.peak.as_ref().map_or(String::new(), |p| format!(
                    ", peak {:.2} dB at {:.4} Hz",
                    p.gain_db, p.frequency_hz
                ))
            ),
            None => match &m.filter {
                Some(f) => println!("{}: {}", m.label, f.describe()),
                None => println!("{}: no linearisation (empirical response only)", m.label),
            },
        }
        if let Some(e) = m.discrete.as_ref().and_then(|d| d.error.as_ref()) {
            println!("  {e}");
        }
        if let (Some(d), Some(a)) = (&m.discrete, &m.analytic) {
            // the update against the ODE: gain at the lowest frequency, and the largest
            // extra phase lag below Nyquist
            let lag = d
                .frequency_hz
                .iter()
                .zip(&d.phase_deg)
                .filter_map(|(f, p)| {
                    let i = a.frequency_hz.iter().position(|g| g == f)?;
                    Some((a.phase_deg[i] - p, *f))
                })
                .max_by(|x, y| x.0.total_cmp(&y.0));
            if let (Some(g0), Some((lag, f))) = (d.gain_db.first(), lag) {
                println!(
                    "  sampled update (what `sond export` writes, {} per sample): gain {:.2} dB at \
                     {} Hz where the ODE has {:.2} dB; up to {lag:.1}° more phase lag than the ODE \
                     (at {f:.4} Hz)",
                    s.scheme.name(),
                    g0,
                    d.frequency_hz[0],
                    a.gain_db[0]
                );
            }
        }
        for e in m.empirical.iter().filter_map(|e| e.error.as_ref()) {
            println!("  sine stream failed: {e}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A closed-form response `h(ω)` on the frequencies `fs` (which end at the Nyquist
/// frequency of `ts`); where it is singular at f_N (a pole on z = −1 would make the update
/// unstable, but a zero in the denominator's evaluation is not ruled out), the point
/// just below it instead.
fn closed_form(fs: &[f64], ts: f64, h: impl Fn(f64) -> (f64, f64)) -> (Vec<f64>, Vec<(f64, f64)>) {
    let nyquist = 0.5 / ts;
    fs.iter()
        .map(|&f| {
            let z = h(TAU * f);
            if f >= nyquist && !(z.0.is_finite() && z.1.is_finite()) {
                let f = nyquist * (1.0 - 1e-6);
                (f, h(TAU * f))
            } else {
                (f, z)
            }
        })
        .unzip()
}

fn render_csv(r: &Report) -> String {
    let mut out =
        "method,kind,amplitude,frequency_hz,omega_rad_s,re,im,gain_db,phase_deg,thd,step_s\n"
            .to_string();
    for m in &r.methods {
        let rows = m
            .analytic
            .iter()
            .map(|f| ("analytic", f))
            .chain(m.empirical.iter().map(|f| ("empirical", f)))
            .chain(m.discrete.iter().map(|f| ("discrete", f)))
            .chain(m.sampled.iter().map(|f| ("sampled", f)));
        for (kind, f) in rows {
            for i in 0..f.frequency_hz.len() {
                let _ = writeln!(
                    out,
                    "{},{kind},{},{},{},{},{},{},{},{},{}",
                    m.label,
                    f.amplitude.map_or(String::new(), |a| a.to_string()),
                    f.frequency_hz[i],
                    f.omega_rad_s[i],
                    f.re[i],
                    f.im[i],
                    f.gain_db[i],
                    f.phase_deg[i],
                    f.thd.as_ref().map_or(String::new(), |t| t[i].to_string()),
                    f.step_s
                        .as_ref()
                        .map_or(String::new(), |t| t[i].to_string()),
                );
            }
        }
    }
    out
}

/// One row per method: magnitude and phase of its linearisation (dashed) and of its
/// sine streams, one line per amplitude.
fn bode(r: &Report) -> Figure {
    let mut panels = Vec::new();
    for m in &r.methods {
        let mut mag = Vec::new();
        let mut phase = Vec::new();
        if let Some(a) = &m.analytic {
            mag.push(Series::dashed(
                "linearisation",
                zip(&a.frequency_hz, &a.gain_db),
            ));
            phase.push(Series::dashed(
                "linearisation",
                zip(&a.frequency_hz, &a.phase_deg),
            ));
        }
        for e in &m.empirical {
            let name = format!("sine stream, A = {}", e.amplitude.unwrap_or(0.0));
            mag.push(Series::line(name.clone(), zip(&e.frequency_hz, &e.gain_db)));
            phase.push(Series::line(name, zip(&e.frequency_hz, &e.phase_deg)));
        }
        if let Some(d) = &m.discrete {
            mag.push(Series::line(
                "sampled update (z)",
                zip(&d.frequency_hz, &d.gain_db),
            ));
            phase.push(Series::line(
                "sampled update (z)",
                zip(&d.frequency_hz, &d.phase_deg),
            ));
        }
        for e in &m.sampled {
            let name = format!("sampled stream, A = {}", e.amplitude.unwrap_or(0.0));
            mag.push(Series::line(name.clone(), zip(&e.frequency_hz, &e.gain_db)));
            phase.push(Series::line(name, zip(&e.frequency_hz, &e.phase_deg)));
        }
        // the sampled update's Nyquist frequency, a vertical line over each panel's data
        let ts = m
            .discrete
            .iter()
            .chain(&m.sampled)
            .find_map(|f| f.step_s.as_ref()?.first().copied());
        if let Some(ts) = ts {
            for lines in [&mut mag, &mut phase] {
                if let Some(marker) = nyquist_marker(lines, 0.5 / ts) {
                    lines.push(marker);
                }
            }
        }
        let title = match &m.linearisation {
            Some(l) => format!(
                "{}: ωn = {:.1} rad/s, ξ = {:.4}, bandwidth {:.1} Hz",
                m.label, l.wn_rad_s, l.zeta, l.bandwidth_hz
            ),
            None if m.filter.is_some() => format!("{}: discrete-time filter", m.label),
            None => format!("{}: no linearisation", m.label),
        };
        let mut pm = Panel::new(
            format!("{title} — magnitude"),
            "frequency [Hz]",
            "gain [dB]",
            mag,
        );
        pm.log_x = true;
        let mut pp = Panel::new(
            format!("{} — phase", m.label),
            "frequency [Hz]",
            "phase [deg]",
            phase,
        );
        pp.log_x = true;
        panels.push(pm);
        panels.push(pp);
    }
    Figure {
        title: format!(
            "{}: derivative estimate / true derivative (sine streams and linearisations)",
            r.scenario
        ),
        panels,
        columns: 2,
    }
}

/// A dashed vertical line at `f_n` spanning the y values of `lines` (none without data).
fn nyquist_marker(lines: &[Series], f_n: f64) -> Option<Series> {
    let (lo, hi) = lines
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
            (l.min(y), h.max(y))
        });
    (lo <= hi).then(|| {
        Series::dashed(
            format!("Nyquist f_N = {f_n} Hz"),
            vec![(f_n, lo), (f_n, hi)],
        )
    })
}

fn zip(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .copied()
        .zip(y.iter().copied())
        .filter(|(_, y)| y.is_finite())
        .collect()
}
