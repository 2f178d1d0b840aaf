//! Crosswind loads on a car: relative wind, yaw angle and the coefficient table.
//!
//! The wind blows normal to the track with speed `u` (m/s, positive towards +y, i.e. from the right
//! side to the left side). Relative to a car running at `V`, the wind has speed `Vr = √(V² + u²)`
//! and yaw angle `β = atan(|u|/V)`. With ρ, the reference area A and height H:
//! `F_side = ½ρVr²·cs(β)·A` (towards the lee side), `F_lift = ½ρVr²·cl(β)·A` (up) and the roll
//! moment `M = ½ρVr²·cm(β)·A·H` about the track centre line at rail level, overturning towards the
//! lee side (seed paper Eqs. 9–11).

use crate::datafile::{self, FieldError, Fields, NotFound};
use std::path::{Path, PathBuf};

/// Most data rows of a coefficient table: 1000 (β from 0 to 90° in steps of 0.1° is 901 rows; the
/// shipped table has 19).
pub const MAX_AERO_ROWS: usize = 1000;

/// An aerodynamic coefficient table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum AeroError {
    /// The file could not be read.
    #[error("cannot read aerodynamic table {file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A value is out of range (names the file, the line and the column).
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A line is malformed.
    #[error("aerodynamic table {file}, line {line}: {problem}")]
    Format {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was expected and what was found.
        problem: String,
    },
}

/// Coefficients cs, cl, cm tabulated against the yaw angle β (rad), linearly interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroTable {
    beta: Vec<f64>,
    cs: Vec<f64>,
    cl: Vec<f64>,
    cm: Vec<f64>,
}

impl AeroTable {
    /// Read a CSV with header `beta_deg,cs,cl,cm`; `#` starts a comment line. β must increase
    /// strictly from 0 to at most 90°, with at most [`MAX_AERO_ROWS`] rows.
    pub fn from_file(path: &Path) -> Result<Self, AeroError> {
        let text = datafile::read_text(path).map_err(|source| AeroError::Io { file: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parse CSV text; `file` is used in messages.
    pub fn parse(text: &str, file: &Path) -> Result<Self, AeroError> {
        let err = |line: usize, problem: String| AeroError::Format { file: file.to_path_buf(), line, problem };
        let name = file.display().to_string();
        let f = Fields::new(&name);
        let mut t = AeroTable { beta: vec![], cs: vec![], cl: vec![], cm: vec![] };
        let mut header = false;
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if !header {
                let cols: Vec<&str> = line.split(',').map(str::trim).collect();
                if cols != ["beta_deg", "cs", "cl", "cm"] {
                    return Err(err(i + 1, format!("expected header `beta_deg,cs,cl,cm`, found `{line}`")));
                }
                header = true;
                continue;
            }
            if t.beta.len() == MAX_AERO_ROWS {
                return Err(f.error(format!("line {}", i + 1), format!("at most {MAX_AERO_ROWS} data rows"), "more").into());
            }
            let vals: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
            let vals = vals.map_err(|e| err(i + 1, format!("expected 4 numbers, found `{line}` ({e})")))?;
            if vals.len() != 4 {
                return Err(err(i + 1, format!("expected 4 numbers, found {} in `{line}`", vals.len())));
            }
            for (col, v) in ["beta_deg", "cs", "cl", "cm"].iter().zip(&vals) {
                f.finite(&format!("line {} ({col})", i + 1), *v)?;
            }
            f.within(&format!("line {} (beta_deg)", i + 1), vals[0], 0.0, 90.0, "deg")?;
            let b = vals[0].to_radians();
            if let Some(&last) = t.beta.last() {
                if b <= last {
                    return Err(f.error(format!("line {} (beta_deg)", i + 1), format!("a yaw angle above the previous row's {}", last.to_degrees()), vals[0]).into());
                }
            }
            t.beta.push(b);
            t.cs.push(vals[1]);
            t.cl.push(vals[2]);
            t.cm.push(vals[3]);
        }
        if t.beta.len() < 2 {
            return Err(err(text.lines().count(), "expected at least two data rows".into()));
        }
        Ok(t)
    }

    /// (cs, cl, cm) at yaw angle β (rad), clamped to the table's range.
    pub fn coefficients(&self, beta: f64) -> (f64, f64, f64) {
        let n = self.beta.len();
        let b = beta.clamp(self.beta[0], self.beta[n - 1]);
        let i = match self.beta.iter().position(|&x| x > b) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => n - 2,
        };
        let s = (b - self.beta[i]) / (self.beta[i + 1] - self.beta[i]);
        let lerp = |v: &[f64]| v[i] + s * (v[i + 1] - v[i]);
        (lerp(&self.cs), lerp(&self.cl), lerp(&self.cm))
    }
}

/// Aerodynamic data of one car, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct CarAero {
    /// Reference area, m².
    pub area: f64,
    /// Reference height, m.
    pub height: f64,
    /// Air density, kg/m³.
    pub air_density: f64,
    /// Coefficients.
    pub table: AeroTable,
}

/// Wind load on a car body, track frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindLoad {
    /// Lateral force, N (positive to the left).
    pub fy: f64,
    /// Vertical force, N (positive up).
    pub fz: f64,
    /// Moment about the x axis through the track centre at rail level, N·m.
    pub mx: f64,
}

impl CarAero {
    /// The load for train speed `v` (m/s) and crosswind `u` (m/s, positive towards +y).
    pub fn load(&self, v: f64, u: f64) -> WindLoad {
        if u == 0.0 {
            return WindLoad::default();
        }
        let vr2 = v * v + u * u;
        let beta = u.abs().atan2(v.abs());
        let (cs, cl, cm) = self.table.coefficients(beta);
        let q = 0.5 * self.air_density * vr2 * self.area;
        let s = u.signum();
        // A wind towards +y pushes the car to +y and overturns it about the left (lee) rail: the
        // right side rises, a negative rotation about +x.
        WindLoad {
            fy: s * q * cs,
            fz: q * cl,
            mx: -s * q * cm * self.height,
        }
    }
}

/// Resolve a coefficient table named in a train file by the one rule of [`datafile::resolve`]: a
/// name (`default.csv`) only in `<resources>/aero/`, a path as given (a relative one from the train
/// file's folder).
pub fn resolve_aero_table(name: &str, train_file: &Path, resources: Option<&Path>) -> Result<PathBuf, NotFound> {
    datafile::resolve(name, &datafile::AERO_TABLES, resources, train_file.parent())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_wind_and_signs() {
        let t = AeroTable::parse("beta_deg,cs,cl,cm\n0,0,0,0\n90,9,3,6\n", Path::new("t.csv")).unwrap();
        let a = CarAero {
            area: 10.0,
            height: 3.0,
            air_density: 1.2,
            table: t,
        };
        // V = u: β = 45°, coefficients halfway: cs 4.5, cl 1.5, cm 3; Vr² = 2u².
        let l = a.load(20.0, 20.0);
        let q = 0.5 * 1.2 * 800.0 * 10.0;
        assert!((l.fy - q * 4.5).abs() < 1e-9 * q);
        assert!((l.fz - q * 1.5).abs() < 1e-9 * q);
        assert!((l.mx + q * 3.0 * 3.0).abs() < 1e-9 * q);
        let r = a.load(20.0, -20.0);
        assert_eq!(r.fy, -l.fy);
        assert_eq!(r.mx, -l.mx);
        assert_eq!(r.fz, l.fz);
    }

    #[test]
    fn bad_line_names_file_and_line() {
        let e = AeroTable::parse("# c\nbeta_deg,cs,cl,cm\n0,0,0,0\n5,x,0,0\n", Path::new("w.csv")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("w.csv") && m.contains("line 4"), "{m}");
    }

    #[test]
    fn default_table_reads() {
        let t = AeroTable::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/aero/default.csv")).unwrap();
        let (cs, _, cm) = t.coefficients(30f64.to_radians());
        // Row 30°: cs = 10.4·0.25 + 1.5·0.5·0.866.
        assert!((cs - (2.6 + 0.6495)).abs() < 1e-3);
        assert!((cm - 0.7 * cs).abs() < 1e-3);
    }
}
