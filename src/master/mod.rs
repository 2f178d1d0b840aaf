//! The co-simulation master: FMU loading, coupling algorithms (the run and its recording are `crate::run`'s).

pub mod archive;
pub mod coupling;
pub mod description;
pub mod initialize;
pub mod loader;
pub mod predict;
pub mod system;
