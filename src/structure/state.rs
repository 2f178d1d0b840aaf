//! The parts of a structural model's state vector that every model shares: the checks of a vector to
//! restore, the wheelset loads held for `t`, and the Newmark vectors `u`, `v`, `a`.

use super::StructureError;
use crate::interface::WheelsetLoad;

/// Refuse a vector of the wrong length or with a non-finite value.
pub(crate) fn check(state: &[f64], expected: usize) -> Result<(), StructureError> {
    if state.len() != expected {
        return Err(StructureError::StateLength { expected, got: state.len() });
    }
    if let Some((index, &value)) = state.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StructureError::NonFiniteState { index, value });
    }
    Ok(())
}

/// Append the loads (x, then Fx, Fy, Fz, Mx of each rail) and `u`, `v`, `a`.
pub(crate) fn push_loads_and_motion(s: &mut Vec<f64>, loads: &[WheelsetLoad], u: &[f64], v: &[f64], a: &[f64]) {
    for l in loads {
        s.push(l.x);
        for r in &l.rails {
            s.extend([r.fx, r.fy, r.fz, r.mx]);
        }
    }
    s.extend(u);
    s.extend(v);
    s.extend(a);
}

/// Read back what [`push_loads_and_motion`] wrote, starting at `state[0]`.
pub(crate) fn read_loads_and_motion(state: &[f64], loads: &mut [WheelsetLoad], u: &mut [f64], v: &mut [f64], a: &mut [f64]) {
    let mut p = 0;
    for l in loads.iter_mut() {
        l.x = state[p];
        p += 1;
        for r in &mut l.rails {
            r.fx = state[p];
            r.fy = state[p + 1];
            r.fz = state[p + 2];
            r.mx = state[p + 3];
            p += 4;
        }
    }
    let n = u.len();
    u.copy_from_slice(&state[p..p + n]);
    v.copy_from_slice(&state[p + n..p + 2 * n]);
    a.copy_from_slice(&state[p + 2 * n..p + 3 * n]);
}
