//! Helpers shared by the export tests (tests/suite/export.rs, tests/suite/export_controller.rs).

#![allow(dead_code)] // each test file uses its own subset

use std::io::Write;
use std::process::{Command, Stdio};

/// Run the `sond` binary in the package directory.
pub fn sond(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sond runs")
}

/// Run `cmd` with `lines` on its standard input (one a line); its standard output.
pub fn run_with_lines(cmd: &mut Command, lines: &[String]) -> String {
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawns");
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    // Fed from another thread: a child that writes as it reads would otherwise fill its
    // output pipe while this thread still writes its input.
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let o = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// Compile the C program `main` (which includes an exported header beside it) into `exe`
/// with the system compiler, warnings as errors; `what` names it in a failure.
pub fn compile_c(main: &std::path::Path, exe: &std::path::Path, what: &str) {
    let cc = Command::new("cc")
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(exe)
        .arg(main)
        .arg("-lm")
        .output()
        .expect("the system C compiler runs");
    assert!(
        cc.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
}

/// The two numbers of every line of `out` (`<double> <float>`), as two series.
pub fn two_columns(out: &str) -> (Vec<f64>, Vec<f64>) {
    out.lines()
        .map(|l| {
            let mut it = l.split(' ').map(|x| x.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .unzip()
}

/// The number on every line of `out`.
pub fn one_column(out: &str) -> Vec<f64> {
    out.lines().map(|l| l.trim().parse().unwrap()).collect()
}

/// Run `script` in GNU Octave with `dir` as the working directory; the numbers it printed,
/// one a line.
pub fn octave_column(dir: &std::path::Path, script: &str) -> Vec<f64> {
    let o = Command::new("octave")
        .args([
            "--no-gui",
            "--quiet",
            "--no-window-system",
            "--eval",
            script,
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    one_column(&String::from_utf8(o.stdout).unwrap())
}

/// Largest |a − b| over two series of one length.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest magnitude of a series (the scale agreement is measured against).
pub fn scale(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).fold(0.0, f64::max)
}

/// Whether a command can be run at all (`octave --version`, `cc --version`). A tool
/// named in `SOND_REQUIRE_TOOLS` (comma-separated; `.ci/run` sets it to what it has
/// installed) must be there: its absence fails the test instead of narrowing it. Outside
/// that, a missing tool is said on stderr and the caller checks what it can without it.
pub fn available(program: &str) -> bool {
    let found = Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok();
    let required = std::env::var("SOND_REQUIRE_TOOLS").unwrap_or_default();
    if !found && required.split(',').any(|t| t.trim() == program) {
        panic!("`{program}` is required here (SOND_REQUIRE_TOOLS={required}) but cannot be run");
    }
    if !found {
        eprintln!(
            "NOTE: `{program}` cannot be run on this machine: the test that needs it checks less"
        );
    }
    found
}

/// The parameter struct of a generated MATLAB function is built once (a `persistent P`
/// filled under `if isempty(P)`), not at every sample: every line before `if nargin == 0`
/// that assigns to `P` lies inside that block.
pub fn check_built_once(id: &str, text: &str) {
    let head = text
        .split("if nargin == 0")
        .next()
        .unwrap_or_else(|| panic!("{id}: no `if nargin == 0`"));
    let (before, block) = head
        .split_once("persistent P;\nif isempty(P)\n")
        .unwrap_or_else(|| panic!("{id}: no `persistent P;` / `if isempty(P)`"));
    let (inside, after) = block
        .rsplit_once("\nend\n")
        .unwrap_or_else(|| panic!("{id}: `if isempty(P)` not closed"));
    let assigns = |s: &str| {
        s.lines()
            .any(|l| l.starts_with("P =") || l.starts_with("P."))
    };
    assert!(
        !assigns(before) && !assigns(after),
        "{id}: P assigned outside the block"
    );
    assert!(
        inside.lines().all(|l| l.starts_with("  ")),
        "{id}: block not indented"
    );
    assert!(
        inside.contains("  P = struct();"),
        "{id}: P not built in the block"
    );
}

/// The block structure of a MATLAB function file: every `function`/`if`/`for` closed by
/// `end`, every statement terminated by `;` — a lint for where Octave is missing, not
/// an interpreter.
pub fn check_matlab_blocks(id: &str, text: &str) {
    let mut depth = 0i32;
    for line in text.lines().map(str::trim) {
        let first = line.split([' ', '(']).next().unwrap_or("");
        match first {
            "function" | "if" | "for" => depth += 1,
            "end" => depth -= 1,
            "else" | "elseif" | "" | "return;" => {}
            _ if line.starts_with('%') => {}
            _ => {
                let code = line.split(" % ").next().unwrap_or(line);
                // `...` continues a statement (a long array) on the next line
                assert!(
                    code.ends_with(';') || code.ends_with("..."),
                    "{id}: unterminated line `{line}`"
                );
            }
        }
        assert!(depth >= 0, "{id}: `end` without a block");
    }
    assert_eq!(depth, 0, "{id}: unclosed block");
}

/// `f` of every item, as many at a time as the machine has cores (for the Octave runs,
/// interpreted and seconds long), in the items' order.
pub fn parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let n = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut out = Vec::with_capacity(items.len());
    for chunk in items.chunks(n) {
        std::thread::scope(|scope| {
            let handles: Vec<_> = chunk.iter().map(|x| scope.spawn(|| f(x))).collect();
            out.extend(
                handles
                    .into_iter()
                    .map(|h| h.join().expect("a parallel run")),
            );
        });
    }
    out
}
