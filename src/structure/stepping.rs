//! The stepping core every FE-based structural model shares: the inputs held for `t`, their linear
//! interpolation over a step, the input checks, the Newmark/HHT state and its save and restore. A
//! model supplies only how its inputs load its equations ([`LoadMap`]).

use super::model::StructureState;
use super::StructureError;
use crate::fem::newmark::{HhtIntegrator, LinearDynamics};
use crate::fem::solver::{SolverKind, SpdFactor};
use crate::fem::FemError;
use crate::interface::{names, GroundAcceleration, Side, WheelsetLoad};

/// What a model built on [`SteppingCore`] supplies.
pub(crate) trait LoadMap {
    /// The load vector of its equations for the given inputs (wheel loads, ground inertia, wind).
    fn load_vector(&self, loads: &[WheelsetLoad], ground: GroundAcceleration, wind: &[f64], f: &mut [f64]);
    /// A name for equation `i` in error messages (e.g. `node 3 uz`).
    fn equation_label(&self, i: usize) -> String;
}

/// Matrices, integrator, inputs and state of a linear structural model.
#[derive(Debug, Clone)]
pub(crate) struct SteppingCore {
    pub(crate) n_wheelsets: usize,
    substeps: usize,
    pub(crate) sys: LinearDynamics,
    pub(crate) integ: HhtIntegrator,
    mass_factor: SpdFactor,
    // state
    pub(crate) time: f64,
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) a: Vec<f64>,
    pub(crate) loads: Vec<WheelsetLoad>,
    ground: GroundAcceleration,
    pub(crate) wind: Vec<f64>,
    wind_end: Vec<f64>,
    /// Running maximum |vertical deck acceleration| for models that track it (kept by the model).
    pub(crate) max_deck_az: Option<f64>,
    // scratch
    f_n: Vec<f64>,
    f_n1: Vec<f64>,
    lerp_loads: Vec<WheelsetLoad>,
}

/// The `substeps` and `hht_alpha` options every model takes, checked.
pub(crate) fn check_stepping(substeps: usize, hht_alpha: f64) -> Result<(), StructureError> {
    if !(1..=100_000).contains(&substeps) {
        return Err(StructureError::InvalidParameter {
            name: "substeps",
            value: substeps as f64,
            expected: "an integer in [1, 100000]",
        });
    }
    if !(hht_alpha.is_finite() && (-1.0 / 3.0..=0.0).contains(&hht_alpha)) {
        return Err(StructureError::InvalidParameter { name: "hht_alpha", value: hht_alpha, expected: "a value in [-1/3, 0]" });
    }
    Ok(())
}

/// The equation a factorisation failed at, if it says.
pub(crate) fn failed_equation(e: &FemError) -> Option<usize> {
    match e {
        FemError::NotPositiveDefinite { equation, .. } => Some(*equation),
        _ => None,
    }
}

impl SteppingCore {
    /// A model at rest at `t = 0` with zero inputs: `wind_spans` wind values (0 for none), the
    /// integrator and mass factor of `sys`.
    pub(crate) fn new(
        sys: LinearDynamics,
        integ: HhtIntegrator,
        mass_factor: SpdFactor,
        n_wheelsets: usize,
        wind_spans: usize,
        substeps: usize,
        tracks_max_az: bool,
    ) -> Self {
        let n = sys.m.order();
        Self {
            n_wheelsets,
            substeps,
            sys,
            integ,
            mass_factor,
            time: 0.0,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            loads: vec![WheelsetLoad::default(); n_wheelsets],
            ground: GroundAcceleration::default(),
            wind: vec![0.0; wind_spans],
            wind_end: vec![0.0; wind_spans],
            max_deck_az: tracks_max_az.then_some(0.0),
            f_n: vec![0.0; n],
            f_n1: vec![0.0; n],
            lerp_loads: vec![WheelsetLoad::default(); n_wheelsets],
        }
    }

    /// See [`super::StructuralModel::set_current_inputs`]; the acceleration is made consistent with
    /// the new inputs, `a = M⁻¹(f − C·v − K·u)`, when they are all finite.
    pub(crate) fn set_current_inputs(&mut self, map: &impl LoadMap, loads: &[WheelsetLoad], ground: GroundAcceleration) {
        for (k, slot) in self.loads.iter_mut().enumerate() {
            *slot = loads.get(k).copied().unwrap_or_default();
        }
        self.ground = ground;
        if check_inputs(&self.loads, ground, &self.wind).is_ok() {
            let mut f = std::mem::take(&mut self.f_n);
            map.load_vector(&self.loads, ground, &self.wind, &mut f);
            let cv = self.sys.c.mul_vec(&self.v);
            let ku = self.sys.k.mul_vec(&self.u);
            for i in 0..f.len() {
                f[i] -= cv[i] + ku[i];
            }
            self.mass_factor.solve_in_place(&mut f);
            self.a.copy_from_slice(&f);
            self.f_n = f;
        }
    }

    /// See [`super::StructuralModel::set_static_inputs`]: hold the inputs for the current time and
    /// put the model in static equilibrium under its static loads, `K·u = f_s` with `f_s` the load
    /// vector the steps use for the wheel loads and the crosswind held for `t` (the ground acceleration
    /// left out: ground motion starts from rest), `v = 0`, and the acceleration made consistent with
    /// all the inputs as [`set_current_inputs`](Self::set_current_inputs) does (zero to round-off
    /// without ground acceleration). `K` is factorised with the solver of the mass factor (the band
    /// solver for a modal model). No static load gives `u = v = 0` exactly, as a model just built.
    pub(crate) fn set_static_inputs(&mut self, map: &impl LoadMap, loads: &[WheelsetLoad], ground: GroundAcceleration) -> Result<(), StructureError> {
        for (k, slot) in self.loads.iter_mut().enumerate() {
            *slot = loads.get(k).copied().unwrap_or_default();
        }
        self.ground = ground;
        check_inputs(&self.loads, ground, &self.wind)?;
        let mut f = vec![0.0; self.u.len()];
        map.load_vector(&self.loads, GroundAcceleration::default(), &self.wind, &mut f);
        if f.iter().all(|&x| x == 0.0) {
            // No static load on the model: exactly at rest (positive zeros, as a model just built).
            self.u.iter_mut().chain(&mut self.v).for_each(|x| *x = 0.0);
        } else {
            let kind = match self.mass_factor {
                SpdFactor::Band(_) => SolverKind::Band,
                SpdFactor::Sparse(_) | SpdFactor::Simplicial(_) => SolverKind::Sparse,
            };
            let factor = SpdFactor::factor(kind, &self.sys.k).map_err(|source| StructureError::Singular {
                dof: failed_equation(&source).map_or_else(String::new, |i| map.equation_label(i)),
                source,
            })?;
            factor.solve_in_place(&mut f);
            if f.iter().any(|x| !x.is_finite()) {
                return Err(StructureError::NonFiniteSolution { time: self.time });
            }
            self.u = f;
            self.v.iter_mut().for_each(|x| *x = 0.0);
        }
        self.set_current_inputs(map, loads, ground);
        if self.a.iter().any(|x| !x.is_finite()) {
            return Err(StructureError::NonFiniteSolution { time: self.time });
        }
        Ok(())
    }

    /// Crosswind per span at the current time; missing spans read 0, extra ones are ignored.
    pub(crate) fn set_current_wind(&mut self, u: &[f64]) {
        for (j, w) in self.wind.iter_mut().enumerate() {
            *w = u.get(j).copied().unwrap_or(0.0);
        }
        self.wind_end.copy_from_slice(&self.wind);
    }

    /// Crosswind per span at the end of the next step; missing spans read 0.
    pub(crate) fn set_wind(&mut self, u: &[f64]) {
        for (j, w) in self.wind_end.iter_mut().enumerate() {
            *w = u.get(j).copied().unwrap_or(0.0);
        }
    }

    /// Advance by `h` to the inputs at `t + h` (the wind set by [`set_wind`](Self::set_wind)),
    /// interpolating linearly from the values held for `t` over `substeps` equal sub-steps.
    pub(crate) fn step(&mut self, map: &impl LoadMap, h: f64, loads_end: &[WheelsetLoad], ground_end: GroundAcceleration) -> Result<(), StructureError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StructureError::InvalidStep { h });
        }
        if loads_end.len() != self.n_wheelsets {
            return Err(StructureError::WheelsetCount { expected: self.n_wheelsets, got: loads_end.len() });
        }
        check_inputs(&self.loads, self.ground, &self.wind)?;
        check_inputs(loads_end, ground_end, &self.wind_end)?;
        let ns = self.substeps;
        let hs = h / ns as f64;
        let mut f_n = std::mem::take(&mut self.f_n);
        let mut f_n1 = std::mem::take(&mut self.f_n1);
        let mut lerp = std::mem::take(&mut self.lerp_loads);
        let mut wind = self.wind.clone();
        let interp = |this: &Self, tau: f64, out: &mut Vec<WheelsetLoad>, wind: &mut Vec<f64>| -> GroundAcceleration {
            for ((o, a), b) in out.iter_mut().zip(&this.loads).zip(loads_end) {
                *o = lerp_load(a, b, tau);
            }
            for ((w, a), b) in wind.iter_mut().zip(&this.wind).zip(&this.wind_end) {
                *w = lerp_f(*a, *b, tau);
            }
            GroundAcceleration { ay: lerp_f(this.ground.ay, ground_end.ay, tau), az: lerp_f(this.ground.az, ground_end.az, tau) }
        };
        let g0 = interp(self, 0.0, &mut lerp, &mut wind);
        map.load_vector(&lerp, g0, &wind, &mut f_n);
        let mut result = Ok(());
        for s in 0..ns {
            let tau = (s + 1) as f64 / ns as f64;
            let g1 = interp(self, tau, &mut lerp, &mut wind);
            map.load_vector(&lerp, g1, &wind, &mut f_n1);
            if let Err(source) = self.integ.step(&self.sys, hs, &mut self.u, &mut self.v, &mut self.a, &f_n, &f_n1) {
                let dof = failed_equation(&source).map_or_else(String::new, |i| map.equation_label(i));
                result = Err(StructureError::Singular { dof, source });
                break;
            }
            std::mem::swap(&mut f_n, &mut f_n1);
        }
        self.f_n = f_n;
        self.f_n1 = f_n1;
        self.lerp_loads = lerp;
        result?;
        if self.u.iter().chain(&self.v).chain(&self.a).any(|x| !x.is_finite()) {
            return Err(StructureError::NonFiniteSolution { time: self.time + h });
        }
        self.time += h;
        self.loads.copy_from_slice(loads_end);
        self.ground = ground_end;
        self.wind.copy_from_slice(&self.wind_end);
        Ok(())
    }

    /// Take the end state of a step from the current state as `made` (the end of a step already made
    /// from it) changed by `Δa = da` (`Δu = fu·Δa`, `Δv = fv·Δa`), holding the end-of-step wheelset
    /// inputs `loads_end` (the running maximum deck acceleration is kept for the model to update).
    /// A non-finite result is an error, as after a whole step.
    pub(crate) fn take_made_step(&mut self, made: &StructureState, loads_end: &[WheelsetLoad], da: &[f64], fu: f64, fv: f64) -> Result<(), StructureError> {
        for i in 0..da.len() {
            self.u[i] = made.u[i] + fu * da[i];
            self.v[i] = made.v[i] + fv * da[i];
            self.a[i] = made.a[i] + da[i];
        }
        if self.u.iter().chain(&self.v).chain(&self.a).any(|x| !x.is_finite()) {
            return Err(StructureError::NonFiniteSolution { time: made.time });
        }
        self.time = made.time;
        self.ground = made.ground;
        self.loads.copy_from_slice(loads_end);
        self.wind.copy_from_slice(&made.wind);
        self.wind_end.copy_from_slice(&made.wind_end);
        Ok(())
    }

    /// Everything that evolves.
    pub(crate) fn save_state(&self) -> StructureState {
        StructureState {
            time: self.time,
            ground: self.ground,
            loads: self.loads.clone(),
            wind: self.wind.clone(),
            wind_end: self.wind_end.clone(),
            u: self.u.clone(),
            v: self.v.clone(),
            a: self.a.clone(),
            max_deck_az: self.max_deck_az,
        }
    }

    /// Back to a saved state, after checking its every length and value.
    pub(crate) fn restore_state(&mut self, s: &StructureState) -> Result<(), StructureError> {
        s.check(self.n_wheelsets, self.wind.len(), self.u.len(), self.max_deck_az.is_some())?;
        self.copy_state(s);
        Ok(())
    }

    /// See [`super::StructuralModel::restore_own_state`]: a state this core saved, its lengths
    /// checked (a constant cost), its values not.
    pub(crate) fn restore_own_state(&mut self, s: &StructureState) -> Result<(), StructureError> {
        s.check_shape(self.n_wheelsets, self.wind.len(), self.u.len(), self.max_deck_az.is_some())?;
        self.copy_state(s);
        Ok(())
    }

    /// Copy a state of this core's shape in.
    fn copy_state(&mut self, s: &StructureState) {
        self.time = s.time;
        self.ground = s.ground;
        self.loads.copy_from_slice(&s.loads);
        self.wind.copy_from_slice(&s.wind);
        self.wind_end.copy_from_slice(&s.wind_end);
        self.u.copy_from_slice(&s.u);
        self.v.copy_from_slice(&s.v);
        self.a.copy_from_slice(&s.a);
        self.max_deck_az = s.max_deck_az;
    }
}

fn lerp_f(a: f64, b: f64, tau: f64) -> f64 {
    // exact at both ends: tau = 0 gives a, tau = 1 gives b
    (1.0 - tau) * a + tau * b
}

fn lerp_load(a: &WheelsetLoad, b: &WheelsetLoad, tau: f64) -> WheelsetLoad {
    let mut out = WheelsetLoad { x: lerp_f(a.x, b.x, tau), ..Default::default() };
    for s in 0..2 {
        let (ra, rb) = (a.rails[s], b.rails[s]);
        out.rails[s].fx = lerp_f(ra.fx, rb.fx, tau);
        out.rails[s].fy = lerp_f(ra.fy, rb.fy, tau);
        out.rails[s].fz = lerp_f(ra.fz, rb.fz, tau);
        out.rails[s].mx = lerp_f(ra.mx, rb.mx, tau);
    }
    out
}

/// Refuse a non-finite input, naming it as the unit's model description does (the name is written
/// only for a value refused).
pub(crate) fn check_inputs(loads: &[WheelsetLoad], ground: GroundAcceleration, wind: &[f64]) -> Result<(), StructureError> {
    let bad = |variable: &dyn Fn() -> String, value: f64| {
        if value.is_finite() {
            Ok(())
        } else {
            Err(StructureError::NonFiniteInput { variable: variable(), value })
        }
    };
    bad(&|| "ground.ay".into(), ground.ay)?;
    bad(&|| "ground.az".into(), ground.az)?;
    for (j, &u) in wind.iter().enumerate() {
        bad(&|| format!("span[{}].wind.u", j + 1), u)?;
    }
    for (i, l) in loads.iter().enumerate() {
        let k = i + 1;
        bad(&|| names::wheelset_x(k), l.x)?;
        for side in Side::BOTH {
            let r = l.rails[side.index()];
            for (q, v) in names::FORCE_QUANTITIES.iter().zip([r.fx, r.fy, r.fz, r.mx]) {
                bad(&|| names::wheelset_side(k, side, q), v)?;
            }
        }
    }
    Ok(())
}
