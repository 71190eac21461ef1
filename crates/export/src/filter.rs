//! The export of a discrete-time baseline (Savitzky–Golay FIR, Butterworth + difference,
//! steady-state Kalman): its design as numbers (FIR taps, or the matrices of a small
//! state-space system) and its update as code (each code format prints it, C in double
//! only), the operations of [`sim::differentiator::filters::LinearFilter::advance`] in the
//! same order:
//!
//! ```text
//! FIR:          head ← head − 1 (mod N); w[head] = w[head + N] = r;
//!               est = Σ_j h_e[j]·w[head + j],  trk = Σ_j h_p[j]·w[head + j]   (j = 0 … N−1)
//! state space:  est = Σ_j Ce[j]·w[j] + De·r,   trk = Σ_j Cp[j]·w[j] + Dp·r,
//!               w ← A·w + B·r   (each row Σ_j A[i][j]·w[j] + B[i]·r)
//! ```
//!
//! each sum from 0 left to right, so double precision reproduces Rust bit for bit
//! (tests/suite/export.rs). No float variant: a state-space section whose poles crowd z = 1 (a
//! low cut-off) loses about ε/K² of its DC gain, 6e-8/K² in float, too much to ship
//! without saying; an FIR in float would be fine but is not generated either.

use anyhow::{bail, Result};
use sim::differentiator::filters::{LinearFilter, Realisation};

/// A tuned discrete-time filter, ready to export.
#[derive(Debug, Clone)]
pub struct FilterSet {
    /// The record's name.
    pub name: String,
    /// The method's kind (`savgol`).
    pub kind: String,
    /// The tuned parameters, in config order.
    pub params: Vec<(&'static str, f64)>,
    /// The design at the export's sample period.
    pub filter: LinearFilter,
    /// The record's schema version.
    pub schema_version: u32,
    /// The tool version that wrote the record.
    pub tool_version: String,
}

/// The numbers of a design, by name, in the order the code uses them.
pub(crate) fn arrays(f: &LinearFilter) -> Vec<(&'static str, Vec<f64>)> {
    match &f.realisation {
        Realisation::Fir { estimate, tracked } => {
            vec![("h_e", estimate.clone()), ("h_p", tracked.clone())]
        }
        Realisation::StateSpace(s) => vec![
            ("a", s.a.clone()),
            ("b", s.b.clone()),
            ("ce", s.ce.clone()),
            ("de", vec![s.de]),
            ("cp", s.cp.clone()),
            ("dp", vec![s.dp]),
        ],
    }
}

impl FilterSet {
    /// Every number of the design must print as a finite double.
    pub fn check(&self) -> Result<()> {
        for (name, v) in arrays(&self.filter) {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                bail!("tuned.parameters: the design's `{name}` holds {x}, not a finite number");
            }
        }
        Ok(())
    }

    /// An identifier made of the name: letters, digits and `_`, not starting with a digit.
    pub fn ident(&self) -> String {
        super::ident_of(&self.name, "td_")
    }

    /// The design's size and form, in words.
    pub fn stepping(&self) -> String {
        match &self.filter.realisation {
            Realisation::Fir { estimate, .. } => format!(
                "a {}-tap FIR (the last {} samples; latency {} sample(s))",
                estimate.len(),
                estimate.len(),
                self.filter.latency_samples
            ),
            Realisation::StateSpace(s) => {
                format!("a state-space filter of order {}", s.order())
            }
        }
    }
}
