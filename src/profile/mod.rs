//! Wheel and rail profiles: analytic S1002 and UIC60, point tables, smooth interpolation with continuous
//! slope and curvature.
//!
//! # Conventions (metres, radians)
//! Both profiles are described for one wheel on one rail, with the lateral coordinate pointing **towards
//! the field side** (away from the track centre). The contact code mirrors the right side onto the left,
//! so one description serves both.
//! - [`WheelProfile`]: `F(S)`, the increase of the wheel radius over the nominal rolling radius `r0`, at
//!   lateral position `S` from the tape circle (S1002: flange at `S < 0`).
//! - [`RailProfile`]: `h(u)`, the height (up) of the rail surface at lateral position `u`, both measured
//!   from the rail's highest point **after** cant (the inclination is applied here, once).
//!
//! A profile is stored as a natural cubic spline on a uniform 0.1 mm grid: value, slope and curvature are
//! continuous, and a look-up is one multiplication. Parts of a profile steeper than
//! [`MAX_PROFILE_SLOPE`] (the flange back, the rail's gauge face below the contact zone) are cropped:
//! a graph `h(u)` cannot carry them, and no wheel–rail contact occurs there short of derailment.
//!
//! # Point tables
//! Two columns, lateral and vertical, in mm; one header line allowed; separators: blanks, tabs, commas or
//! semicolons. The lateral column must be strictly monotone (either direction) with no gap wider than
//! [`MAX_TABLE_GAP_MM`]. [`FileConvention`] says how the columns are oriented.

mod analytic;
pub mod spline;

pub use analytic::{s1002_mm, uic60_outline_mm};
pub use spline::UniformSpline;

use std::path::{Path, PathBuf};

/// Largest profile slope kept, |dz/dy|: 6, i.e. 80.5°. Flange flanks are 70° (slope 2.75); steeper parts
/// carry no contact in normal running.
pub const MAX_PROFILE_SLOPE: f64 = 6.0;
/// Largest lateral step allowed between two points of a profile table, mm. A larger step is a gap.
pub const MAX_TABLE_GAP_MM: f64 = 5.0;
/// Grid step of the stored splines, m (0.1 mm: 10 samples across the smallest contact semi-axis
/// of about 1 mm on the flange).
pub const GRID_STEP: f64 = 1.0e-4;
/// Fewest points a profile table must have.
pub const MIN_TABLE_POINTS: usize = 10;
/// Most points a profile table may have: 100 000. The benchmark tables have about 600; at the
/// smallest useful spacing (0.01 mm) a whole 200 mm profile has 20 000.
pub const MAX_TABLE_POINTS: usize = 100_000;
/// Bound on |lateral| and |vertical| of a profile table point, mm (exclusive): 1 m. A wheel or rail
/// profile spans about 150 mm across and 50 mm up; the bound keeps the stored grid (0.1 mm steps)
/// under 20 000 points, whatever the table.
pub const MAX_TABLE_COORD_MM: f64 = 1000.0;
/// Largest slope of the stored spline at any grid step, |dz/dy|: 4 × [`MAX_PROFILE_SLOPE`]. The
/// table points of the kept range rise at most [`MAX_PROFILE_SLOPE`] from one to the next; a spline
/// through them that rises four times as steep oscillates between the points (a noisy or damaged
/// table), and its arc length would make the contact search's node grid unbounded.
pub const MAX_GRID_SLOPE: f64 = 4.0 * MAX_PROFILE_SLOPE;
/// Analytic wheel profiles by name (a train file's `contact.wheel_profile`).
pub const WHEEL_PROFILE_NAMES: [&str; 1] = ["S1002"];
/// Analytic rail profiles by name (a train file's `contact.rail_profile`; 60E1 is UIC60's EN name).
pub const RAIL_PROFILE_NAMES: [&str; 2] = ["UIC60", "60E1"];

/// Errors of profile construction. Each names the file (if any), the line and the problem.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("cannot read profile file {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A line is not two numbers.
    #[error("{path}:{line}: expected two numbers (lateral, vertical in mm) but found {text:?}")]
    Parse {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// The offending text.
        text: String,
    },
    /// A value is NaN or infinite.
    #[error("{path}:{line}: expected finite numbers but found {text:?}")]
    NonFinite {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// The offending text.
        text: String,
    },
    /// The lateral coordinate is not strictly monotone.
    #[error("{path}:{line}: lateral coordinate {value} mm breaks the strictly {direction} order of the previous line ({previous} mm)")]
    NotMonotone {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Lateral value on this line, mm.
        value: f64,
        /// Lateral value on the previous data line, mm.
        previous: f64,
        /// "increasing" or "decreasing".
        direction: &'static str,
    },
    /// Two consecutive points are too far apart.
    #[error("{path}:{line}: gap of {gap} mm to the previous point, expected at most {max} mm")]
    Gap {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Lateral gap, mm.
        gap: f64,
        /// Allowed gap, mm.
        max: f64,
    },
    /// Too few points, or too short a usable range.
    #[error("{path}: {problem}")]
    TooShort {
        /// File (or the analytic profile's name).
        path: PathBuf,
        /// What is short.
        problem: String,
    },
    /// A point lies outside the plausible size of a profile ([`MAX_TABLE_COORD_MM`]), or the
    /// table has too many points; the error names the file and the line.
    #[error(transparent)]
    Field(#[from] crate::datafile::FieldError),
    /// The interpolated profile is steeper than [`MAX_GRID_SLOPE`] inside the kept range.
    #[error("{path}: {problem}")]
    Irregular {
        /// File (or the analytic profile's name).
        path: PathBuf,
        /// Where and how steep.
        problem: String,
    },
    /// A parameter is out of range.
    #[error("profile parameter {name} = {value}: expected {expected}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
}

/// How the two columns of a profile table are oriented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FileConvention {
    /// CONTACT's convention, used by the Manchester benchmark tables: vertical column positive
    /// **downward**; wheel lateral column positive towards the flange (`y = −S`); rail lateral column
    /// positive towards the field side (gauge face at negative values). Rail tables in this convention
    /// are taken as already canted (origin anywhere: it is moved to the highest point).
    #[default]
    Contact,
    /// This crate's own convention: wheel `S, F(S)` (S positive towards the field side, F the radius
    /// increase); rail `u, h(u)` with `h` upward, upright (not canted).
    Native,
}

/// A smooth profile `z(y)` on a uniform grid (metres).
#[derive(Debug, Clone)]
pub struct Profile {
    name: String,
    spline: UniformSpline,
}

impl Profile {
    /// Profile from a function sampled on the uniform grid over `[lo, hi]` (m), smoothed with the
    /// Whittaker parameter `smoothing` (0 = interpolate).
    fn from_fn(name: &str, lo: f64, hi: f64, smoothing: f64, f: impl Fn(f64) -> f64) -> Result<Self, ProfileError> {
        let i0 = (lo / GRID_STEP).ceil() as i64;
        let i1 = (hi / GRID_STEP).floor() as i64;
        if i1 - i0 < 20 {
            return Err(ProfileError::TooShort {
                path: PathBuf::from(name),
                problem: format!(
                    "usable range {:.3}..{:.3} mm is shorter than 2 mm (after cropping slopes above {MAX_PROFILE_SLOPE})",
                    lo * 1e3,
                    hi * 1e3
                ),
            });
        }
        let y: Vec<f64> = (i0..=i1).map(|i| f(i as f64 * GRID_STEP)).collect();
        let y = spline::whittaker(&y, smoothing);
        check_grid_slope(name, i0, &y)?;
        Ok(Self { name: name.to_string(), spline: UniformSpline::natural(i0 as f64 * GRID_STEP, GRID_STEP, y) })
    }

    /// Name (file path or analytic profile name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Lateral range `(min, max)`, m.
    pub fn range(&self) -> (f64, f64) {
        (self.spline.x_min(), self.spline.x_max())
    }

    /// Value (m), slope (1) and second derivative (1/m) at `y` (m).
    #[inline]
    pub fn eval(&self, y: f64) -> (f64, f64, f64) {
        self.spline.eval(y)
    }

    /// Value only, m.
    #[inline]
    pub fn value(&self, y: f64) -> f64 {
        self.spline.value(y)
    }

    /// Curvature of the curve `z(y)`, 1/m: `z'' / (1 + z'²)^1.5` (positive when `z` is convex from below,
    /// i.e. the curve bends upward).
    pub fn curvature(&self, y: f64) -> f64 {
        let (_, d, c) = self.eval(y);
        c / (1.0 + d * d).powf(1.5)
    }
}

/// A wheel profile `F(S)` (see the module docs). S and F in m.
#[derive(Debug, Clone)]
pub struct WheelProfile {
    /// The smooth profile F(S).
    pub profile: Profile,
}

/// A canted rail profile `h(u)` (see the module docs), with the points the track geometry hangs on.
#[derive(Debug, Clone)]
pub struct RailProfile {
    /// The smooth profile h(u), canted, origin at the highest point.
    pub profile: Profile,
    /// Lateral distance from the highest point to the gauge point (14 mm below the highest point, gauge
    /// side), m, positive.
    pub gauge_offset: f64,
    /// Rail reference point (top of the head on the rail's centre plane) in the profile frame, (u, h), m.
    pub reference_point: [f64; 2],
    /// Cant of the profile, rad (rotation of the head towards the track centre).
    pub cant: f64,
}

/// Depth of the gauge point below the top of the rail, m (EN 13715 / EN 13674: 14 mm).
pub const GAUGE_DEPTH: f64 = 0.014;

impl WheelProfile {
    /// S1002 (EN 13715), analytic, smoothed only by the spline.
    pub fn s1002() -> Self {
        let f = |s: f64| s1002_mm(s * 1e3) * 1e-3;
        let (lo, hi) = crop_fn(&f, -0.070, 0.060, 0.0);
        WheelProfile { profile: Profile::from_fn("S1002", lo, hi, 0.0, f).expect("S1002 range is 130 mm") }
    }

    /// Reads a wheel profile table (see the module docs); `smoothing` is the Whittaker parameter on the
    /// 0.1 mm grid (0 = interpolating spline through the points).
    pub fn from_file(path: &Path, convention: FileConvention, smoothing: f64) -> Result<Self, ProfileError> {
        let pts = read_table(path)?;
        let mut pts: Vec<(f64, f64)> = pts
            .into_iter()
            .map(|(y, z)| match convention {
                FileConvention::Contact => (-y * 1e-3, z * 1e-3),
                FileConvention::Native => (y * 1e-3, z * 1e-3),
            })
            .collect();
        if pts[0].0 > pts[pts.len() - 1].0 {
            pts.reverse();
        }
        let profile = profile_from_points(&path.display().to_string(), &pts, 0.0, smoothing)?;
        Ok(WheelProfile { profile })
    }
}

impl RailProfile {
    /// UIC60 / 60E1 (EN 13674-1) head, analytic arcs, canted by `cant` rad (1:40 → 0.025 rad is
    /// `atan(1/40)`).
    pub fn uic60(cant: f64) -> Result<Self, ProfileError> {
        if !(cant.abs() < 0.2) {
            return Err(ProfileError::Parameter { name: "inclination", value: cant, expected: "|cant| < 0.2 rad" });
        }
        let outline: Vec<(f64, f64)> = uic60_outline_mm(30.0).into_iter().map(|(v, h)| (v * 1e-3, h * 1e-3)).collect();
        let crown = [0.0, 0.0];
        Self::from_outline("UIC60", &outline, cant, Some(crown), 0.0)
    }

    /// Reads a rail profile table (see the module docs). `cant` is applied to `Native` tables (upright);
    /// `Contact` tables are taken as already canted and `cant` only tells where the rail's centre plane is.
    pub fn from_file(path: &Path, convention: FileConvention, cant: f64, smoothing: f64) -> Result<Self, ProfileError> {
        let pts = read_table(path)?;
        let mut pts: Vec<(f64, f64)> = pts
            .into_iter()
            .map(|(y, z)| match convention {
                FileConvention::Contact => (y * 1e-3, -z * 1e-3),
                FileConvention::Native => (y * 1e-3, z * 1e-3),
            })
            .collect();
        if pts[0].0 > pts[pts.len() - 1].0 {
            pts.reverse();
        }
        let name = path.display().to_string();
        match convention {
            FileConvention::Native => Self::from_outline(&name, &pts, cant, None, smoothing),
            FileConvention::Contact => Self::from_outline(&name, &pts, 0.0, None, smoothing).map(|mut r| {
                r.cant = cant;
                r.reference_point = reference_from_mid_head(&r, &pts_shifted(&pts, &r), cant);
                r
            }),
        }
    }

    /// Builds the rail from an outline `(u, h)` (m, ordered from the gauge side), rotating it by `rot`
    /// towards the track centre. `crown`: the reference point in the outline's frame, if known.
    fn from_outline(name: &str, outline: &[(f64, f64)], rot: f64, crown: Option<[f64; 2]>, smoothing: f64) -> Result<Self, ProfileError> {
        let (c, s) = (rot.cos(), rot.sin());
        let rotp = |p: (f64, f64)| (p.0 * c - p.1 * s, p.0 * s + p.1 * c);
        let pts: Vec<(f64, f64)> = outline.iter().map(|&p| rotp(p)).collect();
        // Highest point: the top of a smooth interpolant near the highest vertex.
        let (imax, _) = pts.iter().enumerate().fold((0, f64::MIN), |acc, (i, p)| if p.1 > acc.1 { (i, p.1) } else { acc });
        let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let zs: Vec<f64> = pts.iter().map(|p| p.1).collect();
        for w in xs.windows(2) {
            if !(w[1] > w[0]) {
                return Err(ProfileError::TooShort {
                    path: PathBuf::from(name),
                    problem: format!("canted outline is not monotone in its lateral coordinate near {:.3} mm", w[0] * 1e3),
                });
            }
        }
        let interp = spline::natural_scattered(&xs, &zs);
        let lo = xs[imax.saturating_sub(1)];
        let hi = xs[(imax + 1).min(xs.len() - 1)];
        let top_u = golden_max(&interp, lo, hi);
        let top_h = interp(top_u);
        let shifted: Vec<(f64, f64)> = pts.iter().map(|p| (p.0 - top_u, p.1 - top_h)).collect();
        // Gauge point: first crossing of h = −14 mm from the top going towards the gauge side.
        let mut gauge = None;
        for i in (1..=imax).rev() {
            let (a, b) = (shifted[i], shifted[i - 1]);
            if a.1 > -GAUGE_DEPTH && b.1 <= -GAUGE_DEPTH {
                gauge = Some(a.0 + (b.0 - a.0) * (-GAUGE_DEPTH - a.1) / (b.1 - a.1));
                break;
            }
        }
        let gauge_u = gauge.ok_or_else(|| ProfileError::TooShort {
            path: PathBuf::from(name),
            problem: "the rail profile does not reach 14 mm below its top on the gauge side (no gauge point)".into(),
        })?;
        let xs2: Vec<f64> = shifted.iter().map(|p| p.0).collect();
        let zs2: Vec<f64> = shifted.iter().map(|p| p.1).collect();
        let (lo, hi) = crop_points(&shifted, 0.0);
        let f2 = spline::natural_scattered(&xs2, &zs2);
        let profile = Profile::from_fn(name, lo, hi, smoothing, &f2)?;
        let mut rail = RailProfile { profile, gauge_offset: -gauge_u, reference_point: [0.0, 0.0], cant: rot };
        rail.reference_point = match crown {
            Some(cr) => {
                let p = rotp((cr[0], cr[1]));
                [p.0 - top_u, p.1 - top_h]
            }
            None => reference_from_mid_head(&rail, &shifted, rot),
        };
        Ok(rail)
    }
}

fn pts_shifted(pts: &[(f64, f64)], _r: &RailProfile) -> Vec<(f64, f64)> {
    // Contact tables: shift to the highest point the same way `from_outline` did.
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let zs: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (imax, _) = pts.iter().enumerate().fold((0, f64::MIN), |acc, (i, p)| if p.1 > acc.1 { (i, p.1) } else { acc });
    let interp = spline::natural_scattered(&xs, &zs);
    let top_u = golden_max(&interp, xs[imax.saturating_sub(1)], xs[(imax + 1).min(xs.len() - 1)]);
    let top_h = interp(top_u);
    pts.iter().map(|p| (p.0 - top_u, p.1 - top_h)).collect()
}

/// Reference point of a rail without a known crown: the middle of the head at the gauge depth, carried up
/// the (canted) centre plane to the surface.
fn reference_from_mid_head(rail: &RailProfile, shifted: &[(f64, f64)], cant: f64) -> [f64; 2] {
    let mut crossings = Vec::new();
    for w in shifted.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a.1 + GAUGE_DEPTH) * (b.1 + GAUGE_DEPTH) <= 0.0 && a.1 != b.1 {
            crossings.push(a.0 + (b.0 - a.0) * (-GAUGE_DEPTH - a.1) / (b.1 - a.1));
        }
    }
    let mid = match (crossings.first(), crossings.last()) {
        (Some(&g), Some(&f)) if f > g => 0.5 * (g + f),
        _ => -rail.gauge_offset + 0.036,
    };
    let u = mid - GAUGE_DEPTH * cant.tan();
    [u, rail.profile.eval(u).0]
}

/// Refuses a grid whose steepest step exceeds [`MAX_GRID_SLOPE`] (or is not finite).
fn check_grid_slope(name: &str, i0: i64, y: &[f64]) -> Result<(), ProfileError> {
    let mut worst = (0.0f64, 0usize);
    for (k, w) in y.windows(2).enumerate() {
        let slope = ((w[1] - w[0]) / GRID_STEP).abs();
        if !(slope <= worst.0) {
            worst = (slope, k);
        }
    }
    if worst.0 <= MAX_GRID_SLOPE {
        return Ok(());
    }
    Err(ProfileError::Irregular {
        path: PathBuf::from(name),
        problem: format!(
            "expected an interpolated profile no steeper than {MAX_GRID_SLOPE} in the kept range, found slope {:.3e} at {:.3} mm \
             (points too irregular: the spline oscillates between them)",
            worst.0,
            (i0 as f64 + worst.1 as f64 + 0.5) * GRID_STEP * 1e3
        ),
    })
}

/// Reads a two-column table in mm, checking it line by line.
fn read_table(path: &Path) -> Result<Vec<(f64, f64)>, ProfileError> {
    let text = crate::datafile::read_text(path).map_err(|source| ProfileError::Io { path: path.to_path_buf(), source })?;
    parse_table(path, &text)
}

/// Parses a two-column table (see [`read_table`]); public for in-memory tables.
pub fn parse_table(path: &Path, text: &str) -> Result<Vec<(f64, f64)>, ProfileError> {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut first_data_seen = false;
    let mut direction = 0.0;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let t = raw.trim();
        if t.is_empty() {
            continue;
        }
        let fields: Vec<&str> = t.split(|c: char| c.is_whitespace() || c == ',' || c == ';').filter(|s| !s.is_empty()).collect();
        let parsed: Option<(f64, f64)> = if fields.len() == 2 {
            match (fields[0].parse::<f64>(), fields[1].parse::<f64>()) {
                (Ok(a), Ok(b)) => Some((a, b)),
                _ => None,
            }
        } else {
            None
        };
        let Some((y, z)) = parsed else {
            if !first_data_seen && pts.is_empty() && line == 1 {
                continue; // one header line
            }
            return Err(ProfileError::Parse { path: path.to_path_buf(), line, text: raw.to_string() });
        };
        first_data_seen = true;
        if !y.is_finite() || !z.is_finite() {
            return Err(ProfileError::NonFinite { path: path.to_path_buf(), line, text: raw.to_string() });
        }
        let field_error = |expected: String, found: String| {
            let name = path.display().to_string();
            ProfileError::from(crate::datafile::Fields::new(&name).error(format!("line {line}"), expected, found))
        };
        if y.abs() >= MAX_TABLE_COORD_MM || z.abs() >= MAX_TABLE_COORD_MM {
            return Err(field_error(format!("a point with |lateral| and |vertical| < {MAX_TABLE_COORD_MM} mm"), format!("`{}`", raw.trim())));
        }
        if pts.len() == MAX_TABLE_POINTS {
            return Err(field_error(format!("at most {MAX_TABLE_POINTS} points"), "more".into()));
        }
        if let Some(&(py, _)) = pts.last() {
            let d = y - py;
            if direction == 0.0 {
                direction = d.signum();
            }
            if d == 0.0 || d.signum() != direction {
                return Err(ProfileError::NotMonotone {
                    path: path.to_path_buf(),
                    line,
                    value: y,
                    previous: py,
                    direction: if direction > 0.0 { "increasing" } else { "decreasing" },
                });
            }
            if d.abs() > MAX_TABLE_GAP_MM {
                return Err(ProfileError::Gap { path: path.to_path_buf(), line, gap: d.abs(), max: MAX_TABLE_GAP_MM });
            }
        }
        pts.push((y, z));
    }
    if pts.len() < MIN_TABLE_POINTS {
        return Err(ProfileError::TooShort {
            path: path.to_path_buf(),
            problem: format!("expected at least {MIN_TABLE_POINTS} points but found {}", pts.len()),
        });
    }
    Ok(pts)
}

/// Builds a profile from points ordered by increasing lateral coordinate (m), cropping slopes above
/// [`MAX_PROFILE_SLOPE`] around `anchor`.
fn profile_from_points(name: &str, pts: &[(f64, f64)], anchor: f64, smoothing: f64) -> Result<Profile, ProfileError> {
    let (lo, hi) = crop_points(pts, anchor);
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let zs: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let f = spline::natural_scattered(&xs, &zs);
    Profile::from_fn(name, lo, hi, smoothing, f)
}

/// Largest interval around `anchor` over which consecutive points have slopes within the limit.
fn crop_points(pts: &[(f64, f64)], anchor: f64) -> (f64, f64) {
    let n = pts.len();
    let k = pts.partition_point(|p| p.0 < anchor).clamp(1, n - 1);
    let steep = |i: usize| {
        let (a, b) = (pts[i], pts[i + 1]);
        ((b.1 - a.1) / (b.0 - a.0)).abs() > MAX_PROFILE_SLOPE
    };
    let mut hi = k;
    while hi < n - 1 && !steep(hi) {
        hi += 1;
    }
    let mut lo = k - 1;
    while lo > 0 && !steep(lo - 1) {
        lo -= 1;
    }
    (pts[lo].0, pts[hi].0)
}

/// Crops an analytic profile on `[lo, hi]` to the range around `anchor` with slope within the limit.
fn crop_fn(f: &impl Fn(f64) -> f64, lo: f64, hi: f64, anchor: f64) -> (f64, f64) {
    let step = 1e-5;
    let slope = |x: f64| (f(x + 0.5 * step) - f(x - 0.5 * step)) / step;
    let mut a = anchor;
    while a - step > lo && slope(a - step).abs() <= MAX_PROFILE_SLOPE {
        a -= step;
    }
    let mut b = anchor;
    while b + step < hi && slope(b + step).abs() <= MAX_PROFILE_SLOPE {
        b += step;
    }
    (a, b)
}

fn golden_max(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_line_and_errors() {
        let p = Path::new("t.txt");
        let mut text = String::from("lateral height\n");
        for i in 0..20 {
            text.push_str(&format!("{} {}\n", i as f64, 0.1 * i as f64));
        }
        assert_eq!(parse_table(p, &text).unwrap().len(), 20);
        let bad = text.replace("5 0.5", "4 0.5");
        match parse_table(p, &bad) {
            Err(ProfileError::NotMonotone { line, .. }) => assert_eq!(line, 7),
            other => panic!("expected NotMonotone, got {other:?}"),
        }
        let nan = text.replace("5 0.5", "5 NaN");
        assert!(matches!(parse_table(p, &nan), Err(ProfileError::NonFinite { line: 7, .. })));
        let gap = text.replace("5 0.5", "12 0.5");
        assert!(matches!(parse_table(p, &gap), Err(ProfileError::NotMonotone { .. }) | Err(ProfileError::Gap { .. })));
        assert!(matches!(parse_table(p, "1 2\n2 3\n"), Err(ProfileError::TooShort { .. })));
    }
}
