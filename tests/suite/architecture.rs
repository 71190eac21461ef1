//! ARCHITECTURE.md's checklist is true: each extension point's example touches only the
//! files its entry names (counted in the code, comments, strings and tests left out), every
//! path the page names exists, and every registry macro it names is defined.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Every `.rs` file under the workspace's `src/` and `crates/*/src/`.
fn sources() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(ROOT).join("src"), &mut out);
    for c in std::fs::read_dir(Path::new(ROOT).join("crates")).unwrap() {
        let src = c.unwrap().path().join("src");
        if src.is_dir() {
            walk(&src, &mut out);
        }
    }
    out.sort();
    out
}

/// The code of a Rust file with comments, string and char literals blanked and
/// everything from the first `#[cfg(test)]` on cut (the unit tests come last in every
/// file here).
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && !ident(b.get(i.wrapping_sub(1)))
        {
            // a raw string r"…" or r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && (b.get(i + 2) == Some(&'\'') || next == Some('\\')) {
            // a char literal ('x' or '\n'), not a lifetime
            i += 1;
            while i < b.len() && b[i] != '\'' {
                if b[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident(c: Option<&char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || *c == '_')
}

/// Whether `word` occurs in `code` as a whole identifier.
fn mentions(code: &str, word: &str) -> bool {
    code.match_indices(word).any(|(i, _)| {
        let before = code[..i].chars().next_back();
        let after = code[i + word.len()..].chars().next();
        !ident(before.as_ref()) && !ident(after.as_ref())
    })
}

fn rel(p: &Path) -> String {
    p.strip_prefix(ROOT)
        .unwrap()
        .to_string_lossy()
        .replace('\\', "/")
}

/// The files whose code names any of `words`.
fn touched(words: &[&str]) -> BTreeSet<String> {
    sources()
        .into_iter()
        .filter(|p| {
            let c = code(&std::fs::read_to_string(p).unwrap());
            words.iter().any(|w| mentions(&c, w))
        })
        .map(|p| rel(&p))
        .collect()
}

fn set(files: &[&str]) -> BTreeSet<String> {
    files.iter().map(|s| s.to_string()).collect()
}

/// The bundled example of each extension point, by the names it is known by, and the
/// files ARCHITECTURE.md's entry says a new one touches. A name used anywhere else means
/// a special case beside the registry (or an entry that is no longer true).
#[test]
fn each_extension_points_example_touches_only_what_its_entry_names() {
    let cases: &[(&str, &[&str], &[&str])] = &[
        (
            "Differentiator (its design family in tune's design.rs)",
            &["Hgtd", "HgtdParams", "HgtdLaw", "hgtd"],
            &[
                "crates/sim/src/models/differentiator/hgtd.rs",
                "crates/sim/src/models/differentiator/mod.rs",
                "crates/tune/src/design.rs",
            ],
        ),
        (
            "Plant",
            &[
                "MassSpringDamper",
                "MassSpringDamperParams",
                "mass_spring_damper",
            ],
            &[
                "crates/sim/src/models/plant/mass_spring_damper.rs",
                "crates/sim/src/models/plant/mod.rs",
            ],
        ),
        (
            "Controller block",
            &["LinearTracking"],
            &[
                "crates/sim/src/models/adrc/linear_td.rs",
                "crates/sim/src/models/adrc/mod.rs",
            ],
        ),
        (
            "Integrator",
            &["HEUN", "Heun", "heun"],
            &[
                "crates/sim/src/simulation/integrate/heun.rs",
                "crates/sim/src/simulation/integrate.rs",
            ],
        ),
        (
            "Solver stage",
            &["Compass", "CompassSettings", "compass"],
            &[
                "crates/tune/src/stage/compass.rs",
                "crates/tune/src/stage/mod.rs",
            ],
        ),
        (
            "Export format",
            &["Matlab", "matlab"],
            &[
                "crates/export/src/format/matlab.rs",
                "crates/export/src/format/mod.rs",
            ],
        ),
    ];
    let mut wrong = Vec::new();
    for (entry, words, files) in cases {
        let got = touched(words);
        let want = set(files);
        if got != want {
            wrong.push(format!(
                "{entry} ({}): named in {:?}, the entry allows {:?}",
                words.join(", "),
                got.difference(&want).collect::<Vec<_>>(),
                want
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The spans in backticks of ARCHITECTURE.md.
fn ticked() -> Vec<String> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("ARCHITECTURE.md")).unwrap();
    text.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn every_path_and_registry_the_page_names_exists() {
    let roots = ["crates/", "src/", "tests/", "docs/", "benches/", "configs/"];
    let mut missing = Vec::new();
    for span in ticked() {
        let span = span.trim();
        if roots.iter().any(|r| span.starts_with(r)) && !span.contains(' ') {
            // a placeholder (`<name>.rs`) stands for a new file: its folder must exist
            let path = match span.find('<') {
                Some(i) => &span[..span[..i].rfind('/').map_or(0, |j| j + 1)],
                None => span,
            };
            if !Path::new(ROOT).join(path).exists() {
                missing.push(format!("path `{span}`"));
            }
        }
    }
    let all: String = sources()
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let mut macros = BTreeSet::new();
    for span in ticked() {
        if let Some(name) = span.strip_suffix('!') {
            if !name.is_empty() && name.chars().all(|c| c.is_alphanumeric() || c == '_') {
                macros.insert(name.to_string());
            }
        }
    }
    assert!(
        macros.len() >= 4,
        "the page names its registries: {macros:?}"
    );
    for m in macros {
        if !all.contains(&format!("macro_rules! {m} ")) {
            missing.push(format!("macro `{m}!`"));
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names what is not there: {missing:?}"
    );
}

#[test]
fn the_scanner_sees_code_only() {
    let c = code(
        "let a = Heun; // Matlab\n/* heun */ let s = \"matlab\"; let r = r#\"Heun\"#;\n\
         let ch = '\"'; fn f<'a>(x: &'a u8) {}\n#[cfg(test)]\nmod tests { Kalman }",
    );
    assert!(mentions(&c, "Heun"));
    assert!(!mentions(&c, "Matlab") && !mentions(&c, "matlab") && !mentions(&c, "heun"));
    assert!(!mentions(&c, "Kalman"), "tests are cut");
    assert!(
        mentions(&c, "f") && !mentions(&c, "He"),
        "whole identifiers only"
    );
    assert_eq!(c.matches("Heun").count(), 1, "the raw string is blanked");
}
