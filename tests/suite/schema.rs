//! The JSON Schemas under docs/schema/ are the ones the types generate: regenerate
//! them with `cargo run -- schema --write docs/schema` after changing a config type.
//! Every bundled config and record round-trips through its type unchanged in meaning.

use std::path::Path;
use std::process::Command;

#[test]
fn checked_in_schemas_are_generated_from_the_types() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["schema", "--write"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/schema");
    let mut n = 0;
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        let fresh = std::fs::read_to_string(&p).unwrap();
        let checked_in = std::fs::read_to_string(root.join(name)).unwrap_or_default();
        assert!(
            fresh == checked_in,
            "docs/schema/{} is out of date: run `cargo run -- schema --write docs/schema`",
            name.to_string_lossy()
        );
        let v: serde_json::Value = serde_json::from_str(&fresh).unwrap();
        assert!(v["$schema"].as_str().unwrap().contains("json-schema.org"));
        assert!(
            v["properties"]["schema_version"].is_object(),
            "{name:?} has schema_version"
        );
        n += 1;
    }
    assert_eq!(n, 5);
}

/// Parse → serialise → parse gives the same typed value, for every bundled file.
#[test]
fn bundled_files_round_trip_through_their_types() {
    fn round<T: serde::de::DeserializeOwned + serde::Serialize + PartialEq + std::fmt::Debug>(
        path: &str,
    ) {
        let text =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        let a: T = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
        let b: T = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
        assert_eq!(a, b, "{path}");
    }
    round::<sim::spec::ScenarioSpec>("configs/paper/case1.json");
    round::<sim::spec::ScenarioSpec>("configs/baselines/case1_baselines.json");
    round::<sim::control_spec::ControlScenarioSpec>("configs/iadrc/paper_pmdc.json");
    round::<tune::TuneSpec>("configs/tune/sond_paper_case1.json");
    round::<tune::TunedRecord>("tuned/sond_paper_case1.json");
    round::<app::sweep::SweepSpec>("configs/sweeps/sond_lag_noise.json");
}
