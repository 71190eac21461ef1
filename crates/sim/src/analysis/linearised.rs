//! Second-order linearisations: natural frequency, damping and roots.

use serde::Serialize;

/// A complex number, for characteristic roots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// The linear second-order system `s² + 2ξωn·s + ωn²` a method reduces to near zero error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SecondOrder {
    /// Natural frequency ωn in rad/s.
    pub wn: f64,
    /// Damping ratio ξ.
    pub zeta: f64,
    /// The roots of the characteristic polynomial.
    pub roots: [Complex; 2],
}

impl SecondOrder {
    /// From the characteristic polynomial `s² + p1·s + p0` (p0 > 0).
    pub fn from_polynomial(p1: f64, p0: f64) -> Self {
        let wn = p0.sqrt();
        let zeta = p1 / (2.0 * wn);
        let disc = 0.25 * p1 * p1 - p0;
        let roots = if disc >= 0.0 {
            let d = disc.sqrt();
            [
                Complex {
                    re: -0.5 * p1 - d,
                    im: 0.0,
                },
                Complex {
                    re: -0.5 * p1 + d,
                    im: 0.0,
                },
            ]
        } else {
            let d = (-disc).sqrt();
            [
                Complex {
                    re: -0.5 * p1,
                    im: -d,
                },
                Complex {
                    re: -0.5 * p1,
                    im: d,
                },
            ]
        };
        Self { wn, zeta, roots }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_satisfy_the_polynomial() {
        for (p1, p0) in [(2.0, 10.0), (10.0, 4.0), (0.1, 1e4)] {
            let s = SecondOrder::from_polynomial(p1, p0);
            for r in s.roots {
                // (re + i·im)² + p1·(re + i·im) + p0 = 0
                let re = r.re * r.re - r.im * r.im + p1 * r.re + p0;
                let im = 2.0 * r.re * r.im + p1 * r.im;
                assert!(
                    re.abs() < 1e-9 * p0 && im.abs() < 1e-9 * p0,
                    "{p1} {p0}: {r:?}"
                );
            }
            assert!((s.wn * s.wn - p0).abs() < 1e-9 * p0);
            assert!((2.0 * s.zeta * s.wn - p1).abs() < 1e-12 * p1);
        }
    }
}
