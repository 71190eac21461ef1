//! Empty: this package holds the criterion benchmarks in `benches/` (see its Cargo.toml).
//! `cargo bench --bench speed`, which runs the `sond` binary, stays in the root package.
