//! Step-halving convergence checks: is a figure a property of the method, or of the step?

use serde::Serialize;

/// How far to refine and when to call a result converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RefinementSettings {
    /// Most halvings of the base step to try.
    pub max_halvings: u32,
    /// A level is converged when every checked index changes by at most this
    /// relative amount on halving its step.
    pub tolerance: f64,
}

/// Relative changes below this absolute size of the finer figure are measured
/// against it instead (so that an index that is exactly 0 does not divide by 0).
pub const ABS_FLOOR: f64 = 1e-12;

/// A result that can be compared across step sizes.
pub trait Checked {
    /// The named figures the convergence verdict is taken on.
    fn checked(&self) -> Vec<(&'static str, f64)>;
}

impl Checked for crate::Metrics {
    fn checked(&self) -> Vec<(&'static str, f64)> {
        self.indices().to_vec()
    }
}

/// One step size of a refinement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Level<M> {
    /// Halvings of the base step: step = base / 2^halvings.
    pub halvings: u32,
    /// Step length in s.
    pub step: f64,
    /// The result at this step.
    pub result: M,
    /// Relative change of each checked figure from this step to the next finer one
    /// (absent on the finest level).
    pub change_to_finer: Option<Vec<(&'static str, f64)>>,
}

impl<M> Level<M> {
    /// The largest relative change to the next finer level.
    pub fn max_change(&self) -> Option<f64> {
        self.change_to_finer
            .as_ref()
            .map(|c| c.iter().map(|(_, v)| *v).fold(0.0, f64::max))
    }
}

/// The outcome of a refinement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refinement<M> {
    /// The settings it ran under.
    pub settings: RefinementSettings,
    /// Every level run, coarsest (the base step) first.
    pub levels: Vec<Level<M>>,
    /// Index into `levels` of the coarsest level whose figures change by at most
    /// the tolerance on halving its step; `None` if no level did within the limit.
    pub converged_level: Option<usize>,
}

impl<M> Refinement<M> {
    /// Whether the base-step figures are converged.
    pub fn base_converged(&self) -> bool {
        self.converged_level == Some(0)
    }

    /// The base-step level.
    pub fn base(&self) -> &Level<M> {
        &self.levels[0]
    }

    /// The converged level, if any.
    pub fn converged(&self) -> Option<&Level<M>> {
        self.converged_level.map(|i| &self.levels[i])
    }
}

/// Relative change of each figure from `coarse` to `fine`.
pub fn relative_changes<M: Checked>(coarse: &M, fine: &M) -> Vec<(&'static str, f64)> {
    coarse
        .checked()
        .into_iter()
        .zip(fine.checked())
        .map(|((name, c), (_, f))| (name, (f - c).abs() / f.abs().max(ABS_FLOOR)))
        .collect()
}

/// Run `eval(halvings, step)` at `base_step`, `base_step/2`, … until a level's figures change by at
/// most the tolerance on halving, or `max_halvings` is reached.
///
/// ```
/// use sim::refine::{refine, Checked, RefinementSettings};
/// struct F(f64);
/// impl Checked for F { fn checked(&self) -> Vec<(&'static str, f64)> { vec![("f", self.0)] } }
/// // a first-order error: f(h) = 1 + h
/// let s = RefinementSettings { max_halvings: 10, tolerance: 0.01 };
/// let r = refine(s, 0.1, |_, h| Ok::<_, ()>(F(1.0 + h))).unwrap();
/// let at = r.converged().unwrap().step;
/// assert!(at <= 0.02 && at > 0.005);
/// ```
pub fn refine<M: Checked, E>(
    settings: RefinementSettings,
    base_step: f64,
    mut eval: impl FnMut(u32, f64) -> Result<M, E>,
) -> Result<Refinement<M>, E> {
    let mut levels = vec![Level {
        halvings: 0,
        step: base_step,
        result: eval(0, base_step)?,
        change_to_finer: None,
    }];
    let mut converged_level = None;
    for halvings in 1..=settings.max_halvings {
        let step = base_step / f64::powi(2.0, halvings as i32);
        let result = eval(halvings, step)?;
        let prev = levels.last_mut().expect("levels start non-empty");
        let change = relative_changes(&prev.result, &result);
        let ok = change.iter().all(|(_, v)| *v <= settings.tolerance);
        prev.change_to_finer = Some(change);
        levels.push(Level {
            halvings,
            step,
            result,
            change_to_finer: None,
        });
        if ok {
            converged_level = Some(levels.len() - 2);
            break;
        }
    }
    Ok(Refinement {
        settings,
        levels,
        converged_level,
    })
}

/// How one figure changes as the step is halved, level by level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndexTrend {
    /// The figure's name.
    pub index: &'static str,
    /// Relative change from each level to the next finer one, coarsest first.
    pub changes: Vec<f64>,
    /// Observed order `log2(Δ_k/Δ_{k+1})` of the absolute changes `Δ_k = |f_{k+1} − f_k|`
    /// of consecutive halvings; `None` where a change is below [`ABS_FLOOR`]. About 4
    /// for RK4 on a smooth problem; about 0 or negative when the changes do not shrink.
    pub orders: Vec<Option<f64>>,
}

/// What the sequence of changes says, without forcing a verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrendKind {
    /// The base step is converged.
    ConvergedAtBase,
    /// A finer step is converged.
    ConvergedFiner,
    /// Not converged, but every index still above the tolerance has an absolute change
    /// that shrinks on the last halving (observed order ≥ log2(1/[`SHRINK_RATIO`])).
    ShrinkingNotYetConverged,
    /// Not converged, and some index still above the tolerance did not change less on
    /// the last halving: no classical convergence seen (chattering, or input that finer steps
    /// resolve).
    NotShrinking,
    /// Only one level was run.
    Undetermined,
}

/// An absolute change counts as shrinking if the next is at most this fraction of it.
pub const SHRINK_RATIO: f64 = 0.75;

/// The per-index trends of a refinement.
///
/// ```
/// use sim::refine::{refine, trends, Checked, RefinementSettings};
/// struct F(f64);
/// impl Checked for F { fn checked(&self) -> Vec<(&'static str, f64)> { vec![("f", self.0)] } }
/// let s = RefinementSettings { max_halvings: 4, tolerance: 1e-9 };
/// // f(h) = 1 + h²: second order.
/// let r = refine(s, 0.1, |_, h| Ok::<_, ()>(F(1.0 + h * h))).unwrap();
/// let t = trends(&r);
/// assert!(t[0].orders.iter().all(|p| (p.unwrap() - 2.0).abs() < 1e-6));
/// ```
pub fn trends<M: Checked>(r: &Refinement<M>) -> Vec<IndexTrend> {
    let figures: Vec<Vec<(&'static str, f64)>> =
        r.levels.iter().map(|l| l.result.checked()).collect();
    let Some(first) = figures.first() else {
        return Vec::new();
    };
    first
        .iter()
        .enumerate()
        .map(|(i, (name, _))| {
            let values: Vec<f64> = figures.iter().map(|f| f[i].1).collect();
            let deltas: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            IndexTrend {
                index: name,
                changes: values
                    .windows(2)
                    .map(|w| (w[1] - w[0]).abs() / w[1].abs().max(ABS_FLOOR))
                    .collect(),
                orders: deltas
                    .windows(2)
                    .map(|d| (d[0] > ABS_FLOOR && d[1] > ABS_FLOOR).then(|| (d[0] / d[1]).log2()))
                    .collect(),
            }
        })
        .collect()
}

/// The largest relative change of any index from each level to the next finer one.
pub fn max_changes<M>(r: &Refinement<M>) -> Vec<f64> {
    r.levels.iter().filter_map(|l| l.max_change()).collect()
}

/// Classify the sequence of changes of a refinement.
pub fn trend_kind<M: Checked>(r: &Refinement<M>) -> TrendKind {
    match r.converged_level {
        Some(0) => return TrendKind::ConvergedAtBase,
        Some(_) => return TrendKind::ConvergedFiner,
        None => {}
    }
    if r.levels.len() < 3 {
        return TrendKind::Undetermined;
    }
    // Only the indices that block convergence (last relative change above the
    // tolerance) are judged, and by their absolute changes, so that an index whose
    // limit is near 0 (its relative change stays large while it converges) counts as
    // shrinking while it still moves less on each halving.
    let min_order = -SHRINK_RATIO.log2();
    let tol = r.settings.tolerance;
    let trends = trends(r);
    let mut blocking = trends
        .iter()
        .filter(|t| t.changes.last().is_some_and(|c| *c > tol));
    let shrinking = blocking.all(|t| {
        t.orders
            .last()
            .copied()
            .flatten()
            .is_none_or(|p| p >= min_order)
    });
    if shrinking {
        TrendKind::ShrinkingNotYetConverged
    } else {
        TrendKind::NotShrinking
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct F(f64);
    impl Checked for F {
        fn checked(&self) -> Vec<(&'static str, f64)> {
            vec![("f", self.0)]
        }
    }

    fn settings(max_halvings: u32) -> RefinementSettings {
        RefinementSettings {
            max_halvings,
            tolerance: 0.01,
        }
    }

    #[test]
    fn a_chattering_figure_is_reported_as_not_shrinking() {
        // Alternates by 10 % whatever the step: no classical convergence.
        let r = refine(settings(5), 0.1, |k, _| {
            Ok::<_, ()>(F(if k % 2 == 0 { 1.0 } else { 1.1 }))
        })
        .unwrap();
        assert_eq!(r.converged_level, None);
        assert_eq!(trend_kind(&r), TrendKind::NotShrinking);
        let t = trends(&r);
        assert!(t[0].orders.iter().all(|p| p.unwrap().abs() < 1e-9));
    }

    #[test]
    fn a_slow_first_order_figure_is_shrinking_but_not_converged() {
        let r = refine(settings(3), 1.0, |_, h| Ok::<_, ()>(F(1.0 + h))).unwrap();
        assert_eq!(r.converged_level, None);
        assert_eq!(trend_kind(&r), TrendKind::ShrinkingNotYetConverged);
        for p in &trends(&r)[0].orders {
            assert!((p.unwrap() - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn converged_levels_are_classified() {
        let r = refine(settings(3), 1e-4, |_, h| Ok::<_, ()>(F(1.0 + h))).unwrap();
        assert_eq!(trend_kind(&r), TrendKind::ConvergedAtBase);
        let r = refine(settings(9), 0.1, |_, h| Ok::<_, ()>(F(1.0 + h))).unwrap();
        assert_eq!(trend_kind(&r), TrendKind::ConvergedFiner);
    }
}
