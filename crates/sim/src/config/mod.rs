//! Configuration: the serde specs of scenarios and controller scenarios, their validation
//! into the trusted types (every problem with its field path, [`checker`]), the size
//! limits checked before anything is allocated ([`limits`]), and the error types.

pub mod checker;
pub mod control_spec;
pub mod error;
pub mod limits;
pub mod spec;
