//! Heun's method (the explicit trapezoidal rule, 2nd order): a predictor by Euler, then
//! the average of the slopes at both ends, `x + h/2·(k1 + k2)`. Two evaluations a step
//! and no midpoint, so its input grid is the step's own points; a common choice for an
//! embedded update that Euler is too coarse for and RK4 too dear.

use super::{Info, Node, Tableau};

/// Heun's method. `auto` allows ωn·h ≤ 0.05: its error over one time constant is
/// ≈ (ωn·h)²/6 ≈ 4·10⁻⁴, within the refinement's 1 % tolerance with room to spare;
/// on the real axis it is stable to |λh| = 2 (40 times away), and on a lightly damped
/// pole pair its growth per step, ≈ (ωn·h)⁴/8 ≈ 8·10⁻⁷, is far below the damping
/// ξ·ωn·h of a method with ξ ≥ 0.01 (5·10⁻⁴); the step-halving refinement checks the rest.
pub const HEUN: Tableau<2> = Tableau {
    info: Info {
        name: "heun",
        title: "Heun (explicit trapezoidal)",
        order: 2,
        wn_step: 0.05,
    },
    node: [Node::Start, Node::End],
    a: [[0.0, 0.0], [1.0, 0.0]],
    b: [1.0, 1.0],
    den: 2.0,
};
