//! Input files read strictly by every command: an object that repeats a key is refused
//! with the key's path, and a file over the size limit is refused by name before it is
//! read whole; both exit 1 (bad input).

use std::path::Path;
use std::process::{Command, Output};

fn sond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

fn root(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

/// `original` with `from` replaced once by `to` (which must be there), written to `dir/name`.
fn edited(dir: &Path, name: &str, original: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(root(original)).unwrap();
    assert!(text.contains(from), "{original} has no {from}");
    let path = dir.join(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path.to_string_lossy().into_owned()
}

fn refused(o: &Output, needles: &[&str]) {
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(o.status.code(), Some(1), "{all}");
    for n in needles {
        assert!(all.contains(n), "missing {n:?} in: {all}");
    }
    assert!(!all.contains("panicked"), "{all}");
}

#[test]
fn a_repeated_key_is_refused_with_its_path_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let tune = edited(
        dir.path(),
        "tune.json",
        "configs/tune/sond_paper_case1.json",
        r#""itae": 1.0"#,
        r#""itae": 1.0, "itae": 0.0"#,
    );
    let why = "the key appears twice";
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    refused(
        &sond(&["tune", &tune, "--out", out]),
        &["tune.json", "objective.weights.itae", why],
    );
    refused(
        &sond(&["validate", &tune]),
        &["tune.json", "objective.weights.itae", why],
    );
    let record = edited(
        dir.path(),
        "record.json",
        "tuned/sond_paper_case1.json",
        r#""threads": "#,
        r#""threads": 1, "threads": "#,
    );
    refused(&sond(&["eval", &record]), &["record.json", "threads", why]);
    refused(
        &sond(&["export", &record, "--format", "json"]),
        &["record.json", "threads", why],
    );
}

#[test]
fn a_file_over_the_size_limit_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.json");
    // sparse: 17 MiB on paper, nothing written
    std::fs::File::create(&big)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let big = big.to_str().unwrap();
    let why = ["big.json", "17825792 bytes", "limit of 16777216 bytes"];
    let out = dir.path().join("out");
    refused(&sond(&["tune", big, "--out", out.to_str().unwrap()]), &why);
    refused(&sond(&["validate", big]), &why);
    refused(&sond(&["eval", big]), &why);
    refused(&sond(&["compare", big]), &why);
}

/// A file of another kind than the command reads is refused by what it is (exit 1), not
/// by its first field the command's kind lacks ("unknown field `horizon`").
#[test]
fn a_file_of_another_kind_is_named_as_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_string_lossy().into_owned();
    for (args, is, not) in [
        (
            vec![
                "export",
                "configs/paper/case1.json",
                "--format",
                "c",
                "--out",
                &out,
            ],
            "is a scenario config",
            "not a tuned record",
        ),
        (
            vec!["eval", "configs/tune/sond_paper_case1.json"],
            "is a tuning config",
            "not a tuned record",
        ),
        (
            vec!["tune", "configs/iadrc/paper_pmdc.json", "--out", &out],
            "is a controller config",
            "not a tuning config",
        ),
        (
            vec!["sensitivity", "configs/paper/case1.json"],
            "is a scenario config",
            "not a tuning config",
        ),
        (
            vec![
                "sweep",
                "run",
                "configs/tune/sond_paper_case1.json",
                "--out",
                &out,
            ],
            "is a tuning config",
            "not a sweep config",
        ),
    ] {
        let o = sond(&args);
        refused(&o, &[is, not]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("unknown field"), "{args:?}: {err}");
    }
}
