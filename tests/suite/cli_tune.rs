//! `sond tune`, `sond eval` and `sond plot-log` end to end.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn sond(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The record without the fields that depend on the machine.
fn timeless(mut v: serde_json::Value) -> serde_json::Value {
    v["wall_time_s"] = 0.into();
    v["threads"] = 0.into();
    v
}

fn log_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["elapsed_s"] = 0.into();
            v
        })
        .collect()
}

/// A short run of the built-in default (the README's main job), for speed in debug builds.
const SHORT: [&str; 4] = [
    "--set",
    "solver.pso.iterations=15",
    "--set",
    "solver.polish.iterations=15",
];

#[test]
fn default_tune_writes_a_self_describing_record_and_a_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mut args = vec!["tune", "--out", out];
    args.extend(SHORT);
    let o = sond(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = json(&dir.path().join("sond_paper_case1.json"));
    for key in [
        "schema_version",
        "tool_version",
        "method",
        "tuned",
        "reference",
        "cost_ratio",
        "config",
        "iterations",
        "evaluations",
        "termination",
        "interrupted",
        "wall_time_s",
    ] {
        assert!(rec.get(key).is_some(), "missing {key}");
    }
    assert_eq!(rec["method"], "sond");
    assert_eq!(rec["interrupted"], false);
    for p in ["a", "b", "c", "rho"] {
        assert!(rec["tuned"]["parameters"][p].is_f64(), "{p}");
    }
    // the reference is Table I, and its ITAE is the paper's
    assert_eq!(rec["reference"]["parameters"]["rho"], 19.159814);
    assert!((rec["reference"]["cost"].as_f64().unwrap() - 0.081136).abs() < 1e-6);
    // the tuned cost is never above the reference's here (NM starts... PSO finds better)
    assert!(rec["tuned"]["cost"].as_f64().unwrap() <= rec["reference"]["cost"].as_f64().unwrap());
    assert!(rec["config"]["free"].as_array().unwrap().len() == 3);
    let log = log_lines(&dir.path().join("sond_paper_case1.log.ndjson"));
    assert_eq!(log.len() as u64, rec["iterations"].as_u64().unwrap());
    assert_eq!(log.last().unwrap()["evaluations"], rec["evaluations"]);
    let costs: Vec<f64> = log
        .iter()
        .map(|r| r["best_cost"].as_f64().unwrap())
        .collect();
    assert!(
        costs.windows(2).all(|w| w[1] <= w[0]),
        "best cost never rises"
    );
    // no checkpoint is left behind by a finished run, and no temporary file
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn one_and_two_threads_write_the_same_record_and_log() {
    let runs: Vec<_> = ["1", "2"]
        .iter()
        .map(|t| {
            let dir = tempfile::tempdir().unwrap();
            let mut args = vec![
                "tune",
                "--threads",
                t,
                "--out",
                dir.path().to_str().unwrap(),
            ];
            args.extend(SHORT);
            let o = sond(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let rec = timeless(json(&dir.path().join("sond_paper_case1.json")));
            let log = log_lines(&dir.path().join("sond_paper_case1.log.ndjson"));
            (rec, log, dir)
        })
        .collect();
    assert_eq!(runs[0].0, runs[1].0);
    assert_eq!(runs[0].1, runs[1].1);
}

#[test]
fn ctrl_c_keeps_the_best_and_resume_ends_where_an_uninterrupted_run_does() {
    let long = [
        "--set",
        "solver.pso.iterations=150",
        "--set",
        "solver.polish.iterations=40",
        "--set",
        "stop.stall_iterations=0",
    ];
    let whole = tempfile::tempdir().unwrap();
    let mut args = vec!["tune", "--out", whole.path().to_str().unwrap()];
    args.extend(long);
    assert!(sond(&args).status.success());

    let cut = tempfile::tempdir().unwrap();
    let mut args = vec!["tune", "--out", cut.path().to_str().unwrap()];
    args.extend(long);
    let log = cut.path().join("sond_paper_case1.log.ndjson");
    assert_eq!(
        signalled_run(&args, &log, "-INT"),
        Some(130),
        "an interrupted run exits 130"
    );
    let rec = json(&cut.path().join("sond_paper_case1.json"));
    assert_eq!(
        rec["interrupted"], true,
        "the run finished before the signal arrived"
    );
    assert_eq!(rec["termination"], "interrupted");
    assert!(rec["tuned"]["cost"].is_f64());
    let checkpoint = cut.path().join("sond_paper_case1.checkpoint.json");
    let sealed = std::fs::read_to_string(&checkpoint).unwrap();
    let log_before = std::fs::read_to_string(&log).unwrap();

    let mut args = vec!["tune", "--resume", "--out", cut.path().to_str().unwrap()];
    args.extend(long);
    // Another config is refused, naming what changed, and the log is left as it was.
    let mut changed = args.clone();
    changed.extend(["--set", "objective.weights.itae=2", "--set", "seed=7"]);
    let o = sond(&changed);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("the config changed"), "{err}");
    assert!(err.contains("objective.weights.itae: 1.0 → 2"), "{err}");
    assert!(err.contains("seed: 2026 → 7"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read_to_string(&log).unwrap(), log_before);
    // So is a checkpoint changed by hand (a number of its content), by its checksum.
    let best = json(&checkpoint)["checkpoint"]["best_cost"].to_string();
    std::fs::write(&checkpoint, sealed.replacen(&best, "0.5", 1)).unwrap();
    let o = sond(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("sond_paper_case1.checkpoint.json") && err.contains("checksum"),
        "{err}"
    );
    std::fs::write(&checkpoint, &sealed).unwrap();

    let o = sond(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = timeless(json(&cut.path().join("sond_paper_case1.json")));
    let full = timeless(json(&whole.path().join("sond_paper_case1.json")));
    assert_eq!(resumed, full);
    assert_eq!(
        log_lines(&cut.path().join("sond_paper_case1.log.ndjson")),
        log_lines(&whole.path().join("sond_paper_case1.log.ndjson"))
    );
}

/// plot-log reads a log line by line within a bound: a line of 2 MiB (no record is
/// that long) is refused with its number, before it is held whole.
#[test]
fn plot_log_refuses_an_overlong_line_by_its_number() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("x.log.ndjson");
    let mut text = String::from("\n");
    text.push_str(&"x".repeat(2 << 20));
    text.push('\n');
    std::fs::write(&log, text).unwrap();
    let o = sond(&["plot-log", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 2: longer than 1048576 bytes"), "{err}");
}

#[test]
fn eval_and_plot_log_read_what_tune_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["tune", "--out", dir.path().to_str().unwrap()];
    args.extend(SHORT);
    assert!(sond(&args).status.success());
    let rec = dir.path().join("sond_paper_case1.json");
    let o = sond(&["eval", "--json", rec.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let written = json(&rec);
    assert_eq!(
        v[0]["tuned"]["cost"], written["tuned"]["cost"],
        "eval re-simulates the same cost"
    );
    assert_eq!(v[0]["reference"]["cost"], written["reference"]["cost"]);
    let o = sond(&[
        "plot-log",
        dir.path()
            .join("sond_paper_case1.log.ndjson")
            .to_str()
            .unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for ext in ["svg", "png"] {
        let f = dir
            .path()
            .join(format!("sond_paper_case1.convergence.{ext}"));
        assert!(
            std::fs::metadata(&f).unwrap().len() > 10_000,
            "{}",
            f.display()
        );
    }
    // the reference set's cost from the record beside the log, on a log axis
    let svg = std::fs::read_to_string(dir.path().join("sond_paper_case1.convergence.svg")).unwrap();
    let reference = written["reference"]["cost"].as_f64().unwrap();
    assert!(
        svg.contains(&format!("reference {reference:.3e}")),
        "no reference line"
    );
    assert!(svg.contains("e-2"), "log-axis ticks in scientific notation");
}

#[test]
fn tune_config_errors_name_the_field() {
    let cases = [
        (
            "free.0.name=gamma",
            "free[0].name",
            "not a parameter of sond",
        ),
        (
            "free.0.lower=-1",
            "free[0].lower",
            "must be > 0 on a log scale",
        ),
        ("free.1.upper=0.0001", "free[1].upper", "must be > lower"),
        (
            "objective.weights.itae=0",
            "objective.weights",
            "at least one weight",
        ),
        (
            "solver.pso.particles=1",
            "solver.pso.particles",
            "must be ≥ 2",
        ),
        (
            "objective.scenario.methods.0.method.a=1.5",
            "objective.scenario.methods[0].method.a",
            "0 < a < 1",
        ),
        (
            "solver.kind=annealing",
            "solver",
            "unknown variant `annealing`",
        ),
    ];
    for (set, field, rule) in cases {
        let o = sond(&["tune", "--set", set, "--out", "/nonexistent/never-written"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{set}: {err}");
        assert!(err.contains("sond_paper_case1.json"), "{set}: {err}");
        assert!(err.contains(field) && err.contains(rule), "{set}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = sond(&[
        "tune",
        "--resume",
        "--out",
        "/tmp/sond-no-such-dir-for-resume",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("cannot read the checkpoint"),
        "{err}"
    );
    // a flag that does not exist is a usage error
    assert_eq!(sond(&["tune", "--no-such-flag"]).status.code(), Some(2));
}

/// A run in which every candidate fails (here: every one is refused by `max_step_wn`)
/// exits 3, and its record says `diverged`, with no convergence verdict for either set.
#[test]
fn a_run_whose_every_candidate_diverged_exits_3_and_is_not_converged() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mut args = vec!["tune", "--out", out, "--set", "objective.max_step_wn=1e-9"];
    args.extend(SHORT);
    let o = sond(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("every candidate failed"), "{err}");
    let rec = json(&dir.path().join("sond_paper_case1.json"));
    assert_eq!(rec["termination"], "diverged");
    assert_eq!(rec["interrupted"], false);
    for set in ["tuned", "reference"] {
        assert!(rec[set]["cost"].is_null(), "{set}");
        assert!(rec[set]["converged"].is_null(), "{set}");
        assert!(
            !rec[set]["convergence"]
                .as_str()
                .unwrap()
                .starts_with("converged"),
            "{set}"
        );
    }
}

/// A result that cannot be written (its path is taken by a directory) exits 3.
#[test]
fn a_result_that_cannot_be_written_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let blocked = dir.path().join("sond_paper_case1.json");
    std::fs::create_dir(&blocked).unwrap();
    std::fs::write(blocked.join("keep"), "x").unwrap();
    let mut args = vec!["tune", "--out", dir.path().to_str().unwrap()];
    args.extend(SHORT);
    let o = sond(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("the run failed") && err.contains("sond_paper_case1.json"),
        "{err}"
    );
}

/// The tuned record names its config by the hash its checkpoints carry.
#[test]
fn the_record_carries_the_config_hash() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["tune", "--out", dir.path().to_str().unwrap()];
    args.extend(SHORT);
    assert!(sond(&args).status.success());
    let rec = json(&dir.path().join("sond_paper_case1.json"));
    let hash = rec["config_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 64);
    // another config (one weight) gives another hash; the description does not count
    let mut other = args.clone();
    other.extend(["--set", "description=changed"]);
    let dir2 = tempfile::tempdir().unwrap();
    other[2] = dir2.path().to_str().unwrap();
    assert!(sond(&other).status.success());
    assert_eq!(
        json(&dir2.path().join("sond_paper_case1.json"))["config_hash"],
        hash
    );
    other.extend(["--set", "objective.weights.itae=2"]);
    assert!(sond(&other).status.success());
    assert_ne!(
        json(&dir2.path().join("sond_paper_case1.json"))["config_hash"],
        hash
    );
}

/// The main job (README's first command, `sond tune` on its default) writes what is
/// bundled in `tuned/`: a change to the arithmetic that moves the swarm's path must come
/// with the bundled records (and the docs/results.md tables made from them) run again.
#[test]
fn the_default_tune_reproduces_the_bundled_record() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&["tune", "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = timeless(json(&dir.path().join("sond_paper_case1.json")));
    let bundled = timeless(json(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tuned/sond_paper_case1.json"),
    ));
    assert_eq!(
        got["tuned"], bundled["tuned"],
        "tuned/sond_paper_case1.json is stale: run `sond tune` and docs/results.md's `sond eval ... --markdown`"
    );
    assert_eq!(got["iterations"], bundled["iterations"]);
    assert_eq!(got["evaluations"], bundled["evaluations"]);
}

/// A short run of the bundled recorded-noise tune.
const RECORDED: &str = "configs/tune/sond_recorded_noise.json";
const SHORT_RECORDED: [&str; 4] = [
    "--set",
    "solver.pso.iterations=8",
    "--set",
    "solver.polish.iterations=8",
];

/// The bundled encoder record's noise column, read here (not by sond's parser).
fn encoder_samples() -> Vec<f64> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/records/encoder_noise.csv"),
    )
    .unwrap();
    let mut rows = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty());
    assert_eq!(rows.next(), Some("t,noise"));
    rows.map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

fn tune_record(
    config: &str,
    threads: &str,
    extra: &[&str],
) -> (serde_json::Value, Vec<serde_json::Value>) {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec![
        "tune",
        config,
        "--threads",
        threads,
        "--out",
        dir.path().to_str().unwrap(),
    ];
    args.extend(SHORT_RECORDED);
    args.extend(extra);
    let o = sond(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("held-out noise seeds 4 (not tuned on)"),
        "{stdout}"
    );
    (
        timeless(json(&dir.path().join("sond_recorded_noise.json"))),
        log_lines(&dir.path().join("sond_recorded_noise.log.ndjson")),
    )
}

#[test]
fn a_recorded_noise_tune_is_the_tune_of_its_samples_given_inline_on_any_thread_count() {
    let (one, log1) = tune_record(RECORDED, "1", &[]);
    let (two, log2) = tune_record(RECORDED, "2", &[]);
    assert_eq!(one, two, "1 and 2 threads");
    assert_eq!(log1, log2);

    // The same samples as an explicit trace, in a config written elsewhere.
    let mut config = json(&Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED));
    config["objective"]["scenario"]["noise"][0] = serde_json::json!({
        "kind": "trace", "rate": 10000.0, "samples": encoder_samples()
    });
    let dir = tempfile::tempdir().unwrap();
    let inline = dir.path().join("inline.json");
    std::fs::write(&inline, config.to_string()).unwrap();
    let (trace, _) = tune_record(inline.to_str().unwrap(), "2", &[]);
    let close = |a: &serde_json::Value, b: &serde_json::Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{what}: {a} vs {b}");
    };
    for side in ["tuned", "reference"] {
        for (name, v) in one[side]["parameters"].as_object().unwrap() {
            close(v, &trace[side]["parameters"][name], name);
        }
        close(&one[side]["cost"], &trace[side]["cost"], "cost");
    }
    for f in ["tuned_cost", "reference_cost"] {
        close(&one["held_out"][f], &trace["held_out"][f], f);
    }
    assert_eq!(one["iterations"], trace["iterations"]);

    // The record names its file relative to its own directory, with the file's hash.
    let noise = &one["config"]["objective"]["scenario"]["noise"][0];
    assert_eq!(noise["sha256"].as_str().map(str::len), Some(64), "{noise}");

    // The held-out figure is the one `sond compare` gives the reference on window 4.
    let mut scenario = json(&Path::new(env!("CARGO_MANIFEST_DIR")).join(RECORDED))["objective"]
        ["scenario"]
        .clone();
    scenario["noise"][0] = config["objective"]["scenario"]["noise"][0].clone();
    let file = dir.path().join("scenario.json");
    std::fs::write(&file, scenario.to_string()).unwrap();
    let o = sond(&[
        "compare",
        file.to_str().unwrap(),
        "--set",
        "noise_seed=4",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    close(
        &rows["rows"][0]["mse"],
        &one["held_out"]["reference_cost"],
        "held-out reference MSE",
    );
}

#[test]
fn a_bad_recorded_noise_is_refused_naming_the_field_and_the_rule() {
    let refused = |extra: &[&str], want: &[&str]| {
        let mut args = vec!["tune", RECORDED, "--out", "/nonexistent/never-written"];
        args.extend(extra);
        let o = sond(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        for w in want {
            assert!(err.contains(w), "missing `{w}` in: {err}");
        }
    };
    refused(
        &["--set", "objective.scenario.noise[0].file=missing.csv"],
        &[
            "objective.scenario.noise[0].file: cannot read the record",
            "missing.csv",
        ],
    );
    refused(
        &["--set", "objective.scenario.noise[0].column=speed"],
        &[
            "objective.scenario.noise[0].column",
            "no column `speed` (the record has t, noise)",
        ],
    );
    refused(
        &["--set", "objective.scenario.noise[0].sha256=00"],
        &[
            "objective.scenario.noise[0].sha256: the record",
            "the file changed",
        ],
    );
    refused(
        &[
            "--set",
            r#"objective.scenario.mode={"kind": "continuous"}"#,
            "--set",
            "objective.scenario.step=0.0001",
        ],
        &[
            "objective.scenario.noise[0].kind: a recorded noise has a sample rate (10000 Hz)",
            "sampled-data mode",
        ],
    );
    refused(
        &["--set", "objective.scenario.mode.ts=0.00025"],
        &["objective.scenario.mode.ts: 0.00025 s is not a whole multiple"],
    );
    refused(
        &["--set", "objective.scenario.horizon=2"],
        &[
            "objective.scenario.noise[0].offset: the record has 16384 samples",
            "needs 20001",
        ],
    );
    refused(
        &["--set", "objective.noise_seeds=[1, 5]"],
        &["objective.noise_seeds[1]: 5: the scenario's noise record gives 4 window(s)"],
    );
    refused(
        &["--set", "objective.holdout_seeds=[2]"],
        &["objective.holdout_seeds[0]: 2 is also a training seed"],
    );
    // with a hop shorter than a window, window 4 shares samples with window 3
    refused(
        &["--set", "objective.scenario.noise[0].hop=100"],
        &["objective.holdout_seeds[0]: window 4 shares samples with training window 1"],
    );
}

/// A measured signal: a 1 Hz sine and its derivative sampled at 1 kHz, computed as
/// `Signal::Sine` computes them, in a record beside the configs.
fn write_sine_record(dir: &Path) {
    use std::f64::consts::TAU;
    let mut text = String::from("# a 1 Hz sine and its derivative\nt,y,dy\n");
    for k in 0..=2100 {
        let t = k as f64 * 0.001;
        let (y, dy) = (
            (TAU * 1.0 * t + 0.0).sin(),
            TAU * 1.0 * (TAU * 1.0 * t + 0.0).cos(),
        );
        text.push_str(&format!("{t:?},{y:?},{dy:?}\n"));
    }
    std::fs::write(dir.join("sine.csv"), text).unwrap();
}

fn scenario_with(signal: serde_json::Value) -> serde_json::Value {
    serde_json::json!({
        "name": "measured", "signal": signal,
        "noise": [{"kind": "band_limited", "rms": 0.01, "f_low": 0, "f_high": 499, "lines": 200}],
        "mode": {"kind": "sampled", "ts": 0.002}, "horizon": 2.0,
        "methods": [{"method": {"kind": "linear_td", "wn": 60, "zeta": 1}},
                    {"method": {"kind": "sond", "a": 0.958128, "b": 128.13044, "c": 0.03758384, "rho": 19.159814}}]
    })
}

#[test]
fn a_measured_signal_with_its_derivative_gives_the_figures_of_the_signal_it_samples() {
    let dir = tempfile::tempdir().unwrap();
    write_sine_record(dir.path());
    let measured = scenario_with(serde_json::json!(
        {"kind": "recorded", "file": "sine.csv", "column": "y", "derivative_column": "dy"}));
    let exact = scenario_with(serde_json::json!({"kind": "sine", "amplitude": 1, "frequency": 1}));
    let figures = |doc: &serde_json::Value, name: &str| {
        let file = dir.path().join(name);
        std::fs::write(&file, doc.to_string()).unwrap();
        let o = sond(&["compare", file.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["rows"].as_array().unwrap().clone()
    };
    let (a, b) = (
        figures(&measured, "measured.json"),
        figures(&exact, "exact.json"),
    );
    for (ra, rb) in a.iter().zip(&b) {
        for index in ["mse", "iae", "itae", "itse", "fidelity", "total_variation"] {
            let (x, y) = (ra[index].as_f64().unwrap(), rb[index].as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * y.abs(),
                "{}: {index} {x} vs {y}",
                ra["method"]
            );
        }
    }
    // a continuous scenario and a record too short are refused naming the field
    let mut continuous = measured.clone();
    continuous["mode"] = serde_json::json!({"kind": "continuous"});
    continuous["step"] = 0.001.into();
    let file = dir.path().join("continuous.json");
    std::fs::write(&file, continuous.to_string()).unwrap();
    let o = sond(&["compare", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("signal.kind: a measured signal has a sample rate (1000 Hz)"),
        "{err}"
    );
    let mut long = measured.clone();
    long["horizon"] = 4.0.into();
    std::fs::write(&file, long.to_string()).unwrap();
    let o = sond(&["compare", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("horizon: signal (a measured signal): the record has 2101 samples"),
        "{err}"
    );
}

#[test]
fn a_measured_signal_without_a_derivative_tunes_on_the_ground_truth_free_objective_only() {
    let dir = tempfile::tempdir().unwrap();
    write_sine_record(dir.path());
    let mut scenario =
        scenario_with(serde_json::json!({"kind": "recorded", "file": "sine.csv", "column": "y"}));
    scenario["methods"] =
        serde_json::json!([{"method": {"kind": "linear_td", "wn": 60, "zeta": 1}}]);
    let config = |weights: serde_json::Value| {
        serde_json::json!({
            "name": "free", "objective": {"kind": "differentiator", "scenario": scenario,
                "weights": weights, "gamma_rule": {"cutoff_hz": 1.0}},
            "free": [{"name": "wn", "lower": 5, "upper": 500, "log": true}],
            "solver": {"kind": "nelder_mead", "nm": {"iterations": 40}}
        })
    };
    let file = dir.path().join("free.json");
    std::fs::write(
        &file,
        config(serde_json::json!({"fidelity": 1, "mse": 1})).to_string(),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = sond(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("objective.weights.mse: 1: the scenario's signal has no reference derivative"),
        "{err}"
    );
    std::fs::write(
        &file,
        config(serde_json::json!({"fidelity": 1})).to_string(),
    )
    .unwrap();
    let o = sond(&[
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("ground-truth-free: no true derivative used"),
        "{text}"
    );
    let record = json(&out.join("free.json"));
    let b = &record["tuned"]["breakdown"];
    assert!(
        b["fidelity"].is_number() && b["tv"].is_number() && b.get("mse").is_none(),
        "{b}"
    );
    // the record names the signal's file relative to its own directory
    assert_eq!(
        record["config"]["objective"]["scenario"]["signal"]["file"],
        "../sine.csv"
    );
    let o = sond(&["eval", out.join("free.json").to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_readme_shows_what_the_bundled_recorded_noise_tune_prints() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&["tune", RECORDED, "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let guide =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/guide.md"))
            .unwrap();
    let shown: Vec<&str> = printed
        .lines()
        .filter(|l| l.starts_with("  cost ") || l.starts_with("  held-out"))
        .collect();
    assert_eq!(shown.len(), 3, "{printed}");
    for line in shown {
        assert!(readme.contains(line), "README.md lacks `{line}`");
        assert!(guide.contains(line), "docs/guide.md lacks `{line}`");
    }
}

#[test]
fn tune_without_out_writes_a_working_directory_not_the_repositorys_records() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["tune"];
    args.extend(SHORT);
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(&args)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.path().join("out/sond_paper_case1.json").exists());
    assert!(
        !dir.path().join("tuned").exists(),
        "tuned/ is written only with --out tuned"
    );
}

#[test]
fn without_a_terminal_progress_is_a_plain_line_and_the_log_names_the_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec![
        "tune",
        "--out",
        dir.path().to_str().unwrap(),
        "--progress-every",
        "0.000001",
    ];
    args.extend(SHORT);
    let o = sond(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err
        .lines()
        .find(|l| l.starts_with("progress: iteration "))
        .unwrap_or_else(|| panic!("no progress line in: {err}"));
    // 15 PSO + 15 polish iterations allowed by the solver
    assert!(
        line.contains("of at most 30 (pso)") || line.contains("of at most 30 (nelder_mead)"),
        "{line}"
    );
    assert!(line.contains("s to go"), "{line}");
    for rec in log_lines(&dir.path().join("sond_paper_case1.log.ndjson")) {
        assert_eq!(rec["parameter_names"], serde_json::json!(["b", "c", "rho"]));
    }
    // max_evaluations cuts the iterations the progress counts on
    let mut args = vec![
        "tune",
        "--out",
        dir.path().to_str().unwrap(),
        "--progress-every",
        "0.000001",
        "--set",
        "stop.max_evaluations=200",
    ];
    args.extend(SHORT);
    let o = sond(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("of at most 5 (pso)"), "{err}");
}

/// `sond design` on a short budget: every chosen family tuned on the same config, ranked by
/// tuned cost, one record each (which `sond validate` admits) and a summary; the ranking and
/// every number are the same bit for bit on 1 and 2 threads; `--summary` prints the table
/// again from the summary.
#[test]
fn design_ranks_every_family_the_same_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str| {
        let out = dir.path().join(format!("t{threads}"));
        let o = sond(&[
            "design",
            "configs/tune/design_noise_spectrum.json",
            "--families",
            "sond,linear_td,savgol,butterworth,kalman",
            "--set",
            "objective.scenario.horizon=0.5",
            "--set",
            "objective.noise_seeds=[1,2]",
            "--set",
            "objective.holdout_seeds=[5]",
            "--set",
            "solver.pso.particles=6",
            "--set",
            "solver.pso.iterations=4",
            "--set",
            "solver.polish.iterations=4",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let table = String::from_utf8(o.stdout).unwrap();
        let mut s = json(&out.join("design_noise_spectrum.design.json"));
        for f in s["families"].as_array_mut().unwrap() {
            f["wall_time_s"] = 0.into();
            f["record"] = f["record"]
                .as_str()
                .unwrap()
                .replace(&format!("t{threads}"), "t")
                .into();
        }
        (out, table, s)
    };
    let (out1, table1, s1) = run("1");
    let (_, table2, s2) = run("2");
    assert_eq!(s1, s2, "the design differs between 1 and 2 threads");
    assert_eq!(table1, table2);
    let fams = s1["families"].as_array().unwrap();
    let names: Vec<&str> = fams.iter().map(|f| f["family"].as_str().unwrap()).collect();
    assert_eq!(names.len(), 5, "{names:?}");
    let costs: Vec<f64> = fams.iter().map(|f| f["cost"].as_f64().unwrap()).collect();
    assert!(
        costs.windows(2).all(|w| w[0] <= w[1]),
        "not ranked: {costs:?}"
    );
    for f in fams {
        assert!(f["held_out_cost"].as_f64().is_some(), "{f}");
        let name = f["family"].as_str().unwrap();
        let record = out1.join(format!("design_noise_spectrum_{name}.json"));
        let r = json(&record);
        assert_eq!(r["method"], name);
        assert_eq!(r["tuned"]["cost"], f["cost"]);
        let v = sond(&["validate", record.to_str().unwrap()]);
        assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    }
    assert!(
        table1.contains("rank") && table1.contains("kalman"),
        "{table1}"
    );
    let again = sond(&[
        "design",
        "--summary",
        out1.join("design_noise_spectrum.design.json")
            .to_str()
            .unwrap(),
    ]);
    assert!(again.status.success());
    assert_eq!(String::from_utf8(again.stdout).unwrap(), table1);
}

/// On a continuous scenario the discrete-time filters are not tuned, each with its reason,
/// and an unknown family is refused naming the list.
#[test]
fn design_says_why_a_family_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "design",
        "configs/tune/sond_noise_spectrum.json",
        "--families",
        "linear_td,kalman",
        "--set",
        "objective.scenario.horizon=0.2",
        "--set",
        "solver.pso.iterations=2",
        "--set",
        "solver.polish.iterations=2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains("kalman: not tuned: kalman is a discrete-time filter: it runs only in sampled-data mode"),
        "{table}"
    );
    let o = sond(&[
        "design",
        "configs/tune/sond_noise_spectrum.json",
        "--families",
        "sond,nope",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--families: `nope` is not a family"), "{err}");
}

/// `sond design` refuses what it cannot mean: a family named twice, a config whose own
/// method index is wrong (an error, not every family skipped).
#[test]
fn design_refuses_a_repeated_family_and_a_bad_config() {
    let o = sond(&[
        "design",
        "configs/tune/design_noise_spectrum.json",
        "--families",
        "kalman,kalman",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`kalman` is named twice"), "{err}");
    let o = sond(&[
        "design",
        "configs/tune/design_noise_spectrum.json",
        "--set",
        "objective.method=3",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("objective.method"), "{err}");
}

/// `sond front`: per family, one tune per λ on lag + λ·noise; the front's lag grows and its
/// noise error falls as λ grows (for the one-parameter Kalman filter, whose tune finds its
/// optimum), the config's reference (Table I's SOND, though its family is not among those
/// run) is placed with a verdict, and the front is written as JSON and a plot.
#[test]
fn front_trades_lag_for_noise_and_places_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let o = sond(&[
        "front",
        "configs/tune/design_noise_spectrum.json",
        "--families",
        "linear_td,kalman",
        "--points",
        "3",
        "--set",
        "objective.scenario.horizon=0.5",
        "--set",
        "objective.noise_seeds=[1,2]",
        "--set",
        "objective.holdout_seeds=[]",
        "--set",
        "solver.pso.particles=8",
        "--set",
        "solver.pso.iterations=10",
        "--set",
        "solver.polish.iterations=30",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let f = json(&dir.path().join("design_noise_spectrum.front.json"));
    let reference = f["reference"].as_array().expect("the reference is placed");
    assert!(reference[0].as_f64().unwrap() > 0.0 && reference[1].as_f64().unwrap() > 0.0);
    let fams = f["families"].as_array().unwrap();
    assert_eq!(fams.len(), 2);
    for fam in fams {
        assert_eq!(fam["points"].as_array().unwrap().len(), 3, "{fam}");
        assert!(fam["verdict"].as_str().is_some(), "{fam}");
    }
    let kalman = &fams[1]["points"];
    let at = |i: usize, k: &str| kalman[i][k].as_f64().unwrap();
    for i in 0..2 {
        assert!(at(i, "lambda") < at(i + 1, "lambda"));
        assert!(
            at(i, "lag") <= at(i + 1, "lag"),
            "lag falls as λ grows: {kalman}"
        );
        assert!(
            at(i, "noise") >= at(i + 1, "noise"),
            "noise grows as λ grows: {kalman}"
        );
    }
    assert!(
        text.contains("reference (the config's own parameters)"),
        "{text}"
    );
    assert!(dir.path().join("design_noise_spectrum_front.png").exists());
    // every point is a tuned record the other commands read
    let r = kalman[0]["record"].as_str().unwrap();
    let v = sond(&["validate", r]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
}

/// `sond sensitivity` at Table I's SOND (the paper's case 1, its step): the SOND runs in its
/// linear region there, so its estimate depends on b and c only through b/c (g_b = −g_c) and
/// not on a: both ln a and ln b + ln c are ridges of every index, as the linearisation says;
/// and the point is not stationary for the ITAE (the bundled tune moves it).
#[test]
fn sensitivity_finds_the_sonds_ridges_at_table_one() {
    let o = sond(&[
        "sensitivity",
        "configs/tune/sond_paper_case1.json",
        "--free",
        "a,b,c,rho",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["parameters"], serde_json::json!(["a", "b", "c", "rho"]));
    let indices = v["indices"].as_array().unwrap();
    let itae = indices.iter().find(|i| i["index"] == "itae").unwrap();
    assert_eq!(itae["stationary"], false);
    for s in indices {
        let g: Vec<f64> = s["gradient"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            (g[1] + g[2]).abs() <= 1e-3 * g[1].abs().max(1e-6),
            "{}: {g:?}",
            s["index"]
        );
        // the two weakest directions (largest |λ| first) lie three decades and more below the
        // strongest, in the span of ln a and ln b + ln c (v_b ≈ v_c, no ρ); the MSE's second
        // and third eigenvalues are as small and nearly equal, so its weak directions mix
        // with a third one and only the b/c relation is checked for it
        if s["index"] == "mse" {
            continue;
        }
        let dirs = s["directions"].as_array().unwrap();
        let top = dirs[0]["eigenvalue"].as_f64().unwrap().abs();
        for d in &dirs[2..] {
            let r: Vec<f64> = d["vector"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert!(
                d["eigenvalue"].as_f64().unwrap().abs() <= 1e-3 * top,
                "{}: {d}",
                s["index"]
            );
            assert!(
                (r[1] - r[2]).abs() < 0.05 && r[3].abs() < 0.05,
                "{}: {r:?}",
                s["index"]
            );
        }
        // and for the ITAE (the tuned objective) both are marked as ridges
        if s["index"] == "itae" {
            assert!(dirs[2..].iter().all(|d| d["ridge"] == true), "{dirs:?}");
        }
    }
    let o = sond(&[
        "sensitivity",
        "configs/tune/sond_paper_case1.json",
        "--free",
        "nope",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("`nope` is not a parameter of sond"));
    let o = sond(&[
        "sensitivity",
        "configs/tune/sond_paper_case1.json",
        "--at",
        "tuned",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a tuned record"));
    // a tuned record, at its tuned set: the cost there is the record's, also when --free
    // names only some of the parameters (the others stay at their tuned values)
    for free in [None, Some("rho")] {
        let mut args = vec![
            "sensitivity",
            "tuned/sond_paper_case1.json",
            "--at",
            "tuned",
            "--json",
        ];
        if let Some(f) = free {
            args.extend(["--free", f]);
        }
        let o = sond(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let record = json(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tuned/sond_paper_case1.json"
        )));
        let (got, want) = (
            v["indices"][0]["value"].as_f64().unwrap(),
            record["tuned"]["cost"].as_f64().unwrap(),
        );
        assert!(
            (got - want).abs() <= 1e-12 * want,
            "--free {free:?}: {got} vs {want}"
        );
    }
    let o = sond(&[
        "sensitivity",
        "tuned/sond_paper_case1.json",
        "--set",
        "seed=1",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--set"));
}

/// Start `sond args`, send it `signal` (`-INT`, `-TERM`) once its log has 12 lines, and
/// give its exit code.
fn signalled_run(args: &[&str], log: &Path, signal: &str) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::fs::read_to_string(log).map_or(0, |s| s.lines().count()) < 12 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run never logged"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait().unwrap().code()
}

/// SIGTERM (a Slurm preemption, a Kubernetes pod's stop, `kill`) stops a run as Ctrl-C
/// does: the best so far written, marked interrupted, exit 130, a checkpoint to resume.
#[test]
fn sigterm_stops_a_run_as_ctrl_c_does() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let args = [
        "tune",
        "--out",
        out,
        "--set",
        "solver.pso.iterations=150",
        "--set",
        "stop.stall_iterations=0",
    ];
    let log = dir.path().join("sond_paper_case1.log.ndjson");
    assert_eq!(
        signalled_run(&args, &log, "-TERM"),
        Some(130),
        "a stopped run exits 130"
    );
    let rec = json(&dir.path().join("sond_paper_case1.json"));
    assert_eq!(rec["termination"], "interrupted");
    assert!(dir.path().join("sond_paper_case1.checkpoint.json").exists());
}
