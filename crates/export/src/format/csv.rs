//! `--format csv`: one row per tuned parameter, `name,value,unit`, then the sample
//! period (units as in each method's parameter table, docs/configs.md; a controller's
//! parameters by config path, with their units).

use std::fmt::Write;

use super::Exporter;
use crate::controller::ControllerSet;
use crate::filter::FilterSet;
use crate::{lit, ExportSet};
use sim::spec::MethodParams;

/// The CSV format.
pub(crate) struct Csv;

impl Exporter for Csv {
    fn name(&self) -> &'static str {
        "csv"
    }

    fn title(&self) -> &'static str {
        "One row per parameter: name, value, unit"
    }

    fn differentiator(&self, set: &ExportSet) -> String {
        render(&set.kind, &set.params, set.ts)
    }

    fn controller(&self, set: &ControllerSet) -> String {
        let mut o = String::from("name,value,unit\n");
        for p in &set.params {
            let _ = writeln!(o, "{},{},{}", p.path, lit(p.value), p.unit);
        }
        let _ = writeln!(o, "ts,{},s", lit(set.ts));
        o
    }

    fn filter(&self, set: &FilterSet) -> String {
        render(&set.kind, &set.params, set.filter.ts)
    }
}

/// The CSV text of method `kind`'s parameters and the sample period `ts`.
fn render(kind: &str, params: &[(&'static str, f64)], ts: f64) -> String {
    let mut o = String::from("name,value,unit\n");
    for (n, v) in params {
        let _ = writeln!(o, "{n},{},{}", lit(*v), MethodParams::unit_of(kind, n));
    }
    let _ = writeln!(o, "ts,{},s", lit(ts));
    o
}
