//! `--format csv`: one row per tuned parameter, `name,value,unit`, then the sample
//! period (units as in each method's parameter table, docs/configs.md; a controller's
//! parameters by config path, with their units).

use std::fmt::Write;

use super::Exporter;
use crate::controller::ControllerSet;
use crate::filter::FilterSet;
use crate::{lit, ExportSet};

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

/// The unit of parameter `name` of method `kind` (`-` for dimensionless).
fn unit(kind: &str, name: &str) -> &'static str {
    match (kind, name) {
        ("sond", "c") => "signal units",
        ("sond", "rho") => "rad/s",
        ("hgtd", "a2") => "1/s",
        ("hgtd", "tau") => "s",
        ("red" | "reucaod", "c2") => "signal units/s^2",
        ("red", "lambda1") => "sqrt(signal units)/s",
        ("red", "lambda2") | ("reucaod", "k2") => "signal units/s^2",
        ("hcnd", "k2") => "1/s",
        ("hcnd", "k4") => "1/s^2",
        ("rcnd", "epsilon") | ("reucaod", "tu") | ("han_td", "h0") => "s",
        ("han_td", "r") => "signal units/s^2",
        ("linear_td", "wn") => "rad/s",
        ("savgol", "window") => "s",
        ("savgol", "delay") => "samples",
        ("butterworth", "cutoff") => "Hz",
        _ => "-",
    }
}

/// The CSV text of method `kind`'s parameters and the sample period `ts`.
fn render(kind: &str, params: &[(&'static str, f64)], ts: f64) -> String {
    let mut o = String::from("name,value,unit\n");
    for (n, v) in params {
        let _ = writeln!(o, "{n},{},{}", lit(*v), unit(kind, n));
    }
    let _ = writeln!(o, "ts,{},s", lit(ts));
    o
}
