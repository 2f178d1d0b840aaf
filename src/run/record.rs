//! Recording of a coupled run, the one path of every driven system (co-simulation or monolithic): which
//! outputs (`unit.name` or a plain name), the streamed CSV (`time,<unit>.<name>,…`, flushed row by row so
//! that a failing run keeps everything up to the failure) and the largest safety factors with where and
//! when.

pub use crate::master::system::split_unit;
use std::io::Write;
use std::path::Path;

/// Where and when a recorded quantity reached its largest value.
#[derive(Debug, Clone)]
pub struct Extreme {
    /// Variable (`unit.name`).
    pub name: String,
    /// Largest value.
    pub value: f64,
    /// When, s.
    pub time: f64,
}

/// A recorded variable: unit index (0 train, 1 bridge), value reference, `unit.name`.
pub type Recorded = (usize, u32, String);

/// The recorded variables for `record` (every output when empty). `find(unit, name)` gives the value
/// reference of a Float64 variable of that unit; `outputs(unit)` every Float64 output as (vr, name).
/// A name is tried as `unit.name` first, then whole in either unit (a variable may itself start with a
/// unit's label, as the train's `train.Q0`). Each column is named by [`column`]: one prefix, the unit's
/// label.
pub fn resolve(
    record: &[String],
    labels: [&str; 2],
    find: impl Fn(usize, &str) -> Option<u32>,
    outputs: impl Fn(usize) -> Vec<(u32, String)>,
) -> Result<Vec<Recorded>, String> {
    let mut rec = Vec::new();
    if record.is_empty() {
        for i in 0..2 {
            rec.extend(outputs(i).into_iter().map(|(vr, n)| (i, vr, column(labels[i], &n))));
        }
        return Ok(rec);
    }
    for r in record {
        let mut tries: Vec<(Vec<usize>, &str)> = Vec::new();
        if let Some((i, n)) = split_unit(r, &labels) {
            tries.push((vec![i], n));
        }
        tries.push((vec![0, 1], r.as_str()));
        let mut found = false;
        for (ui, name) in tries {
            for i in ui {
                if let Some(vr) = find(i, name) {
                    rec.push((i, vr, column(labels[i], name)));
                    found = true;
                }
            }
            if found {
                break;
            }
        }
        if !found {
            return Err(format!("--record {r}: no Float64 variable of that name in either unit"));
        }
    }
    Ok(rec)
}

/// The recorded column of variable `name` of the unit labelled `label`: `label.name`, or the name
/// itself when it already starts with `label.` (the train's `train.Q0` is recorded as `train.Q0`, not
/// `train.train.Q0`).
pub fn column(label: &str, name: &str) -> String {
    if split_unit(name, &[label]).is_some() {
        name.to_string()
    } else {
        format!("{label}.{name}")
    }
}


/// The results file being written, and the running maxima of the safety factors.
pub struct Recorder {
    path: String,
    w: std::io::BufWriter<std::fs::File>,
    names: Vec<String>,
    /// (column, kind) of the recorded per-wheel, per-wheelset and per-bogie safety factors (the units'
    /// own running maxima `max.*` are recorded like any output, not counted here).
    factors: Vec<(usize, usize)>,
    extremes: Vec<Extreme>,
}

/// The safety factors tracked, by the suffix of their output names.
const KINDS: [&str; 3] = ["nadal", "prudhomme", "unloading"];

impl Recorder {
    /// Create the file and write its header.
    pub fn create(path: &Path, rec: &[Recorded]) -> std::io::Result<Self> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        write!(w, "time")?;
        for (_, _, n) in rec {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        let names: Vec<String> = rec.iter().map(|r| r.2.clone()).collect();
        let factors = names
            .iter()
            .enumerate()
            .filter(|(_, n)| !n.contains(".max."))
            .filter_map(|(i, n)| KINDS.iter().position(|k| n.ends_with(&format!(".{k}"))).map(|k| (i, k)))
            .collect();
        let extremes = KINDS.iter().map(|k| Extreme { name: format!("(no {k} output recorded)"), value: f64::NEG_INFINITY, time: 0.0 }).collect();
        Ok(Self { path: path.display().to_string(), w, names, factors, extremes })
    }

    /// The file's name, for messages.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Write the row of time `t` (values in the order of the recorded variables) and flush it.
    pub fn write_row(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        for &(i, k) in &self.factors {
            let e = &mut self.extremes[k];
            if row[i] > e.value {
                e.value = row[i];
                e.time = t;
                e.name.clone_from(&self.names[i]);
            }
        }
        write!(self.w, "{t}")?;
        for v in row {
            write!(self.w, ",{v}")?;
        }
        writeln!(self.w)?;
        self.w.flush()
    }

    /// Largest Nadal, Prud'homme and unloading factor so far over the recorded wheels, wheelsets and
    /// bogies, with the variable and the time (kinds without a recorded output are left out).
    pub fn extremes(&self) -> Vec<Extreme> {
        self.extremes.iter().filter(|e| e.value.is_finite()).cloned().collect()
    }

    /// Flush what is buffered (after a failure).
    pub fn flush(&mut self) {
        let _ = self.w.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_carry_one_prefix() {
        let vars = [("train.Q0", 30u32), ("max.nadal", 31), ("wheelset[1].left.Fz", 40)];
        let find = |u: usize, n: &str| if u == 0 { vars.iter().find(|v| v.0 == n).map(|v| v.1) } else { None };
        let outputs = |u: usize| if u == 0 { vars.iter().map(|v| (v.1, v.0.to_string())).collect() } else { vec![] };
        let all = resolve(&[], ["train", "bridge"], find, outputs).unwrap();
        let names: Vec<&str> = all.iter().map(|r| r.2.as_str()).collect();
        assert_eq!(names, ["train.Q0", "train.max.nadal", "train.wheelset[1].left.Fz"]);
        let some = resolve(&["train.Q0".into(), "wheelset[1].left.Fz".into()], ["train", "bridge"], find, outputs).unwrap();
        assert_eq!(some, vec![(0, 30, "train.Q0".to_string()), (0, 40, "train.wheelset[1].left.Fz".to_string())]);
    }
}
