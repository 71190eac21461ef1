//! Models: pure dynamics and their parameters, apart from any state or loop — the
//! tracking differentiators and filters, the ADRC blocks (tracking, law, observer), the
//! plants, the nonlinear functions they share (`sign`, `sig`, `fal`, `fhan`), the
//! [`System`](system::System) trait they implement, and named parameter access for tuning.

pub mod adrc;
pub mod differentiator;
pub mod nonlinear;
pub(crate) mod params;
pub mod plant;
pub(crate) mod system;
