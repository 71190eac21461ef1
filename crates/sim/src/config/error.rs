//! Error types of the simulation core.

use thiserror::Error;

/// A parameter that breaks its rule.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{name} = {value}: {rule}")]
pub struct ParamError {
    /// Parameter name as written in configs.
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// The rule it breaks, e.g. `must satisfy 0 < a < 1`.
    pub rule: &'static str,
}

/// The checks that failed, in order: a model's `problems` list.
pub(crate) fn broken<const N: usize>(checks: [Result<(), ParamError>; N]) -> Vec<ParamError> {
    checks.into_iter().filter_map(Result::err).collect()
}

/// The first of `problems`, as an error (a constructor's answer), or nothing.
pub(crate) fn first(problems: Vec<ParamError>) -> Result<(), ParamError> {
    problems.into_iter().next().map_or(Ok(()), Err)
}

/// Check that `value` is finite and satisfies `ok`, or name the rule it breaks.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    rule: &'static str,
) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError {
            name,
            value,
            rule: "must be a finite number",
        });
    }
    if ok {
        Ok(())
    } else {
        Err(ParamError { name, value, rule })
    }
}

/// A simulation that could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The state left every bound (or became NaN) at time `t`.
    #[error("{what} diverged at t = {t} s (|state| exceeded {limit:e} or became NaN)")]
    Diverged {
        /// What diverged (a method's name).
        what: &'static str,
        /// The first sample time at which the state was found out of bounds.
        t: f64,
        /// The bound.
        limit: f64,
    },
    /// A discrete-time filter asked to run at a step other than the sample period it was
    /// designed for.
    #[error(
        "{what} is designed for the sample period Ts = {designed} s and cannot run at a step of \
         {got} s (a discrete-time filter runs in sampled-data mode at its own Ts)"
    )]
    WrongStep {
        /// The method's name.
        what: &'static str,
        /// The sample period it was designed for, in s.
        designed: f64,
        /// The step asked for, in s.
        got: f64,
    },
}
