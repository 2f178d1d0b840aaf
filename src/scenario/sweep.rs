//! Sweep files: a base scenario and the axes of a running-safety chart (train speed, earthquake or wind
//! intensity, records), expanded into numbered points.
//!
//! ```toml
//! description = "running-safety chart, v1 span"
//! base = "default.toml"               # a scenario file (relative to this file), or an inline [scenario]
//! records = 3                         # independent records (earthquake or track seeds) per point
//! [axes]
//! speed_kmh = [200, 250, 300]         # or { from = 200, to = 350, step = 25 }
//! earthquake.ag = [0.862, 1.05]       # or earthquake.return_period (with pga_table) or wind.mean
//! ```
//!
//! Points are numbered from 0, speed outermost, then intensity, then record. Every key is checked:
//! an unknown key, an empty axis or a bad range is an error naming the file, the key and the problem.

use super::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// An error of a sweep file.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A key is unknown, missing, mistyped or out of range.
    #[error("{file}: {key}: {problem}")]
    Key {
        /// The file.
        file: String,
        /// The key (dotted).
        key: String,
        /// What is wrong.
        problem: String,
    },
    /// The base scenario is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// What the intensity axis sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntensityKind {
    /// Design ground acceleration `earthquake.ag`, m/s².
    Pga,
    /// Return period of the earthquake, years (its PGA from the sweep's `pga_table`).
    ReturnPeriod,
    /// Mean wind speed `wind.mean`, m/s.
    WindMean,
}

impl IntensityKind {
    /// Column name of the intensity in the results table.
    pub fn column(self) -> &'static str {
        match self {
            IntensityKind::Pga | IntensityKind::ReturnPeriod => "ag",
            IntensityKind::WindMean => "wind_mean",
        }
    }

    /// Axis label with the unit.
    pub fn label(self) -> &'static str {
        match self {
            IntensityKind::Pga | IntensityKind::ReturnPeriod => "PGA a_g (m/s²)",
            IntensityKind::WindMean => "mean wind speed (m/s)",
        }
    }
}

/// The intensity axis.
#[derive(Debug, Clone, PartialEq)]
pub struct IntensityAxis {
    /// What it sweeps.
    pub kind: IntensityKind,
    /// The swept values: a_g (m/s²), return periods (years) or mean wind speeds (m/s).
    pub values: Vec<f64>,
    /// Return period (years) and PGA (m/s²) pairs, increasing; empty unless given.
    pub pga_table: Vec<(f64, f64)>,
}

impl IntensityAxis {
    /// The intensity (a_g in m/s² or mean wind in m/s) of a swept value.
    pub fn intensity(&self, value: f64) -> f64 {
        match self.kind {
            IntensityKind::ReturnPeriod => self.pga_table.iter().find(|(t, _)| *t == value).map(|p| p.1).unwrap_or(f64::NAN),
            _ => value,
        }
    }

    /// Return period of a PGA by linear interpolation in `pga_table` (None outside it or without one).
    pub fn return_period(&self, ag: f64) -> Option<f64> {
        self.pga_table.windows(2).find(|w| ag >= w[0].1 && ag <= w[1].1).map(|w| {
            let f = if w[1].1 > w[0].1 { (ag - w[0].1) / (w[1].1 - w[0].1) } else { 0.0 };
            w[0].0 + f * (w[1].0 - w[0].0)
        })
    }
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Number, from 0.
    pub index: usize,
    /// Train speed, km/h.
    pub speed_kmh: f64,
    /// Intensity: a_g (m/s²) or mean wind (m/s); the base scenario's when there is no intensity axis.
    pub intensity: f64,
    /// Return period, years, on a return-period axis.
    pub return_period: Option<f64>,
    /// Record number, from 0.
    pub record: usize,
    /// Seed of the record (earthquake seed, or track seed without an earthquake).
    pub seed: u64,
}

/// A sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The file (for messages).
    pub file: String,
    /// One-line description.
    pub description: String,
    /// The base scenario.
    pub base: Scenario,
    /// Train speeds, km/h (the base scenario's when not swept).
    pub speeds: Vec<f64>,
    /// The intensity axis, if any.
    pub intensity: Option<IntensityAxis>,
    /// Records per point.
    pub records: usize,
}

/// Largest number of points of one sweep.
pub const MAX_POINTS: usize = 100_000;

struct Reader<'a> {
    file: &'a str,
}

impl Reader<'_> {
    fn err<T>(&self, key: &str, problem: impl Into<String>) -> Result<T, SweepError> {
        Err(SweepError::Key { file: self.file.into(), key: key.into(), problem: problem.into() })
    }

    fn table<'t>(&self, v: &'t toml::Value, key: &str) -> Result<&'t toml::Table, SweepError> {
        v.as_table().map_or_else(|| self.err(key, format!("expected a table but got {v}")), Ok)
    }

    fn only(&self, t: &toml::Table, prefix: &str, known: &[&str]) -> Result<(), SweepError> {
        match t.keys().find(|k| !known.contains(&k.as_str())) {
            Some(k) => self.err(&format!("{prefix}{k}"), format!("unknown key (expected one of {})", known.join(", "))),
            None => Ok(()),
        }
    }

    fn number(&self, v: &toml::Value, key: &str) -> Result<f64, SweepError> {
        match v {
            toml::Value::Float(x) if x.is_finite() => Ok(*x),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => self.err(key, format!("expected a finite number but got {other}")),
        }
    }

    /// A list of numbers or `{ from, to, step }`, non-empty, each value in `range`.
    fn axis(&self, v: &toml::Value, key: &str, range: (f64, f64), what: &str) -> Result<Vec<f64>, SweepError> {
        let values = match v {
            toml::Value::Array(a) => a.iter().enumerate().map(|(i, x)| self.number(x, &format!("{key}[{i}]"))).collect::<Result<Vec<_>, _>>()?,
            toml::Value::Table(t) => {
                self.only(t, &format!("{key}."), &["from", "to", "step"])?;
                let get = |k: &str| t.get(k).map_or_else(|| self.err(&format!("{key}.{k}"), "missing (a range is { from, to, step })"), |x| self.number(x, &format!("{key}.{k}")));
                let (from, to, step) = (get("from")?, get("to")?, get("step")?);
                if !(step > 0.0) || to < from {
                    return self.err(key, format!("expected from ≤ to and step > 0 but got from = {from}, to = {to}, step = {step}"));
                }
                let n = ((to - from) / step + 1e-9).floor() as usize + 1;
                if n > MAX_POINTS {
                    return self.err(key, format!("{n} values: more than {MAX_POINTS}"));
                }
                (0..n).map(|i| from + i as f64 * step).collect()
            }
            other => return self.err(key, format!("expected a list of numbers or {{ from, to, step }} but got {other}")),
        };
        if values.is_empty() {
            return self.err(key, "empty axis: expected at least one value");
        }
        if let Some(x) = values.iter().find(|x| !(**x >= range.0 && **x <= range.1)) {
            return self.err(key, format!("expected {what} in [{}, {}] but got {x}", range.0, range.1));
        }
        if values.windows(2).any(|w| w[1] <= w[0]) {
            return self.err(key, format!("expected increasing values but got {values:?}"));
        }
        Ok(values)
    }
}

impl Sweep {
    /// Read a sweep file; a base scenario path is relative to the file's folder.
    pub fn read(path: &Path) -> Result<Self, SweepError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Io { file: file.clone(), source })?;
        Self::parse(&text, &file, path.parent().unwrap_or(Path::new(".")))
    }

    /// Parse a sweep; `file` labels the errors, `dir` resolves a relative `base`.
    pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Self, SweepError> {
        let r = Reader { file };
        let root: toml::Table = text.parse().map_err(|e: toml::de::Error| SweepError::Key { file: file.into(), key: "(syntax)".into(), problem: e.to_string() })?;
        r.only(&root, "", &["description", "base", "scenario", "records", "axes"])?;
        let description = match root.get("description") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => return r.err("description", format!("expected a string but got {v}")),
            None => String::new(),
        };
        let base = match (root.get("base"), root.get("scenario")) {
            (Some(toml::Value::String(p)), None) => {
                let p = if Path::new(p).is_absolute() { PathBuf::from(p) } else { dir.join(p) };
                Scenario::read(&p)?
            }
            (Some(v), None) => return r.err("base", format!("expected the path of a scenario file but got {v}")),
            (None, Some(toml::Value::Table(t))) => {
                let text = toml::to_string(t).map_err(|e| SweepError::Key { file: file.into(), key: "scenario".into(), problem: e.to_string() })?;
                Scenario::parse_in(&text, &format!("{file} [scenario]"), Some(dir))?
            }
            (None, Some(v)) => return r.err("scenario", format!("expected a table (the inline base scenario) but got {v}")),
            (Some(_), Some(_)) => return r.err("base", "give either base (a path) or [scenario] (inline), not both"),
            (None, None) => return r.err("base", "missing: give base = \"scenario.toml\" or an inline [scenario]"),
        };
        let records = match root.get("records") {
            Some(toml::Value::Integer(n)) if (1..=10_000).contains(n) => *n as usize,
            Some(v) => return r.err("records", format!("expected a whole number in [1, 10000] but got {v}")),
            None => 1,
        };
        let axes = match root.get("axes") {
            Some(v) => r.table(v, "axes")?.clone(),
            None => return r.err("axes", "missing: a sweep needs [axes] with at least one axis"),
        };
        r.only(&axes, "axes.", &["speed_kmh", "earthquake", "wind", "pga_table"])?;
        let speeds = match axes.get("speed_kmh") {
            Some(v) => r.axis(v, "axes.speed_kmh", (1e-9, 600.0), "speeds in km/h")?,
            None => vec![base.train.speed_kmh],
        };
        let intensity = Self::intensity_axis(&r, &axes, &base)?;
        if axes.get("speed_kmh").is_none() && intensity.is_none() {
            return r.err("axes", "no axis: expected speed_kmh, earthquake.ag, earthquake.return_period or wind.mean");
        }
        if records > 1 && base.earthquake.as_ref().is_some_and(|e| e.record.is_some()) {
            return r.err("records", "expected 1 with a recorded accelerogram (earthquake.record is one record; give one sweep per record)");
        }
        if records > 1 && base.earthquake.is_none() && base.track.irregularity_peak == 0.0 {
            return r.err("records", "several records need an [earthquake] or irregular track (track.irregularity_peak > 0) in the base scenario");
        }
        let s = Sweep { file: file.into(), description, base, speeds, intensity, records };
        let n = s.len();
        if n > MAX_POINTS {
            return r.err("axes", format!("{n} points: more than {MAX_POINTS}"));
        }
        Ok(s)
    }

    fn intensity_axis(r: &Reader<'_>, axes: &toml::Table, base: &Scenario) -> Result<Option<IntensityAxis>, SweepError> {
        let mut found = Vec::new();
        if let Some(v) = axes.get("earthquake") {
            let t = r.table(v, "axes.earthquake")?;
            r.only(t, "axes.earthquake.", &["ag", "return_period"])?;
            if base.earthquake.is_none() {
                return r.err("axes.earthquake", "the base scenario has no [earthquake] section to sweep");
            }
            if let Some(v) = t.get("ag") {
                found.push(IntensityAxis { kind: IntensityKind::Pga, values: r.axis(v, "axes.earthquake.ag", (0.0, 19.99), "ground accelerations in m/s²")?, pga_table: vec![] });
            }
            if let Some(v) = t.get("return_period") {
                found.push(IntensityAxis { kind: IntensityKind::ReturnPeriod, values: r.axis(v, "axes.earthquake.return_period", (1e-9, 1e6), "return periods in years")?, pga_table: vec![] });
            }
        }
        if let Some(v) = axes.get("wind") {
            let t = r.table(v, "axes.wind")?;
            r.only(t, "axes.wind.", &["mean"])?;
            if base.wind.is_none() {
                return r.err("axes.wind", "the base scenario has no [wind] section to sweep");
            }
            if let Some(v) = t.get("mean") {
                found.push(IntensityAxis { kind: IntensityKind::WindMean, values: r.axis(v, "axes.wind.mean", (0.0, 99.99), "mean wind speeds in m/s")?, pga_table: vec![] });
            }
        }
        if found.len() > 1 {
            return r.err("axes", "more than one intensity axis: sweep one of earthquake.ag, earthquake.return_period, wind.mean");
        }
        let table = match axes.get("pga_table") {
            Some(v) => {
                let t = r.table(v, "axes.pga_table")?;
                r.only(t, "axes.pga_table.", &["return_period", "ag"])?;
                let get = |k: &str| t.get(k).map_or_else(|| r.err(&format!("axes.pga_table.{k}"), "missing"), |v| r.axis(v, &format!("axes.pga_table.{k}"), (0.0, 1e6), "values"));
                let (tp, ag) = (get("return_period")?, get("ag")?);
                if tp.len() != ag.len() {
                    return r.err("axes.pga_table", format!("expected as many ag as return_period values but got {} and {}", ag.len(), tp.len()));
                }
                tp.into_iter().zip(ag).collect::<Vec<_>>()
            }
            None => vec![],
        };
        let mut axis = found.pop();
        if let Some(a) = &mut axis {
            if a.kind == IntensityKind::ReturnPeriod {
                if table.is_empty() {
                    return r.err("axes.pga_table", "missing: a return-period axis needs pga_table = { return_period = [...], ag = [...] }");
                }
                if let Some(t) = a.values.iter().find(|t| !table.iter().any(|(tt, _)| tt == *t)) {
                    return r.err("axes.earthquake.return_period", format!("{t} years is not in pga_table.return_period"));
                }
            }
            a.pga_table = table;
        } else if !table.is_empty() {
            return r.err("axes.pga_table", "given without an earthquake axis");
        }
        Ok(axis)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.speeds.len() * self.intensity.as_ref().map_or(1, |a| a.values.len()) * self.records
    }

    /// Whether the sweep has no point (never for a parsed sweep).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Seed of the base scenario's record (earthquake seed, else track seed).
    fn base_seed(&self) -> u64 {
        match &self.base.earthquake {
            Some(e) => e.seed(),
            None => self.base.track.seed.max(0) as u64,
        }
    }

    /// Point `index` (None past the last).
    pub fn point(&self, index: usize) -> Option<Point> {
        if index >= self.len() {
            return None;
        }
        let ni = self.intensity.as_ref().map_or(1, |a| a.values.len());
        let record = index % self.records;
        let i = (index / self.records) % ni;
        let s = index / (self.records * ni);
        let (intensity, return_period) = match &self.intensity {
            Some(a) => (a.intensity(a.values[i]), (a.kind == IntensityKind::ReturnPeriod).then(|| a.values[i])),
            None => (self.base_intensity(), None),
        };
        Some(Point { index, speed_kmh: self.speeds[s], intensity, return_period, record, seed: self.base_seed() + record as u64 })
    }

    /// Every point, in order.
    pub fn points(&self) -> Vec<Point> {
        (0..self.len()).filter_map(|i| self.point(i)).collect()
    }

    fn base_intensity(&self) -> f64 {
        match (&self.base.earthquake, &self.base.wind) {
            (Some(e), _) => e.ag,
            (None, Some(w)) => w.mean,
            _ => 0.0,
        }
    }

    /// Kind of the intensity (the base scenario's load without an intensity axis).
    pub fn intensity_kind(&self) -> IntensityKind {
        match &self.intensity {
            Some(a) => a.kind,
            None if self.base.earthquake.is_none() && self.base.wind.is_some() => IntensityKind::WindMean,
            None => IntensityKind::Pga,
        }
    }

    /// The scenario of a point at speed `speed_kmh`, intensity `intensity`, record seed `seed`: the
    /// base with those values (an intensity of 0 removes the load).
    pub fn scenario_at(&self, speed_kmh: f64, intensity: f64, seed: u64) -> Result<Scenario, SweepError> {
        let mut s = self.base.clone();
        s.train.speed_kmh = speed_kmh;
        match self.intensity_kind() {
            IntensityKind::WindMean => {
                if let Some(w) = &mut s.wind {
                    w.mean = intensity;
                }
                if intensity == 0.0 && self.intensity.is_some() {
                    s.wind = None;
                }
            }
            _ => {
                if let Some(e) = &mut s.earthquake {
                    e.ag = intensity;
                }
                if intensity == 0.0 && self.intensity.is_some() {
                    s.earthquake = None;
                }
            }
        }
        match &mut s.earthquake {
            Some(e) if self.base.earthquake.is_some() => {
                if e.record.is_none() {
                    e.seed = Some(seed);
                }
            }
            _ if self.base.earthquake.is_none() => s.track.seed = seed as i64,
            _ => {}
        }
        // A zero-intensity point keeps the base's placement of the train on the bridge.
        if s.earthquake.is_none() {
            if let Some(e) = self.base.earthquake.as_ref().filter(|e| e.strong_motion_on_bridge) {
                s.train.x_start = Some(Scenario { earthquake: Some(e.clone()), ..s.clone() }.x_start());
            }
        }
        s.validate(&format!("{} (point at {speed_kmh} km/h, intensity {intensity})", self.file))?;
        Ok(s)
    }

    /// The scenario of a point.
    pub fn scenario(&self, p: &Point) -> Result<Scenario, SweepError> {
        self.scenario_at(p.speed_kmh, p.intensity, p.seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[scenario.train]\nfile = \"shinkansen\"\nspeed_kmh = 300\n[scenario.bridge]\n[scenario.earthquake]\nag = 1.0\nseed = 5\n";

    fn parse(extra: &str) -> Result<Sweep, SweepError> {
        Sweep::parse(&format!("{extra}\n{BASE}"), "w.toml", Path::new("."))
    }

    #[test]
    fn points_are_numbered_speed_then_intensity_then_record() {
        let s = parse("records = 2\n[axes]\nspeed_kmh = { from = 200, to = 300, step = 50 }\nearthquake.ag = [0, 1.05]\n").unwrap();
        assert_eq!(s.len(), 12);
        let p = s.point(7).unwrap();
        assert_eq!((p.speed_kmh, p.intensity, p.record, p.seed), (250.0, 1.05, 1, 6));
        let sc = s.scenario(&p).unwrap();
        assert_eq!((sc.train.speed_kmh, sc.earthquake.as_ref().unwrap().ag, sc.earthquake.as_ref().unwrap().seed()), (250.0, 1.05, 6));
        assert!(s.scenario(&s.point(0).unwrap()).unwrap().earthquake.is_none());
        assert!(s.point(12).is_none());
    }

    #[test]
    fn return_periods_take_their_pga_from_the_table() {
        let s = parse("[axes]\nearthquake.return_period = [95, 310]\npga_table = { return_period = [95, 150, 225, 310], ag = [0.862, 1.05, 1.25, 1.42] }\n").unwrap();
        assert_eq!(s.points().iter().map(|p| p.intensity).collect::<Vec<_>>(), vec![0.862, 1.42]);
        let a = s.intensity.as_ref().unwrap();
        assert!((a.return_period(1.15).unwrap() - 187.5).abs() < 1e-9);
    }

    #[test]
    fn bad_files_name_file_key_and_problem() {
        let e = |x: &str| parse(x).unwrap_err().to_string();
        assert_eq!(e("[axes]\nspeed_kmh = []\n"), "w.toml: axes.speed_kmh: empty axis: expected at least one value");
        assert!(e("[axes]\nspeed = [1]\n").starts_with("w.toml: axes.speed: unknown key"));
        assert!(e("[axes]\nspeed_kmh = { from = 300, to = 200, step = 10 }\n").starts_with("w.toml: axes.speed_kmh: expected from ≤ to"));
        assert!(e("[axes]\nspeed_kmh = [200, \"x\"]\n").starts_with("w.toml: axes.speed_kmh[1]: expected a finite number"));
        assert!(e("[axes]\nwind.mean = [1]\n").contains("no [wind] section"));
        assert!(e("[axes]\nearthquake.return_period = [95]\n").starts_with("w.toml: axes.pga_table: missing"));
        assert!(e("colour = 1\n[axes]\nspeed_kmh = [200]\n").starts_with("w.toml: colour: unknown key"));
        let e = Sweep::parse("base = \"nowhere.toml\"\n[axes]\nspeed_kmh = [200]\n", "w.toml", Path::new("/tmp")).unwrap_err().to_string();
        assert!(e.starts_with("/tmp/nowhere.toml: cannot read"), "{e}");
    }
}
