//! Tuning of differentiator and controller parameters: particle swarm and
//! Nelder–Mead through argmin, candidates evaluated in parallel with rayon.
//!
//! Every random number comes from the run's seed, and results do not depend on
//! the number of threads. See `ARCHITECTURE.md`.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bridge;
pub mod design;
pub mod driver;
pub mod error;
pub mod integrity;
pub mod job;
pub mod objective;
pub mod objectives;
pub mod point;
pub mod sensitivity;
pub mod settings;
pub mod space;
pub mod spec;
pub mod stage;
pub mod verdicts;

pub use driver::{Checkpoint, Flow, LogRecord, Monitor, Outcome, Run, Termination};
pub use error::TuneError;
pub use integrity::ConfigStamp;
pub use job::{Assessment, HeldOut, Job, TunedRecord};
pub use objective::{Evaluation, Objective};
pub use settings::StopRules;
// every stage, its settings and the solver settings at the root (`tune::PsoSettings`), as
// the stage registry's module declares them
pub use space::{FreeParam, Space};
pub use spec::TuneSpec;
pub use stage::*;
