//! # railbridge
//!
//! Lateral train–structure interaction: wheel–rail contact between real profiles (geometric search,
//! Hertz normal contact, Kalker creep forces), finite-element bridges with their track, cars with 3-D
//! suspensions, track irregularities, seismic and crosswind loads, and running-safety criteria.
//!
//! The physics lives here once. The FMI 3.0 Co-Simulation units (`train.fmu`, `bridge.fmu`) are thin
//! adapters over it (`fmus`, on the generic layer `fmi`), the master (`master`) couples units by the
//! names of the coupling interface (`interface`), `monolithic` is the constraint-based reference
//! solver on the same models in process, and `run` drives a coupled run.
#![warn(missing_docs)]
// `unsafe` is confined to the FMI export layer and the FMU loader; each of those modules opts in.
#![deny(unsafe_code)]

pub mod contact;
pub mod datafile;
pub mod fem;
pub mod fmi;
pub mod fmus;
pub mod interface;
pub mod loads;
pub mod master;
pub mod monolithic;
pub mod profile;
pub mod run;
pub mod safety;
pub mod scenario;
pub mod structure;
pub mod track;
pub mod vehicle;

register_units!(fmus::UNITS);
