//! A sweep's front: the jobs no other job dominates in two figures (both minimised), the
//! scale each axis is read in (the plot's and the interpolation's), and the records'
//! reference point (the base scenario's own gains, e.g. the paper's) placed against it:
//! dominated or not, by which points, and the best of each figure the front reaches at the
//! reference's other figure, by linear interpolation between neighbours on the front in the
//! axes' scale.

use anyhow::{anyhow, Result};
use serde::Serialize;

use super::merge::SummaryJob;
use super::spec::FrontSpec;

/// A job on the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontPoint {
    /// Its index in the sweep.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Its x figure.
    pub x: f64,
    /// Its y figure.
    pub y: f64,
}

/// How an axis is read: drawn, and interpolated along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Linear.
    Linear,
    /// Logarithmic: the figures are positive and span a decade or more.
    Log,
}

impl Scale {
    /// Logarithmic where the values are all positive and span a decade or more, else linear.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Scale {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > 0.0 && hi >= 10.0 * lo {
            Scale::Log
        } else {
            Scale::Linear
        }
    }

    fn to(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log => v.ln(),
        }
    }

    fn from(self, u: f64) -> f64 {
        match self {
            Scale::Linear => u,
            Scale::Log => u.exp(),
        }
    }

    /// The word for messages: `linear` or `log`.
    pub fn word(self) -> &'static str {
        match self {
            Scale::Linear => "linear",
            Scale::Log => "log",
        }
    }
}

/// The scales of a front's two axes (chosen from the front's points).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FrontScale {
    /// The x axis's.
    pub x: Scale,
    /// The y axis's.
    pub y: Scale,
}

impl FrontScale {
    /// Each axis's scale from the front's figures on it ([`Scale::of`]), except that a
    /// linear axis of positive figures beside a logarithmic one is logarithmic too: the
    /// plot draws log-log (its log ticks read within a decade) or linear, the log-x-only
    /// layout being the Bode plots', whose ticks are for many decades.
    pub fn of(front: &[FrontPoint]) -> FrontScale {
        let xs: Vec<f64> = front.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = front.iter().map(|p| p.y).collect();
        let (x, y) = (Scale::of(xs.iter().copied()), Scale::of(ys.iter().copied()));
        let promote = |this: Scale, other: Scale, v: &[f64]| {
            if this == Scale::Linear && other == Scale::Log && v.iter().all(|&v| v > 0.0) {
                Scale::Log
            } else {
                this
            }
        };
        FrontScale {
            x: promote(x, y, &xs),
            y: promote(y, x, &ys),
        }
    }
}

/// The reference point against the front.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Standing {
    /// Some front point has both figures ≤ and one < the reference's.
    Dominated,
    /// Neither: the reference is as good as the front where it lies (or on it).
    NonDominated,
    /// The reference dominates some front points: the sweep's tunes did not reach it there.
    Dominates,
}

/// The best of one figure the front reaches at the reference's other figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Reach {
    /// Within the front's range: the value, its ratio to the reference's, and the two
    /// neighbours it lies between (the same job twice when the front passes exactly there).
    OnFront {
        /// The figure reached.
        value: f64,
        /// `value` / the reference's figure.
        ratio: f64,
        /// The neighbours on the front, by increasing x.
        between: [String; 2],
    },
    /// The reference's other figure is outside the range the front spans in it.
    BeyondTheFront {
        /// The front's range in the other figure: [least, greatest].
        span: [f64; 2],
    },
}

/// The reference point placed against the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Placement {
    /// The reference's x figure.
    pub x: f64,
    /// The reference's y figure.
    pub y: f64,
    /// Dominated, dominating, or neither.
    pub standing: Standing,
    /// The front points that dominate it, by increasing x.
    pub dominated_by: Vec<String>,
    /// The front points it dominates, by increasing x.
    pub dominates: Vec<String>,
    /// The least x the front reaches at the reference's y.
    pub best_x_at_its_y: Reach,
    /// The least y the front reaches at the reference's x.
    pub best_y_at_its_x: Reach,
}

/// The jobs no other job dominates in (x, y), both minimised, by increasing x (then index);
/// a job without both figures is refused by name, one that failed (no cost) is left out.
pub fn front(f: &FrontSpec, jobs: &[SummaryJob]) -> Result<Vec<FrontPoint>> {
    let mut pts = Vec::new();
    for j in jobs.iter().filter(|j| j.cost.is_some()) {
        let get = |k: &str| {
            j.figures.get(k).copied().ok_or_else(|| {
                anyhow!(
                    "front: job {} has no figure `{k}`; its record has {}",
                    j.name,
                    j.figures.keys().cloned().collect::<Vec<_>>().join(", ")
                )
            })
        };
        pts.push(FrontPoint {
            index: j.index,
            name: j.name.clone(),
            x: get(&f.x)?,
            y: get(&f.y)?,
        });
    }
    let mut front: Vec<FrontPoint> = pts
        .iter()
        .filter(|p| !pts.iter().any(|q| dominates(q.x, q.y, p.x, p.y)))
        .cloned()
        .collect();
    front.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.index.cmp(&b.index)));
    Ok(front)
}

/// Whether (a, b) dominates (x, y): both ≤ and one <.
fn dominates(a: f64, b: f64, x: f64, y: f64) -> bool {
    a <= x && b <= y && (a < x || b < y)
}

/// The reference (x, y) placed against `front` (non-dominated, by increasing x, so y
/// non-increasing), interpolating in `scale`.
pub fn place(front: &[FrontPoint], scale: FrontScale, x: f64, y: f64) -> Placement {
    let names = |keep: &dyn Fn(&FrontPoint) -> bool| -> Vec<String> {
        front
            .iter()
            .filter(|p| keep(p))
            .map(|p| p.name.clone())
            .collect()
    };
    let dominated_by = names(&|p| dominates(p.x, p.y, x, y));
    let dominated = names(&|p| dominates(x, y, p.x, p.y));
    let standing = match (dominated_by.is_empty(), dominated.is_empty()) {
        (false, _) => Standing::Dominated,
        (true, false) => Standing::Dominates,
        (true, true) => Standing::NonDominated,
    };
    // Along the front by increasing x, y does not increase: the least x at the reference's
    // y is read with y as the abscissa (its order reversed), the least y at its x directly.
    let by_y: Vec<(f64, f64, &str)> = front
        .iter()
        .rev()
        .map(|p| (p.y, p.x, p.name.as_str()))
        .collect();
    let by_x: Vec<(f64, f64, &str)> = front.iter().map(|p| (p.x, p.y, p.name.as_str())).collect();
    Placement {
        x,
        y,
        standing,
        dominated_by,
        dominates: dominated,
        best_x_at_its_y: reach(&by_y, scale.y, scale.x, y, x, true),
        best_y_at_its_x: reach(&by_x, scale.x, scale.y, x, y, false),
    }
}

/// The least ordinate at abscissa `at` along `pts` (by non-decreasing abscissa, ordinate
/// non-increasing), linear between neighbours in the scales `sa`, `so`; `of` is the
/// reference's own ordinate (for the ratio). `reversed`: `pts` runs against the front's
/// order, so the neighbours are named the other way round (by increasing x).
fn reach(
    pts: &[(f64, f64, &str)],
    sa: Scale,
    so: Scale,
    at: f64,
    of: f64,
    reversed: bool,
) -> Reach {
    let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
        return Reach::BeyondTheFront {
            span: [f64::NAN, f64::NAN],
        };
    };
    let on = |value: f64, a: &str, b: &str| {
        let (a, b) = if reversed { (b, a) } else { (a, b) };
        Reach::OnFront {
            value,
            ratio: value / of,
            between: [a.to_string(), b.to_string()],
        }
    };
    if at < first.0 || at > last.0 {
        return Reach::BeyondTheFront {
            span: [first.0, last.0],
        };
    }
    // the least ordinate among the points exactly at `at` (the last of them)
    if let Some(p) = pts.iter().rev().find(|p| p.0 == at) {
        return on(p.1, p.2, p.2);
    }
    let i = pts.iter().position(|p| p.0 > at).unwrap_or(pts.len() - 1);
    let (a, b) = (pts[i - 1], pts[i]);
    let t = (sa.to(at) - sa.to(a.0)) / (sa.to(b.0) - sa.to(a.0));
    let value = so.from(so.to(a.1) + t * (so.to(b.1) - so.to(a.1)));
    on(value, a.2, b.2)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use tune::Termination;

    use super::*;

    fn job(index: usize, x: f64, y: f64) -> SummaryJob {
        SummaryJob {
            index,
            name: format!("s-{index:03}"),
            overrides: BTreeMap::new(),
            record: String::new(),
            termination: Termination::Iterations,
            cost: Some(1.0),
            reference_cost: None,
            cost_ratio: None,
            figures: [("a".to_string(), x), ("b".to_string(), y)].into(),
            parameters: BTreeMap::new(),
        }
    }

    fn spec() -> FrontSpec {
        FrontSpec {
            x: "a".into(),
            y: "b".into(),
        }
    }

    #[test]
    fn the_front_is_the_non_dominated_set() {
        // 1 dominates 3 (less of both), 2 and 4 tie and stay, 0 is dominated by 1 in x alone
        let jobs = [
            job(0, 2.0, 1.0),
            job(1, 1.0, 1.0),
            job(2, 0.5, 3.0),
            job(3, 1.5, 2.0),
            job(4, 0.5, 3.0),
        ];
        let names: Vec<usize> = front(&spec(), &jobs)
            .unwrap()
            .iter()
            .map(|p| p.index)
            .collect();
        assert_eq!(names, [2, 4, 1]);
        let e = front(
            &FrontSpec {
                x: "a".into(),
                y: "zz".into(),
            },
            &jobs,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no figure `zz`"), "{e}");
    }

    /// A hand-made front: (1, 8), (2, 4), (4, 2), (8, 1).
    fn hand_made() -> Vec<FrontPoint> {
        let jobs: Vec<SummaryJob> = [(1.0, 8.0), (2.0, 4.0), (4.0, 2.0), (8.0, 1.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| job(i, x, y))
            .collect();
        front(&spec(), &jobs).unwrap()
    }

    const LINEAR: FrontScale = FrontScale {
        x: Scale::Linear,
        y: Scale::Linear,
    };

    fn on(value: f64, ratio: f64, a: usize, b: usize) -> Reach {
        Reach::OnFront {
            value,
            ratio,
            between: [format!("s-{a:03}"), format!("s-{b:03}")],
        }
    }

    #[test]
    fn a_dominated_point_is_told_by_whom_and_by_how_much() {
        let f = hand_made();
        // (5, 5): (2, 4) and (4, 2) have less of both; at y = 5 the front lies between
        // (1, 8) and (2, 4): x = 1 + (5 - 8)/(4 - 8) = 1.75; at x = 5 between (4, 2) and
        // (8, 1): y = 2 - 1/4 = 1.75
        let p = place(&f, LINEAR, 5.0, 5.0);
        assert_eq!(p.standing, Standing::Dominated);
        assert_eq!(p.dominated_by, ["s-001", "s-002"]);
        assert!(p.dominates.is_empty());
        assert_eq!(p.best_x_at_its_y, on(1.75, 1.75 / 5.0, 0, 1));
        assert_eq!(p.best_y_at_its_x, on(1.75, 1.75 / 5.0, 2, 3));
        // in log-log, the front y = 8/x is a straight line: x·y = 8 at the reference's y
        // and x (to rounding)
        let log = FrontScale {
            x: Scale::Log,
            y: Scale::Log,
        };
        let p = place(&f, log, 5.0, 5.0);
        let Reach::OnFront { value, .. } = p.best_x_at_its_y else {
            panic!("{p:?}")
        };
        assert!((value - 8.0 / 5.0).abs() < 1e-15, "{value}");
        let Reach::OnFront { value, .. } = p.best_y_at_its_x else {
            panic!("{p:?}")
        };
        assert!((value - 8.0 / 5.0).abs() < 1e-15, "{value}");
    }

    #[test]
    fn a_point_on_the_front_is_neither_dominated_nor_dominating() {
        let f = hand_made();
        // a front point itself: it reaches its own figures, ratio 1
        let p = place(&f, LINEAR, 2.0, 4.0);
        assert_eq!(p.standing, Standing::NonDominated);
        assert!(p.dominated_by.is_empty() && p.dominates.is_empty());
        assert_eq!(p.best_x_at_its_y, on(2.0, 1.0, 1, 1));
        assert_eq!(p.best_y_at_its_x, on(4.0, 1.0, 1, 1));
        // on the segment between (2, 4) and (4, 2): also non-dominated, reached exactly
        let p = place(&f, LINEAR, 3.0, 3.0);
        assert_eq!(p.standing, Standing::NonDominated);
        assert_eq!(p.best_x_at_its_y, on(3.0, 1.0, 1, 2));
        assert_eq!(p.best_y_at_its_x, on(3.0, 1.0, 1, 2));
        // below the segment (but not below any point): non-dominated, the front does worse
        let p = place(&f, LINEAR, 3.0, 2.5);
        assert_eq!(p.standing, Standing::NonDominated);
        assert_eq!(p.best_y_at_its_x, on(3.0, 3.0 / 2.5, 1, 2));
        // one that dominates a front point
        let p = place(&f, LINEAR, 1.5, 3.0);
        assert_eq!(p.standing, Standing::Dominates);
        assert_eq!(p.dominates, ["s-001"]);
    }

    #[test]
    fn a_point_beyond_the_ends_of_the_front_is_said_so() {
        let f = hand_made();
        // y = 10 is above the front's greatest y (8): no x is read there; x = 0.5 is left
        // of its least x: nor is a y
        let p = place(&f, LINEAR, 0.5, 10.0);
        assert_eq!(p.standing, Standing::NonDominated);
        assert_eq!(
            p.best_x_at_its_y,
            Reach::BeyondTheFront { span: [1.0, 8.0] }
        );
        assert_eq!(
            p.best_y_at_its_x,
            Reach::BeyondTheFront { span: [1.0, 8.0] }
        );
        // (9, 9): dominated by every point; at y = 9 beyond, at x = 9 beyond
        let p = place(&f, LINEAR, 9.0, 9.0);
        assert_eq!(p.standing, Standing::Dominated);
        assert_eq!(p.dominated_by.len(), 4);
        assert!(matches!(p.best_x_at_its_y, Reach::BeyondTheFront { .. }));
        assert!(matches!(p.best_y_at_its_x, Reach::BeyondTheFront { .. }));
        // the ends themselves are on the front
        let p = place(&f, LINEAR, 8.0, 8.0);
        assert_eq!(p.best_x_at_its_y, on(1.0, 1.0 / 8.0, 0, 0));
        assert_eq!(p.best_y_at_its_x, on(1.0, 1.0 / 8.0, 3, 3));
        // a one-point front: reached only exactly there
        let one = &f[..1];
        let p = place(one, LINEAR, 1.0, 9.0);
        assert_eq!(p.best_y_at_its_x, on(8.0, 8.0 / 9.0, 0, 0));
        assert!(matches!(p.best_x_at_its_y, Reach::BeyondTheFront { .. }));
    }

    #[test]
    fn an_axis_is_logarithmic_where_it_spans_a_decade_of_positive_figures() {
        assert_eq!(Scale::of([1.0, 10.0]), Scale::Log);
        assert_eq!(Scale::of([1.0, 9.9]), Scale::Linear);
        assert_eq!(Scale::of([0.0, 100.0]), Scale::Linear);
        assert_eq!(Scale::of([-1.0, 100.0]), Scale::Linear);
        // beside a log axis, positive figures within a decade are drawn log too
        let pts = |v: &[(f64, f64)]| -> Vec<FrontPoint> {
            v.iter()
                .enumerate()
                .map(|(i, &(x, y))| FrontPoint {
                    index: i,
                    name: String::new(),
                    x,
                    y,
                })
                .collect()
        };
        let s = FrontScale::of(&pts(&[(0.04, 400.0), (1.7, 107.0)]));
        assert_eq!((s.x, s.y), (Scale::Log, Scale::Log));
        let s = FrontScale::of(&pts(&[(0.04, 0.0), (1.7, 107.0)]));
        assert_eq!((s.x, s.y), (Scale::Log, Scale::Linear));
        let s = FrontScale::of(&pts(&[(1.0, 4.0), (2.0, 3.0)]));
        assert_eq!((s.x, s.y), (Scale::Linear, Scale::Linear));
    }
}
