//! The documentation cannot rot: every relative link in README.md, ARCHITECTURE.md and docs/
//! resolves (file and, where given, heading), every `sond` command line shown is one the binary
//! accepts (its subcommand and every flag are in its `--help`, every file it names exists), and
//! every complete command in a shell block runs as written and succeeds.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// README.md, ARCHITECTURE.md and every Markdown page under docs/.
fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![
        Path::new(ROOT).join("README.md"),
        Path::new(ROOT).join("ARCHITECTURE.md"),
    ];
    walk(&Path::new(ROOT).join("docs"), &mut out);
    out.sort();
    out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(ROOT).unwrap_or(p).display().to_string()
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings (outside code blocks).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut out = BTreeSet::new();
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            out.insert(slug(line.trim_start_matches('#')));
        }
    }
    out
}

/// Markdown links `[text](target)` outside code (inline code spans are skipped).
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // drop inline code spans
        let plain: String = line
            .split('`')
            .enumerate()
            .filter(|(i, _)| i % 2 == 0)
            .map(|(_, s)| s)
            .collect::<Vec<_>>()
            .join(" ");
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            out.push(after[..j].to_string());
            rest = &after[j..];
        }
    }
    out
}

#[test]
fn every_link_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for target in links(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            checked += 1;
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(file)
            };
            if !path.exists() {
                broken.push(format!("{}: {target}: no such file", rel(&page)));
                continue;
            }
            if let Some(a) = anchor {
                let body = std::fs::read_to_string(&path).unwrap_or_default();
                if !anchors(&body).contains(a) {
                    broken.push(format!("{}: {target}: no heading #{a}", rel(&page)));
                }
            }
        }
    }
    assert!(
        checked > 40,
        "only {checked} links found: is the parser broken?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// Split a shell line into words (single and double quotes, no expansion).
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => cur.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                any = true;
            }
            (None, c) if c.is_whitespace() => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            (None, c) => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A `sond` command line shown in the docs: where, its arguments, whether it is complete
/// (no placeholders) and in a shell block (so it is meant to be run as written).
struct Shown {
    at: String,
    args: Vec<String>,
    runnable: bool,
}

/// The arguments after `sond` or `cargo run --release --`, if `line` is such a command.
fn sond_args(line: &str) -> Option<Vec<String>> {
    let line = line.split(" # ").next().unwrap_or(line).trim();
    let w = words(line);
    if w.first().is_some_and(|s| s == "sond") {
        return Some(w[1..].to_vec());
    }
    let prefix = ["cargo", "run", "--release", "--"];
    (w.len() >= 4 && w[..4] == prefix).then(|| w[4..].to_vec())
}

fn shown_commands() -> Vec<Shown> {
    let mut out = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let mut shell: Option<bool> = None; // inside a fence: is it a shell block?
        let mut lines: Vec<(usize, String, bool)> = Vec::new();
        for (n, line) in text.lines().enumerate() {
            if let Some(info) = line.strip_prefix("```") {
                shell = match shell {
                    Some(_) => None,
                    None => Some(matches!(info.trim(), "sh" | "bash" | "")),
                };
                continue;
            }
            match shell {
                Some(true) => {
                    // a usage line continued on the next one, indented
                    if line.starts_with(' ') && line.trim_start().starts_with('[') {
                        if let Some(last) = lines.last_mut() {
                            last.1.push(' ');
                            last.1.push_str(line.trim());
                            continue;
                        }
                    }
                    lines.push((n + 1, line.to_string(), true));
                }
                Some(false) => {}
                None => {
                    for (i, span) in line.split('`').enumerate() {
                        if i % 2 == 1 {
                            lines.push((n + 1, span.to_string(), false));
                        }
                    }
                }
            }
        }
        for (n, line, in_shell) in lines {
            if let Some(args) = sond_args(&line) {
                let placeholder = args.iter().any(|a| {
                    a.contains('<')
                        || a.contains('[')
                        || a.contains('|')
                        || a.contains("...")
                        || a.contains('…')
                        || a == "FILE"
                        || a == "DIR"
                });
                out.push(Shown {
                    at: format!("{}:{n}", rel(&page)),
                    args,
                    runnable: in_shell && !placeholder,
                });
            }
        }
    }
    out
}

fn help(sub: &[&str]) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sond"));
    cmd.args(sub);
    let o = cmd.arg("--help").output().unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn every_command_line_shown_is_accepted_by_the_binary() {
    let shown = shown_commands();
    assert!(
        shown.len() > 25,
        "only {} command lines found: is the parser broken?",
        shown.len()
    );
    let top = help(&[]);
    let mut problems = Vec::new();
    let mut helps = std::collections::BTreeMap::new();
    for s in &shown {
        let Some(sub) = s.args.first() else {
            continue; // bare `sond`
        };
        if sub.starts_with('-') {
            continue; // `sond --version`, `sond <command> --help`
        }
        if sub.contains('<') || sub.contains('…') {
            continue; // `sond <command> --help`, `sond …`
        }
        if !top.contains(&format!("\n  {sub} ")) {
            problems.push(format!("{}: `sond {sub}` is not a command", s.at));
            continue;
        }
        let h = helps
            .entry(sub.clone())
            .or_insert_with(|| help(&[sub.as_str()]))
            .clone();
        // a command with subcommands (`sond sweep run`): the subcommand's help
        let (sub, h, rest) = match s.args.get(1) {
            Some(nested) if h.contains("Commands:") => {
                if !h.contains(&format!("\n  {nested} ")) {
                    problems.push(format!("{}: `sond {sub} {nested}` is not a command", s.at));
                    continue;
                }
                let both = format!("{sub} {nested}");
                let h = helps
                    .entry(both.clone())
                    .or_insert_with(|| help(&[sub.as_str(), nested.as_str()]))
                    .clone();
                (both, h, &s.args[2..])
            }
            _ => (sub.clone(), h, &s.args[1..]),
        };
        for a in rest {
            let flag = a.trim_matches(['[', ']']).split('=').next().unwrap();
            if flag.starts_with("--") && flag.len() > 2 && !h.contains(flag) {
                problems.push(format!("{}: `sond {sub}` has no option {flag}", s.at));
            }
            let looks_like_file = (a.ends_with(".json") || a.ends_with(".ndjson"))
                && !a.contains('<')
                && !a.contains('=');
            if looks_like_file
                && !Path::new(ROOT).join(a).exists()
                && !a.starts_with("out")
                && !a.starts_with("freq/")
            {
                problems.push(format!("{}: no file {a}", s.at));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// A scratch copy of what the commands read and write: `configs/` as it is (read only),
/// `tuned/` copied (`sond tune` writes there by default).
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(Path::new(ROOT).join("configs"), dir.path().join("configs"))
        .unwrap();
    fn copy_tree(from: &Path, to: &Path) {
        std::fs::create_dir(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let p = e.unwrap().path();
            let dest = to.join(p.file_name().unwrap());
            if p.is_dir() {
                copy_tree(&p, &dest);
            } else {
                std::fs::copy(&p, dest).unwrap();
            }
        }
    }
    copy_tree(&Path::new(ROOT).join("tuned"), &dir.path().join("tuned"));
    dir
}

#[test]
fn every_complete_command_in_a_shell_block_runs() {
    let dir = scratch();
    let mut ran = 0;
    let mut failed = Vec::new();
    for s in shown_commands().into_iter().filter(|s| s.runnable) {
        if s.args.first().is_some_and(|a| a == "serve") {
            continue; // runs until stopped: tests/suite/serve.rs runs it
        }
        let started = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(&s.args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        ran += 1;
        if !o.status.success() {
            failed.push(format!(
                "{}: sond {} exited {:?}:\n{}",
                s.at,
                s.args.join(" "),
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
            ));
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "{}: an example should be quick",
            s.at
        );
    }
    assert!(ran >= 5, "only {ran} runnable commands found");
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn the_parsers_find_what_they_should() {
    assert_eq!(
        words(r#"sond validate x.json --set 'a."b.c"=-3'"#),
        ["sond", "validate", "x.json", "--set", r#"a."b.c"=-3"#]
    );
    assert_eq!(
        slug("`sond tune`, `sond eval`, `sond plot-log`"),
        "sond-tune-sond-eval-sond-plot-log"
    );
    assert_eq!(
        slug("9. The paper's IADRC on the PMDC motor (Section V)"),
        "9-the-papers-iadrc-on-the-pmdc-motor-section-v"
    );
    assert_eq!(links("see [a](b.md#c) and `[x](y)`"), ["b.md#c"]);
    assert_eq!(
        sond_args("cargo run --release -- compare a.json  # comment"),
        Some(vec!["compare".to_string(), "a.json".to_string()])
    );
}

/// Every `--set` example in every command's `--help` is a path that exists in the files that
/// command reads: each is applied to a bundled file of that kind and passes `sond validate`
/// (the commands apply `--set` the same way).
/// The `--set PATH=VALUE` examples of a help text (written in backticks).
fn set_examples(help: &str) -> Vec<String> {
    help.split('`')
        .skip(1)
        .step_by(2)
        .filter_map(|s| s.strip_prefix("--set "))
        .map(str::to_string)
        .collect()
}

/// The `--set` example the scenario commands' help gives for a tuned record.
const RECORD_EXAMPLE: &str = "methods[0].method.rho=20";

#[test]
fn every_set_example_in_every_help_applies_to_the_files_of_its_command() {
    let scenario = "configs/paper/case1.json";
    let controller = "configs/iadrc/paper_pmdc.json";
    let tuning = "configs/tune/sond_paper_case1.json";
    let mut checked = 0;
    for (command, files) in [
        ("compare", vec![scenario]),
        ("freq", vec![scenario]),
        ("tune", vec![tuning]),
        (
            "design",
            vec!["configs/tune/design_noise_spectrum.json", tuning],
        ),
        ("front", vec![tuning]),
        ("sensitivity", vec![tuning]),
        ("simulate", vec![controller]),
        ("validate", vec![scenario, controller, tuning]),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args([command, "--help"])
            .output()
            .unwrap();
        let help = String::from_utf8_lossy(&o.stdout);
        let found = set_examples(&help);
        assert!(
            !found.is_empty(),
            "sond {command} --help shows no --set example"
        );
        for example in found {
            if example == RECORD_EXAMPLE {
                continue; // the example for a tuned record: run on one below
            }
            // each example must hold for at least one of the command's kinds of file
            let results: Vec<(bool, String)> = files
                .iter()
                .map(|f| {
                    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
                        .args(["validate", f, "--set", &example])
                        .current_dir(ROOT)
                        .output()
                        .unwrap();
                    (
                        o.status.success(),
                        format!(
                            "{f}: {}{}",
                            String::from_utf8_lossy(&o.stdout),
                            String::from_utf8_lossy(&o.stderr)
                        ),
                    )
                })
                .collect();
            assert!(
                results.iter().any(|r| r.0),
                "sond {command} --help: `--set {example}` fails: {:?}",
                results.iter().map(|r| &r.1).collect::<Vec<_>>()
            );
            checked += 1;
        }
    }
    assert!(checked >= 15, "{checked} examples checked");
    // the example the help gives for a tuned record runs on one, in the commands that take
    // records through the scenario path
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_string_lossy().into_owned();
    for args in [vec!["compare"], vec!["freq", "--out", &out]] {
        let o = Command::new(env!("CARGO_BIN_EXE_sond"))
            .args(&args)
            .args(["tuned/sond_paper_case1.json", "--reference"])
            .args(["--set", RECORD_EXAMPLE])
            .current_dir(ROOT)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "sond {args:?} on a record with its --help's example: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
