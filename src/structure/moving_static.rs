//! The moving static state: the velocity of a structure whose static deflection travels with its
//! loads, for the start of a run at speed.
//!
//! A static start ([`StructuralModel::set_static_inputs`]) leaves the structure deflected under the
//! train, at rest. A train running at speed `V` carries that deflection along: in the quasi-static
//! approximation `u(t) = K⁻¹·f(x(t))`, so the structure moves with `u̇ = K⁻¹·Σ_k ẋ_k·∂f/∂x_k` (on a
//! uniform track, `u̇ = −V·∂u/∂x` under the wheels). This module gives the structure that velocity,
//! by a central difference of two static solves with the loads moved by ±[`PROBE`] along the track;
//! the displacements stay those of the static start and the accelerations are made consistent with
//! the equations of motion.
//!
//! It is one half of a start in the moving steady state and is not yet called by the runs: the other
//! half is the train's, whose wheelsets must then move with the rail under them
//! (`d/dt uz(x_k(t), t)`, the material rate plus `V·∂uz/∂x`). Given the structure's velocity alone, a
//! wheel at rest meets a rail under it that moves at the full rate; on a simply supported span that
//! is twice the slope term the train meets from a structure at rest (the influence line is symmetric,
//! so the material rate under the load equals `V·∂uz/∂x` there), and the first-step kick on the bogie
//! unloading doubles (v1 span, 300 km/h, first wheelset at 19 m: 0.19 against the settled reference,
//! see docs/architecture-run.md).

use super::{StructuralModel, StructureError};

/// Distance the fastest load is moved either way for the central difference, m: small against the
/// shortest element of the shipped models (0.3 m of rail between sleepers), large against round-off
/// of positions of a few hundred metres (1e-13 m). Along an element the static deflection is a
/// polynomial in the load position, so the difference is exact to O(PROBE²).
pub const PROBE: f64 = 1e-4;

/// See [`StructuralModel::set_moving_static_velocity`]. Returns whether the state was changed.
pub fn set_moving_static_velocity<S: StructuralModel + ?Sized>(s: &mut S, rates: &[f64]) -> Result<bool, StructureError> {
    let held = s.save_state();
    let rate = |k: usize| rates.get(k).copied().unwrap_or(0.0);
    if let Some(k) = (0..held.loads.len()).find(|&k| !rate(k).is_finite()) {
        return Err(StructureError::NonFiniteInput { variable: format!("speed of wheelset[{}]", k + 1), value: rate(k) });
    }
    // Only loads that act on the model and move make the state move.
    let moving = |k: usize| {
        let l = &held.loads[k];
        rate(k) != 0.0 && l.rails.iter().any(|r| r.fx != 0.0 || r.fy != 0.0 || r.fz != 0.0 || r.mx != 0.0)
    };
    let fastest = (0..held.loads.len()).filter(|&k| moving(k)).map(|k| rate(k).abs()).fold(0.0, f64::max);
    if fastest == 0.0 {
        return Ok(false);
    }
    let tau = PROBE / fastest;
    let shifted = |sign: f64| {
        let mut loads = held.loads.clone();
        for (k, l) in loads.iter_mut().enumerate() {
            l.x += sign * tau * rate(k);
        }
        loads
    };
    // A load entering or leaving the model within the probe: difference on the side that stays.
    let (ahead, behind) = (shifted(1.0), shifted(-1.0));
    let crosses = |other: &[crate::interface::WheelsetLoad]| {
        (0..held.loads.len()).any(|k| moving(k) && s.carries(held.loads[k].x) != s.carries(other[k].x))
    };
    let (use_ahead, use_behind) = match (crosses(&ahead), crosses(&behind)) {
        (false, false) => (true, true),
        (true, false) => (false, true),
        (false, true) => (true, false),
        (true, true) => (false, false),
    };
    let mut solve = |loads: &[crate::interface::WheelsetLoad]| -> Result<Vec<f64>, StructureError> {
        s.set_static_inputs(loads, held.ground)?;
        Ok(s.save_state().u)
    };
    let (hi, t_hi) = if use_ahead { (solve(&ahead)?, tau) } else { (held.u.clone(), 0.0) };
    let (lo, t_lo) = if use_behind { (solve(&behind)?, -tau) } else { (held.u.clone(), 0.0) };
    let mut state = held.clone();
    if t_hi > t_lo {
        state.v = hi.iter().zip(&lo).map(|(a, b)| (a - b) / (t_hi - t_lo)).collect();
    }
    s.restore_state(&state)?;
    // The accelerations of the equations of motion with the new velocities.
    s.set_current_inputs(&held.loads, held.ground);
    let after = s.save_state();
    if let Some(i) = after.v.iter().chain(&after.a).position(|x| !x.is_finite()) {
        let _ = s.restore_state(&held);
        return Err(StructureError::NonFiniteState { entry: format!("moving static start, value {i}"), value: f64::NAN });
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interface::{GroundAcceleration, RailLoad, Side, WheelsetLoad, ABSENT_X};
    use crate::structure::{SimpleSpanBridge, SimpleSpanParams};

    /// Deflection at `x` of a simply supported beam (span `l`, stiffness `ei`) under a unit load at
    /// `a`, positive down.
    fn influence(l: f64, ei: f64, a: f64, x: f64) -> f64 {
        let (a, x) = if x <= a { (a, x) } else { (l - a, l - x) };
        let b = l - a;
        b * x * (l * l - b * b - x * x) / (6.0 * l * ei)
    }

    fn axle(x: f64, p: f64) -> WheelsetLoad {
        let r = RailLoad { fz: -p / 2.0, ..Default::default() };
        WheelsetLoad { x, rails: [r, r] }
    }

    #[test]
    fn a_load_moving_over_a_beam_gives_the_rate_of_its_static_deflection() {
        // 170 kN at 6 m of the v1 span moving at 83 m/s (an unloaded wheelset slot reads the rail at
        // midspan): the midspan velocity is V·P·∂w(L/2)/∂a, with w the beam's influence line (exact at
        // the nodes of Hermitian elements), here by a central difference of the closed form over
        // ±1 mm (exact for the cubic), within 1e-6.
        let p = SimpleSpanParams::default();
        let mut s = SimpleSpanBridge::new(&p, 2).unwrap();
        let (l, ei) = (p.length, p.ei_y);
        let loads = [axle(6.0, 170e3), axle(l / 2.0, 0.0)];
        s.set_static_inputs(&loads, GroundAcceleration::default()).unwrap();
        let before = s.save_state();
        let v = 250.0 / 3.0;
        assert!(s.set_moving_static_velocity(&[v, v]).unwrap());
        let d = 1e-3;
        let rate = |x: f64| -v * 170e3 * (influence(l, ei, 6.0 + d, x) - influence(l, ei, 6.0 - d, x)) / (2.0 * d);
        let mid = s.rail_motion(1, Side::Left).vz;
        assert!((mid / rate(l / 2.0) - 1.0).abs() <= 1e-6, "midspan velocity {mid} m/s vs {} m/s", rate(l / 2.0));
        let after = s.save_state();
        assert_eq!(after.u, before.u, "the displacements stay static");
        assert_eq!((after.loads, after.time), (before.loads, before.time));
        // Under the load, inside an element: the Hermitian interpolation of the nodal velocities misses
        // the loaded element's own bending, of relative size (element / span)² = 0.25 %.
        let under = s.rail_motion(0, Side::Left).vz;
        assert!((under / rate(6.0) - 1.0).abs() <= 1e-2, "{under} vs {}", rate(6.0));
        assert!(after.a.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn nothing_moves_without_a_moving_load_on_the_model() {
        let mut s = SimpleSpanBridge::new(&SimpleSpanParams::default(), 2).unwrap();
        let loads = [axle(6.0, 170e3), axle(ABSENT_X, 0.0)];
        s.set_static_inputs(&loads, GroundAcceleration::default()).unwrap();
        let before = s.save_state();
        assert!(!s.set_moving_static_velocity(&[0.0, 0.0]).unwrap());
        assert!(!s.set_moving_static_velocity(&[]).unwrap());
        assert_eq!(s.save_state(), before);
        let e = s.set_moving_static_velocity(&[f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("speed of wheelset[1]") && e.contains("NaN"), "{e}");
        assert_eq!(s.save_state(), before);
    }
}
