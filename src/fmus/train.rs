//! The train unit (`train.fmu`): the train model ([`TrainModel`]) behind the coupling interface.
//!
//! The variable table in [`description`] is the single source of truth: `modelDescription/train.xml`
//! is generated from it, and the value references below are the only place the numbers appear.
//!
//! | vr | variables |
//! |---|---|
//! | 0 | `time` |
//! | 1–13 | parameters `speed`, `x_start`, `train.file`, `irregularity.seed`, `irregularity.peak`, `irregularity.file`, `irregularity.level`, `friction`, `time_step`, `hht_alpha`, `contact.model`, `contact.conicity`, `threads` |
//! | 20, 21 | inputs `ground.ay`, `ground.az` |
//! | 30–33 | outputs `train.Q0`, `max.nadal`, `max.prudhomme`, `max.unloading` |
//! | 40 + c | input `car[c].wind.u` |
//! | 60 + b | output `bogie[b].unloading` |
//! | 70–76 | outputs `derailed`, `derailment.{wheelset,side,time,mechanism,dy,dz}` |
//! | 100·k + 0 | output `wheelset[k].x` |
//! | 100·k + 1..4, 5..8 | outputs `wheelset[k].{left,right}.{Fx,Fy,Fz,Mx}` |
//! | 100·k + 10..15, 20..25 | inputs `wheelset[k].{left,right}.{uy,uz,rx,vy,vz,wx}` |
//! | 100·k + 30..36, 40..46 | outputs `wheelset[k].{left,right}.{Q,Y,nadal,dy,dz,flange,Qpeak}` |
//! | 100·k + 50 | output `wheelset[k].prudhomme` |
//!
//! The unit has room for [`WHEELSETS`] wheelsets ([`CARS`] cars of four); a train file with fewer
//! leaves the rest absent: at `x = ` [`ABSENT_X`] (off every structure) with zero forces.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use super::layout::{self, WheelsetVar};
use super::table::{self, float, int, string, Param};
use crate::interface::{names, RailMotion, Side};
use crate::fmi::{DefaultExperiment, FmuModel, ModelDescription, ModelError, StateKey, Unit, UnitDefinition, Value, Variable};
use crate::track::{GermanPsd, Irregularity, IrregularitySettings};
use crate::vehicle::aero::{resolve_aero_table, AeroTable, CarAero};
use crate::vehicle::definition::{resolve_train_file, Car, TrainDefinition};
use crate::vehicle::train::{TrainSnapshot, TrainState};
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
pub const TOKEN: &str = "{3e9b7c12-6d4a-4f8e-9b21-7a5c0d8e4f38}";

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
const VR_THREADS: u32 = 13;
const VR_GROUND_AY: u32 = 20;
const VR_GROUND_AZ: u32 = 21;
const VR_Q0: u32 = 30;
const VR_MAX_NADAL: u32 = 31;
const VR_MAX_PRUDHOMME: u32 = 32;
const VR_MAX_UNLOADING: u32 = 33;
const VR_WIND: u32 = 40;
const VR_UNLOADING: u32 = 60;
/// `derailed`, then `derailment.wheelset`, `.side`, `.time`, `.mechanism`, `.dy`, `.dz`.
const VR_DERAILED: u32 = 70;
/// Names of the derailment outputs, from [`VR_DERAILED`] on.
pub const DERAILMENT_OUTPUTS: [&str; 7] =
    ["derailed", "derailment.wheelset", "derailment.side", "derailment.time", "derailment.mechanism", "derailment.dy", "derailment.dz"];
/// Offsets of `wheelset[k].<side>.Q` (by [`Side::index`]) in the wheelset block; `Y`, `nadal`, `dy`,
/// `dz`, `flange`, `Qpeak` follow.
const OFF_WHEEL: [u32; 2] = [30, 40];
const OFF_PRUDHOMME: u32 = 50;
const WHEEL_QUANTITIES: [&str; 7] = ["Q", "Y", "nadal", "dy", "dz", "flange", "Qpeak"];

/// Largest number of internal sub-steps one `fmi3DoStep` may take (communication step / `time_step`):
/// a step asking for more is refused with an error instead of running unboundedly long.
pub const MAX_SUBSTEPS: f64 = 100_000.0;

pub use layout::{vr_force, vr_motion, vr_wheelset_x};

/// Value reference of `wheelset[k].<side>.<Q|Y|nadal|dy|dz|flange|Qpeak>` (`q` index in that list).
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
    /// Threads the cars are stepped on ([`TrainSettings::threads`]): 1 serial, 0 one per core.
    pub threads: i32,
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
            threads: s.threads as i32,
        }
    }
}

macro_rules! float_row {
    ($name:literal, $vr:expr, $field:ident, $unit:expr, $min:expr, $max:expr, $text:literal) => {
        Param {
            name: $name,
            vr: $vr,
            unit: $unit,
            min: $min,
            max: $max,
            text: $text,
            get: |p| Value::Float64(p.$field),
            set: |p, v| {
                p.$field = float(v)?;
                Ok(())
            },
        }
    };
}

macro_rules! string_row {
    ($name:literal, $vr:expr, $field:ident, $text:literal) => {
        Param {
            name: $name,
            vr: $vr,
            unit: None,
            min: None,
            max: None,
            text: $text,
            get: |p| Value::String(p.$field.clone()),
            set: |p, v| {
                p.$field = string(v)?;
                Ok(())
            },
        }
    };
}

/// The parameters: the one table the model description, `set`, `get` and the state check read.
const PARAMS: [Param<TrainUnitParams>; 13] = [
    float_row!("speed", VR_SPEED, speed, Some("m/s"), Some(0.0), Some(200.0), "Running speed (constant), m/s (default 350 km/h, seed paper)"),
    float_row!("x_start", VR_X_START, x_start, Some("m"), None, None, "Position of wheelset 1 at t = 0 in the track frame, m"),
    string_row!("train.file", VR_TRAIN_FILE, train_file, "Train definition: a name in resources/trains (shinkansen, shinkansen_4car, sprung_mass, moving_force) or a path to a TOML file"),
    Param {
        name: "irregularity.seed",
        vr: VR_SEED,
        unit: None,
        min: Some(0.0),
        max: None,
        text: "Seed of the irregularity phases (SplitMix64)",
        get: |p| Value::Int32(p.seed),
        set: |p, v| {
            p.seed = int(v)?;
            Ok(())
        },
    },
    float_row!("irregularity.peak", VR_PEAK, peak, Some("m"), Some(0.0), Some(0.05), "Peak of each synthesised irregularity, m; 0 = perfect track (2.5 mm regular operation limit, 4.5 mm EN 13848-5 alert limit)"),
    string_row!("irregularity.file", VR_IRR_FILE, irregularity_file, "CSV file x,vertical,alignment,cross_level,gauge (m) used instead of the synthesis; empty = synthesise"),
    string_row!("irregularity.level", VR_IRR_LEVEL, level, "German high-speed spectrum: low or high disturbance (DATA.md 7)"),
    float_row!("friction", VR_FRICTION, friction, None, Some(-1.0), Some(1.0), "Wheel-rail friction coefficient, 1; negative = the train file's value (0.3)"),
    float_row!("time_step", VR_TIME_STEP, time_step, Some("s"), Some(1e-6), Some(0.1), "Largest internal time step, s (default 1 ms); a communication step is split into equal sub-steps no longer than this"),
    float_row!("hht_alpha", VR_HHT, hht_alpha, None, Some(-1.0 / 3.0), Some(0.0), "HHT-alpha parameter in [-1/3, 0]; 0 = Newmark average acceleration (default -0.05)"),
    string_row!("contact.model", VR_CONTACT_MODEL, contact_model, "profiles: real wheel and rail profiles with tread and flange contact (contact library); conical: linearised conical wheelset"),
    float_row!("contact.conicity", VR_CONICITY, conicity, None, Some(0.0), Some(1.0), "Conicity of the conical contact model, 1 (unused with profiles)"),
    Param {
        name: "threads",
        vr: VR_THREADS,
        unit: None,
        min: Some(0.0),
        max: Some(MAX_THREADS as f64),
        text: "Threads the cars are stepped on: 1 = one after the other (default; keep it when running one process per core), 0 = one per core, n = at most n; the results do not depend on it",
        get: |p| Value::Int32(p.threads),
        set: |p, v| {
            p.threads = int(v)?;
            Ok(())
        },
    },
];

/// Largest value of the `threads` parameter.
pub const MAX_THREADS: i32 = 256;

const FORCE_UNITS: [&str; 4] = ["N", "N", "N", "N.m"];
const MOTION_UNITS: [&str; 6] = ["m", "m", "rad", "m/s", "m/s", "rad/s"];

table::variable_table!(build_description);

fn build_description() -> ModelDescription {
    let p = TrainUnitParams::default();
    let mut vars = table::leading_variables(&PARAMS, &p, VR_GROUND_AY, VR_GROUND_AZ);
    vars.extend([
        Variable::output("train.Q0", VR_Q0).unit("N").describe("Static wheel load of car 1, N"),
        Variable::output("max.nadal", VR_MAX_NADAL).describe("Largest Nadal factor of any wheel since t = 0, 1"),
        Variable::output("max.prudhomme", VR_MAX_PRUDHOMME).describe("Largest Prud'homme factor of any wheelset since t = 0, 1"),
        Variable::output("max.unloading", VR_MAX_UNLOADING).describe("Largest unloading factor of any bogie since t = 0, 1"),
    ]);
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
    vars.extend(derailment_variables());
    let wheel_units: [Option<&'static str>; 7] = [Some("N"), Some("N"), None, Some("m"), Some("m"), None, Some("N")];
    let wheel_words = [
        "vertical wheel-rail contact force, positive pressing",
        "lateral wheel-rail contact force on the rail, positive to the left",
        "Nadal factor Y/Q with Y positive pushing this rail outwards",
        "wheel-to-rail lateral relative displacement (wheelset minus rail)",
        "wheel-to-rail vertical relative displacement at the nominal contact point, positive lifted",
        "1 when a flange point of the wheel carries load, else 0",
        "largest vertical contact force over the internal sub-steps of the last step (the landing peak a step-end value misses)",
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

/// The derailment outputs (Float64, so that every master and recorder reads them like the criteria).
fn derailment_variables() -> Vec<Variable> {
    let words = [
        "1 once a wheel has derailed (flange climb, lateral displacement beyond the flange, or wheel lift), else 0",
        "Wheelset of the first derailment (from 1; 0 while none)",
        "Side of the first derailed wheel: +1 left, -1 right (0 while none)",
        "Time of the first derailment, s (0 while none)",
        "Mechanism of the first derailment: 1 flange climb, 2 lateral displacement beyond the flange, 3 wheel lift (0 while none)",
        "Wheel-to-rail lateral displacement of the derailed wheel then, m",
        "Wheel-to-rail vertical displacement of the derailed wheel then, m",
    ];
    let units = [None, None, None, Some("s"), None, Some("m"), Some("m")];
    (0..DERAILMENT_OUTPUTS.len())
        .map(|i| {
            let mut v = Variable::output(DERAILMENT_OUTPUTS[i], VR_DERAILED + i as u32).describe(words[i]);
            v.unit = units[i];
            v
        })
        .collect()
}

/// The value of derailment output `i` (of [`DERAILMENT_OUTPUTS`]) for the model's first derailment.
fn derailment_value(model: &TrainModel, i: usize) -> f64 {
    match model.derailment() {
        None => 0.0,
        Some(_) if i == 0 => 1.0,
        Some(d) => d.to_values()[i - 1],
    }
}

fn units() -> Vec<UnitDefinition> {
    table::unit_definitions(&["s", "m", "rad", "m/s", "rad/s", "m/s2", "N", "N.m"])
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
    /// Inputs were set before initialization: the built model is put in static equilibrium on them
    /// (re-solved, not rebuilt) before it is read; the coupled static start, see
    /// [`crate::master::initialize`]. A model waiting for it is not saved in the FMU state (a restore
    /// rebuilds it on the restored inputs instead).
    resettle: bool,
    initialized: bool,
    start_time: f64,
    /// The state saved last, kept decoded (see [`KeptState`]).
    kept: Mutex<Option<KeptState>>,
    /// Models built so far: tells a kept state whether the model is still the one it was taken of.
    generation: u64,
    /// Repeated steps take the shortcuts ([`REPEAT_ENV`]): the kept state and the train model's reuse
    /// of earlier attempts of a step.
    reuse: bool,
}

/// Environment variable read when a train unit is instantiated: `full` makes every repeated
/// communication step do all its work (a restore decodes and checks the bytes and evaluates the
/// contact again, every step iterates from the predictor); unset, empty or `reuse` (the default) lets a
/// restore of the state saved last put back the kept copy and a step repeated from the same state start
/// where its earlier attempts ended. The results agree to the Newton tolerance; `full` is there to
/// measure the difference and the time saved. Measured on the 2-car train crossing Alverca at 300 km/h
/// on 4.5 mm irregularities (IQN-ILS, 4.05 coupling iterations per step in the first 0.1 s on the
/// bridge): 2.9 M instructions per `fmi3DoStep` of the train against 5.6 M with `full`; the outputs
/// differ by at most 1.4e-3 N of contact force and 1.7e-11 m of wheel-rail displacement.
pub const REPEAT_ENV: &str = "RAILBRIDGE_TRAIN_REPEAT";

/// Environment variable: when it is set (to anything), a train unit writes its model's work counters
/// (steps, Newton iterations, tangent refreshes, contact evaluations, exact repeats, warm starts; see
/// [`crate::vehicle::car::CarCounters`]) to standard error when it is freed, for measuring a run's cost
/// through any master. Diagnostics only: nothing else changes.
pub const COUNTERS_ENV: &str = "RAILBRIDGE_TRAIN_COUNTERS";

impl Drop for TrainUnit {
    fn drop(&mut self) {
        if std::env::var_os(COUNTERS_ENV).is_some() {
            if let Some(m) = self.model.as_ref() {
                let c = m.counters();
                eprintln!(
                    "train counters: steps {} iterations {} refreshes {} evaluations {} repeats {} warm_starts {} warm_iterations {} warm_failures {}",
                    c.steps, c.iterations, c.refreshes, c.evaluations, c.repeats, c.warm_starts, c.warm_iterations, c.warm_failures
                );
            }
        }
    }
}

/// Whether [`REPEAT_ENV`] lets repeated steps take the shortcuts; an unknown value is an error naming it.
pub fn repeat_reuse_from_env() -> Result<bool, ModelError> {
    match std::env::var(REPEAT_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(true),
        Ok(v) if v.is_empty() || v == "reuse" => Ok(true),
        Ok(v) if v == "full" => Ok(false),
        Ok(v) => Err(ModelError::new(format!("environment variable {REPEAT_ENV}: expected `full` or `reuse` (or unset), found `{v}`"))),
        Err(e) => Err(ModelError::new(format!("environment variable {REPEAT_ENV}: expected `full` or `reuse` (or unset), found {e}"))),
    }
}

/// The FMU state this unit saved last, with what its bytes decode to: a master that repeats a
/// communication step restores the state it has just taken, over and over; when the state to restore
/// is this one (the FMI layer's identity of it, or, for a save through the model's own calls, its
/// bytes: [`StateKey`]) and the model is the one it was taken of (same parameters and start time, not
/// waiting for a rebuild), the unit puts the model's in-process snapshot back (bit for bit what the
/// checked restore gives, without decoding and re-evaluating the contact). Any other state takes the
/// checked path.
struct KeptState {
    key: StateKey,
    generation: u64,
    params: TrainUnitParams,
    start_time: f64,
    inputs: TrainInputs,
    initialized: bool,
    snapshot: TrainSnapshot,
}

fn create(resources: Option<&Path>) -> Result<Box<dyn FmuModel>, ModelError> {
    let reuse = repeat_reuse_from_env()?;
    Ok(Box::new(TrainUnit::new(resources).with_repeat_reuse(reuse)))
}

impl TrainUnit {
    /// A unit with default parameters; `resources` is the FMU's resources folder. Repeated steps take
    /// the shortcuts unless [`REPEAT_ENV`] is `full` (an unknown value counts as unset here; the FMI
    /// instantiation refuses it).
    pub fn new(resources: Option<&Path>) -> Self {
        Self {
            resources: resources.map(Path::to_path_buf),
            params: TrainUnitParams::default(),
            inputs: TrainInputs::zeros(WHEELSETS, CARS),
            model: None,
            stale: true,
            resettle: false,
            initialized: false,
            start_time: 0.0,
            kept: Mutex::new(None),
            generation: 0,
            reuse: repeat_reuse_from_env().unwrap_or(true),
        }
    }

    /// The same unit with the shortcuts of repeated steps on (`true`) or off (see [`REPEAT_ENV`]).
    pub fn with_repeat_reuse(mut self, reuse: bool) -> Self {
        self.reuse = reuse;
        if let Some(m) = self.model.as_mut() {
            m.set_step_reuse(reuse);
        }
        *self.kept.get_mut().unwrap_or_else(|e| e.into_inner()) = None;
        self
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
        if self.stale || self.resettle {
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
            threads: usize::try_from(p.threads).map_err(|_| ModelError::new(format!("threads (vr {VR_THREADS}): expected 0..{MAX_THREADS}, found {}", p.threads)))?,
            ..Default::default()
        };
        let mut model = TrainModel::new(def, settings, law, irregularity, aero).map_err(|e| ModelError::new(e.to_string()))?;
        model.set_step_reuse(self.reuse);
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
            self.generation += 1;
            self.stale = false;
            self.resettle = false;
        }
        if self.resettle {
            let model = self.model.as_ref().expect("built above");
            let inputs = self.model_inputs(model);
            let model = self.model.as_mut().expect("built above");
            model.initialize(inputs).map_err(|e| ModelError::new(format!("static equilibrium on the rail inputs: {e}")))?;
            self.resettle = false;
        }
        Ok(self.model.as_ref().expect("built above"))
    }

    /// Restore the state kept at the last save if `bytes` (with the identity `tag`) are its state and
    /// the model is the one it was taken of; `false` (nothing changed) otherwise.
    fn restore_kept(&mut self, bytes: &[u8], tag: Option<u64>) -> bool {
        if !self.reuse {
            return false;
        }
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let Some(k) = kept.as_ref() else { return false };
        let Some(model) = self.model.as_mut() else { return false };
        if self.stale
            || k.generation != self.generation
            || k.params != self.params
            || k.start_time.to_bits() != self.start_time.to_bits()
            || !k.key.matches(bytes, tag)
        {
            return false;
        }
        model.restore_snapshot(&k.snapshot);
        self.inputs.clone_from(&k.inputs);
        self.initialized = k.initialized;
        self.resettle = false;
        true
    }

    /// Sub-steps a communication step `h` takes: refused beyond [`MAX_SUBSTEPS`].
    fn check_substeps(&self, h: f64) -> Result<(), ModelError> {
        let n = (h / self.params.time_step).ceil();
        if !(n <= MAX_SUBSTEPS) {
            return Err(ModelError::new(format!(
                "time_step (vr {VR_TIME_STEP}) = {} s splits the communication step of {h} s into {n} sub-steps, more than the {MAX_SUBSTEPS} allowed: raise time_step or shorten the communication step",
                self.params.time_step
            )));
        }
        Ok(())
    }
}

/// Where the unit keeps the value of its Float64 input `vr` (`None`: not an input).
fn input_slot(inputs: &mut TrainInputs, vr: u32) -> Option<&mut f64> {
    Some(match vr {
        VR_GROUND_AY => &mut inputs.ground.ay,
        VR_GROUND_AZ => &mut inputs.ground.az,
        v if (vr_wind(1)..=vr_wind(CARS)).contains(&v) => &mut inputs.wind[(v - vr_wind(1)) as usize],
        _ => match layout::decode(vr, WHEELSETS)? {
            (k, WheelsetVar::Motion(side, q)) => motion_field(&mut inputs.rails[k - 1][side.index()], q),
            _ => return None,
        },
    })
}

/// The value of a parameter or input (for `get` and the FMU state).
fn settable_value(p: &TrainUnitParams, inputs: &mut TrainInputs, vr: u32) -> Option<Value> {
    table::settable_get(&PARAMS, p, inputs, vr, input_slot)
}

/// Store a checked parameter or input value; `Ok(true)` when it was a parameter.
fn apply_settable(p: &mut TrainUnitParams, inputs: &mut TrainInputs, vr: u32, value: &Value) -> Result<bool, ModelError> {
    table::settable_set(&PARAMS, p, inputs, vr, value, input_slot)
}

fn motion_field(m: &mut RailMotion, q: usize) -> &mut f64 {
    match q {
        0 => &mut m.uy,
        1 => &mut m.uz,
        2 => &mut m.rx,
        3 => &mut m.vy,
        4 => &mut m.vz,
        _ => &mut m.wx,
    }
}

/// The train unit's FMU-state payload. Adding a field here is all a new piece of state needs; the
/// parameters and inputs follow the variable table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct TrainUnitState {
    /// Every parameter and input, in table order ([`table::settable`]).
    settable: Vec<Value>,
    /// `initialize` has run.
    initialized: bool,
    /// Start time given at initialization, s.
    start_time: f64,
    /// The train model's own state, when the model is built and current.
    model: Option<TrainState>,
}

impl FmuModel for TrainUnit {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError> {
        let is_param = apply_settable(&mut self.params, &mut self.inputs, vr, value)?;
        if is_param {
            // A parameter rebuilds the model.
            self.stale = true;
        } else if !self.initialized {
            // Before initialization an input is the value at the start time: the static equilibrium
            // is found again for it.
            self.resettle = true;
        }
        Ok(())
    }

    fn get(&mut self, vr: u32) -> Result<Value, ModelError> {
        if let Some(v) = settable_value(&self.params, &mut self.inputs, vr) {
            return Ok(v);
        }
        let f = |x: f64| Ok(Value::Float64(x));
        let model = self.built()?;
        match vr {
            VR_Q0 => return f(model.q0(0)),
            VR_MAX_NADAL => return f(model.maxima().nadal),
            VR_MAX_PRUDHOMME => return f(model.maxima().prudhomme),
            VR_MAX_UNLOADING => return f(model.maxima().unloading),
            v if (VR_DERAILED..VR_DERAILED + DERAILMENT_OUTPUTS.len() as u32).contains(&v) => {
                return f(derailment_value(model, (v - VR_DERAILED) as usize));
            }
            v if (vr_unloading(1)..=vr_unloading(BOGIES)).contains(&v) => {
                let b = (v - vr_unloading(1)) as usize;
                return f(model.unloading().get(b).copied().unwrap_or(0.0));
            }
            _ => {}
        }
        let unknown = || Err(ModelError::new(format!("vr {vr} is unknown")));
        let Some((k, what)) = layout::decode(vr, WHEELSETS) else { return unknown() };
        // The train's own wheel outputs: (side, quantity) of an offset in the block.
        let wheel = |off: u32| Side::BOTH.into_iter().find_map(|s| {
            let start = OFF_WHEEL[s.index()];
            (start..start + WHEEL_QUANTITIES.len() as u32).contains(&off).then(|| (s, (off - start) as usize))
        });
        let Some(w) = model.wheelsets().get(k - 1) else {
            // A wheelset the train file does not have.
            return match what {
                WheelsetVar::X => f(ABSENT_X),
                WheelsetVar::Force(..) => f(0.0),
                WheelsetVar::Other(off) if off == OFF_PRUDHOMME || wheel(off).is_some() => f(0.0),
                _ => unknown(),
            };
        };
        match what {
            WheelsetVar::X => f(w.x),
            WheelsetVar::Force(side, q) => {
                let r = &w.rails[side.index()];
                f([r.fx, r.fy, r.fz, r.mx][q])
            }
            WheelsetVar::Other(OFF_PRUDHOMME) => f(w.prudhomme),
            WheelsetVar::Other(off) => match wheel(off) {
                Some((side, q)) => {
                    let s = side.index();
                    f([w.q[s], w.y[s], w.nadal[s], w.dy[s], w.dz[s], if w.flange[s] { 1.0 } else { 0.0 }, w.q_peak[s]][q])
                }
                None => unknown(),
            },
            WheelsetVar::Motion(..) => unknown(),
        }
    }

    fn enter_initialization(&mut self, start_time: f64) {
        // The train's position at the start time (`x_start + speed · start_time`) is the one the static
        // start in Initialization Mode must see.
        if self.start_time != start_time {
            self.start_time = start_time;
            self.stale = true;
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
        self.check_substeps(h)?;
        let model = self.model.as_mut().ok_or_else(|| ModelError::new("the train model was not built"))?;
        let inputs = TrainInputs {
            rails: self.inputs.rails[..model.wheelset_count()].to_vec(),
            ground: self.inputs.ground,
            wind: self.inputs.wind[..model.car_count()].to_vec(),
        };
        model.step(h, inputs).map_err(|e| ModelError::new(e.to_string()))
    }

    fn save_state_keyed(&self, tag: Option<u64>) -> Vec<u8> {
        let settable = table::settable_values(table(), &PARAMS, &self.params, &self.inputs, input_slot);
        let model = match (&self.model, self.stale || self.resettle) {
            (Some(m), false) => Some(m.save_state()),
            _ => None,
        };
        let bytes = table::encode(&TrainUnitState { settable, initialized: self.initialized, start_time: self.start_time, model });
        let kept = match (&self.model, self.stale || self.resettle || !self.reuse) {
            (Some(m), false) => Some(KeptState {
                key: StateKey::new(tag, &bytes),
                generation: self.generation,
                params: self.params.clone(),
                start_time: self.start_time,
                inputs: self.inputs.clone(),
                initialized: self.initialized,
                snapshot: m.snapshot(),
            }),
            _ => None,
        };
        *self.kept.lock().unwrap_or_else(|e| e.into_inner()) = kept;
        bytes
    }

    fn restore_state_keyed(&mut self, bytes: &[u8], tag: Option<u64>) -> Result<(), ModelError> {
        if self.restore_kept(bytes, tag) {
            return Ok(());
        }
        let st: TrainUnitState = table::decode("train", bytes)?;
        // Every value is checked as fmi3Set* checks it before anything is built from it.
        table::check_settable("train", table(), &st.settable)?;
        if !st.start_time.is_finite() {
            return Err(ModelError::new(format!("train state: expected a finite start time, found {}", st.start_time)));
        }
        let (mut params, mut inputs) = (TrainUnitParams::default(), TrainInputs::zeros(WHEELSETS, CARS));
        for (v, x) in table::settable(table()).zip(&st.settable) {
            apply_settable(&mut params, &mut inputs, v.vr, x).map_err(|e| ModelError::new(format!("train state: {}: {e}", v.label())))?;
        }
        let rebuild = params != self.params || st.start_time != self.start_time || self.model.is_none();
        self.params = params;
        self.start_time = st.start_time;
        self.inputs = inputs;
        self.initialized = st.initialized;
        // A model saved was settled on the inputs saved; one waiting for it was not saved (rebuilt below).
        self.resettle = false;
        match st.model {
            Some(s) => {
                if rebuild || self.stale {
                    // Not yet current: if the build or the restore fails, the next use rebuilds.
                    self.stale = true;
                    self.model = Some(self.build()?);
                    self.generation += 1;
                }
                self.model.as_mut().expect("built").restore_state(&s).map_err(|e| ModelError::new(format!("train state: {e}")))?;
                self.stale = false;
            }
            None => self.stale = true,
        }
        Ok(())
    }
}
