//! Irregularity profiles: spectral synthesis (sum of cosines with seeded random phases, evaluated by
//! an inverse FFT on a periodic grid) or a CSV table.
//!
//! Synthesis: `r(x) = Σ a_n cos(Ω_n x + φ_n)`, `a_n = √(2·S(Ω_n)·ΔΩ)`, for `n_f` frequencies with
//! equal spacing ΔΩ covering the wavelength band [λmin, λmax] (Ω = 2π/λ). The frequencies are the
//! integer harmonics `Ω_n = m_n·ΔΩ` of the period `P = 2π/ΔΩ` (the band's edges move by less than
//! ΔΩ), so the profile is exactly P-periodic and defined for every x; P ≈ 6.8 km for the defaults.
//! The phases φ_n are drawn from SplitMix64 seeded with `seed`, in the order vertical, alignment,
//! cross-level, gauge. Optionally every irregularity is then scaled so that its largest absolute value
//! over a period equals `peak` (for the cross-level: the rail height difference 2·b·θc).

use super::prng::SplitMix64;
use super::psd::GermanPsd;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// An irregularity file could not be read, or the settings are invalid.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// The file could not be read.
    #[error("cannot read irregularity file {file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A line is malformed.
    #[error("irregularity file {file}, line {line}: {problem}")]
    Format {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was expected and what was found.
        problem: String,
    },
    /// A synthesis setting is out of range.
    #[error("irregularity setting `{name}`: {problem}")]
    Setting {
        /// Setting name, e.g. `irregularity.peak`.
        name: &'static str,
        /// What was expected and what was found.
        problem: String,
    },
}

/// Settings of the spectral synthesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrregularitySettings {
    /// Spectra.
    pub psd: GermanPsd,
    /// Seed of the phase generator.
    pub seed: u64,
    /// Number of frequencies. Default 2000 (seed paper §3.3).
    pub frequencies: usize,
    /// Shortest wavelength, m. Default 3 (seed paper §3.3, EN 13848 D1 band).
    pub wavelength_min: f64,
    /// Longest wavelength, m. Default 25.
    pub wavelength_max: f64,
    /// Scale every irregularity to this peak, m; `None` keeps the spectrum's own level.
    /// 2.5 mm: regular operation limit; 4.5 mm: EN 13848-5 alert limit (seed paper §3.3).
    pub peak: Option<f64>,
    /// Target grid spacing, m (the actual spacing divides the period into a power of two). Default
    /// 0.05 m: cubic interpolation error below 1e-4 relative at the 3 m wavelength.
    pub grid: f64,
}

impl Default for IrregularitySettings {
    fn default() -> Self {
        Self {
            psd: GermanPsd::low(),
            seed: 1,
            frequencies: 2000,
            wavelength_min: 3.0,
            wavelength_max: 25.0,
            peak: None,
            grid: 0.05,
        }
    }
}

/// Irregularity of both rails at one x, with the wheel-seen velocities at speed V.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailIrregularity {
    /// Lateral displacement of the left and right rails, m.
    pub dy: [f64; 2],
    /// Vertical displacement of the left and right rails, m.
    pub dz: [f64; 2],
    /// V·d(dy)/dx, m/s.
    pub vy: [f64; 2],
    /// V·d(dz)/dx, m/s.
    pub vz: [f64; 2],
}

#[derive(Debug, Clone, PartialEq)]
enum Profile {
    /// Periodic uniform grid, period = n·dx, cubic interpolation.
    Periodic { dx: f64, values: [Vec<f64>; 4] },
    /// Table, linear interpolation, zero outside.
    Table { x: Vec<f64>, values: [Vec<f64>; 4] },
}

/// A track irregularity profile: vertical (m), alignment (m), cross-level angle (rad), gauge (m).
#[derive(Debug, Clone, PartialEq)]
pub struct Irregularity {
    profile: Profile,
    /// Half distance between the rails' contact points used for the cross-level, m.
    pub half_distance: f64,
}

/// The harmonic numbers and spacing used by the synthesis: (ΔΩ in rad/m, first harmonic m0, count).
pub fn synthesis_frequencies(s: &IrregularitySettings) -> (f64, usize, usize) {
    let (w_lo, w_hi) = (2.0 * PI / s.wavelength_max, 2.0 * PI / s.wavelength_min);
    let dw = (w_hi - w_lo) / s.frequencies as f64;
    let m0 = (w_lo / dw + 0.5).round() as usize;
    (dw, m0, s.frequencies)
}

impl Irregularity {
    /// Synthesise the four irregularities from their spectra.
    pub fn synthesize(s: &IrregularitySettings) -> Result<Self, TrackError> {
        if s.frequencies == 0 {
            return Err(TrackError::Setting {
                name: "irregularity.frequencies",
                problem: "expected at least 1 frequency, found 0".into(),
            });
        }
        if !(s.wavelength_min > 0.0 && s.wavelength_max > s.wavelength_min) {
            return Err(TrackError::Setting {
                name: "irregularity.wavelength",
                problem: format!(
                    "expected 0 < wavelength_min < wavelength_max, found {} and {} m",
                    s.wavelength_min, s.wavelength_max
                ),
            });
        }
        if let Some(p) = s.peak {
            if !(p.is_finite() && p >= 0.0) {
                return Err(TrackError::Setting {
                    name: "irregularity.peak",
                    problem: format!("expected a peak ≥ 0 m, found {p}"),
                });
            }
        }
        if !(s.grid > 0.0 && s.grid < s.wavelength_min / 4.0) {
            return Err(TrackError::Setting {
                name: "irregularity.grid",
                problem: format!("expected 0 < grid < wavelength_min/4, found {} m", s.grid),
            });
        }
        let (dw, m0, nf) = synthesis_frequencies(s);
        let period = 2.0 * PI / dw;
        let mut n = 1usize;
        while (period / n as f64) > s.grid || n < 2 * (m0 + nf + 1) {
            n <<= 1;
        }
        let dx = period / n as f64;
        let mut rng = SplitMix64::new(s.seed);
        // One-sided spectra A_c[m], drawn component after component as always.
        let mut spectra: [Vec<(f64, f64)>; 4] = Default::default();
        for (c, spec) in spectra.iter_mut().enumerate() {
            *spec = (0..nf)
                .map(|i| {
                    let w = (m0 + i) as f64 * dw;
                    let amp = (2.0 * s.psd.component(c, w) * dw).sqrt();
                    let phase = 2.0 * PI * rng.next_f64();
                    (amp * phase.cos(), amp * phase.sin())
                })
                .collect();
        }
        // x_c(j) = Re Σ_m A_c[m]·e^{2πi·m·j/n} is the inverse transform of the Hermitian spectrum
        // A_c[m]/2 at m and conj(A_c[m])/2 at n − m (m < n/2 by the choice of n), which is real.
        // Two real results come out of one complex transform: H_c + i·H_d gives x_c + i·x_d.
        let fft = rustfft::FftPlanner::<f64>::new().plan_fft_inverse(n);
        let mut values: [Vec<f64>; 4] = Default::default();
        let mut z = vec![Complex64::new(0.0, 0.0); n];
        let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        for pair in [0, 2] {
            z.fill(Complex64::new(0.0, 0.0));
            for (i, (&(ar, ai), &(br, bi))) in spectra[pair].iter().zip(&spectra[pair + 1]).enumerate() {
                let m = m0 + i;
                // H_c + i·H_d at m and at n − m
                z[m] = Complex64::new(0.5 * (ar - bi), 0.5 * (ai + br));
                z[n - m] = Complex64::new(0.5 * (ar + bi), 0.5 * (br - ai));
            }
            fft.process_with_scratch(&mut z, &mut scratch);
            values[pair] = z.iter().map(|x| x.re).collect();
            values[pair + 1] = z.iter().map(|x| x.im).collect();
        }
        let mut irr = Self {
            profile: Profile::Periodic { dx, values },
            half_distance: s.psd.b,
        };
        if let Some(peak) = s.peak {
            irr.scale_to_peak(peak);
        }
        Ok(irr)
    }

    fn scale_to_peak(&mut self, peak: f64) {
        let b = self.half_distance;
        let values = match &mut self.profile {
            Profile::Periodic { values, .. } | Profile::Table { values, .. } => values,
        };
        for (c, v) in values.iter_mut().enumerate() {
            let unit = if c == 2 { 2.0 * b } else { 1.0 };
            let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs())) * unit;
            if max > 0.0 {
                let f = peak / max;
                v.iter_mut().for_each(|x| *x *= f);
            }
        }
    }

    /// Read a CSV table with header `x,vertical,alignment,cross_level,gauge` (m; `cross_level` is
    /// the height of the left rail above the right rail, m); `#` starts a comment line. x must
    /// increase strictly. Linear interpolation; perfect track outside the table.
    pub fn from_csv(path: &Path, half_distance: f64) -> Result<Self, TrackError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrackError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::parse_csv(&text, path, half_distance)
    }

    /// Parse CSV text (see [`Self::from_csv`]); `file` is used in messages.
    pub fn parse_csv(text: &str, file: &Path, half_distance: f64) -> Result<Self, TrackError> {
        let err = |line: usize, problem: String| TrackError::Format {
            file: file.to_path_buf(),
            line,
            problem,
        };
        let mut header = false;
        let mut x = Vec::new();
        let mut values: [Vec<f64>; 4] = Default::default();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if !header {
                let cols: Vec<&str> = line.split(',').map(str::trim).collect();
                if cols != ["x", "vertical", "alignment", "cross_level", "gauge"] {
                    return Err(err(
                        i + 1,
                        format!("expected header `x,vertical,alignment,cross_level,gauge`, found `{line}`"),
                    ));
                }
                header = true;
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != 5 {
                return Err(err(i + 1, format!("expected 5 columns, found {}", fields.len())));
            }
            let mut row = [0.0; 5];
            for (k, f) in fields.iter().enumerate() {
                row[k] = f
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(i + 1, format!("column {}: expected a finite number, found `{f}`", k + 1)))?;
            }
            if let Some(&last) = x.last() {
                if row[0] <= last {
                    return Err(err(i + 1, format!("x must increase strictly, found {} after {last}", row[0])));
                }
            }
            x.push(row[0]);
            values[0].push(row[1]);
            values[1].push(row[2]);
            values[2].push(row[3] / (2.0 * half_distance));
            values[3].push(row[4]);
        }
        if x.len() < 2 {
            return Err(err(text.lines().count().max(1), "expected a header and at least two data rows".into()));
        }
        Ok(Self {
            profile: Profile::Table { x, values },
            half_distance,
        })
    }

    /// Value and x-derivative of irregularity `c` (0 vertical m, 1 alignment m, 2 cross-level rad,
    /// 3 gauge m) at x.
    pub fn component(&self, c: usize, x: f64) -> (f64, f64) {
        match &self.profile {
            Profile::Periodic { dx, values } => {
                let v = &values[c];
                let n = v.len();
                let period = *dx * n as f64;
                let xr = x.rem_euclid(period) / dx;
                let i = (xr.floor() as usize).min(n - 1);
                let t = xr - i as f64;
                let at = |k: isize| v[((i as isize + k).rem_euclid(n as isize)) as usize];
                let (p0, p1, p2, p3) = (at(-1), at(0), at(1), at(2));
                // Catmull-Rom cubic through p1, p2.
                let c0 = p1;
                let c1 = 0.5 * (p2 - p0);
                let c2 = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
                let c3 = 0.5 * (p3 - p0) + 1.5 * (p1 - p2);
                let val = c0 + t * (c1 + t * (c2 + t * c3));
                let der = (c1 + t * (2.0 * c2 + 3.0 * t * c3)) / dx;
                (val, der)
            }
            Profile::Table { x: xs, values } => {
                let v = &values[c];
                if x < xs[0] || x > xs[xs.len() - 1] {
                    return (0.0, 0.0);
                }
                let i = match xs.partition_point(|&p| p <= x) {
                    0 => 0,
                    k if k >= xs.len() => xs.len() - 2,
                    k => k - 1,
                };
                let slope = (v[i + 1] - v[i]) / (xs[i + 1] - xs[i]);
                (v[i] + slope * (x - xs[i]), slope)
            }
        }
    }

    /// Rail displacements at x and the velocities seen by a wheel running at `speed`.
    pub fn rails(&self, x: f64, speed: f64) -> RailIrregularity {
        let (zv, dzv) = self.component(0, x);
        let (ya, dya) = self.component(1, x);
        let (tc, dtc) = self.component(2, x);
        let (g, dg) = self.component(3, x);
        let b = self.half_distance;
        let mut r = RailIrregularity::default();
        for (i, s) in [(0, 1.0), (1, -1.0)] {
            r.dy[i] = ya + s * 0.5 * g;
            r.dz[i] = zv + s * b * tc;
            r.vy[i] = speed * (dya + s * 0.5 * dg);
            r.vz[i] = speed * (dzv + s * b * dtc);
        }
        r
    }

    /// Largest absolute value of irregularity `c` over the grid or table (cross-level as the angle).
    pub fn max_abs(&self, c: usize) -> f64 {
        let v = match &self.profile {
            Profile::Periodic { values, .. } | Profile::Table { values, .. } => &values[c],
        };
        v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// The grid samples of irregularity `c` and their spacing (synthesised profiles only).
    pub fn samples(&self, c: usize) -> Option<(&[f64], f64)> {
        match &self.profile {
            Profile::Periodic { dx, values } => Some((&values[c], *dx)),
            Profile::Table { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_interpolates_and_reports_lines() {
        let t = "x,vertical,alignment,cross_level,gauge\n0,0,0,0,0\n10,0.01,0.002,0.0015,0.004\n";
        let irr = Irregularity::parse_csv(t, Path::new("t.csv"), 0.75).unwrap();
        let r = irr.rails(5.0, 10.0);
        assert!((r.dz[0] - (0.005 + 0.00075 / 2.0)).abs() < 1e-12);
        assert!((r.dz[1] - (0.005 - 0.00075 / 2.0)).abs() < 1e-12);
        assert!((r.dy[0] - (0.001 + 0.001)).abs() < 1e-12);
        assert!((r.vz[0] - 10.0 * (0.001 + 0.000075)).abs() < 1e-12);
        assert_eq!(irr.rails(-1.0, 10.0), RailIrregularity::default());
        let bad = "x,vertical,alignment,cross_level,gauge\n0,0,0,0,0\n5,0,abc,0,0\n";
        let m = Irregularity::parse_csv(bad, Path::new("bad.csv"), 0.75).unwrap_err().to_string();
        assert!(m.contains("bad.csv") && m.contains("line 3") && m.contains("abc"), "{m}");
        let back = "x,vertical,alignment,cross_level,gauge\n0,0,0,0,0\n0,0,0,0,0\n";
        let m = Irregularity::parse_csv(back, Path::new("b.csv"), 0.75).unwrap_err().to_string();
        assert!(m.contains("line 3") && m.contains("increase"), "{m}");
    }

    #[test]
    fn each_component_is_its_sum_of_cosines_at_the_grid_points() {
        // Two components come out of one complex transform; each must still be its own sum of
        // harmonics (the draws in the order component after component, harmonic after harmonic).
        let s = IrregularitySettings { frequencies: 7, wavelength_min: 3.0, wavelength_max: 25.0, ..Default::default() };
        let irr = Irregularity::synthesize(&s).unwrap();
        let (dw, m0, nf) = synthesis_frequencies(&s);
        let mut rng = SplitMix64::new(s.seed);
        for c in 0..4 {
            let harmonics: Vec<(f64, f64, f64)> = (0..nf)
                .map(|i| {
                    let w = (m0 + i) as f64 * dw;
                    (w, (2.0 * s.psd.component(c, w) * dw).sqrt(), 2.0 * PI * rng.next_f64())
                })
                .collect();
            let total: f64 = harmonics.iter().map(|h| h.1).sum();
            let (values, dx) = irr.samples(c).unwrap();
            for j in [0usize, 1, 17, 300, values.len() - 1] {
                let x = j as f64 * dx;
                let exact: f64 = harmonics.iter().map(|&(w, a, p)| a * (w * x + p).cos()).sum();
                assert!((values[j] - exact).abs() < 1e-12 * total, "component {c} at {j}: {} vs {exact}", values[j]);
            }
        }
    }

    #[test]
    fn interpolation_reproduces_a_cosine() {
        // A single harmonic through the synthesis path: the cubic interpolant and its derivative
        // match the closed form between grid points.
        let s = IrregularitySettings {
            frequencies: 1,
            wavelength_min: 3.0,
            wavelength_max: 3.1,
            ..Default::default()
        };
        let irr = Irregularity::synthesize(&s).unwrap();
        let (dw, m0, _) = synthesis_frequencies(&s);
        let w = m0 as f64 * dw;
        let amp = (2.0 * s.psd.vertical(w) * dw).sqrt();
        // Phase: first draw of the generator.
        let phase = 2.0 * PI * SplitMix64::new(s.seed).next_f64();
        for x in [0.013, 1.234, 77.7, 1000.01] {
            let (v, d) = irr.component(0, x);
            let exact = amp * (w * x + phase).cos();
            let dexact = -amp * w * (w * x + phase).sin();
            assert!((v - exact).abs() < 2e-4 * amp, "{v} {exact}");
            assert!((d - dexact).abs() < 2e-3 * amp * w, "{d} {dexact}");
        }
    }
}
