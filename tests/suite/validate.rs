//! `sond validate`: every planted error of tests/data/bad/ is found, with its field
//! path, in one run; every bundled config and tuned record passes.

use std::process::Command;

fn sond(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

/// Each bad file, its kind and the paths of the errors planted in it (all of them).
const PLANTED: &[(&str, &str, &[&str])] = &[
    (
        "scenario_structure.json",
        "scenario config",
        &[
            "stepp",
            "integrator",
            "methods[0].method.a1",
            "methods[1].method.kind",
            "signal.frequency",
            "noise[0].amplitude",
        ],
    ),
    (
        "scenario_rules.json",
        "scenario config",
        &[
            "step",
            "methods[0].method.tau",
            // two broken rules of one method, both listed
            "methods[5].method.a",
            "methods[5].method.rho",
            "refinement.tolerance",
            "metrics.settle_time",
        ],
    ),
    (
        "tune_structure.json",
        "tuning config",
        &[
            "free[0].lower",
            "objective.weights.itea",
            "objective.scenario.methods[0].method.gamma",
            "solver.kind",
            "seed",
        ],
    ),
    (
        "tune_rules.json",
        "tuning config",
        &["free[0].name", "free[1].upper", "objective.weights"],
    ),
    (
        "controller_structure.json",
        "controller config",
        &[
            "plant.ra_ohm",
            "setpoint.value",
            "mode.kind",
            "dtl_dt",
            "controller.observer.beta9",
        ],
    ),
    (
        "controller_rules.json",
        "controller config",
        &["step", "controller.tracking.rho", "name"],
    ),
    (
        "tuned_structure.json",
        "tuned record",
        &["iterations", "termination", "extra", "tuned.cost"],
    ),
    (
        "tuned_rules.json",
        "tuned record",
        &[
            "schema_version",
            "tuned.parameters.a",
            "config.free[0].upper",
        ],
    ),
    ("malformed.json", "file", &["(file)"]),
    ("unknown_kind.json", "file", &["(top level)"]),
];

/// The `path` of every `  - path: message` line of a file's report.
fn reported(stdout: &str, file: &str) -> Vec<String> {
    let mut lines = stdout.lines().skip_while(|l| !l.contains(file));
    let head = lines
        .next()
        .unwrap_or_else(|| panic!("{file} not reported:\n{stdout}"));
    assert!(head.contains("problem"), "{head}");
    lines
        .take_while(|l| l.starts_with("  - "))
        .map(|l| l[4..].split(": ").next().unwrap().to_string())
        .collect()
}

#[test]
fn every_planted_error_is_found_with_its_path_in_one_run() {
    let files: Vec<String> = PLANTED
        .iter()
        .map(|(f, ..)| format!("tests/data/bad/{f}"))
        .collect();
    let args: Vec<&str> = std::iter::once("validate")
        .chain(files.iter().map(String::as_str))
        .collect();
    let o = sond(&args);
    assert!(!o.status.success(), "bad files must fail");
    let out = String::from_utf8(o.stdout).unwrap();
    for (file, kind, paths) in PLANTED {
        let got = reported(&out, file);
        let head = out.lines().find(|l| l.contains(file)).unwrap();
        assert!(head.contains(kind), "{file}: kind told as `{head}`");
        let mut want: Vec<String> = paths.iter().map(|p| p.to_string()).collect();
        let mut got_sorted = got.clone();
        want.sort();
        got_sorted.sort();
        assert_eq!(got_sorted, want, "{file}:\n{out}");
    }
    assert!(String::from_utf8_lossy(&o.stderr).contains("10 of 10 file(s) have problems"));
}

#[test]
fn every_bundled_config_and_record_is_valid() {
    let mut files = Vec::new();
    for dir in [
        "configs/paper",
        "configs/baselines",
        "configs/tune",
        "configs/iadrc",
        "configs/adrc",
        "configs/sweeps",
        "tuned",
    ] {
        let d = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "json") && !p.to_string_lossy().contains(".log.")
            {
                files.push(p.display().to_string());
            }
        }
    }
    assert!(files.len() >= 10, "{files:?}");
    let args: Vec<&str> = std::iter::once("validate")
        .chain(files.iter().map(String::as_str))
        .collect();
    let o = sond(&args);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        out.lines().filter(|l| l.contains(": ok (")).count(),
        files.len()
    );
}

/// `--set` overrides every file before it is checked, by the commands' own mechanism:
/// it can break a good file (the problem has its path), mend a bad one, and a path it
/// cannot follow is a problem of its own.
#[test]
fn set_overrides_apply_before_the_checks() {
    let o = sond(&[
        "validate",
        "configs/iadrc/paper_pmdc.json",
        "--set",
        "controller.law.k11=-3",
    ]);
    assert!(!o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("with 1 --set override"), "{out}");
    assert_eq!(reported(&out, "paper_pmdc.json"), ["controller.law.k11"]);
    // a structural problem made by --set is found by the schema check
    let o = sond(&[
        "validate",
        "configs/iadrc/paper_pmdc.json",
        "--set",
        "controller.law.k111=1",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success());
    assert_eq!(reported(&out, "paper_pmdc.json"), ["controller.law.k111"]);
    // the three planted rule errors, mended
    let o = sond(&[
        "validate",
        "tests/data/bad/controller_rules.json",
        "--set",
        "step=0.001",
        "--set",
        "controller.tracking.rho=13",
        "--set",
        "name=mended",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(
        out.contains(": ok (controller config") && out.contains("3 --set overrides"),
        "{out}"
    );
    // a path through a number
    let o = sond(&[
        "validate",
        "configs/iadrc/paper_pmdc.json",
        "--set",
        "step.x=1",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success());
    assert_eq!(reported(&out, "paper_pmdc.json"), ["(--set)"]);
    assert!(out.contains("`step` is a value"), "{out}");
    // a tuned record's parameter names contain dots: quoted, they are one segment
    let o = sond(&[
        "validate",
        "tuned/iadrc_pmdc.json",
        "--set",
        r#"tuned.parameters."controller.law.k11"=-3"#,
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{out}");
    assert_eq!(
        reported(&out, "iadrc_pmdc.json"),
        ["tuned.parameters.controller.law.k11"]
    );
    assert!(out.contains("outside its bounds"), "{out}");
    let o = sond(&[
        "validate",
        "tuned/iadrc_pmdc.json",
        "--set",
        r#"tuned.parameters."controller.law.k11"=900"#,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
}
