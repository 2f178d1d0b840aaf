//! Hertz normal contact from the principal relative curvatures, with complete elliptic integrals.
//!
//! Identical elastic materials, `E* = G/(1 − ν)`. `A`, `B` are the classical Hertz constants in the
//! rolling and lateral directions (1/m): **half** the sums of the principal curvatures of wheel and rail
//! in each direction (`A = ½(1/R_wx + 1/R_rx)`, convex positive), as in Johnson's and Kalker's notation;
//! with them the formulas below reduce to the classical sphere (`a³ = 3FnR/(4E*)`, `δ = a²/R`).
//! `ρ = 2/(A + B)` and `g` the ratio of the short to the long semi-axis,
//! `k² = 1 − g²`:
//! - `min(A,B)/max(A,B) = g²·(K − E)/(E − g²·K)` fixes `g`;
//! - `c = √(ab) = [3·Fn·ρ·E / (4π·E*·√g)]^(1/3)`;
//! - approach `δ = 2c²·g·K/(ρ·E)`, so `Fn = Kh·δ^1.5`;
//! - `pmax = 1.5·Fn/(π·a·b)`.
//! The long semi-axis lies along the direction of the smaller curvature.

use super::ContactError;

/// Complete elliptic integrals of the first and second kind, `K(k)` and `E(k)`, for modulus `k`
/// (`k² = m`), by the arithmetic–geometric mean (quadratic convergence, to round-off).
pub fn elliptic_ke(k: f64) -> (f64, f64) {
    let mut a = 1.0;
    let mut b = (1.0 - k * k).max(0.0).sqrt();
    let mut c = k;
    let mut sum = 0.5 * c * c; // 2^(n−1) c_n², n = 0
    let mut pow2 = 0.5;
    for _ in 0..40 {
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow2 *= 2.0;
        sum += pow2 * c * c;
    }
    let kk = std::f64::consts::PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// Curvature ratio `min/max` produced by semi-axis ratio `g` (the DATA §3 relation).
pub fn curvature_ratio_of_g(g: f64) -> f64 {
    if g >= 1.0 {
        return 1.0;
    }
    let k = (1.0 - g * g).sqrt();
    let (kk, ee) = elliptic_ke(k);
    g * g * (kk - ee) / (ee - g * g * kk)
}

/// Semi-axis ratio `g ∈ (0, 1]` for a curvature ratio `q = min(A,B)/max(A,B) ∈ (0, 1]`, by bisection on
/// `ln g` (the relation is monotone), to 1e-14.
pub fn g_of_curvature_ratio(q: f64) -> f64 {
    if q >= 1.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = ((1e-8f64).ln(), 0.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if curvature_ratio_of_g(mid.exp()) < q {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// Result of a Hertz calculation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzEllipse {
    /// Semi-axis in the rolling direction, m.
    pub a: f64,
    /// Semi-axis in the lateral direction, m.
    pub b: f64,
    /// Normal approach (penetration), m.
    pub delta: f64,
    /// Stiffness `Kh = Fn/δ^1.5`, N/m^1.5.
    pub kh: f64,
    /// Peak pressure, Pa.
    pub pmax: f64,
}

/// Exact Hertz solution for the Hertz constants `a_curv` (rolling direction) and `b_curv` (lateral),
/// half-sums of curvatures, 1/m,
/// normal force `fn_` N, and `E* = G/(1−ν)` Pa. Solves the elliptic-integral relation directly (slow: use
/// [`HertzTable`] in the hot path).
pub fn hertz_exact(a_curv: f64, b_curv: f64, fn_: f64, e_star: f64) -> Result<HertzEllipse, ContactError> {
    if !(a_curv > 0.0 && b_curv > 0.0 && fn_ >= 0.0 && e_star > 0.0) {
        return Err(ContactError::Hertz { a_curv, b_curv, normal_force: fn_ });
    }
    let q = a_curv.min(b_curv) / a_curv.max(b_curv);
    let g = g_of_curvature_ratio(q);
    let (kk, ee) = elliptic_ke((1.0 - g * g).max(0.0).sqrt());
    Ok(assemble(a_curv, b_curv, fn_, e_star, g, kk, ee))
}

fn assemble(a_curv: f64, b_curv: f64, fn_: f64, e_star: f64, g: f64, kk: f64, ee: f64) -> HertzEllipse {
    let rho = 2.0 / (a_curv + b_curv);
    // c for a unit force; c ∝ Fn^(1/3).
    let c1 = (3.0 * rho * ee / (4.0 * std::f64::consts::PI * e_star * g.sqrt())).cbrt();
    let delta1 = 2.0 * c1 * c1 * g * kk / (rho * ee); // δ for a unit force; δ ∝ Fn^(2/3)
    let kh = delta1.powf(-1.5);
    let c = c1 * fn_.cbrt();
    let (long, short) = (c / g.sqrt(), c * g.sqrt());
    let (a, b) = if a_curv <= b_curv { (long, short) } else { (short, long) };
    let delta = delta1 * fn_.powf(2.0 / 3.0);
    let pmax = if fn_ > 0.0 { 1.5 * fn_ / (std::f64::consts::PI * a * b) } else { 0.0 };
    HertzEllipse { a, b, delta, kh, pmax }
}

/// Fast Hertz: `g`, `K`, `E` tabulated against `ln(min/max curvature ratio)` on a uniform grid with
/// C2 splines, from ratio 1e-5 to 1 (smaller ratios are clamped to 1e-5 and flagged by
/// [`HertzTable::coefficients`]).
#[derive(Debug, Clone)]
pub struct HertzTable {
    g: crate::profile::UniformSpline,
    k: crate::profile::UniformSpline,
    e: crate::profile::UniformSpline,
    t_min: f64,
}

/// Unit-force Hertz coefficients for one pair of curvatures: `a = a1·Fn^(1/3)`, `b = b1·Fn^(1/3)`,
/// `Fn = kh·δ^1.5`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzCoefficients {
    /// Rolling-direction semi-axis for Fn = 1 N, m.
    pub a1: f64,
    /// Lateral semi-axis for Fn = 1 N, m.
    pub b1: f64,
    /// Hertz stiffness, N/m^1.5.
    pub kh: f64,
    /// Approach for Fn = 1 N, m (`kh = delta1^−1.5`, so the semi-axes at an approach `d` are
    /// `a1·√(d/delta1)`, `b1·√(d/delta1)`).
    pub delta1: f64,
    /// True when the curvature ratio was below the table range and was clamped.
    pub clamped: bool,
}

impl Default for HertzTable {
    fn default() -> Self {
        Self::new()
    }
}

impl HertzTable {
    /// Smallest curvature ratio tabulated.
    pub const MIN_RATIO: f64 = 1e-5;

    /// Builds the table (about 1 ms).
    pub fn new() -> Self {
        let t_min = Self::MIN_RATIO.ln();
        let n = 801;
        let h = -t_min / (n - 1) as f64;
        let mut gs = Vec::with_capacity(n);
        let mut ks = Vec::with_capacity(n);
        let mut es = Vec::with_capacity(n);
        for i in 0..n {
            let q = (t_min + h * i as f64).exp().min(1.0);
            let g = g_of_curvature_ratio(q);
            let (kk, ee) = elliptic_ke((1.0 - g * g).max(0.0).sqrt());
            gs.push(g);
            ks.push(kk);
            es.push(ee);
        }
        use crate::profile::UniformSpline as U;
        Self { g: U::natural(t_min, h, gs), k: U::natural(t_min, h, ks), e: U::natural(t_min, h, es), t_min }
    }

    /// Unit-force coefficients for Hertz constants `a_curv`, `b_curv` (half curvature sums, 1/m, both
    /// > 0) and `E*` (Pa).
    #[inline]
    pub fn coefficients(&self, a_curv: f64, b_curv: f64, e_star: f64) -> HertzCoefficients {
        let q = a_curv.min(b_curv) / a_curv.max(b_curv);
        let mut t = q.ln();
        let clamped = t < self.t_min;
        if clamped {
            t = self.t_min;
        }
        let g = self.g.value(t).clamp(1e-6, 1.0);
        let kk = self.k.value(t);
        let ee = self.e.value(t);
        let rho = 2.0 / (a_curv + b_curv);
        let sg = g.sqrt();
        let c1 = (3.0 * rho * ee / (4.0 * std::f64::consts::PI * e_star * sg)).cbrt();
        let delta1 = 2.0 * c1 * c1 * g * kk / (rho * ee);
        let kh = 1.0 / (delta1 * delta1.sqrt());
        let (long, short) = (c1 / sg, c1 * sg);
        let (a1, b1) = if a_curv <= b_curv { (long, short) } else { (short, long) };
        HertzCoefficients { a1, b1, kh, delta1, clamped }
    }

    /// As [`HertzTable::coefficients`], for a given approach instead of a force, without cube roots:
    /// `(kh, a_d, b_d)` with `Fn = kh·d^1.5`, `a = a_d·√d`, `b = b_d·√d` (m^0.5). From DATA §3,
    /// `δ = 2c²gK/(ρE)`, so `c/√d = √(ρE/(2gK))`, and `c³ = 3FnρE/(4πE*√g)` gives `kh`.
    #[inline]
    pub fn at_approach(&self, a_curv: f64, b_curv: f64, e_star: f64) -> (f64, f64, f64) {
        let q = a_curv.min(b_curv) / a_curv.max(b_curv);
        let t = q.ln().max(self.t_min);
        let g = self.g.value(t).clamp(1e-6, 1.0);
        let kk = self.k.value(t);
        let ee = self.e.value(t);
        let rho = 2.0 / (a_curv + b_curv);
        let sg = g.sqrt();
        let c_d = (rho * ee / (2.0 * g * kk)).sqrt(); // c/√d
        let kh = 4.0 * std::f64::consts::PI * e_star * sg / (3.0 * rho * ee) * c_d * c_d * c_d;
        let (long, short) = (c_d / sg, c_d * sg);
        let (a_d, b_d) = if a_curv <= b_curv { (long, short) } else { (short, long) };
        (kh, a_d, b_d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptic_integrals_at_known_points() {
        // K(0) = E(0) = π/2; K(1/√2) = 1.854074677301372, E(1/√2) = 1.350643881047675 (A&S table 17.1).
        let (k0, e0) = elliptic_ke(0.0);
        assert!((k0 - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && (e0 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let (k, e) = elliptic_ke(0.5f64.sqrt());
        assert!((k - 1.854074677301372).abs() < 1e-13);
        assert!((e - 1.350643881047675).abs() < 1e-13);
    }

    #[test]
    fn table_matches_exact() {
        let t = HertzTable::new();
        let e_star = 82e9 / 0.72;
        for &(a, b) in &[(2.17, 0.5), (2.17, 30.0), (2.0, 2.0), (3.0, 0.0003), (0.9, 77.0)] {
            let x = hertz_exact(a, b, 1.0, e_star).unwrap();
            let c = t.coefficients(a, b, e_star);
            assert!((c.a1 / x.a - 1.0).abs() < 1e-7, "{a} {b}: {} vs {}", c.a1, x.a);
            assert!((c.b1 / x.b - 1.0).abs() < 1e-7);
            assert!((c.kh / x.kh - 1.0).abs() < 1e-7);
            // The same from the approach, at 50 kN.
            let y = hertz_exact(a, b, 5e4, e_star).unwrap();
            let (kh, a_d, b_d) = t.at_approach(a, b, e_star);
            assert!((kh / y.kh - 1.0).abs() < 1e-7, "{a} {b}: kh {kh} vs {}", y.kh);
            assert!((a_d * y.delta.sqrt() / y.a - 1.0).abs() < 1e-7 && (b_d * y.delta.sqrt() / y.b - 1.0).abs() < 1e-7, "{a} {b}: semi-axes");
        }
    }
}
