//! The speed bench's figures: one list of rows, printed as the Markdown table of
//! docs/performance.md and written as JSON (`--json FILE`) for a script to read.

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde_json::{json, Value};

/// A figure's target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The value must be at least this.
    AtLeast(f64),
    /// The value must be at most this.
    AtMost(f64),
}

impl Target {
    /// Whether `v` meets the target (a NaN never does).
    pub fn met(self, v: f64) -> bool {
        match self {
            Target::AtLeast(t) => v >= t,
            Target::AtMost(t) => v <= t,
        }
    }

    fn json(self) -> Value {
        match self {
            Target::AtLeast(t) => json!({ "at_least": t }),
            Target::AtMost(t) => json!({ "at_most": t }),
        }
    }
}

/// One measured figure: its name (dotted, stable for scripts), value (`None`: not
/// measured), unit and target.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Stable name, e.g. `iadrc.batch.per_c8`.
    pub name: String,
    /// The value; `None` when it could not be measured.
    pub value: Option<f64>,
    /// Unit, e.g. `evaluations/s per core`, `ratio`, `s`, `MB`.
    pub unit: &'static str,
    /// The target, if the issue sets one.
    pub target: Option<Target>,
}

impl Figure {
    /// A figure without a target.
    pub fn new(name: &str, value: f64, unit: &'static str) -> Self {
        Self {
            name: name.to_string(),
            value: Some(value).filter(|v| v.is_finite()),
            unit,
            target: None,
        }
    }

    /// The same figure with `target`.
    pub fn target(mut self, target: Target) -> Self {
        self.target = Some(target);
        self
    }

    /// Whether it meets its target: `None` without a target, `Some(false)` when not
    /// measured.
    pub fn met(&self) -> Option<bool> {
        self.target.map(|t| self.value.is_some_and(|v| t.met(v)))
    }
}

/// One row of the table: what it measures, the measured text, the target text, and the
/// figures behind them (whose targets decide the "met" column).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The first column.
    pub what: String,
    /// The second column.
    pub measured: String,
    /// The third column ("–" if none).
    pub target: String,
    /// The figures of the row.
    pub figures: Vec<Figure>,
}

impl Row {
    /// A row without a target.
    pub fn new(what: impl Into<String>, measured: impl Into<String>) -> Self {
        Self {
            what: what.into(),
            measured: measured.into(),
            target: "–".into(),
            figures: Vec::new(),
        }
    }

    /// The row's target text.
    pub fn target(mut self, text: impl Into<String>) -> Self {
        self.target = text.into();
        self
    }

    /// A figure of the row.
    pub fn figure(mut self, f: Figure) -> Self {
        self.figures.push(f);
        self
    }

    /// "yes" if every targeted figure meets its target, "**no**" if one does not, "–"
    /// if the row has no target.
    fn met(&self) -> &'static str {
        let met: Vec<bool> = self.figures.iter().filter_map(Figure::met).collect();
        match met.is_empty() {
            true => "–",
            false if met.iter().all(|&m| m) => "yes",
            false => "**no**",
        }
    }
}

/// The whole run: where it ran, its rows, and the tables and notes printed after them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// The CPU model.
    pub cpu: String,
    /// Cores available to the bench.
    pub cores: usize,
    /// The SIMD kernels the batch paths picked.
    pub simd: String,
    /// When the run started, UTC, ISO 8601.
    pub date: String,
    /// The figures, in rows.
    pub rows: Vec<Row>,
}

impl Report {
    /// The main table as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::from("| figure | measured | target | met |\n|---|---|---|---|\n");
        for r in &self.rows {
            s += &format!(
                "| {} | {} | {} | {} |\n",
                r.what,
                r.measured,
                r.target,
                r.met()
            );
        }
        s
    }

    /// Every figure with its name, value, unit, target and whether it is met, and the
    /// machine it ran on.
    pub fn json(&self) -> Value {
        let figures: Vec<Value> = self
            .rows
            .iter()
            .flat_map(|r| {
                r.figures.iter().map(move |f| {
                    json!({
                        "name": f.name,
                        "value": f.value,
                        "unit": f.unit,
                        "target": f.target.map(Target::json),
                        "met": f.met(),
                        "row": r.what,
                    })
                })
            })
            .collect();
        json!({
            "bench": "cargo bench --bench speed",
            "date": self.date,
            "cpu": self.cpu,
            "cores": self.cores,
            "simd": self.simd,
            "figures": figures,
        })
    }

    /// Write [`Report::json`] to `path` atomically (a reader sees the old file or the
    /// new one).
    pub fn write_json(&self, path: &Path) -> anyhow::Result<()> {
        let mut text = serde_json::to_string_pretty(&self.json())?;
        text.push('\n');
        app::fsutil::write_atomic(path, text.as_bytes())
    }
}

/// The CPU model named in a `/proc/cpuinfo` text (its first `model name` line).
pub fn cpu_model(cpuinfo: &str) -> Option<String> {
    cpuinfo.lines().find_map(|l| {
        let (key, value) = l.split_once(':')?;
        (key.trim() == "model name").then(|| value.trim().to_string())
    })
}

/// This machine's CPU model, or "unknown" where /proc/cpuinfo does not say.
pub fn this_cpu() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| cpu_model(&t))
        .unwrap_or_else(|| "unknown".into())
}

/// `t` as UTC in ISO 8601 to the second (`1970-01-01T00:00:00Z`; a time before 1970
/// gives the epoch).
pub fn utc(t: SystemTime) -> String {
    let s = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = (s / 86_400, s % 86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

/// The proleptic Gregorian date `days` days after 1970-01-01 (H. Hinnant's
/// `civil_from_days`, for days ≥ 0): year, month 1–12, day 1–31.
fn civil_from_days(days: u64) -> (u64, u64, u64) {
    let z = days + 719_468; // days since 0000-03-01
    let era = z / 146_097;
    let doe = z % 146_097; // day of the 400-year era
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // from 1 March
    let mp = (5 * doy + 2) / 153; // month from March = 0
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = era * 400 + yoe + u64::from(m <= 2);
    (y, m, d)
}

/// This module's checks (run by the bench binary without `--bench`, as `cargo test
/// --bench speed` runs it: a bench without the libtest harness runs no `#[test]`); each
/// panics on a failure.
pub mod checks {
    use super::*;
    use std::time::Duration;

    /// Every check of the module, in turn: their names.
    pub fn all() -> Vec<&'static str> {
        dates_are_the_calendars();
        the_cpu_is_the_first_model_name();
        the_json_file_holds_every_figure_and_is_replaced_whole();
        vec![
            "dates_are_the_calendars",
            "the_cpu_is_the_first_model_name",
            "the_json_file_holds_every_figure_and_is_replaced_whole",
        ]
    }

    fn dates_are_the_calendars() {
        let at = |s: u64| utc(UNIX_EPOCH + Duration::from_secs(s));
        // values from `date -u -d @S`
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(951_868_799), "2000-02-29T23:59:59Z");
        assert_eq!(at(4_107_542_399), "2100-02-28T23:59:59Z");
        assert_eq!(at(4_107_542_400), "2100-03-01T00:00:00Z");
        assert_eq!(at(1_798_675_200), "2026-12-31T00:00:00Z");
        assert_eq!(
            utc(UNIX_EPOCH - Duration::from_secs(5)),
            "1970-01-01T00:00:00Z"
        );
        // every day for 500 years: the next day is one more, months roll over
        let mut last = civil_from_days(0);
        for d in 1..(500 * 366) {
            let now = civil_from_days(d);
            let next_day = (last.0, last.1, last.2 + 1);
            let next_month = (last.0 + u64::from(last.1 == 12), last.1 % 12 + 1, 1);
            assert!(now == next_day || now == next_month, "{last:?} -> {now:?}");
            if now == next_month {
                let y = last.0;
                let leap = y.is_multiple_of(4) && (!y.is_multiple_of(100) || y.is_multiple_of(400));
                let len = [
                    31,
                    28 + u64::from(leap),
                    31,
                    30,
                    31,
                    30,
                    31,
                    31,
                    30,
                    31,
                    30,
                    31,
                ];
                assert_eq!(last.2, len[last.1 as usize - 1], "{last:?}");
            }
            last = now;
        }
    }

    fn the_cpu_is_the_first_model_name() {
        let text = "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9B14\n\
                    processor\t: 1\nmodel name\t: AMD EPYC 9B14\n";
        assert_eq!(cpu_model(text).as_deref(), Some("AMD EPYC 9B14"));
        assert_eq!(cpu_model("processor : 0\n"), None);
    }

    fn the_json_file_holds_every_figure_and_is_replaced_whole() {
        let report = Report {
            cpu: "AMD EPYC".into(),
            cores: 2,
            simd: "Avx512".into(),
            date: "2026-12-22T10:00:00Z".into(),
            rows: vec![
                Row::new("a rate", "10 (2.00× C)")
                    .target("≥ 1× C")
                    .figure(Figure::new("x.rate", 10.0, "evaluations/s per core"))
                    .figure(Figure::new("x.per_c", 2.0, "ratio").target(Target::AtLeast(1.0))),
                Row::new("memory", "31 MB")
                    .target("≤ 30 MB")
                    .figure(Figure::new("mem", 31.0, "MB").target(Target::AtMost(30.0))),
                Row::new("missing", "not measured")
                    .figure(Figure::new("gone", f64::NAN, "ratio").target(Target::AtLeast(1.0))),
            ],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("speed.json");
        std::fs::write(&path, "old").unwrap();
        report.write_json(&path).unwrap();
        let back: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(back, report.json());
        assert_eq!(back["cpu"], "AMD EPYC");
        assert_eq!(back["cores"], 2);
        let f = back["figures"].as_array().unwrap();
        let names: Vec<&str> = f.iter().map(|f| f["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["x.rate", "x.per_c", "mem", "gone"]);
        assert_eq!(f[0]["target"], Value::Null);
        assert_eq!(f[0]["met"], Value::Null);
        assert_eq!(f[1]["target"], json!({ "at_least": 1.0 }));
        assert_eq!(f[1]["met"], true);
        assert_eq!(f[1]["unit"], "ratio");
        assert_eq!(f[2]["met"], false);
        assert_eq!(f[3]["value"], Value::Null);
        assert_eq!(f[3]["met"], false);
        // nothing but the file is left in the directory (no temporary)
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // a directory that does not exist is an error, not a panic
        assert!(report.write_json(&dir.path().join("no/such.json")).is_err());
        let table = report.markdown();
        assert!(
            table.contains("| a rate | 10 (2.00× C) | ≥ 1× C | yes |"),
            "{table}"
        );
        assert!(
            table.contains("| memory | 31 MB | ≤ 30 MB | **no** |"),
            "{table}"
        );
    }
}
