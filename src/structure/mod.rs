//! Bridge models: spans, piers, bearings, track layers; moving-load interpolation; support excitation.

pub mod bridge_file;
pub mod bridge_model;
mod error;
pub mod fe_bridge;
pub mod simple_span;
mod state;

pub use bridge_file::{BridgeDefinition, BridgeFileError};
pub use bridge_model::BridgeModel;
pub use error::StructureError;
pub use fe_bridge::{FeBridge, InfluenceCache, SolveOptions};
pub use simple_span::{MidspanResponse, SimpleSpanBridge, SimpleSpanParams};
