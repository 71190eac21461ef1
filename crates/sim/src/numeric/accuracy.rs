//! What the accuracy tests of the vectorised functions share: the distance of a result
//! from libm's in units in the last place, the largest one seen, and a random stream.

/// `a` and `b` are the same bits, or both NaN (of any payload).
pub(crate) fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// |a − b| in units of the spacing of doubles at b (at b = 0: the smallest subnormal);
/// 0 if both are the same value or both NaN, infinite if only one is NaN or infinite.
pub(crate) fn ulps(a: f64, b: f64) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        return 0.0;
    }
    if !a.is_finite() || !b.is_finite() {
        return f64::INFINITY;
    }
    let m = b.abs();
    (a - b).abs() / (f64::from_bits(m.to_bits() + 1) - m)
}

/// The largest difference seen, where, how many points were checked and how many of
/// them differed at all.
#[derive(Default)]
pub(crate) struct Worst {
    pub(crate) ulp: f64,
    pub(crate) at: (f64, f64),
    pub(crate) points: u64,
    pub(crate) differing: u64,
}

impl Worst {
    /// Record the difference of `got` from `want` at the point `at`.
    pub(crate) fn see(&mut self, got: f64, want: f64, at: (f64, f64)) {
        let u = ulps(got, want);
        self.points += 1;
        self.differing += u64::from(u != 0.0);
        if u > self.ulp || u.is_nan() {
            self.ulp = u;
            self.at = at;
        }
    }
}

impl std::fmt::Display for Worst {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "largest difference from libm {} ulp at {:e}, {:e}; {} of {} points differ",
            self.ulp, self.at.0, self.at.1, self.differing, self.points
        )
    }
}

/// Xorshift64: uniform doubles in [0, 1).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
