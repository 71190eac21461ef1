//! The tables of docs/results.md are the commands' output, never typed by hand.

use std::process::Command;

pub(crate) fn results() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap()
}

/// The text between `<!-- {tag}:start -->` and `<!-- {tag}:end -->`.
pub(crate) fn section(text: &str, tag: &str) -> String {
    let start = format!("<!-- {tag}:start -->\n");
    let end = format!("<!-- {tag}:end -->");
    let a = text
        .find(&start)
        .unwrap_or_else(|| panic!("docs/results.md lacks {start}"))
        + start.len();
    let b = text[a..]
        .find(&end)
        .unwrap_or_else(|| panic!("docs/results.md lacks {end}"))
        + a;
    text[a..b].to_string()
}

#[test]
fn tuning_table_is_the_output_of_sond_eval() {
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "eval",
            "tuned/sond_paper_case1.json",
            "tuned/sond_converged_case1.json",
            "tuned/sond_noise_spectrum.json",
            "tuned/iadrc_pmdc.json",
            "tuned/iadrc_pmdc_robust.json",
            "--markdown",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        section(&results(), "eval-table"),
        table,
        "docs/results.md is stale: paste the output of the command above it"
    );
}

#[test]
fn honest_case2_tables_are_the_output_of_sond_compare() {
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args([
            "compare",
            "--markdown",
            "configs/honest/case2_resolved.json",
            "configs/honest/case2_sampled_500hz.json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        section(&results(), "honest-case2"),
        table,
        "docs/results.md is stale: paste the output of the command above it"
    );
}

/// The `sond design` tables are its output from the stored summaries, and every stored cost
/// is what `sond eval` gets by simulating that family's record again.
#[test]
fn design_tables_are_the_output_of_sond_design_and_their_costs_true() {
    for (tag, name) in [
        ("design-noise-spectrum", "design_noise_spectrum"),
        ("design-recorded-noise", "sond_recorded_noise"),
    ] {
        let summary = format!("tuned/design/{name}.design.json");
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(["design", "--summary", &summary, "--markdown"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            section(&results(), tag),
            String::from_utf8(o.stdout).unwrap(),
            "docs/results.md is stale: paste `sond design --summary {summary} --markdown`"
        );
        let text =
            std::fs::read_to_string(format!("{}/{summary}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        let families = s["families"].as_array().unwrap();
        assert_eq!(families.len(), 11, "{summary}");
        let records: Vec<&str> = families
            .iter()
            .map(|f| f["record"].as_str().unwrap())
            .collect();
        let mut args = vec!["eval", "--json"];
        args.extend(&records);
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let evals: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for (f, e) in families.iter().zip(evals.as_array().unwrap()) {
            let (stored, again) = (
                f["cost"].as_f64().unwrap(),
                e["tuned"]["cost"].as_f64().unwrap(),
            );
            assert!(
                (stored - again).abs() <= 1e-12 * stored,
                "{}: stored cost {stored}, simulated again {again}",
                f["family"]
            );
        }
    }
}

/// Every point of the bundled front is its record's lag and noise error, simulated again by
/// `sond eval`.
#[test]
fn the_bundled_front_is_its_records_simulated_again() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text =
        std::fs::read_to_string(format!("{root}/tuned/front/sond_recorded_noise.front.json"))
            .unwrap();
    let f: serde_json::Value = serde_json::from_str(&text).unwrap();
    let points: Vec<&serde_json::Value> = f["families"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|fam| fam["points"].as_array().unwrap())
        .collect();
    assert_eq!(points.len(), 35);
    let mut args = vec!["eval", "--json"];
    args.extend(points.iter().map(|p| p["record"].as_str().unwrap()));
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(&args)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let evals: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (p, e) in points.iter().zip(evals.as_array().unwrap()) {
        for k in ["lag", "noise"] {
            let (stored, again) = (
                p[k].as_f64().unwrap(),
                e["tuned"]["breakdown"][k].as_f64().unwrap(),
            );
            assert!(
                (stored - again).abs() <= 1e-12 * stored,
                "{}: {k} stored {stored}, simulated again {again}",
                p["record"]
            );
        }
    }
}

/// A polynomial (highest power first) at the complex point (re, im).
fn poly_at(c: &[f64], (zr, zi): (f64, f64)) -> (f64, f64) {
    c.iter().fold((0.0, 0.0), |(ar, ai), &k| {
        (ar * zr - ai * zi + k, ar * zi + ai * zr)
    })
}

/// num(z)/den(z)/(jω): the derivative estimate over the true derivative, as the
/// responses are written.
fn tf_over_jw(num: &[f64], den: &[f64], z: (f64, f64), w: f64) -> (f64, f64) {
    let (nr, ni) = poly_at(num, z);
    let (dr, di) = poly_at(den, z);
    let d2 = dr * dr + di * di;
    let (qr, qi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
    (qi / w, -qr / w) // (qr + j·qi)/(jω)
}

/// The guide's "Into python-control or MATLAB" (linked from the README): its `freq` command writes transfer
/// functions that are the responses it writes (G(jω)/(jω) = `analytic`, Gz(e^{jωTs})/(jω)
/// = `discrete`, at every point of every linearised method, to 1e-9 of the gain), and its
/// Python lines run on that file: with python-control where it is installed, else against
/// a stand-in `control` module that checks what `tf` is given (lists of numbers, a
/// period).
#[test]
fn the_guides_transfer_functions_are_the_responses_and_its_python_runs() {
    let guide =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/guide.md")).unwrap();
    let cmd = "cargo run --release -- freq configs/honest/case2_sampled_500hz.json --out freq";
    assert!(guide.contains(cmd), "the guide shows `{cmd}`");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("freq");
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["freq", "configs/honest/case2_sampled_500hz.json", "--out"])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("freq.json")).unwrap()).unwrap();
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let mut checked = 0;
    for m in doc["methods"].as_array().unwrap() {
        let tf = &m["transfer_functions"];
        if tf.is_null() {
            continue;
        }
        for (form, frd) in [("continuous", &m["analytic"]), ("discrete", &m["discrete"])] {
            let (num, den) = (nums(&tf[form]["num"]), nums(&tf[form]["den"]));
            let ts = tf[form]["ts"].as_f64();
            assert_eq!(ts.is_some(), form == "discrete", "{}: {form}", m["label"]);
            let (w, re, im) = (
                nums(&frd["omega_rad_s"]),
                nums(&frd["re"]),
                nums(&frd["im"]),
            );
            assert!(
                w.len() > 20,
                "{}: {form} has {} points",
                m["label"],
                w.len()
            );
            for i in 0..w.len() {
                let z = match ts {
                    None => (0.0, w[i]),
                    Some(ts) => ((w[i] * ts).cos(), (w[i] * ts).sin()),
                };
                let (r, q) = tf_over_jw(&num, &den, z, w[i]);
                let gain = (re[i] * re[i] + im[i] * im[i]).sqrt();
                let err = ((r - re[i]).powi(2) + (q - im[i]).powi(2)).sqrt();
                assert!(
                    err <= 1e-9 * gain,
                    "{} {form} at {} rad/s: {r}+{q}j vs {}+{}j",
                    m["label"],
                    w[i],
                    re[i],
                    im[i]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} points");

    // the Python lines, where the guide's relative path `freq/` resolves
    let marker = "<!-- guide:tf-python -->\n```python\n";
    let start = guide.find(marker).expect("the guide's Python block") + marker.len();
    let code = &guide[start..start + guide[start..].find("```").unwrap()];
    if !crate::common::available("python3") {
        return;
    }
    let real = Command::new("python3")
        .args(["-c", "import control"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !real {
        std::fs::write(
            dir.path().join("control.py"),
            "def tf(num, den, *ts):\n    \
             assert num and den and all(isinstance(x, (int, float)) for x in num + den), (num, den)\n    \
             assert len(ts) <= 1 and all(t > 0 for t in ts), ts\n    \
             return (num, den, ts)\n",
        )
        .unwrap();
    }
    let script = format!(
        "{code}\nassert len(tf['continuous']['den']) == 3\nprint('ok', {})\n",
        if real { "G, Gz" } else { "len(Gz[1])" }
    );
    let o = Command::new("python3")
        .arg("-c")
        .arg(&script)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        o.status.success() && String::from_utf8_lossy(&o.stdout).starts_with("ok"),
        "python: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}
