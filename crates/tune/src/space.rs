//! The parameter space: which parameters are free, their bounds and scale.
//!
//! Solvers work in unit coordinates `u ∈ [0, 1]^d`; [`Space::to_physical`] maps them
//! to parameter values, linearly or logarithmically per parameter.

use serde::{Deserialize, Serialize};

/// One free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FreeParam {
    /// The parameter's name, as in the method's config (`"rho"`).
    pub name: String,
    /// Lower bound (inclusive).
    pub lower: f64,
    /// Upper bound (inclusive), > lower.
    pub upper: f64,
    /// Search on a log scale (needs lower > 0); default false.
    #[serde(default)]
    pub log: bool,
}

/// The free parameters of a tuning run, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    free: Vec<FreeParam>,
}

impl Space {
    /// A space over already-validated free parameters (`lower < upper`, finite, `lower > 0` where log).
    pub fn new(free: Vec<FreeParam>) -> Self {
        debug_assert!(free
            .iter()
            .all(|p| p.lower < p.upper && (!p.log || p.lower > 0.0)));
        Self { free }
    }

    /// The free parameters.
    pub fn free(&self) -> &[FreeParam] {
        &self.free
    }

    /// Number of free parameters.
    pub fn dim(&self) -> usize {
        self.free.len()
    }

    /// Unit coordinates to parameter values.
    pub fn to_physical(&self, u: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(u)
            .map(|(p, &u)| {
                let u = u.clamp(0.0, 1.0);
                if u == 1.0 {
                    p.upper
                } else if p.log {
                    (p.lower.ln() + u * (p.upper.ln() - p.lower.ln()))
                        .exp()
                        .clamp(p.lower, p.upper)
                } else {
                    (p.lower + u * (p.upper - p.lower)).clamp(p.lower, p.upper)
                }
            })
            .collect()
    }

    /// Parameter values to unit coordinates (clamped into the box).
    pub fn to_unit(&self, x: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(x)
            .map(|(p, &x)| {
                let u = if p.log {
                    (x.ln() - p.lower.ln()) / (p.upper.ln() - p.lower.ln())
                } else {
                    (x - p.lower) / (p.upper - p.lower)
                };
                u.clamp(0.0, 1.0)
            })
            .collect()
    }

    /// Whether parameter values lie inside the bounds.
    pub fn contains(&self, x: &[f64]) -> bool {
        self.free
            .iter()
            .zip(x)
            .all(|(p, &x)| x >= p.lower && x <= p.upper)
    }
}

/// Reflection into [0, 1]: the triangle wave `fold(z) = 1 − |(z mod 2) − 1|`.
///
/// Nelder–Mead moves freely in `z`; every candidate it asks for is evaluated at
/// `fold(z)`, which is always inside the box, and equals `z` inside it. The map is
/// continuous, so the simplex sees a continuous (mirrored) landscape at the walls.
///
/// ```
/// use tune::space::fold;
/// assert_eq!(fold(0.3), 0.3);
/// assert!((fold(1.2) - 0.8).abs() < 1e-12);
/// assert!((fold(-0.25) - 0.25).abs() < 1e-12);
/// ```
pub fn fold(z: f64) -> f64 {
    if !z.is_finite() {
        return 0.5;
    }
    if (0.0..=1.0).contains(&z) {
        return z;
    }
    let m = z.rem_euclid(2.0);
    1.0 - (m - 1.0).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space() -> Space {
        Space::new(vec![
            FreeParam {
                name: "a".into(),
                lower: 0.1,
                upper: 0.9,
                log: false,
            },
            FreeParam {
                name: "b".into(),
                lower: 1.0,
                upper: 1000.0,
                log: true,
            },
        ])
    }

    #[test]
    fn unit_and_physical_round_trip() {
        let s = space();
        let x = s.to_physical(&[0.5, 0.5]);
        assert!((x[0] - 0.5).abs() < 1e-12);
        assert!((x[1] - 1000f64.sqrt()).abs() < 1e-9);
        let u = s.to_unit(&x);
        assert!((u[0] - 0.5).abs() < 1e-12 && (u[1] - 0.5).abs() < 1e-12);
        assert_eq!(s.to_physical(&[0.0, 1.0]), vec![0.1, 1000.0]);
    }

    #[test]
    fn fold_stays_in_the_box_for_any_input() {
        for i in -1000..1000 {
            let z = i as f64 * 0.0137;
            let u = fold(z);
            assert!((0.0..=1.0).contains(&u), "{z} → {u}");
        }
        assert_eq!(fold(f64::NAN), 0.5);
        assert_eq!(fold(1e300), fold(1e300)); // finite, in the box
        assert!((0.0..=1.0).contains(&fold(1e300)));
    }
}
