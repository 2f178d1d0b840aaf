//! What both units build their variable tables and FMU states from: parameter rows (name, vr, unit,
//! bounds, description, and how to read and write the field; the model description, `set`, `get` and
//! the state check all use the same row), the settable values of a state checked against the
//! declared bounds, and the serde encoding of the state payloads.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::fmi::{Causality, ModelDescription, ModelError, Value, Variability, Variable};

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
