//! `sond export` round trips: the exported C (double and float), Python and MATLAB
//! code, fed the same input samples, against the Rust sampled-data reference
//! (`sim::sampled::sampled_step`) for every method; JSON and CSV against the record.
//! (Controller sets: tests/suite/export_controller.rs.)

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{
    available, check_built_once, check_matlab_blocks, compile_c, max_abs_diff, octave_column,
    one_column, parallel, run_with_lines, scale, sond, two_columns,
};
use serde_json::Value;
use sim::differentiator::*;
use sim::sampled::{sampled_step, Law};
use sim::spec::MethodParams;
use sim::Scheme;

fn every_kind() -> Vec<MethodParams> {
    let all = vec![
        MethodParams::Sond(SondParams::PAPER),
        MethodParams::Hgtd(HgtdParams::PAPER),
        MethodParams::Red(RedParams::PAPER),
        MethodParams::Hcnd(HcndParams::PAPER),
        MethodParams::Rcnd(RcndParams::PAPER),
        MethodParams::Reucaod(ReucaodParams::PAPER),
        MethodParams::HanTd(HanTdParams::DEFAULT),
        MethodParams::LinearTd(LinearTdParams::DEFAULT),
    ];
    // every two-number method of the registry, so that a new one is exported and run here
    let kinds: Vec<&str> = all.iter().map(|p| p.kind()).collect();
    let registered: Vec<&str> = MethodParams::KINDS
        .iter()
        .filter(|(_, _, sampled)| !sampled)
        .map(|(k, _, _)| *k)
        .collect();
    assert_eq!(
        kinds, registered,
        "the export tests' methods are the registry's"
    );
    all
}

/// The bundled SOND record, turned into a record of `p` under `scheme`.
fn record_of(dir: &Path, p: &MethodParams, scheme: Scheme) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tuned/sond_paper_case1.json"),
    )
    .unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let params: serde_json::Map<String, Value> = p
        .values()
        .into_iter()
        .map(|(n, x)| (n.to_string(), x.into()))
        .collect();
    v["method"] = p.kind().into();
    v["name"] = format!("t_{}", p.kind()).into();
    v["tuned"]["parameters"] = params.clone().into();
    v["reference"]["parameters"] = params.into();
    // A record sond validate admits: its free parameter is one of the method's.
    let (name, x) = p.values()[0];
    v["config"]["free"] =
        serde_json::json!([{ "name": name, "lower": 0.99 * x, "upper": 1.01 * x }]);
    let sc = &mut v["config"]["objective"]["scenario"];
    sc["methods"][0]["method"] = serde_json::to_value(p).unwrap();
    sc["integrator"] = scheme.name().into();
    let path = dir.join(format!("{}_{}.json", p.kind(), scheme.name()));
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

const TS: f64 = 0.001;
const N: usize = 2000;

fn inputs() -> Vec<f64> {
    use std::f64::consts::PI;
    (0..N)
        .map(|k| {
            let t = k as f64 * TS;
            (2.0 * PI * t).sin() + 0.001 * (2.0 * PI * 10.0 * t).sin()
        })
        .collect()
}

/// How many of `n` samples are compared for `p` under `scheme`: all, but for Table I's
/// SOND under Heun at Ts = 1 ms. That run is outside the SOND's linear stability region
/// (ωn·Ts ≈ 1.1, ξ ≈ 0.0086) and becomes a bounded, chaotic oscillation on its saturated
/// tanh (amplitude 3.4e3 against the signal's 11.7), in which the ≤ 8-ulp difference of
/// sond's tanh from libm's grows to the orbit's size: Rust and the three exports (which
/// agree with each other) differ by 3e-13 over the first 50 samples, 8e-11 over 75,
/// 3e-9 over 100, 6e-7 over 150, 1.4e3 over all 2000. The first 75 are compared, to the
/// SOND's bound (4e-9 there). (Under Euler the same SOND runs a bounded orbit too, 1.2e4,
/// that does not amplify the difference: all 2000 samples agree to 2e-11.)
fn compared(p: &MethodParams, scheme: Scheme, n: usize) -> usize {
    if p.kind() == "sond" && scheme == Scheme::Heun {
        n.min(75)
    } else {
        n
    }
}

/// Whether the double-precision export of `p` under `scheme` agrees with Rust within its
/// bound: bit for bit for every method but the SOND (asserted), 1e-12 of the scale for the
/// SOND (its tanh is sond's own in Rust, within 8 ulp of libm's, with fused multiply-adds).
/// (Of the samples [`compared`] says.)
fn agrees(p: &MethodParams, d: f64, want: &[f64]) -> bool {
    match p.kind() {
        "sond" => d <= 1e-12 * scale(want),
        _ => d == 0.0,
    }
}

/// The Rust reference: the estimate after each sample.
fn reference(p: &MethodParams, scheme: Scheme, r: &[f64]) -> Vec<f64> {
    let m = p.build().unwrap();
    let law = Law::new(p).unwrap();
    let mut x = [0.0; 2];
    r.iter()
        .enumerate()
        .map(|(k, &rk)| {
            x = sampled_step(&m, scheme, k as f64 * TS, &x, rk, TS).expect("a two-number method");
            law.estimate(&x)
        })
        .collect()
}

fn export(record: &Path, format: &str, out: &Path) {
    let o = sond(&[
        "export",
        record.to_str().unwrap(),
        "--format",
        format,
        "--ts",
        &TS.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn run_with_input(cmd: &mut Command, r: &[f64]) -> String {
    let lines: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
    run_with_lines(cmd, &lines)
}

/// The C header compiles with the system compiler (warnings as errors); fed the same
/// samples, double matches Rust to 1e-12 of the estimate's scale and float matches the Rust f32 path to
/// float rounding, and the f64 reference within the stated bound.
#[test]
fn c_export_matches_rust_in_double_and_float() {
    let dir = tempfile::tempdir().unwrap();
    let r = inputs();
    for &scheme in Scheme::ALL {
        for p in every_kind() {
            let id = format!("t_{}", p.kind());
            let record = record_of(dir.path(), &p, scheme);
            let header = dir.path().join(format!("{id}.h"));
            export(&record, "c", &header);
            let main = dir.path().join(format!("{id}_{}.c", scheme.name()));
            std::fs::write(
                &main,
                format!(
                    "#include <stdio.h>\n#include <stdlib.h>\n#include \"{id}.h\"\n\
                     int main(void) {{\n  char line[128];\n  {id}_state s; {id}_state_f sf;\n\
                     {id}_init(&s); {id}_init_f(&sf);\n\
                     while (fgets(line, sizeof line, stdin)) {{\n    double u = strtod(line, NULL);\n\
                     {id}_update(&s, u); {id}_update_f(&sf, (float)u);\n\
                     printf(\"%.17g %.9g\\n\", {id}_estimate(&s), (double){id}_estimate_f(&sf));\n  }}\n  return 0;\n}}\n"
                ),
            )
            .unwrap();
            let exe = dir.path().join(format!("{id}_{}", scheme.name()));
            compile_c(&main, &exe, &id);
            let (d, f) = two_columns(&run_with_input(&mut Command::new(&exe), &r));
            let want = reference(&p, scheme, &r);
            let n = compared(&p, scheme, want.len());
            let dd = max_abs_diff(&d[..n], &want[..n]);
            assert!(
                agrees(&p, dd, &want),
                "{id} {scheme:?}: double differs by {dd}"
            );
            // The Rust f32 path, the same operations in single precision.
            let law32 = Law::new(&p).unwrap().cast::<f32>();
            let mut x = [0.0f32; 2];
            let want32: Vec<f64> = r
                .iter()
                .enumerate()
                .map(|(k, &rk)| {
                    x = law32.step(scheme, (k as f64 * TS) as f32, &x, rk as f32, TS as f32);
                    law32.estimate(&x) as f64
                })
                .collect();
            let s = scale(&want);
            let df32 = max_abs_diff(&f, &want32);
            let df64 = max_abs_diff(&f, &want);
            eprintln!(
                "{id} {}: |C double − Rust| = {dd:e}; |C float − Rust f32| = {df32:e}; \
                 |C float − Rust f64| = {df64:e} ({:.2e} of the scale {s:.3})",
                scheme.name(),
                df64 / s
            );
            assert!(
                df32 <= 1e-5 * s,
                "{id} {scheme:?}: float vs Rust f32 {df32}"
            );
            // The float-vs-double bound for the smooth methods under RK4 (forward Euler at
            // this period is unstable for some, e.g. the SOND with ωn·Ts ≈ 1.1, and two
            // precisions of a growing recursion part); the sliding-mode methods chatter.
            if scheme == Scheme::Rk4 && !matches!(p.kind(), "red" | "hcnd" | "reucaod") {
                assert!(df64 <= 1e-4 * s, "{id} {scheme:?}: float vs f64 {df64}");
            }
        }
    }
}

/// The Python module imports with python3 and its update matches Rust to 1e-12 of the
/// estimate's scale.
#[test]
fn python_export_matches_rust() {
    let dir = tempfile::tempdir().unwrap();
    let r = inputs();
    for (scheme, p) in Scheme::ALL
        .iter()
        .copied()
        .flat_map(|s| every_kind().into_iter().map(move |p| (s, p)))
    {
        let record = record_of(dir.path(), &p, scheme);
        let module = dir
            .path()
            .join(format!("td_{}_{}.py", p.kind(), scheme.name()));
        export(&record, "python", &module);
        let script = format!(
            "import sys\nsys.path.insert(0, {:?})\nimport td_{kind}_{scheme} as m\n\
             assert m.METHOD == {kind:?}\nassert set(m.PARAMS) == set({names:?})\n\
             r = [float(line) for line in sys.stdin]\ns = m.init()\nloop = []\n\
             for u in r:\n    s = m.update(s, u)\n    loop.append(m.estimate(s))\n\
             assert m.filter(r) == loop, 'filter differs from the per-sample loop'\n\
             assert m.filter(tuple(r)) == loop\n\
             for e in loop:\n    print(repr(e))\n",
            dir.path().to_str().unwrap(),
            kind = p.kind(),
            scheme = scheme.name(),
            names = p.names(),
        );
        let out = run_with_input(Command::new("python3").args(["-c", &script]), &r);
        let got = one_column(&out);
        let want = reference(&p, scheme, &r);
        let n = compared(&p, scheme, want.len());
        let d = max_abs_diff(&got[..n], &want[..n]);
        eprintln!("{} {}: |Python − Rust| = {d:e}", p.kind(), scheme.name());
        assert!(agrees(&p, d, &want), "{}: Python differs by {d}", p.kind());
    }
}

/// JSON and CSV carry every parameter exactly; the JSON's constants are the law's.
#[test]
fn json_and_csv_round_trip_the_parameters() {
    let dir = tempfile::tempdir().unwrap();
    for p in every_kind() {
        let record = record_of(dir.path(), &p, Scheme::Rk4);
        let json = dir.path().join("x.json");
        export(&record, "json", &json);
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v["method"], p.kind());
        assert_eq!(v["sample_period_s"], TS);
        for (n, x) in p.values() {
            assert_eq!(v["parameters"][n].as_f64(), Some(x), "{n}");
        }
        for (n, x) in Law::new(&p).unwrap().constants() {
            assert_eq!(v["update_constants"][n].as_f64(), Some(x), "{n}");
        }
        let csv = dir.path().join("x.csv");
        export(&record, "csv", &csv);
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows[0], ["name", "value", "unit"]);
        assert_eq!(rows.len(), p.values().len() + 2);
        for ((n, x), row) in p.values().iter().zip(&rows[1..]) {
            assert_eq!(row[0], *n);
            assert_eq!(row[1].parse::<f64>().unwrap(), *x);
            assert!(!row[2].is_empty());
        }
        assert_eq!(rows.last().unwrap()[..], ["ts", "1e-3", "s"]);
    }
}

/// The MATLAB file runs in GNU Octave where it is installed and matches Rust there;
/// where it is not, its block structure is checked (every `function`/`if` closed by
/// `end`, every assignment terminated) — a lint, not an interpreter. The Octave runs go in
/// parallel, one thread each.
#[test]
fn matlab_export_runs_in_octave_or_is_well_formed() {
    let r = inputs();
    let octave = available("octave");
    // Each kind and scheme in its own directory: (id, scheme, method, directory, the
    // per-sample script, the vector-form script).
    let mut runs = Vec::new();
    for (scheme, p) in Scheme::ALL
        .iter()
        .copied()
        .flat_map(|s| every_kind().into_iter().map(move |p| (s, p)))
    {
        let dir = tempfile::tempdir().unwrap();
        let record = record_of(dir.path(), &p, scheme);
        let id = format!("t_{}", p.kind());
        let file = dir.path().join(format!("{id}.m"));
        export(&record, "matlab", &file);
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.starts_with(&format!("function out = {id}(s, u)")));
        check_matlab_blocks(&id, &text);
        check_built_once(&id, &text);
        if !octave {
            eprintln!("{id}: octave not installed: block structure checked only");
            continue;
        }
        let input = dir.path().join("r.txt");
        std::fs::write(
            &input,
            r.iter().map(|x| format!("{x:e}\n")).collect::<String>(),
        )
        .unwrap();
        let looped = format!(
            "P = {id}(); s = [0; 0; 0]; r = load('{r}'); for k = 1:numel(r), s = {id}(s, r(k)); \
             printf('%.17g\\n', P.out_scale * s(2)); end",
            r = input.display()
        );
        let vector = format!(
            "r = load('{}'); e = {id}('filter', r); printf('%.17g\\n', e);",
            input.display()
        );
        runs.push((id, scheme, p, dir, looped, vector));
    }
    let results = parallel(&runs, |(_, _, _, dir, looped, vector)| {
        (
            octave_column(dir.path(), looped),
            octave_column(dir.path(), vector),
        )
    });
    for ((id, scheme, p, _, _, _), (got, whole)) in runs.iter().zip(results) {
        // the vector form gives the per-sample loop's numbers, bit for bit
        assert_eq!(whole, got, "{id}: {id}('filter', r) differs from the loop");
        let want = reference(p, *scheme, &r);
        let n = compared(p, *scheme, want.len());
        let d = max_abs_diff(&got[..n], &want[..n]);
        eprintln!("{id} {}: |Octave − Rust| = {d:e}", scheme.name());
        assert!(agrees(p, d, &want), "{id}: Octave differs by {d}");
    }
}

#[test]
fn a_bad_record_or_period_is_refused_with_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let record = record_of(
        dir.path(),
        &MethodParams::Sond(SondParams::PAPER),
        Scheme::Rk4,
    );
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    v["tuned"]["parameters"]["a"] = 1.5.into();
    std::fs::write(&record, v.to_string()).unwrap();
    let o = sond(&["export", record.to_str().unwrap(), "--format", "c"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("tuned.parameters.a"), "{err}");
    v["tuned"]["parameters"]["a"] = 0.5.into();
    v["name"] = "x*/ evil".into();
    std::fs::write(&record, v.to_string()).unwrap();
    let o = sond(&["export", record.to_str().unwrap(), "--format", "c"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("name:"));
    let good = dir.path().join("good.json");
    std::fs::write(
        &good,
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tuned/sond_paper_case1.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let o = sond(&["export", good.to_str().unwrap(), "--format", "c", "--ts=0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--ts"));
}

/// `--scheme` overrides the scenario's integrator of a differentiator set too.
#[test]
fn the_scheme_option_overrides_the_scenario_integrator() {
    let json = |extra: &[&str]| -> Value {
        let mut args = vec!["export", "tuned/sond_paper_case1.json", "--format", "json"];
        args.extend_from_slice(extra);
        let o = sond(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    assert_eq!(json(&[])["scheme"], "rk4");
    assert_eq!(json(&["--scheme", "euler"])["scheme"], "euler");
}

// ---- discrete-time filters: their design as numbers, their update as code ----

fn filter_kinds() -> Vec<MethodParams> {
    vec![
        MethodParams::Savgol(SavgolParams {
            window: 0.03,
            order: 3.0,
            delay: 2.0,
        }),
        MethodParams::Butterworth(ButterworthParams {
            order: 3.0,
            cutoff: 20.0,
        }),
        MethodParams::Kalman(KalmanParams::DEFAULT),
        MethodParams::Kalman(KalmanParams {
            states: 2.0,
            q_over_r: 1e4,
        }),
    ]
}

/// A record of filter `p`: the bundled record with its scenario in sampled-data mode at
/// `TS` (a filter runs only there).
fn filter_record_of(dir: &Path, p: &MethodParams, tag: usize) -> PathBuf {
    let path = record_of(dir, p, Scheme::Rk4);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let sc = &mut v["config"]["objective"]["scenario"];
    sc.as_object_mut().unwrap().remove("step");
    sc["mode"] = serde_json::json!({ "kind": "sampled", "ts": TS });
    v["name"] = format!("t_{}{tag}", p.kind()).into();
    // free a continuous parameter (order, states and delay are whole numbers)
    let name = match p.kind() {
        "savgol" => "window",
        "butterworth" => "cutoff",
        _ => "q_over_r",
    };
    let x = p.get(name).unwrap();
    v["config"]["free"] =
        serde_json::json!([{ "name": name, "lower": 0.99 * x, "upper": 1.01 * x }]);
    let path = dir.join(format!("{}{tag}.json", p.kind()));
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// The Rust reference of a filter: its update, sample by sample.
fn filter_reference(p: &MethodParams, r: &[f64]) -> Vec<f64> {
    let m = p.build_at(Some(TS)).unwrap();
    let f = m.filter().unwrap();
    let mut x = f.initial_state();
    r.iter()
        .map(|&rk| {
            f.advance(&mut x, rk);
            sim::differentiator::State::second(&x)
        })
        .collect()
}

/// Every filter's C (double), Python and MATLAB export, fed the same samples, gives the
/// Rust update's estimates bit for bit; Python's and Octave's `filter` give their loop's.
#[test]
fn filter_exports_match_rust_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let r = inputs();
    let octave = available("octave");
    let rfile = dir.path().join("r.txt");
    std::fs::write(
        &rfile,
        r.iter().map(|x| format!("{x:e}\n")).collect::<String>(),
    )
    .unwrap();
    for (i, p) in filter_kinds().iter().enumerate() {
        let want = filter_reference(p, &r);
        assert!(want.iter().any(|e| *e != 0.0));
        let record = filter_record_of(dir.path(), p, i);
        let id = format!("t_{}{i}", p.kind());
        // C
        let header = dir.path().join(format!("{id}.h"));
        export(&record, "c", &header);
        let main = dir.path().join(format!("{id}.c"));
        std::fs::write(
            &main,
            format!(
                "#include <stdio.h>\n#include <stdlib.h>\n#include \"{id}.h\"\n\
                 int main(void) {{\n  char line[128];\n  static {id}_state s;\n  {id}_init(&s);\n\
                 while (fgets(line, sizeof line, stdin)) {{\n    {id}_update(&s, strtod(line, NULL));\n\
                 printf(\"%.17g\\n\", {id}_estimate(&s));\n  }}\n  return 0;\n}}\n"
            ),
        )
        .unwrap();
        let exe = dir.path().join(&id);
        compile_c(&main, &exe, &id);
        let got = one_column(&run_with_input(&mut Command::new(&exe), &r));
        assert_eq!(max_abs_diff(&got, &want), 0.0, "{id}: C differs");
        // Python
        let module = dir.path().join(format!("{id}.py"));
        export(&record, "python", &module);
        let script = format!(
            "import sys\nsys.path.insert(0, {:?})\nimport {id} as m\n\
             assert m.METHOD == {kind:?}\nassert set(m.PARAMS) == set({names:?})\n\
             r = [float(line) for line in sys.stdin]\ns = m.init()\nloop = []\n\
             for u in r:\n    s = m.update(s, u)\n    loop.append(m.estimate(s))\n\
             assert m.filter(r) == loop, 'filter differs from the per-sample loop'\n\
             for e in loop:\n    print(repr(e))\n",
            dir.path().to_str().unwrap(),
            kind = p.kind(),
            names = p.names(),
        );
        let got = one_column(&run_with_input(
            Command::new("python3").args(["-c", &script]),
            &r,
        ));
        assert_eq!(max_abs_diff(&got, &want), 0.0, "{id}: Python differs");
        // MATLAB / Octave
        let file = dir.path().join(format!("{id}.m"));
        export(&record, "matlab", &file);
        let text = std::fs::read_to_string(&file).unwrap();
        check_matlab_blocks(&id, &text);
        check_built_once(&id, &text);
        if octave {
            let got = octave_column(
                dir.path(),
                &format!(
                    "s = {id}('init'); r = load('{}'); for k = 1:numel(r), s = {id}(s, r(k)); \
                     printf('%.17g\\n', s.estimate); end",
                    rfile.display()
                ),
            );
            assert_eq!(max_abs_diff(&got, &want), 0.0, "{id}: Octave differs");
            let whole = octave_column(
                dir.path(),
                &format!(
                    "r = load('{}'); e = {id}('filter', r); printf('%.17g\\n', e);",
                    rfile.display()
                ),
            );
            assert_eq!(whole, got, "{id}: {id}('filter', r) differs from the loop");
        }
        eprintln!(
            "{id}: C, Python{} equal Rust bit for bit",
            if octave { ", Octave" } else { "" }
        );
    }
}

/// The JSON export carries the design the Rust filter runs (taps or matrices) and the
/// parameters; `--ts` designs again at another period (the parameters are physical); a
/// filter has no single-precision law for `eval --f32`, which says so.
#[test]
fn a_filter_export_carries_its_design_and_redesigns_at_another_period() {
    let dir = tempfile::tempdir().unwrap();
    let p = &filter_kinds()[0];
    let record = filter_record_of(dir.path(), p, 0);
    let json = dir.path().join("f.json");
    export(&record, "json", &json);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["realisation"], "fir");
    assert_eq!(v["latency_samples"], 2.0);
    let m = p.build_at(Some(TS)).unwrap();
    let sim::differentiator::filters::Realisation::Fir { estimate, .. } =
        &m.filter().unwrap().realisation
    else {
        unreachable!()
    };
    let taps: Vec<f64> = v["design"]["h_e"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(&taps, estimate);
    // 0.03 s at 0.5 ms: 61 taps instead of 31
    let o = sond(&[
        "export",
        record.to_str().unwrap(),
        "--format",
        "json",
        "--ts",
        "0.0005",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["design"]["h_e"].as_array().unwrap().len(), 61);
    assert_eq!(estimate.len(), 31);
    let csv = dir.path().join("f.csv");
    export(&record, "csv", &csv);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.contains("window,3e-2,s") && text.contains("delay,2e0,samples"),
        "{text}"
    );
    // a period the design refuses names the field and the period
    let o = sond(&[
        "export",
        record.to_str().unwrap(),
        "--format",
        "c",
        "--ts",
        "0.02",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("tuned.parameters.window") && err.contains("Ts = 0.02"),
        "{err}"
    );
}
