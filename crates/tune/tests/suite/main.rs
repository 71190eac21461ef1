//! The integration tests of `sond-tune`, one test binary (a module per area).

mod objectives;
mod resume;
mod solvers;
