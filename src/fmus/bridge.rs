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

use std::path::Path;

use crate::interface::{names, GroundAcceleration, RailLoad, RailMotion, Side, WheelsetLoad};
use crate::fmi::{
    ByteReader, ByteWriter, DefaultExperiment, FmuModel, ModelDescription, ModelError, StateError, Unit, UnitDefinition,
    Value, Variability, Variable,
};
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
const VR_WHEELSET: u32 = 100;
const OFF_FORCE: [u32; 2] = [1, 5];
const OFF_MOTION: [u32; 2] = [10, 20];

/// Value reference of `wheelset[k].x` (k from 1).
pub fn vr_wheelset_x(k: usize) -> u32 {
    VR_WHEELSET * k as u32
}

/// Value reference of `wheelset[k].<side>.<Fx|Fy|Fz|Mx>` (`q` the index in
/// [`names::FORCE_QUANTITIES`]).
pub fn vr_force(k: usize, side: Side, q: usize) -> u32 {
    vr_wheelset_x(k) + OFF_FORCE[side.index()] + q as u32
}

/// Value reference of `wheelset[k].<side>.<uy|uz|rx|vy|vz|wx>` (`q` the index in
/// [`names::MOTION_QUANTITIES`]).
pub fn vr_motion(k: usize, side: Side, q: usize) -> u32 {
    vr_wheelset_x(k) + OFF_MOTION[side.index()] + q as u32
}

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

fn float_param(name: &str, vr: u32, start: f64, unit: Option<&'static str>, min: Option<f64>, max: Option<f64>, text: &str) -> Variable {
    let mut v = Variable::parameter(name, vr, Value::Float64(start), Variability::Fixed).bounds(min, max).describe(text);
    v.unit = unit;
    v
}

/// The bridge unit's model description: every variable with its vr, causality, unit, start value
/// (from [`SimpleSpanParams::default`]) and description.
pub fn description() -> ModelDescription {
    let p = SimpleSpanParams::default();
    let mut vars = vec![
        Variable::time(0),
        float_param("span.L", VR_L, p.length, Some("m"), Some(0.0), None, "Span length between the supports, m (default: 21 m precast box girder)"),
        float_param("span.EIy", VR_EIY, p.ei_y, Some("N.m2"), Some(0.0), None, "Vertical bending stiffness, N.m2 (default: E = 36 GPa, Iy = 1.2 m4)"),
        float_param("span.EIz", VR_EIZ, p.ei_z, Some("N.m2"), Some(0.0), None, "Lateral bending stiffness, N.m2 (default: E = 36 GPa, Iz = 9.6 m4)"),
        float_param("span.GJ", VR_GJ, p.gj, Some("N.m2"), Some(0.0), None, "Torsional stiffness, N.m2 (default: G = 15 GPa, Bredt J = 2.26 m4)"),
        float_param("span.m", VR_M, p.mass, Some("kg/m"), Some(0.0), None, "Mass per unit length incl. track and ballast, kg/m (default 14 t/m)"),
        float_param("span.Im", VR_IM, p.im, Some("kg.m2/m"), Some(0.0), None, "Torsional mass moment of inertia per unit length, kg.m2/m (default 55 t.m2/m)"),
        float_param("span.zeta", VR_ZETA, p.zeta, None, Some(0.0), Some(0.99), "Rayleigh damping ratio of the first two vertical modes, 1 (default 1 %, EN 1991-2 Table 6.6)"),
        Variable::parameter("span.elements", VR_ELEMENTS, Value::Int32(p.elements as i32), Variability::Fixed)
            .bounds(Some(2.0), Some(200.0))
            .describe("Number of beam elements along the span (default 20: node at midspan, first three vertical frequencies within 0.01 %)"),
        Variable::parameter("span.substeps", VR_SUBSTEPS, Value::Int32(p.substeps as i32), Variability::Fixed)
            .bounds(Some(1.0), Some(100000.0))
            .describe("Newmark/HHT sub-steps per communication step (inputs interpolated linearly across them)"),
        float_param("span.hhtAlpha", VR_HHT, p.hht_alpha, None, Some(-1.0 / 3.0), Some(0.0), "HHT-alpha parameter in [-1/3, 0]; 0 = Newmark average acceleration"),
        float_param("track.railHalfDistance", VR_RAIL_Y, p.rail_half_distance, Some("m"), Some(0.0), None, "Distance of each rail's centre line from the track centre line, m (0.7535 m: standard gauge)"),
        Variable::parameter("bridge.file", VR_FILE, Value::String(String::new()), Variability::Fixed).describe(
            "Bridge file: empty = the v1 simply supported span of the span.* parameters; otherwise a name in the unit's resources/bridges (alverca, volga, simple_span) or a path to a bridge TOML file, which then defines the structure (span.substeps and span.hhtAlpha still apply; the other span.* parameters are ignored)",
        ),
        Variable::input("ground.ay", VR_GROUND_AY, 0.0).unit("m/s2").describe("Lateral ground acceleration (uniform seismic excitation), m/s2"),
        Variable::input("ground.az", VR_GROUND_AZ, 0.0).unit("m/s2").describe("Vertical ground acceleration (uniform seismic excitation), m/s2"),
    ];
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
            Variable::output(format!("mode[{i}].f"), vr_mode(i))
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
    vec![
        UnitDefinition::new("s", &[("s", 1)]),
        UnitDefinition::new("m", &[("m", 1)]),
        UnitDefinition::new("rad", &[("rad", 1)]),
        UnitDefinition::new("m/s", &[("m", 1), ("s", -1)]),
        UnitDefinition::new("rad/s", &[("rad", 1), ("s", -1)]),
        UnitDefinition::new("m/s2", &[("m", 1), ("s", -2)]),
        UnitDefinition::new("Hz", &[("s", -1)]),
        UnitDefinition::new("N", &[("kg", 1), ("m", 1), ("s", -2)]),
        UnitDefinition::new("N.m", &[("kg", 1), ("m", 2), ("s", -2)]),
        UnitDefinition::new("N.m2", &[("kg", 1), ("m", 3), ("s", -2)]),
        UnitDefinition::new("kg/m", &[("kg", 1), ("m", -1)]),
        UnitDefinition::new("kg.m2/m", &[("kg", 1), ("m", 1)]),
    ]
}

/// The bridge unit's model: parameters, the inputs last set, and the structure once built.
pub struct BridgeModel {
    params: SimpleSpanParams,
    /// `bridge.file`: empty for the v1 span.
    file: String,
    /// The FMU's `resources/` folder, where bridge names are looked up.
    resources: Option<std::path::PathBuf>,
    /// Inputs as last set: before initialization the values at the start time, afterwards the values
    /// at the end of the next step.
    loads: Vec<WheelsetLoad>,
    ground: GroundAcceleration,
    wind: [f64; SPANS],
    /// Built lazily from the parameters (for outputs in Initialization Mode) and at initialization.
    span: Option<Structure>,
    /// The parameters and file the structure was built from.
    built_from: Option<(SimpleSpanParams, String)>,
    /// The lowest [`MODES`] frequencies of the built structure (Hz), 0 where it has fewer.
    freqs: [f64; MODES],
    /// Running maximum |midspan az| of the v1 span (the FE bridge tracks its own over the deck).
    max_az_v1: f64,
    /// `initialize` has run: inputs set now are end-of-step values.
    initialized: bool,
    /// Rail motion per (wheelset, side), computed on the first Get after the span moved: the six
    /// outputs of a rail share one shape-function evaluation.
    motion_cache: Vec<Option<RailMotion>>,
}

impl BridgeModel {
    /// A model with the default parameters, the v1 span and zero inputs; `resources` is the FMU's
    /// resources folder (bridge names are looked up in its `bridges/`).
    pub fn new(resources: Option<&Path>) -> Self {
        BridgeModel {
            params: SimpleSpanParams::default(),
            file: String::new(),
            resources: resources.map(Path::to_path_buf),
            loads: vec![WheelsetLoad::default(); WHEELSETS],
            ground: GroundAcceleration::default(),
            wind: [0.0; SPANS],
            span: None,
            built_from: None,
            freqs: [0.0; MODES],
            max_az_v1: 0.0,
            initialized: false,
            motion_cache: vec![None; 2 * WHEELSETS],
        }
    }

    fn structure_error(e: StructureError) -> ModelError {
        // Name the parameter's value reference too, when the error is about one.
        if let StructureError::InvalidParameter { name, .. } = &e {
            if let Some(v) = description().variables.iter().find(|v| v.name == *name) {
                return ModelError::new(format!("{e} (vr {})", v.vr));
            }
        }
        ModelError::new(e.to_string())
    }

    fn stale(&self) -> bool {
        match &self.built_from {
            Some((p, f)) => self.span.is_none() || p != &self.params || f != &self.file,
            None => true,
        }
    }

    /// A new structure from the current parameters and file.
    fn build(&self) -> Result<Structure, ModelError> {
        if self.file.is_empty() {
            crate::structure::simple_span_model(&self.params, WHEELSETS).map_err(Self::structure_error)
        } else {
            if self.params.substeps < 1 {
                return Err(ModelError::new(format!("span.substeps (vr {VR_SUBSTEPS}): expected at least 1 but got 0")));
            }
            if !(-1.0 / 3.0..=0.0).contains(&self.params.hht_alpha) {
                return Err(ModelError::new(format!(
                    "span.hhtAlpha (vr {VR_HHT}): expected a value in [-1/3, 0] but got {}",
                    self.params.hht_alpha
                )));
            }
            let options = SolveOptions { substeps: self.params.substeps, hht_alpha: self.params.hht_alpha, ..SolveOptions::default() };
            crate::structure::bridge_file_model(&self.file, self.resources.as_deref(), WHEELSETS, options)
                .map_err(|e| ModelError::new(format!("bridge.file (vr {VR_FILE}) `{}`: {e}", self.file)))
        }
    }

    /// The structure, built from the current parameters if needed, holding the current inputs.
    fn built(&mut self) -> Result<&mut Structure, ModelError> {
        if self.stale() {
            let mut s = self.build()?;
            s.set_current_wind(&self.wind);
            s.set_current_inputs(&self.loads, self.ground);
            self.freqs = lowest(s.frequencies(MODES));
            self.span = Some(s);
            self.built_from = Some((self.params.clone(), self.file.clone()));
            self.moved();
        }
        Ok(self.span.as_mut().expect("built above"))
    }
    /// The structure built at initialization, for solvers that advance it in process (the monolithic
    /// reference); the unit's outputs are recomputed from it afterwards.
    pub fn structure_mut(&mut self) -> Option<&mut (dyn StructuralModel + 'static)> {
        if self.stale() {
            return None;
        }
        self.moved();
        self.span.as_deref_mut()
    }

    fn motion(&mut self, k: usize, side: Side) -> Result<RailMotion, ModelError> {
        let slot = 2 * (k - 1) + side.index();
        if let Some(m) = self.motion_cache[slot] {
            return Ok(m);
        }
        let m = self.built()?.rail_motion(k - 1, side);
        self.motion_cache[slot] = Some(m);
        Ok(m)
    }

    /// The span moved (or was rebuilt, restored, or got new current inputs): forget cached motions.
    fn moved(&mut self) {
        self.motion_cache.iter_mut().for_each(|m| *m = None);
    }

    fn params_to_f64(p: &SimpleSpanParams) -> [f64; 11] {
        [
            p.length,
            p.ei_y,
            p.ei_z,
            p.gj,
            p.mass,
            p.im,
            p.zeta,
            p.elements as f64,
            p.substeps as f64,
            p.hht_alpha,
            p.rail_half_distance,
        ]
    }

    fn params_from_f64(a: &[f64]) -> SimpleSpanParams {
        SimpleSpanParams {
            length: a[0],
            ei_y: a[1],
            ei_z: a[2],
            gj: a[3],
            mass: a[4],
            im: a[5],
            zeta: a[6],
            elements: a[7] as usize,
            substeps: a[8] as usize,
            hht_alpha: a[9],
            rail_half_distance: a[10],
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

/// Decode a wheelset value reference into (k, offset).
fn wheelset_of(vr: u32) -> Option<(usize, u32)> {
    let k = (vr / VR_WHEELSET) as usize;
    (1..=WHEELSETS).contains(&k).then_some((k, vr % VR_WHEELSET))
}

fn float(v: &Value) -> Result<f64, ModelError> {
    match v {
        Value::Float64(x) => Ok(*x),
        other => Err(ModelError::new(format!("expected a Float64 but got {other}"))),
    }
}

fn count(v: &Value) -> Result<usize, ModelError> {
    match v {
        Value::Int32(n) if *n >= 0 => Ok(*n as usize),
        other => Err(ModelError::new(format!("expected a non-negative Int32 but got {other}"))),
    }
}

fn rail_field(r: &mut RailLoad, q: u32) -> &mut f64 {
    match q {
        0 => &mut r.fx,
        1 => &mut r.fy,
        2 => &mut r.fz,
        _ => &mut r.mx,
    }
}

fn rail_value(r: &RailLoad, q: u32) -> f64 {
    [r.fx, r.fy, r.fz, r.mx][q as usize]
}

fn string(v: &Value) -> Result<String, ModelError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        other => Err(ModelError::new(format!("expected a String but got {other}"))),
    }
}

const N_INPUTS: usize = 2 + 9 * WHEELSETS + SPANS;

fn lowest(freqs: Vec<f64>) -> [f64; MODES] {
    let mut out = [0.0; MODES];
    for (slot, x) in out.iter_mut().zip(freqs) {
        *slot = x;
    }
    out
}

impl FmuModel for BridgeModel {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError> {
        let p = &mut self.params;
        let param = |slot: &mut f64| -> Result<bool, ModelError> {
            *slot = float(value)?;
            Ok(true)
        };
        let is_param = match vr {
            VR_L => param(&mut p.length)?,
            VR_EIY => param(&mut p.ei_y)?,
            VR_EIZ => param(&mut p.ei_z)?,
            VR_GJ => param(&mut p.gj)?,
            VR_M => param(&mut p.mass)?,
            VR_IM => param(&mut p.im)?,
            VR_ZETA => param(&mut p.zeta)?,
            VR_HHT => param(&mut p.hht_alpha)?,
            VR_RAIL_Y => param(&mut p.rail_half_distance)?,
            VR_ELEMENTS => {
                p.elements = count(value)?;
                true
            }
            VR_SUBSTEPS => {
                p.substeps = count(value)?;
                true
            }
            VR_FILE => {
                self.file = string(value)?.trim().to_string();
                true
            }
            VR_GROUND_AY => {
                self.ground.ay = float(value)?;
                false
            }
            VR_GROUND_AZ => {
                self.ground.az = float(value)?;
                false
            }
            v if (vr_wind(1)..=vr_wind(SPANS)).contains(&v) => {
                self.wind[(v - vr_wind(1)) as usize] = float(value)?;
                false
            }
            _ => {
                let (k, off) = wheelset_of(vr).ok_or_else(|| ModelError::new(format!("vr {vr} is not settable")))?;
                let x = float(value)?;
                let load = &mut self.loads[k - 1];
                match off {
                    0 => load.x = x,
                    1..=4 => *rail_field(&mut load.rails[0], off - 1) = x,
                    5..=8 => *rail_field(&mut load.rails[1], off - 5) = x,
                    _ => return Err(ModelError::new(format!("vr {vr} is not settable"))),
                }
                false
            }
        };
        if !is_param && !self.initialized && !self.stale() {
            // Before initialization an input is the value at the start time.
            if let Some(s) = self.span.as_mut() {
                s.set_current_wind(&self.wind);
                s.set_current_inputs(&self.loads, self.ground);
                self.moved();
            }
        }
        Ok(())
    }

    fn get(&mut self, vr: u32) -> Result<Value, ModelError> {
        let p = &self.params;
        let f = |x: f64| Ok(Value::Float64(x));
        match vr {
            VR_L => f(p.length),
            VR_EIY => f(p.ei_y),
            VR_EIZ => f(p.ei_z),
            VR_GJ => f(p.gj),
            VR_M => f(p.mass),
            VR_IM => f(p.im),
            VR_ZETA => f(p.zeta),
            VR_HHT => f(p.hht_alpha),
            VR_RAIL_Y => f(p.rail_half_distance),
            VR_ELEMENTS => Ok(Value::Int32(p.elements as i32)),
            VR_SUBSTEPS => Ok(Value::Int32(p.substeps as i32)),
            VR_FILE => Ok(Value::String(self.file.clone())),
            VR_GROUND_AY => f(self.ground.ay),
            VR_GROUND_AZ => f(self.ground.az),
            VR_MAX_AZ => {
                let v1 = self.max_az_v1;
                let s = self.built()?;
                f(s.max_deck_acceleration().unwrap_or(v1))
            }
            v if (vr_wind(1)..=vr_wind(SPANS)).contains(&v) => f(self.wind[(v - vr_wind(1)) as usize]),
            v if (vr_mode(1)..=vr_mode(MODES)).contains(&v) => {
                self.built()?;
                f(self.freqs[(v - vr_mode(1)) as usize])
            }
            v if span_mid_of(v).is_some() => {
                let (j, q) = span_mid_of(v).expect("checked");
                let m = self.built()?.span_midspan(j - 1);
                f([m.uy, m.uz, m.ay, m.az][q])
            }
            _ => {
                let (k, off) = wheelset_of(vr).ok_or_else(|| ModelError::new(format!("vr {vr} is unknown")))?;
                let load = &self.loads[k - 1];
                match off {
                    0 => f(load.x),
                    1..=4 => f(rail_value(&load.rails[0], off - 1)),
                    5..=8 => f(rail_value(&load.rails[1], off - 5)),
                    10..=15 | 20..=25 => {
                        let side = if off < 20 { Side::Left } else { Side::Right };
                        let m = self.motion(k, side)?;
                        f([m.uy, m.uz, m.rx, m.vy, m.vz, m.wx][(off % 10) as usize])
                    }
                    _ => Err(ModelError::new(format!("vr {vr} is unknown"))),
                }
            }
        }
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), ModelError> {
        if self.file.is_empty() {
            self.params.validate().map_err(Self::structure_error)?;
        }
        let (loads, ground, wind) = (self.loads.clone(), self.ground, self.wind);
        let s = self.built()?;
        s.set_current_wind(&wind);
        s.set_current_inputs(&loads, ground);
        self.max_az_v1 = 0.0;
        self.moved();
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        let span = self.span.as_mut().ok_or_else(|| ModelError::new("internal: stepping before initialization"))?;
        span.set_wind(&self.wind);
        let result = span.step(h, &self.loads, self.ground).map_err(Self::structure_error);
        if span.max_deck_acceleration().is_none() {
            let az = span.span_midspan(0).az.abs();
            if az > self.max_az_v1 {
                self.max_az_v1 = az;
            }
        }
        self.moved();
        result
    }

    fn save_state(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        w.f64s(&Self::params_to_f64(&self.params));
        w.u64(self.file.len() as u64);
        w.bytes(self.file.as_bytes());
        let mut inputs = vec![self.ground.ay, self.ground.az];
        for l in &self.loads {
            inputs.push(l.x);
            for r in &l.rails {
                inputs.extend([r.fx, r.fy, r.fz, r.mx]);
            }
        }
        inputs.extend(self.wind);
        w.f64s(&inputs);
        w.f64(self.max_az_v1);
        w.bool(self.initialized);
        // The structure's own state only when it is current (a stale one is rebuilt on demand anyway).
        match (&self.span, self.stale()) {
            (Some(s), false) => {
                w.bool(true);
                w.f64s(&s.save_state().to_f64s());
            }
            _ => w.bool(false),
        }
        w.buf
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let e = |e: StateError| ModelError::new(format!("bridge state: {e}"));
        let mut r = ByteReader::new(bytes);
        let p = r.f64s().map_err(e)?;
        let n = r.u64().map_err(e)? as usize;
        let file = String::from_utf8(r.take(n).map_err(e)?.to_vec())
            .map_err(|_| ModelError::new("bridge state: bridge.file is not UTF-8"))?;
        let inputs = r.f64s().map_err(e)?;
        let max_az_v1 = r.f64().map_err(e)?;
        let initialized = r.bool().map_err(e)?;
        let has_span = r.bool().map_err(e)?;
        let span_state = if has_span { Some(r.f64s().map_err(e)?) } else { None };
        r.finish().map_err(e)?;
        if p.len() != 11 || inputs.len() != N_INPUTS {
            return Err(ModelError::new(format!(
                "bridge state: expected 11 parameters and {N_INPUTS} inputs but got {} and {}",
                p.len(),
                inputs.len()
            )));
        }
        if let Some(bad) = p.iter().chain(&inputs).chain([&max_az_v1]).find(|x| !x.is_finite()) {
            return Err(ModelError::new(format!("bridge state: expected finite values but found {bad}")));
        }
        let params = Self::params_from_f64(&p);
        let mut loads = vec![WheelsetLoad::default(); WHEELSETS];
        for (k, l) in loads.iter_mut().enumerate() {
            let c = &inputs[2 + 9 * k..2 + 9 * (k + 1)];
            l.x = c[0];
            for s in 0..2 {
                l.rails[s] = RailLoad { fx: c[1 + 4 * s], fy: c[2 + 4 * s], fz: c[3 + 4 * s], mx: c[4 + 4 * s] };
            }
        }
        let mut wind = [0.0; SPANS];
        wind.copy_from_slice(&inputs[2 + 9 * WHEELSETS..]);
        let wanted = (params, file);
        // Reuse the built structure when it matches (no re-assembly on every restore of the same unit).
        let reusable = !self.stale() && self.built_from.as_ref() == Some(&wanted);
        let span = match span_state {
            Some(state) => {
                let mut s = if reusable {
                    self.span.take().ok_or_else(|| ModelError::new("internal: no structure"))?
                } else {
                    let mut probe = BridgeModel::new(self.resources.as_deref());
                    probe.params = wanted.0;
                    probe.file = wanted.1.clone();
                    probe.build()?
                };
                if let Err(err) = StructureState::from_f64s(&state).and_then(|state| s.restore_state(&state)) {
                    if reusable {
                        self.span = Some(s);
                    }
                    return Err(Self::structure_error(err));
                }
                Some(s)
            }
            None => None,
        };
        if let Some(s) = &span {
            self.freqs = lowest(s.frequencies(MODES));
        }
        self.params = wanted.0;
        self.file = wanted.1.clone();
        self.ground = GroundAcceleration { ay: inputs[0], az: inputs[1] };
        self.loads = loads;
        self.wind = wind;
        self.max_az_v1 = max_az_v1;
        self.built_from = span.as_ref().map(|_| wanted);
        self.span = span;
        self.initialized = initialized;
        self.moved();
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
        let f = direct.frequencies(MODES);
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
