//! Equations of motion of one full car: a car body, two bogies and four wheelsets, every body a rigid
//! body with 6 DOF (x, y, z, roll, pitch, yaw; small rotations) about its nominal position moving
//! with the train.
//!
//! Suspensions are linear spring–dampers in three directions between attachment points on two
//! bodies; the relative displacement of the points is `(u_j + θ_j × r_j) − (u_i + θ_i × r_i)`, so
//! stiffness and damping matrices are constant. Optional lateral dampers, yaw dampers (longitudinal,
//! at ±b) and anti-roll bars (relative roll). Wheelset spin is V/R0 plus the pitch DOF; its
//! gyroscopic coupling `Iyy·(V/R0)` between roll and yaw rates is in the damping matrix. Loads:
//! gravity, −m·a_g from the ground acceleration, wind on the car body, wheel–rail contact on the
//! wheelsets. Integration is HHT-α with modified Newton iterations on the contact forces: the
//! finite-difference contact tangents are part of the car's state, carried from step to step, updated
//! by Broyden's secant at every iteration and refreshed when the iterations converge slowly with them.

use super::aero::{CarAero, WindLoad};
use super::contact_law::{ContactLaw, RailInput, WheelsetForces, WheelsetState};
use super::definition::FullCar;
use super::integrator::Hht;
use crate::interface::GroundAcceleration;
use nalgebra::{Const, DMatrix, DVector, SMatrix, SVector};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// Number of rigid bodies of a full car.
pub const BODIES: usize = 7;
/// Number of DOF of a full car.
pub const DOFS: usize = 6 * BODIES;
/// Body index of the car body; bogies are 1, 2 (front, rear); wheelsets 3..=6 front to rear.
pub const CAR_BODY: usize = 0;
/// DOF of the car body and the bogies (the first in the DOF vector).
const NB: usize = 18;
/// DOF of the four wheelsets (after the bodies').
const NW: usize = DOFS - NB;

/// A vector of one value per DOF of a full car.
pub type CarVector = SVector<f64, DOFS>;
/// A DOF × DOF matrix of a full car.
pub type CarMatrix = SMatrix<f64, DOFS, DOFS>;
/// The contact tangent of one wheelset: generalized contact forces (Fx, Fy, Fz, Mx, My, Mz) by its
/// six DOF, row by row.
pub type WheelsetTangent = [[f64; 6]; 6];

/// Convergence and iteration settings of the Newton loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Converged when the error left in every DOF is below this, m or rad, for steps of
    /// `reference_step` or longer: the increment the iteration matrix gives for the residual at the
    /// iterate (with kept tangents the iterations converge linearly, at a rate below `contraction`,
    /// so the error is at most that increment over 1 − `contraction`). Default 1e-12: through the
    /// contact stiffness of about 1.3e9 N/m that is 1.3e-3 N of wheel load, and through the
    /// wheelset's HHT mass term of about 7e9 N/m at 1 ms 7e-3 N of residual force, well below what a
    /// coupled solution asks of the train's forces (the monolithic reference converges them to 1 N,
    /// the co-simulation's interface tolerance corresponds to about 10 N); a looser train tolerance
    /// turns into noise that the coupling iterations cannot get below, and 1e-11 m lets the bodies'
    /// momentum balance drift by 4e-3 N (`tests/vehicle_loads.rs`).
    pub tolerance: f64,
    /// Steps shorter than this (the pieces of a sub-step halved around a contact event, down to a few
    /// µs) converge to `tolerance` times `(h / reference_step)²`, so that the error left in the
    /// accelerations (the displacement error over β·h²) is no larger than on a step of this length.
    /// Default 1e-3 s, the train's default time step.
    pub reference_step: f64,
    /// Maximum iterations per step. Default 16.
    pub max_iterations: usize,
    /// Modified Newton: a step starts from the contact tangents the previous step ended with, and
    /// refreshes them after this many iterations with the same tangents without convergence.
    /// Default 5 (with `contraction`, chosen on the 2-car train at 300 km/h on 4.5 mm irregularities:
    /// 4.3 iterations and 0.10 refreshes per step, 5.8 contact evaluations per wheelset and step, against
    /// 3.0 iterations but 14 evaluations with a refresh at every iteration).
    pub refresh: usize,
    /// ... and after an iteration whose increment is larger than this fraction of the previous one
    /// (convergence too slow for the tangents in use). Default 0.05.
    pub contraction: f64,
    /// A step whose iterations stall (a contact-point jump of the profiles) is accepted if the last
    /// increment is below this, m or rad. Default 1e-4 (0.1 mm, or 0.1 mrad of spin angle: the size
    /// of the hops between the two branches of a jump seen at 350 km/h on 2.5 mm irregularities).
    pub stall_tolerance: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            reference_step: 1e-3,
            max_iterations: 16,
            refresh: 5,
            contraction: 0.05,
            stall_tolerance: 1e-4,
        }
    }
}

/// A step of one car failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CarStepError {
    /// The contact law failed on a wheelset (0-based within the car).
    #[error("wheelset {wheelset} of the car: {message}")]
    Contact {
        /// Wheelset index within the car, 0..4.
        wheelset: usize,
        /// Why.
        message: String,
    },
    /// Newton did not converge.
    #[error("Newton iterations did not converge in {iterations} iterations (last increment {increment:e}, largest on wheelset {wheelset} of the car)")]
    NotConverged {
        /// Iterations used.
        iterations: usize,
        /// Largest last increment, m or rad.
        increment: f64,
        /// Wheelset (0-based within the car) nearest the largest increment, or 4 for other bodies.
        wheelset: usize,
    },
    /// The linear system is singular.
    #[error("singular iteration matrix ({0})")]
    Singular(&'static str),
}

/// Loads on a car other than contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CarLoads {
    /// Ground acceleration (inertial load −m·a_g on every body).
    pub ground: GroundAcceleration,
    /// Wind load on the car body (about the track centre at rail level).
    pub wind: WindLoad,
}

fn skew(r: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]]
}

/// B = [I | −skew(r)] maps a body's 6 DOF to the displacement of the point at offset r.
fn point_map(r: [f64; 3]) -> [[f64; 6]; 3] {
    let s = skew(r);
    let mut b = [[0.0; 6]; 3];
    for i in 0..3 {
        b[i][i] = 1.0;
        for j in 0..3 {
            b[i][3 + j] = -s[i][j];
        }
    }
    b
}

/// Add a diagonal spring (or damper) `k` (3 directions) between body i at offset ri and body j at
/// offset rj to the matrix `m`.
fn add_link(m: &mut CarMatrix, i: usize, ri: [f64; 3], j: usize, rj: [f64; 3], k: [f64; 3]) {
    let bi = point_map(ri);
    let bj = point_map(rj);
    let blocks = [(i, &bi, i, &bi, 1.0), (j, &bj, j, &bj, 1.0), (i, &bi, j, &bj, -1.0), (j, &bj, i, &bi, -1.0)];
    for (p, bp, q, bq, sign) in blocks {
        for a in 0..6 {
            for b in 0..6 {
                let mut s = 0.0;
                for d in 0..3 {
                    s += bp[d][a] * k[d] * bq[d][b];
                }
                m[(6 * p + a, 6 * q + b)] += sign * s;
            }
        }
    }
}

/// Position of a body's centre of gravity in the car frame (x forward from the car centre, y left,
/// z up from the rail top), m.
pub fn body_position(def: &FullCar, body: usize) -> [f64; 3] {
    let a = def.bogie.half_distance;
    let w = def.wheelset.half_wheelbase;
    match body {
        0 => [0.0, 0.0, def.body.height],
        1 => [a, 0.0, def.bogie.height],
        2 => [-a, 0.0, def.bogie.height],
        3 => [a + w, 0.0, def.wheelset.r0],
        4 => [a - w, 0.0, def.wheelset.r0],
        5 => [-a + w, 0.0, def.wheelset.r0],
        _ => [-a - w, 0.0, def.wheelset.r0],
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// A vertical spring between body `i` at offset `ri` and body `j` at offset `rj` (from their centres
/// of gravity), stiffness `kz`: its static preload gives the geometric stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalLink {
    /// Lower body.
    pub i: usize,
    /// Attachment on the lower body, m.
    pub ri: [f64; 3],
    /// Upper body.
    pub j: usize,
    /// Attachment on the upper body, m.
    pub rj: [f64; 3],
    /// Vertical stiffness, N/m.
    pub kz: f64,
}

/// The assembled constant matrices of a full car.
#[derive(Debug, Clone)]
pub struct CarMatrices {
    /// Diagonal of the mass matrix, kg or kg·m².
    pub mass: CarVector,
    /// Stiffness matrix, N/m etc.
    pub stiffness: CarMatrix,
    /// Damping matrix including the wheelset gyroscopic terms, N·s/m etc.
    pub damping: CarMatrix,
    /// The vertical springs (for the preload's geometric stiffness).
    pub vertical: Vec<VerticalLink>,
}

/// Assemble mass, stiffness and damping of a full car for running speed `speed` (m/s).
pub fn assemble(def: &FullCar, speed: f64) -> CarMatrices {
    let mut mass = CarVector::zeros();
    let mut k = CarMatrix::zeros();
    let mut c = CarMatrix::zeros();
    let mut vertical = Vec::new();
    let bodies = [
        (def.body.mass, def.body.ixx, def.body.iyy, def.body.izz),
        (def.bogie.mass, def.bogie.ixx, def.bogie.iyy, def.bogie.izz),
        (def.bogie.mass, def.bogie.ixx, def.bogie.iyy, def.bogie.izz),
        (def.wheelset.mass, def.wheelset.ixx, def.wheelset.iyy, def.wheelset.izz),
        (def.wheelset.mass, def.wheelset.ixx, def.wheelset.iyy, def.wheelset.izz),
        (def.wheelset.mass, def.wheelset.ixx, def.wheelset.iyy, def.wheelset.izz),
        (def.wheelset.mass, def.wheelset.ixx, def.wheelset.iyy, def.wheelset.izz),
    ];
    for (b, (m, ixx, iyy, izz)) in bodies.iter().enumerate() {
        for d in 0..3 {
            mass[6 * b + d] = *m;
        }
        mass[6 * b + 3] = *ixx;
        mass[6 * b + 4] = *iyy;
        mass[6 * b + 5] = *izz;
    }
    let p = &def.primary;
    let s = &def.secondary;
    for ws in 3..7 {
        let bogie = if ws < 5 { 1 } else { 2 };
        let cw = body_position(def, ws);
        let cb = body_position(def, bogie);
        for side in [1.0, -1.0] {
            let pt = [cw[0], side * p.half_spacing, p.height];
            add_link(&mut k, bogie, sub(pt, cb), ws, sub(pt, cw), [p.kx, p.ky, p.kz]);
            vertical.push(VerticalLink { i: ws, ri: sub(pt, cw), j: bogie, rj: sub(pt, cb), kz: p.kz });
            add_link(&mut c, bogie, sub(pt, cb), ws, sub(pt, cw), [p.cx, p.cy, p.cz]);
        }
        // Gyroscopic coupling of the spinning wheelset (spin V/R0 about +y).
        let g = def.wheelset.iyy * speed / def.wheelset.r0;
        c[(6 * ws + 3, 6 * ws + 5)] -= g;
        c[(6 * ws + 5, 6 * ws + 3)] += g;
    }
    let cc = body_position(def, CAR_BODY);
    for bogie in 1..3 {
        let cb = body_position(def, bogie);
        for side in [1.0, -1.0] {
            let pt = [cb[0], side * s.half_spacing, s.height];
            add_link(&mut k, CAR_BODY, sub(pt, cc), bogie, sub(pt, cb), [s.kx, s.ky, s.kz]);
            vertical.push(VerticalLink { i: bogie, ri: sub(pt, cb), j: CAR_BODY, rj: sub(pt, cc), kz: s.kz });
            add_link(&mut c, CAR_BODY, sub(pt, cc), bogie, sub(pt, cb), [s.cx, s.cy, s.cz]);
            if let Some(d) = &def.lateral_damper {
                let pt = [cb[0], side * d.half_spacing, d.height];
                add_link(&mut c, CAR_BODY, sub(pt, cc), bogie, sub(pt, cb), [0.0, d.c, 0.0]);
            }
            if let Some(d) = &def.yaw_damper {
                let pt = [cb[0], side * d.half_spacing, d.height];
                add_link(&mut c, CAR_BODY, sub(pt, cc), bogie, sub(pt, cb), [d.c, 0.0, 0.0]);
            }
        }
        if let Some(arb) = &def.anti_roll_bar {
            let (i, j) = (6 * CAR_BODY + 3, 6 * bogie + 3);
            k[(i, i)] += arb.stiffness;
            k[(j, j)] += arb.stiffness;
            k[(i, j)] -= arb.stiffness;
            k[(j, i)] -= arb.stiffness;
        }
    }
    CarMatrices {
        mass,
        stiffness: k,
        damping: c,
        vertical,
    }
}

/// Geometric stiffness of the vertical springs' preload at displacement `q` (the gravity "P-δ"
/// terms). A vertical spring carries the preload F between two bodies at one physical point; the pair
/// of forces is applied at the displaced midpoint `c = ½(w_i + w_j)` of the two attachment points
/// (`w = u + θ × r`), so the moment of F about each body's displaced centre of gravity changes with the
/// lateral and longitudinal displacement of that point: on the upper body `Mx = F·(c_y − u_y)`,
/// `My = −F·(c_x − u_x)`, with the opposite force on the lower body. The total moment of the weights
/// about any axis then balances the rail forces exactly to first order. Returned as a stiffness
/// (−∂M/∂q).
pub fn geometric_stiffness(m: &CarMatrices, q: &CarVector) -> CarMatrix {
    let mut kg = CarMatrix::zeros();
    let point_z = |b: usize, r: [f64; 3]| q[6 * b + 2] + q[6 * b + 3] * r[1] - q[6 * b + 4] * r[0];
    for l in &m.vertical {
        // Force of the spring on the upper body (up > 0 when compressed).
        let f = -l.kz * (point_z(l.j, l.rj) - point_z(l.i, l.ri));
        // ∂c/∂q for the x and y components of the midpoint.
        let bi = point_map(l.ri);
        let bj = point_map(l.rj);
        let mut dc = [[0.0; DOFS]; 2];
        for d in 0..2 {
            for a in 0..6 {
                dc[d][6 * l.i + a] += 0.5 * bi[d][a];
                dc[d][6 * l.j + a] += 0.5 * bj[d][a];
            }
        }
        for (body, force) in [(l.j, f), (l.i, -f)] {
            for c in 0..DOFS {
                let ex = if c == 6 * body { 1.0 } else { 0.0 };
                let ey = if c == 6 * body + 1 { 1.0 } else { 0.0 };
                // Mx = F (c_y − u_y), My = −F (c_x − u_x); stiffness = −∂M/∂q.
                kg[(6 * body + 3, c)] -= force * (dc[1][c] - ey);
                kg[(6 * body + 4, c)] += force * (dc[0][c] - ex);
            }
        }
    }
    kg
}

/// Displacements of the car body and bogies under gravity with the wheelsets held at their nominal
/// position (longitudinal DOFs fixed): the suspensions' static preload, a function of the definition
/// alone.
pub fn gravity_preload(m: &CarMatrices) -> CarVector {
    let free: Vec<usize> = (0..18).filter(|i| i % 6 != 0).collect();
    let n = free.len();
    let mut k = DMatrix::zeros(n, n);
    let mut f = DVector::zeros(n);
    for (a, &i) in free.iter().enumerate() {
        if i % 6 == 2 {
            f[a] = -m.mass[i] * GRAVITY;
        }
        for (b, &j) in free.iter().enumerate() {
            k[(a, b)] = m.stiffness[(i, j)];
        }
    }
    let mut q = CarVector::zeros();
    if let Some(x) = k.lu().solve(&f) {
        for (a, &i) in free.iter().enumerate() {
            q[i] = x[a];
        }
    }
    q
}

/// The constant part of the Newton iteration matrix of a dynamic step of size `h`,
/// `B = (1 + α)(K + a1·C) + a0·M`, condensed onto the wheelsets: the contact tangents act on the
/// wheelset DOF only, so with the bodies' block `B_bb` (its inverse kept) the iteration matrix
/// `B − T` is solved through its Schur complement `S = S0 − T`, `S0 = B_ww − B_wb·B_bb⁻¹·B_bw`, a
/// 24 × 24 matrix factorised at each tangent refresh (instead of the 42 × 42 matrix).
#[derive(Debug, Clone)]
struct StepMatrices {
    /// Step size, s.
    h: f64,
    /// HHT α.
    alpha: f64,
    /// `B_bb⁻¹`.
    bb_inv: SMatrix<f64, NB, NB>,
    /// `B_bb⁻¹·B_bw`.
    w: SMatrix<f64, NB, NW>,
    /// `B_wb`.
    bwb: SMatrix<f64, NW, NB>,
    /// `S0`.
    s0: SMatrix<f64, NW, NW>,
}

/// A factorised Schur complement `S0 − (1 + α)·T`.
type SchurLu = nalgebra::LU<f64, Const<NW>, Const<NW>>;

impl StepMatrices {
    fn new(m: &CarMatrices, hht: &Hht) -> Result<Self, CarStepError> {
        let (a0, a1, alpha) = (hht.a0(), hht.a1(), hht.alpha);
        let mut b: CarMatrix = (m.stiffness + m.damping * a1) * (1.0 + alpha);
        for i in 0..DOFS {
            b[(i, i)] += m.mass[i] * a0;
        }
        let bb_inv = b.fixed_view::<NB, NB>(0, 0).into_owned().try_inverse().ok_or(CarStepError::Singular("car bodies' block"))?;
        let w = bb_inv * b.fixed_view::<NB, NW>(0, NB);
        let bwb = b.fixed_view::<NW, NB>(NB, 0).into_owned();
        let s0 = b.fixed_view::<NW, NW>(NB, NB) - bwb * w;
        Ok(Self { h: hht.h, alpha, bb_inv, w, bwb, s0 })
    }

    /// Factorise the iteration matrix for the wheelsets' contact tangents `t`.
    fn factorise(&self, t: &[WheelsetTangent; 4]) -> SchurLu {
        let mut s = self.s0;
        for (w, tw) in t.iter().enumerate() {
            for a in 0..6 {
                for b in 0..6 {
                    s[(6 * w + a, 6 * w + b)] -= (1.0 + self.alpha) * tw[a][b];
                }
            }
        }
        s.lu()
    }

    /// Solve `(B − T)·x = r` with the factorisation of [`Self::factorise`]; `None` if it is singular.
    fn solve(&self, lu: &SchurLu, r: &CarVector) -> Option<CarVector> {
        let yb = self.bb_inv * r.fixed_rows::<NB>(0);
        let mut xw = r.fixed_rows::<NW>(NB) - self.bwb * yb;
        if !lu.solve_mut(&mut xw) {
            return None;
        }
        let xb = yb - self.w * xw;
        let mut x = CarVector::zeros();
        x.fixed_rows_mut::<NB>(0).copy_from(&xb);
        x.fixed_rows_mut::<NW>(NB).copy_from(&xw);
        Some(x)
    }
}

/// A car matrix's nonzero entries row by row (the suspensions couple each body with a few others
/// only), for products that skip the zeros: each row's sum takes the same nonzero terms in the same
/// order as the dense product, so the result is the same bit for bit (a skipped term is a zero).
#[derive(Debug, Clone)]
struct SparseRows {
    /// Where each row's entries start in `entries` (DOFS + 1 values).
    start: Vec<usize>,
    /// (column, value) of every nonzero entry, row by row.
    entries: Vec<(usize, f64)>,
}

impl SparseRows {
    fn new(m: &CarMatrix) -> Self {
        let mut start = vec![0];
        let mut entries = Vec::new();
        for i in 0..DOFS {
            entries.extend((0..DOFS).filter(|&j| m[(i, j)] != 0.0).map(|j| (j, m[(i, j)])));
            start.push(entries.len());
        }
        Self { start, entries }
    }

    /// `M·x`.
    fn mul(&self, x: &CarVector) -> CarVector {
        let mut y = CarVector::zeros();
        for (i, yi) in y.iter_mut().enumerate() {
            let row = &self.entries[self.start[i]..self.start[i + 1]];
            if let Some((&(j0, a0), rest)) = row.split_first() {
                let mut s = a0 * x[j0];
                for &(j, a) in rest {
                    s += a * x[j];
                }
                *yi = s;
            }
        }
        y
    }
}

/// The contact tangents a dynamic step iterates with: per wheelset `∂F/∂q + a1·∂F/∂v` for the step
/// size `h` (`a1 = γ/(β h)`), by finite differences at the iterate where they were last refreshed.
/// Part of the car's evolving state (a step starts from the tangents the previous step ended with).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ContactTangents {
    /// Step size they were made for, s.
    h: f64,
    /// One per wheelset.
    blocks: [WheelsetTangent; 4],
}

/// Attempts of one piece of a step (one sub-step: its end time and size) kept per car ([`Attempts`]).
const ATTEMPTS: usize = 4;

/// Attempts kept per car in all ([`Attempts`]): the pieces of a communication step repeated by a
/// coupling master, a step of 1 ms halved around a landing into up to 64 pieces plus the pieces the
/// event check undid; beyond it the oldest attempt goes (about 12 kB each, so at most 6 MB per car).
const ATTEMPT_LIMIT: usize = 512;

/// `a` and `b` hold the same values bit for bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Broyden's update of the wheelsets' contact tangents with the secant of a Newton iteration, from
/// iterate `q0` (contact results `f0`) to `q1` (`f1`): each wheelset's block changes by a rank-one
/// term so that it maps that wheelset's displacement to the change of its contact forces exactly,
/// and by the least (in the Frobenius norm) that does. The longitudinal displacement enters only
/// through the spin perturbation `v4 − v0/R0` (see [`FullCarSystem::contact_tangents`]), so the
/// update acts on the five columns y, z, roll, spin, yaw with the spin displacement `s4 − s0/R0`, and
/// the x column stays the spin column times `−1/R0`. A wheelset that moved by less than 1e-14 (m or
/// rad) keeps its block (its force change is then mostly round-off). Returns whether any block
/// changed.
fn secant_update(t: &mut ContactTangents, r0: f64, q0: &CarVector, q1: &CarVector, f0: &[WheelsetForces; 4], f1: &[WheelsetForces; 4]) -> bool {
    let mut changed = false;
    for w in 0..4 {
        let o = 6 * (3 + w);
        let d: [f64; 6] = std::array::from_fn(|j| q1[o + j] - q0[o + j]);
        // The displacement the five independent columns act on (index 0 unused).
        let s = [0.0, d[1], d[2], d[3], d[4] - d[0] / r0, d[5]];
        let ss: f64 = s.iter().map(|x| x * x).sum();
        if !(d.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 1e-14 && ss > 0.0) {
            continue;
        }
        let (a, b) = (&f0[w], &f1[w]);
        let y: [f64; 6] = std::array::from_fn(|k| if k < 3 { b.force[k] - a.force[k] } else { b.moment[k - 3] - a.moment[k - 3] });
        let block = &mut t.blocks[w];
        for (row, yk) in block.iter_mut().zip(y) {
            let ts: f64 = (1..6).map(|j| row[j] * s[j]).sum();
            let c = (yk - ts) / ss;
            for j in 1..6 {
                row[j] += c * s[j];
            }
            row[0] = -row[4] / r0;
        }
        changed = true;
    }
    changed
}

/// Two wheelset states hold the same values bit for bit.
fn same_state(a: &WheelsetState, b: &WheelsetState) -> bool {
    let values = |s: &WheelsetState| [s.speed, s.y, s.z, s.roll, s.yaw, s.vy, s.vz, s.roll_rate, s.yaw_rate, s.spin_perturbation];
    same_bits(&values(a), &values(b))
}

/// Two rails' states hold the same values bit for bit.
fn same_rails(a: &[RailInput; 2], b: &[RailInput; 2]) -> bool {
    let values = |r: &[RailInput; 2]| r.map(|r| [r.dy, r.dz, r.droll, r.vy, r.vz, r.wroll]);
    same_bits(values(a).as_flattened(), values(b).as_flattened())
}

/// Where a warm-started step starts ([`Attempts`]): the earlier attempt's end moved by the difference
/// of the predictors (`end`; its velocities and contact results are the earlier end's), the earlier
/// end's displacements, and the rails it was reached on (the contact results are reused for a
/// wheelset whose state and rails are unchanged).
struct WarmStart {
    end: FullCarSnapshot,
    q_reached: CarVector,
    rails: [[RailInput; 2]; 4],
}

/// Everything a dynamic step of a car is a function of: step size and scheme, Newton settings, the
/// state it starts from (q, v, a, g and the contact tangents) and what it is asked to reach (the
/// rails at the end of the step and the loads other than contact); and which piece of the run it is
/// (the time it ends at, with the step size), which the result does not depend on but which names
/// the same sub-step of a repeated communication step.
#[derive(Debug, Clone)]
struct AttemptKey {
    time: f64,
    hht: [f64; 2],
    newton: NewtonSettings,
    start: [CarVector; 4],
    tangent: Option<ContactTangents>,
    rails: [[RailInput; 2]; 4],
    fext: CarVector,
}

impl AttemptKey {
    fn new(car: &FullCarSystem, hht: &Hht, newton: &NewtonSettings, rails: &[[RailInput; 2]; 4], loads: &CarLoads, time: f64) -> Self {
        Self { time, hht: [hht.h, hht.alpha], newton: *newton, start: [car.q, car.v, car.a, car.g], tangent: car.tangent, rails: *rails, fext: car.external(loads) }
    }

    /// The same piece of the run: the same end time, step size, scheme and Newton settings.
    fn same_piece(&self, o: &Self) -> bool {
        self.time.to_bits() == o.time.to_bits() && same_bits(&self.hht, &o.hht) && self.newton == o.newton
    }

    /// The constant-acceleration predictor of the step from this key's start.
    fn predictor(&self) -> CarVector {
        let h = self.hht[0];
        let [q, v, a, _] = &self.start;
        q + v * h + a * (0.5 * h * h)
    }

    /// The same start state, step and settings, bit for bit.
    fn same_start(&self, o: &Self) -> bool {
        let tangents = match (&self.tangent, &o.tangent) {
            (None, None) => true,
            (Some(a), Some(b)) => a.h.to_bits() == b.h.to_bits() && same_bits(a.blocks.as_flattened().as_flattened(), b.blocks.as_flattened().as_flattened()),
            _ => false,
        };
        same_bits(&self.hht, &o.hht)
            && self.newton == o.newton
            && tangents
            && self.start.iter().zip(&o.start).all(|(a, b)| same_bits(a.as_slice(), b.as_slice()))
    }

    fn rail_values(&self) -> [f64; 48] {
        let mut out = [0.0; 48];
        for (o, r) in out.chunks_exact_mut(6).zip(self.rails.iter().flatten()) {
            o.copy_from_slice(&[r.dy, r.dz, r.droll, r.vy, r.vz, r.wroll]);
        }
        out
    }

    /// The same rails and loads, bit for bit (and equal as values, which covers every field of
    /// [`RailInput`]).
    fn same_inputs(&self, o: &Self) -> bool {
        self.rails == o.rails && same_bits(&self.rail_values(), &o.rail_values()) && same_bits(self.fext.as_slice(), o.fext.as_slice())
    }

    /// How far apart two keys of the same piece are: the largest difference of a rail displacement or
    /// of a start displacement (m; rotations, and velocities times the step, as displacements), a
    /// ranking only.
    fn distance(&self, o: &Self) -> f64 {
        let h = self.hht[0];
        let scale = [1.0, 1.0, 1.0, h, h, h];
        let rails: f64 = self.rail_values().iter().zip(o.rail_values()).enumerate().fold(0.0, |m, (i, (a, b))| m.max((a - b).abs() * scale[i % 6]));
        let start = (self.start[0] - o.start[0]).amax().max((self.start[1] - o.start[1]).amax() * h);
        rails.max(start)
    }
}

/// A step a car took: what it was a function of, where it ended, and whether it stalled.
#[derive(Debug, Clone)]
struct Attempt {
    key: AttemptKey,
    end: FullCarSnapshot,
    stalled: bool,
}

/// The steps a car took during the current communication step, piece by piece (at most [`ATTEMPTS`]
/// per piece and [`ATTEMPT_LIMIT`] in all, the newest last): a cache that changes no result beyond
/// the Newton tolerance. A coupling master that repeats a communication step (restoring the state it
/// saved and stepping again to corrected rail inputs) makes the car take the same pieces again (the
/// sub-steps, halved around contact events, see `vehicle::train::substep`): a piece with the same
/// start state and bit-identical inputs is answered with the attempt's end exactly (so a restored
/// state still repeats a step bit for bit), and one with another start or other inputs starts its
/// Newton iterations where the earlier attempt of the same piece nearest to it ended (moved by the
/// difference of the two starts' predictors), with the tangents it ended with, instead of at the
/// predictor. The converged result meets the same convergence test as from the predictor; only the
/// iterations to get there are fewer, and a warm start that does not converge is taken again from
/// the predictor. The train forgets the attempts of earlier communication steps
/// ([`FullCarSystem::forget_attempts_until`]).
#[derive(Debug, Clone, Default)]
struct Attempts {
    list: Vec<Box<Attempt>>,
}

impl Attempts {
    /// The attempt to start from for `key` and whether it is the same step: the newest of the same
    /// piece with the same start and inputs, else the nearest of the same piece ([`AttemptKey::distance`]).
    fn find(&self, key: &AttemptKey) -> Option<(usize, bool)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, a) in self.list.iter().enumerate().rev() {
            if !a.key.same_piece(key) {
                continue;
            }
            if a.key.same_start(key) && a.key.same_inputs(key) {
                return Some((i, true));
            }
            let d = a.key.distance(key);
            if best.is_none_or(|b| d < b.1) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| (i, false))
    }

    fn take(&mut self, i: usize) -> Box<Attempt> {
        self.list.remove(i)
    }

    fn get(&self, i: usize) -> &Attempt {
        &self.list[i]
    }

    fn push(&mut self, a: Box<Attempt>) {
        let mut same = self.list.iter().enumerate().filter(|(_, b)| b.key.same_piece(&a.key)).map(|(i, _)| i);
        if let Some(oldest) = same.next() {
            if 1 + same.count() >= ATTEMPTS {
                self.list.remove(oldest);
            }
        }
        if self.list.len() >= ATTEMPT_LIMIT {
            self.list.remove(0);
        }
        self.list.push(a);
    }
}

/// Work counters of a car (diagnostics: they do not influence any result).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CarCounters {
    /// Dynamic steps taken.
    pub steps: usize,
    /// Newton iterations of those steps.
    pub iterations: usize,
    /// Contact-tangent refreshes (each 5 contact evaluations per wheelset and one factorisation).
    pub refreshes: usize,
    /// Contact evaluations of one wheelset (both wheels), tangents included.
    pub evaluations: usize,
    /// Steps answered from an earlier attempt from the same start with the same inputs.
    pub repeats: usize,
    /// Steps whose iterations started where an earlier attempt of the same piece ended.
    pub warm_starts: usize,
    /// Newton iterations of the warm-started steps (included in `iterations`).
    pub warm_iterations: usize,
    /// Warm-started steps that did not converge and were taken again from the predictor.
    pub warm_failures: usize,
}

/// What a dynamic step changes, as it was before the last step ([`FullCarSystem::undo_step`]).
#[derive(Debug, Clone)]
struct StepStart {
    q: CarVector,
    v: CarVector,
    a: CarVector,
    g: CarVector,
    contact: [WheelsetForces; 4],
    tangent: Option<ContactTangents>,
    stalled_steps: usize,
}

/// State and model of one full car.
#[derive(Debug, Clone)]
pub struct FullCarSystem {
    /// The definition.
    pub def: FullCar,
    /// Aerodynamics, if the car has them.
    pub aero: Option<CarAero>,
    /// Constant matrices; the stiffness includes the geometric stiffness of the gravity preload.
    pub matrices: CarMatrices,
    /// Displacements, m / rad (absolute from the unloaded nominal geometry, so the static sag is in).
    pub q: CarVector,
    /// Velocities.
    pub v: CarVector,
    /// Accelerations.
    pub a: CarVector,
    /// `g = K q + C v − F` at the current time (HHT needs it for the next step).
    pub g: CarVector,
    /// Contact results at the current time.
    pub contact: [WheelsetForces; 4],
    speed: f64,
    /// The constant part of the iteration matrix for the last step size (a function of the definition
    /// and the step size alone).
    step_matrices: Option<Box<StepMatrices>>,
    /// Steps accepted at a contact-point jump (see [`NewtonSettings::stall_tolerance`]).
    pub stalled_steps: usize,
    /// Work done so far (diagnostics).
    pub counters: CarCounters,
    /// Contact tangents the next step starts from (part of the state, see [`FullCarState`]).
    tangent: Option<ContactTangents>,
    /// The factorisation of the iteration matrix for `tangent`, kept with a copy of the tangents it was
    /// made of and used only while they are bit-identical to the state's (a pure function of the
    /// state: a cache, not state).
    factorised: Option<(ContactTangents, Box<SchurLu>)>,
    /// The last steps taken (a cache of step results by start state and inputs, not state).
    attempts: Attempts,
    /// Whether [`Self::step`] uses `attempts` (default on; [`Self::set_step_reuse`]).
    reuse: bool,
    /// The state before the last step, for [`Self::undo_step`] (not state: it is not saved).
    undo: Option<Box<StepStart>>,
    /// `matrices.stiffness` and `matrices.damping` without their zeros, for the dynamic steps'
    /// residuals (made when the car is built, like `step_matrices` from the same matrices).
    sparse: (SparseRows, SparseRows),
}

impl FullCarSystem {
    /// A car at rest in the nominal (unloaded) geometry; call [`Self::static_equilibrium`] next.
    pub fn new(def: &FullCar, speed: f64, aero: Option<CarAero>) -> Self {
        let mut matrices = assemble(def, speed);
        let preload = gravity_preload(&matrices);
        matrices.stiffness += geometric_stiffness(&matrices, &preload);
        Self {
            def: def.clone(),
            aero,
            q: CarVector::zeros(),
            v: CarVector::zeros(),
            a: CarVector::zeros(),
            g: CarVector::zeros(),
            contact: [WheelsetForces::default(); 4],
            speed,
            step_matrices: None,
            stalled_steps: 0,
            counters: CarCounters::default(),
            tangent: None,
            factorised: None,
            attempts: Attempts::default(),
            reuse: true,
            undo: None,
            sparse: (SparseRows::new(&matrices.stiffness), SparseRows::new(&matrices.damping)),
            matrices,
        }
    }

    /// Turn the reuse of earlier attempts of a step from the same start (see [`Attempts`]) on or off;
    /// off, every step iterates from the predictor (the cache is emptied).
    pub fn set_step_reuse(&mut self, on: bool) {
        self.reuse = on;
        self.attempts.list.clear();
    }

    /// Forget the attempts of the pieces that end at or before `t0` (s): a train starting a
    /// communication step at `t0` will not take them again (see [`Attempts`]).
    pub fn forget_attempts_until(&mut self, t0: f64) {
        self.attempts.list.retain(|a| a.key.time > t0 + 1e-9 * a.key.hht[0]);
    }

    /// Put back what the last [`Self::step`] changed (displacements, velocities, accelerations, `g`,
    /// contact results, tangents, stalled-step count), exactly as before it; the factorisation kept
    /// stays (it is used only for the tangents it was made of). Without a step since the last undo,
    /// nothing changes and `false` is returned.
    pub fn undo_step(&mut self) -> bool {
        let Some(s) = self.undo.take() else { return false };
        (self.q, self.v, self.a, self.g, self.contact, self.tangent, self.stalled_steps) = (s.q, s.v, s.a, s.g, s.contact, s.tangent, s.stalled_steps);
        true
    }

    /// Total weight of the car, N.
    pub fn weight(&self) -> f64 {
        self.def.total_mass() * GRAVITY
    }

    /// External loads other than contact.
    pub fn external(&self, loads: &CarLoads) -> CarVector {
        let mut f = CarVector::zeros();
        for b in 0..BODIES {
            let m = self.matrices.mass[6 * b];
            f[6 * b + 1] -= m * loads.ground.ay;
            f[6 * b + 2] -= m * (GRAVITY + loads.ground.az);
        }
        // Wind acts on the car body; the table's moment is about the track centre at rail level.
        let h = self.def.body.height;
        f[1] += loads.wind.fy;
        f[2] += loads.wind.fz;
        f[3] += loads.wind.mx + h * loads.wind.fy;
        f
    }

    /// Contact state of wheelset `w` (0..4) from DOF vectors.
    pub fn wheelset_state(&self, q: &CarVector, v: &CarVector, w: usize) -> WheelsetState {
        let o = 6 * (3 + w);
        WheelsetState {
            speed: self.speed,
            y: q[o + 1],
            z: q[o + 2],
            roll: q[o + 3],
            yaw: q[o + 5],
            vy: v[o + 1],
            vz: v[o + 2],
            roll_rate: v[o + 3],
            yaw_rate: v[o + 5],
            spin_perturbation: v[o + 4] - v[o] / self.def.wheelset.r0,
        }
    }

    /// The contact law at one wheelset state (counted).
    fn evaluate(&self, law: &dyn ContactLaw, st: &WheelsetState, rails: &[RailInput; 2], w: usize, count: &mut usize) -> Result<WheelsetForces, CarStepError> {
        *count += 1;
        law.evaluate(st, rails).map_err(|e| CarStepError::Contact { wheelset: w, message: e.0 })
    }

    fn contact_all(
        &self,
        law: &dyn ContactLaw,
        q: &CarVector,
        v: &CarVector,
        rails: &[[RailInput; 2]; 4],
        count: &mut usize,
    ) -> Result<[WheelsetForces; 4], CarStepError> {
        let mut out = [WheelsetForces::default(); 4];
        for w in 0..4 {
            out[w] = self.evaluate(law, &self.wheelset_state(q, v, w), &rails[w], w, count)?;
        }
        Ok(out)
    }

    /// [`Self::contact_all`] at the start of a warm-started step: a wheelset whose state and rails
    /// are bit for bit those of the earlier attempt's end (its rails unchanged, the start the same)
    /// takes that end's contact results, which the contact law, a pure function of them, would
    /// return again; the others are evaluated.
    fn contact_known(
        &self,
        law: &dyn ContactLaw,
        q: &CarVector,
        v: &CarVector,
        rails: &[[RailInput; 2]; 4],
        warm: &WarmStart,
        count: &mut usize,
    ) -> Result<[WheelsetForces; 4], CarStepError> {
        let mut out = [WheelsetForces::default(); 4];
        for w in 0..4 {
            let st = self.wheelset_state(q, v, w);
            let known = self.wheelset_state(&warm.q_reached, &warm.end.v, w);
            out[w] = if same_state(&st, &known) && same_rails(&rails[w], &warm.rails[w]) {
                warm.end.contact[w]
            } else {
                self.evaluate(law, &st, &rails[w], w, count)?
            };
        }
        Ok(out)
    }

    fn contact_vector(forces: &[WheelsetForces; 4]) -> CarVector {
        let mut f = CarVector::zeros();
        for (w, c) in forces.iter().enumerate() {
            let o = 6 * (3 + w);
            for d in 0..3 {
                f[o + d] = c.force[d];
                f[o + 3 + d] = c.moment[d];
            }
        }
        f
    }

    /// Finite-difference tangent of the contact generalized forces of wheelset `w`: column j is the
    /// change for `δq_j = ε` together with `δv_j = vel_factor·ε`.
    #[allow(clippy::too_many_arguments)]
    fn contact_tangent(
        &self,
        law: &dyn ContactLaw,
        q: &CarVector,
        v: &CarVector,
        rails: &[RailInput; 2],
        w: usize,
        base: &WheelsetForces,
        vel_factor: f64,
        dofs: &[usize],
        count: &mut usize,
    ) -> Result<WheelsetTangent, CarStepError> {
        let eps = 1e-8;
        let o = 6 * (3 + w);
        let mut jac = [[0.0; 6]; 6];
        let (mut qp, mut vp) = (*q, *v);
        for &j in dofs {
            qp[o + j] += eps;
            vp[o + j] += vel_factor * eps;
            let f = self.evaluate(law, &self.wheelset_state(&qp, &vp, w), rails, w, count)?;
            qp[o + j] = q[o + j];
            vp[o + j] = v[o + j];
            for d in 0..3 {
                jac[d][j] = (f.force[d] - base.force[d]) / eps;
                jac[3 + d][j] = (f.moment[d] - base.moment[d]) / eps;
            }
        }
        Ok(jac)
    }

    /// Static equilibrium under gravity (and the given loads) on the given rails: solves
    /// `K q = F(q)` for every DOF except the longitudinal ones and the wheelset pitch (no static
    /// load acts on them; the spin angle is cyclic). Sets q, v = 0, a = 0, g and the contact; the next
    /// step starts with fresh contact tangents.
    pub fn static_equilibrium(
        &mut self,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        loads: &CarLoads,
    ) -> Result<(), CarStepError> {
        self.static_pass(law, rails, loads)?;
        self.tangent = None;
        Ok(())
    }

    fn static_pass(
        &mut self,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        loads: &CarLoads,
    ) -> Result<(), CarStepError> {
        // Unknowns: every DOF except the car body's longitudinal position (the train's free
        // longitudinal mode) and the wheelsets' spin angles (cyclic), which are replaced by the
        // wheelsets' steady spin perturbations Δω (rows: their spin-moment balance).
        // A longitudinal DOF without longitudinal stiffness (a free wheelset) is indeterminate too.
        let free: Vec<usize> = (0..DOFS)
            .filter(|&i| i != 0 && !(i % 6 == 0 && self.matrices.stiffness[(i, i)] == 0.0))
            .collect();
        let is_spin = |i: usize| i >= 18 && i % 6 == 4;
        let fext = self.external(loads);
        // Bodies start from their sag on wheelsets held at the nominal height.
        let mut q = gravity_preload(&self.matrices);
        let mut v = CarVector::zeros();
        let mut count = 0;
        // Start from each wheelset pressed by a quarter of the car's weight (bisection on its height)
        // so that the contact tangent is not zero at the first iteration.
        let share = self.weight() / 4.0;
        for w in 0..4 {
            let o = 6 * (3 + w);
            q[o + 1] = 0.5 * (rails[w][0].dy + rails[w][1].dy);
            // Roll with the cross-level so that both wheels touch.
            q[o + 3] = (rails[w][0].dz - rails[w][1].dz) / (2.0 * self.def.wheelset.contact_half_distance);
            let avg = 0.5 * (rails[w][0].dz + rails[w][1].dz);
            let (mut lo, mut hi) = (avg - 2e-3, avg + 2e-3);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                q[o + 2] = mid;
                let f = law
                    .evaluate(&self.wheelset_state(&q, &v, w), &rails[w])
                    .map(|f| f.force[2])
                    .unwrap_or(f64::INFINITY);
                if f > share {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            q[o + 2] = 0.5 * (lo + hi);
        }
        // ... and move with the mean wheelset height.
        let lift = (0..4).map(|w| q[6 * (3 + w) + 2]).sum::<f64>() / 4.0;
        for b in 0..3 {
            q[6 * b + 2] += lift;
        }
        let mut forces = self.contact_all(law, &q, &v, rails, &mut count)?;
        let mut last = f64::INFINITY;
        for _iter in 0..100 {
            let fc = Self::contact_vector(&forces);
            let r = &self.matrices.stiffness * &q + &self.matrices.damping * &v - &fext - &fc;
            let mut jac = self.matrices.stiffness;
            for w in 0..4 {
                let o = 6 * (3 + w);
                let t = self.contact_tangent(law, &q, &v, &rails[w], w, &forces[w], 0.0, &[1, 2, 3, 5], &mut count)?;
                // Column of the spin perturbation: a pure velocity perturbation of DOF 4.
                let ts = self.contact_tangent(law, &q, &v, &rails[w], w, &forces[w], 1.0, &[4], &mut count)?;
                for a in 0..6 {
                    for b in 0..6 {
                        jac[(o + a, o + b)] -= if b == 4 { ts[a][b] } else { t[a][b] };
                    }
                }
            }
            let n = free.len();
            let mut jr = DMatrix::zeros(n, n);
            let mut rr = DVector::zeros(n);
            for (a, &i) in free.iter().enumerate() {
                rr[a] = -r[i];
                for (b, &j) in free.iter().enumerate() {
                    jr[(a, b)] = jac[(i, j)];
                }
            }
            let dx = jr.lu().solve(&rr).ok_or(CarStepError::Singular("static equilibrium"))?;
            // Limit the wheelsets' pose increments so that an early iterate cannot leave the contact
            // region (the linear bodies take their full step), and backtrack on the residual norm
            // (the contact law is only piecewise smooth).
            let big = dx.amax();
            let rnorm = rr.norm();
            let mut lambda = 1.0;
            let (q_old, v_old) = (q, v);
            loop {
                q.copy_from(&q_old);
                v.copy_from(&v_old);
                for (a, &i) in free.iter().enumerate() {
                    let d = lambda * dx[a];
                    if is_spin(i) {
                        v[i] += d;
                    } else if i >= 18 && i % 6 != 0 {
                        q[i] += d.clamp(-5e-4, 5e-4);
                    } else {
                        q[i] += d;
                    }
                }
                let trial = self.contact_all(law, &q, &v, rails, &mut count);
                let ok = match &trial {
                    Ok(f) => {
                        let fc = Self::contact_vector(f);
                        let r1 = &self.matrices.stiffness * &q + &self.matrices.damping * &v - &fext - &fc;
                        let n1 = free.iter().map(|&i| r1[i] * r1[i]).sum::<f64>().sqrt();
                        n1 <= rnorm
                    }
                    Err(_) => false,
                };
                if ok || lambda < 1e-3 {
                    forces = trial?;
                    break;
                }
                lambda *= 0.5;
            }
            // Convergence is judged on the full Newton step, not on a backtracked one.
            let _ = lambda;
            // Convergence on the displacements (spin perturbations are rates: scale by R0/V).
            let disp = free
                .iter()
                .enumerate()
                .fold(0.0f64, |m, (a, &i)| {
                    let d = if is_spin(i) { dx[a] * self.def.wheelset.r0 / self.speed.max(1.0) } else { dx[a] };
                    m.max(d.abs())
                });
            let _ = big;
            last = disp;
            if disp < 1e-11 {
                break;
            }
        }
        if !(last < 1e-8) {
            return Err(CarStepError::NotConverged {
                iterations: 100,
                increment: last,
                wheelset: 4,
            });
        }
        let fc = Self::contact_vector(&forces);
        // The residual left by the tolerance (and any unbalanced longitudinal load on the car body)
        // starts the motion consistently: a = −g/M. The wheelsets keep their steady spin rates.
        self.g = &self.matrices.stiffness * &q + &self.matrices.damping * &v - &fext - &fc;
        self.a = -self.g.component_div(&self.matrices.mass);
        self.counters.evaluations += count;
        self.q = q;
        self.v = v;
        self.contact = forces;
        Ok(())
    }

    /// One HHT-α step of size `hht.h` to the given end-of-step rail states and loads; `time` is the
    /// time the step ends at, s, which names the piece of the run for the reuse of earlier attempts
    /// (see [`Attempts`]; the result does not depend on it). [`Self::undo_step`] puts back the state
    /// before it.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        hht: &Hht,
        newton: &NewtonSettings,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        loads: &CarLoads,
        time: f64,
    ) -> Result<(), CarStepError> {
        let sm = match self.step_matrices.take() {
            Some(s) if s.h == hht.h && s.alpha == hht.alpha => s,
            _ => Box::new(StepMatrices::new(&self.matrices, hht)?),
        };
        let start = StepStart { q: self.q, v: self.v, a: self.a, g: self.g, contact: self.contact, tangent: self.tangent, stalled_steps: self.stalled_steps };
        let result = self.step_from(&sm, hht, newton, law, rails, loads, time);
        self.step_matrices = Some(sm);
        // A failed step leaves the state as it was; a successful one can be undone.
        match &mut self.undo {
            Some(u) => **u = start,
            None => self.undo = Some(Box::new(start)),
        }
        result
    }

    /// [`Self::step`] with its constant matrices: an exact repeat or a warm start from an earlier
    /// attempt of the same piece (see [`Attempts`]), else from the predictor.
    #[allow(clippy::too_many_arguments)]
    fn step_from(
        &mut self,
        sm: &StepMatrices,
        hht: &Hht,
        newton: &NewtonSettings,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        loads: &CarLoads,
        time: f64,
    ) -> Result<(), CarStepError> {
        if !self.reuse {
            return self.step_with(sm, hht, newton, law, rails, loads, None);
        }
        let key = AttemptKey::new(self, hht, newton, rails, loads, time);
        let found = self.attempts.find(&key);
        if let Some((i, true)) = found {
            // The same step again (same start, same inputs): its end, exactly.
            let a = self.attempts.take(i);
            self.restore_snapshot(&a.end);
            self.counters.steps += 1;
            self.counters.repeats += 1;
            self.stalled_steps += a.stalled as usize;
            self.attempts.push(a);
            return Ok(());
        }
        // Another start or other inputs: the nearest attempt's end, moved by the difference of the
        // predictors (zero from the same start). Tried and dropped: moving the wheelsets with their
        // rails as well (799 instead of 427 iterations in tests/train_repeat.rs), and a multi-secant
        // fit of the end over all attempts of the piece (97 874 instead of 96 068 iterations on the
        // 4-car Alverca crossing, 2 s): the iterations fall only with the logarithm of the start's
        // error, and the last few are needed from any start.
        let guess = found.map(|(i, _)| {
            let a = self.attempts.get(i);
            let mut end = a.end.clone();
            end.q += key.predictor() - a.key.predictor();
            WarmStart { end, q_reached: a.end.q, rails: a.key.rails }
        });
        let stalled = self.stalled_steps;
        let iterations = self.counters.iterations;
        let mut result = self.step_with(sm, hht, newton, law, rails, loads, guess.as_ref());
        if guess.is_some() {
            self.counters.warm_iterations += self.counters.iterations - iterations;
            if result.is_err() {
                self.counters.warm_failures += 1;
                self.stalled_steps = stalled;
                result = self.step_with(sm, hht, newton, law, rails, loads, None);
            }
        }
        if result.is_ok() {
            let a = Box::new(Attempt { key, end: self.snapshot(), stalled: self.stalled_steps > stalled });
            self.attempts.push(a);
        }
        result
    }

    /// [`Self::step`] with the constant part of its iteration matrix.
    // long: one Newton loop (predictor, modified-Newton tangent policy, backtracking, convergence and
    // stall checks) whose state is shared by every part; split, it would pass a dozen values around.
    #[allow(clippy::too_many_arguments)]
    fn step_with(
        &mut self,
        sm: &StepMatrices,
        hht: &Hht,
        newton: &NewtonSettings,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        loads: &CarLoads,
        guess: Option<&WarmStart>,
    ) -> Result<(), CarStepError> {
        let alpha = hht.alpha;
        let m = &self.matrices;
        let fext = self.external(loads);
        let (q0, v0, acc0) = (self.q, self.v, self.a);
        let mut count = 0;
        // Predictor: constant acceleration, or where an earlier attempt of this step from the same start
        // (other rail inputs) ended, with the tangents it ended with (see [`Attempts`]).
        let mut q = match guess {
            Some(g) => g.end.q,
            None => q0 + v0 * hht.h + acc0 * (0.5 * hht.h * hht.h),
        };
        let (start_tangent, start_lu) = match guess {
            Some(g) => {
                self.counters.warm_starts += 1;
                (g.end.tangent, g.end.factorised.clone())
            }
            None => (self.tangent, self.factorised.take()),
        };
        let kin = |q: &CarVector| {
            let mut acc = CarVector::zeros();
            let mut vel = CarVector::zeros();
            for i in 0..DOFS {
                let (ai, vi) = hht.kinematics(q0[i], v0[i], acc0[i], q[i]);
                acc[i] = ai;
                vel[i] = vi;
            }
            (acc, vel)
        };
        let (mut acc, mut vel) = kin(&q);
        let mut forces = match guess {
            Some(g) => self.contact_known(law, &q, &vel, rails, g, &mut count)?,
            None => self.contact_all(law, &q, &vel, rails, &mut count)?,
        };
        // The tangents the previous step ended with (same h) start the iterations, with their
        // factorisation if it is at hand.
        let mut tangent = start_tangent.filter(|t| t.h == hht.h);
        let mut lu = match (start_lu, &tangent) {
            (Some((t, f)), Some(s)) if t == *s => Some(f),
            (_, Some(s)) => Some(Box::new(sm.factorise(&s.blocks))),
            _ => None,
        };
        let mut last = f64::INFINITY;
        let mut worst = 4;
        let mut converged = false;
        let (stiffness, damping) = (&self.sparse.0, &self.sparse.1);
        let residual = |q: &CarVector, acc: &CarVector, vel: &CarVector, forces: &[WheelsetForces; 4]| {
            let g1 = stiffness.mul(q) + damping.mul(vel) - fext - Self::contact_vector(forces);
            -(acc.component_mul(&m.mass) + g1 * (1.0 + alpha) - self.g * alpha)
        };
        let mut r = residual(&q, &acc, &vel, &forces);
        let mut rnorm = r.norm();
        // Modified Newton: the tangents are refreshed (at the current iterate) when there are none, when
        // an iteration contracted the increment by less than `contraction`, or after `refresh`
        // iterations with the same tangents.
        let mut due = false;
        let mut with_tangent = 0;
        let mut previous = f64::INFINITY;
        let mut iterations = 0;
        let mut refreshes = 0;
        let mut pending: Option<CarVector> = None;
        let tolerance = newton.tolerance * (hht.h / newton.reference_step).min(1.0).powi(2);
        for _ in 0..newton.max_iterations {
            iterations += 1;
            let refreshed = lu.is_none() || due;
            if refreshed {
                let blocks = self.contact_tangents(law, &q, &vel, rails, &forces, hht.a1(), &mut count)?;
                let t = ContactTangents { h: hht.h, blocks };
                lu = Some(Box::new(sm.factorise(&t.blocks)));
                tangent = Some(t);
                refreshes += 1;
                with_tangent = 0;
            }
            let dq = match pending.take() {
                Some(d) if !refreshed => d,
                _ => sm.solve(lu.as_ref().expect("set above"), &r).ok_or(CarStepError::Singular("dynamic step"))?,
            };
            // Backtracking on the residual norm (contact forces are only piecewise smooth: a full
            // step can jump between tread and flange branches and cycle).
            let (lambda, qt, at, vt, ft, rt) = self.backtrack(law, rails, &q, &dq, rnorm, &kin, &residual, &mut count)?;
            // Broyden: the tangents learn the secant of this iteration (refactorised), so that kept
            // tangents keep contracting the iterations fast along the run.
            if let Some(t) = tangent.as_mut() {
                if secant_update(t, self.def.wheelset.r0, &q, &qt, &forces, &ft) {
                    lu = Some(Box::new(sm.factorise(&t.blocks)));
                }
            }
            (q, acc, vel, forces, r) = (qt, at, vt, ft, rt);
            rnorm = r.norm();
            let imax = dq.iamax();
            let increment = dq[imax].abs();
            last = increment * lambda;
            worst = if imax >= NB { (imax - NB) / 6 } else { 4 };
            // Converged when the increment the iteration matrix gives for the new residual (the error
            // left) is below the tolerance in every DOF. (The criterion used to ask besides that the
            // increment just made be below the tolerance and the error left below 1e-3 of it: a
            // convergence to 1e-14 m, 1e-5 N of wheel load, for 1.6 times the iterations.)
            let next = sm.solve(lu.as_ref().expect("set above"), &r).ok_or(CarStepError::Singular("dynamic step"))?;
            if next.amax() < tolerance {
                converged = true;
                break;
            }
            pending = Some(next);
            with_tangent += 1;
            due = increment > newton.contraction * previous || with_tangent >= newton.refresh.max(1);
            previous = increment;
        }
        self.counters.steps += 1;
        self.counters.iterations += iterations;
        self.counters.refreshes += refreshes;
        self.counters.evaluations += count;
        if !converged {
            // A profile pair whose contact point jumps (S1002/UIC60 1:40 at |y| ≈ 0.27 mm: 5 mm on the
            // rail head, 0.27 mm of rolling-radius difference) has no exact solution when the wheelset
            // sits on the jump: the residual stalls at the force step. Accept the iterate if the last
            // increments are below `stall_tolerance` (the motion is resolved; the force is one of the
            // two branch values), and count it.
            if last < newton.stall_tolerance {
                self.stalled_steps += 1;
            } else {
                return Err(CarStepError::NotConverged { iterations: newton.max_iterations, increment: last, wheelset: worst });
            }
        }
        if !(q.iter().all(|x| x.is_finite()) && vel.iter().all(|x| x.is_finite())) {
            return Err(CarStepError::NotConverged { iterations: newton.max_iterations, increment: f64::NAN, wheelset: worst });
        }
        let fc = Self::contact_vector(&forces);
        self.g = self.sparse.0.mul(&q) + self.sparse.1.mul(&vel) - fext - fc;
        self.tangent = tangent;
        self.factorised = tangent.zip(lu);
        self.q = q;
        self.v = vel;
        self.a = acc;
        self.contact = forces;
        Ok(())
    }

    /// The contact tangents of a dynamic step (`∂F/∂q + a1·∂F/∂v` of every wheelset) at an iterate.
    #[allow(clippy::too_many_arguments)]
    fn contact_tangents(
        &self,
        law: &dyn ContactLaw,
        q: &CarVector,
        vel: &CarVector,
        rails: &[[RailInput; 2]; 4],
        forces: &[WheelsetForces; 4],
        a1: f64,
        count: &mut usize,
    ) -> Result<[WheelsetTangent; 4], CarStepError> {
        let mut out = [[[0.0; 6]; 6]; 4];
        for (w, t) in out.iter_mut().enumerate() {
            *t = self.contact_tangent(law, q, vel, &rails[w], w, &forces[w], a1, &[1, 2, 3, 4, 5], count)?;
            // x enters only through the spin perturbation v4 − v0/R0: its column is the spin
            // column times −1/R0.
            let r0 = self.def.wheelset.r0;
            for row in t.iter_mut() {
                row[0] = -row[4] / r0;
            }
        }
        Ok(out)
    }

    /// Backtracking along the Newton increment `dq` from `q`: halve the step until the residual norm
    /// does not grow beyond `rnorm` (at most to 1/16), or, for a trial the contact law refuses (an
    /// unphysical penetration of an overshooting iterate), until 1/64. Returns the step factor and
    /// the trial's displacements, accelerations, velocities, contact forces and residual.
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn backtrack(
        &self,
        law: &dyn ContactLaw,
        rails: &[[RailInput; 2]; 4],
        q: &CarVector,
        dq: &CarVector,
        rnorm: f64,
        kin: &dyn Fn(&CarVector) -> (CarVector, CarVector),
        residual: &dyn Fn(&CarVector, &CarVector, &CarVector, &[WheelsetForces; 4]) -> CarVector,
        count: &mut usize,
    ) -> Result<(f64, CarVector, CarVector, CarVector, [WheelsetForces; 4], CarVector), CarStepError> {
        let mut lambda = 1.0;
        loop {
            let qt = q + dq * lambda;
            let (at, vt) = kin(&qt);
            match self.contact_all(law, &qt, &vt, rails, count) {
                Ok(ft) => {
                    let rt = residual(&qt, &at, &vt, &ft);
                    if rt.norm() <= rnorm || lambda < 1.0 / 16.0 {
                        return Ok((lambda, qt, at, vt, ft, rt));
                    }
                }
                Err(e) => {
                    if lambda < 1.0 / 64.0 {
                        return Err(e);
                    }
                }
            }
            lambda *= 0.5;
        }
    }

    /// Everything that evolves (q, v, a, g and the contact tangents the next step starts from).
    pub fn save_state(&self) -> FullCarState {
        let (tangent, tangent_step) = match &self.tangent {
            Some(t) => (t.blocks.iter().flatten().flatten().copied().collect(), t.h),
            None => (Vec::new(), 0.0),
        };
        FullCarState {
            q: self.q.as_slice().to_vec(),
            v: self.v.as_slice().to_vec(),
            a: self.a.as_slice().to_vec(),
            g: self.g.as_slice().to_vec(),
            tangent,
            tangent_step,
        }
    }

    /// Restore from [`Self::save_state`]: every vector must have the car's DOF count and finite values,
    /// the tangents none or [`TANGENT_VALUES`] finite values made for a positive finite step, otherwise
    /// nothing changes and the error names the value. The contact results must be recomputed by the
    /// caller.
    pub fn restore_state(&mut self, s: &FullCarState) -> Result<(), String> {
        let parts = [("q", &s.q), ("v", &s.v), ("a", &s.a), ("g", &s.g)];
        for (name, vec) in parts {
            if vec.len() != DOFS {
                return Err(format!("car vector {name}: expected {DOFS} values, found {}", vec.len()));
            }
        }
        for (name, vec) in parts.into_iter().chain([("tangent", &s.tangent)]) {
            if let Some((i, x)) = vec.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(format!("car vector {name}[{i}]: expected a finite value, found {x}"));
            }
        }
        let tangent = match s.tangent.len() {
            0 => None,
            TANGENT_VALUES => {
                if !(s.tangent_step.is_finite() && s.tangent_step > 0.0) {
                    return Err(format!("car tangent_step: expected the positive step the tangents were made for, found {}", s.tangent_step));
                }
                let mut blocks = [[[0.0; 6]; 6]; 4];
                for (dst, src) in blocks.iter_mut().flatten().flatten().zip(&s.tangent) {
                    *dst = *src;
                }
                Some(ContactTangents { h: s.tangent_step, blocks })
            }
            n => return Err(format!("car vector tangent: expected 0 or {TANGENT_VALUES} values, found {n}")),
        };
        for (dst, (_, src)) in [&mut self.q, &mut self.v, &mut self.a, &mut self.g].into_iter().zip(parts) {
            dst.copy_from_slice(src);
        }
        self.tangent = tangent;
        Ok(())
    }

    /// An exact in-process copy of what evolves, with the contact results and the factorisation kept
    /// for the state's tangents (see [`crate::vehicle::train::TrainSnapshot`]).
    pub fn snapshot(&self) -> FullCarSnapshot {
        FullCarSnapshot {
            q: self.q,
            v: self.v,
            a: self.a,
            g: self.g,
            contact: self.contact,
            tangent: self.tangent,
            factorised: self.factorised.clone(),
        }
    }

    /// Put a [`Self::snapshot`] of this car back, exactly.
    pub fn restore_snapshot(&mut self, s: &FullCarSnapshot) {
        (self.q, self.v, self.a, self.g, self.contact, self.tangent) = (s.q, s.v, s.a, s.g, s.contact, s.tangent);
        if s.factorised.is_some() {
            self.factorised.clone_from(&s.factorised);
        }
    }

    /// Re-evaluate the contact at the current state (after a restore).
    pub fn refresh_contact(&mut self, law: &dyn ContactLaw, rails: &[[RailInput; 2]; 4]) -> Result<(), CarStepError> {
        let mut count = 0;
        self.contact = self.contact_all(law, &self.q, &self.v, rails, &mut count)?;
        self.counters.evaluations += count;
        Ok(())
    }
}

/// An in-process copy of a car's evolving state with its contact results ([`FullCarSystem::snapshot`]).
#[derive(Debug, Clone)]
pub struct FullCarSnapshot {
    q: CarVector,
    v: CarVector,
    a: CarVector,
    g: CarVector,
    contact: [WheelsetForces; 4],
    tangent: Option<ContactTangents>,
    factorised: Option<(ContactTangents, Box<SchurLu>)>,
}

/// Number of values of the contact tangents in a [`FullCarState`]: 6 × 6 per wheelset.
pub const TANGENT_VALUES: usize = 4 * 36;

/// The evolving state of one full car (what [`FullCarSystem::save_state`] returns): displacements,
/// velocities, accelerations and `g = K q + C v − F`, one value per DOF each, and the contact
/// tangents the next step's Newton iterations start from (a restored state repeats a step bit for bit).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FullCarState {
    /// Displacements, m / rad.
    pub q: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
    /// `K q + C v − F`.
    pub g: Vec<f64>,
    /// Contact tangents `∂F/∂q + a1·∂F/∂v`, wheelset by wheelset, 6 × 6 row by row
    /// ([`TANGENT_VALUES`] values), or empty (the next step makes them).
    pub tangent: Vec<f64>,
    /// Step size the tangents were made for, s (0 when there are none).
    pub tangent_step: f64,
}
