//! The bridge unit (`bridge.fmu`): either the v1 simply supported span ([`SimpleSpanBridge`], `span.*`
//! parameters, when `bridge.file` is empty) or a finite-element bridge built from a bridge file
//! ([`crate::structure::FeBridge`], e.g. `alverca`, `volga`, `simple_span` in the unit's
//! `resources/bridges`), under the moving wheel loads of the coupling interface, ground motion and a
//! crosswind per span.
//!
//! The variable table in [`description`] is the single source of truth: `modelDescription/bridge.xml`
//! is generated from it, and the value references below are the only place the numbers appear.
//!
//! | vr | variables |
//! |---|---|
//! | 0 | `time` |
//! | 1–11 | parameters `span.L`, `span.EIy`, `span.EIz`, `span.GJ`, `span.m`, `span.Im`, `span.zeta`, `span.elements`, `span.substeps`, `span.hhtAlpha`, `track.railHalfDistance` |
//! | 12 | String parameter `bridge.file` |
//! | 20, 21 | inputs `ground.ay`, `ground.az` |
//! | 30–33 | outputs `span[1].mid.{uy,uz,ay,az}` |
//! | 40 | output `deck.max_az` |
//! | 50 + i | outputs `mode[i].f`, i = 1..6 |
//! | 60 + j | inputs `span[j].wind.u`, j = 1..12 |
//! | 2000 + 10·j + 0..3 | outputs `span[j].mid.{uy,uz,ay,az}`, j = 2..12 |
//! | 100·k + 0 | input `wheelset[k].x` |
//! | 100·k + 1..4, 5..8 | inputs `wheelset[k].{left,right}.{Fx,Fy,Fz,Mx}` |
//! | 100·k + 10..15, 20..25 | outputs `wheelset[k].{left,right}.{uy,uz,rx,vy,vz,wx}` |

use std::cell::{Cell, RefCell};
use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::layout::{self, WheelsetVar};
use super::table::{self, float, int, string, Param};
use crate::interface::{names, GroundAcceleration, RailLoad, RailMotion, Side, WheelsetLoad};
use crate::fmi::{DefaultExperiment, FmuModel, ModelDescription, ModelError, StateKey, Unit, UnitDefinition, Value, Variable};
use crate::structure::model::rail_motion_vector;
use crate::structure::{SimpleSpanParams, SolveOptions, StructuralModel, StructureError, StructureState};

/// The structural model behind the unit: any [`StructuralModel`].
type Structure = Box<dyn StructuralModel>;

/// Number of wheelsets K the packaged unit has: 16, four cars of two bogies with two wheelsets each.
/// Fixed at packaging (the variables are generated from it); a longer train needs a rebuilt unit.
pub const WHEELSETS: usize = 16;

/// Number of spans J with `span[j].*` variables: 12, enough for alverca's default 10 spans and volga's
/// 4. Fixed at packaging; inputs of spans beyond the bridge's count are ignored, their outputs read 0.
pub const SPANS: usize = 12;

/// Number of natural frequencies `mode[i].f` reported: the lowest 6.
pub const MODES: usize = 6;

/// `instantiationToken` of the bridge unit; changes whenever the variable table changes.
pub const TOKEN: &str = "{3e9b7c24-51d8-4a6f-9b02-c7e4d1a8f536}";

/// The bridge unit, as registered in [`crate::fmus::UNITS`].
pub const UNIT: Unit = Unit { model_identifier: "bridge", instantiation_token: TOKEN, description, create };

const VR_L: u32 = 1;
const VR_EIY: u32 = 2;
const VR_EIZ: u32 = 3;
const VR_GJ: u32 = 4;
const VR_M: u32 = 5;
const VR_IM: u32 = 6;
const VR_ZETA: u32 = 7;
const VR_ELEMENTS: u32 = 8;
const VR_SUBSTEPS: u32 = 9;
const VR_HHT: u32 = 10;
const VR_RAIL_Y: u32 = 11;
const VR_FILE: u32 = 12;
const VR_MAX_AZ: u32 = 40;
const VR_MODE: u32 = 50;
const VR_WIND: u32 = 60;
const VR_SPAN_MID: u32 = 2000;
const VR_GROUND_AY: u32 = 20;
const VR_GROUND_AZ: u32 = 21;
const VR_MID: u32 = 30;
pub use layout::{vr_force, vr_motion, vr_wheelset_x};

/// Value reference of `span[1].mid.<uy|uz|ay|az>` (`q` = 0..4 in that order).
pub fn vr_mid(q: usize) -> u32 {
    VR_MID + q as u32
}

/// Value reference of `span[j].mid.<uy|uz|ay|az>` (j from 1; `q` = 0..4 in that order); span 1 keeps
/// the v1 references of [`vr_mid`].
pub fn vr_span_mid(j: usize, q: usize) -> u32 {
    if j == 1 {
        vr_mid(q)
    } else {
        VR_SPAN_MID + 10 * j as u32 + q as u32
    }
}

/// Value reference of `span[j].wind.u` (j from 1).
pub fn vr_wind(j: usize) -> u32 {
    VR_WIND + j as u32
}

/// Value reference of `mode[i].f` (i from 1).
pub fn vr_mode(i: usize) -> u32 {
    VR_MODE + i as u32
}

/// Value reference of `deck.max_az`.
pub const VR_DECK_MAX_AZ: u32 = VR_MAX_AZ;

/// (span j from 1, q) of a `span[j].mid.*` value reference.
fn span_mid_of(vr: u32) -> Option<(usize, usize)> {
    if (VR_MID..VR_MID + 4).contains(&vr) {
        return Some((1, (vr - VR_MID) as usize));
    }
    let r = vr.checked_sub(VR_SPAN_MID)?;
    let (j, q) = ((r / 10) as usize, (r % 10) as usize);
    ((2..=SPANS).contains(&j) && q < 4).then_some((j, q))
}

const FORCE_UNITS: [&str; 4] = ["N", "N", "N", "N.m"];
const MOTION_UNITS: [&str; 6] = ["m", "m", "rad", "m/s", "m/s", "rad/s"];
const MOTION_WORDS: [&str; 6] = [
    "lateral displacement",
    "vertical displacement",
    "rotation about x",
    "lateral velocity d(uy)/dt at fixed x",
    "vertical velocity d(uz)/dt at fixed x",
    "rotation rate d(rx)/dt at fixed x",
];

/// The bridge unit's parameters: the v1 span's and the bridge file.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeParams {
    /// The `span.*` and `track.railHalfDistance` parameters.
    pub span: SimpleSpanParams,
    /// `bridge.file`: empty for the v1 span.
    pub file: String,
}

impl Default for BridgeParams {
    fn default() -> Self {
        BridgeParams { span: SimpleSpanParams::default(), file: String::new() }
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
            get: |p| Value::Float64(p.span.$field),
            set: |p, v| {
                p.span.$field = float(v)?;
                Ok(())
            },
        }
    };
}

macro_rules! count_row {
    ($name:literal, $vr:expr, $field:ident, $min:expr, $max:expr, $text:literal) => {
        Param {
            name: $name,
            vr: $vr,
            unit: None,
            min: $min,
            max: $max,
            text: $text,
            get: |p| Value::Int32(p.span.$field as i32),
            set: |p, v| {
                p.span.$field = count(v)?;
                Ok(())
            },
        }
    };
}

/// The parameters: the one table the model description, `set`, `get` and the state check read.
const PARAMS: [Param<BridgeParams>; 12] = [
    float_row!("span.L", VR_L, length, Some("m"), Some(0.0), None, "Span length between the supports, m (default: 21 m precast box girder)"),
    float_row!("span.EIy", VR_EIY, ei_y, Some("N.m2"), Some(0.0), None, "Vertical bending stiffness, N.m2 (default: E = 36 GPa, Iy = 1.2 m4)"),
    float_row!("span.EIz", VR_EIZ, ei_z, Some("N.m2"), Some(0.0), None, "Lateral bending stiffness, N.m2 (default: E = 36 GPa, Iz = 9.6 m4)"),
    float_row!("span.GJ", VR_GJ, gj, Some("N.m2"), Some(0.0), None, "Torsional stiffness, N.m2 (default: G = 15 GPa, Bredt J = 2.26 m4)"),
    float_row!("span.m", VR_M, mass, Some("kg/m"), Some(0.0), None, "Mass per unit length incl. track and ballast, kg/m (default 14 t/m)"),
    float_row!("span.Im", VR_IM, im, Some("kg.m2/m"), Some(0.0), None, "Torsional mass moment of inertia per unit length, kg.m2/m (default 55 t.m2/m)"),
    float_row!("span.zeta", VR_ZETA, zeta, None, Some(0.0), Some(0.99), "Rayleigh damping ratio of the first two vertical modes, 1 (default 1 %, EN 1991-2 Table 6.6)"),
    count_row!("span.elements", VR_ELEMENTS, elements, Some(2.0), Some(200.0), "Number of beam elements along the span (default 20: node at midspan, first three vertical frequencies within 0.01 %)"),
    count_row!("span.substeps", VR_SUBSTEPS, substeps, Some(1.0), Some(100000.0), "Newmark/HHT sub-steps per communication step (inputs interpolated linearly across them)"),
    float_row!("span.hhtAlpha", VR_HHT, hht_alpha, None, Some(-1.0 / 3.0), Some(0.0), "HHT-alpha parameter in [-1/3, 0]; 0 = Newmark average acceleration"),
    float_row!("track.railHalfDistance", VR_RAIL_Y, rail_half_distance, Some("m"), Some(0.0), None, "Distance of each rail's centre line from the track centre line, m (0.7535 m: standard gauge)"),
    Param {
        name: "bridge.file",
        vr: VR_FILE,
        unit: None,
        min: None,
        max: None,
        text: "Bridge file: empty = the v1 simply supported span of the span.* parameters; otherwise a name in the unit's resources/bridges (alverca, volga, simple_span) or a path to a bridge TOML file, which then defines the structure (span.substeps and span.hhtAlpha still apply; the other span.* parameters are ignored)",
        get: |p| Value::String(p.file.clone()),
        set: |p, v| {
            p.file = string(v)?.trim().to_string();
            Ok(())
        },
    },
];

table::variable_table!(build_description);

fn build_description() -> ModelDescription {
    let p = BridgeParams::default();
    let mut vars = table::leading_variables(&PARAMS, &p, VR_GROUND_AY, VR_GROUND_AZ);
    let mid = [("uy", "m", "Lateral displacement"), ("uz", "m", "Vertical displacement"), ("ay", "m/s2", "Lateral acceleration"), ("az", "m/s2", "Vertical acceleration")];
    for (q, (n, u, w)) in mid.iter().enumerate() {
        vars.push(
            Variable::output(format!("span[1].mid.{n}"), vr_mid(q))
                .unit(u)
                .describe(format!("{w} of the deck at midspan on the centre line, relative to the ground")),
        );
    }
    for j in 2..=SPANS {
        for (q, (n, u, w)) in mid.iter().enumerate() {
            vars.push(
                Variable::output(format!("span[{j}].mid.{n}"), vr_span_mid(j, q))
                    .unit(u)
                    .describe(format!("{w} of the deck at midspan of span {j} on the centre line, relative to the ground (0 beyond the bridge's spans)")),
            );
        }
    }
    for j in 1..=SPANS {
        vars.push(
            Variable::input(format!("span[{j}].wind.u"), vr_wind(j), 0.0)
                .unit("m/s")
                .describe(format!("Crosswind speed normal to the deck on span {j}, m/s, positive towards +y (ignored beyond the bridge's spans and by the v1 span)")),
        );
    }
    for i in 1..=MODES {
        vars.push(
            // Fixed by the structure, whatever the inputs: declared so, which also makes the unit
            // provide directional derivatives (see `BridgeModel::directional_derivative`).
            Variable::output(format!("mode[{i}].f"), vr_mode(i))
                .depends_on(Vec::new())
                .unit("Hz")
                .describe(format!("Natural frequency of mode {i} (lowest first) of the structure, Hz, computed at initialization (0 if the model has fewer modes)")),
        );
    }
    vars.push(Variable::output("deck.max_az", VR_MAX_AZ).unit("m/s2").describe(
        "Running maximum of |vertical deck acceleration| since initialization, m/s2 (FE bridge: over the deck nodes; v1 span: at midspan), for the EN 1990 A2.4.4.2.1 limit 3.5 m/s2 on ballasted track",
    ));
    for k in 1..=WHEELSETS {
        vars.push(
            Variable::input(names::wheelset_x(k), vr_wheelset_x(k), 0.0)
                .unit("m")
                .describe(format!("Longitudinal position of wheelset {k} in the track frame, m")),
        );
        for side in Side::BOTH {
            for (q, name) in names::FORCE_QUANTITIES.iter().enumerate() {
                let what = if q == 3 { "moment about x about the rail reference point".to_string() } else { format!("{} component", &name[1..]) };
                vars.push(
                    Variable::input(names::wheelset_side(k, side, name), vr_force(k, side, q), 0.0)
                        .unit(FORCE_UNITS[q])
                        .describe(format!("Force of wheelset {k}'s {} wheel on its rail, {what}", side.name())),
                );
            }
        }
        for side in Side::BOTH {
            for (q, name) in names::MOTION_QUANTITIES.iter().enumerate() {
                vars.push(
                    Variable::output(names::wheelset_side(k, side, name), vr_motion(k, side, q))
                        .unit(MOTION_UNITS[q])
                        .describe(format!(
                            "{} of the {} rail's reference point at wheelset {k}, relative to the ground (0 off the span)",
                            upper_first(MOTION_WORDS[q]),
                            side.name()
                        )),
                );
            }
        }
    }
    ModelDescription {
        model_name: "bridge".into(),
        model_identifier: "bridge",
        instantiation_token: TOKEN,
        description: format!(
            "Railway bridge: the v1 simply supported span or a finite-element bridge with track from a bridge file (3-D beams, Rayleigh damping, Newmark/HHT-alpha), under {WHEELSETS} moving wheelsets, ground motion and crosswind on {SPANS} spans (railbridge coupling interface v1)"
        ),
        version: "1.0".into(),
        units: units(),
        default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 }),
        variables: vars,
    }
}

fn upper_first(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}

fn units() -> Vec<UnitDefinition> {
    table::unit_definitions(&["s", "m", "rad", "m/s", "rad/s", "m/s2", "Hz", "N", "N.m", "N.m2", "kg/m", "kg.m2/m"])
}

/// The inputs of the bridge unit.
#[derive(Debug, Clone, PartialEq)]
struct BridgeInputs {
    loads: Vec<WheelsetLoad>,
    ground: GroundAcceleration,
    wind: [f64; SPANS],
}

/// The bridge unit's model: parameters, the inputs last set, and the structure once built.
pub struct BridgeModel {
    params: BridgeParams,
    /// The FMU's `resources/` folder, where bridge names are looked up.
    resources: Option<std::path::PathBuf>,
    /// Inputs as last set: before initialization the values at the start time, afterwards the values
    /// at the end of the next step.
    inputs: BridgeInputs,
    /// Built lazily from the parameters (for outputs in Initialization Mode) and at initialization.
    span: Option<Structure>,
    /// The parameters the structure was built from.
    built_from: Option<BridgeParams>,
    /// Running maximum |midspan az| of the v1 span (the FE bridge tracks its own over the deck).
    max_az_v1: f64,
    /// `initialize` has run: inputs set now are end-of-step values.
    initialized: bool,
    /// Before initialization: the structure may not yet be in static equilibrium under the inputs (they
    /// were set, or it was rebuilt, since it last was); it is put there before it is read (the coupled
    /// static start, see [`crate::master::initialize`]).
    static_due: bool,
    /// Rail motion per (wheelset, side), computed on the first Get after the span moved: the six
    /// outputs of a rail share one shape-function evaluation.
    motion_cache: Vec<Option<RailMotion>>,
    /// The last step, for its derivatives: its length and the wheelset positions it started from.
    /// Cleared by whatever else changes the structure's state (a restored state, initialization).
    /// Step results never depend on it.
    last_step: Option<(f64, Vec<f64>)>,
    /// Repeated steps (see [`BridgeModel::set_repeat_fast`]) are answered from the first attempt.
    repeat_fast: bool,
    /// Steps answered so are made from the first attempt's end state ([`BridgeModel::set_make_from_first`]).
    make_from_first: bool,
    /// The structure gives a rail response cheaper than a step ([`StructuralModel::end_force_rail_response`]);
    /// `None` until asked.
    cheap_response: Option<bool>,
    /// The state last saved, decoded, with its key (the FMI layer's identity of the state, or its
    /// bytes: [`StateKey`]): restoring that state again (what an iterating master does before every
    /// repetition of a step) needs neither decoding nor checks.
    memo: RefCell<Option<Memo>>,
    /// The unit's state but for its inputs is the memo's (saved or restored, not changed since).
    at_memo: Cell<bool>,
    /// The structure's own state is the memo's `structure` (nothing to copy on a restore of it).
    core_is_memo: Cell<bool>,
    /// The first whole step from the memo's state, that its repetitions are answered from.
    base: Option<RepeatBase>,
    /// Ids given to bases so far.
    bases_made: u64,
    /// The id of the base the pending step was answered from (the structure then holds that base's
    /// start): the step is made from the base's end state ([`BridgeModel::settle`]). `None` for a
    /// pending step of a state restored from bytes other than the memo's.
    pending_base: Option<u64>,
    /// A step answered from the base and not made yet: the structure holds its start, and makes it
    /// (a whole step with these inputs, as without the repeat) when its state is needed.
    pending: Option<PendingStep>,
    /// The rail outputs (the layout of [`rail_motion_vector`]) a repeated step answered: they stay the
    /// outputs of this state, also once the step is made.
    answered: Option<Vec<f64>>,
    /// Cost counters since instantiation (see [`BridgeCounters`]).
    counters: BridgeCounters,
    /// Write the counters to stderr when dropped ([`COUNTERS_SWITCH`]).
    print_counters: bool,
    /// fmi3GetFMUState calls (counted apart: saving takes `&self`).
    saves: Cell<u64>,
}

/// What the unit did since instantiation, counted for the cost of its steps: written to stderr when
/// the unit is freed if the environment variable [`COUNTERS_SWITCH`] is set at instantiation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BridgeCounters {
    /// fmi3GetFMUState calls (an iterating master saves once per communication step).
    pub saves: u64,
    /// fmi3SetFMUState calls.
    pub restores: u64,
    /// fmi3DoStep calls.
    pub do_steps: u64,
    /// Whole structural steps (matrix products and a sparse solve) made by fmi3DoStep for a step it
    /// could not answer (first attempts, and repetitions with other positions, length or ground).
    pub whole_first: u64,
    /// Whole structural steps made to make a step answered earlier (its state needed) when it could
    /// not be made from the first attempt.
    pub whole_settle: u64,
    /// Steps answered earlier made from their first attempt's end state (one solve of the change of
    /// forces, [`StructuralModel::step_by_force_change`]).
    pub made_from_first: u64,
    /// Steps answered from a first attempt plus cached columns.
    pub repeats_answered: u64,
    /// Influence columns solved by the structure.
    pub columns_solved: u64,
    /// Of those, columns solved again after the structure dropped them.
    pub columns_solved_again: u64,
    /// Of those, columns solved ahead of need on the structure's background thread.
    pub columns_ahead: u64,
}

/// Environment variable that, set (to anything) when a unit is instantiated, makes it write its
/// [`BridgeCounters`] to stderr when it is freed.
pub const COUNTERS_SWITCH: &str = "RAILBRIDGE_BRIDGE_COUNTERS";

/// A step the unit answered without making it: its length and end-of-step inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PendingStep {
    h: f64,
    loads: Vec<WheelsetLoad>,
    ground: GroundAcceleration,
    wind: Vec<f64>,
}

/// The first whole step from a saved state: an id of its own, the state's memo id, the step's length
/// and inputs, the positions it started from, its rail outputs and the structure's state it ended in.
#[derive(Debug, Clone)]
struct RepeatBase {
    id: u64,
    memo_id: u64,
    h: f64,
    start: Vec<f64>,
    inputs: BridgeInputs,
    rails: Vec<f64>,
    /// The structure's state at the end of the step: a repetition answered from it is made from it
    /// by the structure's response to the change of forces ([`StructuralModel::step_by_force_change`]);
    /// `None` when such steps are made whole.
    end: Option<StructureState>,
}

/// A saved state kept decoded: its bytes, an id, and its content.
#[derive(Debug)]
struct Memo {
    id: u64,
    key: StateKey,
    params: BridgeParams,
    inputs: BridgeInputs,
    state: BridgeUnitState<StructureState>,
    /// [`BridgeModel::pending_base`] when the state was saved.
    pending_base: Option<u64>,
}

/// Environment variable read when a unit is instantiated: `full` turns off the answering of repeated
/// steps from their first attempt ([`BridgeModel::set_repeat_fast`]); `answer` keeps the answering but
/// makes the steps answered as whole steps ([`BridgeModel::set_make_from_first`]), as the unit did
/// before they were made from the first attempt (for comparisons).
pub const REPEAT_SWITCH: &str = "RAILBRIDGE_BRIDGE_REPEAT";

/// The bridge unit's FMU-state payload; `S` is the structure's own state type ([`StructureState`],
/// which the structure checks on restore). Adding a field here is all a new piece of state needs; the
/// parameters and inputs follow the variable table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct BridgeUnitState<S> {
    /// Every parameter and input, in table order ([`table::settable`]).
    settable: Vec<Value>,
    /// Running maximum |midspan az| of the v1 span, m/s².
    max_az_v1: f64,
    /// `initialize` has run.
    initialized: bool,
    /// The structure is still to be put in static equilibrium under the inputs.
    static_due: bool,
    /// The structure's own state, when it is built and current.
    structure: Option<S>,
    /// A step answered from an earlier attempt and not made yet (the structure holds its start).
    pending: Option<PendingStep>,
    /// The rail outputs such a step answered.
    answered: Option<Vec<f64>>,
}


impl BridgeModel {
    /// A model with the default parameters, the v1 span and zero inputs; `resources` is the FMU's
    /// resources folder (bridge names are looked up in its `bridges/`).
    pub fn new(resources: Option<&Path>) -> Self {
        BridgeModel {
            params: BridgeParams::default(),
            resources: resources.map(Path::to_path_buf),
            inputs: BridgeInputs { loads: vec![WheelsetLoad::default(); WHEELSETS], ground: GroundAcceleration::default(), wind: [0.0; SPANS] },
            span: None,
            built_from: None,
            max_az_v1: 0.0,
            initialized: false,
            static_due: false,
            motion_cache: vec![None; 2 * WHEELSETS],
            last_step: None,
            repeat_fast: std::env::var(REPEAT_SWITCH).map_or(true, |v| v.trim() != "full"),
            make_from_first: std::env::var(REPEAT_SWITCH).map_or(true, |v| v.trim() != "answer"),
            cheap_response: None,
            memo: RefCell::new(None),
            at_memo: Cell::new(false),
            core_is_memo: Cell::new(false),
            base: None,
            bases_made: 0,
            pending_base: None,
            pending: None,
            answered: None,
            counters: BridgeCounters::default(),
            print_counters: std::env::var_os(COUNTERS_SWITCH).is_some(),
            saves: Cell::new(0),
        }
    }

    /// The unit's cost counters since instantiation.
    pub fn counters(&self) -> BridgeCounters {
        let (columns_solved, columns_solved_again, columns_ahead) = self.span.as_ref().map_or((0, 0, 0), |s| s.influence_columns_solved());
        BridgeCounters { saves: self.saves.get(), columns_solved, columns_solved_again, columns_ahead, ..self.counters }
    }

    /// Steps answered from their first attempt since instantiation (see
    /// [`set_repeat_fast`](Self::set_repeat_fast)).
    pub fn repeats_answered(&self) -> u64 {
        self.counters.repeats_answered
    }

    /// Answer a step repeated from a saved state (restored by fmi3SetFMUState, as an iterating master
    /// does) with the same length, wheelset positions, ground acceleration and wind, but other wheel
    /// forces, from the first attempt: its rail outputs plus the structure's response to the change of
    /// forces ([`StructuralModel::end_force_rail_response`]), the step itself made only when the state
    /// is needed, from the first attempt's end state (see [`set_make_from_first`](Self::set_make_from_first))
    /// (on by default; off, every step is a whole step, as with the environment variable
    /// `RAILBRIDGE_BRIDGE_REPEAT=full` at instantiation). The outputs, and the states the unit steps
    /// through, agree with a whole step's to round-off.
    ///
    /// Off, the unit also keeps no memo of the state last saved: every restore decodes and checks its
    /// bytes (the unit's behaviour before repeated steps were answered).
    pub fn set_repeat_fast(&mut self, on: bool) {
        self.repeat_fast = on;
        self.base = None;
        if !on {
            *self.memo.get_mut() = None;
            self.left_memo();
        }
    }

    /// Make a step answered from its first attempt, when its state is needed, from the first attempt's
    /// end state plus the structure's response to the change of forces
    /// ([`StructuralModel::step_by_force_change`]: one solve instead of a whole step's matrix products
    /// and solve, on the FE bridge); off, as a whole step (as with `RAILBRIDGE_BRIDGE_REPEAT=answer` at
    /// instantiation). On by default; the two agree to round-off.
    pub fn set_make_from_first(&mut self, on: bool) {
        self.make_from_first = on;
    }

    /// The structure's state changed otherwise than by a restore: it is no longer the memo's.
    fn left_memo(&mut self) {
        self.at_memo.set(false);
        self.core_is_memo.set(false);
    }

    /// Make the step answered from an earlier attempt, if one is pending (the rail outputs it answered
    /// stay the outputs).
    fn settle(&mut self) -> Result<(), ModelError> {
        let Some(p) = self.pending.take() else { return Ok(()) };
        if !self.made_from_base(&p)? {
            self.counters.whole_settle += 1;
            self.whole_step(&p)?;
        }
        if self.at_memo.get() {
            // The memo's state is this one: keep it made, for the restores to come.
            if let (Some(m), Some(s)) = (self.memo.get_mut().as_mut(), self.span.as_ref()) {
                m.state.structure = Some(s.save_state());
                m.state.pending = None;
                m.pending_base = None;
                m.state.max_az_v1 = self.max_az_v1;
                self.core_is_memo.set(true);
                return Ok(());
            }
        }
        self.core_is_memo.set(false);
        Ok(())
    }

    /// Make the pending step `p` from the end state of the base it was answered from, when it was
    /// (the structure holds the base's start): the base's end plus the structure's response to the
    /// change of forces. `Ok(false)` when it was not or the structure has no such response (the
    /// caller then makes a whole step).
    fn made_from_base(&mut self, p: &PendingStep) -> Result<bool, ModelError> {
        let from = self.pending_base.take().filter(|_| self.make_from_first);
        let Some(base) = self.base.as_ref().filter(|b| from == Some(b.id) && b.h.to_bits() == p.h.to_bits()) else { return Ok(false) };
        let Some(end) = &base.end else { return Ok(false) };
        let seed: Vec<WheelsetLoad> = p.loads.iter().zip(&base.inputs.loads).map(|(a, b)| force_change(a, b)).collect();
        let span = self.span.as_mut().ok_or_else(|| ModelError::new("internal: stepping before initialization"))?;
        let made = span.step_by_force_change(p.h, end, &p.loads, &seed).map_err(Self::structure_error)?;
        self.counters.made_from_first += u64::from(made);
        Ok(made)
    }

    /// A whole step of the structure (the v1 span's running maximum kept here).
    fn whole_step(&mut self, p: &PendingStep) -> Result<(), ModelError> {
        let span = self.span.as_mut().ok_or_else(|| ModelError::new("internal: stepping before initialization"))?;
        span.set_wind(&p.wind);
        let result = span.step(p.h, &p.loads, p.ground).map_err(Self::structure_error);
        if span.max_deck_acceleration().is_none() {
            let az = span.span_midspan(0).az.abs();
            if az > self.max_az_v1 {
                self.max_az_v1 = az;
            }
        }
        result
    }

    /// The step just asked for, if it repeats the base from the memo's state with other wheel forces
    /// alone: answered from the base; `Ok(false)` when it is not such a step or the structure has no
    /// cheap response.
    fn repeated_step(&mut self, h: f64) -> Result<bool, ModelError> {
        let memo_id = self.memo.get_mut().as_ref().map(|m| m.id);
        let Some(base) = self.base.as_ref() else { return Ok(false) };
        let same = |a: &[WheelsetLoad], b: &[WheelsetLoad]| a.iter().zip(b).all(|(x, y)| x.x.to_bits() == y.x.to_bits() || (x.x - y.x).abs() <= POSITION_MATCH);
        let (i, j) = (&self.inputs, &base.inputs);
        let repeat = self.repeat_fast
            && self.at_memo.get()
            && self.pending.is_none()
            && Some(base.memo_id) == memo_id
            && base.h.to_bits() == h.to_bits()
            && same(&i.loads, &j.loads)
            && i.ground == j.ground
            && i.wind.iter().zip(&j.wind).all(|(a, b)| a.to_bits() == b.to_bits());
        if !repeat || self.cheap_response == Some(false) {
            return Ok(false);
        }
        let seed: Vec<WheelsetLoad> = i.loads.iter().zip(&j.loads).map(|(a, b)| force_change(a, b)).collect();
        let (start, rails0, base_id) = (base.start.clone(), base.rails.clone(), base.id);
        let span = self.span.as_mut().ok_or_else(|| ModelError::new("internal: stepping before initialization"))?;
        let Some(d) = span.end_force_rail_response(h, &start, &seed).map_err(Self::structure_error)? else {
            self.cheap_response = Some(false);
            return Ok(false);
        };
        self.cheap_response = Some(true);
        let rails: Vec<f64> = rails0.iter().zip(&d).map(|(a, b)| a + b).collect();
        if rails.iter().any(|x| !x.is_finite()) {
            return Ok(false);
        }
        self.pending = Some(PendingStep { h, loads: self.inputs.loads.clone(), ground: self.inputs.ground, wind: self.inputs.wind.to_vec() });
        self.pending_base = Some(base_id);
        self.at_memo.set(false);
        self.moved();
        self.fill_motion(&rails);
        self.answered = Some(rails);
        self.last_step = Some((h, start));
        self.counters.repeats_answered += 1;
        Ok(true)
    }

    /// fmi3SetFMUState of the state last saved (its identity, or the same bytes): its content is taken from the memo,
    /// and the structure's state is copied only when it moved since. `Ok(false)` for other bytes.
    fn restore_memo(&mut self, bytes: &[u8], tag: Option<u64>) -> Result<bool, ModelError> {
        if !self.repeat_fast {
            return Ok(false);
        }
        let Some(m) = self.memo.get_mut().take() else { return Ok(false) };
        let result = self.restore_from(&m, bytes, tag);
        *self.memo.get_mut() = Some(m);
        result
    }

    fn restore_from(&mut self, m: &Memo, bytes: &[u8], tag: Option<u64>) -> Result<bool, ModelError> {
        if !m.key.matches(bytes, tag) || self.stale() || self.built_from.as_ref() != Some(&m.params) {
            return Ok(false);
        }
        let st = &m.state;
        if !self.core_is_memo.get() {
            let (span, structure) = (self.span.as_mut().expect("not stale"), st.structure.as_ref().expect("a memo has a structure"));
            // The memo's structure state is this structure's own save (the memo is kept only while the
            // structure it was saved from is current).
            span.restore_own_state(structure).map_err(Self::structure_error)?;
        }
        self.inputs.clone_from(&m.inputs);
        self.max_az_v1 = st.max_az_v1;
        self.initialized = st.initialized;
        self.static_due = st.static_due;
        self.pending.clone_from(&st.pending);
        self.pending_base = m.pending_base.filter(|_| st.pending.is_some());
        self.answered.clone_from(&st.answered);
        self.moved();
        self.last_step = None;
        self.at_memo.set(true);
        self.core_is_memo.set(true);
        Ok(true)
    }

    /// fmi3SetFMUState of any other bytes: decoded, and every value checked before it is used.
    fn restore_decoded(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let st: BridgeUnitState<StructureState> = table::decode("bridge", bytes)?;
        // Every value is checked as fmi3Set* checks it before anything is built from it.
        table::check_settable("bridge", table(), &st.settable)?;
        if !st.max_az_v1.is_finite() || st.max_az_v1 < 0.0 {
            return Err(ModelError::new(format!("bridge state: expected a finite deck.max_az >= 0, found {}", st.max_az_v1)));
        }
        check_repeat_state(&st)?;
        let mut params = BridgeParams::default();
        let mut inputs = self.inputs.clone();
        for (v, x) in table::settable(table()).zip(&st.settable) {
            apply_settable(&mut params, &mut inputs, v.vr, x).map_err(|e| ModelError::new(format!("bridge state: {}: {e}", v.label())))?;
        }
        // Reuse the built structure when it matches (no re-assembly on every restore of the same unit).
        let reusable = !self.stale() && self.built_from.as_ref() == Some(&params);
        let span = match st.structure {
            Some(state) => {
                let mut s = if reusable {
                    self.span.take().ok_or_else(|| ModelError::new("internal: no structure"))?
                } else {
                    self.cheap_response = None;
                    self.base = None;
                    self.build_from(&params)?
                };
                if let Err(err) = s.restore_state(&state) {
                    if reusable {
                        self.span = Some(s);
                    }
                    return Err(Self::structure_error(err));
                }
                Some(s)
            }
            None => None,
        };
        self.built_from = span.as_ref().map(|_| params.clone());
        self.params = params;
        self.inputs = inputs;
        self.max_az_v1 = st.max_az_v1;
        self.span = span;
        self.initialized = st.initialized;
        self.static_due = st.static_due;
        self.pending = st.pending;
        self.pending_base = None;
        self.answered = st.answered;
        self.moved();
        self.left_memo();
        self.last_step = None;
        Ok(())
    }

    /// Seed the rail-motion cache from a vector of [`rail_motion_vector`]'s layout.
    fn fill_motion(&mut self, rails: &[f64]) {
        for (slot, m) in self.motion_cache.iter_mut().zip(rails.chunks(6)) {
            *slot = Some(RailMotion { uy: m[0], uz: m[1], rx: m[2], vy: m[3], vz: m[4], wx: m[5] });
        }
    }

    fn structure_error(e: StructureError) -> ModelError {
        // Name the parameter's value reference too, when the error is about one.
        if let StructureError::InvalidParameter { name, .. } = &e {
            if let Some(v) = table().variables.iter().find(|v| v.name == *name) {
                return ModelError::new(format!("{e} (vr {})", v.vr));
            }
        }
        ModelError::new(e.to_string())
    }

    fn stale(&self) -> bool {
        match &self.built_from {
            Some(p) => self.span.is_none() || p != &self.params,
            None => true,
        }
    }

    /// A new structure from the parameters `p`.
    fn build_from(&self, p: &BridgeParams) -> Result<Structure, ModelError> {
        if p.file.is_empty() {
            crate::structure::simple_span_model(&p.span, WHEELSETS).map_err(Self::structure_error)
        } else {
            if p.span.substeps < 1 {
                return Err(ModelError::new(format!("span.substeps (vr {VR_SUBSTEPS}): expected at least 1 but got 0")));
            }
            if !(-1.0 / 3.0..=0.0).contains(&p.span.hht_alpha) {
                return Err(ModelError::new(format!(
                    "span.hhtAlpha (vr {VR_HHT}): expected a value in [-1/3, 0] but got {}",
                    p.span.hht_alpha
                )));
            }
            let options = SolveOptions { substeps: p.span.substeps, hht_alpha: p.span.hht_alpha, ..SolveOptions::default() };
            crate::structure::bridge_file_model(&p.file, self.resources.as_deref(), WHEELSETS, options)
                .map_err(|e| ModelError::new(format!("bridge.file (vr {VR_FILE}) `{}`: {e}", p.file)))
        }
    }

    /// The structure, built from the current parameters if needed, holding the current inputs.
    fn built(&mut self) -> Result<&mut Structure, ModelError> {
        if self.stale() {
            let mut s = self.build_from(&self.params)?;
            s.set_current_wind(&self.inputs.wind);
            s.set_current_inputs(&self.inputs.loads, self.inputs.ground);
            self.span = Some(s);
            self.built_from = Some(self.params.clone());
            self.static_due = !self.initialized;
            self.cheap_response = None;
            self.base = None;
            self.moved();
            self.left_memo();
        }
        if self.static_due && !self.initialized {
            let s = self.span.as_mut().expect("built above");
            s.set_current_wind(&self.inputs.wind);
            match s.set_static_inputs(&self.inputs.loads, self.inputs.ground) {
                // A model without a static solve starts from rest under the inputs (set_current_inputs
                // has held them), as before the static start.
                Ok(()) | Err(StructureError::StaticStartUnsupported { .. }) => {}
                Err(e) => return Err(ModelError::new(format!("static equilibrium under the inputs: {}", Self::structure_error(e)))),
            }
            self.static_due = false;
            self.moved();
            self.left_memo();
        }
        Ok(self.span.as_mut().expect("built above"))
    }
    /// The structure built at initialization, for solvers that advance it in process (the monolithic
    /// reference); the unit's outputs are recomputed from it afterwards.
    pub fn structure_mut(&mut self) -> Option<&mut (dyn StructuralModel + 'static)> {
        if self.stale() || self.settle().is_err() {
            return None;
        }
        self.moved();
        self.answered = None;
        self.base = None;
        self.left_memo();
        self.span.as_deref_mut()
    }

    fn motion(&mut self, k: usize, side: Side) -> Result<RailMotion, ModelError> {
        let slot = 2 * (k - 1) + side.index();
        if let Some(m) = self.motion_cache[slot] {
            return Ok(m);
        }
        if let Some(a) = &self.answered {
            let m = &a[6 * slot..6 * slot + 6];
            return Ok(RailMotion { uy: m[0], uz: m[1], rx: m[2], vy: m[3], vz: m[4], wx: m[5] });
        }
        self.settle()?;
        let m = self.built()?.rail_motion(k - 1, side);
        self.motion_cache[slot] = Some(m);
        Ok(m)
    }

    /// The span moved (or was rebuilt, restored, or got new current inputs): forget cached motions.
    fn moved(&mut self) {
        self.motion_cache.iter_mut().for_each(|m| *m = None);
    }
}

impl Drop for BridgeModel {
    fn drop(&mut self) {
        if self.print_counters {
            let c = self.counters();
            let per = |n: u64| n as f64 / c.saves.max(1) as f64;
            eprintln!(
                "bridge counters: {} saves, {} restores, {} do_steps; whole steps {} first + {} to make answered steps ({:.3} per save), {} answered steps made from the first attempt, {} repeats answered ({:.3} per save), {} columns solved ({:.3} per save, {} of them again after being dropped, {} ahead on the background thread)",
                c.saves, c.restores, c.do_steps, c.whole_first, c.whole_settle, per(c.whole_first + c.whole_settle), c.made_from_first, c.repeats_answered, per(c.repeats_answered), c.columns_solved, per(c.columns_solved), c.columns_solved_again, c.columns_ahead
            );
        }
    }
}

impl Default for BridgeModel {
    fn default() -> Self {
        Self::new(None)
    }
}

fn create(resources: Option<&Path>) -> Result<Box<dyn FmuModel>, ModelError> {
    Ok(Box::new(BridgeModel::new(resources)))
}

fn count(v: &Value) -> Result<usize, ModelError> {
    match int(v)? {
        n if n >= 0 => Ok(n as usize),
        n => Err(ModelError::new(format!("expected a non-negative Int32 but got {n}"))),
    }
}

/// The wheel forces of `a` minus those of `b`, at `a`'s position.
/// Wheelset positions of a repeated step within this of its first attempt's count as the same, m. A
/// master that makes the first attempt with positions extrapolated from the last steps (the overlapped
/// first evaluation, `CouplingOptions::overlap`) gets a train at constant speed to round-off (about
/// 1e-13 m at 300 m); the rail motion changes by far less than the coupling's tolerance (1e-8 m), see
/// the structure's constant.
const POSITION_MATCH: f64 = crate::structure::fe_bridge::POSITION_MATCH;

fn force_change(a: &WheelsetLoad, b: &WheelsetLoad) -> WheelsetLoad {
    let mut d = *a;
    for (r, rb) in d.rails.iter_mut().zip(&b.rails) {
        *r = RailLoad { fx: r.fx - rb.fx, fy: r.fy - rb.fy, fz: r.fz - rb.fz, mx: r.mx - rb.mx };
    }
    d
}

fn rail_field(r: &mut RailLoad, q: usize) -> &mut f64 {
    match q {
        0 => &mut r.fx,
        1 => &mut r.fy,
        2 => &mut r.fz,
        _ => &mut r.mx,
    }
}

/// The parts of a state payload about a repeated step: a pending step only on a built, initialized
/// structure, of a positive finite length and finite inputs of the unit's sizes; answered outputs
/// finite and one per rail output.
fn check_repeat_state<S>(st: &BridgeUnitState<S>) -> Result<(), ModelError> {
    let bad = |what: String| Err(ModelError::new(format!("bridge state: {what}")));
    if let Some(p) = &st.pending {
        if st.structure.is_none() || !st.initialized {
            return bad("a pending step without an initialized structure".into());
        }
        if !(p.h.is_finite() && p.h > 0.0) {
            return bad(format!("expected a pending step length > 0, found {}", p.h));
        }
        if p.loads.len() != WHEELSETS || p.wind.len() != SPANS {
            return bad(format!("expected a pending step with {WHEELSETS} wheelsets and {SPANS} wind values, found {} and {}", p.loads.len(), p.wind.len()));
        }
        let values = p.loads.iter().flat_map(|l| std::iter::once(l.x).chain(l.rails.iter().flat_map(|r| [r.fx, r.fy, r.fz, r.mx])));
        if let Some(x) = values.chain([p.ground.ay, p.ground.az]).chain(p.wind.iter().copied()).find(|x| !x.is_finite()) {
            return bad(format!("expected finite inputs of the pending step, found {x}"));
        }
    }
    if let Some(a) = &st.answered {
        if a.len() != 12 * WHEELSETS {
            return bad(format!("expected {} answered rail outputs, found {}", 12 * WHEELSETS, a.len()));
        }
        if let Some(x) = a.iter().find(|x| !x.is_finite()) {
            return bad(format!("expected finite answered rail outputs, found {x}"));
        }
    }
    Ok(())
}

/// Where the unit keeps the value of its Float64 input `vr` (`None`: not an input).
fn input_slot(inputs: &mut BridgeInputs, vr: u32) -> Option<&mut f64> {
    Some(match vr {
        VR_GROUND_AY => &mut inputs.ground.ay,
        VR_GROUND_AZ => &mut inputs.ground.az,
        v if (vr_wind(1)..=vr_wind(SPANS)).contains(&v) => &mut inputs.wind[(v - vr_wind(1)) as usize],
        _ => match layout::decode(vr, WHEELSETS)? {
            (k, WheelsetVar::X) => &mut inputs.loads[k - 1].x,
            (k, WheelsetVar::Force(side, q)) => rail_field(&mut inputs.loads[k - 1].rails[side.index()], q),
            _ => return None,
        },
    })
}

/// The value of a parameter or input (for `get` and the FMU state).
fn settable_value(p: &BridgeParams, inputs: &mut BridgeInputs, vr: u32) -> Option<Value> {
    table::settable_get(&PARAMS, p, inputs, vr, input_slot)
}

/// Store a checked parameter or input value; `Ok(true)` when it was a parameter.
fn apply_settable(p: &mut BridgeParams, inputs: &mut BridgeInputs, vr: u32, value: &Value) -> Result<bool, ModelError> {
    table::settable_set(&PARAMS, p, inputs, vr, value, input_slot)
}

impl FmuModel for BridgeModel {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError> {
        let is_param = apply_settable(&mut self.params, &mut self.inputs, vr, value)?;
        self.static_due |= !is_param && !self.initialized;
        if !is_param && !self.initialized && !self.stale() {
            // Before initialization an input is the value at the start time.
            if let Some(s) = self.span.as_mut() {
                s.set_current_wind(&self.inputs.wind);
                s.set_current_inputs(&self.inputs.loads, self.inputs.ground);
                self.moved();
                self.left_memo();
            }
        }
        Ok(())
    }

    fn get(&mut self, vr: u32) -> Result<Value, ModelError> {
        if let Some(v) = settable_value(&self.params, &mut self.inputs, vr) {
            return Ok(v);
        }
        let f = |x: f64| Ok(Value::Float64(x));
        match vr {
            VR_MAX_AZ => {
                self.settle()?;
                let v1 = self.max_az_v1;
                let s = self.built()?;
                f(s.max_deck_acceleration().unwrap_or(v1))
            }
            v if (vr_mode(1)..=vr_mode(MODES)).contains(&v) => {
                // Computed on the first read (a bridge file's modes are left until then).
                let freqs = self.built()?.frequencies(MODES).map_err(Self::structure_error)?;
                f(freqs.get((v - vr_mode(1)) as usize).copied().unwrap_or(0.0))
            }
            v if span_mid_of(v).is_some() => {
                let (j, q) = span_mid_of(v).expect("checked");
                self.settle()?;
                let m = self.built()?.span_midspan(j - 1);
                f([m.uy, m.uz, m.ay, m.az][q])
            }
            _ => match layout::decode(vr, WHEELSETS) {
                Some((k, WheelsetVar::Motion(side, q))) => {
                    let m = self.motion(k, side)?;
                    f([m.uy, m.uz, m.rx, m.vy, m.vz, m.wx][q])
                }
                _ => Err(ModelError::new(format!("vr {vr} is unknown"))),
            },
        }
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), ModelError> {
        if self.params.file.is_empty() {
            self.params.span.validate().map_err(Self::structure_error)?;
        }
        let (loads, ground, wind) = (self.inputs.loads.clone(), self.inputs.ground, self.inputs.wind);
        let s = self.built()?;
        s.set_current_wind(&wind);
        s.set_current_inputs(&loads, ground);
        self.max_az_v1 = 0.0;
        self.moved();
        self.left_memo();
        (self.pending, self.answered, self.base) = (None, None, None);
        self.last_step = None;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        if self.span.is_none() {
            return Err(ModelError::new("internal: stepping before initialization"));
        }
        self.counters.do_steps += 1;
        if self.repeated_step(h)? {
            return Ok(());
        }
        self.settle()?;
        let from_memo = self.at_memo.get() && self.repeat_fast && self.cheap_response != Some(false);
        let span = self.span.as_mut().expect("checked above");
        let start = span.held_positions();
        self.last_step = None;
        self.answered = None;
        self.base = None;
        let step = PendingStep { h, loads: self.inputs.loads.clone(), ground: self.inputs.ground, wind: self.inputs.wind.to_vec() };
        self.counters.whole_first += 1;
        let result = self.whole_step(&step);
        self.moved();
        self.left_memo();
        result?;
        if from_memo {
            // The first attempt from a saved state: what its repetitions are answered from.
            let span = self.span.as_ref().expect("checked above");
            let rails = rail_motion_vector(span.as_ref(), WHEELSETS);
            self.fill_motion(&rails);
            let memo_id = self.memo.get_mut().as_ref().map_or(0, |m| m.id);
            self.bases_made += 1;
            let end = self.make_from_first.then(|| self.span.as_ref().expect("checked above").save_state());
            self.base = Some(RepeatBase { id: self.bases_made, memo_id, h, start: start.clone(), inputs: self.inputs.clone(), rails, end });
        }
        self.last_step = Some((h, start));
        Ok(())
    }

    fn save_state_keyed(&self, tag: Option<u64>) -> Vec<u8> {
        self.saves.set(self.saves.get() + 1);
        let settable = table::settable_values(table(), &PARAMS, &self.params, &self.inputs, input_slot);
        // The structure's own state only when it is current (a stale one is rebuilt on demand anyway).
        let structure = match (&self.span, self.stale()) {
            (Some(s), false) => Some(s.save_state()),
            _ => None,
        };
        let current = structure.is_some();
        let state = BridgeUnitState {
            settable,
            max_az_v1: self.max_az_v1,
            initialized: self.initialized,
            static_due: self.static_due,
            structure,
            pending: self.pending.clone(),
            answered: self.answered.clone(),
        };
        let bytes = table::encode(&state);
        // Kept for the restores to come (an iterating master restores this state before every
        // repetition of the step).
        let mut memo = self.memo.borrow_mut();
        let id = memo.as_ref().map_or(1, |m| m.id + 1);
        let current = current && self.repeat_fast;
        *memo = current.then(|| Memo { id, key: StateKey::new(tag, &bytes), params: self.params.clone(), inputs: self.inputs.clone(), state, pending_base: self.pending_base });
        self.at_memo.set(current);
        self.core_is_memo.set(current);
        bytes
    }

    fn restore_state_keyed(&mut self, bytes: &[u8], tag: Option<u64>) -> Result<(), ModelError> {
        self.counters.restores += 1;
        if self.restore_memo(bytes, tag)? {
            return Ok(());
        }
        self.restore_decoded(bytes)
    }

    /// The derivative of the outputs of the last step with respect to the end-of-step inputs it took
    /// (the values the unit holds for the current time), the state it started from held: exact for
    /// the wheel forces `wheelset[k].<side>.{Fx,Fy,Fz,Mx}` and `ground.{ay,az}` (the structure is
    /// linear in them), for the rail motions and `span[j].mid.*`; 0 for `mode[i].f`. Refused with
    /// respect to `wheelset[k].x` and `span[j].wind.u` (on which the outputs depend nonlinearly),
    /// for `deck.max_az` (a running maximum), and before a step (after instantiation, initialization
    /// or a restored state: the step is not known).
    fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> Result<(), ModelError> {
        let mut seed_loads = self.inputs.loads.clone();
        seed_loads.iter_mut().for_each(|l| l.rails = Default::default());
        let mut ground = GroundAcceleration::default();
        for (&vr, &s) in knowns.iter().zip(seed) {
            match vr {
                VR_GROUND_AY => ground.ay += s,
                VR_GROUND_AZ => ground.az += s,
                _ => match layout::decode(vr, WHEELSETS) {
                    Some((k, WheelsetVar::Force(side, q))) => *rail_field(&mut seed_loads[k - 1].rails[side.index()], q) += s,
                    _ => {
                        let name = table().variables.iter().find(|v| v.vr == vr).map_or_else(String::new, |v| v.name.clone());
                        return Err(ModelError::new(format!(
                            "derivatives are provided with respect to the wheel forces and ground.ay, ground.az only, not {name} (vr {vr}): the outputs depend on it nonlinearly"
                        )));
                    }
                },
            }
        }
        let Some((h, start)) = self.last_step.clone() else {
            return Err(ModelError::new(
                "the derivative is that of the last step's outputs with respect to the inputs it took: call it after fmi3DoStep (none since instantiation, initialization or fmi3SetFMUState)",
            ));
        };
        let span = self.span.as_mut().ok_or_else(|| ModelError::new("internal: no structure after a step"))?;
        let d = span.step_sensitivity(h, &start, &seed_loads, ground).map_err(Self::structure_error)?;
        for (out, &vr) in sensitivity.iter_mut().zip(unknowns) {
            *out = match vr {
                v if (vr_mode(1)..=vr_mode(MODES)).contains(&v) => 0.0,
                v if span_mid_of(v).is_some() => {
                    let (j, q) = span_mid_of(v).expect("checked");
                    d.midspan.get(j - 1).map_or(0.0, |m| [m.uy, m.uz, m.ay, m.az][q])
                }
                _ => match layout::decode(vr, WHEELSETS) {
                    Some((k, WheelsetVar::Motion(side, q))) => d.rails[12 * (k - 1) + 6 * side.index() + q],
                    _ => return Err(ModelError::new(format!("derivatives of deck.max_az (vr {vr}), a running maximum, are not provided"))),
                },
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent_and_complete() {
        let d = description();
        assert_eq!(crate::fmi::xml::check(&d), Vec::<String>::new());
        // time + 11 parameters + bridge.file + 2 ground inputs + J × 4 midspan outputs + J wind inputs
        // + 6 frequencies + deck.max_az + K × (1 + 8 inputs + 12 outputs).
        assert_eq!(d.variables.len(), 1 + 11 + 1 + 2 + SPANS * 4 + SPANS + MODES + 1 + WHEELSETS * 21);
        let find = |n: &str| d.variables.iter().find(|v| v.name == n).unwrap_or_else(|| panic!("{n} missing")).vr;
        assert_eq!(find("wheelset[1].left.Fy"), vr_force(1, Side::Left, 1));
        assert_eq!(find("wheelset[16].right.wx"), vr_motion(16, Side::Right, 5));
        assert_eq!(find("span[1].mid.az"), vr_mid(3));
        assert_eq!(find("span[12].mid.ay"), vr_span_mid(12, 2));
        assert_eq!(find("span[12].wind.u"), vr_wind(12));
        assert_eq!(find("mode[6].f"), vr_mode(6));
        for v in &d.variables {
            if let Some((j, q)) = span_mid_of(v.vr) {
                assert_eq!(v.name, format!("span[{j}].mid.{}", ["uy", "uz", "ay", "az"][q]));
            }
        }
    }

    #[test]
    fn every_settable_variable_reads_back_and_every_output_reads() {
        let d = description();
        let mut m = BridgeModel::new(None);
        for v in &d.variables {
            if let Some(Value::Float64(s)) = &v.start {
                let x = s + 1.5;
                m.set(v.vr, &Value::Float64(x)).unwrap();
                assert_eq!(m.get(v.vr).unwrap(), Value::Float64(x), "{}", v.name);
                m.set(v.vr, &Value::Float64(*s)).unwrap();
            }
        }
        m.initialize(0.0).unwrap();
        for v in d.variables.iter().filter(|v| v.causality == crate::fmi::Causality::Output && !v.name.starts_with("mode[")) {
            assert_eq!(m.get(v.vr).unwrap(), Value::Float64(0.0), "{} at rest", v.name);
        }
    }

    #[test]
    fn a_bridge_file_builds_the_fe_bridge_with_its_frequencies() {
        let res = crate::structure::BridgeDefinition::source_resources();
        let mut m = BridgeModel::new(Some(&res));
        m.set(VR_FILE, &Value::String("simple_span".into())).unwrap();
        m.initialize(0.0).unwrap();
        let direct = crate::structure::FeBridge::from_file("simple_span", Some(&res), WHEELSETS, SolveOptions::default()).unwrap();
        let f = direct.frequencies(MODES).unwrap();
        for i in 1..=MODES {
            assert_eq!(m.get(vr_mode(i)).unwrap(), Value::Float64(f[i - 1]), "mode {i}");
        }
        // span 2 does not exist on this one-span bridge
        assert_eq!(m.get(vr_span_mid(2, 1)).unwrap(), Value::Float64(0.0));
    }

    #[test]
    fn a_missing_bridge_file_is_an_error_naming_the_variable_and_file() {
        let mut m = BridgeModel::new(None);
        m.set(VR_FILE, &Value::String("nowhere".into())).unwrap();
        let e = m.initialize(0.0).unwrap_err().0;
        assert!(e.contains("bridge.file (vr 12)") && e.contains("nowhere"), "{e}");
    }
}
