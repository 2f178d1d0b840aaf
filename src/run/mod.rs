//! Drivers of a coupled run: the in-process monolithic run beside the co-simulation of the master.

pub mod monolithic;
pub mod boundary;
pub mod chart;
pub mod scenario;
pub mod sweep;
