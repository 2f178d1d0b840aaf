//! The train and bridge units: adapters between FMI variables and the physical models.
//!
//! A unit is a [`Unit`] constant: its token, a function returning its
//! [`ModelDescription`](crate::fmi::ModelDescription) (the variable table, the single source of
//! truth) and a factory of its [`FmuModel`](crate::fmi::FmuModel). Registering it in [`UNITS`] is all
//! it takes: the shared library then instantiates it by token, `fmu-build` packs `dist/<id>.fmu`, and
//! `tests/fmi_model_description.rs` requires a committed `modelDescription/<id>.xml` (write it with
//! `cargo run -p fmu-build -- --write-model-descriptions`).

pub mod bridge;
pub mod layout;
pub mod table;
pub mod train;

use crate::fmi::Unit;

/// Every unit the shared library serves; `fmi3InstantiateCoSimulation` picks one by its
/// instantiationToken and `fmu-build` packs one `.fmu` per entry.
pub const UNITS: &[Unit] = &[bridge::UNIT, train::UNIT];
