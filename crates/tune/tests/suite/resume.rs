//! Resume integrity: a checkpoint is resumed only by the config that wrote it (every
//! field of a tuning config changed between a stop and a resume is refused, by name), and a
//! damaged, tampered, old or ill-fitting checkpoint is refused with a message, never a panic.

use serde_json::Value;
use tune::integrity::{canonical_text, open, seal, sha256_hex};
use tune::{Checkpoint, Flow, Job, LogRecord, Monitor, Termination, TuneSpec};

/// The bundled case-1 config with a tiny budget, as JSON.
fn base_doc() -> Value {
    let mut doc: Value = serde_json::from_str(include_str!(
        "../../../../configs/tune/sond_paper_case1.json"
    ))
    .unwrap();
    doc["solver"]["pso"]["particles"] = 6.into();
    doc["solver"]["pso"]["iterations"] = 4.into();
    doc["solver"]["polish"]["iterations"] = 4.into();
    doc
}

fn job(doc: &Value) -> Result<Job, String> {
    let spec: TuneSpec = serde_json::from_value(doc.clone()).map_err(|e| e.to_string())?;
    spec.validate().map_err(|p| format!("{p:?}"))
}

/// Interrupts at iteration 2 and keeps the sealed text of the checkpoint it is handed.
#[derive(Default)]
struct StopAt2 {
    sealed: Option<String>,
}

impl Monitor for StopAt2 {
    fn iteration(&mut self, rec: &LogRecord) -> Flow {
        if rec.iteration == 2 {
            Flow::Interrupt
        } else {
            Flow::Continue
        }
    }
    fn checkpoint(&mut self, ck: &Checkpoint) -> Result<(), String> {
        self.sealed = Some(seal(ck).map_err(|e| e.to_string())?);
        Ok(())
    }
}

fn pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
}

/// The sealed checkpoint of a run of `doc` stopped at iteration 2.
fn stopped(doc: &Value) -> String {
    let job = job(doc).unwrap();
    let mut m = StopAt2::default();
    let out = job.run().start(&pool(), &mut m).unwrap();
    assert_eq!(out.termination, Termination::Interrupted);
    m.sealed.expect("a checkpoint at the interrupt")
}

/// Every leaf of `v` with its path, written as the refusal writes it.
fn leaves(at: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let here = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                leaves(&here, x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(&format!("{at}[{i}]"), x, out);
            }
        }
        leaf => out.push((at.to_string(), leaf.clone())),
    }
}

/// `doc` with the leaf at `path` (as [`leaves`] writes it) set to `value`.
fn with(doc: &Value, path: &str, value: Value) -> Value {
    let mut doc = doc.clone();
    let mut node = &mut doc;
    for seg in path.split('.') {
        let (key, indices) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        node = &mut node[key];
        for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            node = &mut node[idx.parse::<usize>().unwrap()];
        }
    }
    *node = value;
    doc
}

/// Other values a leaf could take, in the order tried (the first the config accepts is used).
fn alternatives(v: &Value) -> Vec<Value> {
    match v {
        Value::Number(n) if n.is_u64() => {
            let x = n.as_u64().unwrap();
            vec![(x + 1).into(), x.saturating_sub(1).into()]
        }
        Value::Number(n) => {
            let x = n.as_f64().unwrap();
            [x * 0.8, x * 1.25, x + 1.0, x - 1.0, 0.5]
                .into_iter()
                .map(Value::from)
                .collect()
        }
        Value::String(s) => ["rk4", "euler", "b", "c", "rho", "a", "other"]
            .into_iter()
            .filter(|t| t != s)
            .map(Value::from)
            .collect(),
        Value::Bool(b) => vec![(!b).into()],
        _ => vec![],
    }
}

/// A change of any field between the stop and the resume is refused, and the refusal names
/// the field with its old and new value; only the two descriptions may change. A field
/// with no other valid value is listed (the config refuses any change of it on its own).
#[test]
fn every_field_changed_between_a_stop_and_a_resume_is_refused_by_name() {
    let doc = base_doc();
    let ck = open(&stopped(&doc)).unwrap();
    job(&doc)
        .unwrap()
        .run()
        .check(&ck)
        .expect("the same config resumes");

    let mut all = Vec::new();
    leaves("", &doc, &mut all);
    assert!(all.len() > 40, "{} leaves", all.len());
    let mut refused = 0;
    let mut unchangeable = Vec::new();
    for (path, value) in &all {
        let mut candidates: Vec<Value> = alternatives(value)
            .into_iter()
            .filter(|alt| alt != value)
            .map(|alt| with(&doc, path, alt))
            .collect();
        if let Some(i) = path
            .strip_prefix("free[")
            .and_then(|p| p.strip_suffix("].name"))
        {
            // another parameter needs bounds inside its own range: `a` of (0, 1)
            let a = serde_json::json!({"name": "a", "lower": 0.9, "upper": 0.99, "log": false});
            candidates.push(with(&doc, &format!("free[{i}]"), a));
        }
        let Some((changed, job)) = candidates
            .into_iter()
            .find_map(|d| job(&d).ok().map(|j| (d, j)))
        else {
            unchangeable.push(path.clone());
            continue;
        };
        assert_ne!(changed, doc);
        let verdict = job.run().check(&ck);
        if path == "description" || path == "objective.scenario.description" {
            verdict.unwrap_or_else(|e| panic!("{path} is free text, yet: {e}"));
            continue;
        }
        let e = match verdict {
            Ok(()) => panic!("{path} changed, yet the checkpoint was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("the config changed") && e.contains(&format!("{path}: ")),
            "{path}: {e}"
        );
        refused += 1;
    }
    // Values the validation allows only one of: versions, tags, the method's index (the
    // scenario has one method); `free[i].name` can become another parameter of the SOND.
    assert_eq!(
        unchangeable,
        [
            "objective.kind",
            "objective.method",
            "objective.scenario.methods[0].method.kind",
            "objective.scenario.noise[0].kind",
            "objective.scenario.schema_version",
            "objective.scenario.signal.kind",
            "schema_version",
            "solver.kind",
        ]
    );
    assert_eq!(refused + unchangeable.len() + 2, all.len());

    // A field the file leaves to its default is in the canonical config too.
    let more = with(
        &doc,
        "stop",
        serde_json::json!({"stall_iterations": 60, "stall_tolerance": 1e-9, "max_evaluations": 100}),
    );
    let e = job(&more)
        .unwrap()
        .run()
        .check(&ck)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stop.max_evaluations: null → 100"), "{e}");
}

/// Damaged, tampered, old and ill-fitting checkpoints: each refused with a message that
/// says why, by `open` (the file) or `Run::check` (the run), and none panics.
#[test]
fn tampered_checkpoints_are_refused_with_a_reason() {
    let doc = base_doc();
    let job = job(&doc).unwrap();
    let run = job.run();
    let sealed = stopped(&doc);
    let file: Value = serde_json::from_str(&sealed).unwrap();

    let refused = |text: &str| open(text).err().map(|e| e.to_string());
    let expect = |text: &str, why: &str| {
        let e = refused(text).unwrap_or_else(|| panic!("accepted: {why}"));
        assert!(e.contains(why), "{e}");
    };
    // a changed number
    let best_cost = file["checkpoint"]["best_cost"].to_string();
    expect(
        &sealed.replacen(&best_cost, "0.5", 1),
        "checksum does not match",
    );
    // cut off
    expect(&sealed[..sealed.len() / 2], "not JSON");
    // another checksum
    expect(
        &sealed.replacen(file["sha256"].as_str().unwrap(), &"0".repeat(64), 1),
        "checksum does not match",
    );
    // a newer format version, and version 1 (no seal: the checkpoint itself at the top)
    expect(
        &sealed.replacen("\"version\":2", "\"version\":3", 1),
        "format version 3",
    );
    let mut v1 = file["checkpoint"].clone();
    v1["version"] = 1.into();
    v1.as_object_mut().unwrap().remove("config");
    expect(&v1.to_string(), "format version 1");
    expect("{}", "not a sond checkpoint");

    // Tampering that keeps the checksum right (recomputed): the run refuses it.
    let resealed = |edit: &dyn Fn(&mut Value)| {
        let mut content = file["checkpoint"].clone();
        edit(&mut content);
        let text = canonical_text(&content);
        format!(
            "{{\"format\":\"sond-checkpoint\",\"version\":2,\"sha256\":\"{}\",\"checkpoint\":{text}}}",
            sha256_hex(text.as_bytes())
        )
    };
    let check = |edit: &dyn Fn(&mut Value), why: &str| {
        let ck = open(&resealed(edit)).unwrap_or_else(|e| panic!("{why}: {e}"));
        let e = run.check(&ck).expect_err(why).to_string();
        assert!(e.contains(why), "{e}");
        // and resume gives the same error instead of running (or panicking)
        let e = run
            .resume(ck, &pool(), &mut StopAt2::default())
            .expect_err(why)
            .to_string();
        assert!(e.contains(why), "{e}");
    };
    assert!(open(&resealed(&|_| {})).is_ok(), "resealing as written");
    check(
        &|c| c["best_unit"].as_array_mut().unwrap().truncate(2),
        "best_unit has 2 coordinates; the config has 3",
    );
    check(&|c| c["best_unit"][0] = 1.5.into(), "outside the unit box");
    check(
        &|c| c["stage"]["population"].as_array_mut().unwrap().truncate(5),
        "the swarm has 5 particles; the config asks for 6",
    );
    check(
        &|c| {
            c["stage"]["population"][3]["velocity"]
                .as_array_mut()
                .unwrap()
                .push(0.1.into())
        },
        "population[3].velocity has 4 coordinates, not 3",
    );
    check(
        &|c| {
            c["stage"]["best"]["position"].as_array_mut().unwrap().pop();
        },
        "best.position has 2 coordinates",
    );
    check(
        &|c| {
            c["stage"]["solver"]["bounds"][1]
                .as_array_mut()
                .unwrap()
                .push(1.0.into())
        },
        "solver.bounds[1] has 4 coordinates",
    );
    check(
        &|c| c["stage_index"] = 2.into(),
        "the solver has 2 stage(s)",
    );
    check(
        &|c| c["stall"]["since"] = 99.into(),
        "its counters do not fit",
    );
    check(
        &|c| c["config"]["canonical"]["seed"] = 7.into(),
        "config hash is not the hash of the config it holds",
    );
    check(
        &|c| c["config"] = Value::Null,
        "does not say which config wrote it",
    );
}

/// Checkpoints written by the build before the stages were a registry (commit f993ae9:
/// `tests/data/old_checkpoints.json`, sealed files of a tiny case-1 tune stopped in its swarm,
/// in its polish, and of a multistart Nelder–Mead), each beside that build's outcome of the
/// uninterrupted run. Read by this build and resumed under the config they carry, each ends
/// exactly where the old build's own run ended.
#[test]
fn checkpoints_of_the_previous_build_resume_to_its_outcome() {
    let cases: Vec<Value> =
        serde_json::from_str(include_str!("../data/old_checkpoints.json")).unwrap();
    assert_eq!(cases.len(), 3);
    for case in cases {
        let name = case["case"].as_str().unwrap();
        let ck = open(&case["checkpoint"].to_string()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let spec: TuneSpec = serde_json::from_value(ck.config.clone().unwrap().canonical).unwrap();
        let job = spec.validate().unwrap();
        assert_eq!(
            job.stamp().hash,
            ck.config.as_ref().unwrap().hash,
            "{name}: the config hash of the same config changed"
        );
        let out = job
            .run()
            .resume(ck, &pool(), &mut StopAt2::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = &case["outcome"];
        let best: Vec<f64> = serde_json::from_value(want["best"].clone()).unwrap();
        assert_eq!(out.best, best, "{name}");
        assert_eq!(out.best_cost, want["best_cost"].as_f64().unwrap(), "{name}");
        assert_eq!(
            out.iterations,
            want["iterations"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            out.evaluations,
            want["evaluations"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            serde_json::to_value(out.termination).unwrap(),
            want["termination"],
            "{name}"
        );
    }
}

/// Every bundled tuned record that carries a config hash (`tuned/design/`, `tuned/front/`;
/// the records in `tuned/` itself predate the hash) carries the hash of its own config as
/// this build computes it: the canonical form of a config did not change.
#[test]
fn every_bundled_record_carries_its_config_hash() {
    fn records(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                records(&p, out);
            } else if p.extension().is_some_and(|x| x == "json")
                && !p.to_string_lossy().ends_with(".design.json")
                && !p.to_string_lossy().ends_with(".front.json")
            {
                out.push(p);
            }
        }
    }
    let mut all = Vec::new();
    records(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tuned"),
        &mut all,
    );
    let mut hashed = 0;
    for p in all {
        let rec: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        if rec.get("config_hash").is_none() {
            continue;
        }
        hashed += 1;
        let spec: TuneSpec = serde_json::from_value(rec["config"].clone())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(
            tune::ConfigStamp::of(&spec).hash,
            rec["config_hash"].as_str().unwrap(),
            "{}",
            p.display()
        );
    }
    assert!(hashed > 20, "{hashed} records with a config hash");
}
