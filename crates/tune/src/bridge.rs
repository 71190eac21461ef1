//! The argmin `CostFunction` bridge: immutable, `Sync`, finite on every input.

use std::sync::atomic::{AtomicU64, Ordering};

use argmin::core::{CostFunction, Error, SyncAlias};
use rayon::prelude::*;

use crate::objective::Objective;
use crate::point::Point;
use crate::space::{fold, Space};

/// The cost given to a candidate whose evaluation failed (diverged, NaN, invalid
/// parameters). Finite on purpose: argmin's Nelder–Mead hangs on infinite costs
/// (argmin#600). Finite costs above it are clipped to it, so a failure is never
/// better than a success.
pub const PENALTY: f64 = 1e10;

/// How the solver's coordinates map into the unit box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coordinates {
    /// The solver keeps its candidates inside [0, 1]^d itself (PSO clamps).
    Unit,
    /// The solver moves freely; candidates are reflected into the box (Nelder–Mead).
    Reflected,
}

/// Adapts an [`Objective`] over a [`Space`] to argmin.
pub struct Bridge<'a> {
    objective: &'a dyn Objective,
    space: &'a Space,
    coords: Coordinates,
    evaluations: &'a AtomicU64,
}

impl<'a> Bridge<'a> {
    /// A bridge counting its evaluations into `evaluations`.
    pub fn new(
        objective: &'a dyn Objective,
        space: &'a Space,
        coords: Coordinates,
        evaluations: &'a AtomicU64,
    ) -> Self {
        Self {
            objective,
            space,
            coords,
            evaluations,
        }
    }

    /// Solver coordinates to unit coordinates.
    pub fn unit(&self, z: &[f64]) -> Vec<f64> {
        match self.coords {
            Coordinates::Unit => z.iter().map(|v| v.clamp(0.0, 1.0)).collect(),
            Coordinates::Reflected => z.iter().map(|v| fold(*v)).collect(),
        }
    }

    /// The finite cost of solver coordinates `z`.
    pub fn finite_cost(&self, z: &[f64]) -> f64 {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let x = self.space.to_physical(&self.unit(z));
        finite(self.objective.cost(&x))
    }

    /// The finite costs of several candidates, through the objective's batch path.
    pub fn finite_costs(&self, zs: &[&[f64]]) -> Vec<f64> {
        self.evaluations
            .fetch_add(zs.len() as u64, Ordering::Relaxed);
        let xs: Vec<Vec<f64>> = zs
            .iter()
            .map(|z| self.space.to_physical(&self.unit(z)))
            .collect();
        let refs: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
        self.objective
            .cost_many(&refs)
            .into_iter()
            .map(finite)
            .collect()
    }
}

fn finite(c: f64) -> f64 {
    if c.is_finite() {
        c.min(PENALTY)
    } else {
        PENALTY
    }
}

impl CostFunction for Bridge<'_> {
    type Param = Point;
    type Output = f64;

    fn cost(&self, z: &Point) -> Result<f64, Error> {
        Ok(self.finite_cost(z))
    }

    /// The swarm in as many contiguous chunks as the current rayon pool has threads (each
    /// chunk goes to the objective's batch path at once), spread over the pool. Every
    /// candidate's cost is computed independently of its chunk, and the results come
    /// back in order, so they do not depend on the number of threads.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Point> + SyncAlias,
        f64: argmin::core::SendAlias,
        Self: SyncAlias,
    {
        let chunk = params.len().div_ceil(rayon::current_num_threads()).max(1);
        let chunks: Vec<Vec<f64>> = params
            .par_chunks(chunk)
            .map(|chunk| {
                let zs: Vec<&[f64]> = chunk.iter().map(|p| &p.borrow()[..]).collect();
                self.finite_costs(&zs)
            })
            .collect();
        Ok(chunks.into_iter().flatten().collect())
    }
}
