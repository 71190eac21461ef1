//! The tables of docs/results.md are the commands' output, never typed by hand.

use std::process::Command;

fn results() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap()
}

/// The text between `<!-- {tag}:start -->` and `<!-- {tag}:end -->`.
fn section(text: &str, tag: &str) -> String {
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
