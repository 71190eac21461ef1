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
