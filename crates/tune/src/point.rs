//! The solvers' coordinates: a point held inline for up to [`INLINE`] free parameters,
//! with the arithmetic argmin's PSO and Nelder–Mead ask of it.
//!
//! With `Vec<f64>` every one of those operations allocates: a PSO update of 40 particles
//! made about 480 allocations per iteration, the largest part of a tuning iteration's
//! serial time (measured by callgrind). Each operation here is the one argmin-math does for
//! `Vec<f64>`, element by element in the same order, with the same random draws, so a run
//! takes exactly the path it took with `Vec<f64>`; a checkpoint writes a point as the same
//! JSON array. (argmin-math also refuses empty vectors; a tuning spec has at least one free
//! parameter, so no empty point reaches a solver.)

use argmin_math::{ArgminAdd, ArgminMinMax, ArgminMul, ArgminRandom, ArgminSub, ArgminZeroLike};
use rand::Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Free parameters held without allocation.
pub const INLINE: usize = 8;

/// A point of the solvers' space (unit coordinates, or beyond them for Nelder–Mead).
/// Compared and printed as its coordinates, as a `Vec<f64>` is.
#[derive(Clone)]
pub struct Point(Repr);

#[derive(Clone)]
enum Repr {
    /// `len ≤ INLINE` coordinates at the front of the array.
    Inline(usize, [f64; INLINE]),
    /// More.
    Heap(Vec<f64>),
}

impl Point {
    /// The point with these coordinates.
    pub fn new(v: &[f64]) -> Self {
        Point::build(v.len(), |i| v[i])
    }

    /// The point of `n` coordinates `f(0), f(1), …`, called in that order.
    fn build(n: usize, mut f: impl FnMut(usize) -> f64) -> Self {
        if n <= INLINE {
            let mut a = [0.0; INLINE];
            for (i, x) in a[..n].iter_mut().enumerate() {
                *x = f(i);
            }
            Point(Repr::Inline(n, a))
        } else {
            Point(Repr::Heap((0..n).map(f).collect()))
        }
    }

    /// Element by element `f(a, b)` (the lengths must agree, as argmin-math asserts). An
    /// inline point is computed over its whole array, which the compiler vectorises; what
    /// lands beyond its length is never seen.
    fn zip(&self, o: &Point, f: impl Fn(f64, f64) -> f64) -> Point {
        assert_eq!(self.len(), o.len(), "points of different dimensions");
        match (&self.0, &o.0) {
            (Repr::Inline(n, a), Repr::Inline(_, b)) => {
                Point(Repr::Inline(*n, std::array::from_fn(|i| f(a[i], b[i]))))
            }
            _ => Point(Repr::Heap(
                self.iter().zip(o.iter()).map(|(a, b)| f(*a, *b)).collect(),
            )),
        }
    }

    /// Element by element `f(a)`.
    fn map(&self, f: impl Fn(f64) -> f64) -> Point {
        match &self.0 {
            Repr::Inline(n, a) => Point(Repr::Inline(*n, a.map(f))),
            Repr::Heap(v) => Point(Repr::Heap(v.iter().map(|a| f(*a)).collect())),
        }
    }
}

impl PartialEq for Point {
    fn eq(&self, o: &Point) -> bool {
        **self == **o
    }
}

impl std::fmt::Debug for Point {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        (**self).fmt(f)
    }
}

impl Default for Point {
    fn default() -> Self {
        Point(Repr::Inline(0, [0.0; INLINE]))
    }
}

impl std::ops::Deref for Point {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.0 {
            Repr::Inline(n, a) => &a[..*n],
            Repr::Heap(v) => v,
        }
    }
}

impl std::ops::DerefMut for Point {
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.0 {
            Repr::Inline(n, a) => &mut a[..*n],
            Repr::Heap(v) => v,
        }
    }
}

impl From<Vec<f64>> for Point {
    fn from(v: Vec<f64>) -> Self {
        Point::new(&v)
    }
}

/// Written as a JSON array, as a `Vec<f64>` is.
impl Serialize for Point {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (**self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Vec::<f64>::deserialize(d).map(Point::from)
    }
}

impl ArgminAdd<Point, Point> for Point {
    fn add(&self, o: &Point) -> Point {
        self.zip(o, |a, b| a + b)
    }
}

impl ArgminSub<Point, Point> for Point {
    fn sub(&self, o: &Point) -> Point {
        self.zip(o, |a, b| a - b)
    }
}

impl ArgminMul<f64, Point> for Point {
    fn mul(&self, o: &f64) -> Point {
        self.map(|a| a * o)
    }
}

impl ArgminZeroLike for Point {
    fn zero_like(&self) -> Point {
        self.map(|_| 0.0)
    }
}

impl ArgminMinMax for Point {
    fn min(x: &Point, y: &Point) -> Point {
        x.zip(y, |a, b| if a < b { a } else { b })
    }
    fn max(x: &Point, y: &Point) -> Point {
        x.zip(y, |a, b| if a > b { a } else { b })
    }
}

impl ArgminRandom for Point {
    /// Per element, in order: `a` where `a == b`, else uniform in the half-open range
    /// between them (argmin-math's draw for `Vec<f64>`).
    fn rand_from_range<R: Rng>(min: &Point, max: &Point, rng: &mut R) -> Point {
        assert_eq!(min.len(), max.len(), "points of different dimensions");
        Point::build(min.len(), |i| {
            let (a, b) = (min[i], max[i]);
            #[allow(clippy::float_cmp)]
            if a == b {
                a
            } else if a < b {
                rng.random_range(a..b)
            } else {
                rng.random_range(b..a)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn vecs() -> Vec<Vec<f64>> {
        vec![
            vec![0.25, -1.5, 3.0],
            vec![0.25, 2.0, -0.125],
            vec![f64::NAN, 0.0, -0.0],
            vec![1.0; 11], // beyond INLINE: on the heap, the same arithmetic
            vec![-2.0; 11],
        ]
    }

    fn same(p: &Point, v: &[f64]) -> bool {
        p.len() == v.len()
            && p.iter()
                .zip(v)
                .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()))
    }

    /// Every operation equals argmin-math's for `Vec<f64>`, bit for bit, random draws and
    /// NaN handling included.
    #[test]
    fn arithmetic_equals_argmin_maths_vec() {
        let vs = vecs();
        for a in &vs {
            for b in vs.iter().filter(|b| b.len() == a.len()) {
                let (pa, pb) = (Point::new(a), Point::new(b));
                assert!(same(&pa.add(&pb), &ArgminAdd::add(a, b)));
                assert!(same(&pa.sub(&pb), &ArgminSub::sub(a, b)));
                assert!(same(&pa.mul(&0.7), &ArgminMul::mul(a, &0.7)));
                assert!(same(&pa.zero_like(), &ArgminZeroLike::zero_like(a)));
                assert!(same(&Point::min(&pa, &pb), &ArgminMinMax::min(a, b)));
                assert!(same(&Point::max(&pa, &pb), &ArgminMinMax::max(a, b)));
                let finite = a.iter().chain(b).all(|x| x.is_finite());
                if finite {
                    let mut r1 = Xoshiro256PlusPlus::seed_from_u64(7);
                    let mut r2 = r1.clone();
                    for _ in 0..5 {
                        let p = Point::rand_from_range(&pa, &pb, &mut r1);
                        let v = Vec::<f64>::rand_from_range(a, b, &mut r2);
                        assert!(same(&p, &v));
                    }
                }
            }
        }
    }

    #[test]
    fn a_point_is_written_as_a_json_array() {
        let p = Point::new(&[0.5, 1e-300, -3.0]);
        let s = serde_json::to_string(&p).unwrap();
        assert_eq!(s, serde_json::to_string(&vec![0.5, 1e-300, -3.0]).unwrap());
        assert_eq!(serde_json::from_str::<Point>(&s).unwrap(), p);
    }
}
