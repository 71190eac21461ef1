//! `sond sweep run` and `sond sweep merge` end to end: the bundled sweep run whole and as
//! three shards in three processes (each chosen another way: `--shard`, the bundled sbatch
//! script under Slurm's variables, a Kubernetes index), merged to the same summary and front with the same records; and the
//! refusals of a missing, repeated or foreign shard, a missing record and a bad sweep point.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

const SWEEP: &str = "configs/sweeps/sond_lag_noise.json";
const NAME: &str = "sond_lag_noise";
const JOBS: usize = 6;

/// Environment variables given to a process.
type Env = Vec<(&'static str, &'static str)>;

/// The scheduler variables a test must not inherit from wherever it runs.
const SCHEDULER_VARS: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
];

fn command(args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sond"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    c.envs(env.iter().copied());
    c
}

/// Owned arguments as the `&str`s a command takes.
fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

fn sond(args: &[&str]) -> Output {
    command(args, &[]).output().expect("sond runs")
}

fn spawn(args: &[&str], env: &[(&str, &str)]) -> Child {
    command(args, env)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sond starts")
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn refused(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A record without the two fields that legitimately differ between runs: the wall time,
/// and the thread count (the shards run on one thread, the whole sweep on two; the tuner's
/// results do not depend on it, which this test checks too).
fn record(path: &Path) -> String {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["wall_time_s"] = 0.into();
    v["threads"] = 0.into();
    serde_json::to_string_pretty(&v).unwrap()
}

#[test]
fn a_sweep_run_whole_and_as_three_shards_merges_to_the_same_records_and_front() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |s: &str| tmp.path().join(s);
    let text = |p: &Path| p.to_str().unwrap().to_string();
    let (all, s1, s2, s3) = (
        text(&dir("all")),
        text(&dir("s1")),
        text(&dir("s2")),
        text(&dir("s3")),
    );
    let run = |out: &str, threads: &str, extra: &[&'static str]| {
        let mut a = vec!["sweep", "run", SWEEP, "--out", out, "--threads", threads];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    // three processes side by side, each finding its shard another way: --shard, a
    // Kubernetes completion index (here), Slurm's array variables (below)
    let shards: Vec<(Vec<String>, Env)> = vec![
        (run(&s1, "1", &["--shard", "1/3"]), vec![]),
        (
            run(&s3, "1", &["--shards", "3"]),
            vec![("JOB_COMPLETION_INDEX", "2")],
        ),
    ];
    let mut children: Vec<Child> = shards.iter().map(|(a, env)| spawn(&strs(a), env)).collect();
    // and the bundled sbatch script as Slurm runs array task 1 of --array=0-2
    children.insert(
        1,
        Command::new("bash")
            .arg("docs/cluster/sweep.sbatch")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .envs([
                ("SOND", env!("CARGO_BIN_EXE_sond")),
                ("OUT", s2.as_str()),
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
                ("SLURM_CPUS_PER_TASK", "1"),
            ])
            .env_remove("JOB_COMPLETION_INDEX")
            .env_remove("SLURM_ARRAY_TASK_STEP")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("bash runs the sbatch script"),
    );
    let whole = run(&all, "2", &[]);
    ok(&sond(&strs(&whole)), "the whole sweep");
    for (k, c) in children.into_iter().enumerate() {
        ok(&c.wait_with_output().unwrap(), &format!("shard {}", k + 1));
    }
    // each shard ran its jobs only: job i in shard i mod 3 + 1
    for (k, d) in [&s1, &s2, &s3].into_iter().enumerate() {
        let manifest = Path::new(d).join(format!("{NAME}.shard-{}-of-3.json", k + 1));
        assert!(manifest.exists(), "{}", manifest.display());
        for i in 0..JOBS {
            let rec = Path::new(d).join(format!("{NAME}-{i:03}.json"));
            assert_eq!(rec.exists(), i % 3 == k, "{}", rec.display());
        }
    }
    // the same records
    for i in 0..JOBS {
        let name = format!("{NAME}-{i:03}.json");
        let shard_dir = [&s1, &s2, &s3][i % 3];
        assert_eq!(
            record(&Path::new(&all).join(&name)),
            record(&Path::new(shard_dir).join(&name)),
            "{name}"
        );
    }
    // the same summary and front, byte for byte
    let sum_all = text(&dir("all.json"));
    let sum_sharded = text(&dir("sharded.json"));
    ok(
        &sond(&["sweep", "merge", &all, "--out", &sum_all]),
        "merge whole",
    );
    ok(
        &sond(&["sweep", "merge", &s3, &s1, &s2, "--out", &sum_sharded]),
        "merge shards",
    );
    let a = std::fs::read_to_string(&sum_all).unwrap();
    assert_eq!(a, std::fs::read_to_string(&sum_sharded).unwrap());
    let summary: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(summary["jobs"].as_array().unwrap().len(), JOBS);
    let front = summary["front"].as_array().unwrap();
    assert!(!front.is_empty());
    for p in front {
        let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
        let i = p["index"].as_u64().unwrap() as usize;
        assert_eq!(summary["jobs"][i]["figures"]["lag"].as_f64(), Some(x));
        assert_eq!(summary["jobs"][i]["figures"]["noise"].as_f64(), Some(y));
    }
    assert!(dir("sharded_front.svg").exists() && dir("sharded_front.png").exists());

    // refusals, each naming what is wrong
    let out = text(&dir("never.json"));
    let e = refused(&sond(&["sweep", "merge", &s1, &s3, "--out", &out]));
    assert!(
        e.contains("missing") && e.contains(&format!("{NAME}.shard-2-of-3.json")),
        "{e}"
    );
    let e = refused(&sond(&[
        "sweep", "merge", &s1, &s2, &s3, &s1, "--out", &out,
    ]));
    assert!(e.contains("shard 1 of 3") && e.contains("twice"), "{e}");
    let e = refused(&sond(&[
        "sweep", "merge", &all, &s1, &s2, &s3, "--out", &out,
    ]));
    assert!(e.contains("not shards of one sweep"), "{e}");
    // a manifest that pairs a job's index with another file (here outside its directory)
    let manifest = Path::new(&s2).join(format!("{NAME}.shard-2-of-3.json"));
    let original = std::fs::read_to_string(&manifest).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&original).unwrap();
    doc["jobs"][0]["record"] = serde_json::json!("../elsewhere.json");
    std::fs::write(&manifest, doc.to_string()).unwrap();
    let e = refused(&sond(&["sweep", "merge", &s1, &s2, &s3, "--out", &out]));
    assert!(e.contains("its record") && e.contains("elsewhere"), "{e}");
    std::fs::write(&manifest, original).unwrap();
    std::fs::remove_file(Path::new(&s3).join(format!("{NAME}-005.json"))).unwrap();
    let e = refused(&sond(&["sweep", "merge", &s1, &s2, &s3, "--out", &out]));
    assert!(
        e.contains(&format!("{NAME}-005")) && e.contains("is missing"),
        "{e}"
    );
    let e = refused(&sond(&[
        "sweep",
        "merge",
        &text(&dir("nothing")),
        "--out",
        &out,
    ]));
    assert!(e.contains("cannot read"), "{e}");
    assert!(!Path::new(&out).exists());
}

#[test]
fn a_bad_sweep_point_is_named_where_the_sweep_config_writes_it() {
    let tmp = tempfile::tempdir().unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/tune/sond_paper_case1.json");
    let sweep = |grid: serde_json::Value| {
        let path = tmp.path().join("sweep.json");
        let doc = serde_json::json!({
            "schema_version": 1, "name": "bad", "base": base.to_str().unwrap(), "grid": grid
        });
        std::fs::write(&path, doc.to_string()).unwrap();
        let o = sond(&["sweep", "run", path.to_str().unwrap(), "--dry-run"]);
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let cases = [
        (
            serde_json::json!([{"path": "seed", "values": [1]}, {"path": "objective.weights.bogus", "values": [1]}]),
            "grid[1].path",
            "bogus",
        ),
        (
            serde_json::json!([{"path": "seed", "values": [1, -1]}]),
            "grid[0].values[1]",
            "seed",
        ),
        (
            serde_json::json!([{"path": "solver.pso.particles", "values": [20, 0]}]),
            "grid[0].values[1]",
            "particles",
        ),
        (
            serde_json::json!([{"path": "seed", "values": []}]),
            "grid[0].values",
            "at least one",
        ),
        (
            serde_json::json!([{"path": "seed.x", "values": [1]}]),
            "grid[0].path",
            "seed",
        ),
        (
            serde_json::json!([{"path": "seed", "values": [1, 2, 1]}]),
            "jobs bad-000 and bad-002 tune the same config",
            "repeated",
        ),
    ];
    for (grid, at, rule) in cases {
        let (success, err) = sweep(grid.clone());
        assert!(!success, "{grid}");
        assert!(
            err.contains("sweep.json: ") && err.contains(at) && err.contains(rule),
            "{grid}: {err}"
        );
    }
    // and the good one lists its jobs
    let (success, err) = sweep(serde_json::json!([{"path": "seed", "values": [1, 2]}]));
    assert!(success, "{err}");
    assert!(err.contains("2 jobs"), "{err}");
    // values valid only together (a list of two noise tones, and the second's amplitude:
    // alone on the base's one tone, index 1 does not exist) are judged together
    let two = serde_json::json!([
        { "kind": "tone", "amplitude": 0.001, "frequency": 10.0, "phase": 0.0 },
        { "kind": "tone", "amplitude": 0.001, "frequency": 20.0, "phase": 0.0 }
    ]);
    let (success, err) = sweep(serde_json::json!([
        {"path": "objective.scenario.noise", "values": [two]},
        {"path": "objective.scenario.noise[1].amplitude", "values": [0.002, 0.004]}
    ]));
    assert!(success, "{err}");
    assert!(err.contains("2 jobs"), "{err}");
}

/// The bundled Kubernetes Job runs the bundled sweep: an Indexed Job whose `completions` is
/// the `--shards` it gives sond, with arguments the binary accepts (checked by a dry run of
/// its first completion index).
#[test]
fn the_kubernetes_job_runs_the_sweep_in_as_many_shards_as_completions() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cluster/sweep-job.yaml");
    let text = std::fs::read_to_string(path).unwrap();
    let value = |key: &str| {
        text.lines()
            .find_map(|l| l.trim().strip_prefix(&format!("{key}: ")))
            .unwrap_or_else(|| panic!("no {key}"))
            .trim_matches('"')
            .to_string()
    };
    assert_eq!(value("apiVersion"), "batch/v1");
    assert_eq!(value("kind"), "Job");
    assert_eq!(value("completionMode"), "Indexed");
    assert_eq!(value("parallelism"), value("completions"));
    assert_eq!(value("command"), r#"["sond"]"#);
    // the container's arguments: the `- ` items under `args:`
    let args: Vec<String> = text
        .lines()
        .skip_while(|l| l.trim() != "args:")
        .skip(1)
        .filter(|l| !l.trim().starts_with('#'))
        .map_while(|l| l.trim().strip_prefix("- "))
        .map(|a| a.trim_matches('"').to_string())
        .collect();
    assert_eq!(
        args.last().map(String::as_str),
        Some("--resume"),
        "{args:?}"
    );
    let shards = args.iter().position(|a| a == "--shards").expect("--shards");
    assert_eq!(args[shards + 1], value("completions"));
    let mut dry: Vec<&str> = args.iter().map(String::as_str).collect();
    dry.push("--dry-run");
    let o = command(&dry, &[("JOB_COMPLETION_INDEX", "0")])
        .output()
        .unwrap();
    ok(&o, "the Job's arguments");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("shard 1 of {}", value("completions"))),
        "{err}"
    );
}

/// An interrupted shard writes no manifest and exits 130; `--resume` keeps its complete
/// jobs, continues the interrupted one from its checkpoint and runs the rest, ending with
/// the records and the manifest of a shard that was never interrupted.
#[test]
fn an_interrupted_shard_resumes_to_what_an_uninterrupted_one_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    let args = |out: &Path, more: &[&'static str]| {
        let mut a: Vec<String> = ["sweep", "run", SWEEP, "--shard", "2/3", "--threads", "1"]
            .map(String::from)
            .to_vec();
        a.extend(["--out".to_string(), out.to_str().unwrap().to_string()]);
        a.extend(more.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: &[String]| sond(&strs(a));
    ok(&run(&args(&whole, &[])), "the uninterrupted shard");

    // shard 2 of 3 holds jobs 1 and 4: interrupt job 1 once it has logged a few iterations
    let a = args(&cut, &[]);
    let child = spawn(&strs(&a), &[]);
    let log = cut.join(format!("{NAME}-001.log.ndjson"));
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |s| s.lines().count()) < 12 {
        assert!(t0.elapsed().as_secs() < 60, "the job never logged");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let manifest = format!("{NAME}.shard-2-of-3.json");
    assert!(
        !cut.join(&manifest).exists(),
        "an interrupted shard writes no manifest"
    );
    assert!(!cut.join(format!("{NAME}-004.json")).exists());
    let first: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(cut.join(format!("{NAME}-001.json"))).unwrap(),
    )
    .unwrap();
    assert_eq!(
        first["interrupted"], true,
        "the job ended before the signal arrived"
    );

    let o = run(&args(&cut, &["--resume"]));
    ok(&o, "the resumed shard");
    for i in [1, 4] {
        let name = format!("{NAME}-{i:03}.json");
        assert_eq!(
            record(&cut.join(&name)),
            record(&whole.join(&name)),
            "{name}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(cut.join(&manifest)).unwrap(),
        std::fs::read_to_string(whole.join(&manifest)).unwrap()
    );
    // and once more: every job is complete, nothing runs again
    let o = run(&args(&cut, &["--resume"]));
    ok(&o, "the shard resumed again");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("complete already").count(), 2, "{err}");
}
