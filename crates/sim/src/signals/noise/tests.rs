//! Acceptance tests of the noise models against estimates the code did not produce:
//! time-domain RMS, Welch PSD estimates (Hann window, radix-2 FFT written here),
//! closed-form band powers, and the samples themselves for the folding analysis.

use std::f64::consts::TAU;

use super::*;

/// In-place radix-2 FFT of `(re, im)`, length a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -TAU / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let (xr, xi) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
            }
        }
        len <<= 1;
    }
}

/// One-sided Welch PSD of `x` sampled at `fs`: Hann segments of `nseg`, 50 % overlap.
/// Returns the PSD at bins `k·fs/nseg`, `k = 0 … nseg/2`.
fn welch(x: &[f64], fs: f64, nseg: usize) -> Vec<f64> {
    let w: Vec<f64> = (0..nseg)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / nseg as f64).cos())
        .collect();
    let u: f64 = w.iter().map(|v| v * v).sum();
    let mut psd = vec![0.0; nseg / 2 + 1];
    let mut count = 0;
    let mut start = 0;
    while start + nseg <= x.len() {
        let mut re: Vec<f64> = (0..nseg).map(|i| x[start + i] * w[i]).collect();
        let mut im = vec![0.0; nseg];
        fft(&mut re, &mut im);
        for (k, p) in psd.iter_mut().enumerate() {
            let one_sided = if k == 0 || k == nseg / 2 { 1.0 } else { 2.0 };
            *p += one_sided * (re[k] * re[k] + im[k] * im[k]) / (fs * u);
        }
        count += 1;
        start += nseg / 2;
    }
    psd.iter_mut().for_each(|p| *p /= count as f64);
    psd
}

fn samples(s: &Source, fs: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| s.value(i as f64 / fs)).collect()
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn band(rms: Option<f64>, psd: Option<f64>) -> Noise {
    Noise::BandLimited {
        rms,
        psd,
        f_low: 50.0,
        f_high: 400.0,
        lines: 500,
    }
}

/// RMS to 2 %, the Welch PSD in the band to 3 % on average and 25 % in every bin,
/// and below 10⁻³ of the level outside it.
#[test]
fn band_limited_noise_has_the_requested_rms_and_psd() {
    let (fs, nseg) = (2048.0, 1024);
    for (noise, level) in [
        (band(Some(0.2), None), 0.04 / 350.0),
        (band(None, Some(1e-4)), 1e-4),
    ] {
        let s = noise.realise(5, 0, 100.0);
        let x = samples(&s, fs, 1 << 16);
        let want_rms = (level * 350.0f64).sqrt();
        assert!(
            (rms(&x) / want_rms - 1.0).abs() < 0.02,
            "{} vs {want_rms}",
            rms(&x)
        );
        let p = welch(&x, fs, nseg);
        let df = fs / nseg as f64;
        let inside: Vec<f64> = (0..p.len())
            .filter(|k| (60.0..390.0).contains(&(*k as f64 * df)))
            .map(|k| p[k])
            .collect();
        let mean = inside.iter().sum::<f64>() / inside.len() as f64;
        assert!(
            (mean / level - 1.0).abs() < 0.03,
            "mean PSD {mean} vs {level}"
        );
        for v in &inside {
            assert!((v / level - 1.0).abs() < 0.25, "bin PSD {v} vs {level}");
        }
        for (k, v) in p.iter().enumerate() {
            let f = k as f64 * df;
            if !(40.0..410.0).contains(&f) {
                assert!(*v < 1e-3 * level, "{f} Hz: {v} vs {level}");
            }
        }
    }
}

/// The band powers of coloured noise match the integrals of the table's power laws
/// (closed form) to 5 %.
#[test]
fn coloured_noise_follows_its_loglog_table() {
    let table = vec![[10.0, 1e-3], [100.0, 1e-5], [1000.0, 1e-5]];
    let noise = Noise::Coloured {
        psd: table.clone(),
        lines: 1000,
    };
    let s = noise.realise(9, 0, 100.0);
    let (fs, nseg) = (2048.0, 1024);
    let x = samples(&s, fs, 1 << 16);
    let p = welch(&x, fs, nseg);
    let df = fs / nseg as f64;
    // ∫ S over [a, b] for S = S0·(f/f0)^α, piece by piece
    let exact = |a: f64, b: f64| -> f64 {
        table
            .windows(2)
            .map(|w| {
                let (lo, hi) = (a.max(w[0][0]), b.min(w[1][0]));
                if lo >= hi {
                    return 0.0;
                }
                let alpha = (w[1][1] / w[0][1]).ln() / (w[1][0] / w[0][0]).ln();
                let c = w[0][1] / w[0][0].powf(alpha);
                if (alpha + 1.0).abs() < 1e-12 {
                    c * (hi / lo).ln()
                } else {
                    c * (hi.powf(alpha + 1.0) - lo.powf(alpha + 1.0)) / (alpha + 1.0)
                }
            })
            .sum()
    };
    for (a, b) in [
        (16.0, 32.0),
        (32.0, 64.0),
        (64.0, 128.0),
        (128.0, 256.0),
        (256.0, 512.0),
        (512.0, 960.0),
    ] {
        // trapezoid over the bins from a to b (both on the bin grid)
        let (ka, kb) = ((a / df).round() as usize, (b / df).round() as usize);
        let est: f64 = (ka..=kb)
            .map(|k| if k == ka || k == kb { 0.5 } else { 1.0 } * p[k] * df)
            .sum();
        let want = exact(a, b);
        assert!(
            (est / want - 1.0).abs() < 0.05,
            "[{a}, {b}] Hz: {est} vs {want}"
        );
    }
    // total power: the table's integral over its range
    let total = exact(10.0, 1000.0);
    let m = match &s {
        Source::Multisine(m) => m.rms(),
        _ => unreachable!(),
    };
    assert!((m * m / total - 1.0).abs() < 1e-3, "{} vs {total}", m * m);
}

/// Many random phases make the values close to Gaussian: the kurtosis of one
/// realisation scatters (its amplitudes are fixed, only its phases are random), so the
/// mean over 8 seeds is checked against 3 − 3/(2N), the kurtosis of N equal lines, ± 0.1.
#[test]
fn band_limited_noise_is_close_to_gaussian() {
    let mut total = 0.0;
    for seed in 0..8 {
        let s = band(Some(1.0), None).realise(seed, 0, 100.0);
        let x = samples(&s, 1024.0, 1 << 14);
        let m2 = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / x.len() as f64;
        total += m4 / (m2 * m2) / 8.0;
    }
    let want = 3.0 - 1.5 / 500.0;
    assert!((total - want).abs() < 0.1, "mean kurtosis {total}");
}

#[test]
fn the_same_seed_gives_the_same_noise_and_another_seed_another() {
    let components = [
        band(Some(0.2), None),
        Noise::Coloured {
            psd: vec![[1.0, 1.0], [100.0, 1e-4]],
            lines: 200,
        },
        Noise::Outliers {
            rate: 20.0,
            amplitude: 1.0,
            width: 1e-3,
        },
    ];
    for (i, n) in components.iter().enumerate() {
        let ts: Vec<f64> = (0..20_000).map(|j| j as f64 * 1.37e-4).collect();
        let at = |seed: u64, index: usize| -> Vec<f64> {
            let s = n.realise(seed, index, 3.0);
            ts.iter().map(|t| s.value(*t)).collect()
        };
        let a = at(42, i);
        assert_eq!(a, at(42, i), "component {i}");
        let differ = |x: &[f64]| a.iter().zip(x).filter(|(p, q)| p != q).count();
        assert!(
            differ(&at(43, i)) > 500,
            "component {i}: seeds 42 and 43 agree"
        );
        assert!(
            differ(&at(42, i + 1)) > 500,
            "component {i}: indices {i} and {} agree",
            i + 1
        );
    }
}

/// A Poisson process of rate λ and pulses of width w: about λ·T pulses, and the
/// fraction of time spent in a pulse ≈ λ·w (no overlap at λw = 0.02: 1 − e^{−λw}).
#[test]
fn outliers_have_their_rate_and_width() {
    let n = Noise::Outliers {
        rate: 20.0,
        amplitude: 3.0,
        width: 1e-3,
    };
    let s = n.realise(8, 2, 500.0);
    let x = samples(&s, 2e4, 10_000_000);
    let busy = x.iter().filter(|v| **v != 0.0).count() as f64 / x.len() as f64;
    let want = 1.0 - (-0.02f64).exp();
    // 1000 pulses: relative sd ≈ 1/√1000 ≈ 3 %
    assert!((busy / want - 1.0).abs() < 0.1, "{busy} vs {want}");
    assert!(x.iter().all(|v| [0.0, 3.0, -3.0, 6.0, -6.0].contains(v)));
}

fn tone(f: f64, phase: f64) -> (Noise, Source) {
    let n = Noise::Tone {
        amplitude: 0.1,
        frequency: f,
        phase,
    };
    let s = n.realise(0, 0, 1.0);
    (n, s)
}

fn stage_grid(h: f64) -> SampleGrid {
    SampleGrid {
        rate: 2.0 / h,
        t0: 0.0,
        nyquist: 0.5 / h,
        sampled: false,
    }
}

fn sampled(ts: f64, t0: f64) -> SampleGrid {
    SampleGrid {
        rate: 1.0 / ts,
        t0,
        nyquist: 0.5 / ts,
        sampled: true,
    }
}

#[test]
fn resolved_tone_has_no_report() {
    for f in [10.0, 249.0] {
        let (n, s) = tone(f, 0.0);
        assert!(s.aliasing(&n, 0, stage_grid(0.002)).is_none());
    }
}

#[test]
fn paper_case2_tone_vanishes_at_every_stage() {
    let (n, s) = tone(16000.0, 0.0);
    let r = s.aliasing(&n, 0, stage_grid(0.002)).unwrap();
    assert_eq!(r.nyquist, 250.0);
    assert_eq!(r.stage_rate, 1000.0);
    assert!(r.folded_frequency < 1e-6);
    assert!(r.seen.starts_with("zero at every stage time"), "{}", r.seen);
    for j in 0..2001 {
        assert!(s.value(j as f64 * 0.001).abs() < 1e-9);
    }
}

/// At h = 6.25e-5 s the RK4 stage grid is 32 kHz: 16 kHz is its Nyquist frequency, and
/// sin(2π·16000·j/32000) = sin(πj) = 0 at every stage time.
#[test]
fn a_sine_at_the_grids_nyquist_with_zero_phase_is_zero_at_every_stage() {
    let (n, s) = tone(16000.0, 0.0);
    let r = s.aliasing(&n, 0, stage_grid(6.25e-5)).unwrap();
    assert_eq!(r.stage_rate, 32000.0);
    assert!(r.seen.starts_with("zero at every stage time"), "{}", r.seen);
    for j in 0..64_000 {
        assert!(s.value(j as f64 / 32000.0).abs() < 1e-9);
    }
    // with a phase, it alternates ±A·sin φ
    let (n, s) = tone(16000.0, 1.0);
    let r = s.aliasing(&n, 0, stage_grid(6.25e-5)).unwrap();
    assert!(r.seen.contains("alternating"), "{}", r.seen);
    let level = 0.1 * 1.0f64.sin();
    for j in 0..100 {
        let v = s.value(j as f64 / 32000.0);
        let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
        assert!((v - sign * level).abs() < 1e-9, "{j}: {v}");
    }
}

#[test]
fn off_grid_tone_folds() {
    let (n, s) = tone(1300.0, 0.0);
    let r = s.aliasing(&n, 0, stage_grid(0.002)).unwrap();
    assert!((r.folded_frequency - 300.0).abs() < 1e-9);
    let (n, s) = tone(16000.0, 1.0);
    let r = s.aliasing(&n, 0, stage_grid(0.002)).unwrap();
    assert!(r.seen.contains("constant"), "{}", r.seen);
}

/// In sampled-data mode the folded frequency is the one the samples show: the peak of
/// their spectrum, and for a tone at a multiple of the sample rate the constant
/// A·sin(2πf·t0 + φ).
#[test]
fn sampled_folding_is_what_the_samples_show() {
    let ts = 1.0 / 512.0;
    for f in [1234.0, 700.0, 3000.5] {
        let (n, s) = tone(f, 0.3);
        let r = s.aliasing(&n, 0, sampled(ts, 0.0)).unwrap();
        let x: Vec<f64> = (0..4096).map(|k| s.value(k as f64 * ts)).collect();
        let mut re = x.clone();
        let mut im = vec![0.0; x.len()];
        fft(&mut re, &mut im);
        let peak = (0..=2048)
            .max_by(|a, b| (re[*a].hypot(im[*a])).total_cmp(&re[*b].hypot(im[*b])))
            .unwrap();
        let df = 512.0 / 4096.0;
        assert!(
            (peak as f64 * df - r.folded_frequency).abs() <= df,
            "{f} Hz: peak at {} Hz, folded {}",
            peak as f64 * df,
            r.folded_frequency
        );
    }
    let t0 = 0.37e-3;
    let (n, s) = tone(16000.0, 0.0);
    let r = s.aliasing(&n, 0, sampled(0.002, t0)).unwrap();
    assert!(r.sampled && r.seen.contains("constant"), "{}", r.seen);
    let want = s.value(t0);
    for k in 0..1000 {
        assert!((s.value(t0 + k as f64 * 0.002) - want).abs() < 1e-9);
    }
    assert!(
        r.seen.contains(&format!("{want:.6}")),
        "{} vs {want}",
        r.seen
    );
}

/// A band across the Nyquist frequency of the sampling: only the lines above it are
/// reported, folded into [rate − top, rate/2].
#[test]
fn multisine_lines_above_nyquist_fold_into_the_mirror_band() {
    let n = Noise::BandLimited {
        rms: Some(1.0),
        psd: None,
        f_low: 200.0,
        f_high: 300.0,
        lines: 100,
    };
    let s = n.realise(1, 0, 1.0);
    let r = s.aliasing(&n, 0, sampled(0.002, 0.0)).unwrap();
    assert!(
        (r.folded_range[0] - 200.5).abs() < 1e-9,
        "{:?}",
        r.folded_range
    );
    assert!(
        (r.folded_range[1] - 249.5).abs() < 1e-9,
        "{:?}",
        r.folded_range
    );
    assert!(
        r.seen.starts_with("50 of its 100 lines (50.0 %"),
        "{}",
        r.seen
    );
}
