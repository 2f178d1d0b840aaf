//! Input signals of a run (time series read from CSV) and start values given as `NAME=VALUE`.

use super::driver::RunError;
use std::path::Path;

/// A time series for inputs, read from CSV: header `time,<name>,...`, time increasing, SI units.
#[derive(Debug, Clone)]
pub struct Signal {
    /// Where it came from.
    pub file: String,
    /// Times, s.
    pub time: Vec<f64>,
    /// Columns: (variable name, values).
    pub columns: Vec<(String, Vec<f64>)>,
}

/// Largest magnitude of a signal value: every input a unit takes from a signal is a ground
/// acceleration (m/s², 10 g is 98) or a wind speed (m/s); beyond this it is a mistake, which the units
/// would only report later as an unphysical state, without the file.
pub const MAX_SIGNAL: f64 = 1000.0;

fn setup(m: String) -> RunError {
    RunError::Setup(m)
}

impl Signal {
    /// Read a CSV time series.
    pub fn read(path: &Path) -> Result<Self, RunError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| setup(format!("{file}: cannot read the signal file: {e}")))?;
        Self::parse(&text, &file)
    }

    /// Parse CSV text; `file` labels the errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, RunError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or_else(|| setup(format!("{file}: empty: expected a header line time,<variable>,...")))?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        if names.first().map(String::as_str) != Some("time") || names.len() < 2 {
            return Err(setup(format!("{file}:1: expected a header time,<variable>,... but found \"{header}\"")));
        }
        for (j, n) in names.iter().enumerate() {
            if let Some(i) = names[..j].iter().position(|m| m == n) {
                return Err(setup(format!("{file}:1: expected each column once but {n} is both column {} and column {}", i + 1, j + 1)));
            }
        }
        let mut time = Vec::new();
        let mut cols = vec![Vec::new(); names.len() - 1];
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != names.len() {
                return Err(setup(format!("{file}:{}: expected {} values but found {}", i + 1, names.len(), fields.len())));
            }
            for (j, f) in fields.iter().enumerate() {
                let v: f64 = f.trim().parse().map_err(|_| setup(format!("{file}:{}: column {}: expected a number but found \"{}\"", i + 1, names[j], f.trim())))?;
                if !v.is_finite() {
                    return Err(setup(format!("{file}:{}: column {}: expected a finite number but found {v}", i + 1, names[j])));
                }
                if j > 0 && v.abs() > MAX_SIGNAL {
                    return Err(setup(format!("{file}:{}: column {}: expected a value within ±{MAX_SIGNAL} but found {v}", i + 1, names[j])));
                }
                if j == 0 {
                    if let Some(&last) = time.last() {
                        if v <= last {
                            return Err(setup(format!("{file}:{}: expected time > {last} (increasing) but found {v}", i + 1)));
                        }
                    }
                    time.push(v);
                } else {
                    cols[j - 1].push(v);
                }
            }
        }
        if time.len() < 2 {
            return Err(setup(format!("{file}: expected at least two rows of data but found {}", time.len())));
        }
        Ok(Self { file: file.into(), time, columns: names.into_iter().skip(1).zip(cols).collect() })
    }

    /// Value of column `c` at time `t`, linearly interpolated; held constant outside the series.
    pub fn value(&self, c: usize, t: f64) -> f64 {
        let (ts, vs) = (&self.time, &self.columns[c].1);
        if t <= ts[0] {
            return vs[0];
        }
        if t >= ts[ts.len() - 1] {
            return vs[vs.len() - 1];
        }
        let i = ts.partition_point(|&x| x <= t) - 1;
        let w = (t - ts[i]) / (ts[i + 1] - ts[i]);
        vs[i] + w * (vs[i + 1] - vs[i])
    }
}

/// Parse `NAME=VALUE`.
pub fn parse_set(s: &str) -> Result<(String, String), String> {
    let (n, v) = s.split_once('=').ok_or_else(|| format!("expected NAME=VALUE but got \"{s}\""))?;
    Ok((n.trim().to_string(), v.trim().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signal_interpolates_and_holds() {
        let s = Signal::parse("time,ground.ay\n0,0\n1,2\n2,-2\n", "a.csv").unwrap();
        assert_eq!(s.value(0, 0.5), 1.0);
        assert_eq!(s.value(0, 1.5), 0.0);
        assert_eq!(s.value(0, 5.0), -2.0);
        assert_eq!(s.value(0, -1.0), 0.0);
    }

    #[test]
    fn signal_errors_name_file_line_and_column() {
        let e = Signal::parse("time,ground.ay\n0,0\n1,x\n", "a.csv").unwrap_err().to_string();
        assert_eq!(e, "a.csv:3: column ground.ay: expected a number but found \"x\"");
        let e = Signal::parse("time,ground.ay\n0,0\n0,1\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:3: expected time > 0"), "{e}");
        let e = Signal::parse("t,ground.ay\n0,0\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:1: expected a header time,"), "{e}");
        let e = Signal::parse("time,a,b\n0,0\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:2: expected 3 values but found 2"), "{e}");
    }

    #[test]
    fn a_column_given_twice_is_refused() {
        let e = Signal::parse("time,ground.ay,car[1].wind.u,ground.ay\n0,0,0,0\n1,1,2,3\n", "a.csv").unwrap_err().to_string();
        assert_eq!(e, "a.csv:1: expected each column once but ground.ay is both column 2 and column 4");
        let e = Signal::parse("time,ground.ay,time\n0,0,0\n1,1,1\n", "b.csv").unwrap_err().to_string();
        assert_eq!(e, "b.csv:1: expected each column once but time is both column 1 and column 3");
    }

    #[test]
    fn set_parsing() {
        assert_eq!(parse_set("speed=83.3").unwrap(), ("speed".into(), "83.3".into()));
        assert!(parse_set("speed").is_err());
    }
}
