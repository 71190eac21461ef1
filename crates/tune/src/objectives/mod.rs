//! The objectives a tuning config can name.

pub mod differentiator;
