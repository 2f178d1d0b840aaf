//! The generic FMI 3.0 Co-Simulation export layer: C ABI types, the 75 exported functions, the state
//! machine with every argument check, saved and serialized FMU states, and the model description
//! written from each unit's single source of truth.
//!
//! A unit plugs in as a [`Unit`] (token, description, factory) whose model implements the one trait
//! [`FmuModel`]; the crate root tells this layer which units the library serves with
//! [`register_units!`](crate::register_units), so that the layer never imports them.

pub mod abi;
pub mod exports;
pub mod instance;
pub mod model;
pub mod state;
pub mod xml;

pub use instance::{Instance, InstantiateArgs, LogFn, LOG_CATEGORIES};
pub use model::{
    ModelFactory,
    Causality, DefaultExperiment, FmuModel, ModelDescription, ModelError, Unit, UnitDefinition, Value, VarType,
    Variability, Variable,
};
pub use state::{ByteReader, ByteWriter, MachineState, Snapshot, StateError, StateKey};

/// Registers the units the shared library serves: `register_units!(path::TO_UNITS)` at the crate root
/// defines `crate::registered_units()`, which the exports use to pick a unit by instantiationToken.
#[macro_export]
macro_rules! register_units {
    ($units:expr) => {
        /// The units the shared library serves (see [`register_units!`]).
        pub fn registered_units() -> &'static [$crate::fmi::Unit] {
            $units
        }
    };
}
