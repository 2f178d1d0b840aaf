//! Errors of the structural models.

use crate::fem::FemError;

/// What went wrong building or stepping a structural model; every message names the parameter,
/// input or state entry and the value that came, and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StructureError {
    /// A model parameter is out of its valid range.
    #[error("parameter {name} = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Parameter name as in the unit's model description (e.g. `span.L`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },
    /// The number of wheelset loads differs from the number the model was built for.
    #[error("expected {expected} wheelset loads but got {got}")]
    WheelsetCount {
        /// Wheelsets the model was built for.
        expected: usize,
        /// Loads given.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("input {variable} = {value} is not finite")]
    NonFiniteInput {
        /// Interface variable name, e.g. `wheelset[3].left.Fz`.
        variable: String,
        /// The value given.
        value: f64,
    },
    /// The step size is not a finite positive number.
    #[error("step size h = {h} s is invalid: expected a finite value > 0")]
    InvalidStep {
        /// The step size given, s.
        h: f64,
    },
    /// A state to restore has a part of the wrong length (another model, or a model built from
    /// other parameters).
    #[error("state field {field} has {got} values, expected {expected}")]
    StateLength {
        /// The part of the state (`loads`, `u`, ...).
        field: &'static str,
        /// Values the model's state has.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A state to restore holds a NaN or infinite value.
    #[error("state entry {entry} = {value} is not finite")]
    NonFiniteState {
        /// The entry, e.g. `u[12]` or `loads[3].rails[0].fz`.
        entry: String,
        /// The value found.
        value: f64,
    },
    /// A structural matrix could not be factorised.
    #[error("structural matrix singular or indefinite at {dof}: {source}")]
    Singular {
        /// The degree of freedom involved, e.g. `node 3 uz`.
        dof: String,
        /// The solver's report.
        source: FemError,
    },
    /// The FE model built from a bridge definition is inconsistent.
    #[error("bridge model: {problem}")]
    Model {
        /// What is wrong (element, node, property).
        problem: String,
    },
    /// A bridge file could not be read or is invalid.
    #[error(transparent)]
    File(#[from] super::bridge_file::BridgeFileError),
    /// The stepped solution became NaN or infinite (it never should for valid inputs).
    #[error("the solution became non-finite at t = {time} s")]
    NonFiniteSolution {
        /// Time of the step that failed, s.
        time: f64,
    },
    /// The model cannot put itself in static equilibrium under its inputs (the coupled static
    /// start); callers fall back on the start from rest with the loads applied.
    #[error("static start not supported by the {model} model")]
    StaticStartUnsupported {
        /// The kind of model, e.g. a type name.
        model: String,
    },
}
