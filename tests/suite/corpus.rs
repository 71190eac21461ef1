//! The bad-input corpus (tests/data/corpus/<kind>/*.json): every case is refused by
//! `sond validate` and by the command that runs its kind, with the file, the field and
//! the rule, exit code 1, no panic and no abort, in under 2 s and 200 MB each; the
//! boundary cases marked `accept` (exactly at a limit) are admitted.
//!
//! A case names a bundled file (`base`) and how it is changed before it is written to a
//! temporary file (`edit`: `[path, value]` pairs, `remove`: paths), or gives the whole
//! `text`; `set` are `--set` arguments (for NaN and infinities, which JSON cannot hold);
//! `field` and `rule` are what a line of the refusal must contain.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Memory each run may take (RLIMIT_DATA: heap and private mappings, not the
/// binary's file-backed pages or the reserved thread stacks' address space).
const MEMORY: u64 = 200 << 20;

/// Wall time each run may take (a generous safety bound, not a speed test).
const TIME: Duration = Duration::from_secs(2);

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    about: String,
    #[serde(default)]
    base: Option<String>,
    #[serde(default)]
    text: Option<String>,
    #[serde(default)]
    edit: Vec<(String, Value)>,
    #[serde(default)]
    remove: Vec<String>,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    field: Option<String>,
    /// A fragment of the rule, or several: the wordings of the schema check
    /// (`sond validate`) and of the typed parse (the commands) differ for type errors.
    #[serde(default)]
    rule: Option<Value>,
    #[serde(default)]
    accept: bool,
}

/// The node at a dotted path (numbers index lists), created as objects where missing.
fn node<'a>(doc: &'a mut Value, path: &str) -> &'a mut Value {
    path.split('.').fold(doc, |v, seg| match v {
        Value::Array(items) => &mut items[seg.parse::<usize>().expect("an index")],
        _ => {
            if !v.is_object() {
                *v = Value::Object(Default::default());
            }
            v.as_object_mut().unwrap().entry(seg).or_insert(Value::Null)
        }
    })
}

/// The case's input file, written into `dir`.
fn materialise(case: &Case, name: &str, dir: &Path) -> PathBuf {
    let text = match (&case.text, &case.base) {
        (Some(t), None) => t.clone(),
        (None, Some(base)) => {
            let raw = std::fs::read_to_string(Path::new(ROOT).join(base)).expect("base");
            let mut doc: Value = serde_json::from_str(&raw).expect("base parses");
            for path in &case.remove {
                let (parent, key) = path.rsplit_once('.').map_or(("", path.as_str()), |p| p);
                let obj = if parent.is_empty() {
                    &mut doc
                } else {
                    node(&mut doc, parent)
                };
                assert!(obj.as_object_mut().unwrap().remove(key).is_some(), "{name}");
            }
            for (path, value) in &case.edit {
                *node(&mut doc, path) = value.clone();
            }
            serde_json::to_string_pretty(&doc).unwrap()
        }
        _ => panic!("{name}: give base or text"),
    };
    let file = dir.join(name.replace('/', "-"));
    std::fs::write(&file, text).unwrap();
    file
}

/// Run the binary under the memory limit, killed if it outlives the time bound ten
/// times over; (exit code, stdout + stderr, wall time).
fn run(args: &[&str], dir: &Path) -> (Option<i32>, String, Duration) {
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    let start = Instant::now();
    let mut child = Command::new("prlimit")
        .arg(format!("--data={MEMORY}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(ROOT)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("prlimit (util-linux) runs the binary");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > 10 * TIME {
            child.kill().ok();
            child.wait().ok();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let text = format!(
        "{}{}",
        std::fs::read_to_string(&out).unwrap_or_default(),
        std::fs::read_to_string(&err).unwrap_or_default()
    );
    (status.and_then(|s| s.code()), text, start.elapsed())
}

/// Every case of the corpus, as (kind/file, case).
fn corpus() -> Vec<(String, Case)> {
    let mut all = Vec::new();
    for kind in ["scenario", "controller", "tune", "tuned"] {
        let dir = Path::new(ROOT).join("tests/data/corpus").join(kind);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let name = format!("{kind}/{}", f.file_name().unwrap().to_string_lossy());
            let case: Case = serde_json::from_str(&std::fs::read_to_string(&f).unwrap())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!case.about.is_empty(), "{name}");
            all.push((name, case));
        }
    }
    all
}

/// The commands that run a file of `kind` (besides `validate`).
fn commands(kind: &str, file: &str, out: &str) -> Vec<Vec<String>> {
    let s = |v: &[&str]| v.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    match kind {
        "scenario" => vec![s(&["compare", file])],
        "controller" => vec![s(&["simulate", file, "--out", out])],
        "tune" => vec![s(&["tune", file, "--out", out])],
        _ => vec![s(&["eval", file]), s(&["export", "--format", "json", file])],
    }
}

/// What is wrong with one run's outcome, if anything.
fn judge(
    what: &str,
    (code, text, time): &(Option<i32>, String, Duration),
    file: &str,
    case: &Case,
) -> Option<String> {
    let fail = |why: &str| Some(format!("{what}: {why}\n{text}"));
    if text.contains("panicked") || code.is_none() {
        return fail("panicked, aborted or was killed (memory limit, 10× the time bound)");
    }
    if *time > TIME {
        return fail(&format!("took {time:?}, over {TIME:?}"));
    }
    if case.accept {
        return (*code != Some(0)).then(|| format!("{what}: refused an admissible case\n{text}"));
    }
    if *code != Some(1) {
        return fail(&format!("exit code {code:?}, not 1 (bad input)"));
    }
    if !text.contains(file) {
        return fail("does not name the file");
    }
    let field = case
        .field
        .as_deref()
        .expect("a refused case names its field");
    let rules: Vec<&str> = match case.rule.as_ref().expect("a refused case names its rule") {
        Value::String(r) => vec![r.as_str()],
        Value::Array(rs) => rs.iter().map(|r| r.as_str().expect("a string")).collect(),
        r => panic!("rule: {r}"),
    };
    let named = |l: &str| l.contains(field) && rules.iter().any(|r| l.contains(r));
    if !text.lines().any(named) {
        return fail(&format!(
            "no line names the field `{field}` and the rule {rules:?}"
        ));
    }
    None
}

#[test]
fn every_case_is_refused_with_file_field_and_rule_and_boundaries_are_admitted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let cases = corpus();
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let mut failures = Vec::new();
    let (mut refused, mut admitted) = (0, 0);
    for (name, case) in &cases {
        let path = materialise(case, name, dir.path());
        let file = path.to_str().unwrap();
        let kind = name.split('/').next().unwrap();
        let sets: Vec<String> = case.set.iter().map(|s| format!("--set={s}")).collect();
        let mut runs =
            vec![[vec!["validate".to_string(), file.to_string()], sets.clone()].concat()];
        if !case.accept {
            for mut c in commands(kind, file, out) {
                if kind != "tuned" {
                    c.extend(sets.iter().cloned());
                }
                runs.push(c);
            }
        }
        for args in &runs {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let outcome = run(&args, dir.path());
            if let Some(why) = judge(&format!("{name}: sond {}", args[0]), &outcome, file, case) {
                failures.push(why);
            }
        }
        if case.accept {
            admitted += 1;
        } else {
            refused += 1;
        }
    }
    assert!(
        admitted >= 5 && refused >= 100,
        "{admitted} admitted, {refused} refused"
    );
    assert!(
        failures.is_empty(),
        "{} of {} runs went wrong:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}
