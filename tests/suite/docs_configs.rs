//! docs/configs.md documents every parameter of every method: each kind has a
//! subsection and each field a table row, so the docs cannot lose a field.

use sim::spec::MethodParams;
use sim::{
    HanTdParams, HcndParams, HgtdParams, LinearTdParams, RcndParams, RedParams, ReucaodParams,
    SondParams,
};

#[test]
fn every_method_field_has_a_row() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/configs.md"))
        .expect("docs/configs.md");
    let methods = [
        MethodParams::Sond(SondParams::PAPER),
        MethodParams::Hgtd(HgtdParams::PAPER),
        MethodParams::Red(RedParams::PAPER),
        MethodParams::Hcnd(HcndParams::PAPER),
        MethodParams::Rcnd(RcndParams::PAPER),
        MethodParams::Reucaod(ReucaodParams::PAPER),
        MethodParams::HanTd(HanTdParams::DEFAULT),
        MethodParams::LinearTd(LinearTdParams::DEFAULT),
    ];
    for m in methods {
        let v = serde_json::to_value(&m).unwrap();
        let obj = v.as_object().unwrap();
        let kind = obj["kind"].as_str().unwrap();
        let start = doc
            .find(&format!("### `{kind}`"))
            .unwrap_or_else(|| panic!("docs/configs.md has a subsection for `{kind}`"));
        let section = &doc[start..];
        let section = &section[..section[4..].find("\n### ").map_or(section.len(), |i| i + 4)];
        for field in obj.keys().filter(|k| *k != "kind") {
            assert!(
                section.contains(&format!("| `{field}` |")),
                "docs/configs.md: `{kind}` lacks a row for `{field}`"
            );
        }
    }
}
