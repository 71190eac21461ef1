//! Numbers: the one number trait every model is written in ([`num::Real`]: f64, f32, the
//! export's tracer and the SIMD lane types), the lane types themselves and their run-time
//! dispatch ([`lanes`]: the crate's `unsafe` code but for the two `run_fma`s of
//! the loops), and the vectorised functions written once over the lanes: the SOND's fast
//! tanh, and exp, ln and pow (with their double-double helpers).

#[cfg(test)]
pub(crate) mod accuracy;
mod double_double;
pub mod fast_exp;
pub mod fast_log;
pub mod fast_pow;
pub mod fast_tanh;
pub mod lanes;
pub mod num;
