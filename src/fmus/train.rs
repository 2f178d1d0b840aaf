//! The train unit (`train.fmu`): the train model ([`TrainModel`]) behind the coupling interface.
//!
//! The variable table in [`description`] is the single source of truth: `modelDescription/train.xml`
//! is generated from it, and the value references below are the only place the numbers appear.
//!
//! | vr | variables |
//! |---|---|
//! | 0 | `time` |
//! | 1–12 | parameters `speed`, `x_start`, `train.file`, `irregularity.seed`, `irregularity.peak`, `irregularity.file`, `irregularity.level`, `friction`, `time_step`, `hht_alpha`, `contact.model`, `contact.conicity` |
//! | 20, 21 | inputs `ground.ay`, `ground.az` |
//! | 30–33 | outputs `train.Q0`, `max.nadal`, `max.prudhomme`, `max.unloading` |
//! | 40 + c | input `car[c].wind.u` |
//! | 60 + b | output `bogie[b].unloading` |
//! | 100·k + 0 | output `wheelset[k].x` |
//! | 100·k + 1..4, 5..8 | outputs `wheelset[k].{left,right}.{Fx,Fy,Fz,Mx}` |
//! | 100·k + 10..15, 20..25 | inputs `wheelset[k].{left,right}.{uy,uz,rx,vy,vz,wx}` |
//! | 100·k + 30..34, 40..44 | outputs `wheelset[k].{left,right}.{Q,Y,nadal,dy,dz}` |
//! | 100·k + 50 | output `wheelset[k].prudhomme` |
//!
//! The unit has room for [`WHEELSETS`] wheelsets ([`CARS`] cars of four); a train file with fewer
//! leaves the rest absent: at `x = ` [`ABSENT_X`] (off every structure) with zero forces.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::interface::{names, RailMotion, Side};
use crate::fmi::{
    ByteReader, ByteWriter, DefaultExperiment, FmuModel, ModelDescription, ModelError, StateError, Unit, UnitDefinition,
    Value, Variability, Variable,
};
use crate::track::{GermanPsd, Irregularity, IrregularitySettings};
use crate::vehicle::aero::{resolve_aero_table, AeroTable, CarAero};
use crate::vehicle::definition::{resolve_train_file, Car, TrainDefinition};
use crate::vehicle::{ConicalContact, ContactLaw, TrainInputs, TrainModel, TrainSettings};

/// Number of wheelsets K of the packaged unit: 16 (four cars of two bogies with two wheelsets), the
/// same as the bridge unit.
pub const WHEELSETS: usize = 16;
/// Number of cars with a wind input.
pub const CARS: usize = 4;
/// Number of bogies with an unloading output.
pub const BOGIES: usize = 2 * CARS;
pub use crate::interface::ABSENT_X;
/// Train file used when `train.file` is not set: four Shinkansen-type cars.
pub const DEFAULT_TRAIN: &str = "shinkansen_4car";

/// `instantiationToken` of the train unit; changes whenever the variable table changes.
pub const TOKEN: &str = "{3e9b7c12-6d4a-4f8e-9b21-7a5c0d8e4f36}";

/// The train unit, as registered in [`crate::fmus::UNITS`].
pub const UNIT: Unit = Unit { model_identifier: "train", instantiation_token: TOKEN, description, create };

const VR_SPEED: u32 = 1;
const VR_X_START: u32 = 2;
const VR_TRAIN_FILE: u32 = 3;
const VR_SEED: u32 = 4;
const VR_PEAK: u32 = 5;
const VR_IRR_FILE: u32 = 6;
const VR_IRR_LEVEL: u32 = 7;
const VR_FRICTION: u32 = 8;
const VR_TIME_STEP: u32 = 9;
const VR_HHT: u32 = 10;
const VR_CONTACT_MODEL: u32 = 11;
const VR_CONICITY: u32 = 12;
const VR_GROUND_AY: u32 = 20;
const VR_GROUND_AZ: u32 = 21;
const VR_Q0: u32 = 30;
const VR_MAX_NADAL: u32 = 31;
const VR_MAX_PRUDHOMME: u32 = 32;
const VR_MAX_UNLOADING: u32 = 33;
const VR_WIND: u32 = 40;
const VR_UNLOADING: u32 = 60;
const VR_WHEELSET: u32 = 100;
const OFF_FORCE: [u32; 2] = [1, 5];
const OFF_MOTION: [u32; 2] = [10, 20];
const OFF_WHEEL: [u32; 2] = [30, 40];
const OFF_PRUDHOMME: u32 = 50;
const WHEEL_QUANTITIES: [&str; 5] = ["Q", "Y", "nadal", "dy", "dz"];

/// Value reference of `wheelset[k].x` (k from 1).
pub fn vr_wheelset_x(k: usize) -> u32 {
    VR_WHEELSET * k as u32
}
/// Value reference of `wheelset[k].<side>.<Fx|Fy|Fz|Mx>`.
pub fn vr_force(k: usize, side: Side, q: usize) -> u32 {
    vr_wheelset_x(k) + OFF_FORCE[side.index()] + q as u32
}
/// Value reference of `wheelset[k].<side>.<uy|uz|rx|vy|vz|wx>`.
pub fn vr_motion(k: usize, side: Side, q: usize) -> u32 {
    vr_wheelset_x(k) + OFF_MOTION[side.index()] + q as u32
}
/// Value reference of `wheelset[k].<side>.<Q|Y|nadal|dy|dz>` (`q` index in that list).
pub fn vr_wheel(k: usize, side: Side, q: usize) -> u32 {
    vr_wheelset_x(k) + OFF_WHEEL[side.index()] + q as u32
}
/// Value reference of `wheelset[k].prudhomme`.
pub fn vr_prudhomme(k: usize) -> u32 {
    vr_wheelset_x(k) + OFF_PRUDHOMME
}
/// Value reference of `car[c].wind.u` (c from 1).
pub fn vr_wind(c: usize) -> u32 {
    VR_WIND + c as u32
}
/// Value reference of `bogie[b].unloading` (b from 1).
pub fn vr_unloading(b: usize) -> u32 {
    VR_UNLOADING + b as u32
}

/// Unit parameters with their defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainUnitParams {
    /// Running speed, m/s. Default 350 km/h (seed paper).
    pub speed: f64,
    /// `wheelset[1].x` at t = 0, m. Default 0.
    pub x_start: f64,
    /// Train file: resource name (`shinkansen`, `shinkansen_4car`, ...) or path.
    pub train_file: String,
    /// Irregularity seed.
    pub seed: i32,
    /// Irregularity peak, m; 0 = perfect track.
    pub peak: f64,
    /// Irregularity CSV file; empty = synthesise.
    pub irregularity_file: String,
    /// Spectrum level: `low` or `high` disturbance.
    pub level: String,
    /// Friction coefficient; < 0 = the train file's value.
    pub friction: f64,
    /// Largest internal time step, s.
    pub time_step: f64,
    /// HHT-α.
    pub hht_alpha: f64,
    /// Contact model: `profiles` (contact library) or `conical` (linearised wheelset).
    pub contact_model: String,
    /// Conicity of the `conical` model, 1.
    pub conicity: f64,
}

impl Default for TrainUnitParams {
    fn default() -> Self {
        let s = TrainSettings::default();
        Self {
            speed: s.speed,
            x_start: s.x_start,
            train_file: DEFAULT_TRAIN.into(),
            seed: 1,
            peak: 0.0,
            irregularity_file: String::new(),
            level: "low".into(),
            friction: -1.0,
            time_step: s.max_step,
            hht_alpha: s.hht_alpha,
            contact_model: "profiles".into(),
            conicity: 0.15,
        }
    }
}

fn float_param(name: &str, vr: u32, start: f64, unit: Option<&'static str>, min: Option<f64>, max: Option<f64>, text: &str) -> Variable {
    let mut v = Variable::parameter(name, vr, Value::Float64(start), Variability::Fixed).bounds(min, max).describe(text);
    v.unit = unit;
    v
}

fn string_param(name: &str, vr: u32, start: &str, text: &str) -> Variable {
    Variable::parameter(name, vr, Value::String(start.into()), Variability::Fixed).describe(text)
}

const FORCE_UNITS: [&str; 4] = ["N", "N", "N", "N.m"];
const MOTION_UNITS: [&str; 6] = ["m", "m", "rad", "m/s", "m/s", "rad/s"];

/// The train unit's model description.
pub fn description() -> ModelDescription {
    let p = TrainUnitParams::default();
    let mut vars = vec![
        Variable::time(0),
        float_param("speed", VR_SPEED, p.speed, Some("m/s"), Some(0.0), Some(200.0), "Running speed (constant), m/s (default 350 km/h, seed paper)"),
        float_param("x_start", VR_X_START, p.x_start, Some("m"), None, None, "Position of wheelset 1 at t = 0 in the track frame, m"),
        string_param("train.file", VR_TRAIN_FILE, &p.train_file, "Train definition: a name in resources/trains (shinkansen, shinkansen_4car, sprung_mass, moving_force) or a path to a TOML file"),
        Variable::parameter("irregularity.seed", VR_SEED, Value::Int32(p.seed), Variability::Fixed)
            .bounds(Some(0.0), None)
            .describe("Seed of the irregularity phases (SplitMix64)"),
        float_param("irregularity.peak", VR_PEAK, p.peak, Some("m"), Some(0.0), Some(0.05), "Peak of each synthesised irregularity, m; 0 = perfect track (2.5 mm regular operation limit, 4.5 mm EN 13848-5 alert limit)"),
        string_param("irregularity.file", VR_IRR_FILE, &p.irregularity_file, "CSV file x,vertical,alignment,cross_level,gauge (m) used instead of the synthesis; empty = synthesise"),
        string_param("irregularity.level", VR_IRR_LEVEL, &p.level, "German high-speed spectrum: low or high disturbance (DATA.md 7)"),
        float_param("friction", VR_FRICTION, p.friction, None, Some(-1.0), Some(1.0), "Wheel-rail friction coefficient, 1; negative = the train file's value (0.3)"),
        float_param("time_step", VR_TIME_STEP, p.time_step, Some("s"), Some(1e-6), Some(0.1), "Largest internal time step, s (default 1 ms); a communication step is split into equal sub-steps no longer than this"),
        float_param("hht_alpha", VR_HHT, p.hht_alpha, None, Some(-1.0 / 3.0), Some(0.0), "HHT-alpha parameter in [-1/3, 0]; 0 = Newmark average acceleration (default -0.05)"),
        string_param("contact.model", VR_CONTACT_MODEL, &p.contact_model, "profiles: real wheel and rail profiles with tread and flange contact (contact library); conical: linearised conical wheelset"),
        float_param("contact.conicity", VR_CONICITY, p.conicity, None, Some(0.0), Some(1.0), "Conicity of the conical contact model, 1 (unused with profiles)"),
        Variable::input("ground.ay", VR_GROUND_AY, 0.0).unit("m/s2").describe("Lateral ground acceleration (uniform seismic excitation), m/s2"),
        Variable::input("ground.az", VR_GROUND_AZ, 0.0).unit("m/s2").describe("Vertical ground acceleration (uniform seismic excitation), m/s2"),
        Variable::output("train.Q0", VR_Q0).unit("N").describe("Static wheel load of car 1, N"),
        Variable::output("max.nadal", VR_MAX_NADAL).describe("Largest Nadal factor of any wheel since t = 0, 1"),
        Variable::output("max.prudhomme", VR_MAX_PRUDHOMME).describe("Largest Prud'homme factor of any wheelset since t = 0, 1"),
        Variable::output("max.unloading", VR_MAX_UNLOADING).describe("Largest unloading factor of any bogie since t = 0, 1"),
    ];
    for c in 1..=CARS {
        vars.push(
            Variable::input(format!("car[{c}].wind.u"), vr_wind(c), 0.0)
                .unit("m/s")
                .describe(format!("Crosswind speed normal to the track at car {c}, m/s, positive blowing towards +y (left)")),
        );
    }
    for b in 1..=BOGIES {
        vars.push(
            Variable::output(format!("bogie[{b}].unloading"), vr_unloading(b))
                .describe(format!("Unloading factor 1 - (Qi + Qj)/(2 Q0) of bogie {b}, 1")),
        );
    }
    let wheel_units: [Option<&'static str>; 5] = [Some("N"), Some("N"), None, Some("m"), Some("m")];
    let wheel_words = [
        "vertical wheel-rail contact force, positive pressing",
        "lateral wheel-rail contact force on the rail, positive to the left",
        "Nadal factor Y/Q with Y positive pushing this rail outwards",
        "wheel-to-rail lateral relative displacement (wheelset minus rail)",
        "wheel-to-rail vertical relative displacement at the nominal contact point, positive lifted",
    ];
    for k in 1..=WHEELSETS {
        vars.push(
            Variable::output(names::wheelset_x(k), vr_wheelset_x(k))
                .unit("m")
                .describe(format!("Longitudinal position of wheelset {k}'s contact points in the track frame, m")),
        );
        for side in Side::BOTH {
            for (q, name) in names::FORCE_QUANTITIES.iter().enumerate() {
                vars.push(
                    Variable::output(names::wheelset_side(k, side, name), vr_force(k, side, q))
                        .unit(FORCE_UNITS[q])
                        .describe(format!("Force of wheelset {k}'s {} wheel on its rail, {name}, reduced to the rail reference point", side.name())),
                );
            }
        }
        for side in Side::BOTH {
            for (q, name) in names::MOTION_QUANTITIES.iter().enumerate() {
                vars.push(
                    Variable::input(names::wheelset_side(k, side, name), vr_motion(k, side, q), 0.0)
                        .unit(MOTION_UNITS[q])
                        .describe(format!("Rail motion {name} of the {} rail's reference point at wheelset {k}, relative to the ground", side.name())),
                );
            }
        }
        for side in Side::BOTH {
            for (q, name) in WHEEL_QUANTITIES.iter().enumerate() {
                let mut v = Variable::output(names::wheelset_side(k, side, name), vr_wheel(k, side, q))
                    .describe(format!("Wheelset {k}, {} wheel: {}", side.name(), wheel_words[q]));
                v.unit = wheel_units[q];
                vars.push(v);
            }
        }
        vars.push(
            Variable::output(format!("wheelset[{k}].prudhomme"), vr_prudhomme(k))
                .describe(format!("Prud'homme factor |sum Y|/(10 kN + 2 Q0/3) of wheelset {k}, 1")),
        );
    }
    ModelDescription {
        model_name: "train".into(),
        model_identifier: "train",
        instantiation_token: TOKEN,
        description: format!(
            "Railway vehicles of rigid bodies with 3-D suspensions, wheel-rail contact, track irregularities, crosswind and running-safety criteria, {WHEELSETS} wheelsets (railbridge coupling interface v1)"
        ),
        version: "1.0".into(),
        units: units(),
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 }),
        variables: vars,
    }
}

fn units() -> Vec<UnitDefinition> {
    vec![
        UnitDefinition::new("s", &[("s", 1)]),
        UnitDefinition::new("m", &[("m", 1)]),
        UnitDefinition::new("rad", &[("rad", 1)]),
        UnitDefinition::new("m/s", &[("m", 1), ("s", -1)]),
        UnitDefinition::new("rad/s", &[("rad", 1), ("s", -1)]),
        UnitDefinition::new("m/s2", &[("m", 1), ("s", -2)]),
        UnitDefinition::new("N", &[("kg", 1), ("m", 1), ("s", -2)]),
        UnitDefinition::new("N.m", &[("kg", 1), ("m", 2), ("s", -2)]),
    ]
}

/// Build the contact law for a train: the contact library with the train file's profiles, or the
/// conical law.
pub fn contact_law(def: &TrainDefinition, model: &str, friction: Option<f64>, conicity: f64) -> Result<Arc<dyn ContactLaw>, String> {
    let (r0, e) = def
        .cars
        .iter()
        .find_map(|c| match c {
            Car::Full(f) => Some((f.wheelset.r0, f.wheelset.contact_half_distance)),
            _ => None,
        })
        .unwrap_or((0.43, 0.75));
    match model {
        "conical" => {
            let mut law = ConicalContact::typical(r0, e, conicity);
            law.friction = friction.unwrap_or(def.contact.friction);
            Ok(Arc::new(law))
        }
        "profiles" => crate::vehicle::profile_contact::law_for(def, friction).map_err(|e| e.to_string()),
        other => Err(format!("contact.model: expected `profiles` or `conical`, found `{other}`")),
    }
}

/// The train unit's model.
pub struct TrainUnit {
    resources: Option<PathBuf>,
    params: TrainUnitParams,
    inputs: TrainInputs,
    model: Option<TrainModel>,
    stale: bool,
    initialized: bool,
    start_time: f64,
}

fn create(resources: Option<&Path>) -> Result<Box<dyn FmuModel>, ModelError> {
    Ok(Box::new(TrainUnit::new(resources)))
}

fn float(v: &Value) -> Result<f64, ModelError> {
    match v {
        Value::Float64(x) => Ok(*x),
        other => Err(ModelError::new(format!("expected a Float64 but got {other}"))),
    }
}

fn string(v: &Value) -> Result<String, ModelError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        other => Err(ModelError::new(format!("expected a String but got {other}"))),
    }
}

impl TrainUnit {
    /// A unit with default parameters; `resources` is the FMU's resources folder.
    pub fn new(resources: Option<&Path>) -> Self {
        Self {
            resources: resources.map(Path::to_path_buf),
            params: TrainUnitParams::default(),
            inputs: TrainInputs::zeros(WHEELSETS, CARS),
            model: None,
            stale: true,
            initialized: false,
            start_time: 0.0,
        }
    }

    /// The train model these parameters describe, in static equilibrium on undeformed rails: exactly
    /// the model the unit builds at initialization. The monolithic reference uses it, so that it solves
    /// the same train as the co-simulation.
    pub fn build_model(resources: Option<&Path>, params: TrainUnitParams) -> Result<TrainModel, ModelError> {
        let mut unit = Self::new(resources);
        unit.params = params;
        unit.build()
    }

    /// The train model built at initialization, for solvers that advance it in process (the
    /// monolithic reference); the unit's outputs are read from it afterwards.
    pub fn model_mut(&mut self) -> Option<&mut TrainModel> {
        if self.stale {
            return None;
        }
        self.model.as_mut()
    }

    /// Build the train model from the parameters (reads files, synthesises the track).
    fn build(&self) -> Result<TrainModel, ModelError> {
        let p = &self.params;
        let res = self.resources.as_deref();
        let path = resolve_train_file(&p.train_file, res).map_err(|e| ModelError::new(format!("train.file (vr {VR_TRAIN_FILE}): {e}")))?;
        let def = TrainDefinition::from_file(&path).map_err(|e| ModelError::new(format!("train.file (vr {VR_TRAIN_FILE}): {e}")))?;
        if def.wheelset_count() > WHEELSETS || def.cars.len() > CARS {
            return Err(ModelError::new(format!(
                "train.file (vr {VR_TRAIN_FILE}): expected at most {WHEELSETS} wheelsets in at most {CARS} cars, found {} wheelsets in {} cars in {}",
                def.wheelset_count(),
                def.cars.len(),
                path.display()
            )));
        }
        let mut aero = Vec::new();
        for car in &def.cars {
            let a = match car {
                Car::Full(f) => match &f.aero {
                    Some(a) => {
                        let file = resolve_aero_table(&a.table, &path, res)
                            .map_err(|e| ModelError::new(format!("train.file: {}: car {}: {e}", path.display(), f.name)))?;
                        let table = AeroTable::from_file(&file).map_err(|e| ModelError::new(e.to_string()))?;
                        Some(CarAero { area: a.area, height: a.height, air_density: a.air_density, table })
                    }
                    None => None,
                },
                _ => None,
            };
            aero.push(a);
        }
        let friction = (p.friction >= 0.0).then_some(p.friction);
        let law = contact_law(&def, &p.contact_model, friction, p.conicity).map_err(|e| ModelError::new(format!("contact.model (vr {VR_CONTACT_MODEL}): {e}")))?;
        let half = def
            .cars
            .iter()
            .find_map(|c| match c {
                Car::Full(f) => Some(f.wheelset.contact_half_distance),
                _ => None,
            })
            .unwrap_or(0.75);
        let irregularity = if !p.irregularity_file.is_empty() {
            let file = PathBuf::from(&p.irregularity_file);
            let file = if file.is_file() {
                file
            } else {
                res.map(|r| r.join(&p.irregularity_file)).filter(|f| f.is_file()).unwrap_or(file)
            };
            Some(Arc::new(Irregularity::from_csv(&file, half).map_err(|e| ModelError::new(format!("irregularity.file (vr {VR_IRR_FILE}): {e}")))?))
        } else if p.peak > 0.0 {
            let psd = match p.level.as_str() {
                "low" => GermanPsd::low(),
                "high" => GermanPsd::high(),
                other => {
                    return Err(ModelError::new(format!("irregularity.level (vr {VR_IRR_LEVEL}): expected `low` or `high`, found `{other}`")))
                }
            };
            let s = IrregularitySettings { psd: GermanPsd { b: half, ..psd }, seed: p.seed as u64, peak: Some(p.peak), ..Default::default() };
            Some(Arc::new(Irregularity::synthesize(&s).map_err(|e| ModelError::new(e.to_string()))?))
        } else {
            None
        };
        let settings = TrainSettings {
            speed: p.speed,
            x_start: p.x_start + p.speed * self.start_time,
            max_step: p.time_step,
            hht_alpha: p.hht_alpha,
            ..Default::default()
        };
        let mut model = TrainModel::new(def, settings, law, irregularity, aero).map_err(|e| ModelError::new(e.to_string()))?;
        model.initialize(self.model_inputs(&model)).map_err(|e| ModelError::new(format!("static equilibrium: {e}")))?;
        Ok(model)
    }

    /// The unit's inputs cut to the model's wheelsets and cars.
    fn model_inputs(&self, m: &TrainModel) -> TrainInputs {
        TrainInputs {
            rails: self.inputs.rails[..m.wheelset_count()].to_vec(),
            ground: self.inputs.ground,
            wind: self.inputs.wind[..m.car_count()].to_vec(),
        }
    }

    fn built(&mut self) -> Result<&TrainModel, ModelError> {
        if self.stale || self.model.is_none() {
            let m = self.build()?;
            self.model = Some(m);
            self.stale = false;
        }
        Ok(self.model.as_ref().expect("built above"))
    }

    fn write_params(&self, w: &mut ByteWriter) {
        let p = &self.params;
        for s in [&p.train_file, &p.irregularity_file, &p.level, &p.contact_model] {
            w.u64(s.len() as u64);
            w.bytes(s.as_bytes());
        }
        w.f64s(&[p.speed, p.x_start, p.seed as f64, p.peak, p.friction, p.time_step, p.hht_alpha, p.conicity]);
    }

    fn read_params(r: &mut ByteReader) -> Result<TrainUnitParams, StateError> {
        let mut strings = Vec::new();
        for _ in 0..4 {
            let n = r.u64()? as usize;
            let b = r.take(n)?;
            strings.push(
                String::from_utf8(b.to_vec()).map_err(|_| StateError::Field { field: "train parameter string", detail: "not UTF-8".into() })?,
            );
        }
        let f = r.f64s()?;
        if f.len() != 8 {
            return Err(StateError::Field { field: "train parameters", detail: format!("expected 8 values, found {}", f.len()) });
        }
        Ok(TrainUnitParams {
            train_file: strings[0].clone(),
            irregularity_file: strings[1].clone(),
            level: strings[2].clone(),
            contact_model: strings[3].clone(),
            speed: f[0],
            x_start: f[1],
            seed: f[2] as i32,
            peak: f[3],
            friction: f[4],
            time_step: f[5],
            hht_alpha: f[6],
            conicity: f[7],
        })
    }
}

fn motion_field(m: &mut RailMotion, q: u32) -> &mut f64 {
    match q {
        0 => &mut m.uy,
        1 => &mut m.uz,
        2 => &mut m.rx,
        3 => &mut m.vy,
        4 => &mut m.vz,
        _ => &mut m.wx,
    }
}

impl FmuModel for TrainUnit {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError> {
        let p = &mut self.params;
        let is_param = match vr {
            VR_SPEED => {
                p.speed = float(value)?;
                true
            }
            VR_X_START => {
                p.x_start = float(value)?;
                true
            }
            VR_TRAIN_FILE => {
                p.train_file = string(value)?;
                true
            }
            VR_SEED => {
                p.seed = match value {
                    Value::Int32(n) => *n,
                    other => return Err(ModelError::new(format!("irregularity.seed (vr {VR_SEED}): expected an Int32 but got {other}"))),
                };
                true
            }
            VR_PEAK => {
                p.peak = float(value)?;
                true
            }
            VR_IRR_FILE => {
                p.irregularity_file = string(value)?;
                true
            }
            VR_IRR_LEVEL => {
                p.level = string(value)?;
                true
            }
            VR_FRICTION => {
                p.friction = float(value)?;
                true
            }
            VR_TIME_STEP => {
                p.time_step = float(value)?;
                true
            }
            VR_HHT => {
                p.hht_alpha = float(value)?;
                true
            }
            VR_CONTACT_MODEL => {
                p.contact_model = string(value)?;
                true
            }
            VR_CONICITY => {
                p.conicity = float(value)?;
                true
            }
            VR_GROUND_AY => {
                self.inputs.ground.ay = float(value)?;
                false
            }
            VR_GROUND_AZ => {
                self.inputs.ground.az = float(value)?;
                false
            }
            v if (vr_wind(1)..=vr_wind(CARS)).contains(&v) => {
                self.inputs.wind[(v - VR_WIND - 1) as usize] = float(value)?;
                false
            }
            _ => {
                let k = (vr / VR_WHEELSET) as usize;
                let off = vr % VR_WHEELSET;
                if !(1..=WHEELSETS).contains(&k) || !(10..=15).contains(&off) && !(20..=25).contains(&off) {
                    return Err(ModelError::new(format!("vr {vr} is not settable")));
                }
                let side = if off < 20 { 0 } else { 1 };
                *motion_field(&mut self.inputs.rails[k - 1][side], off % 10) = float(value)?;
                false
            }
        };
        if is_param {
            self.stale = true;
        } else if !self.initialized {
            // Before initialization an input is the value at the start time: the static equilibrium
            // is found for it.
            self.stale = true;
        }
        Ok(())
    }

    fn get(&mut self, vr: u32) -> Result<Value, ModelError> {
        let p = &self.params;
        let f = |x: f64| Ok(Value::Float64(x));
        match vr {
            VR_SPEED => return f(p.speed),
            VR_X_START => return f(p.x_start),
            VR_TRAIN_FILE => return Ok(Value::String(p.train_file.clone())),
            VR_SEED => return Ok(Value::Int32(p.seed)),
            VR_PEAK => return f(p.peak),
            VR_IRR_FILE => return Ok(Value::String(p.irregularity_file.clone())),
            VR_IRR_LEVEL => return Ok(Value::String(p.level.clone())),
            VR_FRICTION => return f(p.friction),
            VR_TIME_STEP => return f(p.time_step),
            VR_HHT => return f(p.hht_alpha),
            VR_CONTACT_MODEL => return Ok(Value::String(p.contact_model.clone())),
            VR_CONICITY => return f(p.conicity),
            VR_GROUND_AY => return f(self.inputs.ground.ay),
            VR_GROUND_AZ => return f(self.inputs.ground.az),
            v if (vr_wind(1)..=vr_wind(CARS)).contains(&v) => return f(self.inputs.wind[(v - VR_WIND - 1) as usize]),
            _ => {}
        }
        let k = (vr / VR_WHEELSET) as usize;
        let off = vr % VR_WHEELSET;
        if (1..=WHEELSETS).contains(&k) && ((10..=15).contains(&off) || (20..=25).contains(&off)) {
            let m = &self.inputs.rails[k - 1][if off < 20 { 0 } else { 1 }];
            return f([m.uy, m.uz, m.rx, m.vy, m.vz, m.wx][(off % 10) as usize]);
        }
        let model = self.built()?;
        match vr {
            VR_Q0 => return f(model.q0(0)),
            VR_MAX_NADAL => return f(model.maxima().nadal),
            VR_MAX_PRUDHOMME => return f(model.maxima().prudhomme),
            VR_MAX_UNLOADING => return f(model.maxima().unloading),
            v if (vr_unloading(1)..=vr_unloading(BOGIES)).contains(&v) => {
                let b = (v - VR_UNLOADING - 1) as usize;
                return f(model.unloading().get(b).copied().unwrap_or(0.0));
            }
            _ => {}
        }
        if !(1..=WHEELSETS).contains(&k) {
            return Err(ModelError::new(format!("vr {vr} is unknown")));
        }
        let Some(w) = model.wheelsets().get(k - 1) else {
            // A wheelset the train file does not have.
            return match off {
                0 => f(ABSENT_X),
                1..=8 | 30..=34 | 40..=44 | 50 => f(0.0),
                _ => Err(ModelError::new(format!("vr {vr} is unknown"))),
            };
        };
        match off {
            0 => f(w.x),
            1..=8 => {
                let s = if off <= 4 { 0 } else { 1 };
                let r = &w.rails[s];
                f([r.fx, r.fy, r.fz, r.mx][((off - 1) % 4) as usize])
            }
            30..=34 | 40..=44 => {
                let s = if off < 40 { 0 } else { 1 };
                f([w.q[s], w.y[s], w.nadal[s], w.dy[s], w.dz[s]][(off % 10) as usize])
            }
            50 => f(w.prudhomme),
            _ => Err(ModelError::new(format!("vr {vr} is unknown"))),
        }
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), ModelError> {
        if self.start_time != start_time {
            self.start_time = start_time;
            self.stale = true;
        }
        self.built()?;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        let model = self.model.as_mut().ok_or_else(|| ModelError::new("the train model was not built"))?;
        let inputs = TrainInputs {
            rails: self.inputs.rails[..model.wheelset_count()].to_vec(),
            ground: self.inputs.ground,
            wind: self.inputs.wind[..model.car_count()].to_vec(),
        };
        model.step(h, inputs).map_err(|e| ModelError::new(e.to_string()))
    }

    fn save_state(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        self.write_params(&mut w);
        let mut flat = Vec::new();
        for r in &self.inputs.rails {
            for m in r {
                flat.extend([m.uy, m.uz, m.rx, m.vy, m.vz, m.wx]);
            }
        }
        flat.extend([self.inputs.ground.ay, self.inputs.ground.az]);
        flat.extend(self.inputs.wind.iter());
        w.f64s(&flat);
        w.bool(self.initialized);
        w.f64(self.start_time);
        match (&self.model, self.stale) {
            (Some(m), false) => {
                w.bool(true);
                w.f64s(&m.save_state());
            }
            _ => w.bool(false),
        }
        w.buf
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let err = |e: StateError| ModelError::new(format!("train state: {e}"));
        let mut r = ByteReader::new(bytes);
        let params = Self::read_params(&mut r).map_err(err)?;
        let flat = r.f64s().map_err(err)?;
        if flat.len() != 12 * WHEELSETS + 2 + CARS {
            return Err(ModelError::new(format!("train state: expected {} input values, found {}", 12 * WHEELSETS + 2 + CARS, flat.len())));
        }
        let initialized = r.bool().map_err(err)?;
        let start_time = r.f64().map_err(err)?;
        let has_model = r.bool().map_err(err)?;
        let model_state = if has_model { Some(r.f64s().map_err(err)?) } else { None };
        r.finish().map_err(err)?;
        let rebuild = params != self.params || start_time != self.start_time || self.model.is_none();
        self.params = params;
        self.start_time = start_time;
        let mut i = 0;
        for rail in self.inputs.rails.iter_mut() {
            for m in rail.iter_mut() {
                *m = RailMotion { uy: flat[i], uz: flat[i + 1], rx: flat[i + 2], vy: flat[i + 3], vz: flat[i + 4], wx: flat[i + 5] };
                i += 6;
            }
        }
        self.inputs.ground.ay = flat[i];
        self.inputs.ground.az = flat[i + 1];
        i += 2;
        for c in 0..CARS {
            self.inputs.wind[c] = flat[i + c];
        }
        self.initialized = initialized;
        match model_state {
            Some(s) => {
                if rebuild || self.stale {
                    self.model = Some(self.build()?);
                }
                self.stale = false;
                self.model.as_mut().expect("built").restore_state(&s).map_err(|e| ModelError::new(format!("train state: {e}")))?;
            }
            None => self.stale = true,
        }
        Ok(())
    }
}
