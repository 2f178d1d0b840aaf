//! The train–structure coupling interface (`INTERFACE.md`): its plain data types and variable names, and
//! the monolithic constraint-based reference solver.

pub mod interface;
pub mod monolithic;
pub mod predict;
pub mod run;
