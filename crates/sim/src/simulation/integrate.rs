//! Fixed-step explicit integrators as data: each scheme is its Butcher tableau, and one
//! stepper ([`Tableau::step`]) runs every tableau over every number type ([`Num`]:
//! `f64`, `f32`, SIMD lanes), so the scalar simulation, the sampled f32 path and the
//! batch kernel take the same step, and the code generators print it from the same
//! table ([`Scheme::butcher`]).
//!
//! The integrators never evaluate the input themselves: the caller hands them
//! the input at every stage time (see [`crate::input::InputGrid`]), so that the
//! input of a scenario is computed once and shared by every evaluation. A stage
//! therefore sits at the start, the midpoint or the end of the step ([`Node`]).
//!
//! A new scheme: its tableau as a `const` and one line in the registry (`schemes!`).
//! The tests check every tableau's consistency and, on a closed-form solution, its order.

use serde::{Deserialize, Serialize};

use crate::{Num, System};

mod heun;

/// The registry of schemes: each line a variant of [`Scheme`] (its config name is the
/// variant's in lower case) and its tableau. A new scheme is its tableau (a `const`
/// [`Tableau`], in its own file if it is long) and one line here; everything else —
/// the step of every model and number type, the input grid, `auto`'s step, the size
/// admission, the code generators and the tests — follows from the tableau.
macro_rules! schemes {
    ($( $(#[$attr:meta])* $variant:ident => $tab:path ),+ $(,)?) => {
        /// The integration scheme of a scenario.
        #[derive(
            Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
            Default,
        )]
        #[serde(rename_all = "lowercase")]
        pub enum Scheme {
            $( $(#[$attr])* $variant, )+
        }

        impl Scheme {
            /// Every scheme, in the order of the config schema.
            pub const ALL: &'static [Scheme] = &[$(Scheme::$variant),+];

            /// `f` applied to this scheme's tableau.
            #[inline(always)]
            pub fn on<F: OnTableau>(self, f: F) -> F::Out {
                match self {
                    $( Scheme::$variant => f.on(&$tab), )+
                }
            }
        }
    };
}

schemes! {
    /// Classical 4th-order Runge–Kutta: stages at t, t + h/2, t + h/2, t + h.
    #[default]
    Rk4 => RK4,
    /// Forward Euler (1st order), for order tests and as the crudest embedded scheme.
    Euler => EULER,
    /// Heun's method (2nd order): stages at t and t + h.
    Heun => heun::HEUN,
}

/// Something done with a scheme's tableau, whatever its number of stages
/// ([`Scheme::on`]).
pub trait OnTableau {
    /// What it gives.
    type Out;
    /// Do it with `tableau`.
    fn on<const S: usize>(self, tableau: &'static Tableau<S>) -> Self::Out;
}

/// A scheme's facts ([`Tableau::info`]).
struct InfoOf;
impl OnTableau for InfoOf {
    type Out = &'static Info;
    fn on<const S: usize>(self, t: &'static Tableau<S>) -> &'static Info {
        &t.info
    }
}

/// A scheme's stage count and whether a stage sits at the midpoint (no allocation).
struct ShapeOf;
impl OnTableau for ShapeOf {
    type Out = (usize, bool);
    fn on<const S: usize>(self, t: &'static Tableau<S>) -> (usize, bool) {
        (S, t.node.contains(&Node::Mid))
    }
}

/// A scheme's tableau without its stage count in the type.
struct ButcherOf;
impl OnTableau for ButcherOf {
    type Out = Butcher;
    fn on<const S: usize>(self, t: &'static Tableau<S>) -> Butcher {
        t.view()
    }
}

/// One step ([`step`]).
struct StepOf<'a, T, Sys: System<N, T>, const N: usize> {
    sys: &'a Sys,
    t: T,
    x: &'a [T; N],
    h: T,
    u: StageInputs<Sys::Input>,
}
impl<T: Num, Sys: System<N, T>, const N: usize> OnTableau for StepOf<'_, T, Sys, N> {
    type Out = [T; N];
    #[inline(always)]
    fn on<const S: usize>(self, tab: &'static Tableau<S>) -> [T; N] {
        tab.step(self.sys, self.t, self.x, self.h, self.u)
    }
}

impl Scheme {
    /// Its facts: name, title, order, stages, `auto`'s step.
    pub fn info(self) -> &'static Info {
        self.on(InfoOf)
    }

    /// Number of input samples per step on the stage grid: 2 for a scheme with a stage
    /// at the midpoint (t and t + h/2; t + h is the next step's t), else 1.
    pub fn grid_points_per_step(self) -> usize {
        if self.on(ShapeOf).1 {
            2
        } else {
            1
        }
    }

    /// Evaluations of the right-hand side per step (its stages).
    pub fn stages(self) -> usize {
        self.on(ShapeOf).0
    }

    /// Order of accuracy of the scheme on smooth problems.
    pub fn order(self) -> u32 {
        self.info().order
    }

    /// Name as written in configs.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// Name in prose: "classical RK4".
    pub fn title(self) -> &'static str {
        self.info().title
    }

    /// The scheme by its config name.
    pub fn from_name(name: &str) -> Option<Scheme> {
        Scheme::ALL.iter().copied().find(|s| s.name() == name)
    }

    /// The scheme's tableau, for code generators.
    pub fn butcher(self) -> Butcher {
        self.on(ButcherOf)
    }
}

/// What is known of a scheme besides its coefficients.
#[derive(Debug)]
pub struct Info {
    /// Name as written in configs (the variant's name in lower case).
    pub name: &'static str,
    /// Name in prose.
    pub title: &'static str,
    /// Order of accuracy on smooth problems.
    pub order: u32,
    /// Largest ωn·h that `"step": "auto"` allows for a method with a linearisation
    /// (ωn its natural frequency), with the reason in the tableau's documentation.
    pub wn_step: f64,
}

/// Where a stage sits in the step: the points at which the input is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Node {
    /// At t (c = 0).
    Start,
    /// At t + h/2 (c = 1/2).
    Mid,
    /// At t + h (c = 1).
    End,
}

impl Node {
    /// The node as a fraction of the step, `c`.
    pub const fn fraction(self) -> f64 {
        match self {
            Node::Start => 0.0,
            Node::Mid => 0.5,
            Node::End => 1.0,
        }
    }
}

/// An explicit Runge–Kutta scheme with `S` stages:
/// `k_i = f(t + c_i·h, x + Σ_{j<i} (a_ij·h)·k_j)`, `x' = x + (h/den)·Σ b_i·k_i`.
///
/// The weights are written as `b_i/den` with integer-valued `b_i`, and each product
/// `a_ij·h` is formed before it multiplies `k_j`: the operations, and so the rounding,
/// are those of the textbook form of each scheme (RK4's `x + h/6·(k1 + 2k2 + 2k3 + k4)`).
#[derive(Debug)]
pub struct Tableau<const S: usize> {
    /// Name, order and the like.
    pub info: Info,
    /// The stage nodes `c_i`.
    pub node: [Node; S],
    /// `a_ij`, zero on and above the diagonal (explicit).
    pub a: [[f64; S]; S],
    /// Weights `b_i` (times `den`).
    pub b: [f64; S],
    /// The weights' common denominator.
    pub den: f64,
}

/// Classical 4th-order Runge–Kutta. `auto` allows ωn·h ≤ 0.1: the local error of RK4
/// on `x' = λx` is ≈ |λh|⁵/120 ≈ 8·10⁻⁸ per step and the error over one time constant
/// ≈ |λh|⁴/120 ≈ 10⁻⁶, far below the refinement's 1 % tolerance; the stability limit
/// |λh| ≈ 2.78 is 28 times away. (For the pole pair of a second-order system |λ| = ωn.)
pub const RK4: Tableau<4> = Tableau {
    info: Info {
        name: "rk4",
        title: "classical RK4",
        order: 4,
        wn_step: 0.1,
    },
    node: [Node::Start, Node::Mid, Node::Mid, Node::End],
    a: [
        [0.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0, 2.0, 2.0, 1.0],
    den: 6.0,
};

/// Forward Euler. `auto` allows ωn·h ≤ 0.01: its relative error per time constant is
/// ≈ ωn·h/2 = 0.5 %, within the 1 % tolerance.
pub const EULER: Tableau<1> = Tableau {
    info: Info {
        name: "euler",
        title: "forward-Euler",
        order: 1,
        wn_step: 0.01,
    },
    node: [Node::Start],
    a: [[0.0]],
    b: [1.0],
    den: 1.0,
};

/// A tableau without its stage count in the type, for code generators.
#[derive(Debug, Clone, PartialEq)]
pub struct Butcher {
    /// The stage nodes.
    pub node: Vec<Node>,
    /// Row `i`: the nonzero `(j, a_ij)` of stage `i`.
    pub a: Vec<Vec<(usize, f64)>>,
    /// Weights (times `den`).
    pub b: Vec<f64>,
    /// The weights' common denominator.
    pub den: f64,
}

/// The inputs one step needs: at t, at t + h/2 and at t + h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageInputs<U> {
    /// Input at the start of the step.
    pub start: U,
    /// Input at the midpoint (used by a scheme with a stage there: RK4).
    pub mid: U,
    /// Input at the end of the step (used by a scheme with a stage there: RK4, Heun).
    pub end: U,
}

impl<U: Copy> StageInputs<U> {
    /// The same input at every stage (a sample held over the step).
    pub fn held(u: U) -> Self {
        StageInputs {
            start: u,
            mid: u,
            end: u,
        }
    }

    /// The input at `node`.
    #[inline(always)]
    pub fn at(&self, node: Node) -> U {
        match node {
            Node::Start => self.start,
            Node::Mid => self.mid,
            Node::End => self.end,
        }
    }
}

impl<const S: usize> Tableau<S> {
    /// One step of length `h` from `(t, x)`: the one stepper of every scheme and number type.
    ///
    /// At a discontinuity of the right-hand side (a `sign` in a sliding-mode method)
    /// each stage evaluates the function where it stands; nothing is located or smoothed.
    #[inline(always)]
    pub fn step<T: Num, Sys: System<N, T>, const N: usize>(
        &self,
        sys: &Sys,
        t: T,
        x: &[T; N],
        h: T,
        u: StageInputs<Sys::Input>,
    ) -> [T; N] {
        // Loops, not closures: inlined into a batch kernel's `target_feature` function, a
        // closure would be compiled without the SIMD features and its lane operations
        // would become calls.
        let mut k = [[T::of(0.0); N]; S];
        for i in 0..S {
            let mut y = *x;
            for (kj, &a) in k.iter().zip(&self.a[i]).take(i) {
                if a != 0.0 {
                    let ah = T::of(a) * h;
                    for n in 0..N {
                        y[n] = y[n] + ah * kj[n];
                    }
                }
            }
            let node = self.node[i];
            let ti = match node {
                Node::Start => t,
                _ => t + T::of(node.fraction()) * h,
            };
            k[i] = sys.deriv(ti, &y, u.at(node));
        }
        let w = h / T::of(self.den);
        let mut out = *x;
        for n in 0..N {
            let mut sum = self.weighted(0, k[0][n]);
            for (i, ki) in k.iter().enumerate().skip(1) {
                sum = sum + self.weighted(i, ki[n]);
            }
            out[n] = x[n] + w * sum;
        }
        out
    }

    /// `b_i·k`, or `k` itself for a weight of 1 (as the textbook form writes it).
    #[inline(always)]
    fn weighted<T: Num>(&self, i: usize, k: T) -> T {
        if self.b[i] == 1.0 {
            k
        } else {
            T::of(self.b[i]) * k
        }
    }

    fn view(&self) -> Butcher {
        Butcher {
            node: self.node.to_vec(),
            a: self
                .a
                .iter()
                .map(|row| {
                    row.iter()
                        .enumerate()
                        .filter(|(_, a)| **a != 0.0)
                        .map(|(j, a)| (j, *a))
                        .collect()
                })
                .collect(),
            b: self.b.to_vec(),
            den: self.den,
        }
    }
}

/// One classical RK4 step of length `h` from `(t, x)`.
#[inline(always)]
pub fn rk4_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &[f64; N],
    h: f64,
    u: StageInputs<S::Input>,
) -> [f64; N] {
    RK4.step(sys, t, x, h, u)
}

/// One step of `scheme`.
#[inline(always)]
pub fn step<T: Num, S: System<N, T>, const N: usize>(
    scheme: Scheme,
    sys: &S,
    t: T,
    x: &[T; N],
    h: T,
    u: StageInputs<S::Input>,
) -> [T; N] {
    scheme.on(StepOf { sys, t, x, h, u })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Damped oscillator x'' + 2ζω x' + ω² x = 0, with a closed-form solution.
    struct Oscillator {
        w: f64,
        z: f64,
    }
    impl System<2> for Oscillator {
        type Input = ();
        fn deriv(&self, _t: f64, x: &[f64; 2], _u: ()) -> [f64; 2] {
            [x[1], -self.w * self.w * x[0] - 2.0 * self.z * self.w * x[1]]
        }
    }
    impl Oscillator {
        /// x(t) from x(0) = 1, x'(0) = 0 (underdamped).
        fn exact(&self, t: f64) -> f64 {
            let wd = self.w * (1.0 - self.z * self.z).sqrt();
            let s = self.z * self.w;
            (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin())
        }
    }

    /// The largest error over t ∈ [0, 2] (at one instant the leading error term may
    /// pass through zero and flatter the ratio: Heun's at t = 2 falls 7.6-fold).
    fn max_error(scheme: Scheme, h: f64) -> f64 {
        let sys = Oscillator { w: 3.0, z: 0.2 };
        let n = (2.0 / h).round() as usize;
        let mut x = [1.0, 0.0];
        let mut worst: f64 = 0.0;
        for k in 0..n {
            x = step(scheme, &sys, k as f64 * h, &x, h, StageInputs::held(()));
            worst = worst.max((x[0] - sys.exact((k + 1) as f64 * h)).abs());
        }
        worst
    }

    fn ratios(scheme: Scheme) -> Vec<f64> {
        let errs: Vec<f64> = (0..4)
            .map(|k| max_error(scheme, 0.02 / f64::powi(2.0, k)))
            .collect();
        errs.windows(2).map(|w| w[0] / w[1]).collect()
    }

    /// Every tableau is consistent (each row of `a` sums to its node, the weights to 1)
    /// and explicit, and its stages sit on the input grid it asks for.
    #[test]
    fn every_tableau_is_consistent() {
        for &scheme in Scheme::ALL {
            let t = scheme.butcher();
            assert_eq!(t.a.len(), t.node.len());
            for (i, row) in t.a.iter().enumerate() {
                assert!(
                    row.iter().all(|(j, _)| *j < i),
                    "{scheme:?} row {i} is implicit"
                );
                let sum: f64 = row.iter().map(|(_, a)| a).sum();
                assert_eq!(sum, t.node[i].fraction(), "{scheme:?} row {i}");
            }
            assert_eq!(t.b.iter().sum::<f64>(), t.den, "{scheme:?}");
            assert_eq!(t.node[0], Node::Start, "{scheme:?}");
            let mid = t.node.contains(&Node::Mid);
            assert_eq!(scheme.grid_points_per_step(), 1 + mid as usize);
            // the name in configs is serde's, and names the scheme back
            let json = serde_json::to_string(&scheme).unwrap();
            assert_eq!(json, format!("\"{}\"", scheme.name()));
            assert_eq!(Scheme::from_name(scheme.name()), Some(scheme));
        }
    }

    /// The tableau stepper takes exactly the textbook RK4 step, bit for bit (the
    /// operations of `x + h/6·(k1 + 2k2 + 2k3 + k4)` in that order).
    #[test]
    fn the_rk4_tableau_is_the_textbook_step_bit_for_bit() {
        let sys = Oscillator { w: 3.0, z: 0.2 };
        let textbook = |t: f64, x: &[f64; 2], h: f64| -> [f64; 2] {
            let axpy = |x: &[f64; 2], a: f64, d: &[f64; 2]| [x[0] + a * d[0], x[1] + a * d[1]];
            let half = 0.5 * h;
            let k1 = sys.deriv(t, x, ());
            let k2 = sys.deriv(t + half, &axpy(x, half, &k1), ());
            let k3 = sys.deriv(t + half, &axpy(x, half, &k2), ());
            let k4 = sys.deriv(t + h, &axpy(x, h, &k3), ());
            let w = h / 6.0;
            std::array::from_fn(|i| x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        };
        let (mut a, mut b) = ([1.0, 0.0], [1.0, 0.0]);
        let h = 0.0137;
        for k in 0..500 {
            let t = k as f64 * h;
            a = step(Scheme::Rk4, &sys, t, &a, h, StageInputs::held(()));
            b = textbook(t, &b, h);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "step {k}");
        }
        // and Euler is x + h·f
        let e = step(
            Scheme::Euler,
            &sys,
            0.0,
            &[1.0, 0.5],
            h,
            StageInputs::held(()),
        );
        let d = sys.deriv(0.0, &[1.0, 0.5], ());
        assert_eq!(e, [1.0 + h * d[0], 0.5 + h * d[1]]);
    }

    /// Each scheme's error on the oscillator falls by 2^order per halving of the step.
    #[test]
    fn every_scheme_converges_at_its_order() {
        for &scheme in Scheme::ALL {
            let want = f64::powi(2.0, scheme.order() as i32);
            for r in ratios(scheme) {
                assert!(
                    (0.85 * want..1.15 * want).contains(&r),
                    "{scheme:?}: halving ratio {r}, order {} wants {want}",
                    scheme.order()
                );
            }
        }
    }
}
