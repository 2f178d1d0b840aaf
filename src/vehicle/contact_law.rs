//! The wheel–rail contact law as the vehicle model sees it: the pose and velocity of a wheelset and
//! the motion of its two rails in, the forces on the wheelset and on each rail out.
//!
//! The train model is written against this trait so that it does not depend on how the contact is
//! computed. The production implementation wraps the contact library (`crate::contact`, real
//! profiles, tread and flange points, Hertz, Kalker). [`ConicalContact`] is the classical linearised
//! wheelset (conical wheels, Hertz springs, linear Kalker creep with saturation), used where a closed
//! form is needed to check the vehicle equations.

use crate::interface::RailLoad;

/// Pose and velocity of a wheelset centre relative to its nominal centred position on undeformed,
/// perfect track (track frame; small rotations).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetState {
    /// Forward running speed V, m/s (the nominal spin is V/R0).
    pub speed: f64,
    /// Lateral displacement, m.
    pub y: f64,
    /// Vertical displacement, m.
    pub z: f64,
    /// Roll angle about x, rad.
    pub roll: f64,
    /// Yaw angle about z, rad.
    pub yaw: f64,
    /// Lateral velocity, m/s.
    pub vy: f64,
    /// Vertical velocity, m/s.
    pub vz: f64,
    /// Roll rate, rad/s.
    pub roll_rate: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Spin on top of V/R0, rad/s, including the longitudinal velocity perturbation as −vx/R0 (the
    /// longitudinal creepage depends on vx − R0·(spin perturbation)).
    pub spin_perturbation: f64,
}

/// Position and velocity of one rail at the wheelset: structural motion plus track irregularity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailInput {
    /// Lateral displacement, m.
    pub dy: f64,
    /// Vertical displacement, m.
    pub dz: f64,
    /// Rotation about x, rad.
    pub droll: f64,
    /// Lateral velocity seen by the moving wheel, m/s.
    pub vy: f64,
    /// Vertical velocity seen by the moving wheel, m/s.
    pub vz: f64,
    /// Roll rate seen by the moving wheel, rad/s.
    pub wroll: f64,
}

/// Result for one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelResult {
    /// Vertical force on the rail, N, positive when pressing.
    pub q: f64,
    /// Lateral force on the rail, N, positive to the left.
    pub y: f64,
    /// Force of the wheel on the rail reduced to the rail reference point.
    pub rail_load: RailLoad,
    /// The wheel touches the rail at some point.
    pub in_contact: bool,
    /// A flange point carries load.
    pub flange_contact: bool,
}

/// Result for one wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetForces {
    /// Total force of both rails on the wheelset, N, track frame.
    pub force: [f64; 3],
    /// Total moment of both rails on the wheelset about its centre, N·m.
    pub moment: [f64; 3],
    /// Left and right wheels, indexed by `Side::index()`.
    pub wheels: [WheelResult; 2],
}

/// A contact evaluation failed (no point found, search not converged, non-finite result).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ContactLawError(pub String);

/// A wheel–rail contact law for one wheelset (both wheels).
pub trait ContactLaw: Send + Sync + std::fmt::Debug {
    /// Forces for the given wheelset state and rail motion (`rails[side.index()]`).
    fn evaluate(&self, state: &WheelsetState, rails: &[RailInput; 2]) -> Result<WheelsetForces, ContactLawError>;
    /// Half the lateral distance between the nominal contact points, m.
    fn contact_half_distance(&self) -> f64;
    /// Nominal rolling radius, m.
    fn nominal_radius(&self) -> f64;
    /// Rolling-radius difference `r_left − r_right` (m) of the wheelset shifted laterally by `y` (m)
    /// on perfect track under `load` (N per wheel), where the law can tell; used for the equivalent
    /// conicity.
    fn rolling_radius_difference(&self, y: f64, load: f64) -> Option<f64>;
}

/// Classical conical wheelset: wheels are cones of conicity γ running on knife-edge rails at ±e.
/// Normal contact is Hertzian, `N = kh·δ^1.5`, with the normal tilted by the cone angle; creep forces
/// are linear Kalker, `Fx = −f11·ξ`, `Fy = −f22·η`, with coefficients growing as `N^(2/3)` and
/// saturated to μN (Shen–Hedrick–Elkins cubic). An optional flange is a lateral spring beyond a gap.
#[derive(Debug, Clone, PartialEq)]
pub struct ConicalContact {
    /// Nominal rolling radius R0, m.
    pub r0: f64,
    /// Half the contact-point distance e, m.
    pub e: f64,
    /// Conicity γ (tan of the cone angle), 1.
    pub conicity: f64,
    /// Hertz constant kh, N/m^1.5.
    pub kh: f64,
    /// Longitudinal creep coefficient f11 at the reference load, N.
    pub f11: f64,
    /// Lateral creep coefficient f22 at the reference load, N.
    pub f22: f64,
    /// Reference normal load of f11, f22, N.
    pub reference_load: f64,
    /// Friction coefficient μ.
    pub friction: f64,
    /// Flange clearance (lateral relative displacement at which the flange touches), m.
    pub flange_gap: f64,
    /// Lateral flange stiffness, N/m (0: no flange).
    pub flange_stiffness: f64,
}

impl ConicalContact {
    /// A typical high-speed wheelset on UIC60 rail: R0 = 0.43 m, e = 0.75 m, conicity 0.15; Hertz
    /// kh = 1.0e11 N/m^1.5 (δ ≈ 0.16 mm at 64 kN, the order of DATA.md §3's check case); Kalker
    /// coefficients for a 6 × 5 mm ellipse at 64 kN (G = 82 GPa, C11 ≈ 4.3, C22 ≈ 3.8: f11 ≈ 1.06e7 N,
    /// f22 ≈ 0.93e7 N); μ = 0.3; flange gap 6 mm (seed paper §4.4) and 50 MN/m flange stiffness.
    pub fn typical(r0: f64, e: f64, conicity: f64) -> Self {
        Self {
            r0,
            e,
            conicity,
            kh: 1.0e11,
            f11: 1.06e7,
            f22: 0.93e7,
            reference_load: 64.0e3,
            friction: 0.3,
            flange_gap: 0.006,
            flange_stiffness: 5.0e7,
        }
    }
}

fn saturate(fx: f64, fy: f64, limit: f64) -> (f64, f64) {
    let t = fx.hypot(fy);
    if t == 0.0 || limit <= 0.0 {
        return (0.0, 0.0);
    }
    let eps = t / limit;
    let ts = if eps < 3.0 {
        limit * (eps - eps * eps / 3.0 + eps * eps * eps / 27.0)
    } else {
        limit
    };
    let s = ts / t;
    (fx * s, fy * s)
}

impl ContactLaw for ConicalContact {
    fn evaluate(&self, s: &WheelsetState, rails: &[RailInput; 2]) -> Result<WheelsetForces, ContactLawError> {
        let v = s.speed.max(1e-3);
        let mut out = WheelsetForces::default();
        for (i, sign) in [(0usize, 1.0f64), (1, -1.0)] {
            let rail = &rails[i];
            let u = s.y - rail.dy; // wheel relative to rail, lateral
            let du = s.vy - rail.vy;
            let radius = self.r0 + sign * self.conicity * u;
            // Penetration: rail top above the wheel's lowest point at the contact.
            let delta = rail.dz - (s.z + sign * self.e * s.roll) + sign * self.conicity * u;
            let n = if delta > 0.0 { self.kh * delta.powf(1.5) } else { 0.0 };
            // Creepages of the wheel relative to the rail at the contact point.
            let xi = (-s.spin_perturbation * self.r0 - sign * self.conicity * u * v / self.r0
                - sign * self.e * s.yaw_rate)
                / v;
            let eta = (du + radius * s.roll_rate) / v - s.yaw;
            let scale = if n > 0.0 { (n / self.reference_load).powf(2.0 / 3.0) } else { 0.0 };
            let (tx, ty) = saturate(-self.f11 * scale * xi, -self.f22 * scale * eta, self.friction * n);
            // Normal of the cone: leans towards the track centre on each wheel.
            let mut f = [tx, ty - sign * self.conicity * n, n];
            let mut flange = false;
            let excess = sign * u - self.flange_gap;
            if self.flange_stiffness > 0.0 && excess > 0.0 {
                f[1] -= sign * self.flange_stiffness * excess;
                flange = true;
            }
            // Contact point relative to the wheelset centre.
            let r = [0.0, sign * self.e, -radius];
            let m = [
                r[1] * f[2] - r[2] * f[1],
                r[2] * f[0] - r[0] * f[2],
                r[0] * f[1] - r[1] * f[0],
            ];
            for j in 0..3 {
                out.force[j] += f[j];
                out.moment[j] += m[j];
            }
            if !(f.iter().all(|x| x.is_finite())) {
                return Err(ContactLawError(format!(
                    "non-finite contact force on the {} wheel (penetration {delta} m)",
                    if i == 0 { "left" } else { "right" }
                )));
            }
            out.wheels[i] = WheelResult {
                q: f[2],
                y: -f[1],
                rail_load: RailLoad {
                    fx: -f[0],
                    fy: -f[1],
                    fz: -f[2],
                    mx: 0.0,
                },
                in_contact: n > 0.0 || flange,
                flange_contact: flange,
            };
        }
        Ok(out)
    }
    fn contact_half_distance(&self) -> f64 {
        self.e
    }
    fn nominal_radius(&self) -> f64 {
        self.r0
    }
    fn rolling_radius_difference(&self, y: f64, _load: f64) -> Option<f64> {
        Some(2.0 * self.conicity * y)
    }
}
