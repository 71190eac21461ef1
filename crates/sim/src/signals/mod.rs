//! Signals and noise: the reference signals, the noise models (synthetic and measured) and
//! their realisation from one random stream, the measurement (signal + noise, quantised),
//! and the CSV format of measured records.

pub mod measurement;
pub mod noise;
pub mod record;
pub mod rng;
pub mod signal;
