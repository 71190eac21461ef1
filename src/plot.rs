//! Figures of stacked panels of line series, written as SVG and PNG.
//!
//! Every command that draws builds a [`Figure`] and calls [`save`]; nothing else
//! in the project talks to plotters.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use app::fsutil::{ensure_dir, temp_path, write_atomic};

mod clip;
mod legend;
mod ticks;

/// One line on a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y) points in order.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed (for references such as the true derivative).
    pub dashed: bool,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            dashed: false,
        }
    }

    /// A dashed line.
    pub fn dashed(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            dashed: true,
            ..Self::line(name, points)
        }
    }
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption above the axes.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Logarithmic x axis (Bode plots).
    pub log_x: bool,
    /// Logarithmic y axis (costs that span decades); with a linear x axis only.
    pub log_y: bool,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// An x interval shaded behind the data (e.g. the samples the indices cover), with a
    /// legend entry; linear x axes only.
    pub shade: Option<(f64, f64, String)>,
    /// The lines.
    pub series: Vec<Series>,
}

impl Panel {
    /// A linear panel fitted to its data.
    pub fn new(
        title: impl Into<String>,
        x_label: &str,
        y_label: &str,
        series: Vec<Series>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            log_x: false,
            log_y: false,
            y_range: None,
            shade: None,
            series,
        }
    }
}

/// A figure: a title and panels laid out in rows of `columns`.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title over all panels.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
}

const PANEL_W: u32 = 900;
const PANEL_H: u32 = 380;
const TITLE_H: u32 = 50;
/// The fill of a shaded interval: a pale grey that every line colour reads over.
const SHADE: RGBColor = RGBColor(232, 236, 242);

/// Least width kept right of each panel's axes for its legend (it widens to its longest
/// name, up to 2/5 of the panel, and wraps a name beyond that).
const LEGEND_W: u32 = 170;
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Pixel size of a figure's PNG (and of its SVG canvas).
pub fn size(fig: &Figure) -> (u32, u32) {
    let cols = fig.columns.max(1) as u32;
    let rows = (fig.panels.len() as u32).div_ceil(cols).max(1);
    (PANEL_W * cols, TITLE_H + PANEL_H * rows)
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is compiled in; a failure here is a build defect, caught by the plot tests.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Write `dir/stem.svg` and `dir/stem.png` (atomically); returns both paths.
pub fn save(fig: &Figure, dir: &Path, stem: &str) -> Result<[PathBuf; 2]> {
    register_font();
    ensure_dir(dir)?;
    let dims = size(fig);
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, dims).into_drawing_area();
        draw(fig, &root, Strokes::Polylines)?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e}", svg_path.display()))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;

    let png_path = dir.join(format!("{stem}.png"));
    let tmp = temp_path(&png_path, "tmp");
    {
        let root = BitMapBackend::new(&tmp, dims).into_drawing_area();
        draw(fig, &root, Strokes::Segments)?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e}", png_path.display()))?;
    }
    std::fs::rename(&tmp, &png_path).map_err(|e| {
        anyhow!(
            "cannot move {} to {}: {e}",
            tmp.display(),
            png_path.display()
        )
    })?;
    Ok([svg_path, png_path])
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 150, 80),
    RGBColor(230, 140, 0),
    RGBColor(120, 60, 170),
    RGBColor(0, 160, 180),
    RGBColor(150, 100, 50),
    RGBColor(90, 90, 90),
];

/// How a line reaches the backend. The bitmap backend strokes a wide polyline as one
/// polygon with unbounded mitre joins, so a sharp turn draws a long spike (out of the
/// axes, across the tick labels); there each segment is drawn on its own. The SVG keeps
/// its polylines (a viewer bounds their mitres).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Strokes {
    Polylines,
    Segments,
}

/// A panel's plotting area in pixels of the canvas: x from `.0.start` to `.0.end`, y
/// likewise.
type PixelRect = (std::ops::Range<i32>, std::ops::Range<i32>);

fn draw<DB: DrawingBackend>(
    fig: &Figure,
    root: &DrawingArea<DB, Shift>,
    strokes: Strokes,
) -> Result<Vec<PixelRect>>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("plot: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (body, _) = {
        let (title, body) = root.split_vertically(TITLE_H);
        // the title's font shrinks until it fits the width (about 0.56 em a character)
        let (w, _) = title.dim_in_pixel();
        let chars = fig.title.chars().count().max(1) as f64;
        let size = (0.94 * w as f64 / (0.56 * chars)).clamp(12.0, 26.0);
        title
            .titled(&fig.title, ("sans-serif", size))
            .map_err(err)?;
        (body, ())
    };
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    let mut rects = Vec::new();
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        rects.push(draw_panel(panel, area, strokes).map_err(err)?);
    }
    Ok(rects)
}

/// Finite data bounds, padded by 5 %, never empty.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

/// Tick labels with enough digits to tell the ticks apart: plotters puts at most 10 on an
/// axis (its default), 1, 2 or 5 × 10^k apart, so at least `range/10`.
fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let decimals = (-(span / 10.0).log10()).ceil().clamp(0.0, 12.0) as usize;
    let sci = lo.abs().max(hi.abs()) >= 1e5 || (span < 1e-4 && lo.abs().max(hi.abs()) < 1e-3);
    move |v: &f64| {
        if sci {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// A log axis's ticks over `[lo, hi]` and a formatter that labels them (with the digits
/// that tell them apart).
fn log_axis(lo: f64, hi: f64) -> (Vec<f64>, impl Fn(&f64) -> String) {
    let ticks = ticks::log_ticks(lo, hi);
    let labels = ticks::labels(&ticks);
    let pairs: Vec<(f64, String)> = ticks.iter().copied().zip(labels).collect();
    let format = move |v: &f64| {
        pairs
            .iter()
            .find(|(t, _)| t == v)
            .map_or_else(|| format!("{v:.1e}"), |(_, l)| l.clone())
    };
    (ticks, format)
}

/// The positive values' span, a tenth of a decade beyond each end (a log axis's range).
fn positive_span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|y| y.is_finite() && *y > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
            (l.min(y), h.max(y))
        });
    if lo < hi {
        (lo / 1.26, hi * 1.26)
    } else if lo.is_finite() {
        (lo / 2.0, lo * 2.0)
    } else {
        (1e-12, 1.0)
    }
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
    strokes: Strokes,
) -> Result<PixelRect, DrawingAreaErrorKind<DB::ErrorType>> {
    let pts = || p.series.iter().flat_map(|s| s.points.iter());
    let xs = || pts().map(|q| q.0);
    let ys = || pts().map(|q| q.1);
    // the data's own span: no padding on a time axis (nor on a frequency axis, where a
    // linear padding would reach towards 0)
    let (x0, x1) = if p.log_x && p.log_y {
        positive_span(xs())
    } else {
        let (lo, hi) = xs()
            .filter(|x| x.is_finite() && (!p.log_x || *x > 0.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        match (lo < hi, p.log_x) {
            (true, _) => (lo, hi),
            (false, true) => (1e-12, 1.0),
            (false, false) => bounds(xs()),
        }
    };
    let (x0, x1) = if p.log_x && !p.log_y {
        (x0.max(1e-12), x1.max(x0 * 10.0))
    } else {
        (x0, x1)
    };
    let (y0, y1) = p.y_range.unwrap_or_else(|| {
        if p.log_y {
            positive_span(ys())
        } else {
            bounds(ys())
        }
    });
    // the legend gets its own strip right of the axes: it never covers the data
    let mut key_styles: Vec<(String, ShapeStyle, bool)> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| (s.name.clone(), series_style(p, i), s.dashed))
        .collect();
    if let Some((_, _, name)) = &p.shade {
        key_styles.push((name.clone(), SHADE.stroke_width(8), false));
    }
    let names: Vec<String> = key_styles.iter().map(|k| k.0.clone()).collect();
    let font: TextStyle = ("sans-serif", KEY_FONT).into();
    let measure = |s: &str| area.estimate_text_size(s, &font).map_or(0, |(w, _)| w);
    let width = area.dim_in_pixel().0;
    let (key_w, lines) = legend::layout(&names, measure, LEGEND_W, width * 2 / 5);
    let (area, key) = area.split_horizontally(width.saturating_sub(key_w));
    draw_key(&key, &key_styles, &lines)?;
    let mut builder = ChartBuilder::on(&area);
    builder
        .caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(95);
    let ax = clip::Axis {
        lo: x0,
        hi: x1,
        log: p.log_x,
    };
    let ay = clip::Axis {
        lo: y0,
        hi: y1,
        log: p.log_y,
    };
    if p.log_x && p.log_y {
        let (ticks, y_format) = log_axis(y0, y1);
        let mut chart = builder.build_cartesian_2d(
            (x0..x1).log_scale(),
            (y0..y1).log_scale().with_key_points(ticks),
        )?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v: &f64| format!("{v:.1e}"))
            .y_label_formatter(&y_format)
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        draw_lines(&mut chart, p, ax, ay, strokes)?;
        Ok(chart.plotting_area().get_pixel_range())
    } else if p.log_x {
        let mut chart = builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
        chart
            .configure_mesh()
            .y_label_formatter(&tick_formatter(y0, y1))
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        draw_lines(&mut chart, p, ax, ay, strokes)?;
        Ok(chart.plotting_area().get_pixel_range())
    } else if p.log_y {
        let (ticks, y_format) = log_axis(y0, y1);
        let mut chart =
            builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale().with_key_points(ticks))?;
        chart
            .configure_mesh()
            .x_label_formatter(&tick_formatter(x0, x1))
            .y_label_formatter(&y_format)
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        draw_lines(&mut chart, p, ax, ay, strokes)?;
        Ok(chart.plotting_area().get_pixel_range())
    } else {
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
        if let Some((a, b, _)) = &p.shade {
            let (a, b) = (a.max(x0), b.min(x1));
            if a < b {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(a, y0), (b, y1)],
                    SHADE.filled(),
                )))?;
            }
        }
        chart
            .configure_mesh()
            .x_label_formatter(&tick_formatter(x0, x1))
            .y_label_formatter(&tick_formatter(y0, y1))
            .light_line_style(WHITE.mix(0.0))
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        draw_lines(&mut chart, p, ax, ay, strokes)?;
        Ok(chart.plotting_area().get_pixel_range())
    }
}

/// Draw `p`'s lines cut to the axes `x`, `y` (each stretch inside them its own line:
/// plotters does not clip), the references (dashed: the true derivative) last, on top of
/// the estimates.
fn draw_lines<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
    chart: &mut ChartContext<'_, DB, CT>,
    p: &Panel,
    x: clip::Axis,
    y: clip::Axis,
    strokes: Strokes,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let order = p
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.dashed)
        .chain(p.series.iter().enumerate().filter(|(_, s)| s.dashed));
    for (i, s) in order {
        let style = series_style(p, i);
        for run in clip::runs(&s.points, x, y) {
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(run, 6, 4, style))?;
            } else if strokes == Strokes::Segments {
                chart.draw_series(
                    run.windows(2)
                        .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                )?;
            } else {
                chart.draw_series(LineSeries::new(run, style))?;
            }
        }
    }
    Ok(())
}

/// The style of series `i` of `p`: a reference (dashed) in black, the others in turn.
fn series_style(p: &Panel, i: usize) -> ShapeStyle {
    let colour = if p.series[i].dashed {
        BLACK
    } else {
        COLOURS[i % COLOURS.len()]
    };
    colour.stroke_width(2)
}

/// Font size of the legend's names.
const KEY_FONT: f64 = 14.0;

/// The legend, one swatch a name and the name's `lines`, in its own strip.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, ShapeStyle, bool)],
    lines: &[Vec<String>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut y = 48;
    for ((_, style, dashed), text) in entries.iter().zip(lines) {
        if *dashed {
            for x in [4, 14] {
                area.draw(&PathElement::new(vec![(x, y), (x + 6, y)], *style))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(4, y), (24, y)], *style))?;
        }
        for line in text {
            area.draw(&Text::new(
                line.clone(),
                (legend::SWATCH_W as i32, y - 8),
                ("sans-serif", KEY_FONT),
            ))?;
            y += legend::LINE_H;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_svg_and_png_of_the_stated_size() {
        let dir = tempfile::tempdir().unwrap();
        let sine: Vec<(f64, f64)> = (0..200)
            .map(|i| (i as f64 * 0.01, (i as f64 * 0.1).sin()))
            .collect();
        let fig = Figure {
            title: "test".into(),
            columns: 1,
            panels: vec![
                Panel::new("a", "t [s]", "y", vec![Series::line("sin", sine.clone())]),
                Panel {
                    log_x: true,
                    ..Panel::new("b", "f [Hz]", "|G|", vec![Series::dashed("ref", sine)])
                },
            ],
        };
        let [svg, png] = save(&fig, dir.path(), "fig").unwrap();
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.contains("<svg") && svg_text.contains("sin"));
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        // IHDR: width and height, big-endian, at bytes 16..24
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), size(&fig));
        assert_eq!((w, h), (900, 50 + 2 * 380));
        // no temporary file is left behind
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    /// Render `fig` as the PNG is rendered, into RGB pixels; with each panel's plotting area.
    fn pixels(fig: &Figure) -> (Vec<u8>, (u32, u32), Vec<PixelRect>) {
        register_font();
        let dims = size(fig);
        let mut buf = vec![0u8; (dims.0 * dims.1 * 3) as usize];
        let rects = {
            let root = BitMapBackend::with_buffer(&mut buf, dims).into_drawing_area();
            let r = draw(fig, &root, Strokes::Segments).unwrap();
            root.present().unwrap();
            r
        };
        (buf, dims, rects)
    }

    /// The pixels of exactly `colour`, as (x, y).
    fn of_colour(buf: &[u8], (w, _): (u32, u32), colour: RGBColor) -> Vec<(i32, i32)> {
        buf.chunks(3)
            .enumerate()
            .filter(|(_, c)| c == &[colour.0, colour.1, colour.2])
            .map(|(i, _)| ((i as u32 % w) as i32, (i as u32 / w) as i32))
            .collect()
    }

    /// A 2 px line that turns sharply (a chatter between ±0.95 every sample, as REUCAOD's
    /// error does) is drawn inside its axes: no pixel of its colour lies more than the
    /// stroke's half-width outside the plotting area, with a fixed range that cuts it or
    /// one fitted to it, on a linear or a log axis.
    #[test]
    fn png_lines_stay_inside_their_axes() {
        let chatter: Vec<(f64, f64)> = (0..1500)
            .map(|i| {
                (
                    i as f64 * 1e-3,
                    if i % 2 == 0 { 0.95 } else { -0.95 } + 0.02 * (i % 7) as f64,
                )
            })
            .collect();
        let positive: Vec<(f64, f64)> = chatter.iter().map(|&(t, y)| (t, 1.0 + y)).collect();
        let fig = Figure {
            title: "chatter".into(),
            columns: 1,
            panels: vec![
                Panel::new(
                    "fitted",
                    "t [s]",
                    "e",
                    vec![Series::line("e", chatter.clone())],
                ),
                Panel {
                    y_range: Some((-0.5, 0.5)),
                    ..Panel::new(
                        "cut",
                        "t [s]",
                        "e",
                        vec![Series::line("e", chatter.clone())],
                    )
                },
                Panel {
                    log_y: true,
                    ..Panel::new("log", "t [s]", "1 + e", vec![Series::line("e", positive)])
                },
            ],
        };
        let (buf, dims, rects) = pixels(&fig);
        assert_eq!(rects.len(), 3);
        let blue = of_colour(&buf, dims, COLOURS[0]);
        assert!(
            blue.len() > 10_000,
            "the lines are drawn: {} pixels",
            blue.len()
        );
        // left of the legend strip (the swatches are blue too)
        let legend_x = rects[0].0.end + 8;
        let outside: Vec<_> = blue
            .iter()
            .filter(|(x, _)| *x < legend_x)
            .filter(|(x, y)| {
                !rects.iter().any(|(rx, ry)| {
                    (rx.start - 1..=rx.end).contains(x) && (ry.start - 1..=ry.end).contains(y)
                })
            })
            .collect();
        assert!(
            outside.is_empty(),
            "{} pixels outside, e.g. {:?}",
            outside.len(),
            &outside[..outside.len().min(5)]
        );
    }

    /// A long legend name is drawn whole: the strip widens to it (no text reaches the
    /// canvas's right edge, where the PNG would cut it), and a name too long for 2/5 of the
    /// panel wraps onto more lines.
    #[test]
    fn long_legend_names_are_not_cut_off() {
        let line: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i as f64).sqrt())).collect();
        for name in [
            "Kalman (steady state) tuned, q = 1e-3",
            "sampled stream through the discrete update of the tuned set, amplitude A = 0.001",
        ] {
            let fig = Figure {
                title: "legend".into(),
                columns: 1,
                panels: vec![Panel::new(
                    "p",
                    "t [s]",
                    "y",
                    vec![
                        Series::line("short", line.clone()),
                        Series::line(name, line.clone()),
                    ],
                )],
            };
            let (buf, (w, h), rects) = pixels(&fig);
            // the text is anti-aliased: any pixel darker than the white of the canvas in
            // the rightmost 4 columns is a glyph running off it
            let dark = (0..h)
                .flat_map(|y| (w - 4..w).map(move |x| ((y * w + x) * 3) as usize))
                .filter(|&i| buf[i..i + 3].iter().any(|c| *c < 200))
                .count();
            assert_eq!(dark, 0, "`{name}` reaches the right edge");
            // and the axes gave way to the strip no more than 2/5 of the width
            assert!(rects[0].0.end >= (w * 3 / 5) as i32 - 20, "{:?}", rects[0]);
        }
    }
}
