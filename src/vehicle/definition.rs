//! Train definitions read from TOML files (`resources/trains/*.toml`).
//!
//! A train is a list of cars, front first. A car is one of three kinds, chosen by which tables it has:
//! - a full car (`body`, `bogie`, `wheelset`, `primary`, `secondary`, optional dampers, anti-roll bar,
//!   aerodynamics): a car body, two bogies and four wheelsets, every body with 6 DOF;
//! - `sprung_mass`: a vertical-only validation vehicle (one mass on a spring–damper over one axle
//!   that follows the rail);
//! - `moving_force`: a vertical-only validation vehicle (constant axle loads, no dynamics).
//!
//! Geometry follows the seed paper's Fig. 2: longitudinal distances `a`, lateral distances `b`,
//! heights `h` measured upward from the top of the rail, `Lcp` (contact-point spacing) and `R0`.
//! Every field is documented in `docs/train-file.md` and in the shipped files.
//! All quantities are SI: m, kg, kg·m², N/m, N·s/m, N·m/rad.

use crate::datafile::{self, dotted, FieldError, Fields, NotFound};
use crate::profile::{RAIL_PROFILE_NAMES, WHEEL_PROFILE_NAMES};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A train file could not be read or is not valid.
#[derive(Debug, thiserror::Error)]
pub enum TrainFileError {
    /// The file could not be read.
    #[error("cannot read train file {file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML text does not parse or does not match the schema (unknown key, missing key, wrong
    /// type); the message carries the key and the line.
    #[error("train file {file}: {message}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// The parser's message (names the key and the line).
        message: String,
    },
    /// A value is out of range or the geometry is inconsistent.
    #[error("train file {file}: key `{key}`: {problem}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Dotted key path, e.g. `car[1].primary.kz`.
        key: String,
        /// What was expected and what was found.
        problem: String,
    },
}

fn default_count() -> usize {
    1
}
fn default_wheel_profile() -> String {
    "S1002".into()
}
fn default_rail_profile() -> String {
    "UIC60".into()
}
fn default_inclination() -> f64 {
    // 1:40 rail cant, standard in Europe (DATA.md §2).
    1.0 / 40.0
}
fn default_gauge() -> f64 {
    // Standard gauge, measured 14 mm below the crown (DATA.md §2).
    1.435
}
fn default_friction() -> f64 {
    // Dry steel on steel in service conditions; the usual design value of running-safety studies.
    0.3
}
fn default_air_density() -> f64 {
    // ISA sea level, 15 °C.
    1.225
}
fn default_aero_table() -> String {
    "default.csv".into()
}

/// Wheel–rail contact settings shared by every car of the train.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSettings {
    /// Wheel profile: one of [`WHEEL_PROFILE_NAMES`] (`S1002`, EN 13715). Default S1002.
    #[serde(default = "default_wheel_profile")]
    pub wheel_profile: String,
    /// Rail profile: one of [`RAIL_PROFILE_NAMES`] (`UIC60` = `60E1`, EN 13674-1). Default UIC60.
    #[serde(default = "default_rail_profile")]
    pub rail_profile: String,
    /// Rail inclination towards the track centre, rad (tan of the cant). Default 1/40.
    #[serde(default = "default_inclination")]
    pub rail_inclination: f64,
    /// Track gauge, m. Default 1.435.
    #[serde(default = "default_gauge")]
    pub gauge: f64,
    /// Wheel–rail friction coefficient μ, 1, in [0, [`MAX_FRICTION`]]. Default 0.3.
    #[serde(default = "default_friction")]
    pub friction: f64,
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self {
            wheel_profile: default_wheel_profile(),
            rail_profile: default_rail_profile(),
            rail_inclination: default_inclination(),
            gauge: default_gauge(),
            friction: default_friction(),
        }
    }
}

/// Mass and principal inertias of a rigid body, and the height of its centre of gravity.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodyDef {
    /// Mass, kg.
    pub mass: f64,
    /// Roll inertia about the longitudinal axis through the centre of gravity, kg·m².
    pub ixx: f64,
    /// Pitch inertia about the lateral axis, kg·m².
    pub iyy: f64,
    /// Yaw inertia about the vertical axis, kg·m².
    pub izz: f64,
    /// Height of the centre of gravity above the top of the rail, m (paper's h).
    pub height: f64,
}

/// A bogie frame: a rigid body plus its position in the car.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BogieDef {
    /// Mass, kg.
    pub mass: f64,
    /// Roll inertia, kg·m².
    pub ixx: f64,
    /// Pitch inertia, kg·m².
    pub iyy: f64,
    /// Yaw inertia, kg·m².
    pub izz: f64,
    /// Height of the centre of gravity above the top of the rail, m.
    pub height: f64,
    /// Half the distance between the two bogie centres, m (paper's a_cb).
    pub half_distance: f64,
}

/// A wheelset: a rigid body, its position in the bogie, the wheel radius and the contact geometry.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WheelsetDef {
    /// Mass, kg.
    pub mass: f64,
    /// Roll inertia, kg·m².
    pub ixx: f64,
    /// Spin (polar) inertia about the axle, kg·m².
    pub iyy: f64,
    /// Yaw inertia, kg·m².
    pub izz: f64,
    /// Half the wheelbase of a bogie, m (paper's a_bg).
    pub half_wheelbase: f64,
    /// Nominal rolling radius R0, m; the wheelset centre is at this height above the rail top.
    pub r0: f64,
    /// Half the lateral distance between the nominal contact points, m (Lcp/2, e in Klingel's formula).
    pub contact_half_distance: f64,
}

/// A suspension stage: one spring–damper in three directions on each side (per axle box for the
/// primary stage, per bogie side for the secondary stage). Stiffness and damping are per element.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SuspensionDef {
    /// Longitudinal stiffness, N/m.
    pub kx: f64,
    /// Lateral stiffness, N/m.
    pub ky: f64,
    /// Vertical stiffness, N/m.
    pub kz: f64,
    /// Longitudinal damping, N·s/m.
    #[serde(default)]
    pub cx: f64,
    /// Lateral damping, N·s/m.
    #[serde(default)]
    pub cy: f64,
    /// Vertical damping, N·s/m.
    #[serde(default)]
    pub cz: f64,
    /// Half the lateral distance between the left and right elements, m (paper's b).
    pub half_spacing: f64,
    /// Height of the attachment point above the rail top, m (paper's h).
    pub height: f64,
}

/// A pair of single-direction dampers (one per side) between a bogie and the car body.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DamperDef {
    /// Damping per damper, N·s/m.
    pub c: f64,
    /// Half the lateral distance between the two dampers, m.
    pub half_spacing: f64,
    /// Height of the dampers above the rail top, m.
    pub height: f64,
}

/// An anti-roll bar between each bogie and the car body.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AntiRollBarDef {
    /// Roll stiffness per bogie, N·m/rad, on the relative roll of car body and bogie.
    pub stiffness: f64,
}

/// Aerodynamic data of a car (crosswind).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AeroDef {
    /// Reference area A, m² (EN 14067-6 uses 10 m²).
    pub area: f64,
    /// Reference height H for the roll moment, m (EN 14067-6 uses 3 m).
    pub height: f64,
    /// Coefficient table: a name in the resources folder's `aero/`, or a path (relative to the train
    /// file's folder). Default `default.csv`.
    #[serde(default = "default_aero_table")]
    pub table: String,
    /// Air density ρ, kg/m³. Default 1.225 (ISA sea level).
    #[serde(default = "default_air_density")]
    pub air_density: f64,
}

/// A vertical-only sprung mass on one axle (Biggs; Yang & Wu): the axle follows the rail.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SprungMassDef {
    /// Sprung mass Mv, kg.
    pub mass: f64,
    /// Suspension stiffness kv, N/m.
    pub stiffness: f64,
    /// Suspension damping cv, N·s/m.
    #[serde(default)]
    pub damping: f64,
    /// Unsprung (axle) mass moving with the rail, kg; its weight and inertia load the rail.
    #[serde(default)]
    pub unsprung_mass: f64,
}

/// A vertical-only set of constant axle loads.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MovingForceDef {
    /// Load per axle, N (downward, shared equally by the two rails).
    pub axle_load: f64,
    /// Number of axles, ≥ 1.
    pub axles: usize,
    /// Distance between consecutive axles, m.
    #[serde(default)]
    pub axle_spacing: f64,
}

/// One car as written in the file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CarDef {
    /// Name for messages and outputs.
    pub name: String,
    /// How many identical consecutive cars this entry stands for. Default 1.
    #[serde(default = "default_count")]
    pub count: usize,
    /// Distance between the centre of this car and the centre of the next one (coupled length), m.
    pub length: f64,
    /// Car body.
    pub body: Option<BodyDef>,
    /// Bogie frames (both alike).
    pub bogie: Option<BogieDef>,
    /// Wheelsets (all four alike).
    pub wheelset: Option<WheelsetDef>,
    /// Primary suspension, per axle box.
    pub primary: Option<SuspensionDef>,
    /// Secondary suspension, per bogie side.
    pub secondary: Option<SuspensionDef>,
    /// Secondary lateral dampers (one per side of each bogie), optional.
    pub lateral_damper: Option<DamperDef>,
    /// Yaw dampers (longitudinal, one per side of each bogie), optional.
    pub yaw_damper: Option<DamperDef>,
    /// Anti-roll bar per bogie, optional.
    pub anti_roll_bar: Option<AntiRollBarDef>,
    /// Aerodynamic data, optional (no wind load without it).
    pub aero: Option<AeroDef>,
    /// Vertical-only sprung-mass vehicle instead of a full car.
    pub sprung_mass: Option<SprungMassDef>,
    /// Vertical-only moving forces instead of a full car.
    pub moving_force: Option<MovingForceDef>,
}

/// A train file as written.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainFile {
    /// Name of the train.
    pub name: String,
    /// Free text: where the data come from.
    #[serde(default)]
    pub description: String,
    /// Contact settings for every wheel.
    #[serde(default)]
    pub contact: ContactSettings,
    /// The cars, front first.
    pub car: Vec<CarDef>,
}

/// A validated full car: every table present and consistent.
#[derive(Debug, Clone, PartialEq)]
pub struct FullCar {
    /// Name.
    pub name: String,
    /// Car-centre spacing, m.
    pub length: f64,
    /// Car body.
    pub body: BodyDef,
    /// Bogies.
    pub bogie: BogieDef,
    /// Wheelsets.
    pub wheelset: WheelsetDef,
    /// Primary suspension (per axle box).
    pub primary: SuspensionDef,
    /// Secondary suspension (per bogie side).
    pub secondary: SuspensionDef,
    /// Secondary lateral dampers.
    pub lateral_damper: Option<DamperDef>,
    /// Yaw dampers.
    pub yaw_damper: Option<DamperDef>,
    /// Anti-roll bars.
    pub anti_roll_bar: Option<AntiRollBarDef>,
    /// Aerodynamics.
    pub aero: Option<AeroDef>,
}

impl FullCar {
    /// Total mass of the car, kg.
    pub fn total_mass(&self) -> f64 {
        self.body.mass + 2.0 * self.bogie.mass + 4.0 * self.wheelset.mass
    }
}

/// A validated car.
#[derive(Debug, Clone, PartialEq)]
pub enum Car {
    /// Car body, two bogies, four wheelsets.
    Full(Box<FullCar>),
    /// Vertical sprung mass on one axle; `length` is the car-centre spacing.
    SprungMass {
        /// Name.
        name: String,
        /// Car-centre spacing, m.
        length: f64,
        /// Data.
        data: SprungMassDef,
    },
    /// Constant axle loads; `length` is the car-centre spacing.
    MovingForce {
        /// Name.
        name: String,
        /// Car-centre spacing, m.
        length: f64,
        /// Data.
        data: MovingForceDef,
    },
}

impl Car {
    /// Number of wheelsets (axles) of the car.
    pub fn wheelsets(&self) -> usize {
        match self {
            Car::Full(_) => 4,
            Car::SprungMass { .. } => 1,
            Car::MovingForce { data, .. } => data.axles,
        }
    }
    /// Car-centre spacing, m.
    pub fn length(&self) -> f64 {
        match self {
            Car::Full(c) => c.length,
            Car::SprungMass { length, .. } | Car::MovingForce { length, .. } => *length,
        }
    }
    /// Name.
    pub fn name(&self) -> &str {
        match self {
            Car::Full(c) => &c.name,
            Car::SprungMass { name, .. } | Car::MovingForce { name, .. } => name,
        }
    }
    /// Longitudinal offsets of the wheelsets from the car centre, front first, m (positive forward).
    pub fn wheelset_offsets(&self) -> Vec<f64> {
        match self {
            Car::Full(c) => {
                let a = c.bogie.half_distance;
                let w = c.wheelset.half_wheelbase;
                vec![a + w, a - w, -a + w, -a - w]
            }
            Car::SprungMass { .. } => vec![0.0],
            Car::MovingForce { data, .. } => {
                let n = data.axles as f64;
                (0..data.axles)
                    .map(|i| (0.5 * (n - 1.0) - i as f64) * data.axle_spacing)
                    .collect()
            }
        }
    }
}

/// A validated train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainDefinition {
    /// Name.
    pub name: String,
    /// Description (data sources).
    pub description: String,
    /// Contact settings.
    pub contact: ContactSettings,
    /// Cars, front first, with `count` expanded.
    pub cars: Vec<Car>,
    /// Where the file came from (for messages and relative table paths).
    pub source: PathBuf,
}

impl TrainDefinition {
    /// Read and validate a train file.
    pub fn from_file(path: &Path) -> Result<Self, TrainFileError> {
        let text = datafile::read_text(path).map_err(|source| TrainFileError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parse and validate TOML text; `file` is used in messages.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, TrainFileError> {
        let raw: TrainFile = toml::from_str(text).map_err(|e| TrainFileError::Syntax {
            file: file.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        validate(raw, file)
    }

    /// Total number of wheelsets of the train.
    pub fn wheelset_count(&self) -> usize {
        self.cars.iter().map(Car::wheelsets).sum()
    }

    /// Longitudinal offset of every wheelset behind wheelset 1, m (first entry 0, increasing).
    pub fn wheelset_positions_behind_front(&self) -> Vec<f64> {
        let mut out = Vec::new();
        let mut centre = 0.0; // car centre, measured forward from the first car's centre
        for (i, car) in self.cars.iter().enumerate() {
            if i > 0 {
                centre -= 0.5 * (self.cars[i - 1].length() + car.length());
            }
            for off in car.wheelset_offsets() {
                out.push(centre + off);
            }
        }
        let front = out.first().copied().unwrap_or(0.0);
        out.iter().map(|x| front - x).collect()
    }
}

impl From<FieldError> for TrainFileError {
    fn from(e: FieldError) -> Self {
        let problem = e.problem();
        TrainFileError::Invalid { file: PathBuf::from(e.file), key: e.key, problem }
    }
}

/// Largest wheel–rail friction coefficient a train file accepts, 1 (the bound the train unit
/// declares for its `friction` parameter). Clean dry steel on steel reaches about 0.6; 1 leaves room
/// for sanded rails and sensitivity studies, and no physical wheel–rail pair exceeds it.
pub const MAX_FRICTION: f64 = 1.0;
/// Most cars of a train after `count` is expanded: 100. The longest passenger trains have 20 cars
/// and a 750 m European freight train about 50 wagons; the limit keeps a wrong `count` (1e12) from
/// allocating the cars before it is refused.
pub const MAX_CARS: usize = 100;
/// Most wheelsets (axles) of a train: 400, four per car of [`MAX_CARS`] (a 750 m freight train of
/// four-axle wagons has about 200).
pub const MAX_WHEELSETS: usize = 4 * MAX_CARS;
/// Largest |rail inclination| accepted, rad (the analytic UIC60 profile refuses larger cants; real
/// cants are 1:20 to 1:40, 0.05 to 0.025 rad).
pub const MAX_RAIL_INCLINATION: f64 = 0.2;

/// Plausible bounds of a train file's physical values. Each spans several orders of magnitude
/// around real rail vehicles (a 42 t Shinkansen car body, 1.8 t wheelsets, 2e6 kg·m² body inertias,
/// 4e7 N/m primary stiffness): a value outside is a typing error (1e300, 1e-300), and the
/// equations of motion would be singular or overflow with it.
pub mod bounds {
    /// Mass of a body (car body, bogie, wheelset, sprung mass), kg: [1 kg, 1000 t].
    pub const MASS: (f64, f64) = (1.0, 1.0e6);
    /// Principal inertia of a body, kg·m²: [0.01, 1e9].
    pub const INERTIA: (f64, f64) = (1.0e-2, 1.0e9);
    /// Stiffness of a suspension element, N/m (and an anti-roll bar, N·m/rad): [0, 1e11].
    pub const STIFFNESS: (f64, f64) = (0.0, 1.0e11);
    /// Viscous damping of a suspension element, N·s/m: [0, 1e9].
    pub const DAMPING: (f64, f64) = (0.0, 1.0e9);
    /// Heights, half distances, half spacings and radii inside a car, m: [1 mm, 50 m].
    pub const GEOMETRY: (f64, f64) = (1.0e-3, 50.0);
    /// Car-centre spacing, m: [1 m, 500 m].
    pub const CAR_LENGTH: (f64, f64) = (1.0, 500.0);
    /// Track gauge, m: [0.3 m, 3 m] (the narrowest and broadest gauges ever built lie inside).
    pub const GAUGE: (f64, f64) = (0.3, 3.0);
    /// Axle load of a moving force, N: [0, 1e7] (a 1000 t axle).
    pub const AXLE_LOAD: (f64, f64) = (0.0, 1.0e7);
    /// Aerodynamic reference area, m²: [0.01, 1000] (the reference height is a [`GEOMETRY`]).
    pub const AREA: (f64, f64) = (1.0e-2, 1.0e3);
    /// Air density, kg/m³: [0.01, 10].
    pub const AIR_DENSITY: (f64, f64) = (1.0e-2, 10.0);
}

fn within(f: &Fields, key: &str, v: f64, b: (f64, f64), unit: &str) -> Result<f64, FieldError> {
    f.within(key, v, b.0, b.1, unit)
}

/// The `[contact]` table: known profile names, gauge, inclination and friction within the bounds
/// the train unit declares.
fn check_contact(f: &Fields, ct: &ContactSettings) -> Result<(), FieldError> {
    f.known("contact.wheel_profile", &ct.wheel_profile, &WHEEL_PROFILE_NAMES)?;
    f.known("contact.rail_profile", &ct.rail_profile, &RAIL_PROFILE_NAMES)?;
    within(f, "contact.gauge", ct.gauge, bounds::GAUGE, "m")?;
    f.within("contact.friction", ct.friction, 0.0, MAX_FRICTION, "")?;
    f.magnitude_below("contact.rail_inclination", ct.rail_inclination, MAX_RAIL_INCLINATION, "rad")?;
    Ok(())
}

fn check_body(f: &Fields, p: &str, mass: f64, inertia: [f64; 3], height: f64) -> Result<(), FieldError> {
    within(f, &dotted(p, "mass"), mass, bounds::MASS, "kg")?;
    for (k, v) in ["ixx", "iyy", "izz"].iter().zip(inertia) {
        within(f, &dotted(p, k), v, bounds::INERTIA, "kg·m²")?;
    }
    within(f, &dotted(p, "height"), height, bounds::GEOMETRY, "m")?;
    Ok(())
}

fn check_suspension(f: &Fields, p: &str, s: &SuspensionDef) -> Result<(), FieldError> {
    for (k, v) in [("kx", s.kx), ("ky", s.ky), ("kz", s.kz)] {
        within(f, &dotted(p, k), v, bounds::STIFFNESS, "N/m")?;
    }
    for (k, v) in [("cx", s.cx), ("cy", s.cy), ("cz", s.cz)] {
        within(f, &dotted(p, k), v, bounds::DAMPING, "N·s/m")?;
    }
    within(f, &dotted(p, "half_spacing"), s.half_spacing, bounds::GEOMETRY, "m")?;
    within(f, &dotted(p, "height"), s.height, bounds::GEOMETRY, "m")?;
    if s.kz == 0.0 {
        return Err(f.error(dotted(p, "kz"), "a positive vertical stiffness (the car must be supported)", 0));
    }
    Ok(())
}

fn check_damper(f: &Fields, p: &str, d: &DamperDef) -> Result<(), FieldError> {
    within(f, &dotted(p, "c"), d.c, bounds::DAMPING, "N·s/m")?;
    within(f, &dotted(p, "half_spacing"), d.half_spacing, bounds::GEOMETRY, "m")?;
    within(f, &dotted(p, "height"), d.height, bounds::GEOMETRY, "m")?;
    Ok(())
}

fn missing(f: &Fields, p: &str, table: &str) -> FieldError {
    f.error(dotted(p, table), "a table: a full car needs body, bogie, wheelset, primary and secondary", "none")
}

/// Geometry of a full car: the wheelsets of a bogie must not reach the other bogie, the bogies must
/// fit in the car, the heights must stack wheelset < bogie < car body, and the contact points must
/// fit the gauge.
fn check_full_geometry(f: &Fields, p: &str, length: f64, c: &FullCar, gauge: f64) -> Result<(), FieldError> {
    let (w, bogie) = (&c.wheelset, &c.bogie);
    if w.half_wheelbase >= bogie.half_distance {
        return Err(f.error(
            dotted(p, "wheelset.half_wheelbase"),
            format!("a half wheelbase smaller than the bogie half distance {} m (inconsistent geometry)", bogie.half_distance),
            format!("{} m", w.half_wheelbase),
        ));
    }
    let outer = 2.0 * (bogie.half_distance + w.half_wheelbase);
    if outer >= length {
        return Err(f.error(
            dotted(p, "length"),
            format!("a car longer than its outer axles, which are {outer} m apart (inconsistent geometry)"),
            format!("{length} m"),
        ));
    }
    if !(bogie.height > 0.0 && c.body.height > bogie.height) {
        return Err(f.error(
            dotted(p, "body.height"),
            format!("a car body centre of gravity above the bogie's ({} m) (inconsistent geometry)", bogie.height),
            format!("{} m", c.body.height),
        ));
    }
    let lcp = 2.0 * w.contact_half_distance;
    if lcp > gauge + 0.2 || lcp < gauge {
        return Err(f.error(
            dotted(p, "wheelset.contact_half_distance"),
            format!("contact points between the gauge ({gauge} m) and the gauge + 0.2 m apart (inconsistent geometry)"),
            format!("{lcp} m apart"),
        ));
    }
    Ok(())
}

/// A full car: every table present, every value in range, the geometry consistent.
fn check_full_car(f: &Fields, p: &str, car: CarDef, ct: &ContactSettings) -> Result<Car, FieldError> {
    let body = car.body.ok_or_else(|| missing(f, p, "body"))?;
    let bogie = car.bogie.ok_or_else(|| missing(f, p, "bogie"))?;
    let wheelset = car.wheelset.ok_or_else(|| missing(f, p, "wheelset"))?;
    let primary = car.primary.ok_or_else(|| missing(f, p, "primary"))?;
    let secondary = car.secondary.ok_or_else(|| missing(f, p, "secondary"))?;
    check_body(f, &dotted(p, "body"), body.mass, [body.ixx, body.iyy, body.izz], body.height)?;
    check_body(f, &dotted(p, "bogie"), bogie.mass, [bogie.ixx, bogie.iyy, bogie.izz], bogie.height)?;
    let w = &wheelset;
    within(f, &format!("{p}.wheelset.mass"), w.mass, bounds::MASS, "kg")?;
    for (k, v) in [("ixx", w.ixx), ("iyy", w.iyy), ("izz", w.izz)] {
        within(f, &format!("{p}.wheelset.{k}"), v, bounds::INERTIA, "kg·m²")?;
    }
    for (k, v) in [("wheelset.r0", w.r0), ("wheelset.half_wheelbase", w.half_wheelbase), ("wheelset.contact_half_distance", w.contact_half_distance), ("bogie.half_distance", bogie.half_distance)] {
        within(f, &dotted(p, k), v, bounds::GEOMETRY, "m")?;
    }
    check_suspension(f, &dotted(p, "primary"), &primary)?;
    check_suspension(f, &dotted(p, "secondary"), &secondary)?;
    if let Some(d) = &car.lateral_damper {
        check_damper(f, &dotted(p, "lateral_damper"), d)?;
    }
    if let Some(d) = &car.yaw_damper {
        check_damper(f, &dotted(p, "yaw_damper"), d)?;
    }
    if let Some(a) = &car.anti_roll_bar {
        within(f, &format!("{p}.anti_roll_bar.stiffness"), a.stiffness, bounds::STIFFNESS, "N·m/rad")?;
    }
    if let Some(a) = &car.aero {
        within(f, &format!("{p}.aero.area"), a.area, bounds::AREA, "m²")?;
        within(f, &format!("{p}.aero.height"), a.height, bounds::GEOMETRY, "m")?;
        within(f, &format!("{p}.aero.air_density"), a.air_density, bounds::AIR_DENSITY, "kg/m³")?;
    }
    let full = FullCar {
        name: car.name,
        length: car.length,
        body,
        bogie,
        wheelset,
        primary,
        secondary,
        lateral_damper: car.lateral_damper,
        yaw_damper: car.yaw_damper,
        anti_roll_bar: car.anti_roll_bar,
        aero: car.aero,
    };
    check_full_geometry(f, p, full.length, &full, ct.gauge)?;
    Ok(Car::Full(Box::new(full)))
}

/// One `[[car]]` entry (without its `count`): exactly one kind, each checked.
fn check_car(f: &Fields, p: &str, car: CarDef, ct: &ContactSettings) -> Result<Car, FieldError> {
    within(f, &dotted(p, "length"), car.length, bounds::CAR_LENGTH, "m")?;
    let kinds = [car.body.is_some() || car.bogie.is_some() || car.wheelset.is_some(), car.sprung_mass.is_some(), car.moving_force.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if kinds != 1 {
        return Err(f.error(p, "exactly one kind of car (body/bogie/wheelset tables, sprung_mass or moving_force)", kinds));
    }
    if let Some(sm) = car.sprung_mass {
        within(f, &format!("{p}.sprung_mass.mass"), sm.mass, bounds::MASS, "kg")?;
        f.positive(&format!("{p}.sprung_mass.stiffness"), sm.stiffness)?;
        within(f, &format!("{p}.sprung_mass.stiffness"), sm.stiffness, bounds::STIFFNESS, "N/m")?;
        within(f, &format!("{p}.sprung_mass.damping"), sm.damping, bounds::DAMPING, "N·s/m")?;
        within(f, &format!("{p}.sprung_mass.unsprung_mass"), sm.unsprung_mass, (0.0, bounds::MASS.1), "kg")?;
        return Ok(Car::SprungMass { name: car.name, length: car.length, data: sm });
    }
    if let Some(mf) = car.moving_force {
        within(f, &format!("{p}.moving_force.axle_load"), mf.axle_load, bounds::AXLE_LOAD, "N")?;
        f.count(&format!("{p}.moving_force.axles"), mf.axles, 1, MAX_WHEELSETS, "the wheelsets of a train")?;
        within(f, &format!("{p}.moving_force.axle_spacing"), mf.axle_spacing, (0.0, bounds::CAR_LENGTH.1), "m")?;
        let span = (mf.axles as f64 - 1.0) * mf.axle_spacing;
        if span >= car.length {
            return Err(f.error(
                format!("{p}.moving_force.axle_spacing"),
                format!("axles spanning less than the car's length {} m (inconsistent geometry)", car.length),
                format!("axles spanning {span} m"),
            ));
        }
        return Ok(Car::MovingForce { name: car.name, length: car.length, data: mf });
    }
    check_full_car(f, p, car, ct)
}

fn validate(raw: TrainFile, file: &Path) -> Result<TrainDefinition, TrainFileError> {
    let name = file.display().to_string();
    let f = Fields::new(&name);
    f.non_empty("car", &raw.car, "[[car]] table")?;
    check_contact(&f, &raw.contact)?;
    let mut cars = Vec::new();
    let mut wheelsets = 0.0;
    for (i, car) in raw.car.into_iter().enumerate() {
        let p = format!("car[{}]", i + 1);
        // The limit is checked on the count as written, before the cars are expanded.
        let room = MAX_CARS - cars.len();
        let count = f.count(&dotted(&p, "count"), car.count, 1, room, &format!("a train has at most {MAX_CARS} cars, {} before this entry", cars.len()))?;
        let validated = check_car(&f, &p, car, &raw.contact)?;
        wheelsets += (validated.wheelsets() * count) as f64;
        f.derived_size(&dotted(&p, "count"), wheelsets, MAX_WHEELSETS, "a train with a number of wheelsets", "four per car of the longest train")?;
        cars.extend(std::iter::repeat_n(validated, count));
    }
    Ok(TrainDefinition { name: raw.name, description: raw.description, contact: raw.contact, cars, source: file.to_path_buf() })
}

/// Resolve a train name or path by the one rule of [`crate::datafile::resolve`]: a name
/// (`shinkansen`, `shinkansen.toml`) only in `<resources>/trains/`, a path as given.
pub fn resolve_train_file(name: &str, resources: Option<&Path>) -> Result<PathBuf, NotFound> {
    datafile::resolve(name, &datafile::TRAINS, resources, None)
}

/// The shipped train files of the source tree, for this crate's unit tests only.
#[cfg(test)]
pub(crate) fn shipped_trains_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources").join("trains")
}
