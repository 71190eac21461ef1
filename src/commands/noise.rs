//! `sond noise`: what a measured noise record is, and the scenario components that model it.

use std::fmt::Write as _;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context, Result};
use serde_json::json;
use sim::noise_analysis::{fit, NoiseAnalysis, NoiseFitSettings, WelchSettings};
use sim::record::{parse_csv, RecordLimits};

use super::text_table::{self, left, right};
use crate::cli::NoiseArgs;
use crate::plot::{self, Figure, Panel, Series};
use app::fsutil::{ensure_dir, write_atomic};

/// Read a record from `path` (streamed line by line, its size bounded by `limits`).
pub fn read_record(
    path: &Path,
    rate: Option<f64>,
    limits: RecordLimits,
) -> Result<sim::record::Record> {
    let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    parse_csv(BufReader::new(file), rate, limits).map_err(|e| anyhow!("{}: {e}", path.display()))
}

pub fn run(args: &NoiseArgs) -> Result<ExitCode> {
    let name = args.record.display().to_string();
    if let Some(r) = args.rate {
        if !(r.is_finite() && r > 0.0) {
            bail!("--rate: {r} must be a number > 0 (Hz)");
        }
    }
    let record = read_record(&args.record, args.rate, RecordLimits::default())?;
    let (column, x) = match &args.column {
        Some(c) => (c.as_str(), record.column(c)),
        None => match record.only_data_column() {
            Ok((c, x)) => (c, Ok(x)),
            Err(e) => return Err(anyhow!("{name}: {e}; choose it with --column")),
        },
    };
    let x = x.map_err(|e| anyhow!("{name}: {e}"))?;
    let defaults = NoiseFitSettings::default_for(x.len());
    let settings = NoiseFitSettings {
        welch: WelchSettings {
            segment: args.segment.unwrap_or(defaults.welch.segment),
            overlap: args.overlap,
        },
        tone_threshold: args.tone_threshold,
        psd_points: args.points,
        ..defaults
    };
    let problems = settings.problems(x.len());
    if !problems.is_empty() {
        let list: Vec<String> = problems
            .iter()
            .map(|(field, msg)| format!("  - --{}: {msg}", flag(field)))
            .collect();
        bail!(
            "{name}: cannot analyse column `{column}` ({} samples):\n{}",
            x.len(),
            list.join("\n")
        );
    }
    let a = fit(x, record.rate, settings);

    let stem = args
        .record
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("record");
    ensure_dir(&args.out)?;
    let fragment = args.out.join(format!("{stem}.noise.json"));
    write_atomic(
        &fragment,
        serde_json::to_string_pretty(&fragment_of(&a))?.as_bytes(),
    )?;
    let [svg, png] = plot::save(
        &figure(&a, &name, column),
        &args.out,
        &format!("{stem}.psd"),
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&a)?);
    } else {
        print!("{}", report(&a, &name, column));
    }
    eprintln!(
        "wrote {} (the fitted components: a scenario takes its \"noise\" and \"quantisation\" as they are)",
        fragment.display()
    );
    eprintln!("wrote {} and {}", svg.display(), png.display());
    Ok(ExitCode::SUCCESS)
}

/// The command-line flag of a settings field.
fn flag(field: &str) -> &str {
    match field {
        "psd_points" => "points",
        "tone_threshold" => "tone-threshold",
        f => f,
    }
}

/// The scenario fields the model sets: `noise` and, if a quantiser was found, `quantisation`.
pub fn fragment_of(a: &NoiseAnalysis) -> serde_json::Value {
    let mut v = json!({ "noise": a.model });
    if let Some(q) = a.quantisation {
        v["quantisation"] = json!({ "step": q });
    }
    v
}

fn report(a: &NoiseAnalysis, name: &str, column: &str) -> String {
    let p = &a.psd;
    let s = &a.settings;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "noise of {name}, column `{column}`: {} samples at {} Hz ({:.4} s)",
        a.samples,
        a.rate,
        a.samples as f64 / a.rate
    );
    let _ = writeln!(
        out,
        "  mean {:.6e}, RMS about the mean {:.6e}",
        a.mean, a.rms
    );
    let _ = writeln!(
        out,
        "  Welch PSD: periodic Hann window, segment {} samples ({:.4} s, bins of {:.4} Hz, \
         equivalent noise bandwidth {:.2} bins), overlap {} %, {} segments averaged, each detrended",
        s.welch.segment,
        s.welch.segment as f64 / a.rate,
        p.bin_width,
        p.enbw_bins,
        s.welch.overlap * 100.0,
        p.segments
    );
    match a.quantisation {
        Some(q) => {
            let _ = writeln!(
                out,
                "  quantisation: step {q:.6e} (the values lie on its lattice; RMS {:.1} steps)",
                a.rms / q
            );
        }
        None => {
            let _ = writeln!(
                out,
                "  quantisation: none found (the values lie on no lattice)"
            );
        }
    }
    if a.tones.is_empty() {
        let _ = writeln!(
            out,
            "  tones: none stands {}× above the background",
            s.tone_threshold
        );
    } else {
        let _ = writeln!(
            out,
            "  tones ({} above {}× the background):",
            a.tones.len(),
            s.tone_threshold
        );
        for t in &a.tones {
            let _ = writeln!(
                out,
                "    {:>10.4} Hz  amplitude {:.6e}  ({:.1} dB over the background)",
                t.frequency,
                t.amplitude,
                10.0 * t.prominence.log10()
            );
        }
    }
    if let Some(sim::noise::Noise::Coloured { psd, lines }) = a.model.first() {
        let _ = writeln!(
            out,
            "  fitted model: coloured PSD table of {} points on {:.4}–{:.4} Hz ({lines} lines), {} tone(s){}",
            psd.len(),
            psd[0][0],
            psd[psd.len() - 1][0],
            a.tones.len(),
            a.quantisation
                .map_or(String::new(), |q| format!(", quantisation step {q:.6e}"))
        );
    }
    let _ = writeln!(
        out,
        "  band powers, record against model (tolerance {} %):",
        s.band_tolerance * 100.0
    );
    if let Some(first) = a.bands.first() {
        let _ = writeln!(
            out,
            "    (octaves from {:.3} Hz: below it a band holds fewer than 32 bins, too few to check)",
            first.f_low
        );
    }
    let cols = [
        right(4).at_least(22),
        right(2).at_least(13),
        right(2).at_least(13),
        right(2).at_least(7),
        left(2),
    ];
    let mut grid = vec![["band [Hz]", "record", "model", "ratio", ""]
        .map(String::from)
        .to_vec()];
    for b in &a.bands {
        grid.push(vec![
            format!("{:>10.3} – {:>9.3}", b.f_low, b.f_high),
            format!("{:.6e}", b.record),
            format!("{:.6e}", b.model),
            format!("{:.4}", b.model / b.record),
            if b.ok { "ok" } else { "NO" }.into(),
        ]);
    }
    out.push_str(&text_table::render(&cols, &grid));
    let _ = writeln!(
        out,
        "  the model matches the record in every band: {}",
        if a.model_matches() {
            "yes"
        } else {
            "NO (see the bands marked NO; a finer table, --points, or another --segment may help)"
        }
    );
    for n in &a.notes {
        let _ = writeln!(out, "  note: {n}");
    }
    out
}

fn figure(a: &NoiseAnalysis, name: &str, column: &str) -> Figure {
    let db = |v: f64| 10.0 * v.max(f64::MIN_POSITIVE).log10();
    let bins = || (1..a.psd.frequency.len()).map(|k| (k, a.psd.frequency[k]));
    let record: Vec<(f64, f64)> = bins().map(|(k, f)| (f, db(a.psd.density[k]))).collect();
    let background: Vec<(f64, f64)> = bins().map(|(k, f)| (f, db(a.background[k]))).collect();
    // the model where its coloured table is defined (outside it only the quantiser is left)
    let span = match a.model.first() {
        Some(sim::noise::Noise::Coloured { psd, .. }) => (psd[0][0], psd[psd.len() - 1][0]),
        _ => (0.0, 0.0),
    };
    let model: Vec<(f64, f64)> = bins()
        .filter(|(_, f)| *f >= span.0 && *f <= span.1)
        .map(|(_, f)| (f, db(a.model_density(f))))
        .collect();
    let tones = a
        .tones
        .iter()
        .map(|t| format!("{:.2} Hz", t.frequency))
        .collect::<Vec<_>>()
        .join(", ");
    let mut panel = Panel::new(
        format!(
            "Welch PSD (segment {}, {} averaged) and the fitted model{}",
            a.settings.welch.segment,
            a.psd.segments,
            if tones.is_empty() {
                String::new()
            } else {
                format!("; tones at {tones}")
            }
        ),
        "frequency [Hz]",
        "PSD [dB re 1 unit²/Hz]",
        vec![
            Series::line("record", record),
            Series::line("background (running median)", background),
            Series::dashed("model: coloured table + quantiser", model),
        ],
    );
    panel.log_x = true;
    Figure {
        title: format!("noise of {name}, column `{column}`"),
        panels: vec![panel],
        columns: 1,
    }
}
