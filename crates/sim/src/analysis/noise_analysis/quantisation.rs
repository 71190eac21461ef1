//! The quantisation step of a record: the step q of the lattice its values lie on, if they
//! lie on one. Values printed with few digits are on a lattice too (the print's resolution),
//! so a lattice finer than 1e-5 of the record's range, or one that only a few values share,
//! is not reported as a quantiser.

/// How far (in steps) a value may lie from the lattice: the rounding of printed values.
const LATTICE_TOLERANCE: f64 = 0.02;

/// Most steps across the range of values for a lattice to count as a quantiser.
const MAX_CODES: f64 = 1e5;

/// The values examined (the first ones of the record).
const MAX_VALUES: usize = 1 << 20;

/// The quantisation step of `x`, if its values lie on a lattice `v0 + k·q` with at least
/// 2 and at most 1e5 steps across their range (each value within 2 % of a step of it).
pub fn quantisation_step(x: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = x.iter().take(MAX_VALUES).copied().collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    if v.len() < 2 {
        return None;
    }
    let range = v[v.len() - 1] - v[0];
    // the smallest gap between distinct values that is not a printing artefact
    let q0 = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|g| *g > range / MAX_CODES)
        .min_by(f64::total_cmp)?;
    let codes = (range / q0).round();
    if codes > MAX_CODES {
        return None;
    }
    // least squares over the lattice's ends: q = range / number of steps
    let q = range / codes;
    let on_lattice = v.iter().all(|&x| {
        let k = (x - v[0]) / q;
        (k - k.round()).abs() <= LATTICE_TOLERANCE
    });
    on_lattice.then_some(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn a_quantised_record_gives_its_step_and_a_smooth_one_none() {
        let mut rng = SplitMix64::new(5);
        let q = 2.0 / 4096.0;
        let raw: Vec<f64> = (0..50_000).map(|_| 0.01 * (rng.uniform() - 0.5)).collect();
        let quantised: Vec<f64> = raw.iter().map(|v| q * (v / q).round()).collect();
        let found = quantisation_step(&quantised).unwrap();
        assert!((found / q - 1.0).abs() < 1e-9, "{found}");
        assert_eq!(quantisation_step(&raw), None);
        // printed with 4 significant digits: still the quantiser's step
        let printed: Vec<f64> = quantised
            .iter()
            .map(|v| format!("{v:.4e}").parse().unwrap())
            .collect();
        let found = quantisation_step(&printed).unwrap();
        assert!((found / q - 1.0).abs() < 1e-3, "{found}");
        // an offset lattice
        let offset: Vec<f64> = quantised.iter().map(|v| v + 0.3).collect();
        assert!((quantisation_step(&offset).unwrap() / q - 1.0).abs() < 1e-6);
        assert_eq!(quantisation_step(&[1.0, 1.0]), None);
    }
}
