//! Sweeps (`sond sweep`): a sweep config, a grid or a list of `--set`-style overrides of one
//! tuning config, expanded into independent tuning jobs ([`spec`]); the jobs split into
//! shards that separate processes (a Slurm job array, a Kubernetes Indexed Job) run, each
//! writing its records and a manifest ([`shard`]); and the manifests merged into one summary
//! and front, refusing a missing, repeated or foreign shard ([`mod@merge`]), with the
//! records' reference point placed against the front ([`front`]). The jobs themselves
//! run through [`crate::runner::run_job`], as `sond tune`'s do.

pub mod front;
pub mod merge;
pub mod shard;
pub mod spec;

pub use front::{FrontPoint, FrontScale, Placement, Reach, Scale, Standing};
pub use merge::{merge, Manifest, ManifestJob, Summary, SummaryJob};
pub use shard::{Shard, ShardEnv};
pub use spec::{load, load_text, Axis, FrontSpec, Sweep, SweepJob, SweepSpec};
