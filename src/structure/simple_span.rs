//! A simply supported span under moving wheel loads: the structural model of the bridge unit v1.
//!
//! The deck is a straight line of 3-D beam elements along the track centre line (`x` from the first
//! support, `y` to the left, `z` up), with Hermitian bending in both planes, linear axial and torsional
//! fields and the consistent mass matrix including the torsional inertia `Im`.
//!
//! - Supports: at `x = 0` the deck is held in `x, y, z` and in torsion (a fork support); at `x = L` in
//!   `y, z` and torsion, free longitudinally. Bending rotations are free at both ends.
//! - Rails: rigidly attached for this version, at `y = ±rail_half_distance` from the centre line, their
//!   reference point at the level of the deck's beam axis ([`RAIL_REFERENCE_HEIGHT`] = 0). A rail
//!   load `(Fx, Fy, Fz, Mx)` at `x` becomes a force `(Fx, Fy, Fz)` on the axis and a torque
//!   `Mx + y_rail·Fz − z_rail·Fy`, distributed to the nodes with the element shape functions (the
//!   consistent nodal loads). The rail motion is interpolated with the same functions:
//!   `uy_rail = uy − z_rail·rx`, `uz_rail = uz + y_rail·rx`, and likewise for the velocities.
//! - Damping: Rayleigh, `C = a0·M + a1·K`, with ratio `zeta` at the first two vertical bending modes.
//! - Stepping: Newmark average acceleration or HHT-α ([`SimpleSpanParams::hht_alpha`]), `substeps`
//!   equal sub-steps per communication step; over a step the wheelset inputs (positions and forces) and
//!   the ground acceleration are interpolated linearly from their values at `t` to those at `t + h`.
//! - Ground motion: every mass is loaded with `−M·r·a_g` (`r` the unit rigid translation in `y` or `z`);
//!   all displacements, velocities and accelerations are relative to the ground frame.

use super::stepping::{check_stepping, failed_equation, LoadMap, SteppingCore};
use super::model::{rigid_rail_motion, StructuralModel, StructureState};
use super::StructureError;
use crate::fem::banded::BandCholesky;
use crate::fem::beam::{self, BeamProperties};
use crate::fem::modal;
use crate::fem::newmark::{rayleigh_coefficients, HhtIntegrator, HhtParameters, LinearDynamics};
use crate::fem::solver::SpdFactor;
use crate::fem::sparse::Triplets;
use crate::interface::{GroundAcceleration, RailMotion, Side, WheelsetLoad};

/// Height of the rail reference point above the deck's beam axis, m. Zero in this version: the rails
/// are taken at the axis level, so a lateral wheel force produces no torque on the deck. (A real
/// box girder has its shear centre about 1–1.5 m below the rail head; the general FE bridges model the
/// offset with rigid links.)
pub const RAIL_REFERENCE_HEIGHT: f64 = 0.0;

/// Axial stiffness E·A of the default deck, N: E = 36 GPa (C45/55, EN 1992-1-1 Table 3.1) times an
/// assumed concrete area of 3.2 m² (see [`SimpleSpanParams::default`]). The axial field only carries
/// the longitudinal wheel forces `Fx`; it does not couple to the lateral or vertical response.
pub const AXIAL_STIFFNESS: f64 = 36.0e9 * 3.2;

/// Parameters of the span (names in brackets are the bridge unit's parameter names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimpleSpanParams {
    /// Span length between the supports, m (`span.L`).
    pub length: f64,
    /// Vertical bending stiffness (about the horizontal axis), N·m² (`span.EIy`).
    pub ei_y: f64,
    /// Lateral bending stiffness, N·m² (`span.EIz`).
    pub ei_z: f64,
    /// Torsional stiffness, N·m² (`span.GJ`).
    pub gj: f64,
    /// Mass per unit length, structure plus track and non-structural elements, kg/m (`span.m`).
    pub mass: f64,
    /// Torsional mass moment of inertia per unit length about the deck axis, kg·m²/m (`span.Im`).
    pub im: f64,
    /// Damping ratio of the first two vertical bending modes, 1 (`span.zeta`).
    pub zeta: f64,
    /// Number of beam elements along the span (`span.elements`).
    pub elements: usize,
    /// Lateral distance of each rail's centre line from the track centre line, m.
    pub rail_half_distance: f64,
    /// Sub-steps per communication step, ≥ 1.
    pub substeps: usize,
    /// HHT-α parameter in [−1/3, 0]; 0 is Newmark average acceleration (no numerical damping).
    pub hht_alpha: f64,
}

impl Default for SimpleSpanParams {
    /// A 21 m simply supported precast box-girder railway span carrying one ballasted track, like the
    /// spans of the Alverca flyover (precast U-beam with a cast-in-place top slab forming one cell).
    /// The section is assumed, not taken from drawings:
    ///
    /// - concrete C45/55, E = 36 GPa (EN 1992-1-1 Table 3.1), G = E/2.4 = 15 GPa (ν = 0.2);
    /// - depth 1.70 m (span/depth ≈ 12, usual for precast railway box girders); top slab 7.0 m × 0.25 m,
    ///   U-beam bottom flange 3.0 m × 0.20 m, two webs 0.30 m × 1.45 m: A ≈ 3.2 m²,
    ///   Iy ≈ 1.2 m⁴ about the centroid (1.10 m above the soffit), Iz ≈ 9.6 m⁴;
    /// - torsion by Bredt's formula for the cell (3.15 m × 1.475 m between wall mid-lines):
    ///   J = 4·A_m²/∮ds/t ≈ 2.26 m⁴;
    /// - mass: concrete 2500 kg/m³ × 3.2 m² = 8.0 t/m; ballast and sleepers ≈ 4.0 t/m (ballast
    ///   ≈ 2.0 m² at 1800 kg/m³ plus concrete sleepers of 300 kg every 0.6 m); rails 0.12 t/m; edge
    ///   beams, safeguards and cable troughs ≈ 1.9 t/m: m ≈ 14 t/m;
    /// - Im ≈ ρ·(Iy + Iz) of the concrete (27 t·m²/m) plus the ballast near the axis (≈ 8 t·m²/m)
    ///   and the edge elements at ±3.3 m (≈ 20 t·m²/m): ≈ 55 t·m²/m.
    ///
    /// The first vertical frequency is then 6.3 Hz, inside the EN 1991-2 §6.4.4 band for 21 m
    /// (80/L = 3.8 Hz to 94.76·L^−0.748 = 9.7 Hz). The damping ratio 1 % is the EN 1991-2 Table 6.6
    /// lower limit for prestressed concrete spans of 20 m and more. 20 elements put a node at midspan
    /// and give the first three vertical frequencies within 0.01 %.
    fn default() -> Self {
        Self {
            length: 21.0,
            ei_y: 36.0e9 * 1.2,
            ei_z: 36.0e9 * 9.6,
            gj: 15.0e9 * 2.26,
            mass: 14_000.0,
            im: 55_000.0,
            zeta: 0.01,
            elements: 20,
            rail_half_distance: 0.7535,
            substeps: 1,
            hht_alpha: 0.0,
        }
    }
}

impl SimpleSpanParams {
    /// Check every parameter's range.
    pub fn validate(&self) -> Result<(), StructureError> {
        let positive = [
            ("span.L", self.length),
            ("span.EIy", self.ei_y),
            ("span.EIz", self.ei_z),
            ("span.GJ", self.gj),
            ("span.m", self.mass),
            ("span.Im", self.im),
        ];
        if let Some(&(name, value)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(StructureError::InvalidParameter { name, value, expected: "a finite value > 0" });
        }
        if !(self.zeta.is_finite() && (0.0..1.0).contains(&self.zeta)) {
            return Err(StructureError::InvalidParameter {
                name: "span.zeta",
                value: self.zeta,
                expected: "a damping ratio in [0, 1)",
            });
        }
        if !(2..=MAX_ELEMENTS).contains(&self.elements) {
            return Err(StructureError::InvalidParameter {
                name: "span.elements",
                value: self.elements as f64,
                expected: "an integer in [2, 200]",
            });
        }
        if !(self.rail_half_distance.is_finite() && self.rail_half_distance >= 0.0) {
            return Err(StructureError::InvalidParameter {
                name: "rail_half_distance",
                value: self.rail_half_distance,
                expected: "a finite value >= 0",
            });
        }
        check_stepping(self.substeps, self.hht_alpha)
    }
}

/// Most elements a span may have (the eigenproblem is solved densely).
const MAX_ELEMENTS: usize = 200;

/// Deck response at midspan on the centre line, relative to the ground frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MidspanResponse {
    /// Lateral displacement, m.
    pub uy: f64,
    /// Vertical displacement, m (negative downward).
    pub uz: f64,
    /// Lateral acceleration, m/s².
    pub ay: f64,
    /// Vertical acceleration, m/s².
    pub az: f64,
}

const DOF_NAMES: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// Where the span's loads go and its motion is read: the parameters, the element length and the
/// equation numbers, apart from the stepping core so that both can be borrowed at once.
#[derive(Debug, Clone)]
struct SpanLayout {
    params: SimpleSpanParams,
    le: f64,
    /// Equation number of each global dof (`6·node + dof`), `None` where supported.
    eq: Vec<Option<usize>>,
    /// `M·r` for a unit ground acceleration in y and in z.
    mr_y: Vec<f64>,
    mr_z: Vec<f64>,
}

/// The span model with its state. See the module documentation for the physics.
#[derive(Debug, Clone)]
pub struct SimpleSpanBridge {
    layout: SpanLayout,
    core: SteppingCore,
    rayleigh: (f64, f64),
    freqs: Vec<f64>,
    vertical_freqs: Vec<f64>,
}

impl SimpleSpanBridge {
    /// Build the model for `n_wheelsets` wheelsets, at rest at `t = 0` with zero inputs.
    pub fn new(params: &SimpleSpanParams, n_wheelsets: usize) -> Result<Self, StructureError> {
        params.validate()?;
        let p = *params;
        let ne = p.elements;
        let nodes = ne + 1;
        let le = p.length / ne as f64;
        let mut eq = vec![None; 6 * nodes];
        let mut n = 0;
        for node in 0..nodes {
            for d in 0..6 {
                let fixed = match d {
                    0 => node == 0,
                    1..=3 => node == 0 || node == ne,
                    _ => false,
                };
                if !fixed {
                    eq[6 * node + d] = Some(n);
                    n += 1;
                }
            }
        }
        let props = BeamProperties {
            ea: AXIAL_STIFFNESS,
            ei_y: p.ei_y,
            ei_z: p.ei_z,
            gj: p.gj,
            mass: p.mass,
            im: p.im,
            shear: None,
        };
        let ke = beam::stiffness_local(&props, le);
        let me = beam::mass_local(&props, le);
        let mut kt = Triplets::new(n);
        let mut mt = Triplets::new(n);
        // M·r for a unit ground acceleration in y and z. r is the rigid translation of every dof,
        // supported ones included (they move with the ground), so the rows of the free dofs take the
        // coupling terms to the supported translations too.
        let mut mr_y = vec![0.0; n];
        let mut mr_z = vec![0.0; n];
        for e in 0..ne {
            for a in 0..12 {
                let Some(ia) = eq[6 * e + a] else { continue };
                for b in 0..12 {
                    match b % 6 {
                        1 => mr_y[ia] += me[(a, b)],
                        2 => mr_z[ia] += me[(a, b)],
                        _ => {}
                    }
                    let Some(ib) = eq[6 * e + b] else { continue };
                    kt.add(ia, ib, ke[(a, b)]);
                    mt.add(ia, ib, me[(a, b)]);
                }
            }
        }
        let k = kt.to_csr();
        let m = mt.to_csr();
        let mass_factor = BandCholesky::factor(&m).map_err(|source| StructureError::Singular {
            dof: failed_equation(&source).map_or_else(String::new, |i| dof_label(&eq, i)),
            source,
        })?;

        // modes: the whole model, and the vertical bending (uz, ry) part alone for the damping fit
        let (w2, _) = modal::dense_modes(&k, &m).map_err(|source| StructureError::Singular {
            dof: "mass matrix".into(),
            source,
        })?;
        let freqs = modal::frequencies_hz(&w2);
        let vertical: Vec<usize> = (0..6 * nodes)
            .filter(|g| matches!(g % 6, 2 | 4))
            .filter_map(|g| eq[g])
            .collect();
        let (wv2, _) = modal::dense_modes(&k.submatrix(&vertical), &m.submatrix(&vertical))
            .map_err(|source| StructureError::Singular {
                dof: "vertical mass matrix".into(),
                source,
            })?;
        let vertical_freqs = modal::frequencies_hz(&wv2);
        let rayleigh = if p.zeta > 0.0 {
            rayleigh_coefficients(wv2[0].sqrt(), p.zeta, wv2[1].sqrt(), p.zeta)
        } else {
            (0.0, 0.0)
        };
        let c = crate::fem::sparse::CsrMatrix::linear_combination(rayleigh.0, &m, rayleigh.1, &k);

        let sys = LinearDynamics { m, c, k };
        let integ = HhtIntegrator::new(HhtParameters::hht(p.hht_alpha), n);
        let core = SteppingCore::new(sys, integ, SpdFactor::Band(mass_factor), n_wheelsets, 0, p.substeps, false);
        Ok(Self {
            layout: SpanLayout { params: p, le, eq, mr_y, mr_z },
            core,
            rayleigh,
            freqs,
            vertical_freqs,
        })
    }

    /// The parameters the model was built with.
    pub fn params(&self) -> &SimpleSpanParams {
        &self.layout.params
    }

    /// Number of free degrees of freedom (equations).
    pub fn dof_count(&self) -> usize {
        self.core.u.len()
    }

    /// Rayleigh coefficients `(a0, a1)` of `C = a0·M + a1·K` (1/s, s).
    pub fn rayleigh_coefficients(&self) -> (f64, f64) {
        self.rayleigh
    }

    /// Midspan lateral/vertical displacement (m) and acceleration (m/s²) of the deck, on its centre
    /// line, relative to the ground.
    pub fn midspan(&self) -> MidspanResponse {
        let x = 0.5 * self.layout.params.length;
        let d = self.layout.axis_values(&self.core.u, x);
        let a = self.layout.axis_values(&self.core.a, x);
        MidspanResponse { uy: d[1], uz: d[2], ay: a[1], az: a[2] }
    }

    /// Natural frequencies (Hz) of the vertical bending modes only, lowest first.
    pub fn vertical_frequencies(&self, n: usize) -> Vec<f64> {
        self.vertical_freqs.iter().take(n).copied().collect()
    }
}

impl SpanLayout {
    /// Element index, local coordinate and weights at `x`, or `None` off the span.
    fn locate(&self, x: f64) -> Option<(usize, [[f64; 12]; 4])> {
        if !(0.0..=self.params.length).contains(&x) {
            return None;
        }
        let ne = self.params.elements;
        let e = ((x / self.le).floor() as usize).min(ne - 1);
        let xi = ((x - e as f64 * self.le) / self.le).clamp(0.0, 1.0);
        Some((e, beam::point_weights(xi, self.le)))
    }

    /// Interpolate components `[ux, uy, uz, rx]` of a field at `x` on the axis.
    fn axis_values(&self, field: &[f64], x: f64) -> [f64; 4] {
        let Some((e, w)) = self.locate(x) else {
            return [0.0; 4];
        };
        let mut out = [0.0; 4];
        for (c, wc) in w.iter().enumerate() {
            for (b, &wb) in wc.iter().enumerate() {
                if let Some(i) = self.eq[6 * e + b] {
                    out[c] += wb * field[i];
                }
            }
        }
        out
    }
}

impl LoadMap for SpanLayout {
    /// Consistent nodal loads of the wheel forces plus the ground-motion inertia loads (no wind).
    fn load_vector(&self, loads: &[WheelsetLoad], ground: GroundAcceleration, _wind: &[f64], f: &mut [f64]) {
        for i in 0..f.len() {
            f[i] = -self.mr_y[i] * ground.ay - self.mr_z[i] * ground.az;
        }
        for load in loads {
            let Some((e, w)) = self.locate(load.x) else {
                continue;
            };
            let mut comp = [0.0; 4];
            for side in Side::BOTH {
                let r = load.rails[side.index()];
                let y_rail = side.sign() * self.params.rail_half_distance;
                comp[0] += r.fx;
                comp[1] += r.fy;
                comp[2] += r.fz;
                comp[3] += r.mx + y_rail * r.fz - RAIL_REFERENCE_HEIGHT * r.fy;
            }
            for (c, wc) in w.iter().enumerate() {
                for (b, &wb) in wc.iter().enumerate() {
                    if let Some(i) = self.eq[6 * e + b] {
                        f[i] += wb * comp[c];
                    }
                }
            }
        }
    }

    fn equation_label(&self, i: usize) -> String {
        dof_label(&self.eq, i)
    }
}

/// `node N dof` of equation `i`.
fn dof_label(eq: &[Option<usize>], i: usize) -> String {
    eq.iter().position(|&q| q == Some(i)).map_or_else(String::new, |g| format!("node {} {}", g / 6, DOF_NAMES[g % 6]))
}

impl StructuralModel for SimpleSpanBridge {
    fn n_wheelsets(&self) -> usize {
        self.core.n_wheelsets
    }

    fn set_current_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) {
        self.core.set_current_inputs(&self.layout, loads, ground)
    }

    fn set_static_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) -> Result<(), StructureError> {
        self.core.set_static_inputs(&self.layout, loads, ground)
    }

    /// Over the step the wheelset inputs and the ground acceleration are interpolated linearly.
    fn step(&mut self, h: f64, loads_end: &[WheelsetLoad], ground_end: GroundAcceleration) -> Result<(), StructureError> {
        self.core.step(&self.layout, h, loads_end, ground_end)
    }

    fn rail_motion(&self, k: usize, side: Side) -> RailMotion {
        let Some(load) = self.core.loads.get(k) else {
            return RailMotion::default();
        };
        let x = load.x;
        if self.layout.locate(x).is_none() {
            return RailMotion::default();
        }
        let d = self.layout.axis_values(&self.core.u, x);
        let v = self.layout.axis_values(&self.core.v, x);
        rigid_rail_motion(d, v, side.sign() * self.layout.params.rail_half_distance, RAIL_REFERENCE_HEIGHT)
    }

    fn carries(&self, x: f64) -> bool {
        (0.0..=self.layout.params.length).contains(&x)
    }

    fn span_count(&self) -> usize {
        1
    }

    fn span_midspan(&self, j: usize) -> MidspanResponse {
        if j == 0 {
            self.midspan()
        } else {
            MidspanResponse::default()
        }
    }

    /// All mode families of the FE model; at most the number of free dofs.
    fn frequencies(&self, n: usize) -> Result<Vec<f64>, StructureError> {
        Ok(self.freqs.iter().take(n).copied().collect())
    }

    fn held_positions(&self) -> Vec<f64> {
        self.core.loads.iter().map(|l| l.x).collect()
    }

    /// Time, ground acceleration, the wheelset inputs held for `t` and `u`, `v`, `a` (no wind).
    fn save_state(&self) -> StructureState {
        self.core.save_state()
    }

    fn restore_state(&mut self, state: &StructureState) -> Result<(), StructureError> {
        self.core.restore_state(state)
    }

    fn restore_own_state(&mut self, state: &StructureState) -> Result<(), StructureError> {
        self.core.restore_own_state(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_parameters_are_named() {
        let p = SimpleSpanParams {
            ei_y: -1.0,
            ..Default::default()
        };
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("span.EIy") && msg.contains("-1"), "{msg}");
        let p = SimpleSpanParams {
            hht_alpha: 0.1,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("hht_alpha"));
    }

    #[test]
    fn nan_input_is_reported_with_its_variable_name() {
        let mut b = SimpleSpanBridge::new(&SimpleSpanParams::default(), 2).unwrap();
        let mut loads = vec![WheelsetLoad::default(); 2];
        loads[1].rails[Side::Left.index()].fz = f64::NAN;
        let err = b
            .step(1e-3, &loads, GroundAcceleration::default())
            .unwrap_err();
        assert!(err.to_string().contains("wheelset[2].left.Fz"), "{err}");
        assert!(b.midspan().uz.is_finite());
    }

    #[test]
    fn static_torque_twists_the_span_like_a_shaft_fixed_at_both_ends() {
        // a wheel pressing on the left rail only, at midspan, applied slowly with heavy damping: the
        // deck twists by T·L/(4·GJ) at midspan (torque T = y·Fz split between the two fork supports)
        let p = SimpleSpanParams {
            zeta: 0.5,
            ..Default::default()
        };
        let mut b = SimpleSpanBridge::new(&p, 1).unwrap();
        let fz = -100e3;
        let mut load = WheelsetLoad {
            x: 10.5,
            ..Default::default()
        };
        load.rails[0].fz = fz;
        b.set_current_inputs(&[load], GroundAcceleration::default());
        for _ in 0..3000 {
            b.step(1e-3, &[load], GroundAcceleration::default())
                .unwrap();
        }
        let t = p.rail_half_distance * fz;
        let rx = t * p.length / (4.0 * p.gj);
        let got = b.rail_motion(0, Side::Left).rx;
        assert!((got - rx).abs() < 1e-3 * rx.abs(), "rx {got} vs {rx}");
    }
}
