//! What a tuning run minimises.

/// A cost over the free parameters (physical values, in the space's order).
///
/// Implementations are immutable and `Sync`: candidates are evaluated in parallel.
/// A failed evaluation (divergence, invalid parameters) returns a non-finite cost;
/// the bridge turns it into a finite penalty.
pub trait Objective: Sync {
    /// The cost of parameters `x` (NaN or ±∞ when the evaluation failed).
    fn cost(&self, x: &[f64]) -> f64;

    /// The cost with its breakdown into named terms, or the reason it failed.
    fn evaluate(&self, x: &[f64]) -> Evaluation;

    /// The costs of several candidates, in order (an objective with a batch path
    /// overrides this; the results must equal `cost` one by one).
    fn cost_many(&self, xs: &[&[f64]]) -> Vec<f64> {
        xs.iter().map(|x| self.cost(x)).collect()
    }
}

/// A detailed evaluation, for records and reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Evaluation {
    /// The cost (the same value `Objective::cost` gives).
    pub cost: f64,
    /// Named terms of the cost, each already weighted.
    pub breakdown: Vec<(String, f64)>,
    /// Why the evaluation failed, if it did.
    pub failure: Option<String>,
}
