//! What a unit declares (its variables, units and token) and the one narrow trait its model implements.
//!
//! A unit is a [`Unit`]: a fixed instantiation token, a function that builds its
//! [`ModelDescription`] (the single source of truth for names, value references, causality,
//! variability, units, start values and descriptions) and a factory for its [`FmuModel`]. The generic
//! layer (`instance`, `exports`) does every FMI check before it calls the model, so a model only sees
//! known value references, values of the declared type that are finite and within their bounds, and
//! calls in a legal order.

use std::fmt;
use std::path::Path;

/// The value types of FMI 3.0 (`fmi3Get<Type>`/`fmi3Set<Type>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi3Float32`.
    Float32,
    /// `fmi3Float64`.
    Float64,
    /// `fmi3Int8`.
    Int8,
    /// `fmi3UInt8`.
    UInt8,
    /// `fmi3Int16`.
    Int16,
    /// `fmi3UInt16`.
    UInt16,
    /// `fmi3Int32`.
    Int32,
    /// `fmi3UInt32`.
    UInt32,
    /// `fmi3Int64`.
    Int64,
    /// `fmi3UInt64`.
    UInt64,
    /// `fmi3Boolean`.
    Boolean,
    /// `fmi3String`.
    String,
    /// `fmi3Binary`.
    Binary,
    /// `fmi3Clock`.
    Clock,
}

impl VarType {
    /// The type's name as in the FMI function names and the XML element names.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Float32 => "Float32",
            VarType::Float64 => "Float64",
            VarType::Int8 => "Int8",
            VarType::UInt8 => "UInt8",
            VarType::Int16 => "Int16",
            VarType::UInt16 => "UInt16",
            VarType::Int32 => "Int32",
            VarType::UInt32 => "UInt32",
            VarType::Int64 => "Int64",
            VarType::UInt64 => "UInt64",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Binary => "Binary",
            VarType::Clock => "Clock",
        }
    }
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A variable's value, of one of the types the layer can carry to a model (serde-derived: the units
/// save their parameters and inputs as values in their FMU states).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Value {
    /// A `Float64` value.
    Float64(f64),
    /// An `Int32` value.
    Int32(i32),
    /// A `UInt32` value.
    UInt32(u32),
    /// An `Int64` value.
    Int64(i64),
    /// A `Boolean` value.
    Boolean(bool),
    /// A `String` value (UTF-8).
    String(String),
}

impl Value {
    /// The FMI type of this value.
    pub fn var_type(&self) -> VarType {
        match self {
            Value::Float64(_) => VarType::Float64,
            Value::Int32(_) => VarType::Int32,
            Value::UInt32(_) => VarType::UInt32,
            Value::Int64(_) => VarType::Int64,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        }
    }

    /// The value as a real number, for bound checks (`None` for booleans and strings).
    pub fn as_number(&self) -> Option<f64> {
        match *self {
            Value::Float64(v) => Some(v),
            Value::Int32(v) => Some(v as f64),
            Value::UInt32(v) => Some(v as f64),
            Value::Int64(v) => Some(v as f64),
            Value::Boolean(_) | Value::String(_) => None,
        }
    }

    /// The text of the value in `modelDescription.xml` (shortest decimal that reads back exactly).
    pub fn xml_text(&self) -> String {
        match self {
            Value::Float64(v) => format!("{v:?}").trim_end_matches(".0").to_string(),
            Value::Int32(v) => v.to_string(),
            Value::UInt32(v) => v.to_string(),
            Value::Int64(v) => v.to_string(),
            Value::Boolean(v) => v.to_string(),
            Value::String(s) => s.clone(),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::String(s) => write!(f, "\"{s}\""),
            other => f.write_str(&other.xml_text()),
        }
    }
}

/// `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before initialization (and in Step Mode if tunable).
    Parameter,
    /// Set by the importer at every communication point.
    Input,
    /// Computed by the model.
    Output,
    /// The independent variable (time); exactly one per unit.
    Independent,
}

impl Causality {
    /// The XML attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Independent => "independent",
        }
    }
}

/// `variability` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May change at communication points (tunable parameters).
    Tunable,
    /// Changes only at communication points (non-real types).
    Discrete,
    /// Varies continuously in time.
    Continuous,
}

impl Variability {
    /// The XML attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// One scalar variable of a unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Structured name, e.g. `wheelset[1].left.Fy`.
    pub name: String,
    /// Value reference, unique within the unit.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value: required for parameters and inputs, absent for outputs (`initial="calculated"`)
    /// and for the independent variable. Its type is the variable's type.
    pub start: Option<Value>,
    /// Type, when there is no start value to carry it (outputs, time).
    pub var_type: VarType,
    /// Unit name (one of the unit's [`UnitDefinition`]s), or `None` for dimensionless.
    pub unit: Option<&'static str>,
    /// Smallest allowed value (checked by every Set).
    pub min: Option<f64>,
    /// Largest allowed value (checked by every Set).
    pub max: Option<f64>,
    /// One sentence, with the SI unit and, for a default, its source.
    pub description: String,
    /// Outputs: the value references of the inputs the output depends on, when declared (written as
    /// the ModelStructure `dependencies`, kind `dependent`); `None` declares nothing, which FMI reads
    /// as a dependence on every input. A unit that declares them for any output provides
    /// `fmi3GetDirectionalDerivative` ([`FmuModel::directional_derivative`]).
    pub dependencies: Option<Vec<u32>>,
}

impl Variable {
    fn new(name: impl Into<String>, vr: u32, var_type: VarType, causality: Causality, variability: Variability) -> Self {
        Variable {
            name: name.into(),
            vr,
            causality,
            variability,
            start: None,
            var_type,
            unit: None,
            min: None,
            max: None,
            description: String::new(),
            dependencies: None,
        }
    }

    /// The independent variable `time` (s).
    pub fn time(vr: u32) -> Self {
        Variable::new("time", vr, VarType::Float64, Causality::Independent, Variability::Continuous)
            .unit("s")
            .describe("Simulation time, s")
    }

    /// A parameter with its start value (its type is the start value's type).
    pub fn parameter(name: impl Into<String>, vr: u32, start: Value, variability: Variability) -> Self {
        let mut v = Variable::new(name, vr, start.var_type(), Causality::Parameter, variability);
        v.start = Some(start);
        v
    }

    /// A continuous `Float64` input with its start value.
    pub fn input(name: impl Into<String>, vr: u32, start: f64) -> Self {
        let mut v = Variable::new(name, vr, VarType::Float64, Causality::Input, Variability::Continuous);
        v.start = Some(Value::Float64(start));
        v
    }

    /// A continuous `Float64` output.
    pub fn output(name: impl Into<String>, vr: u32) -> Self {
        Variable::new(name, vr, VarType::Float64, Causality::Output, Variability::Continuous)
    }

    /// With these declared dependencies (value references of inputs; see [`Variable::dependencies`]).
    pub fn depends_on(mut self, inputs: Vec<u32>) -> Self {
        self.dependencies = Some(inputs);
        self
    }

    /// With this unit.
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    /// With these bounds (inclusive).
    pub fn bounds(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    /// With this description.
    pub fn describe(mut self, text: impl Into<String>) -> Self {
        self.description = text.into();
        self
    }

    /// Check `value` as every `fmi3Set*` does and as every restored FMU state is checked: the
    /// variable's type, a finite number, and the bounds `min`/`max` (inclusive). The message names the
    /// variable, what was expected and what came.
    pub fn check_value(&self, value: &Value) -> Result<(), String> {
        if value.var_type() != self.var_type {
            return Err(format!("expected a value of type {} but was a {} ({value}) for {}", self.var_type, value.var_type(), self.label()));
        }
        if let Some(x) = value.as_number() {
            if !x.is_finite() {
                return Err(format!("expected a finite value but was {x} for {}", self.label()));
            }
            if let Some(min) = self.min.filter(|&m| x < m) {
                return Err(format!("expected a value >= {min} but was {} for {}{}", short(x), self.label(), self.range_text()));
            }
            if let Some(max) = self.max.filter(|&m| x > m) {
                return Err(format!("expected a value <= {max} but was {} for {}{}", short(x), self.label(), self.range_text()));
            }
        }
        Ok(())
    }

    /// ` (bounds [min, max])`, or nothing without bounds.
    fn range_text(&self) -> String {
        match (self.min, self.max) {
            (None, None) => String::new(),
            (min, max) => format!(
                " (bounds [{}, {}])",
                min.map_or("-inf".to_string(), |m| m.to_string()),
                max.map_or("inf".to_string(), |m| m.to_string())
            ),
        }
    }

    /// `name (vr N)`, the way every message names a variable.
    pub fn label(&self) -> String {
        format!("{} (vr {})", self.name, self.vr)
    }
}

/// A number as in messages: plain decimal, or scientific when the decimal would be long (1e-300).
fn short(x: f64) -> String {
    let s = x.to_string();
    if s.len() > 20 {
        format!("{x:e}")
    } else {
        s
    }
}

/// A unit of measure, by its exponents of the SI base units.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnitDefinition {
    /// Name used in `unit="..."`, e.g. `N`.
    pub name: &'static str,
    /// Exponents of the SI base units, e.g. `[("kg", 1), ("m", 1), ("s", -2)]`; `rad` is the
    /// attribute `rad` of FMI's `BaseUnit`.
    pub base: Vec<(&'static str, i32)>,
}

impl UnitDefinition {
    /// A unit from its base exponents.
    pub fn new(name: &'static str, base: &[(&'static str, i32)]) -> Self {
        UnitDefinition { name, base: base.to_vec() }
    }
}

/// The `DefaultExperiment` element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    /// Start time, s.
    pub start_time: f64,
    /// Stop time, s.
    pub stop_time: f64,
    /// Communication step size, s.
    pub step_size: f64,
}

/// Everything `modelDescription.xml` says about a unit.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `modelName`.
    pub model_name: String,
    /// `modelIdentifier`: the name of the shared library in `binaries/`.
    pub model_identifier: &'static str,
    /// `instantiationToken`; changes whenever the variables change.
    pub instantiation_token: &'static str,
    /// `description`.
    pub description: String,
    /// `version` of the unit.
    pub version: String,
    /// Units of measure used by the variables.
    pub units: Vec<UnitDefinition>,
    /// `DefaultExperiment`, if any.
    pub default_experiment: Option<DefaultExperiment>,
    /// The variables, in the order they are written.
    pub variables: Vec<Variable>,
}

impl ModelDescription {
    /// Whether the unit provides `fmi3GetDirectionalDerivative` (`providesDirectionalDerivatives`):
    /// exactly when it declares the dependencies of some output ([`Variable::dependencies`]).
    pub fn provides_directional_derivatives(&self) -> bool {
        self.variables.iter().any(|v| v.dependencies.is_some())
    }
}

/// An error a model reports; the layer prefixes the FMI function name and logs it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ModelError(pub String);

impl ModelError {
    /// An error with this message (which names the variable or parameter, expected and actual value).
    pub fn new(message: impl Into<String>) -> Self {
        ModelError(message.into())
    }
}

/// The one trait a unit's model implements. It never sees an FMI type: the layer has already checked
/// the call sequence, the value reference, the type, finiteness and bounds.
///
/// Step semantics (INTERFACE.md): inputs set before `do_step(t, h)` are the values at `t + h`; the model
/// interpolates linearly from the values it held at `t`. Outputs read after the step are at `t + h`.
pub trait FmuModel: Send {
    /// Store `value` for the variable `vr` (a parameter or an input).
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError>;
    /// The current value of the variable `vr` (any causality).
    fn get(&mut self, vr: u32) -> Result<Value, ModelError>;
    /// Entering Initialization Mode at `start_time` (s). A model whose state depends on the start time
    /// (the train's position) takes it here, so that what it answers in Initialization Mode (a coupled
    /// static start) is already at that time. Nothing by default.
    fn enter_initialization(&mut self, start_time: f64) {
        let _ = start_time;
    }
    /// Leaving Initialization Mode at `start_time` (s): check the parameters and build the model; the
    /// inputs set so far are the values at `start_time`.
    fn initialize(&mut self, start_time: f64) -> Result<(), ModelError>;
    /// Advance from `t` by `h > 0` (s).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;
    /// Everything that evolves or was set (parameters, inputs, internal state) as bytes; restoring them
    /// and repeating a step with the same inputs gives bit-identical outputs. `tag` is the identity of
    /// the layer's state the bytes are saved for (`fmi3GetFMUState`: unique in the process, never
    /// reused, see [`crate::fmi::Snapshot`]), `None` for a save through the model's own calls: a model
    /// that keeps what it saved can file it under the tag.
    fn save_state_keyed(&self, tag: Option<u64>) -> Vec<u8>;
    /// Restore what [`FmuModel::save_state_keyed`] wrote. Bytes of the wrong length or content give an
    /// error. `tag` is the state's identity when it has one (`fmi3SetFMUState` of a state the layer
    /// made, or of its clone): it is only ever given with the very bytes `save_state_keyed` returned
    /// for it, by this model or another instance of its unit.
    fn restore_state_keyed(&mut self, bytes: &[u8], tag: Option<u64>) -> Result<(), ModelError>;
    /// [`FmuModel::save_state_keyed`] without identity.
    fn save_state(&self) -> Vec<u8> {
        self.save_state_keyed(None)
    }
    /// [`FmuModel::restore_state_keyed`] without identity.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        self.restore_state_keyed(bytes, None)
    }
    /// `fmi3GetDirectionalDerivative`: `sensitivity[i]` = Σ_j ∂unknowns[i]/∂knowns[j]·seed[j]. The layer
    /// has checked that the unknowns are outputs, the knowns inputs, and the lengths. Only units whose
    /// description declares dependencies are asked ([`ModelDescription::provides_directional_derivatives`]);
    /// the default refuses.
    fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> Result<(), ModelError> {
        let _ = (unknowns, knowns, seed, sensitivity);
        Err(ModelError::new("directional derivatives are not provided"))
    }
}

/// Builds a fresh model; the argument is the FMU's `resources/` directory, when the importer gave it.
pub type ModelFactory = fn(resources: Option<&Path>) -> Result<Box<dyn FmuModel>, ModelError>;

/// A unit the shared library can instantiate.
pub struct Unit {
    /// `modelIdentifier`.
    pub model_identifier: &'static str,
    /// `instantiationToken`; instantiation picks the unit by it.
    pub instantiation_token: &'static str,
    /// Builds the unit's model description (the single source of truth).
    pub description: fn() -> ModelDescription,
    /// Builds a fresh model.
    pub create: ModelFactory,
}

impl fmt::Debug for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Unit")
            .field("model_identifier", &self.model_identifier)
            .field("instantiation_token", &self.instantiation_token)
            .finish()
    }
}
