//! `sond export` of tuned controller sets: the exported C (double and float), Python and
//! MATLAB/Octave controllers, fed the (r, y) samples of a Rust closed-loop run, against
//! the Rust sampled-data reference (`sim::adrc::Controller::sample_step`, what
//! `ClosedLoop::run_sampled` runs every period); JSON and CSV against the record; the
//! sample period and scheme defaults; bad records and periods.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{
    available, check_built_once, check_matlab_blocks, compile_c, max_abs_diff, octave_column,
    one_column, parallel, run_with_lines, scale, sond, two_columns,
};
use serde_json::Value;
use sim::adrc::Controller;
use sim::closed_loop::Trace;
use sim::control_spec::ControlScenarioSpec;
use sim::Scheme;
use tune::objectives::controller::{numbers, set_path};

const TS: f64 = 0.001;

fn bundled(name: &str) -> Value {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The bundled IADRC record (`tuned/iadrc_pmdc.json`), optionally with another
/// controller (every number of it becomes a tuned parameter, as a tuning run writes it).
fn record(controller: Option<Value>) -> Value {
    let mut v = bundled("tuned/iadrc_pmdc.json");
    if let Some(c) = controller {
        let mut params = std::collections::BTreeMap::new();
        numbers(&c, "controller", &mut params);
        v["config"]["objective"]["scenario"]["controller"] = c;
        v["tuned"]["parameters"] = serde_json::to_value(&params).unwrap();
        v["reference"]["parameters"] = serde_json::to_value(&params).unwrap();
        // the free parameters of the bundled run do not all exist in another controller:
        // free its first positive number, so that sond validate admits the record
        let (name, x) = params
            .iter()
            .find(|(_, x)| **x > 0.0)
            .map(|(n, x)| (n.clone(), *x))
            .unwrap();
        v["config"]["free"] =
            serde_json::json!([{ "name": name, "lower": 0.99 * x, "upper": 1.01 * x }]);
    }
    v
}

/// Han TD + NLSEF + LESO with an actuator limit that the run reaches, and a set b0.
fn classic() -> Value {
    let mut c = bundled("configs/adrc/classic_pmdc.json")["controller"].clone();
    c["u_max"] = 6.0.into();
    c["b0"] = 1.6.into();
    c
}

/// No TD + PD + LESO (the linear ADRC).
fn linear() -> Value {
    bundled("configs/adrc/linear_pmdc.json")["controller"].clone()
}

/// The linear ADRC behind a linear TD on the set-point (the registry's one-file example of
/// a tracking block, `sim::adrc::LinearTracking`).
fn linear_td() -> Value {
    let mut c = linear();
    c["tracking"] = serde_json::json!({"kind": "linear", "wn": 40.0, "zeta": 0.9});
    c["label"] = "linear TD+PD+LESO".into();
    c
}

fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(v).unwrap()).unwrap();
    path
}

/// The record's scenario with its tuned parameters applied (as the export does it).
fn tuned_scenario(rec: &Value) -> Value {
    let mut doc = rec["config"]["objective"]["scenario"].clone();
    for (path, v) in rec["tuned"]["parameters"].as_object().unwrap() {
        assert!(set_path(&mut doc, path, v.as_f64().unwrap()), "{path}");
    }
    doc
}

fn controller_of(rec: &Value) -> Controller {
    let spec: ControlScenarioSpec = serde_json::from_value(tuned_scenario(rec)).unwrap();
    spec.validate().unwrap().closed_loop.controller
}

/// How long a closed-loop run of the code tests lasts.
#[derive(Clone, Copy)]
enum Length {
    /// 6 s: the set-point step at 0 and the record's load step at 5 s (the compiled C).
    Full,
    /// 2 s, the load step moved to 1 s: the set-point's start-up, where the fractional
    /// powers are steepest, and the load step, for the interpreted exports (Python and
    /// Octave step one sample at a time in their interpreters: 15 runs of the full length
    /// cost the suite about a minute of CPU, mostly Octave's).
    Short,
}

/// The (r, y, u) of every sample of a Rust closed-loop run with the tuned controller
/// sampled at TS under `scheme` (the plant at TS/2, band-limited measurement noise, the
/// set-point step and the load step of the record's scenario, of `length`).
fn closed_loop(rec: &Value, scheme: Scheme, length: Length) -> Vec<(f64, f64, f64)> {
    let mut doc = tuned_scenario(rec);
    if let Length::Short = length {
        assert_eq!(doc["torque"]["kind"], "step", "the record's load is a step");
        doc["torque"]["time"] = 1.0.into();
    }
    doc["mode"] = serde_json::json!({"kind": "sampled", "period": TS, "scheme": scheme.name()});
    doc["step"] = (TS / 2.0).into();
    doc["output_interval"] = TS.into();
    doc["horizon"] = match length {
        Length::Full => 6.0,
        Length::Short => 2.0,
    }
    .into();
    doc["noise"] = serde_json::json!([{"kind": "band_limited", "rms": 0.01, "f_high": 200.0}]);
    let spec: ControlScenarioSpec = serde_json::from_value(doc).unwrap();
    let sc = spec.validate().unwrap();
    let mut trace = Trace {
        every: 2,
        samples: vec![],
    };
    sc.closed_loop.run(sc.step, sc.steps, &mut trace).unwrap();
    trace
        .samples
        .iter()
        .map(|s| (s.r, s.y_measured, s.u))
        .collect()
}

/// The Rust reference: `sample_step` from the zero state over the (r, y) samples.
fn reference(c: &Controller, ry: &[(f64, f64)], scheme: Scheme) -> Vec<f64> {
    let mut x = [0.0; 6];
    ry.iter()
        .map(|&(r, y)| {
            let (u, next) = c.sample_step(&x, r, y, TS, scheme);
            x = next;
            u
        })
        .collect()
}

fn export(record: &Path, format: &str, scheme: Scheme, out: &Path) {
    let o = sond(&[
        "export",
        record.to_str().unwrap(),
        "--format",
        format,
        "--ts",
        &TS.to_string(),
        "--scheme",
        scheme.name(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn lines(ry: &[(f64, f64)]) -> Vec<String> {
    ry.iter().map(|(r, y)| format!("{r:e} {y:e}")).collect()
}

/// The tuned IADRC's INLSEF and SMESO without its SOND TD (so that their exported code is
/// checked on its own, without the SOND's tanh).
fn inlsef_smeso() -> Value {
    let mut c =
        bundled("tuned/iadrc_pmdc.json")["config"]["objective"]["scenario"]["controller"].clone();
    c["tracking"] = serde_json::json!({"kind": "none"});
    c["label"] = "INLSEF+SMESO".into();
    c
}

/// Every record the code tests run: the tuned IADRC and four other block sets.
fn cases() -> Vec<(&'static str, Value)> {
    vec![
        ("iadrc_pmdc", record(None)),
        ("inlsef_smeso", record(Some(inlsef_smeso()))),
        ("classic", record(Some(classic()))),
        ("linear", record(Some(linear()))),
        ("linear_td", record(Some(linear_td()))),
    ]
}

/// What the double-precision exports must match Rust to, for a control of scale `s`: bit
/// for bit for the linear sets (no TD or a linear TD, PD, LESO: the same IEEE operations in
/// the same order on both sides, no libm function), [`DOUBLE_BOUND`] of `s` for the sets with
/// a nonlinear block (SOND TD, INLSEF, SMESO, NLSEF), where Rust runs the simulation's own
/// tanh, exp and pow and the exported code the platform's.
fn double_bound(case: &str, s: f64) -> f64 {
    match case {
        "linear" | "linear_td" => 0.0,
        "iadrc_pmdc" | "inlsef_smeso" | "classic" => DOUBLE_BOUND * s,
        other => panic!("{other}: say which contract its blocks have"),
    }
}

/// `max |got − want|`, or infinity where an exported value is not finite (a NaN would
/// otherwise pass any bound: `f64::max` drops it).
fn export_diff(got: &[f64], want: &[f64]) -> f64 {
    if got.iter().any(|u| !u.is_finite()) {
        return f64::INFINITY;
    }
    max_abs_diff(got, want)
}

/// Bound of the float C controller against the Rust double reference, relative to the
/// control's scale. The IADRC's fractional powers are steep near 0 (INLSEF sig(e0, 0.594)
/// with k11 ≈ 1000, SMESO sig(e, 0.749) with β3 ≈ 1880): float resolves y ≈ 1 rad/s to
/// 6e-8, which they turn into a few hundredths of a volt per sample; measured 5.1e-3
/// (RK4) and 7.7e-3 (Euler) of max |u| = 22.9 V over 6 s. The linear laws: ≤ 9e-5.
fn float_bound(case: &str) -> f64 {
    match case {
        "iadrc_pmdc" => 2e-2,
        _ => 1e-3,
    }
}

/// The data of one case under one scheme: (r, y) samples and the reference u.
struct Data {
    ry: Vec<(f64, f64)>,
    want: Vec<f64>,
}

fn data(rec: &Value, scheme: Scheme, length: Length) -> Data {
    let run = closed_loop(rec, scheme, length);
    let ry: Vec<(f64, f64)> = run.iter().map(|&(r, y, _)| (r, y)).collect();
    let want = reference(&controller_of(rec), &ry, scheme);
    // `sample_step` is what the closed loop runs: the same u, bit for bit.
    let ran: Vec<f64> = run.iter().map(|s| s.2).collect();
    assert_eq!(want, ran, "sample_step is not what run_sampled runs");
    Data { ry, want }
}

/// Relative bound of the double-precision exports of the nonlinear sets: Rust's SOND TD and
/// INLSEF run `fast_tanh` (within 8 ulp of libm's), its INLSEF `fast_exp` and `fast_powf`,
/// its SMESO and NLSEF `fast_powf` (within 1 ulp of libm's), and its multiply-adds fused;
/// the exports call the platform's `tanh`, `exp` and `pow`, every other operation the same
/// in the same order. The last-ulp differences are amplified by the steep fractional powers
/// while the errors are near 0 (the first 2 s). Measured, of max |u|, the largest of C
/// (6 s), Python and Octave (2 s), RK4 / Euler / Heun: the tuned IADRC 1.7e-14 / 6.8e-14 /
/// 2.0e-13, INLSEF+SMESO 1.2e-15 / 2.5e-14 / 3.2e-15, the classic ADRC (NLSEF's fal) 7.4e-16
/// under each. Checked once by hand on the C export: one gain (k11, or NLSEF's β1) off by
/// 1e-12 of itself breaks the bound in every set and scheme (2.6e-12 to 6.0e-12 of max |u|);
/// off by 1e-13 it does not (an error that small is below what the bound can see).
const DOUBLE_BOUND: f64 = 1e-12;

/// The C header compiles with the system compiler (warnings as errors) and, fed the
/// same samples, its double controller matches Rust to `double_bound` and
/// its float controller within `float_bound`, under RK4 and under Euler; the two schemes
/// give different controls (the choice is honoured).
#[test]
fn c_controllers_match_rust_in_double_and_float() {
    if !available("cc") {
        eprintln!("note: no `cc` on this machine: the C controller export is not compiled");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, rec) in cases() {
        let path = write(dir.path(), name, &rec);
        let id = rec["name"].as_str().unwrap().to_string();
        let mut by_scheme = vec![];
        for &scheme in Scheme::ALL {
            let d = data(&rec, scheme, Length::Full);
            let header = dir.path().join(format!("{id}.h"));
            export(&path, "c", scheme, &header);
            let main = dir.path().join(format!("{name}_{}.c", scheme.name()));
            std::fs::write(
                &main,
                format!(
                    "#include <stdio.h>\n#include <stdlib.h>\n#include \"{id}.h\"\n\
                     int main(void) {{\n  char line[256];\n  {id}_state s; {id}_state_f sf;\n\
                     {id}_init(&s); {id}_init_f(&sf);\n\
                     while (fgets(line, sizeof line, stdin)) {{\n    char *end;\n\
                     double r = strtod(line, &end);\n    double y = strtod(end, NULL);\n\
                     double u = {id}_step(&s, r, y);\n    float uf = {id}_step_f(&sf, (float)r, (float)y);\n\
                     printf(\"%.17g %.9g\\n\", u, (double)uf);\n  }}\n  return 0;\n}}\n"
                ),
            )
            .unwrap();
            let exe = dir.path().join(format!("{name}_{}", scheme.name()));
            compile_c(&main, &exe, name);
            let (dbl, flt) = two_columns(&run_with_lines(&mut Command::new(&exe), &lines(&d.ry)));
            let s = scale(&d.want);
            let dd = export_diff(&dbl, &d.want);
            let df = export_diff(&flt, &d.want);
            eprintln!(
                "{name} {}: {} samples, max |u| = {s:.4} V; |C double − Rust| = {dd:e} ({:.1e} of \
                 the scale); |C float − Rust| = {df:e} ({:.1e} of the scale)",
                scheme.name(),
                d.want.len(),
                dd / s,
                df / s
            );
            assert!(
                dd <= double_bound(name, s),
                "{name} {scheme:?}: double differs by {dd}"
            );
            assert!(
                df <= float_bound(name) * s,
                "{name} {scheme:?}: float differs by {df}"
            );
            by_scheme.push((d.want, s));
        }
        let apart = max_abs_diff(&by_scheme[0].0, &by_scheme[1].0);
        assert!(
            apart > 1e-6 * by_scheme[0].1,
            "{name}: RK4 and Euler give the same control ({apart})"
        );
    }
}

/// The Python module imports with python3 and its `step` matches Rust to `double_bound`,
/// under every scheme, over the short run ([`Length::Short`]).
#[test]
fn python_controllers_match_rust() {
    if !available("python3") {
        eprintln!("note: no `python3` on this machine: the Python controller export is not run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, rec) in cases() {
        let path = write(dir.path(), name, &rec);
        for &scheme in Scheme::ALL {
            let d = data(&rec, scheme, Length::Short);
            let module = format!("ctl_{name}_{}", scheme.name());
            export(
                &path,
                "python",
                scheme,
                &dir.path().join(format!("{module}.py")),
            );
            let script = format!(
                "import sys\nsys.path.insert(0, {:?})\nimport {module} as m\n\
                 assert m.SCHEME == {:?} and m.TS == {TS:?}\n\
                 assert m.STATE == ('td1', 'td2', 'z1', 'z2', 'z3', 'integral')\n\
                 s = m.init()\nfor line in sys.stdin:\n    r, y = map(float, line.split())\n\
                 \x20   u, s = m.step(s, r, y)\n    print(repr(u))\n",
                dir.path().to_str().unwrap(),
                scheme.name(),
            );
            let out = run_with_lines(Command::new("python3").args(["-c", &script]), &lines(&d.ry));
            let got = one_column(&out);
            let s = scale(&d.want);
            let dd = export_diff(&got, &d.want);
            eprintln!(
                "{name} {}: |Python − Rust| = {dd:e} ({:.1e} of the scale {s:.4})",
                scheme.name(),
                dd / s
            );
            assert!(
                dd <= double_bound(name, s),
                "{name} {scheme:?}: Python differs by {dd}"
            );
        }
    }
}

/// The MATLAB function file runs in GNU Octave where it is installed and matches Rust to
/// `double_bound` there, over the short run ([`Length::Short`]); where it
/// is not, its block structure is checked.
/// The Octave runs (interpreted, a few seconds each) go in parallel, one thread each.
#[test]
fn matlab_controllers_run_in_octave_and_match_rust() {
    let octave = available("octave");
    if !octave {
        eprintln!("note: no `octave` on this machine: the MATLAB files' block structure only");
    }
    // Each case and scheme in its own directory: (name, scheme, directory, script, data).
    let mut runs = Vec::new();
    for (name, rec) in cases() {
        let id = rec["name"].as_str().unwrap().to_string();
        for &scheme in Scheme::ALL {
            let dir = tempfile::tempdir().unwrap();
            let path = write(dir.path(), name, &rec);
            let file = dir.path().join(format!("{id}.m"));
            export(&path, "matlab", scheme, &file);
            let text = std::fs::read_to_string(&file).unwrap();
            assert!(text.starts_with(&format!("function [out, s_next] = {id}(s, r, y)")));
            check_matlab_blocks(&id, &text);
            check_built_once(&id, &text);
            if !octave {
                continue;
            }
            let d = data(&rec, scheme, Length::Short);
            let input = dir.path().join("ry.txt");
            std::fs::write(&input, lines(&d.ry).join("\n") + "\n").unwrap();
            let script = format!(
                "P = {id}(); assert(strcmp(P.scheme, '{}')); d = load('{}'); s = zeros(6, 1); \
                 for k = 1:rows(d), [u, s] = {id}(s, d(k, 1), d(k, 2)); printf('%.17g\\n', u); end",
                scheme.name(),
                input.display()
            );
            runs.push((name, scheme, dir, script, d));
        }
    }
    let results = parallel(&runs, |(_, _, dir, script, _)| {
        octave_column(dir.path(), script)
    });
    for ((name, scheme, _, _, d), got) in runs.iter().zip(results) {
        let s = scale(&d.want);
        let dd = export_diff(&got, &d.want);
        eprintln!(
            "{name} {}: |Octave − Rust| = {dd:e} ({:.1e} of the scale {s:.4})",
            scheme.name(),
            dd / s
        );
        assert!(
            dd <= double_bound(name, s),
            "{name} {scheme:?}: Octave differs by {dd}"
        );
    }
}

/// JSON carries every tuned parameter by its config path, b0 and the derived constants;
/// CSV one row per parameter with its unit, then the period.
#[test]
fn json_and_csv_carry_every_parameter_by_path() {
    let dir = tempfile::tempdir().unwrap();
    for (name, rec) in cases() {
        let path = write(dir.path(), name, &rec);
        let json = dir.path().join(format!("{name}.export.json"));
        export(&path, "json", Scheme::Euler, &json);
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v["set"], "controller");
        assert_eq!(v["sample_period_s"], TS);
        assert_eq!(v["sample_period_from"], "--ts");
        assert_eq!(v["scheme"], "euler");
        assert_eq!(v["scheme_from"], "--scheme");
        let tuned = rec["tuned"]["parameters"].as_object().unwrap();
        for (p, x) in tuned {
            assert_eq!(&v["parameters"][p], x, "{name}: {p}");
            assert!(v["units"][p].is_string(), "{name}: {p}");
        }
        let c = controller_of(&rec);
        assert_eq!(v["parameters"]["controller.b0"].as_f64(), Some(c.b0));
        assert_eq!(v["update_constants"]["b0"].as_f64(), Some(c.b0));
        let csv = dir.path().join(format!("{name}.csv"));
        export(&path, "csv", Scheme::Euler, &csv);
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows[0], ["name", "value", "unit"]);
        let params = v["parameters"].as_object().unwrap();
        assert_eq!(rows.len(), params.len() + 2);
        for row in &rows[1..rows.len() - 1] {
            assert_eq!(row.len(), 3, "{row:?}");
            assert_eq!(params[row[0]].as_f64(), Some(row[1].parse().unwrap()));
            assert!(!row[2].is_empty());
        }
        assert_eq!(rows.last().unwrap()[..], ["ts", "1e-3", "s"]);
    }
    // the bundled IADRC: b0 left to the plant, 23 tuned numbers + b0
    let v: Value = serde_json::from_slice(
        &sond(&[
            "export",
            "tuned/iadrc_pmdc.json",
            "--format",
            "json",
            "--ts",
            "0.002",
        ])
        .stdout,
    )
    .unwrap();
    assert_eq!(v["method"], "sond+inlsef+smeso");
    assert_eq!(v["parameters"].as_object().unwrap().len(), 24);
    assert!(v["b0_from"].as_str().unwrap().contains("plant"));
    assert_eq!(v["scheme"], "rk4");
    assert_eq!(v["scheme_from"], "config.objective.scenario.integrator");
}

/// A controller tuned sampled exports at its own period and scheme by default;
/// `--ts` and `--scheme` override them.
#[test]
fn a_sampled_record_gives_its_period_and_scheme() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = record(None);
    rec["config"]["objective"]["scenario"]["mode"] =
        serde_json::json!({"kind": "sampled", "period": 0.002, "scheme": "euler"});
    let path = write(dir.path(), "sampled", &rec);
    let json = |extra: &[&str]| -> Value {
        let mut args = vec!["export", path.to_str().unwrap(), "--format", "json"];
        args.extend_from_slice(extra);
        let o = sond(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let v = json(&[]);
    assert_eq!(v["sample_period_s"], 0.002);
    assert_eq!(
        v["sample_period_from"],
        "config.objective.scenario.mode.period"
    );
    assert_eq!(v["scheme"], "euler");
    assert_eq!(v["scheme_from"], "config.objective.scenario.mode.scheme");
    let v = json(&["--ts", "0.0005", "--scheme", "rk4"]);
    assert_eq!(v["sample_period_s"], 0.0005);
    assert_eq!(v["scheme"], "rk4");
    // the generated code says which step it takes
    let c = sond(&["export", path.to_str().unwrap(), "--format", "c"]);
    let text = String::from_utf8(c.stdout).unwrap();
    assert!(text.contains("one forward-Euler step"), "{text}");
    assert!(!text.contains("RK4"), "{text}");
    assert!(text.contains("static const double iadrc_pmdc_ts = 2e-3;"));
}

fn refused(rec: &Value, extra: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "bad", rec);
    let mut args = vec!["export", path.to_str().unwrap(), "--format", "c"];
    args.extend_from_slice(extra);
    let o = sond(&args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "accepted: {extra:?}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("bad.json"), "the file is named: {err}");
    err
}

/// Bad records and periods are refused with the field and the rule, never a panic.
#[test]
fn bad_controller_records_and_periods_are_refused_with_their_field() {
    let good = record(None);
    // a continuous-time controller has no period of its own
    let e = refused(&good, &[]);
    assert!(
        e.contains("--ts")
            && e.contains("config.objective.scenario.mode")
            && e.contains("continuous"),
        "{e}"
    );
    for ts in ["0", "-0.001", "inf", "NaN"] {
        let e = refused(&good, &[&format!("--ts={ts}")]);
        assert!(e.contains("--ts") && e.contains("> 0"), "{ts}: {e}");
    }
    // a path that is not a number of the controller
    let mut bad = good.clone();
    bad["tuned"]["parameters"]["controller.law.k99"] = 1.0.into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(e.contains("tuned.parameters.controller.law.k99"), "{e}");
    // a path outside the controller
    let mut bad = good.clone();
    bad["tuned"]["parameters"]["plant.ra"] = 1.0.into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(
        e.contains("tuned.parameters.plant.ra") && e.contains("not a controller parameter"),
        "{e}"
    );
    // a value that breaks its rule
    let mut bad = good.clone();
    bad["tuned"]["parameters"]["controller.law.k11"] = (-1.0).into();
    let e = refused(&bad, &["--ts", "0.001"]);
    // (k11 is free: the check sond validate shares refuses it outside its bounds first)
    assert!(
        e.contains("tuned.parameters.controller.law.k11")
            && (e.contains("must be > 0") || e.contains("outside its bounds")),
        "{e}"
    );
    let mut bad = good.clone();
    bad["tuned"]["parameters"]["controller.observer.alpha"] = 1.5.into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(
        e.contains("tuned.parameters.controller.observer.alpha"),
        "{e}"
    );
    // a name unfit for identifiers
    let mut bad = good.clone();
    bad["name"] = "x*/ evil".into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(e.contains("name:"), "{e}");
    // free text that would turn into code in a comment or docstring
    for label in [
        "x */ int injected = 1; /*",
        "a \"\"\" import os",
        "two\nlines",
        "back\\slash",
    ] {
        let mut bad = good.clone();
        bad["config"]["objective"]["scenario"]["controller"]["label"] = label.into();
        let e = refused(&bad, &["--ts", "0.001"]);
        assert!(
            e.contains("config.objective.scenario.controller.label"),
            "{label:?}: {e}"
        );
    }
    let mut bad = good.clone();
    bad["tool_version"] = "0.1 */ x".into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(e.contains("tool_version"), "{e}");
    // a derived constant beyond float's range (ω_o³ = 1e39) would print as `inf`
    let mut bad = record(Some(linear()));
    bad["tuned"]["parameters"]["controller.observer.omega_o"] = 1e13.into();
    let e = refused(&bad, &["--ts", "0.001"]);
    assert!(
        e.contains("derived constant") && e.contains("3.4e38"),
        "{e}"
    );
}

/// `sond eval --f32` is for differentiator sets and says so for a controller record.
#[test]
fn f32_parity_refuses_a_controller_record_plainly() {
    let o = sond(&["eval", "--f32", "tuned/iadrc_pmdc.json"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("differentiator sets"), "{err}");
}
