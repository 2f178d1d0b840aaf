//! The co-simulation master: FMU loading, coupling algorithms, recording.

pub mod archive;
pub mod coupling;
pub mod description;
pub mod loader;
pub mod predict;
pub mod record;
pub mod system;
