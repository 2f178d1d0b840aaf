//! What both units build their variable tables and FMU states from: parameter rows (name, vr, unit,
//! bounds, description, and how to read and write the field; the model description, `set`, `get` and
//! the state check all use the same row), the settable values of a state checked against the
//! declared bounds, and the serde encoding of the state payloads.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::fmi::{Causality, ModelDescription, ModelError, UnitDefinition, Value, Variability, Variable};

/// One parameter of a unit whose parameter struct is `P`.
pub struct Param<P> {
    /// Structured name.
    pub name: &'static str,
    /// Value reference.
    pub vr: u32,
    /// Unit of measure, `None` for dimensionless (or strings).
    pub unit: Option<&'static str>,
    /// Smallest allowed value.
    pub min: Option<f64>,
    /// Largest allowed value.
    pub max: Option<f64>,
    /// Description.
    pub text: &'static str,
    /// The field's value.
    pub get: fn(&P) -> Value,
    /// Store a value (already checked by the layer or [`check_settable`]) into the field.
    pub set: fn(&mut P, &Value) -> Result<(), ModelError>,
}

impl<P> Param<P> {
    /// The model-description variable of this row; the start value is the field in `defaults`.
    pub fn variable(&self, defaults: &P) -> Variable {
        let mut v = Variable::parameter(self.name, self.vr, (self.get)(defaults), Variability::Fixed)
            .bounds(self.min, self.max)
            .describe(self.text);
        v.unit = self.unit;
        v
    }
}

/// The row of `vr`, if it is a parameter of `table`.
pub fn find<P>(table: &[Param<P>], vr: u32) -> Option<&Param<P>> {
    table.iter().find(|p| p.vr == vr)
}

/// The units of measure the units use, in the order their model descriptions list them.
const UNIT_CATALOGUE: &[(&str, &[(&str, i32)])] = &[
    ("s", &[("s", 1)]),
    ("m", &[("m", 1)]),
    ("rad", &[("rad", 1)]),
    ("m/s", &[("m", 1), ("s", -1)]),
    ("rad/s", &[("rad", 1), ("s", -1)]),
    ("m/s2", &[("m", 1), ("s", -2)]),
    ("Hz", &[("s", -1)]),
    ("N", &[("kg", 1), ("m", 1), ("s", -2)]),
    ("N.m", &[("kg", 1), ("m", 2), ("s", -2)]),
    ("N.m2", &[("kg", 1), ("m", 3), ("s", -2)]),
    ("kg/m", &[("kg", 1), ("m", -1)]),
    ("kg.m2/m", &[("kg", 1), ("m", 1)]),
];

/// The unit definitions of the named units of measure, in catalogue order (a name missing from the
/// catalogue is a programming error, caught by the model-description tests).
pub fn unit_definitions(names: &[&str]) -> Vec<UnitDefinition> {
    UNIT_CATALOGUE.iter().filter(|(n, _)| names.contains(n)).map(|(n, base)| UnitDefinition::new(n, base)).collect()
}

/// Defines a unit's `description()` (a copy of its variable table, the single source of truth) and
/// `table()` (the table, built once per process by the given function).
macro_rules! variable_table {
    ($build:path) => {
        /// The unit's model description: a copy of its variable table.
        pub fn description() -> ModelDescription {
            table().clone()
        }

        /// The variable table, built once per process.
        fn table() -> &'static ModelDescription {
            static TABLE: OnceLock<ModelDescription> = OnceLock::new();
            TABLE.get_or_init($build)
        }
    };
}
pub(crate) use variable_table;

/// The first variables of every unit: the independent variable `time` (vr 0), the unit's parameter
/// rows (start values from `defaults`), and the ground-acceleration inputs of INTERFACE.md.
pub fn leading_variables<P>(params: &[Param<P>], defaults: &P, vr_ay: u32, vr_az: u32) -> Vec<Variable> {
    let mut vars = vec![Variable::time(0)];
    vars.extend(params.iter().map(|row| row.variable(defaults)));
    vars.extend([
        Variable::input("ground.ay", vr_ay, 0.0).unit("m/s2").describe("Lateral ground acceleration (uniform seismic excitation), m/s2"),
        Variable::input("ground.az", vr_az, 0.0).unit("m/s2").describe("Vertical ground acceleration (uniform seismic excitation), m/s2"),
    ]);
    vars
}

/// Where a unit keeps the value of one of its Float64 inputs (`None`: `vr` is not one of them).
pub type InputSlot<I> = for<'a> fn(&'a mut I, u32) -> Option<&'a mut f64>;

/// The value of a settable variable: a parameter row's field, or the input's slot in `inputs`. The
/// slot function is written once, for writing, and read through here too, so that reading and writing
/// can never disagree on where a variable lives; `inputs` is only read.
pub fn settable_get<P, I>(params: &[Param<P>], p: &P, inputs: &mut I, vr: u32, slot: InputSlot<I>) -> Option<Value> {
    if let Some(row) = find(params, vr) {
        return Some((row.get)(p));
    }
    slot(inputs, vr).map(|x| Value::Float64(*x))
}

/// Every settable value of `desc` in table order (the FMU state's list), reading the inputs through
/// one copy for all of them rather than one per variable.
pub fn settable_values<P, I: Clone>(desc: &ModelDescription, params: &[Param<P>], p: &P, inputs: &I, slot: InputSlot<I>) -> Vec<Value> {
    let mut copy = inputs.clone();
    settable(desc)
        .map(|v| match find(params, v.vr) {
            Some(row) => (row.get)(p),
            None => Value::Float64(*slot(&mut copy, v.vr).expect("every settable variable is a parameter or an input")),
        })
        .collect()
}

/// Store a (checked) value of a settable variable; `Ok(true)` when it was a parameter.
pub fn settable_set<P, I>(params: &[Param<P>], p: &mut P, inputs: &mut I, vr: u32, value: &Value, slot: InputSlot<I>) -> Result<bool, ModelError> {
    if let Some(row) = find(params, vr) {
        (row.set)(p, value)?;
        return Ok(true);
    }
    let field = slot(inputs, vr).ok_or_else(|| ModelError::new(format!("vr {vr} is not settable")))?;
    *field = float(value)?;
    Ok(false)
}

/// The variables a unit's FMU state carries as values, in table order: every parameter and input.
pub fn settable(desc: &ModelDescription) -> impl Iterator<Item = &Variable> {
    desc.variables.iter().filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
}

/// Check the settable values of a state (one per [`settable`] variable, in order) exactly as
/// `fmi3Set*` checks a value: type, finiteness, declared bounds. The message names the unit, the
/// variable, its bounds and the value.
pub fn check_settable(unit: &str, desc: &ModelDescription, values: &[Value]) -> Result<(), ModelError> {
    let vars: Vec<&Variable> = settable(desc).collect();
    if vars.len() != values.len() {
        return Err(ModelError::new(format!(
            "{unit} state: expected {} parameter and input values, found {}",
            vars.len(),
            values.len()
        )));
    }
    for (v, x) in vars.iter().zip(values) {
        v.check_value(x).map_err(|e| ModelError::new(format!("{unit} state: {e}")))?;
    }
    Ok(())
}

/// A `Float64` value.
pub fn float(v: &Value) -> Result<f64, ModelError> {
    match v {
        Value::Float64(x) => Ok(*x),
        other => Err(ModelError::new(format!("expected a Float64 but got {other}"))),
    }
}

/// An `Int32` value.
pub fn int(v: &Value) -> Result<i32, ModelError> {
    match v {
        Value::Int32(n) => Ok(*n),
        other => Err(ModelError::new(format!("expected an Int32 but got {other}"))),
    }
}

/// A `String` value.
pub fn string(v: &Value) -> Result<String, ModelError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        other => Err(ModelError::new(format!("expected a String but got {other}"))),
    }
}

/// The payload bytes of a unit state (postcard).
pub fn encode<T: Serialize>(state: &T) -> Vec<u8> {
    postcard::to_allocvec(state).expect("unit states hold only serializable plain data")
}

/// A unit state from its payload bytes: every byte must be used.
pub fn decode<T: DeserializeOwned>(unit: &str, bytes: &[u8]) -> Result<T, ModelError> {
    let (state, rest) =
        postcard::take_from_bytes::<T>(bytes).map_err(|e| ModelError::new(format!("{unit} state: cannot be decoded: {e}")))?;
    if !rest.is_empty() {
        return Err(ModelError::new(format!("{unit} state: {} bytes left over after the state", rest.len())));
    }
    Ok(state)
}
