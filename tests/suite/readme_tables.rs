//! docs/results.md's "Tables II and III, reproduced" is the output of the command it shows:
//! regenerate it and require it verbatim, so the page cannot drift from the code.

use std::process::Command;

#[test]
fn results_page_contains_the_generated_tables_verbatim() {
    let root = env!("CARGO_MANIFEST_DIR");
    let args = [
        "compare",
        "--markdown",
        "configs/paper/case1.json",
        "configs/paper/case2.json",
    ];
    let out = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(args)
        .current_dir(root)
        .output()
        .expect("sond runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tables = String::from_utf8(out.stdout).unwrap();
    assert!(tables.contains("| SOND |") && tables.contains("REUCAOD\\*"));
    let results = std::fs::read_to_string(format!("{root}/docs/results.md")).unwrap();
    let command = format!("cargo run --release -- {}", args.join(" "));
    assert!(
        results.contains(&command),
        "docs/results.md shows the command `{command}`"
    );
    assert!(
        results.contains(&tables),
        "docs/results.md is out of date: paste the output of `{command}` under \
         \"## Tables II and III, reproduced\""
    );
}
