//! The C reference programs of `benches/c/` (its README says what each computes): built
//! here with the build line the README gives each, run, and their printed rate and figures
//! read back.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// One C reference program.
#[derive(Debug, Clone, Copy)]
pub struct Program {
    /// The file stem in `benches/c/` (also the name of the executable).
    pub name: &'static str,
    /// Built with `-ffast-math -fopenmp-simd` (the 8-lane limits), as the README says.
    pub fast_math: bool,
    /// The figures it prints, as the README gives them (the word before each, its value
    /// to the printed digits): a run that prints others did not measure the same thing.
    pub figures: &'static [(&'static str, f64)],
}

/// `sond_limit.c`: one SOND case-1 cost, scalar, glibc `tanh`.
pub const SOND: Program = Program {
    name: "sond_limit",
    fast_math: false,
    figures: &[("cost", 0.050122)],
};
/// `sond_limit8.c`: the same, 8 candidates in lockstep, vectorised by the compiler.
pub const SOND8: Program = Program {
    name: "sond_limit8",
    fast_math: true,
    figures: &[("lane0", 0.050122)],
};
/// `iadrc_limit.c`: one IADRC-on-PMDC cost, scalar, glibc `pow`/`exp`/`tanh`.
pub const IADRC: Program = Program {
    name: "iadrc_limit",
    fast_math: false,
    figures: &[("ITAE", 0.086406), ("ISU", 129.4418)],
};
/// `iadrc_limit8.c`: the same, 8 candidates in lockstep through glibc's vector math.
pub const IADRC8: Program = Program {
    name: "iadrc_limit8",
    fast_math: true,
    figures: &[("ITAE", 0.086406), ("ISU", 129.4418)],
};

impl Program {
    /// The README's figures that `line` (its printed line) does not show: empty when it
    /// computed what the README says.
    pub fn differences(&self, line: &str) -> Vec<String> {
        self.figures
            .iter()
            .filter(|&&(key, value)| figure(line, key) != Some(value))
            .map(|(key, value)| format!("{key} {value}"))
            .collect()
    }
}

/// Build `p` with the system compiler into `target/speed/`: its executable.
pub fn build(p: Program) -> Result<PathBuf, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join(format!("benches/c/{}.c", p.name));
    let out_dir = root.join("target/speed");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let exe = out_dir.join(p.name);
    let mut cc = Command::new("cc");
    cc.args(["-O3", "-march=native"]);
    if p.fast_math {
        cc.args(["-ffast-math", "-fopenmp-simd"]);
    }
    let built = cc
        .arg("-o")
        .arg(&exe)
        .arg(&src)
        .arg("-lm")
        .status()
        .map_err(|e| format!("cc: {e}"))?;
    if !built.success() {
        return Err(format!("cc could not build {}", src.display()));
    }
    Ok(exe)
}

/// What one run of a C reference printed.
#[derive(Debug, Clone, PartialEq)]
pub struct Printed {
    /// Evaluations per second per core (its best of 5 rounds of 0.5 s).
    pub rate: f64,
    /// The whole line, with the figures it computed.
    pub line: String,
}

/// One run of `exe` (about 2.5 s).
pub fn run(exe: &Path) -> Result<Printed, String> {
    let o = Command::new(exe)
        .output()
        .map_err(|e| format!("{}: {e}", exe.display()))?;
    if !o.status.success() {
        return Err(format!("{} failed: {}", exe.display(), o.status));
    }
    parse(&String::from_utf8_lossy(&o.stdout))
}

/// Two runs of `exe` at once (on two cores, if the machine has them): the slower one's
/// rate. Both are waited for before either is read.
pub fn run_pair(exe: &Path) -> Result<f64, String> {
    let spawn = || {
        Command::new(exe)
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("{}: {e}", exe.display()))
    };
    let a = spawn()?;
    let b = spawn();
    let a = a.wait_with_output().map_err(|e| e.to_string())?;
    let b = b?.wait_with_output().map_err(|e| e.to_string())?;
    let a = parse(&String::from_utf8_lossy(&a.stdout))?;
    let b = parse(&String::from_utf8_lossy(&b.stdout))?;
    Ok(a.rate.min(b.rate))
}

/// The rate in a reference's output: the number before ` evals/s`, as every program of
/// `benches/c/` prints it ("C -O3 scalar limit: 16134 evals/s per core (...)").
pub fn parse(text: &str) -> Result<Printed, String> {
    let line = text
        .lines()
        .find(|l| l.contains(" evals/s"))
        .ok_or_else(|| format!("no rate in the output: {text:?}"))?;
    let before = &line[..line.find(" evals/s").expect("found above")];
    let rate: f64 = before
        .split_whitespace()
        .last()
        .and_then(|s| s.parse().ok())
        .filter(|r: &f64| r.is_finite() && *r > 0.0)
        .ok_or_else(|| format!("no rate in the output: {line:?}"))?;
    Ok(Printed {
        rate,
        line: line.trim().to_string(),
    })
}

/// The number printed after `key` in `line` ("ITAE 0.086406" for `ITAE`).
pub fn figure(line: &str, key: &str) -> Option<f64> {
    let mut words = line.split_whitespace();
    words.find(|w| *w == key)?;
    words.next()?.trim_end_matches([',', ')']).parse().ok()
}

/// The parsing checks (run as [`crate::report::checks`] are): the lines the four programs
/// print, as their README gives them; panics on a failure.
pub fn check_parse() -> &'static str {
    let lines = [
        (
            "C -O3 scalar limit: 9456 evals/s per core (105.7 us/eval, 105.7 ns/step), cost 0.050122\n",
            9456.0,
            "cost",
            0.050122,
        ),
        (
            "C 8-lane fast-math limit: 98824 evals/s per core (MSE lane0 0.050122, sink 1371.58)\n",
            98824.0,
            "lane0",
            0.050122,
        ),
        (
            "C -O3 scalar IADRC reference: 169.5 evals/s per core (5.90 ms/eval), ITAE 0.086406 ISU 129.4418\n",
            169.5,
            "ISU",
            129.4418,
        ),
        (
            "C 8-lane fast-math IADRC limit: 936 evals/s per core (1.069 ms/eval), ITAE 0.086406 ISU 129.4418\n",
            936.0,
            "ITAE",
            0.086406,
        ),
    ];
    for (text, rate, key, value) in lines {
        let p = parse(text).unwrap();
        assert_eq!(p.rate, rate, "{text}");
        assert_eq!(p.line, text.trim());
        assert_eq!(figure(&p.line, key), Some(value), "{text}");
    }
    assert!(SOND.differences(lines[0].0).is_empty());
    assert!(SOND8.differences(lines[1].0).is_empty());
    assert!(IADRC.differences(lines[2].0).is_empty());
    assert!(IADRC8.differences(lines[3].0).is_empty());
    assert_eq!(
        IADRC.differences("C: 1 evals/s, ITAE 0.086407 ISU 129.4418"),
        ["ITAE 0.086406"]
    );
    assert_eq!(SOND.differences("C: 1 evals/s").len(), 1);
    assert_eq!(figure("ITAE", "ITAE"), None);
    assert_eq!(figure("a ITAE b", "ITAE"), None);
    for bad in [
        "",
        "no rate here\n",
        "x: nan evals/s per core\n",
        "x: -3 evals/s\n",
    ] {
        assert!(parse(bad).is_err(), "{bad:?}");
    }
    "c_ref::check_parse"
}
