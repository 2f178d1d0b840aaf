//! Drivers of a coupled run: one driver ([`driver::drive`]) over a [`driver::CoupledSystem`], with two
//! systems, the co-simulation of two FMUs ([`cosim`]) and the in-process monolithic solve
//! ([`monolithic`]); recording and input signals are the driver's.

pub mod cosim;
pub mod driver;
pub mod monolithic;
pub mod record;
pub mod signal;
pub mod boundary;
pub mod chart;
pub mod scenario;
pub mod sweep;

pub use driver::{drive, CoupledSystem, DriveConfig, Progress, RunError, RunSummary, StepReport};
