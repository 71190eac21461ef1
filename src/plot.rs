//! Figures of stacked panels of line series, written as SVG and PNG.
//!
//! Every command that draws builds a [`Figure`] and calls [`save`]; nothing else
//! in the project talks to plotters.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use app::fsutil::{ensure_dir, temp_path, write_atomic};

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

/// Width kept right of each panel's axes for its legend.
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
        draw(fig, &root)?;
        root.present()
            .map_err(|e| anyhow!("drawing {}: {e}", svg_path.display()))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;

    let png_path = dir.join(format!("{stem}.png"));
    let tmp = temp_path(&png_path, "tmp");
    {
        let root = BitMapBackend::new(&tmp, dims).into_drawing_area();
        draw(fig, &root)?;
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

fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> Result<()>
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
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(panel, area).map_err(err)?;
    }
    Ok(())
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

/// Tick labels with enough digits to tell ticks `range/5` apart.
fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let decimals = (-(span / 5.0).log10()).ceil().clamp(0.0, 12.0) as usize;
    let sci = lo.abs().max(hi.abs()) >= 1e5 || (span < 1e-4 && lo.abs().max(hi.abs()) < 1e-3);
    move |v: &f64| {
        if sci {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pts = || p.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = if p.log_x {
        // the data's own decade span: a linear padding would reach towards 0
        let (lo, hi) = pts()
            .map(|q| q.0)
            .filter(|x| x.is_finite() && *x > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        if lo < hi {
            (lo, hi)
        } else {
            (1e-12, 1.0)
        }
    } else {
        let (a, b) = bounds(pts().map(|q| q.0));
        // no padding on a time axis
        let (lo, hi) = pts()
            .map(|q| q.0)
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        if lo < hi {
            (lo, hi)
        } else {
            (a, b)
        }
    };
    let (y0, y1) = p.y_range.unwrap_or_else(|| bounds(pts().map(|q| q.1)));
    // the legend gets its own strip right of the axes: it never covers the data
    let (area, key) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(LEGEND_W));
    let mut key_styles: Vec<(String, ShapeStyle, bool)> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| (s.name.clone(), series_style(p, i), s.dashed))
        .collect();
    if let Some((_, _, name)) = &p.shade {
        key_styles.push((name.clone(), SHADE.stroke_width(8), false));
    }
    draw_key(&key, &key_styles)?;
    let mut builder = ChartBuilder::on(&area);
    builder
        .caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(95);
    if p.log_x && p.log_y {
        // both axes on the positive data's own spans, a tenth of a decade beyond each end
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v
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
        };
        let (x0, x1) = span(&mut pts().map(|q| q.0));
        let (y0, y1) = p.y_range.unwrap_or_else(|| span(&mut pts().map(|q| q.1)));
        let mut chart = builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v: &f64| format!("{v:.1e}"))
            .y_label_formatter(&|v: &f64| format!("{v:.1e}"))
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, s) in p.series.iter().enumerate() {
            let style = series_style(p, i);
            let data: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|q| q.0 > 0.0 && q.1 > 0.0 && q.0.is_finite() && q.1.is_finite())
                .collect();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(data, 6, 4, style))?;
            } else {
                chart.draw_series(LineSeries::new(data, style))?;
            }
        }
    } else if p.log_x {
        let (x0, x1) = (x0.max(1e-12), x1.max(x0 * 10.0));
        let mut chart = builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
        chart
            .configure_mesh()
            .y_label_formatter(&tick_formatter(y0, y1))
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, s) in p.series.iter().enumerate() {
            let style = series_style(p, i);
            let data: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|q| q.0 > 0.0 && q.1.is_finite())
                .collect();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(data, 6, 4, style))?;
            } else {
                chart.draw_series(LineSeries::new(data, style))?;
            }
        }
    } else if p.log_y {
        // the positive data's own span, a tenth of a decade beyond each end
        let (lo, hi) = pts()
            .map(|q| q.1)
            .filter(|y| y.is_finite() && *y > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
                (l.min(y), h.max(y))
            });
        let (y0, y1) = match p.y_range {
            Some(r) => r,
            None if lo < hi => (lo / 1.26, hi * 1.26),
            None if lo.is_finite() => (lo / 2.0, lo * 2.0),
            None => (1e-12, 1.0),
        };
        let mut chart = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_label_formatter(&tick_formatter(x0, x1))
            .y_label_formatter(&|v: &f64| format!("{v:.1e}"))
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, s) in p.series.iter().enumerate() {
            let data: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|q| q.1.is_finite() && q.1 > 0.0)
                .collect();
            let style = series_style(p, i);
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(data, 6, 4, style))?;
            } else {
                chart.draw_series(LineSeries::new(data, style))?;
            }
        }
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
        // references (dashed: the true derivative) last, on top of the estimates, in black
        let order = p
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.dashed)
            .chain(p.series.iter().enumerate().filter(|(_, s)| s.dashed));
        for (i, s) in order {
            let style = series_style(p, i);
            // with a fixed range, each stretch inside it is its own line (plotters does not
            // clip lines to the axes): what lies beyond is left out, not joined across
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &(x, y) in &s.points {
                if y.is_finite() && (p.y_range.is_none() || (y0..=y1).contains(&y)) {
                    runs.last_mut().expect("one run at least").push((x, y));
                } else if !runs.last().is_some_and(Vec::is_empty) {
                    runs.push(Vec::new());
                }
            }
            for data in runs.into_iter().filter(|r| !r.is_empty()) {
                if s.dashed {
                    chart.draw_series(DashedLineSeries::new(data, 6, 4, style))?;
                } else {
                    chart.draw_series(LineSeries::new(data, style))?;
                }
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

/// The legend, one swatch and name a line, in its own strip.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, ShapeStyle, bool)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, (name, style, dashed)) in entries.iter().enumerate() {
        let y = 48 + 20 * k as i32;
        if *dashed {
            for x in [4, 14] {
                area.draw(&PathElement::new(vec![(x, y), (x + 6, y)], *style))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(4, y), (24, y)], *style))?;
        }
        area.draw(&Text::new(name.clone(), (30, y - 8), ("sans-serif", 14)))?;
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
}
