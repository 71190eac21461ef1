//! Analysis of measured noise: what a record's noise is, as a model `sond` can simulate.
//!
//! [`welch()`] estimates the one-sided PSD; [`tones`] finds the lines that stand out of the
//! background; [`quantisation`] finds the step of a quantised record; [`noise_fit`] turns
//! the three into scenario noise components (a `coloured` PSD table, `tone`s and a
//! `quantisation` step) and checks the model's band powers against the record's.

pub mod noise_fit;
pub mod quantisation;
pub mod tones;
pub mod welch;

pub use noise_fit::{fit, BandCheck, NoiseAnalysis, NoiseFitSettings};
pub use quantisation::quantisation_step;
pub use tones::{find_tones, Tone};
pub use welch::{welch, Psd, WelchSettings};
