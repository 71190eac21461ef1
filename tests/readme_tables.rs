//! README.md's "Tables II and III, reproduced" is the output of the command it shows:
//! regenerate it and require it verbatim, so the README cannot drift from the code.

use std::process::Command;

#[test]
fn readme_contains_the_generated_tables_verbatim() {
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
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let command = format!("cargo run --release -- {}", args.join(" "));
    assert!(
        readme.contains(&command),
        "README shows the command `{command}`"
    );
    assert!(
        readme.contains(&tables),
        "README.md is out of date: paste the output of `{command}` under \
         \"## Tables II and III, reproduced\""
    );
}
