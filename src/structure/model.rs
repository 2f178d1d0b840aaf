//! The contract of a structural model: what the bridge unit and the monolithic reference ask of a
//! bridge. Any type that implements [`StructuralModel`] can stand behind `bridge.fmu` (as a
//! `Box<dyn StructuralModel>`) and be solved with a train by [`crate::monolithic`].
//!
//! Step semantics (those of `../shared/INTERFACE.md`): a model holds the inputs for the current time
//! `t` (set by [`StructuralModel::set_current_inputs`] at initialization, and by every step for its end);
//! [`StructuralModel::step`] takes the inputs at `t + h` and interpolates linearly between the two.

use super::{FeBridge, MidspanResponse, SimpleSpanBridge, SimpleSpanParams, SolveOptions, StructureError};
use crate::interface::{GroundAcceleration, RailMotion, Side, WheelsetLoad, ABSENT_X};

/// Everything that evolves in a structural model, by name. Restoring it into a model built from the
/// same parameters and stepping with the same inputs gives bit-identical results.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct StructureState {
    /// Current time, s.
    pub time: f64,
    /// Ground acceleration held for `t`.
    pub ground: GroundAcceleration,
    /// Wheelset inputs held for `t`, one per wheelset slot.
    pub loads: Vec<WheelsetLoad>,
    /// Crosswind per span held for `t`, m/s (empty for models without wind).
    pub wind: Vec<f64>,
    /// Crosswind per span set for `t + h`, m/s.
    pub wind_end: Vec<f64>,
    /// Generalised displacements.
    pub u: Vec<f64>,
    /// Generalised velocities.
    pub v: Vec<f64>,
    /// Generalised accelerations.
    pub a: Vec<f64>,
    /// Running maximum |vertical deck acceleration|, m/s², for models that track it.
    pub max_deck_az: Option<f64>,
}

impl StructureState {
    /// Check the state against the shape of the model that is to take it: `wheelsets` load slots,
    /// `wind_spans` wind values, `dofs` entries in each of `u`, `v`, `a`, and a running maximum
    /// deck acceleration exactly when `tracks_max_az`; every value must be finite.
    pub fn check(&self, wheelsets: usize, wind_spans: usize, dofs: usize, tracks_max_az: bool) -> Result<(), StructureError> {
        self.check_shape(wheelsets, wind_spans, dofs, tracks_max_az)?;
        // Scan first; name the offending entry only when there is one (a restore checks every state).
        let bad = |x: &f64| !x.is_finite();
        let scalars = [("time", self.time), ("ground.ay", self.ground.ay), ("ground.az", self.ground.az)];
        if let Some((name, x)) = scalars.iter().find(|(_, x)| bad(x)) {
            return Err(StructureError::NonFiniteState { entry: (*name).into(), value: *x });
        }
        for (k, l) in self.loads.iter().enumerate() {
            if bad(&l.x) {
                return Err(StructureError::NonFiniteState { entry: format!("loads[{k}].x"), value: l.x });
            }
            for (s, r) in l.rails.iter().enumerate() {
                for (q, x) in ["fx", "fy", "fz", "mx"].iter().zip([r.fx, r.fy, r.fz, r.mx]) {
                    if bad(&x) {
                        return Err(StructureError::NonFiniteState { entry: format!("loads[{k}].rails[{s}].{q}"), value: x });
                    }
                }
            }
        }
        for (name, field) in [("wind", &self.wind), ("wind_end", &self.wind_end), ("u", &self.u), ("v", &self.v), ("a", &self.a)] {
            if let Some((i, &x)) = field.iter().enumerate().find(|(_, x)| bad(x)) {
                return Err(StructureError::NonFiniteState { entry: format!("{name}[{i}]"), value: x });
            }
        }
        match self.max_deck_az {
            Some(m) if bad(&m) => Err(StructureError::NonFiniteState { entry: "max_deck_az".into(), value: m }),
            _ => Ok(()),
        }
    }

    /// The lengths of [`StructureState::check`] alone: what a restore of a model's own state needs.
    pub fn check_shape(&self, wheelsets: usize, wind_spans: usize, dofs: usize, tracks_max_az: bool) -> Result<(), StructureError> {
        let lengths = [
            ("loads", wheelsets, self.loads.len()),
            ("wind", wind_spans, self.wind.len()),
            ("wind_end", wind_spans, self.wind_end.len()),
            ("u", dofs, self.u.len()),
            ("v", dofs, self.v.len()),
            ("a", dofs, self.a.len()),
            ("max_deck_az", usize::from(tracks_max_az), usize::from(self.max_deck_az.is_some())),
        ];
        for (field, expected, got) in lengths {
            if expected != got {
                return Err(StructureError::StateLength { field, expected, got });
            }
        }
        Ok(())
    }

    /// The state as one self-describing list of numbers (four counts, then the values), for the unit's
    /// state envelope until it encodes the struct itself.
    pub fn to_f64s(&self) -> Vec<f64> {
        let mut s = vec![
            self.loads.len() as f64,
            self.wind.len() as f64,
            self.u.len() as f64,
            if self.max_deck_az.is_some() { 1.0 } else { 0.0 },
            self.time,
            self.ground.ay,
            self.ground.az,
        ];
        s.extend(self.max_deck_az);
        for l in &self.loads {
            s.push(l.x);
            for r in &l.rails {
                s.extend([r.fx, r.fy, r.fz, r.mx]);
            }
        }
        for field in [&self.wind, &self.wind_end, &self.u, &self.v, &self.a] {
            s.extend(field);
        }
        s
    }

    /// Read back what [`to_f64s`](Self::to_f64s) wrote; the counts must be whole numbers and match the
    /// length. (The values are checked by the model's `restore_state`.)
    pub fn from_f64s(s: &[f64]) -> Result<Self, StructureError> {
        let count = |i: usize, field: &'static str| -> Result<usize, StructureError> {
            match s.get(i) {
                Some(&c) if c >= 0.0 && c <= 1e9 && c.fract() == 0.0 => Ok(c as usize),
                Some(&c) => Err(StructureError::NonFiniteState { entry: format!("count of {field}"), value: c }),
                None => Err(StructureError::StateLength { field, expected: 7, got: s.len() }),
            }
        };
        let (nl, nw, n, has_max) = (count(0, "loads")?, count(1, "wind")?, count(2, "u")?, count(3, "max_deck_az")?);
        if has_max > 1 {
            return Err(StructureError::StateLength { field: "max_deck_az", expected: 1, got: has_max });
        }
        let expected = 7 + has_max + 9 * nl + 2 * nw + 3 * n;
        if s.len() != expected {
            return Err(StructureError::StateLength { field: "state values", expected, got: s.len() });
        }
        let mut p = 7;
        let mut take = |len: usize| {
            let out = s[p..p + len].to_vec();
            p += len;
            out
        };
        let max_deck_az = take(has_max).first().copied();
        let loads = (0..nl)
            .map(|_| {
                let c = take(9);
                let rail = |b: usize| crate::interface::RailLoad { fx: c[b], fy: c[b + 1], fz: c[b + 2], mx: c[b + 3] };
                WheelsetLoad { x: c[0], rails: [rail(1), rail(5)] }
            })
            .collect();
        Ok(Self {
            time: s[4],
            ground: GroundAcceleration { ay: s[5], az: s[6] },
            max_deck_az,
            loads,
            wind: take(nw),
            wind_end: take(nw),
            u: take(n),
            v: take(n),
            a: take(n),
        })
    }
}

/// The rail motion at the end of a step as an affine function of the end-of-step wheel loads on the
/// structure: `x(X) = free + Σ_c columns[c]·X_c`. Entries are per read position, left then right
/// rail, `[uy, uz, rx, vy, vz, wx]` each (12 per position).
#[derive(Debug, Clone, PartialEq)]
pub struct EndStepResponse {
    /// The rail motion under zero wheel forces at `t + h`.
    pub free: Vec<f64>,
    /// The change of the rail motion per unit load component, one column per component asked for.
    pub columns: Vec<Vec<f64>>,
    /// The state at `t + h` under zero wheel forces, when the model can make the step with other
    /// forces from it ([`StructuralModel::step_by_force_change`]); `None` otherwise.
    pub free_end: Option<StructureState>,
}

/// The change of a model's outputs at the end of a step caused by a change of its end-of-step wheel
/// forces and ground acceleration, the state at the start of the step and every other input held
/// (the derivative of the step's outputs; exact, since a model is linear in those inputs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepSensitivity {
    /// The change of the rail motion per wheelset slot, left then right rail, `[uy, uz, rx, vy, vz,
    /// wx]` each (12 per slot, the layout of [`rail_motion_vector`]).
    pub rails: Vec<f64>,
    /// The change of the midspan response per span.
    pub midspan: Vec<MidspanResponse>,
}

/// A load component of unit size for [`StructuralModel::end_step_response`]: wheelset slot `k` (an
/// index into the positions), the rail, and `q` indexing `[Fx, Fy, Fz, Mx]`.
pub type LoadComponent = (usize, Side, usize);

/// The structural model of a bridge, as the bridge unit and the monolithic reference use it.
///
/// Inputs per wheelset slot: the position `x` of its contact points and the loads on both rails
/// ([`WheelsetLoad`]); a uniform ground acceleration; optionally a crosswind per span. Outputs: the
/// rail motion at each wheelset, midspan responses, natural frequencies. A model is linear in the
/// loads for fixed positions (the monolithic reference relies on it).
pub trait StructuralModel: std::fmt::Debug + Send {
    /// Number of wheelset slots the model takes loads for.
    fn n_wheelsets(&self) -> usize;

    /// Set the inputs at the current time without stepping (initialization). Missing wheelsets (a
    /// shorter slice) read as unloaded, extra ones are ignored; a non-finite value is kept and
    /// reported by the next [`step`](Self::step).
    fn set_current_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration);

    /// Hold these inputs for the current time (as [`set_current_inputs`](Self::set_current_inputs))
    /// and put the model in static equilibrium under its static loads: the wheel loads and the
    /// crosswind set by [`set_current_wind`](Self::set_current_wind), `K·u = f` with the load vector
    /// the steps use; `v = 0`, `a` consistent with all the inputs. The ground acceleration is held but
    /// left out of the static loads (ground motion starts from rest, as in a time-history analysis),
    /// so without it `a = 0` to round-off. Used for the coupled static start (a train standing on the
    /// structure before the first step). The default refuses with
    /// [`StructureError::StaticStartUnsupported`]; the bridge unit and the monolithic reference then
    /// start the model from rest with the loads applied, as
    /// [`set_current_inputs`](Self::set_current_inputs) does.
    fn set_static_inputs(&mut self, _loads: &[WheelsetLoad], _ground: GroundAcceleration) -> Result<(), StructureError> {
        Err(StructureError::StaticStartUnsupported { model: std::any::type_name::<Self>().to_string() })
    }

    /// Crosswind per span at the current time, m/s (initialization). Missing spans read 0. Models
    /// without a wind model ignore it (the default).
    fn set_current_wind(&mut self, _u: &[f64]) {}

    /// Crosswind per span at the end of the next step, m/s. Ignored by default.
    fn set_wind(&mut self, _u: &[f64]) {}

    /// Advance by `h` (s) to the inputs `loads_end`, `ground_end` at `t + h` (one per wheelset slot).
    fn step(&mut self, h: f64, loads_end: &[WheelsetLoad], ground_end: GroundAcceleration) -> Result<(), StructureError>;

    /// Rail motion at wheelset `k` (0-based) at its current position; zeros where no rail is
    /// modelled or for `k` out of range.
    fn rail_motion(&self, k: usize, side: Side) -> RailMotion;

    /// Whether a wheel load at `x` acts on the model (false off the structure and its track).
    fn carries(&self, x: f64) -> bool;

    /// Number of spans (the unit's `span[j]` outputs).
    fn span_count(&self) -> usize;

    /// Deck response at midspan of span `j` (0-based); zeros for `j` out of range.
    fn span_midspan(&self, j: usize) -> MidspanResponse;

    /// Natural frequencies (Hz), lowest first, at most `n`. A model may compute them on the first
    /// call; the error is that computation's.
    fn frequencies(&self, n: usize) -> Result<Vec<f64>, StructureError>;

    /// Running maximum |vertical deck acceleration| since `t = 0`, m/s²; `None` when the model does
    /// not track it (the default).
    fn max_deck_acceleration(&self) -> Option<f64> {
        None
    }

    /// Everything that evolves.
    fn save_state(&self) -> StructureState;

    /// The wheelset positions held for the current time, one per slot (those the next step starts
    /// from). The default reads them from [`save_state`](Self::save_state).
    fn held_positions(&self) -> Vec<f64> {
        self.save_state().loads.iter().map(|l| l.x).collect()
    }

    /// Back to a state from [`save_state`](Self::save_state) of a model built alike; refuses a state
    /// of another shape or with a non-finite value, naming the entry.
    fn restore_state(&mut self, state: &StructureState) -> Result<(), StructureError>;

    /// Back to a state that this very model's [`save_state`](Self::save_state) returned, unchanged
    /// since (a state the caller kept in memory, as the bridge unit's memo of the state it saved):
    /// a model may skip the checks of [`restore_state`](Self::restore_state), which the state passed
    /// when it was made. The default restores with them.
    fn restore_own_state(&mut self, state: &StructureState) -> Result<(), StructureError> {
        self.restore_state(state)
    }

    /// The rail motion at `t + h` read at the wheelset `positions` (slots beyond them are absent), as
    /// an affine function of unit end-of-step load components, for the monolithic reference's exact
    /// condensation. The model's state is unchanged. The default probes whole steps (a step under
    /// zero loads, then one per component, restoring the state after each); a model with a faster
    /// exact way overrides it.
    fn end_step_response(
        &mut self,
        h: f64,
        ground_end: GroundAcceleration,
        positions: &[f64],
        components: &[LoadComponent],
    ) -> Result<EndStepResponse, StructureError> {
        let free = free_end_step_response(self, h, ground_end, positions)?;
        let columns = probe_columns(self, h, ground_end, positions, components, &free)?;
        Ok(EndStepResponse { free, columns, free_end: None })
    }

    /// The derivative of the outputs of a step of length `h` whose wheelsets started at
    /// `start_positions` and ended at `seed[k].x`, along the end-of-step wheel forces `seed[k].rails`
    /// and ground acceleration `ground`: the outputs of that step taken from rest under those inputs
    /// alone. The model's state is unchanged. The default takes that step from a state at rest (no
    /// motion, no held load, no wind) and restores the state; a model with a faster exact way
    /// overrides it.
    fn step_sensitivity(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad], ground: GroundAcceleration) -> Result<StepSensitivity, StructureError> {
        step_sensitivity_from_rest(self, h, start_positions, seed, ground)
    }

    /// The rail part of [`step_sensitivity`](Self::step_sensitivity) for wheel forces alone (the
    /// layout of [`rail_motion_vector`], every slot), when the model has a way cheaper than a whole
    /// step: the bridge unit then answers a step repeated from the same state with other forces as the
    /// first attempt's outputs plus this response to the change of forces. `None` (the default) when
    /// the model has no cheaper way; the unit then steps.
    fn end_force_rail_response(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad]) -> Result<Option<Vec<f64>>, StructureError> {
        let _ = (h, start_positions, seed);
        Ok(None)
    }

    /// Make a step of length `h` from the current state whose end-of-step inputs `loads_end` differ
    /// from those of a step already made from this same state (ending in the state `made`) in the
    /// wheel forces alone, by `seed` (`loads_end` minus the made step's forces, at the same positions;
    /// same ground acceleration and wind): the end state is `made` plus the response to `seed` (the
    /// model is linear in the end-of-step forces), equal to a whole step's to round-off. `Ok(false)`
    /// (the default) when the model has no way cheaper than a whole step: the state is untouched and
    /// the caller steps.
    fn step_by_force_change(&mut self, h: f64, made: &StructureState, loads_end: &[WheelsetLoad], seed: &[WheelsetLoad]) -> Result<bool, StructureError> {
        let _ = (h, made, loads_end, seed);
        Ok(false)
    }

    /// Influence columns (`K_eff⁻¹·e_i`) the model has solved since it was built, how many of them
    /// were solved again after being dropped, and how many of them were solved ahead of need on a
    /// background thread: cost counters, 0 (the default) for a model without them.
    fn influence_columns_solved(&self) -> (u64, u64, u64) {
        (0, 0, 0)
    }
}

/// [`StructuralModel::step_sensitivity`] by a step from rest: the state is set to rest (no motion,
/// unloaded wheelsets at `start_positions`, no ground acceleration or wind), stepped under `seed`
/// and `ground`, read, and restored.
pub fn step_sensitivity_from_rest<S: StructuralModel + ?Sized>(
    s: &mut S,
    h: f64,
    start_positions: &[f64],
    seed: &[WheelsetLoad],
    ground: GroundAcceleration,
) -> Result<StepSensitivity, StructureError> {
    let s0 = s.save_state();
    let mut rest = s0.clone();
    for x in rest.u.iter_mut().chain(&mut rest.v).chain(&mut rest.a).chain(&mut rest.wind).chain(&mut rest.wind_end) {
        *x = 0.0;
    }
    rest.ground = GroundAcceleration::default();
    for (k, l) in rest.loads.iter_mut().enumerate() {
        *l = WheelsetLoad { x: start_positions.get(k).copied().unwrap_or(ABSENT_X), ..Default::default() };
    }
    s.restore_state(&rest)?;
    let stepped = s.step(h, seed, ground);
    let out = stepped.map(|()| StepSensitivity {
        rails: rail_motion_vector(s, s.n_wheelsets()),
        midspan: (0..s.span_count()).map(|j| s.span_midspan(j)).collect(),
    });
    s.restore_state(&s0)?;
    out
}

/// End-of-step loads for the probes: slot `k` at `positions[k]` (absent beyond), zero forces but for
/// a unit `component`.
fn probe_loads(slots: usize, positions: &[f64], component: Option<LoadComponent>) -> Vec<WheelsetLoad> {
    let mut loads: Vec<WheelsetLoad> =
        (0..slots).map(|k| WheelsetLoad { x: positions.get(k).copied().unwrap_or(ABSENT_X), ..Default::default() }).collect();
    if let Some((k, side, q)) = component {
        let r = &mut loads[k].rails[side.index()];
        *[&mut r.fx, &mut r.fy, &mut r.fz, &mut r.mx][q] = 1.0;
    }
    loads
}

/// The motion of a rail rigidly attached to a beam axis at `(y, z)` from the axis' `[ux, uy, uz, rx]`
/// displacements `u` and velocities `v`: `uy − z·rx`, `uz + y·rx`, `rx`, and likewise for the
/// velocities.
pub fn rigid_rail_motion(u: [f64; 4], v: [f64; 4], y: f64, z: f64) -> RailMotion {
    RailMotion { uy: u[1] - z * u[3], uz: u[2] + y * u[3], rx: u[3], vy: v[1] - z * v[3], vz: v[2] + y * v[3], wx: v[3] }
}

/// The rail motion at wheelsets `0..n`, per wheelset left then right, `[uy, uz, rx, vy, vz, wx]` each.
pub fn rail_motion_vector<S: StructuralModel + ?Sized>(s: &S, n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|k| Side::BOTH.map(|side| s.rail_motion(k, side)))
        .flat_map(|m| [m.uy, m.uz, m.rx, m.vy, m.vz, m.wx])
        .collect()
}

/// The free part of [`StructuralModel::end_step_response`]: one step under zero wheel forces at the
/// `positions`, read there; the state is restored.
pub fn free_end_step_response<S: StructuralModel + ?Sized>(
    s: &mut S,
    h: f64,
    ground_end: GroundAcceleration,
    positions: &[f64],
) -> Result<Vec<f64>, StructureError> {
    Ok(free_end_step(s, h, ground_end, positions, false)?.0)
}

/// [`free_end_step_response`], with the end state of the free step when `keep_end`.
pub fn free_end_step<S: StructuralModel + ?Sized>(
    s: &mut S,
    h: f64,
    ground_end: GroundAcceleration,
    positions: &[f64],
    keep_end: bool,
) -> Result<(Vec<f64>, Option<StructureState>), StructureError> {
    let s0 = s.save_state();
    s.step(h, &probe_loads(s.n_wheelsets(), positions, None), ground_end)?;
    let free = rail_motion_vector(s, positions.len());
    let end = keep_end.then(|| s.save_state());
    s.restore_state(&s0)?;
    Ok((free, end))
}

/// The columns of [`StructuralModel::end_step_response`] by probing: one step per unit component,
/// minus the `free` response; the state is restored after each.
pub fn probe_columns<S: StructuralModel + ?Sized>(
    s: &mut S,
    h: f64,
    ground_end: GroundAcceleration,
    positions: &[f64],
    components: &[LoadComponent],
    free: &[f64],
) -> Result<Vec<Vec<f64>>, StructureError> {
    let s0 = s.save_state();
    let mut columns = Vec::with_capacity(components.len());
    for &c in components {
        s.step(h, &probe_loads(s.n_wheelsets(), positions, Some(c)), ground_end)?;
        let x = rail_motion_vector(s, positions.len());
        columns.push(x.iter().zip(free).map(|(a, b)| a - b).collect());
        s.restore_state(&s0)?;
    }
    Ok(columns)
}

/// The v1 span from its parameters, as a model for the bridge unit.
pub fn simple_span_model(params: &SimpleSpanParams, n_wheelsets: usize) -> Result<Box<dyn StructuralModel>, StructureError> {
    Ok(Box::new(SimpleSpanBridge::new(params, n_wheelsets)?))
}

/// The FE bridge of a bridge file (a path, or a resource name looked up in
/// `<resources>/bridges/<name>.toml`), as a model for the bridge unit.
pub fn bridge_file_model(
    name_or_path: &str,
    resources: Option<&std::path::Path>,
    n_wheelsets: usize,
    options: SolveOptions,
) -> Result<Box<dyn StructuralModel>, StructureError> {
    Ok(Box::new(FeBridge::from_file(name_or_path, resources, n_wheelsets, options)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_models_answer_alike_on_the_same_span() {
        let mut a = simple_span_model(&SimpleSpanParams::default(), 1).unwrap();
        let res = super::super::BridgeDefinition::source_resources();
        let opts = SolveOptions { solver: crate::fem::solver::SolverKind::Band, ..Default::default() };
        let mut b = bridge_file_model("simple_span", Some(&res), 1, opts).unwrap();
        let mut load = WheelsetLoad { x: 3.0, ..Default::default() };
        load.rails[0].fz = -100e3;
        load.rails[1].fy = 5e3;
        for m in [&mut a, &mut b] {
            m.set_current_inputs(&[load], GroundAcceleration::default());
            for s in 1..=50 {
                load.x = 3.0 + 0.05 * s as f64;
                m.step(1e-3, &[load], GroundAcceleration { ay: 0.1, az: 0.0 }).unwrap();
            }
            load.x = 3.0;
        }
        let (ra, rb) = (a.rail_motion(0, Side::Left), b.rail_motion(0, Side::Left));
        // same physics; the two damping fits differ only by round-off in the target frequencies
        assert!((ra.uz - rb.uz).abs() < 1e-6 * ra.uz.abs(), "{ra:?} vs {rb:?}");
        assert!((ra.uy - rb.uy).abs() < 1e-6 * ra.uy.abs(), "{ra:?} vs {rb:?}");
        assert_eq!(a.span_count(), 1);
        assert!(a.max_deck_acceleration().is_none());
        assert!(b.max_deck_acceleration().unwrap() > 0.0);
    }

    #[test]
    fn the_probed_response_matches_the_fe_bridges_exact_condensation() {
        // The default probe (whole steps) and the FE bridge's factorised columns are both exact for a
        // linear model: they agree to round-off.
        let res = super::super::BridgeDefinition::source_resources();
        let opts = SolveOptions { solver: crate::fem::solver::SolverKind::Band, ..Default::default() };
        let mut b = FeBridge::from_file("simple_span", Some(&res), 2, opts).unwrap();
        let mut load = WheelsetLoad { x: 4.0, ..Default::default() };
        load.rails[0].fz = -80e3;
        let loads = [load, WheelsetLoad { x: 6.5, ..load }];
        b.set_current_inputs(&loads, GroundAcceleration::default());
        for _ in 0..5 {
            b.step(1e-3, &loads, GroundAcceleration::default()).unwrap();
        }
        let positions = [4.05, 6.55];
        let comps: Vec<LoadComponent> = vec![(0, Side::Left, 2), (1, Side::Right, 1), (0, Side::Right, 3)];
        let g = GroundAcceleration { ay: 0.2, az: 0.0 };
        let before = b.save_state();
        let fast = b.end_step_response(1e-3, g, &positions, &comps).unwrap();
        assert_eq!(b.save_state(), before, "the state is unchanged");
        let free = free_end_step_response(&mut b, 1e-3, g, &positions).unwrap();
        let probed = probe_columns(&mut b, 1e-3, g, &positions, &comps, &free).unwrap();
        assert_eq!(fast.free, free);
        for (f, p) in fast.columns.iter().zip(&probed) {
            let scale = p.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(scale > 0.0);
            for (x, y) in f.iter().zip(p) {
                assert!((x - y).abs() <= 1e-6 * scale, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn a_state_of_another_shape_or_with_a_nan_is_refused_by_name() {
        let mut b = SimpleSpanBridge::new(&SimpleSpanParams::default(), 2).unwrap();
        let good = b.save_state();
        let mut s = good.clone();
        s.loads.pop();
        let msg = b.restore_state(&s).unwrap_err().to_string();
        assert!(msg.contains("loads") && msg.contains("expected 2"), "{msg}");
        let mut s = good.clone();
        s.v[3] = f64::NAN;
        let msg = b.restore_state(&s).unwrap_err().to_string();
        assert!(msg.contains("v[3]"), "{msg}");
        let mut s = good.clone();
        s.max_deck_az = Some(0.0);
        assert!(b.restore_state(&s).unwrap_err().to_string().contains("max_deck_az"));
        let mut s = good.clone();
        s.loads[1].rails[1].mx = f64::INFINITY;
        assert!(b.restore_state(&s).unwrap_err().to_string().contains("loads[1].rails[1].mx"));
        // the flat form round-trips and refuses a cut list
        let flat = good.to_f64s();
        assert_eq!(StructureState::from_f64s(&flat).unwrap(), good);
        assert!(StructureState::from_f64s(&flat[..flat.len() - 1]).is_err());
        assert!(StructureState::from_f64s(&[]).is_err());
        b.restore_state(&good).unwrap();
    }
}
