//! Wheel–rail contact: geometric search for tread and flange points, Hertz normal contact, Kalker creep
//! coefficients, FASTSIM and the precomputed creep table, Polach's method.
//!
//! The pipeline of one evaluation, per wheel (`ContactModel::evaluate`): profiles → overlap of the wheel
//! with the rail at every node of a fixed grid on the wheel profile, uniform in arc length (the overlap
//! along the rail normal, the seed paper's Eqs. 2–3, at each node's contact-locus point; coarse-to-fine,
//! never skipping an overlap) → normal force as a sum over the strips, each with the stiffness that makes
//! one Hertzian overlap carry exactly `Kh·d^1.5` → force, moment and rail load as sums over the strips
//! (continuous, Lipschitz, in the pose and the rail state) → per connected overlap region a reported
//! point with its Hertz ellipse, creepages and creep forces (table, FASTSIM or Polach).
//! Nothing is allocated per call.
//!
//! # Frames and signs (INTERFACE.md)
//! Track frame: `x` along the track in the direction of travel, `y` to the left, `z` up. The wheelset pose
//! is measured from its **nominal centred position**: centre on the track centre line, axle level, at
//! height `r0` above the rails' highest points (so `z = 0` puts both tape circles at rail-top height; the
//! loaded wheelset rests at about `z = −0.2 mm` on S1002/UIC60 1:40). Roll is about `x`, yaw about `z`
//! (right-handed); `spin_perturbation` is about the axle, added to `speed/r0`.
//! Each rail's displacement `(dy, dz, droll)` is that of its **rail reference point** (top of the head on
//! the rail's centre plane, i.e. the crown of the canted rail), the section turning about it.
//!
//! The benchmark tables (CONTACT) use `z` down and mirror the two rails; here both sides are computed in
//! one routine by mirroring the right side onto the left (`y → −y`, roll and yaw change sign), and the
//! results are mapped back into the track frame before they are returned.
//!
//! # Contact quantities
//! - `contact_angle`: angle between the contact normal and the vertical, **positive when the normal on
//!   the wheel leans towards the track centre** (tread ≈ +0.03 rad, flange ≈ +1.1 rad on both sides).
//! - creepages `[ξ, η, φ]`: slip velocity of the wheel relative to the rail at the contact point, divided
//!   by the running speed, along `x`, along `t2 = n × x` (in the contact plane), and about `n` (1/m).
//!   CONTACT's tables have the opposite sign for ξ.
//! - `tangential_force`: force on the wheel along `x` and `t2`.
//! - The vertical equilibrium (`WheelContact::q`) includes the tangential forces (as the benchmark's
//!   reference does): `q` is the vertical component of the whole contact force.
//!
//! # Changes from the contract in `notes/api-contact.md`
//! - `WheelContact::points` is a fixed array `[Option<ContactPoint>; MAX_POINTS]` (3): slot 0 tread,
//!   slot 1 flange (as in the contract), slot 2 a further overlap; each point says its `PointKind`.
//! - `RailLoad` carries the force of the wheel on the rail and its moment about the rail reference point
//!   (`moment[0]` is `Mx` of INTERFACE.md).
//! - `ContactModel::settle` (equilibrium height and roll under a load) is added for initial conditions.

pub mod creep_table;
pub mod fastsim;
pub mod geometry;
pub mod hertz;
pub mod kalker;
mod model;
pub mod polach;

pub use creep_table::{CreepTable, CreepTableGrid};
pub use fastsim::{fastsim, FastsimInput, TangentialForces, TractionBound};
pub use hertz::{hertz_exact, HertzEllipse, HertzTable};
pub use kalker::{creep_coefficients, CreepCoefficients};
pub use geometry::MAX_POINTS;
pub use model::{equivalent_conicity, ContactModel, Equilibrium, StripStiffness, B_FLOOR};
pub use polach::polach;

use crate::profile::{FileConvention, ProfileError};
use std::path::PathBuf;

/// The committed creep table (`resources/contact/creep_table.txt`), embedded in the library so that the
/// FMU needs no file access for it.
pub const EMBEDDED_CREEP_TABLE: &str = include_str!("../../resources/contact/creep_table.txt");

/// Errors of the contact library.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// A profile could not be built.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// A configuration value is out of range.
    #[error("contact configuration: {name} = {value}, expected {expected}")]
    Config {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The penetration is physically absurd: the wheelset pose or the rail displacement is wrong.
    #[error("{side} wheel, {kind} contact: penetration {penetration_mm:.3} mm exceeds the limit of {max_mm:.3} mm (pose or rail input is not physical)")]
    Penetration {
        /// "left" or "right".
        side: &'static str,
        /// "tread" or "flange".
        kind: &'static str,
        /// Penetration found, mm.
        penetration_mm: f64,
        /// Limit, mm.
        max_mm: f64,
    },
    /// An input is NaN or infinite.
    #[error("contact input {name} is not finite ({value})")]
    NonFinite {
        /// Input name.
        name: &'static str,
        /// Value.
        value: f64,
    },
    /// Hertz was called with non-positive curvatures or force.
    #[error("Hertz: expected positive curvatures and non-negative force but got A = {a_curv} 1/m, B = {b_curv} 1/m, Fn = {normal_force} N")]
    Hertz {
        /// Rolling-direction relative curvature, 1/m.
        a_curv: f64,
        /// Lateral relative curvature, 1/m.
        b_curv: f64,
        /// Normal force, N.
        normal_force: f64,
    },
    /// A creep-table file is malformed.
    #[error("creep table {origin}:{line}: {problem}")]
    Table {
        /// File name.
        origin: String,
        /// Line, 1-based (0: whole file).
        line: usize,
        /// What is wrong.
        problem: String,
    },
    /// An equilibrium search did not converge.
    #[error("equilibrium search: {0}")]
    Equilibrium(String),
}

/// Side of the track: the coupling interface's own type (`Left` is the rail at `y > 0`; `sign()` is
/// the mirror factor onto the left side).
pub use crate::interface::Side;

/// Which part of the wheel a contact point is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointKind {
    /// Field side of [`ContactConfig::flange_split`].
    #[default]
    Tread,
    /// Flange side of it (flange root and flange).
    Flange,
}

impl PointKind {
    /// "tread" or "flange".
    pub fn name(self) -> &'static str {
        match self {
            PointKind::Tread => "tread",
            PointKind::Flange => "flange",
        }
    }
}

/// Where a wheel profile comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum WheelSource {
    /// Analytic S1002 (EN 13715).
    S1002,
    /// A point table.
    File {
        /// Path.
        path: PathBuf,
        /// Column orientation.
        convention: FileConvention,
        /// Whittaker smoothing parameter on the 0.1 mm grid (0: interpolate).
        smoothing: f64,
    },
}

/// Where a rail profile comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum RailSource {
    /// Analytic UIC60 / 60E1 head (EN 13674-1), canted by the configured inclination.
    Uic60,
    /// A point table.
    File {
        /// Path.
        path: PathBuf,
        /// Column orientation (`Contact` tables are taken as already canted).
        convention: FileConvention,
        /// Whittaker smoothing parameter (0: interpolate).
        smoothing: f64,
    },
}

/// Tangential contact law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CreepLaw {
    /// The precomputed FASTSIM table (USETAB-style), the fast default.
    #[default]
    Table,
    /// FASTSIM online (slow: about 10 µs per point), with the given bound.
    Fastsim(TractionBound),
    /// Polach's method.
    Polach,
    /// No tangential forces (pure normal contact, e.g. for contact geometry).
    None,
}

/// Contact configuration. `Default`: S1002 on UIC60 1:40, standard gauge, Manchester benchmark
/// material and friction.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactConfig {
    /// Wheel profile.
    pub wheel: WheelSource,
    /// Rail profile.
    pub rail: RailSource,
    /// Rail inclination as a slope (tan of the cant angle), 1. Default 1/40 = 0.025 (EN 13230 / common
    /// European practice).
    pub inclination: f64,
    /// Track gauge measured 14 mm below the rail top, m. Default 1.435 (standard gauge).
    pub gauge: f64,
    /// Wheel back-to-back distance, m. Default 1.360 (EN 13260 nominal).
    pub back_to_back: f64,
    /// Distance from the flange back to the tape circle, m. Default 0.070 (S1002).
    pub flange_back: f64,
    /// Nominal rolling radius (tape circle), m. Default 0.46 (Manchester benchmark).
    pub r0: f64,
    /// Shear modulus of wheel and rail steel, Pa. Default 82 GPa (DATA §3).
    pub shear_modulus: f64,
    /// Poisson's ratio. Default 0.28 (DATA §3).
    pub poisson: f64,
    /// Coefficient of friction. Default 0.3 (dry rail, Manchester benchmark).
    pub friction: f64,
    /// Hunt–Crossley contact damping χ, s/m: each strip of the overlap carries `k·area·(1 + χ·ḋ)` with its
    /// own approach rate ḋ (for one Hertzian contact `Fn = Kh·d^1.5·(1 + χ·ḋ)`), clamped at zero. Default 0
    /// (pure Hertz).
    pub damping: f64,
    /// Tangential law. Default: the table.
    pub creep_law: CreepLaw,
    /// Creep table file; `None` uses the embedded committed table.
    pub creep_table_file: Option<PathBuf>,
    /// Largest physical penetration, m. Default 3 mm: static penetrations are about 0.02–0.1 mm, so
    /// anything near this limit means a wrong pose or rail input; it is reported as an error.
    pub max_penetration: f64,
    /// Wheel profile coordinate S (m) separating tread (S above) and flange (S below) regions.
    /// Default −0.025 (S1002: the flange root begins at about −26 mm).
    pub flange_split: f64,
    /// Lowest speed used to normalise the creepages, m/s. Default 0.5: below it creepages are slip
    /// velocities divided by 0.5 m/s (a regularisation for start-up; a stopped train has no creep).
    pub min_speed: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            wheel: WheelSource::S1002,
            rail: RailSource::Uic60,
            inclination: 1.0 / 40.0,
            gauge: 1.435,
            back_to_back: 1.360,
            flange_back: 0.070,
            r0: 0.46,
            shear_modulus: 82e9,
            poisson: 0.28,
            friction: 0.3,
            damping: 0.0,
            creep_law: CreepLaw::Table,
            creep_table_file: None,
            max_penetration: 0.003,
            flange_split: -0.025,
            min_speed: 0.5,
        }
    }
}

/// Pose of a wheelset relative to its nominal centred position (track frame, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetPose {
    /// Lateral displacement, m (left > 0).
    pub y: f64,
    /// Vertical displacement, m (up > 0).
    pub z: f64,
    /// Roll about x, rad.
    pub roll: f64,
    /// Yaw about z, rad.
    pub yaw: f64,
}

/// Velocities of a wheelset (track frame, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetVelocity {
    /// Forward speed, m/s (≥ 0).
    pub speed: f64,
    /// Lateral velocity, m/s.
    pub vy: f64,
    /// Vertical velocity, m/s.
    pub vz: f64,
    /// Roll rate, rad/s.
    pub roll_rate: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Spin about the axle on top of `speed / r0`, rad/s (positive: wheels turn faster than rolling).
    pub spin_perturbation: f64,
}

/// Displacement and velocity of one rail's reference point at the wheelset (structure motion plus
/// irregularity), track frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailState {
    /// Lateral displacement, m.
    pub dy: f64,
    /// Vertical displacement, m.
    pub dz: f64,
    /// Rotation about x, rad.
    pub droll: f64,
    /// Lateral velocity, m/s.
    pub vy: f64,
    /// Vertical velocity, m/s.
    pub vz: f64,
    /// Rotation rate about x, rad/s.
    pub wroll: f64,
}

/// One contact point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    /// Tread or flange.
    pub kind: PointKind,
    /// Position of the contact point (on the rail surface), track frame, m; `x` relative to the axle.
    pub position: [f64; 3],
    /// Unit contact normal, pointing from the rail into the wheel (the direction of the normal force on
    /// the wheel), track frame.
    pub normal: [f64; 3],
    /// Penetration along the normal (undeformed overlap), m: the largest overlap of the region's nodes.
    pub penetration: f64,
    /// Angle of the normal from the vertical, rad, positive leaning towards the track centre.
    pub contact_angle: f64,
    /// Wheel radius at the contact point, m.
    pub rolling_radius: f64,
    /// Lateral position on the rail profile from its highest point, m, positive to the left.
    pub rail_y: f64,
    /// Lateral position on the wheel profile from the tape circle, m, positive to the left.
    pub wheel_y: f64,
    /// Semi-axis in the rolling direction, m.
    pub a: f64,
    /// Semi-axis across, m.
    pub b: f64,
    /// Hertz stiffness Kh, N/m^1.5.
    pub kh: f64,
    /// Normal force, N.
    pub normal_force: f64,
    /// Creepages ξ (1), η (1), φ (1/m).
    pub creepage: [f64; 3],
    /// Tangential force on the wheel, along x and along `t2 = n × x`, N.
    pub tangential_force: [f64; 2],
    /// Moment on the wheel about the normal, N·m: the creep spin moment plus the couple of the normal
    /// pressure about the normal through the reported position (small).
    pub spin_moment: f64,
}

/// Load of one wheel on its rail.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailLoad {
    /// Force of the wheel on the rail, track frame, N (pressing down gives `force[2] < 0`).
    pub force: [f64; 3],
    /// Its moment about the rail reference point (displaced), N·m; `moment[0]` is INTERFACE's `Mx`.
    pub moment: [f64; 3],
}

/// Contact of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelContact {
    /// Contact points, `None` where absent: `points[0]` the tread point with the largest normal force,
    /// `points[1]` the flange point with the largest, `points[2]` (or a free slot) a further one. Each is one
    /// connected overlap region of the wheel-profile grid (at most [`MAX_POINTS`]; beyond that the smallest
    /// joins its neighbour). The wheel's forces and moments are sums over the grid's strips, so they stay
    /// continuous when regions appear, merge or split; the points reproduce them exactly (normal force along
    /// the region's summed normal, position on its line of action, the normal pressure's remaining couple
    /// about the normal in `spin_moment`).
    pub points: [Option<ContactPoint>; MAX_POINTS],
    /// Sum of the contact forces on the wheelset from this rail, track frame, N.
    pub force_on_wheelset: [f64; 3],
    /// Their moment about the wheelset centre, N·m.
    pub moment_on_wheelset: [f64; 3],
    /// Force of the wheel on the rail, reduced to the rail reference point.
    pub rail_load: RailLoad,
    /// Vertical force on the rail, N, positive pressing (includes the tangential forces).
    pub q: f64,
    /// Lateral force on the rail, N, positive to the left.
    pub y: f64,
}

impl WheelContact {
    /// True when a flange point carries load.
    pub fn in_flange_contact(&self) -> bool {
        self.points.iter().flatten().any(|p| p.kind == PointKind::Flange && p.normal_force > 0.0)
    }

    /// The contact point carrying the largest normal force, if any.
    pub fn main_point(&self) -> Option<&ContactPoint> {
        self.points.iter().flatten().max_by(|a, b| a.normal_force.total_cmp(&b.normal_force))
    }
}

/// Contact of both wheels of a wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetContact {
    /// Indexed by [`Side::index`].
    pub wheels: [WheelContact; 2],
}

impl WheelsetContact {
    /// Total contact force on the wheelset, N.
    pub fn total_force(&self) -> [f64; 3] {
        let (l, r) = (&self.wheels[0].force_on_wheelset, &self.wheels[1].force_on_wheelset);
        [l[0] + r[0], l[1] + r[1], l[2] + r[2]]
    }
    /// Total moment about the wheelset centre, N·m.
    pub fn total_moment(&self) -> [f64; 3] {
        let (l, r) = (&self.wheels[0].moment_on_wheelset, &self.wheels[1].moment_on_wheelset);
        [l[0] + r[0], l[1] + r[1], l[2] + r[2]]
    }
}
