//! The coupled static start of the monolithic reference: the same fixed point as the co-simulation's
//! (see [`crate::master::initialize`]), on the models in process. The train in static equilibrium on
//! the rail motion `x` gives its forces `F`, the structure in static equilibrium under `F` gives the
//! rail motion `x'`; the iterations stop when the forces change by no more than the monolithic
//! tolerance (the one its Newton iterations meet at every step).
//!
//! A structural model that cannot solve its static state
//! ([`StructureError::StaticStartUnsupported`], the trait's default) is started as before: from rest,
//! with the train's static loads applied by [`super::MonolithicSolver::new`].

use super::{forces_of, loads_from, motion_from, MonolithicError, MonolithicOptions, PER_RAIL};
use crate::interface::{GroundAcceleration, RailMotion};
use crate::master::initialize::{settle, StaticStart};
use crate::structure::model::rail_motion_vector;
use crate::structure::{StructuralModel, StructureError};
use crate::vehicle::{TrainInputs, TrainModel};

/// The rail motion as one list, per wheelset left then right, `[uy, uz, rx, vy, vz, wx]` each.
fn motion_list(m: &[[RailMotion; 2]]) -> Vec<f64> {
    m.iter().flat_map(|r| r.iter().flat_map(|x| [x.uy, x.uz, x.rx, x.vy, x.vz, x.wx])).collect()
}

/// Put `train` and `structure` (both at t = 0) in the coupled static equilibrium: the train on the rails
/// of the structure deflected under the train's own wheel loads. The train's external inputs (ground
/// acceleration, wind) are kept; the structure takes its inputs for t = 0 with no ground acceleration
/// (the monolithic run starts from rest, see [`super::MonolithicSolver::new`]). A train with no wheel on
/// the structure is left exactly as it was. `None` when the structure does not support a static start
/// (both are left as they were).
pub(super) fn settle_on_structure<S: StructuralModel + ?Sized>(
    train: &mut TrainModel,
    structure: &mut S,
    opts: &MonolithicOptions,
) -> Result<Option<StaticStart>, MonolithicError> {
    let n = train.wheelset_count();
    let slots = structure.n_wheelsets();
    let nx = 12 * n;
    let nf = n * 2 * PER_RAIL;
    // The iterate is (x, F): the rail motion the train stands on and the forces it gave on the rails
    // before (unknown at first, so that the first iteration cannot pass for converged).
    let mut z = motion_list(&train.inputs().rails);
    z.resize(nx + nf, f64::NAN);
    let tolerance = opts.tolerance;
    let limit = move |j: usize, _v: f64| if j < nx { f64::INFINITY } else { tolerance };
    let mut forces = vec![0.0; nf];
    let settled = settle(
        &mut z,
        &limit,
        opts.max_iterations,
        |z, next| {
            let rails = motion_from(&nalgebra::DVector::from_column_slice(&z[..nx]));
            if rails != train.inputs().rails {
                let inputs = TrainInputs { rails, ground: train.inputs().ground, wind: train.inputs().wind.clone() };
                train.initialize(inputs)?;
            }
            forces_of(train, &mut forces);
            structure.set_static_inputs(&loads_from(train, slots, 0.0, &forces), GroundAcceleration::default())?;
            next.clear();
            next.extend(rail_motion_vector(structure, n));
            next.extend(&forces);
            Ok(())
        },
        |iterations, j, change, limit| {
            let j = j.saturating_sub(nx);
            let (k, side) = (j / (2 * PER_RAIL) + 1, if (j / PER_RAIL) % 2 == 0 { "left" } else { "right" });
            let q = ["Fx", "Fy", "Fz", "Mx"][j % PER_RAIL];
            MonolithicError::Setup(format!(
                "static start: the train on the flexible track did not settle in {iterations} iterations: wheelset[{k}].{side}.{q} changed by {change:.3e} in the last one (limit {limit:.3e}); the run would start with a transient"
            ))
        },
    );
    match settled {
        // The model answers alike at every iteration, so this is the first: the train was not touched.
        Err(MonolithicError::Structure(StructureError::StaticStartUnsupported { .. })) => Ok(None),
        r => r.map(Some),
    }
}
