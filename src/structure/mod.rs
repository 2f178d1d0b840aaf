//! Bridge models: spans, piers, bearings, track layers; moving-load interpolation; support excitation.
//!
//! [`StructuralModel`] is the one contract of a structural model; [`SimpleSpanBridge`] (the v1 span)
//! and [`FeBridge`] (a bridge file) implement it on one shared stepping core (`stepping.rs`).

pub mod bridge_file;
mod stepping;
mod error;
pub mod fe_bridge;
pub mod model;
mod prefetch;
pub mod simple_span;
#[cfg(test)]
mod static_state_tests;

pub use bridge_file::{BridgeDefinition, BridgeFileError};
pub use error::StructureError;
pub use fe_bridge::{FeBridge, InfluenceCache, SolveOptions};
pub use model::{bridge_file_model, simple_span_model, EndStepResponse, LoadComponent, StepSensitivity, StructuralModel, StructureState};
pub use simple_span::{MidspanResponse, SimpleSpanBridge, SimpleSpanParams};
