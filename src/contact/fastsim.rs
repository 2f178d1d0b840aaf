//! FASTSIM (Kalker's simplified theory of rolling contact) with the parabolic or the elliptic
//! (Hertzian) traction bound.
//!
//! Creepages follow this crate's convention: the slip of the wheel (upper body) relative to the rail,
//! divided by the rolling speed; `ξ` longitudinal, `η` lateral, `φ` spin (1/m). The tangential forces
//! are those on the wheel, opposing the slip; in the linear limit `Fx = −G c² C11 ξ`,
//! `Fy = −G c² C22 η − G c³ C23 φ`.

use super::kalker::CreepCoefficients;

/// Traction bound of FASTSIM.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TractionBound {
    /// Kalker's original parabolic bound `μ·2Fn/(πab)·(1 − x²/a² − y²/b²)` (consistent with the
    /// simplified theory's linear elasticity). On DATA §4's spin-dominated check case it gives −0.650
    /// (converged −0.648) against the listed −0.6118 and Kalker's exact −0.6074 (docs/contact.md,
    /// "FASTSIM variants").
    Parabolic,
    /// Hertz's elliptic pressure `μ·3Fn/(2πab)·√(1 − x²/a² − y²/b²)`. The default: on DATA §4's check
    /// case it is within 0.6 % of the listed FASTSIM value and 1.5 % of Kalker's exact theory, and it is
    /// the bound of the creep table.
    #[default]
    Elliptic,
}

/// Inputs of one FASTSIM run.
#[derive(Debug, Clone, Copy)]
pub struct FastsimInput {
    /// Rolling-direction semi-axis, m.
    pub a: f64,
    /// Lateral semi-axis, m.
    pub b: f64,
    /// Normal force, N.
    pub fn_: f64,
    /// Friction coefficient, 1.
    pub mu: f64,
    /// Shear modulus, Pa.
    pub g: f64,
    /// Kalker's coefficients at a/b.
    pub c: CreepCoefficients,
    /// Longitudinal creepage, 1.
    pub xi: f64,
    /// Lateral creepage, 1.
    pub eta: f64,
    /// Spin creepage, 1/m.
    pub phi: f64,
}

/// Output of FASTSIM: forces on the wheel in the contact plane and the spin moment about the normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialForces {
    /// Longitudinal force, N.
    pub fx: f64,
    /// Lateral force, N.
    pub fy: f64,
    /// Moment about the contact normal, N·m.
    pub mz: f64,
}

/// FASTSIM on `ny` strips of `nx` elements each (the strip count sets the accuracy: 40 × 40 is within
/// 0.5 % of the converged answer on the DATA §4 check case).
pub fn fastsim(inp: &FastsimInput, bound: TractionBound, nx: usize, ny: usize) -> TangentialForces {
    let FastsimInput { a, b, fn_, mu, g, c, xi, eta, phi } = *inp;
    if !(fn_ > 0.0 && a > 0.0 && b > 0.0) {
        return TangentialForces { fx: 0.0, fy: 0.0, mz: 0.0 };
    }
    let l1 = 8.0 * a / (3.0 * c.c11 * g);
    let l2 = 8.0 * a / (3.0 * c.c22 * g);
    let l3 = std::f64::consts::PI * a * (a / b).sqrt() / (4.0 * c.c23 * g);
    let p0 = match bound {
        TractionBound::Parabolic => 2.0 * fn_ / (std::f64::consts::PI * a * b),
        TractionBound::Elliptic => 1.5 * fn_ / (std::f64::consts::PI * a * b),
    };
    let dy = 2.0 * b / ny as f64;
    let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
    for j in 0..ny {
        let y = -b + (j as f64 + 0.5) * dy;
        let ay = a * (1.0 - (y / b).powi(2)).max(0.0).sqrt();
        if ay <= 0.0 {
            continue;
        }
        let dx = 2.0 * ay / nx as f64;
        // Element centres x_i = ay − (i + ½)·dx; the traction is marched from the leading edge (zero
        // there) to each centre and bounded there; the strip integral is the midpoint rule (exact for
        // the linear traction of full adhesion).
        let (mut px, mut py) = (0.0f64, 0.0f64);
        let mut x_prev = ay;
        let (mut sfx, mut sfy, mut smz) = (0.0, 0.0, 0.0);
        for i in 0..nx {
            let xm = ay - (i as f64 + 0.5) * dx;
            let step = x_prev - xm;
            let xmid = 0.5 * (x_prev + xm);
            px -= (xi / l1 - phi * y / l3) * step;
            py -= (eta / l2 + phi * xmid / l3) * step;
            let r = 1.0 - (xm / a).powi(2) - (y / b).powi(2);
            let gb = mu
                * p0
                * match bound {
                    TractionBound::Parabolic => r.max(0.0),
                    TractionBound::Elliptic => r.max(0.0).sqrt(),
                };
            let pm = (px * px + py * py).sqrt();
            if pm > gb {
                let s = if pm > 0.0 { gb / pm } else { 0.0 };
                px *= s;
                py *= s;
            }
            sfx += px * dx;
            sfy += py * dx;
            smz += (xm * py - y * px) * dx;
            x_prev = xm;
        }
        fx += sfx * dy;
        fy += sfy * dy;
        mz += smz * dy;
    }
    TangentialForces { fx, fy, mz }
}
