//! Ticks of a logarithmic axis that read within a decade as well as across many.

/// The ticks of a log axis over `[lo, hi]` (0 < lo < hi): the powers of ten when the
/// range holds three or more, else 1, 2 and 5 × 10^k, else every 1…9 × 10^k, else (a
/// range under about a quarter of a decade) evenly spaced round numbers.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let inside = |mantissas: &[f64]| -> Vec<f64> {
        let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| *v >= lo && *v <= hi)
            .collect()
    };
    let decades = inside(&[1.0]);
    if decades.len() >= 3 {
        // thin out to at most a dozen
        let every = decades.len().div_ceil(12);
        return decades.into_iter().step_by(every).collect();
    }
    for mantissas in [
        &[1.0, 2.0, 5.0][..],
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let t = inside(mantissas);
        if t.len() >= 3 {
            return t;
        }
    }
    linear_ticks(lo, hi)
}

/// Round numbers 1, 2 or 5 × 10^k apart inside `[lo, hi]`, at least three of them.
fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 4.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * p)
        .find(|s| ((hi / s).floor() - (lo / s).ceil()) >= 2.0)
        .unwrap_or(p / 2.0);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|i| i as f64 * step)
        .filter(|v| (lo..=hi).contains(v))
        .collect()
}

/// Labels of `ticks` in scientific notation with the fewest digits that tell them apart.
pub fn labels(ticks: &[f64]) -> Vec<String> {
    (1..=12)
        .map(|d| {
            ticks
                .iter()
                .map(|v| format!("{v:.d$e}"))
                .collect::<Vec<_>>()
        })
        .find(|l| l.windows(2).all(|w| w[0] != w[1]))
        .unwrap_or_else(|| ticks.iter().map(|v| format!("{v:e}")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_within_a_decade_has_three_ticks_or_more() {
        // the convergence logs' cost ranges: 0.08 … 0.14 (case 1), 3.1 … 3.9 (a
        // controller), 0.1201 … 0.1209 (a converged tail)
        for (lo, hi) in [(0.08, 0.14), (3.1, 3.9), (0.1201, 0.1209), (1.0, 9.0)] {
            let t = log_ticks(lo, hi);
            assert!(t.len() >= 3, "[{lo}, {hi}]: {t:?}");
            assert!(
                t.iter().all(|v| (lo..=hi).contains(v)),
                "[{lo}, {hi}]: {t:?}"
            );
            assert!(t.windows(2).all(|w| w[0] < w[1]), "{t:?}");
            let l = labels(&t);
            assert!(l.windows(2).all(|w| w[0] != w[1]), "{l:?}");
        }
        // 2 and 5 alone are too few: every 1…9 × 10^k
        assert_eq!(
            log_ticks(1.5, 9.5),
            [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
        );
    }

    #[test]
    fn decades_when_the_range_spans_them() {
        assert_eq!(log_ticks(0.5, 2000.0), vec![1.0, 10.0, 100.0, 1000.0]);
        assert_eq!(log_ticks(0.02, 0.6), vec![0.02, 0.05, 0.1, 0.2, 0.5]);
        // thirty decades: every third
        let t = log_ticks(1e-15, 1e15);
        assert!(t.len() <= 12 && t.len() >= 3, "{t:?}");
        assert!(log_ticks(0.0, 1.0).is_empty() && log_ticks(2.0, 1.0).is_empty());
    }

    #[test]
    fn labels_take_the_digits_needed() {
        assert_eq!(labels(&[0.1, 0.2, 0.5]), ["1.0e-1", "2.0e-1", "5.0e-1"]);
        assert_eq!(labels(&[0.1202, 0.1204]), ["1.202e-1", "1.204e-1"]);
    }
}
