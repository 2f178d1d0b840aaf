//! Recorded accelerograms: a PEER NGA `.AT2` file or a plain two-column CSV (time, acceleration).
//!
//! Both are read into equally spaced samples in m/s², starting at the record's time 0 (a CSV's first
//! time is the record's 0). Every line is checked; an error names the file, the line, what was
//! expected there and what came.
//!
//! **AT2** (the PEER ground-motion database's text format): four header lines, then the samples in
//! units of g, any number per line, separated by blanks:
//! - lines 1–2: free text (database, event, station, component);
//! - line 3: must say that the series is an acceleration in units of g
//!   (`ACCELERATION TIME SERIES IN UNITS OF G`, or `… TIME HISTORY …` in older files);
//! - line 4: the number of samples and the time step, in either usual form:
//!   `NPTS=  5590, DT=   .0050 SEC` (NGA-West2) or `  5590    0.0050    NPTS, DT` (older files).
//!
//! **CSV**: `#` comment lines and blank lines are skipped; an optional header line (its first field
//! not a number); then rows `time, acceleration` (s and the unit the caller states: g or m/s²), time
//! increasing with a constant step (each step within 0.1 % of the first; the record's step is the
//! mean step).

use super::FieldError;

/// Standard gravity, m/s² (the g of records given in units of g).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Most samples of one record: 2²⁴ (46 h at 0.01 s): a bound checked before anything is allocated.
pub const MAX_RECORD_SAMPLES: usize = 1 << 24;

/// Largest |acceleration| accepted, in g: 10 g. A larger value means a file in other units
/// (cm/s², m/s² read as g) rather than a ground motion.
pub const MAX_ACCELERATION_G: f64 = 10.0;

/// Unit of the accelerations of a CSV record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccelerationUnit {
    /// Units of standard gravity, g = 9.80665 m/s².
    G,
    /// m/s².
    MetresPerSecondSquared,
}

impl AccelerationUnit {
    /// The unit's name as written in a scenario: `g` or `m/s2`.
    pub fn name(self) -> &'static str {
        match self {
            AccelerationUnit::G => "g",
            AccelerationUnit::MetresPerSecondSquared => "m/s2",
        }
    }

    /// From its name (`g`, `m/s2`; `m/s^2` and `m/s²` are accepted too).
    pub fn parse(name: &str) -> Option<Self> {
        match name.trim() {
            "g" | "G" => Some(AccelerationUnit::G),
            "m/s2" | "m/s^2" | "m/s²" => Some(AccelerationUnit::MetresPerSecondSquared),
            _ => None,
        }
    }

    fn to_si(self) -> f64 {
        match self {
            AccelerationUnit::G => STANDARD_GRAVITY,
            AccelerationUnit::MetresPerSecondSquared => 1.0,
        }
    }
}

/// A recorded ground acceleration, equally spaced.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedAccelerogram {
    /// Time step, s.
    pub dt: f64,
    /// Samples from the record's t = 0, m/s².
    pub acc: Vec<f64>,
    /// The first two header lines of an AT2 file (event and station), empty for a CSV.
    pub title: String,
}

fn line_key(n: usize) -> String {
    format!("line {n}")
}

fn number(file: &str, line: usize, token: &str, what: &str) -> Result<f64, FieldError> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(FieldError { file: file.into(), key: line_key(line), expected: what.into(), found: format!("`{token}`") }),
    }
}

fn check_acceleration(file: &str, line: usize, a_g: f64) -> Result<(), FieldError> {
    if a_g.abs() <= MAX_ACCELERATION_G {
        Ok(())
    } else {
        Err(FieldError {
            file: file.into(),
            key: line_key(line),
            expected: format!("an acceleration of at most {MAX_ACCELERATION_G} g in magnitude (are the units right?)"),
            found: format!("{a_g} g"),
        })
    }
}

/// NPTS and DT from the fourth line of an AT2 file, in either of its usual forms.
fn at2_npts_dt(file: &str, text: &str) -> Result<(usize, f64), FieldError> {
    let err = |found: String| FieldError {
        file: file.into(),
        key: line_key(4),
        expected: "the number of samples and the time step: `NPTS= n, DT= dt SEC` or `n dt NPTS, DT`".into(),
        found,
    };
    let upper = text.to_ascii_uppercase();
    let (npts, dt) = if let (Some(i), Some(j)) = (upper.find("NPTS="), upper.find("DT=")) {
        let after = |k: usize| upper[k..].trim_start().split(|c: char| c == ',' || c.is_whitespace()).next().unwrap_or("").to_string();
        (after(i + 5), after(j + 3))
    } else {
        let tokens: Vec<&str> = upper.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()).collect();
        match tokens.as_slice() {
            [n, d, "NPTS", "DT", ..] => (n.to_string(), d.to_string()),
            _ => return Err(err(format!("`{}`", text.trim()))),
        }
    };
    let npts: usize = npts.parse().map_err(|_| err(format!("NPTS `{npts}` (expected a whole number)")))?;
    let dt: f64 = dt.parse().map_err(|_| err(format!("DT `{dt}` (expected a number of seconds)")))?;
    if !(2..=MAX_RECORD_SAMPLES).contains(&npts) {
        return Err(FieldError { file: file.into(), key: line_key(4), expected: format!("NPTS between 2 and {MAX_RECORD_SAMPLES}"), found: npts.to_string() });
    }
    if !(dt > 0.0 && dt <= 1.0) {
        return Err(FieldError { file: file.into(), key: line_key(4), expected: "DT in (0, 1] s".into(), found: dt.to_string() });
    }
    Ok((npts, dt))
}

/// Read the text of a PEER NGA `.AT2` file; `file` labels the errors.
pub fn parse_at2(text: &str, file: &str) -> Result<RecordedAccelerogram, FieldError> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 4 {
        return Err(FieldError { file: file.into(), key: line_key(lines.len() + 1), expected: "the four header lines of an AT2 file".into(), found: "the end of the file".into() });
    }
    let units = lines[2].to_ascii_uppercase();
    if !(units.contains("ACCELERATION") && units.contains("UNITS OF G")) {
        return Err(FieldError {
            file: file.into(),
            key: line_key(3),
            expected: "`ACCELERATION TIME SERIES IN UNITS OF G` (an acceleration record in g)".into(),
            found: format!("`{}`", lines[2].trim()),
        });
    }
    let (npts, dt) = at2_npts_dt(file, lines[3])?;
    let mut acc = Vec::with_capacity(npts);
    for (i, line) in lines.iter().enumerate().skip(4) {
        for token in line.split_whitespace() {
            if acc.len() == npts {
                return Err(FieldError { file: file.into(), key: line_key(i + 1), expected: format!("no more than NPTS = {npts} samples"), found: format!("more (`{token}`)") });
            }
            let a = number(file, i + 1, token, "an acceleration in g (a number)")?;
            check_acceleration(file, i + 1, a)?;
            acc.push(a * STANDARD_GRAVITY);
        }
    }
    if acc.len() < npts {
        return Err(FieldError { file: file.into(), key: line_key(lines.len()), expected: format!("NPTS = {npts} samples"), found: format!("{} samples at the end of the file", acc.len()) });
    }
    let title = lines[..2].iter().map(|l| l.trim()).collect::<Vec<_>>().join(" / ");
    Ok(RecordedAccelerogram { dt, acc, title })
}

/// Read the text of a two-column CSV record (time in s, acceleration in `unit`); `file` labels the
/// errors.
pub fn parse_csv(text: &str, file: &str, unit: AccelerationUnit) -> Result<RecordedAccelerogram, FieldError> {
    let err = |line: usize, expected: String, found: String| FieldError { file: file.into(), key: line_key(line), expected, found };
    let mut rows: Vec<(usize, f64, f64)> = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(err(i + 1, "two fields: time (s), acceleration".into(), format!("{} fields in `{l}`", fields.len())));
        }
        if std::mem::take(&mut first) && fields[0].parse::<f64>().is_err() {
            continue; // the header line
        }
        if rows.len() == MAX_RECORD_SAMPLES {
            return Err(err(i + 1, format!("at most {MAX_RECORD_SAMPLES} samples"), "more".into()));
        }
        let t = number(file, i + 1, fields[0], "a time in s (a number)")?;
        let a = number(file, i + 1, fields[1], &format!("an acceleration in {} (a number)", unit.name()))?;
        check_acceleration(file, i + 1, a * unit.to_si() / STANDARD_GRAVITY)?;
        rows.push((i + 1, t, a * unit.to_si()));
    }
    if rows.len() < 2 {
        return Err(err(text.lines().count().max(1), "at least two rows `time, acceleration`".into(), format!("{} rows", rows.len())));
    }
    for w in rows.windows(2) {
        if !(w[1].1 > w[0].1) {
            return Err(err(w[1].0, format!("a time after {} s (increasing)", w[0].1), format!("{} s", w[1].1)));
        }
    }
    // Each step within 0.1 % of the first; the record's step is the mean (times are often rounded).
    let first = rows[1].1 - rows[0].1;
    for w in rows.windows(2) {
        let step = w[1].1 - w[0].1;
        if (step - first).abs() > 1e-3 * first {
            return Err(err(w[1].0, format!("a constant time step of {first} s (within 0.1 %) after {} s", w[0].1), format!("{} s (step {step} s)", w[1].1)));
        }
    }
    let dt = (rows[rows.len() - 1].1 - rows[0].1) / (rows.len() - 1) as f64;
    if dt > 1.0 {
        return Err(err(rows[1].0, "a time step of at most 1 s".into(), format!("{dt} s")));
    }
    Ok(RecordedAccelerogram { dt, acc: rows.into_iter().map(|r| r.2).collect(), title: String::new() })
}

/// Read a record file: `.AT2` (any case) as a PEER NGA file, anything else as a CSV in `csv_unit`.
pub fn read_accelerogram(path: &std::path::Path, csv_unit: AccelerationUnit) -> Result<RecordedAccelerogram, FieldError> {
    let file = path.display().to_string();
    let text = super::read_text(path).map_err(|e| FieldError { file: file.clone(), key: "(file)".into(), expected: "a readable accelerogram file".into(), found: e.to_string() })?;
    if is_at2(path) {
        parse_at2(&text, &file)
    } else {
        parse_csv(&text, &file, csv_unit)
    }
}

/// Whether the file is read as an AT2 file (extension `.AT2`, any case).
pub fn is_at2(path: &std::path::Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("at2"))
}
