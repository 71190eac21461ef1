//! Measured records: the CSV format `sond` reads, parsed from any reader line by line, with
//! every size bounded before it is stored and every error naming the line and the column.
//!
//! The format (docs/configs.md, "Records"):
//! - lines starting with `#` are comments and blank lines are skipped; a comment
//!   `# rate_hz = 10000` states the sample rate;
//! - the first other line is the header: comma-separated column names, unique and non-empty;
//! - every further line holds one finite number per column;
//! - the sample rate comes from a time column (named `t`, `time` or `time_s`, in seconds,
//!   strictly increasing and evenly spaced to 1e-6 of its step), or from the stated rate; when
//!   both are given they must agree to 1e-6.

use std::io::{BufRead, Read};

use thiserror::Error;

/// Names a time column may have.
pub const TIME_COLUMNS: [&str; 3] = ["t", "time", "time_s"];

/// Relative tolerance of an even time step and of a rate that is stated twice.
pub const TIME_TOLERANCE: f64 = 1e-6;

/// Bounds on what a record may hold, checked while it is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordLimits {
    /// Most numbers (rows × columns) kept.
    pub max_values: usize,
    /// Most columns.
    pub max_columns: usize,
    /// Longest line in bytes.
    pub max_line_bytes: usize,
}

impl Default for RecordLimits {
    /// 16 million numbers (128 MB), 64 columns, lines of 64 KiB.
    fn default() -> Self {
        Self {
            max_values: 16 << 20,
            max_columns: 64,
            max_line_bytes: 64 << 10,
        }
    }
}

/// Why a record was refused: where (line, column) and the rule.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{}{}{message}", line.map_or(String::new(), |l| format!("line {l}: ")), column.as_ref().map_or(String::new(), |c| format!("column `{c}`: ")))]
pub struct RecordError {
    /// 1-based line of the text, if the problem is on one.
    pub line: Option<usize>,
    /// The column's name, if the problem is in one.
    pub column: Option<String>,
    /// The rule that is broken.
    pub message: String,
}

impl RecordError {
    fn at(line: usize, column: Option<&str>, message: impl Into<String>) -> Self {
        Self {
            line: Some(line),
            column: column.map(str::to_string),
            message: message.into(),
        }
    }

    fn whole(message: impl Into<String>) -> Self {
        Self {
            line: None,
            column: None,
            message: message.into(),
        }
    }
}

/// A record read and checked: named columns of equal length, evenly sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Column names, in the file's order.
    pub names: Vec<String>,
    /// The columns' values.
    pub columns: Vec<Vec<f64>>,
    /// Sample rate in Hz.
    pub rate: f64,
    /// Time of the first sample in s (the time column's first value, else 0).
    pub t0: f64,
    /// Which column is the time, if one is.
    pub time_column: Option<usize>,
}

impl Record {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Result<&[f64], RecordError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| {
                RecordError::whole(format!(
                    "no column `{name}` (the record has {})",
                    self.names.join(", ")
                ))
            })
    }

    /// The one data column (not the time) when there is exactly one, else the error that
    /// lists them.
    pub fn only_data_column(&self) -> Result<(&str, &[f64]), RecordError> {
        let data: Vec<usize> = (0..self.names.len())
            .filter(|&i| Some(i) != self.time_column)
            .collect();
        match data.as_slice() {
            [i] => Ok((self.names[*i].as_str(), self.columns[*i].as_slice())),
            [] => Err(RecordError::whole("the record has no data column")),
            _ => Err(RecordError::whole(format!(
                "the record has {} data columns ({}): name one",
                data.len(),
                data.iter()
                    .map(|&i| self.names[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }
}

/// Read one line of at most `max` bytes (without its end of line) into `buf`; `false` at the end.
fn read_line(
    reader: &mut impl BufRead,
    buf: &mut String,
    max: usize,
    line: usize,
) -> Result<bool, RecordError> {
    buf.clear();
    let n = reader
        .by_ref()
        .take(max as u64 + 1)
        .read_line(buf)
        .map_err(|e| RecordError::at(line, None, format!("cannot be read: {e}")))?;
    if n == 0 {
        return Ok(false);
    }
    if n > max && !buf.ends_with('\n') {
        return Err(RecordError::at(
            line,
            None,
            format!("longer than {max} bytes: not a record of numbers"),
        ));
    }
    while buf.ends_with('\n') || buf.ends_with('\r') {
        buf.pop();
    }
    Ok(true)
}

/// The rate stated by a comment `# rate_hz = R` (or `rate_hz: R`), if this is one.
fn stated_rate(comment: &str, line: usize) -> Result<Option<f64>, RecordError> {
    let body = comment.trim_start_matches('#').trim();
    let Some(rest) = body.strip_prefix("rate_hz") else {
        return Ok(None);
    };
    let value = rest.trim_start().trim_start_matches(['=', ':']).trim();
    match value.parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(Some(r)),
        _ => Err(RecordError::at(
            line,
            None,
            format!("`# rate_hz` must be a number > 0 (Hz), not `{value}`"),
        )),
    }
}

/// Parse a CSV record (the format of the module docs). `rate` is a rate given from
/// outside (a config or a flag), which must agree with the record's own if it has one.
pub fn parse_csv(
    mut reader: impl BufRead,
    rate: Option<f64>,
    limits: RecordLimits,
) -> Result<Record, RecordError> {
    let mut buf = String::new();
    let mut line = 0;
    let mut names: Option<Vec<String>> = None;
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut comment_rate = None;
    let mut values = 0usize;
    let mut time_column = None;
    let mut first_step: Option<f64> = None;
    loop {
        line += 1;
        if !read_line(&mut reader, &mut buf, limits.max_line_bytes, line)? {
            break;
        }
        let text = buf.trim();
        if text.is_empty() {
            continue;
        }
        if text.starts_with('#') {
            if let Some(r) = stated_rate(text, line)? {
                comment_rate = Some(r);
            }
            continue;
        }
        let Some(names) = &names else {
            let header: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
            if header.len() > limits.max_columns {
                return Err(RecordError::at(
                    line,
                    None,
                    format!(
                        "{} columns: at most {} are read",
                        header.len(),
                        limits.max_columns
                    ),
                ));
            }
            for (i, n) in header.iter().enumerate() {
                if n.is_empty() {
                    return Err(RecordError::at(
                        line,
                        None,
                        format!("header field {} is empty: every column needs a name", i + 1),
                    ));
                }
                if n.parse::<f64>().is_ok() {
                    return Err(RecordError::at(
                        line,
                        None,
                        format!(
                            "the first line must be a header of column names, not the number `{n}`"
                        ),
                    ));
                }
                if header[..i].contains(n) {
                    return Err(RecordError::at(
                        line,
                        Some(n),
                        "is named twice in the header",
                    ));
                }
            }
            columns = vec![Vec::new(); header.len()];
            time_column = header
                .iter()
                .position(|c| TIME_COLUMNS.contains(&c.as_str()));
            names = Some(header);
            continue;
        };
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != names.len() {
            return Err(RecordError::at(
                line,
                None,
                format!(
                    "{} values where the header has {} columns ({})",
                    fields.len(),
                    names.len(),
                    names.join(", ")
                ),
            ));
        }
        values = values.saturating_add(fields.len());
        if values > limits.max_values {
            return Err(RecordError::at(
                line,
                None,
                format!(
                    "the record holds more than {} numbers, the limit; cut it or analyse a part",
                    limits.max_values
                ),
            ));
        }
        for ((field, name), col) in fields.iter().zip(names).zip(&mut columns) {
            let field = field.trim();
            if field.is_empty() {
                return Err(RecordError::at(line, Some(name), "missing value"));
            }
            let v: f64 = field.parse().map_err(|_| {
                RecordError::at(line, Some(name), format!("`{field}` is not a number"))
            })?;
            if !v.is_finite() {
                return Err(RecordError::at(
                    line,
                    Some(name),
                    format!("{field} is not a finite number"),
                ));
            }
            col.push(v);
        }
        if let Some(i) = time_column {
            check_time(&columns[i], &mut first_step, line, &names[i])?;
        }
    }
    let Some(names) = names else {
        return Err(RecordError::whole(
            "no header line: the record is empty or holds only comments",
        ));
    };
    let n = columns.first().map_or(0, Vec::len);
    if n < 2 {
        return Err(RecordError::whole(format!(
            "{n} sample(s): a record needs at least 2"
        )));
    }
    let stated = match (rate, comment_rate) {
        (Some(a), Some(b)) if (a - b).abs() > TIME_TOLERANCE * a => {
            return Err(RecordError::whole(format!(
                "the rate given, {a} Hz, is not the record's `# rate_hz = {b}`"
            )))
        }
        (a, b) => a.or(b),
    };
    let (rate, t0) = match time_column {
        Some(i) => {
            let t = &columns[i];
            let (r, t0) = ((n - 1) as f64 / (t[n - 1] - t[0]), t[0]);
            if let Some(s) = stated {
                if (s - r).abs() > TIME_TOLERANCE * s {
                    return Err(RecordError::whole(format!(
                        "the stated rate {s} Hz is not the time column's {r} Hz"
                    )));
                }
            }
            (r, t0)
        }
        None => (
            stated.ok_or_else(|| {
                RecordError::whole(format!(
                    "no sample rate: add a time column ({}) or a comment `# rate_hz = R`, or give the rate",
                    TIME_COLUMNS.join(", ")
                ))
            })?,
            0.0,
        ),
    };
    Ok(Record {
        names,
        columns,
        rate,
        t0,
        time_column,
    })
}

/// Check the newest time against the ones before it: strictly increasing, and every step
/// equal to the first to [`TIME_TOLERANCE`] of it.
fn check_time(
    t: &[f64],
    first_step: &mut Option<f64>,
    line: usize,
    name: &str,
) -> Result<(), RecordError> {
    let [.., a, b] = t else {
        return Ok(());
    };
    let dt = b - a;
    if dt <= 0.0 {
        return Err(RecordError::at(
            line,
            Some(name),
            format!("time must increase strictly: {b} s follows {a} s"),
        ));
    }
    let step = *first_step.get_or_insert(dt);
    if (dt - step).abs() > TIME_TOLERANCE * step {
        return Err(RecordError::at(
            line,
            Some(name),
            format!(
                "uneven sampling: {dt} s after the previous sample, where the first step is \
                 {step} s (tolerance {TIME_TOLERANCE} of it); resample the record evenly"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Record, RecordError> {
        parse_csv(text.as_bytes(), None, RecordLimits::default())
    }

    #[test]
    fn a_record_with_a_time_column_has_its_rate() {
        let r = parse("# encoder at rest\nt, speed\n0.0, 1\n0.001, 2\n0.002, 3\n").unwrap();
        assert_eq!(r.names, ["t", "speed"]);
        assert_eq!(r.column("speed").unwrap(), [1.0, 2.0, 3.0]);
        assert!((r.rate - 1000.0).abs() < 1e-9);
        assert_eq!(r.only_data_column().unwrap().0, "speed");
        let r = parse("# rate_hz = 500\nx\n1\n2\n").unwrap();
        assert_eq!((r.rate, r.time_column), (500.0, None));
        let r = parse_csv("x\n1\n2\n".as_bytes(), Some(250.0), RecordLimits::default()).unwrap();
        assert_eq!(r.rate, 250.0);
    }

    #[test]
    fn bad_records_name_the_line_and_the_column() {
        let e = |text: &str| parse(text).unwrap_err().to_string();
        assert_eq!(e("t,x\n0,1\n0.1,\n"), "line 3: column `x`: missing value");
        assert_eq!(
            e("t,x\n0,1\n0.1,abc\n"),
            "line 3: column `x`: `abc` is not a number"
        );
        assert_eq!(
            e("t,x\n0,1\n0.1,NaN\n"),
            "line 3: column `x`: NaN is not a finite number"
        );
        assert!(e("t,x\n0,1\n0.1,2,3\n").starts_with("line 3: 3 values where the header has 2"));
        assert!(e("t,x\n0,1\n0.1,2\n0.1,3\n")
            .starts_with("line 4: column `t`: time must increase strictly"));
        assert!(e("t,x\n0,1\n0.1,2\n0.3,3\n").starts_with("line 4: column `t`: uneven sampling"));
        assert!(e("x\n1\n2\n").starts_with("no sample rate"));
        assert!(e("x\n1\n").contains("at least 2"));
        assert!(e("# only\n").starts_with("no header line"));
        assert!(e("1,2\n3,4\n").contains("must be a header"));
        assert!(e("x,x\n1,2\n").contains("named twice"));
        assert!(e("# rate_hz = -3\nx\n1\n2\n").contains("rate_hz"));
        assert!(e("# rate_hz = 100\nt,x\n0,1\n0.001,2\n").contains("is not the time column's"));
    }

    #[test]
    fn sizes_are_bounded_while_reading() {
        let small = RecordLimits {
            max_values: 4,
            max_columns: 2,
            max_line_bytes: 16,
        };
        let e = parse_csv("x\n1\n2\n3\n4\n5\n".as_bytes(), Some(1.0), small).unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
        let e = parse_csv("a,b,c\n".as_bytes(), Some(1.0), small).unwrap_err();
        assert!(e.message.contains("3 columns"), "{e}");
        // a line without an end is not read whole
        let long = format!("x\n{}", "1".repeat(1000));
        let e = parse_csv(long.as_bytes(), Some(1.0), small).unwrap_err();
        assert!(e.message.contains("longer than 16 bytes"), "{e}");
    }
}
