//! Lines cut to a panel's axes: plotters draws whatever it is given, wherever it lands.

/// One axis of a panel: its range and whether it is logarithmic.
#[derive(Debug, Clone, Copy)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl Axis {
    /// Where `v` lies on the axis's straight scale (log10 on a log axis); `None` for a
    /// value the axis cannot show (not finite, or not positive on a log axis).
    fn place_of(self, v: f64) -> Option<f64> {
        match self.log {
            _ if !v.is_finite() => None,
            true if v > 0.0 => Some(v.log10()),
            true => None,
            false => Some(v),
        }
    }

    fn value_at(self, u: f64) -> f64 {
        if self.log {
            10f64.powf(u)
        } else {
            u
        }
    }

    fn scale_range(self) -> (f64, f64) {
        if self.log {
            (self.lo.log10(), self.hi.log10())
        } else {
            (self.lo, self.hi)
        }
    }
}

/// The segment `a`–`b` cut to the box `[x0, x1] × [y0, y1]` (Liang–Barsky); `None` if
/// none of it lies inside.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// The stretches of the line through `points` that lie inside the axes, each its own
/// polyline: a segment leaving the axes is cut at their edge, a point the axes cannot
/// show (NaN, ∞, ≤ 0 on a log axis) breaks the line. The cut is made on the axes' own
/// scales, so that a cut segment stays straight on screen.
pub fn runs(points: &[(f64, f64)], x: Axis, y: Axis) -> Vec<Vec<(f64, f64)>> {
    let (bx, by) = (x.scale_range(), y.scale_range());
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    // the last point's place on the scales and itself, and whether the current run ends there
    let mut prev: Option<((f64, f64), (f64, f64))> = None;
    let mut open = false;
    for &point in points {
        let here = x
            .place_of(point.0)
            .zip(y.place_of(point.1))
            .map(|q| (q, point));
        if let (Some((a, pa)), Some((b, pb))) = (prev, here) {
            match clip_segment(a, b, bx, by) {
                Some((s, e)) => {
                    // an end not cut is the data's own point (no round trip through log10)
                    let back = |q: (f64, f64)| match q {
                        _ if q == a => pa,
                        _ if q == b => pb,
                        _ => (x.value_at(q.0), y.value_at(q.1)),
                    };
                    if !(open && s == a) {
                        out.push(vec![back(s)]);
                    }
                    out.last_mut().expect("a run was opened").push(back(e));
                    open = e == b;
                }
                None => open = false,
            }
        } else {
            open = false;
        }
        prev = here;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIN: Axis = Axis {
        lo: -1.0,
        hi: 1.0,
        log: false,
    };

    #[test]
    fn a_line_inside_is_one_run_of_its_own_points() {
        let pts = vec![(0.0, 0.0), (0.5, 0.5), (1.0, -0.5)];
        let r = runs(&pts, LIN, LIN);
        assert_eq!(r, vec![pts]);
    }

    #[test]
    fn a_segment_leaving_the_axes_is_cut_at_their_edge() {
        // from (0, 0) to (0.5, 3): it leaves y = 1 at x = 1/6, and comes back at x = 5/6
        let pts = vec![(0.0, 0.0), (0.5, 3.0), (1.0, 0.0)];
        let r = runs(&pts, LIN, LIN);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0][0], (0.0, 0.0));
        assert!((r[0][1].0 - 1.0 / 6.0).abs() < 1e-15 && r[0][1].1 == 1.0);
        assert!((r[1][0].0 - 5.0 / 6.0).abs() < 1e-15 && r[1][0].1 == 1.0);
        assert_eq!(r[1][1], (1.0, 0.0));
        // a segment wholly outside draws nothing
        assert!(runs(&[(0.0, 2.0), (1.0, 3.0)], LIN, LIN).is_empty());
    }

    #[test]
    fn a_point_the_axes_cannot_show_breaks_the_line() {
        let pts = [(0.0, 0.1), (0.2, f64::NAN), (0.4, 0.2), (0.6, 0.3)];
        assert_eq!(runs(&pts, LIN, LIN), vec![vec![(0.4, 0.2), (0.6, 0.3)]]);
        let log = Axis {
            lo: 1e-3,
            hi: 1.0,
            log: true,
        };
        let pts = [(0.0, 0.1), (0.2, 0.0), (0.4, 0.2), (0.6, 0.3)];
        assert_eq!(runs(&pts, LIN, log), vec![vec![(0.4, 0.2), (0.6, 0.3)]]);
    }

    #[test]
    fn on_a_log_axis_the_cut_is_straight_on_the_log_scale() {
        let log = Axis {
            lo: 1.0,
            hi: 100.0,
            log: true,
        };
        // from 1 to 10⁴ in y over x ∈ [0, 1]: the line leaves y = 100 halfway on the log
        // scale (x = 0.5), not where a linear interpolation would put it (x ≈ 0.0099)
        let r = runs(&[(0.0, 1.0), (1.0, 1e4)], LIN, log);
        assert_eq!(r.len(), 1);
        let (x, y) = r[0][1];
        assert!((x - 0.5).abs() < 1e-12, "{x}");
        assert!((y - 100.0).abs() < 1e-9, "{y}");
    }
}
