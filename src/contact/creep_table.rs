//! USETAB-style creep table: FASTSIM results precomputed over scaled creepages and the axis ratio,
//! interpolated smoothly during the analysis.
//!
//! Scaled creepages (DATA §4, `c = √(ab)`): `ξ* = ξ·G c² C11/(3μFn)`, `η* = η·G c² C22/(3μFn)`,
//! `ψ* = φ·G c³ C23/(μFn)`. In these variables the normalised results `Fx/(μFn)`, `Fy/(μFn)`,
//! `Mz/(μFn c)` of FASTSIM depend only on `(ξ*, η*, ψ*, a/b)`: G, ν, μ and Fn scale out.
//!
//! Grid: the creepages `(ξ*, η*)` in polar form, magnitude `ρ* = √(ξ*² + η*²)` and angle
//! `θ ∈ [0, π/2]` (the first quadrant; the rest follows from two exact symmetries of the rolling
//! problem: `ξ → −ξ` flips Fx; `(η, φ) → (−η, −φ)` flips Fy and Mz). Polar form keeps the saturated
//! force a smooth function of the direction, so interpolation never shrinks it below μ·Fn. The magnitude
//! is spaced logarithmically, `ρ* = x0·((1 + 100/x0)^s − 1)` for uniform `s` ∈ [0, 1] (ρ* = 100 is full
//! slip; larger values are held there); `ψ*` is spaced the same way over [−200, 200]; `ln(a/b)` is uniform over [ln 0.1, ln 10] (Kalker's
//! coefficient table's range; outside it the ratio is clamped). Interpolation: Catmull–Rom (C1) in
//! ρ, θ and ψ, linear in `ln(a/b)`. The normalised force magnitude is finally capped at 1.

use super::fastsim::{fastsim, FastsimInput, TangentialForces, TractionBound};
use super::kalker::{creep_coefficients, CreepCoefficients};
use super::ContactError;

/// Grid definition of a creep table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepTableGrid {
    /// Nodes in ln(a/b).
    pub n_ratio: usize,
    /// ln(a/b) range.
    pub ln_ratio: (f64, f64),
    /// Nodes in the creepage magnitude ρ* over s ∈ [0, 1].
    pub n_creep: usize,
    /// Scale x0 of the logarithmic node spacing of ρ* (0.1: the linear range 3ρ* < 1 gets four nodes).
    pub creep_scale: f64,
    /// Nodes in the creepage angle θ over [0, π/2].
    pub n_angle: usize,
    /// Nodes in ψ* over s ∈ [−1, 1] (odd, so ψ* = 0 is a node).
    pub n_spin: usize,
    /// Scale of the logarithmic node spacing of ψ*.
    pub spin_scale: f64,
    /// Traction bound of the FASTSIM runs.
    pub bound: TractionBound,
    /// FASTSIM discretisation (elements per strip = strips).
    pub fastsim_n: usize,
}

impl Default for CreepTableGrid {
    /// The committed table's grid: 11 ratios × 17 magnitudes × 9 angles × 31 spins, elliptic bound, FASTSIM 40 × 40. The elliptic
    /// bound is taken because it is the closer to Kalker's exact theory on the DATA §4 check case
    /// (−0.598 against the exact −0.6074, while the parabolic bound gives −0.650 here).
    fn default() -> Self {
        Self {
            n_ratio: 11,
            ln_ratio: (0.1f64.ln(), 10f64.ln()),
            n_creep: 17,
            creep_scale: 0.1,
            n_angle: 9,
            n_spin: 31,
            spin_scale: 0.2,
            bound: TractionBound::Elliptic,
            fastsim_n: 40,
        }
    }
}

/// Largest scaled creepage magnitude tabulated (full slip; beyond it the value is held).
const RHO_MAX: f64 = 100.0;
/// Largest scaled spin tabulated.
const PSI_MAX: f64 = 200.0;

/// The table: normalised `[Fx/(μFn), Fy/(μFn), Mz/(μFn c)]` at every node.
#[derive(Debug, Clone)]
pub struct CreepTable {
    grid: CreepTableGrid,
    data: Vec<[f64; 3]>,
    /// The nodes with one layer of ghost nodes on each side of ρ, θ and ψ (filled from the symmetries
    /// and, at the outer ends, by repetition), so that interpolation needs no branch.
    padded: Vec<[f64; 3]>,
    /// Strides of `padded` for (ratio, ρ, θ); ψ has stride 1.
    strides: (usize, usize, usize),
    /// 1/ln(1 + ρmax/x0) and 1/ln(1 + ψmax/y0), for the node coordinates.
    inv_l: (f64, f64),
}

impl CreepTable {
    fn with_padding(grid: CreepTableGrid, data: Vec<[f64; 3]>) -> Self {
        let (pc, pa, ps) = (grid.n_creep + 2, grid.n_angle + 2, grid.n_spin + 2);
        let strides = (pc * pa * ps, pa * ps, ps);
        let mut t = Self { grid, data, padded: Vec::new(), strides, inv_l: inv_l(&grid) };
        let mut padded = Vec::with_capacity(grid.n_ratio * strides.0);
        for ir in 0..grid.n_ratio {
            for i in -1..=grid.n_creep as isize {
                for j in -1..=grid.n_angle as isize {
                    for k in -1..=grid.n_spin as isize {
                        padded.push(t.node(ir, i, j, k));
                    }
                }
            }
        }
        t.padded = padded;
        t
    }
}

fn inv_l(grid: &CreepTableGrid) -> (f64, f64) {
    (1.0 / (1.0 + RHO_MAX / grid.creep_scale).ln(), 1.0 / (1.0 + PSI_MAX / grid.spin_scale).ln())
}

/// Node coordinate s ∈ [−1, 1] → scaled creepage: `x = x0·((1 + xmax/x0)^|s| − 1)·sign(s)`, a
/// logarithmic spacing that is fine near zero (linear theory) and still resolves full slip.
fn s_to_creep(s: f64, x0: f64, xmax: f64) -> f64 {
    let l = (1.0 + xmax / x0).ln();
    s.signum() * x0 * ((l * s.abs().min(1.0)).exp() - 1.0)
}


#[inline]
fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

impl CreepTable {
    /// Generates the table by running FASTSIM at every node (about 0.5 s in release).
    pub fn generate(grid: CreepTableGrid) -> Self {
        let mut data = Vec::with_capacity(grid.n_ratio * grid.n_creep * grid.n_angle * grid.n_spin);
        for ir in 0..grid.n_ratio {
            let lr = grid.ln_ratio.0 + (grid.ln_ratio.1 - grid.ln_ratio.0) * ir as f64 / (grid.n_ratio - 1) as f64;
            let ratio = lr.exp();
            // Unit contact: c = 1 m, G = μ = Fn = 1. ν only enters through C, and scales out.
            let a = ratio.sqrt();
            let b = 1.0 / a;
            let c = creep_coefficients(ratio, 0.28);
            for i in 0..grid.n_creep {
                let rho = s_to_creep(i as f64 / (grid.n_creep - 1) as f64, grid.creep_scale, RHO_MAX);
                for j in 0..grid.n_angle {
                    let th = std::f64::consts::FRAC_PI_2 * j as f64 / (grid.n_angle - 1) as f64;
                    let (xs, es) = (rho * th.cos(), rho * th.sin());
                    for k in 0..grid.n_spin {
                        let sk = -1.0 + 2.0 * k as f64 / (grid.n_spin - 1) as f64;
                        let ps = s_to_creep(sk, grid.spin_scale, PSI_MAX);
                        let inp = FastsimInput {
                            a,
                            b,
                            fn_: 1.0,
                            mu: 1.0,
                            g: 1.0,
                            c,
                            xi: 3.0 * xs / c.c11,
                            eta: 3.0 * es / c.c22,
                            phi: ps / c.c23,
                        };
                        let f = fastsim(&inp, grid.bound, grid.fastsim_n, grid.fastsim_n);
                        data.push([f.fx, f.fy, f.mz]);
                    }
                }
            }
        }
        Self::with_padding(grid, data)
    }

    /// The grid.
    pub fn grid(&self) -> &CreepTableGrid {
        &self.grid
    }

    /// Node values, in storage order (ratio, ξ, η, ψ; ψ fastest).
    pub fn data(&self) -> &[[f64; 3]] {
        &self.data
    }

    #[inline]
    fn node(&self, ir: usize, i: isize, j: isize, k: isize) -> [f64; 3] {
        let g = &self.grid;
        let (nc, na, ns) = (g.n_creep as isize, g.n_angle as isize, g.n_spin as isize);
        let (mut i, mut j, mut k) = (i, j, k);
        let mut sign = [1.0, 1.0, 1.0];
        if i < 0 {
            // ρ < 0 is the opposite direction: (−ξ, −η, ψ) → −F(ξ, η, −ψ).
            i = -i;
            k = ns - 1 - k;
            sign = [-1.0, -1.0, -1.0];
        }
        if j < 0 {
            // θ < 0: η < 0, so (η, φ) → (−η, −φ) flips Fy and Mz.
            j = -j;
            k = ns - 1 - k;
            sign[1] = -sign[1];
            sign[2] = -sign[2];
        } else if j > na - 1 {
            // θ > π/2: ξ < 0, which flips Fx.
            j = 2 * (na - 1) - j;
            sign[0] = -sign[0];
        }
        let i = i.min(nc - 1);
        let k = k.clamp(0, ns - 1);
        let idx = ((ir * g.n_creep + i as usize) * g.n_angle + j as usize) * g.n_spin + k as usize;
        let v = self.data[idx];
        [sign[0] * v[0], sign[1] * v[1], sign[2] * v[2]]
    }

    /// Normalised forces `[Fx/(μFn), Fy/(μFn), Mz/(μFn c)]` at scaled creepages (any signs) and axis
    /// ratio a/b.
    #[inline]
    pub fn normalised(&self, xi_s: f64, eta_s: f64, psi_s: f64, a_over_b: f64) -> [f64; 3] {
        self.normalised_ln(xi_s, eta_s, psi_s, a_over_b.ln())
    }

    /// As [`CreepTable::normalised`] with the natural logarithm of a/b given (the caller often has it).
    #[inline]
    fn normalised_ln(&self, xi_s: f64, eta_s: f64, psi_s: f64, ln_a_over_b: f64) -> [f64; 3] {
        let g = &self.grid;
        let (fx_sign, xi_s) = if xi_s < 0.0 { (-1.0, -xi_s) } else { (1.0, xi_s) };
        let (fy_sign, eta_s, psi_s) = if eta_s < 0.0 { (-1.0, -eta_s, -psi_s) } else { (1.0, eta_s, psi_s) };
        let nc1 = (g.n_creep - 1) as f64;
        let na1 = (g.n_angle - 1) as f64;
        let ns1 = (g.n_spin - 1) as f64;
        let rho = (xi_s * xi_s + eta_s * eta_s).sqrt();
        let u = ((1.0 + rho.min(RHO_MAX) / g.creep_scale).ln() * self.inv_l.0 * nc1).min(nc1);
        let v = if rho > 0.0 { eta_s.atan2(xi_s) / std::f64::consts::FRAC_PI_2 * na1 } else { 0.0 };
        let sp = psi_s.signum() * (1.0 + psi_s.abs().min(PSI_MAX) / g.spin_scale).ln() * self.inv_l.1;
        let w = ((sp + 1.0) * 0.5 * ns1).clamp(0.0, ns1);
        let lr = ln_a_over_b.clamp(g.ln_ratio.0, g.ln_ratio.1);
        let r = (lr - g.ln_ratio.0) / (g.ln_ratio.1 - g.ln_ratio.0) * (g.n_ratio - 1) as f64;
        let (i0, j0, k0) = ((u as usize).min(g.n_creep - 2), (v as usize).min(g.n_angle - 2), (w as usize).min(g.n_spin - 2));
        let ir0 = (r as usize).min(g.n_ratio - 2);
        let (wu, wv, ww) = (catmull_rom(u - i0 as f64), catmull_rom(v - j0 as f64), catmull_rom(w - k0 as f64));
        let tr = r - ir0 as f64;
        let mut out = [0.0; 3];
        let (s0, s1, s2) = self.strides;
        // Padded index of node (ir0, i0 − 1, j0 − 1, k0 − 1) is (ir0, i0, j0, k0).
        let base = ir0 * s0 + i0 * s1 + j0 * s2 + k0;
        for (dr, wr) in [(0usize, 1.0 - tr), (1usize, tr)] {
            if wr == 0.0 {
                continue;
            }
            for (di, &a) in wu.iter().enumerate() {
                for (dj, &b) in wv.iter().enumerate() {
                    let ab = wr * a * b;
                    let row = base + dr * s0 + di * s1 + dj * s2;
                    let cells = &self.padded[row..row + 4];
                    for (n, &c) in cells.iter().zip(ww.iter()) {
                        let wgt = ab * c;
                        out[0] += wgt * n[0];
                        out[1] += wgt * n[1];
                        out[2] += wgt * n[2];
                    }
                }
            }
        }
        out[0] *= fx_sign;
        out[1] *= fy_sign;
        out[2] *= fy_sign;
        let m = (out[0] * out[0] + out[1] * out[1]).sqrt();
        if m > 1.0 {
            out[0] /= m;
            out[1] /= m;
        }
        out
    }

    /// Creep forces on the wheel from the table: semi-axes `a`, `b` (m), `fn_` N, `mu`, shear modulus
    /// `g` Pa, Kalker's coefficients `c`, creepages `xi`, `eta` (1), `phi` (1/m).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn forces(&self, a: f64, b: f64, fn_: f64, mu: f64, g: f64, c: CreepCoefficients, xi: f64, eta: f64, phi: f64) -> TangentialForces {
        self.forces_ln(a, b, (a / b).ln(), fn_, mu, g, c, xi, eta, phi)
    }

    /// As [`CreepTable::forces`] with `ln(a/b)` given.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn forces_ln(&self, a: f64, b: f64, ln_a_over_b: f64, fn_: f64, mu: f64, g: f64, c: CreepCoefficients, xi: f64, eta: f64, phi: f64) -> TangentialForces {
        if !(fn_ > 0.0 && mu > 0.0 && a > 0.0 && b > 0.0) {
            return TangentialForces { fx: 0.0, fy: 0.0, mz: 0.0 };
        }
        let cc = (a * b).sqrt();
        let k = g * cc * cc / (mu * fn_);
        let xs = xi * k * c.c11 / 3.0;
        let es = eta * k * c.c22 / 3.0;
        let ps = phi * k * cc * c.c23;
        let n = self.normalised_ln(xs, es, ps, ln_a_over_b);
        let mf = mu * fn_;
        TangentialForces { fx: n[0] * mf, fy: n[1] * mf, mz: n[2] * mf * cc }
    }

    /// Writes the table as text (the format [`CreepTable::parse`] reads).
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let g = &self.grid;
        let mut s = String::with_capacity(self.data.len() * 28 + 1024);
        let _ = writeln!(s, "# railbridge USETAB-style creep table, written by railbridge::contact::CreepTable::to_text");
        let _ = writeln!(s, "# values: Fx/(mu Fn), Fy/(mu Fn), Mz/(mu Fn c) on the wheel; loops: ratio, xi, eta, psi (psi fastest)");
        let _ = writeln!(s, "# creep magnitude rho* = x0*((1+{RHO_MAX}/x0)^s - 1) on s = i/(n_creep-1); angle atan2(eta*, xi*) on [0, pi/2]; spin alike up to {PSI_MAX}");
        let _ = writeln!(s, "ratio {} {} {}", g.n_ratio, g.ln_ratio.0, g.ln_ratio.1);
        let _ = writeln!(s, "creep {} {}", g.n_creep, g.creep_scale);
        let _ = writeln!(s, "angle {}", g.n_angle);
        let _ = writeln!(s, "spin {} {}", g.n_spin, g.spin_scale);
        let _ = writeln!(
            s,
            "fastsim {} {}",
            match g.bound {
                TractionBound::Parabolic => "parabolic",
                TractionBound::Elliptic => "elliptic",
            },
            g.fastsim_n
        );
        let _ = writeln!(s, "data {}", self.data.len());
        for v in &self.data {
            let _ = writeln!(s, "{:.5} {:.5} {:.5}", v[0], v[1], v[2]);
        }
        s
    }

    /// Reads a table written by [`CreepTable::to_text`]; `origin` names the file in errors.
    pub fn parse(origin: &str, text: &str) -> Result<Self, ContactError> {
        let err = |line: usize, problem: String| ContactError::Table { origin: origin.to_string(), line, problem };
        let mut grid = CreepTableGrid::default();
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty());
        let mut expect = |key: &str| -> Result<(usize, Vec<String>), ContactError> {
            let (k, l) = lines.next().ok_or_else(|| err(0, format!("file ends before the `{key}` line")))?;
            let f: Vec<String> = l.split_whitespace().map(String::from).collect();
            if f.first().map(String::as_str) != Some(key) {
                return Err(err(k + 1, format!("expected a `{key}` line but found {l:?}")));
            }
            Ok((k + 1, f))
        };
        let num = |line: usize, f: &[String], i: usize| -> Result<f64, ContactError> {
            f.get(i).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| err(line, format!("expected a number in field {}", i + 1)))
        };
        let (l, f) = expect("ratio")?;
        grid.n_ratio = num(l, &f, 1)? as usize;
        grid.ln_ratio = (num(l, &f, 2)?, num(l, &f, 3)?);
        let (l, f) = expect("creep")?;
        grid.n_creep = num(l, &f, 1)? as usize;
        grid.creep_scale = num(l, &f, 2)?;
        let (l, f) = expect("angle")?;
        grid.n_angle = num(l, &f, 1)? as usize;
        let (l, f) = expect("spin")?;
        grid.n_spin = num(l, &f, 1)? as usize;
        grid.spin_scale = num(l, &f, 2)?;
        let (l, f) = expect("fastsim")?;
        grid.bound = match f.get(1).map(String::as_str) {
            Some("parabolic") => TractionBound::Parabolic,
            Some("elliptic") => TractionBound::Elliptic,
            other => return Err(err(l, format!("expected `parabolic` or `elliptic` but found {other:?}"))),
        };
        grid.fastsim_n = num(l, &f, 2)? as usize;
        let (l, f) = expect("data")?;
        let n = num(l, &f, 1)? as usize;
        if grid.n_ratio < 2 || grid.n_creep < 3 || grid.n_angle < 3 || grid.n_spin < 3 {
            return Err(err(l, "expected at least 2 ratio, 3 creep, 3 angle and 3 spin nodes".into()));
        }
        let want = grid.n_ratio * grid.n_creep * grid.n_angle * grid.n_spin;
        if n != want {
            return Err(err(l, format!("expected {want} data rows for the grid but the header says {n}")));
        }
        let mut data = Vec::with_capacity(n);
        for (k, line) in lines.by_ref() {
            let v: Vec<f64> = line.split_whitespace().filter_map(|x| x.parse::<f64>().ok()).collect();
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                return Err(err(k + 1, format!("expected three finite numbers but found {line:?}")));
            }
            data.push([v[0], v[1], v[2]]);
        }
        if data.len() != want {
            return Err(err(0, format!("expected {want} data rows but found {}", data.len())));
        }
        Ok(Self::with_padding(grid, data))
    }
}
