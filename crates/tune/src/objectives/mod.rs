//! The objectives a tuning config can name.

pub mod controller;
pub mod differentiator;
