//! Local sensitivity of every index at a parameter point: is the point stationary, which
//! parameter combinations does the index see, which are ridges (not identifiable)?
//!
//! In log coordinates `s_i = ln x_i` (a parameter's relative change), for each index f:
//!
//! ```text
//! g_i  = ∂ln f/∂s_i                     (normalised sensitivity: % change of f per % of x_i)
//! H_ij = (1/f)·∂²f/∂s_i∂s_j              (normalised curvature)
//! ```
//!
//! by central differences with relative step δ (`x_i·e^{±δ}`; the mixed terms by the
//! four-point formula), δ halved from 1e-2 until the gradient settles (below; or δ =
//! 1.25e-3 is reached, which is then said). The eigen-directions of H
//! say which combinations of ln x the index sees (large |λ|) and which it does not (|λ|
//! below 1e-4 of the largest, what the differences resolve: a ridge, e.g. the SOND's a, b, c,
//! which enter only through b/(1−a) and (1−a)/c). A point is stationary for an index where
//! every |g_i| ≤ 1e-2. The step counts as converged when halving it changes no gradient entry
//! by more than 1 % of the largest entry or of 1e-2, whichever is larger.

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;
use serde::Serialize;

use crate::objective::Objective;

/// What one index does near the point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndexSensitivity {
    /// The index (`cost` for the objective's weighted cost).
    pub index: String,
    /// Its value at the point.
    pub value: f64,
    /// `∂ln f/∂ln x_i`, in the parameters' order.
    pub gradient: Vec<f64>,
    /// `(1/f)·∂²f/∂ln x_i∂ln x_j`, row-major.
    pub hessian: Vec<Vec<f64>>,
    /// Eigenvalues of the Hessian, largest |λ| first, each with its unit direction.
    pub directions: Vec<Direction>,
    /// Whether every |g_i| ≤ [`STATIONARY`].
    pub stationary: bool,
    /// The relative step the figures are at, and whether halving it changed the gradient by
    /// at most 1 % of its largest entry.
    pub step: f64,
    /// Whether the step converged (see `step`).
    pub step_converged: bool,
}

/// One eigen-direction of the normalised Hessian.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    /// The eigenvalue.
    pub eigenvalue: f64,
    /// The unit eigenvector over the parameters' ln x.
    pub vector: Vec<f64>,
    /// |λ| below [`RIDGE`] of the largest: the index does not see this combination.
    pub ridge: bool,
}

/// The largest |∂ln f/∂ln x_i| at which a point counts as stationary for an index.
pub const STATIONARY: f64 = 1e-2;

/// The |λ| relative to the largest below which a direction is a ridge: below what central
/// differences at these steps resolve (their truncation is O(δ²) ≈ 1e-5 of the curvature).
pub const RIDGE: f64 = 1e-4;

/// Relative steps tried, coarse to fine.
const STEPS: [f64; 4] = [1e-2, 5e-3, 2.5e-3, 1.25e-3];

/// The indices' values at `x`: the cost and every term of the breakdown, or why not.
fn indices<O: Objective + ?Sized>(o: &O, x: &[f64]) -> Result<Vec<(String, f64)>, String> {
    let e = o.evaluate(x);
    if let Some(f) = e.failure {
        return Err(f);
    }
    let mut v = vec![("cost".to_string(), e.cost)];
    v.extend(e.breakdown);
    Ok(v)
}

/// The sensitivity of every index of `objective` at `x` (no coordinate may be 0).
#[allow(clippy::needless_range_loop)] // the stencil's index arithmetic reads better by index
pub fn sensitivity<O: Objective + ?Sized>(
    objective: &O,
    x: &[f64],
) -> Result<Vec<IndexSensitivity>, String> {
    if let Some(i) = x.iter().position(|v| *v == 0.0 || !v.is_finite()) {
        return Err(format!(
            "parameter {} is {}: a relative step needs a finite value ≠ 0",
            i + 1,
            x[i]
        ));
    }
    let n = x.len();
    let at = |steps: &[(usize, f64)]| {
        let mut y = x.to_vec();
        for &(i, d) in steps {
            y[i] *= d.exp();
        }
        y
    };
    let center = indices(objective, x)?;
    let names: Vec<String> = center.iter().map(|(n, _)| n.clone()).collect();
    let f0: Vec<f64> = center.iter().map(|(_, v)| *v).collect();
    if let Some((name, v)) = center.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(format!(
            "index {name} = {v} at the point: a normalised sensitivity needs it finite and > 0"
        ));
    }
    // every point of one step's stencil: ±δ on each axis, and the four corners of each pair
    let stencil = |d: f64| {
        let mut pts: Vec<Vec<(usize, f64)>> = Vec::new();
        for i in 0..n {
            pts.push(vec![(i, d)]);
            pts.push(vec![(i, -d)]);
        }
        for i in 0..n {
            for j in i + 1..n {
                for (a, b) in [(d, d), (d, -d), (-d, d), (-d, -d)] {
                    pts.push(vec![(i, a), (j, b)]);
                }
            }
        }
        pts
    };
    let evaluate = |d: f64| -> Result<Vec<Vec<f64>>, String> {
        stencil(d)
            .par_iter()
            .map(|s| {
                let v = indices(objective, &at(s))?;
                if v.len() != f0.len() {
                    return Err("the breakdown changed its terms between points".into());
                }
                Ok(v.into_iter().map(|(_, v)| v).collect())
            })
            .collect()
    };
    // per step: (gradient[k][i], hessian[k][i][j]) of every index k
    type Figures = (Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>);
    let figures = |d: f64| -> Result<Figures, String> {
        let v = evaluate(d)?;
        let k_all = f0.len();
        let mut g = vec![vec![0.0; n]; k_all];
        let mut h = vec![vec![vec![0.0; n]; n]; k_all];
        for k in 0..k_all {
            for i in 0..n {
                let (p, m) = (v[2 * i][k], v[2 * i + 1][k]);
                g[k][i] = (p.ln() - m.ln()) / (2.0 * d);
                h[k][i][i] = (p - 2.0 * f0[k] + m) / (d * d * f0[k]);
            }
            let mut at_pair = 2 * n;
            for i in 0..n {
                for j in i + 1..n {
                    let c = &v[at_pair..at_pair + 4];
                    let hij = (c[0][k] - c[1][k] - c[2][k] + c[3][k]) / (4.0 * d * d * f0[k]);
                    h[k][i][j] = hij;
                    h[k][j][i] = hij;
                    at_pair += 4;
                }
            }
        }
        Ok((g, h))
    };
    let mut previous = figures(STEPS[0])?;
    let mut chosen = (STEPS[0], previous.clone(), vec![false; f0.len()]);
    for &d in &STEPS[1..] {
        let now = figures(d)?;
        let converged: Vec<bool> = (0..f0.len())
            .map(|k| {
                // changes far below the stationarity threshold do not matter
                let big = now.0[k].iter().fold(STATIONARY, |m, v| m.max(v.abs()));
                now.0[k]
                    .iter()
                    .zip(&previous.0[k])
                    .all(|(a, b)| (a - b).abs() <= 1e-2 * big)
            })
            .collect();
        let all = converged.iter().all(|c| *c);
        chosen = (d, now.clone(), converged);
        if all {
            break;
        }
        previous = now;
    }
    let (step, (g, h), converged) = chosen;
    Ok((0..f0.len())
        .map(|k| {
            let m = DMatrix::from_fn(n, n, |i, j| h[k][i][j]);
            let eig = SymmetricEigen::new(m);
            let mut dirs: Vec<(f64, Vec<f64>)> = (0..n)
                .map(|c| {
                    let mut v: Vec<f64> = eig.eigenvectors.column(c).iter().copied().collect();
                    // sign: the largest component positive, for a stable report
                    let big =
                        v.iter()
                            .copied()
                            .fold(0.0_f64, |a, b| if b.abs() > a.abs() { b } else { a });
                    if big < 0.0 {
                        v.iter_mut().for_each(|e| *e = -*e);
                    }
                    (eig.eigenvalues[c], v)
                })
                .collect();
            dirs.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
            let top = dirs.first().map_or(0.0, |d| d.0.abs());
            IndexSensitivity {
                index: names[k].clone(),
                value: f0[k],
                stationary: g[k].iter().all(|v| v.abs() <= STATIONARY),
                gradient: g[k].clone(),
                hessian: h[k].clone(),
                // a step that did not settle gives curvatures of the index's kinks, not of a
                // smooth surface: no direction is called a ridge then
                directions: dirs
                    .into_iter()
                    .map(|(e, v)| Direction {
                        eigenvalue: e,
                        ridge: converged[k] && e.abs() <= RIDGE * top,
                        vector: v,
                    })
                    .collect(),
                step,
                step_converged: converged[k],
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::Evaluation;

    /// f(x, y, z) = (x·y − 2)² + 1 + (z − 3)²·0.5: at x = 1, y = 2, z = 3 stationary; the
    /// direction ln x − ln y is a ridge (only x·y enters); the closed forms of g and H in
    /// log coordinates are matched.
    struct Ridge;
    impl Objective for Ridge {
        fn cost(&self, x: &[f64]) -> f64 {
            (x[0] * x[1] - 2.0).powi(2) + 1.0 + 0.5 * (x[2] - 3.0).powi(2)
        }
        fn evaluate(&self, x: &[f64]) -> Evaluation {
            let c = self.cost(x);
            Evaluation {
                cost: c,
                breakdown: vec![("twice".into(), 2.0 * c)],
                failure: None,
            }
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn a_product_of_parameters_is_a_ridge_and_the_figures_are_the_closed_forms() {
        let s = sensitivity(&Ridge, &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(s.len(), 2);
        let c = &s[0];
        assert!(c.stationary && c.step_converged, "{c:?}");
        // H in ln coordinates at the optimum (f = 1): with p = xy = e^{ln x + ln y},
        // ∂²f/∂(ln x)² = 2p² + 2(p − 2)p = 8, the same for ∂ln x∂ln y and (ln y)²; and
        // ∂²/∂(ln z)² of 0.5(z − 3)² is z² + (z − 3)z = 9 at z = 3
        let want = [[8.0, 8.0, 0.0], [8.0, 8.0, 0.0], [0.0, 0.0, 9.0]];
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (c.hessian[i][j] - want[i][j]).abs() < 1e-3 * 9.0,
                    "H[{i}][{j}] = {} vs {}",
                    c.hessian[i][j],
                    want[i][j]
                );
            }
        }
        let ridge: Vec<&Direction> = c.directions.iter().filter(|d| d.ridge).collect();
        assert_eq!(ridge.len(), 1, "{:?}", c.directions);
        let v = &ridge[0].vector;
        assert!((v[0] + v[1]).abs() < 1e-6 && v[2].abs() < 1e-6, "{v:?}");
        // off the optimum: g = ∂ln f/∂ln z = z·(z − 3)/f at z = 4, f = 1.5
        let s = sensitivity(&Ridge, &[1.0, 2.0, 4.0]).unwrap();
        assert!(!s[0].stationary);
        // to the truncation of the step that settled (δ² ≈ 2.5e-5 of the third derivative)
        assert!(
            (s[0].gradient[2] - 4.0 / 1.5).abs() < 1e-3 * 4.0 / 1.5,
            "{:?}",
            s[0].gradient
        );
        assert!((s[1].gradient[2] - s[0].gradient[2]).abs() < 1e-12);
        assert!(sensitivity(&Ridge, &[0.0, 2.0, 3.0]).is_err());
    }
}
