//! The monolithic reference: the train and the structure solved as one system at every time step.
//!
//! The coupled equations at `t + h` are those of the two models with the contact constraints of the
//! seed paper's Eq. (5): the contact forces `X` are unknowns, the wheel–rail compatibility (with the
//! irregularities) closes the system. Here the structure, which is linear, is condensed exactly onto the
//! contact points: with the wheel positions at `t + h` known (constant speed), one Newmark/HHT step of
//! the structure maps the contact forces to the rail motion affinely,
//!
//! `x(X) = x₀ + S·X`,
//!
//! where `x₀` is the rail motion under zero contact forces at `t + h` and the column `S_j` the rail
//! motion due to a unit force component `j`, both from [`StructuralModel::end_step_response`]: the FE
//! bridges give `S` from their factorised effective matrix (`(1+α)·K_eff⁻¹` applied to the
//! shape-function load of each component, read at every wheelset; the solved columns are kept while
//! the wheels stay on the same rail elements); any other structure is probed (the trait's default),
//! one step per component with its state restored each time. Both are exact because the structure is
//! linear. The solver knows the structure only through [`StructuralModel`]. The train (with its own Newton on the contact nonlinearity) gives
//! `X = F(x)`. Newton's method solves `R(X) = F(x₀ + S·X) − X = 0` with the Jacobian `∂F/∂x·S − I`,
//! whose columns are directional derivatives of the train along `S_j` by finite differences. The
//! Jacobian is kept over steps while Newton converges quickly with it (modified Newton; the converged
//! solution does not depend on it) and rebuilt when it does not. It uses the same models, the same
//! integrators and the same Δt as the units.

use crate::interface::{GroundAcceleration, RailLoad, RailMotion, Side, WheelsetLoad, ABSENT_X};
use crate::structure::{StructuralModel, StructureError, StructureState};
use crate::vehicle::{TrainError, TrainInputs, TrainModel};
use crate::master::predict::Extrapolator;
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

mod static_start;

/// Errors of the monolithic solve.
#[derive(Debug, thiserror::Error)]
pub enum MonolithicError {
    /// The train failed.
    #[error("train: {0}")]
    Train(#[from] TrainError),
    /// The structure failed.
    #[error("structure: {0}")]
    Structure(#[from] StructureError),
    /// Newton did not converge.
    #[error("monolithic Newton did not converge at t = {time} s after {iterations} iterations: largest force residual {residual:.3e} N (limit {limit:.3e} N) on wheelset {wheelset} {side}")]
    NotConverged {
        /// Start of the step, s.
        time: f64,
        /// Iterations made.
        iterations: usize,
        /// Largest residual, N.
        residual: f64,
        /// Tolerance, N.
        limit: f64,
        /// Wheelset (1-based).
        wheelset: usize,
        /// Side.
        side: &'static str,
    },
    /// The Newton matrix is singular.
    #[error("monolithic Newton matrix is singular at t = {0} s")]
    Singular(f64),
    /// Inconsistent models.
    #[error("{0}")]
    Setup(String),
}

/// Settings of the monolithic solve.
#[derive(Debug, Clone, Copy)]
pub struct MonolithicOptions {
    /// Converged when every contact-force residual is below this, N. Default 1 N: 1.5e-5 of a 67 kN
    /// static wheel load, far below the 0.1 % of Q0 the co-simulation is checked against, and above
    /// the noise of the train's own Newton iterations on the contact.
    pub tolerance: f64,
    /// Maximum Newton iterations per step. Default 20.
    pub max_iterations: usize,
    /// Force perturbation of the finite-difference directional derivatives, N. Default 10 N: large
    /// against the train's Newton tolerance, small against the contact nonlinearity.
    pub perturbation: f64,
    /// Keep the Jacobian of earlier steps while Newton converges within this many iterations with it;
    /// 0 rebuilds it at every step (full Newton's first iterate). Default 8: a rebuild costs as many
    /// train steps as there are force components (64 for 8 wheelsets), an iteration one.
    pub reuse_iterations: usize,
    /// On non-convergence, take the iterate with the smallest residual, count the step and go on,
    /// instead of failing (a wheel on a contact-point jump of its profiles has no exact solution).
    /// Default false.
    pub continue_on_divergence: bool,
    /// Predictor of the forces at the end of a step: lags of the model fitted to the last steps (see
    /// [`crate::master::predict`]), the same predictor as the co-simulation master's; 0 is linear
    /// extrapolation. Default 16.
    pub predictor_lags: usize,
    /// Predictor: past steps the model is fitted over. Default 40.
    pub predictor_window: usize,
}

impl Default for MonolithicOptions {
    fn default() -> Self {
        Self { tolerance: 1.0, max_iterations: 20, perturbation: 10.0, reuse_iterations: 8, continue_on_divergence: false, predictor_lags: 16, predictor_window: 40 }
    }
}

/// Statistics of a step.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonolithicStep {
    /// Newton iterations (train evaluations with a new force iterate).
    pub iterations: usize,
    /// Force components on the structure (size of the condensed system).
    pub active: usize,
    /// Whether the Jacobian was (re)built in this step.
    pub jacobian: bool,
    /// Whether Newton met the tolerance (false only with `continue_on_divergence`).
    pub converged: bool,
    /// Largest force residual of the accepted iterate, N.
    pub residual: f64,
}

/// Wall time of the monolithic solve, s, accumulated over all steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonolithicTimes {
    /// In the train (steps and state restores).
    pub train: f64,
    /// In the structure (steps, condensation, state restores).
    pub structure: f64,
    /// In the solver itself (Newton algebra).
    pub solver: f64,
}

/// The inverse of the Newton matrix `∂F/∂X − I`, from finite differences and then corrected by
/// Broyden's (good) rank-one updates at every iteration, so that a kept or slightly wrong matrix still
/// converges superlinearly.
struct Jacobian {
    inv: DMatrix<f64>,
    active: Vec<usize>,
}

/// Halvings of Newton steps per time step when an iterate is one the train cannot take.
const MAX_BACKTRACKS: usize = 8;

/// An iterate `f` the train cannot take (`e`: a contact beyond its physical range, far from the
/// solution): backed off along the last Newton step, halving it (a line search), or, before any step,
/// from the predicted forces to last step's (`previous`). The error stands when it is not the train's
/// or neither is left.
fn back_off(e: MonolithicError, f: &mut DVector<f64>, last_step: &mut Option<(DVector<f64>, DVector<f64>)>, predicted: &mut bool, previous: &[f64]) -> Result<(), MonolithicError> {
    let MonolithicError::Train(_) = e else { return Err(e) };
    match last_step.as_mut() {
        Some((delta, _)) => {
            *delta *= 0.5;
            *f -= &*delta;
        }
        None if *predicted => {
            *predicted = false;
            f.copy_from_slice(previous);
        }
        None => return Err(e),
    }
    Ok(())
}

/// The monolithic solver's own state (converged forces, external inputs, kept Jacobian), apart from
/// the models it advances, so that the models can live inside anything (the units, say) between steps.
pub struct MonolithicSolver {
    opts: MonolithicOptions,
    /// Converged contact forces at the current time, 4 per rail per wheelset (Fx, Fy, Fz, Mx).
    forces: Vec<f64>,
    time: f64,
    ground: GroundAcceleration,
    wind: Vec<f64>,
    jac: Option<Jacobian>,
    predictor: Extrapolator,
    /// Wall time split.
    pub times: MonolithicTimes,
    /// Jacobians built so far.
    pub jacobians: usize,
    /// Warnings of steps that did not converge (with `continue_on_divergence`).
    pub warnings: Vec<String>,
}

const PER_RAIL: usize = 4;

fn loads_from(train: &TrainModel, slots: usize, t: f64, f: &[f64]) -> Vec<WheelsetLoad> {
    (0..slots)
        .map(|k| {
            if k >= train.wheelset_count() {
                return WheelsetLoad { x: ABSENT_X, rails: [RailLoad::default(); 2] };
            }
            let r = |s: usize| {
                let b = (2 * k + s) * PER_RAIL;
                RailLoad { fx: f[b], fy: f[b + 1], fz: f[b + 2], mx: f[b + 3] }
            };
            WheelsetLoad { x: train.wheelset_x(k, t), rails: [r(0), r(1)] }
        })
        .collect()
}

fn forces_of(train: &TrainModel, out: &mut [f64]) {
    for (k, w) in train.wheelsets().iter().enumerate() {
        for s in 0..2 {
            let b = (2 * k + s) * PER_RAIL;
            let l = w.rails[s];
            out[b..b + PER_RAIL].copy_from_slice(&[l.fx, l.fy, l.fz, l.mx]);
        }
    }
}

fn motion_from(v: &DVector<f64>) -> Vec<[RailMotion; 2]> {
    (0..v.len() / 12)
        .map(|k| {
            let m = |s: usize| {
                let b = 12 * k + 6 * s;
                RailMotion { uy: v[b], uz: v[b + 1], rx: v[b + 2], vy: v[b + 3], vz: v[b + 4], wx: v[b + 5] }
            };
            [m(0), m(1)]
        })
        .collect()
}

fn since(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64()
}

impl MonolithicSolver {
    /// A solver for an initialised train (static equilibrium on undeformed rails) and a structure at
    /// rest, both at t = 0: both are first brought to the coupled static equilibrium (the train on the
    /// structure deflected under it, as the co-simulation's [`crate::master::initialize`]; skipped for
    /// a structure without [`StructuralModel::set_static_inputs`], which starts from rest as before),
    /// and the structure is given the train's static loads as its current inputs, so that the first
    /// step starts from them, as the co-simulation does.
    pub fn new<S: StructuralModel + ?Sized>(train: &mut TrainModel, structure: &mut S, opts: MonolithicOptions) -> Result<Self, MonolithicError> {
        let n = train.wheelset_count();
        let slots = structure.n_wheelsets();
        if slots < n {
            return Err(MonolithicError::Setup(format!("the structure takes {slots} wheelsets but the train has {n}")));
        }
        static_start::settle_on_structure(train, structure, &opts)?;
        let mut forces = vec![0.0; n * 2 * PER_RAIL];
        forces_of(train, &mut forces);
        structure.set_current_inputs(&loads_from(train, slots, 0.0, &forces), GroundAcceleration::default());
        let wind = vec![0.0; train.car_count()];
        // Fx, Fy, Fz, Mx each a group, weighed by the tolerance (Mx by the moment of the tolerance
        // about a 50 mm lever, the largest contact-point distance from the rail reference point).
        let groups: Vec<Vec<usize>> = (0..PER_RAIL).map(|c| (c..forces.len()).step_by(PER_RAIL).collect()).collect();
        let scale: Vec<f64> = (0..forces.len()).map(|j| if j % PER_RAIL == 3 { 1.0 / (0.05 * opts.tolerance) } else { 1.0 / opts.tolerance }).collect();
        let mut predictor = Extrapolator::new(groups, scale, opts.predictor_lags, opts.predictor_window);
        predictor.push(&forces);
        Ok(Self {
            opts,
            forces,
            time: 0.0,
            ground: GroundAcceleration::default(),
            wind,
            jac: None,
            predictor,
            times: MonolithicTimes::default(),
            jacobians: 0,
            warnings: Vec::new(),
        })
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Converged contact forces, `[Fx, Fy, Fz, Mx]` per rail, wheelset by wheelset, left first.
    pub fn forces(&self) -> &[f64] {
        &self.forces
    }

    /// Set the ground acceleration and the car wind speeds at the end of the coming step.
    pub fn set_external(&mut self, ground: GroundAcceleration, wind: &[f64]) {
        self.ground = ground;
        self.wind.copy_from_slice(wind);
    }

    /// Advance the train and the structure by `h`.
    pub fn step<S: StructuralModel + ?Sized>(&mut self, train: &mut TrainModel, structure: &mut S, h: f64) -> Result<MonolithicStep, MonolithicError> {
        let t_start = Instant::now();
        let (mut t_train, mut t_struct) = (0.0, 0.0);
        let t1 = self.time + h;
        let n = train.wheelset_count();
        let nf = self.forces.len();
        let t0 = Instant::now();
        // Free response and exact condensation of the structure at t + h.
        let active: Vec<usize> = (0..nf).filter(|&j| structure.carries(train.wheelset_x(j / (2 * PER_RAIL), t1))).collect();
        let read: Vec<f64> = (0..n).map(|k| train.wheelset_x(k, t1)).collect();
        let comps: Vec<(usize, Side, usize)> =
            active.iter().map(|&j| (j / (2 * PER_RAIL), if (j / PER_RAIL) % 2 == 0 { Side::Left } else { Side::Right }, j % PER_RAIL)).collect();
        let response = structure.end_step_response(h, self.ground, &read, &comps)?;
        let x0 = DVector::from_vec(response.free);
        let mut s_cols = DMatrix::<f64>::zeros(x0.len(), active.len());
        for (c, col) in response.columns.iter().enumerate() {
            s_cols.set_column(c, &DVector::from_column_slice(col));
        }
        t_struct += since(t0);
        let t0 = Instant::now();
        let tr0 = train.snapshot();
        t_train += since(t0);
        // Newton on the contact forces.
        let mut f = DVector::from_column_slice(&self.forces);
        self.predictor.predict(f.as_mut_slice());
        let mut out = vec![0.0; nf];
        let mut iterations = 0;
        let mut built = false;
        let mut rebuilds = 0;
        let mut best: Option<(f64, DVector<f64>)> = None;
        let mut accepted: Option<f64> = None;
        let mut last_r: f64;
        if self.jac.as_ref().is_some_and(|j| j.active != active) {
            self.jac = None;
        }
        let ground = self.ground;
        let wind = self.wind.clone();
        let eval = |train: &mut TrainModel, f: &DVector<f64>, out: &mut [f64], tt: &mut f64| -> Result<(), MonolithicError> {
            let t0 = Instant::now();
            let fa = DVector::from_iterator(active.len(), active.iter().map(|&j| f[j]));
            let x = &x0 + &s_cols * fa;
            train.restore_snapshot(&tr0);
            train.step(h, TrainInputs { rails: motion_from(&x), ground, wind: wind.clone() })?;
            forces_of(train, out);
            *tt += since(t0);
            Ok(())
        };
        let mut r_prev = f64::INFINITY;
        let mut last_step: Option<(DVector<f64>, DVector<f64>)> = None;
        let mut backtracks = 0;
        let mut predicted = true;
        loop {
            iterations += 1;
            if let Err(e) = eval(train, &f, &mut out, &mut t_train) {
                if backtracks >= MAX_BACKTRACKS || iterations >= self.opts.max_iterations {
                    return Err(e);
                }
                backtracks += 1;
                back_off(e, &mut f, &mut last_step, &mut predicted, &self.forces)?;
                continue;
            }
            let r = DVector::from_iterator(nf, (0..nf).map(|j| out[j] - f[j]));
            let (jw, rmax) = r.iter().enumerate().fold((0, 0.0f64), |m, (j, v)| if v.abs() > m.1 { (j, v.abs()) } else { m });
            last_r = rmax;
            if rmax <= self.opts.tolerance {
                break;
            }
            if best.as_ref().is_none_or(|b| rmax < b.0) {
                best = Some((rmax, f.clone()));
            }
            if iterations >= self.opts.max_iterations || !rmax.is_finite() {
                let err = MonolithicError::NotConverged {
                    time: self.time,
                    iterations,
                    residual: rmax,
                    limit: self.opts.tolerance,
                    wheelset: jw / (2 * PER_RAIL) + 1,
                    side: if (jw / PER_RAIL) % 2 == 0 { "left" } else { "right" },
                };
                if !self.opts.continue_on_divergence {
                    return Err(err);
                }
                // The train back on the best iterate; the forces it gives there are taken.
                let (rb, fb) = best.take().expect("set above");
                eval(train, &fb, &mut out, &mut t_train)?;
                self.warnings.push(format!("{err}; went on with the best iterate (residual {rb:.3e} N)"));
                accepted = Some(rb);
                self.jac = None;
                break;
            }
            // A kept Jacobian that converges slowly (or not) is replaced by one at the current iterate.
            // (At most three times a step: near a kink of the contact law a fresh Jacobian may not help.)
            // A rebuild costs one train step per force component, an iteration one: a kept Jacobian is
            // replaced only when Newton stalls with it (contraction above 0.8) or takes long.
            let slow = rebuilds < 3 && (rmax > 0.8 * r_prev || (!built && iterations > self.opts.reuse_iterations));
            if self.jac.is_none() || slow {
                rebuilds += 1;
                // A = ∂F/∂X − I, by directional derivatives of the train along the structure's columns.
                let mut a = -DMatrix::<f64>::identity(nf, nf);
                let base = out.clone();
                let mut pert = vec![0.0; nf];
                for &j in &active {
                    let mut fp = f.clone();
                    fp[j] += self.opts.perturbation;
                    eval(train, &fp, &mut pert, &mut t_train)?;
                    for i in 0..nf {
                        a[(i, j)] += (pert[i] - base[i]) / self.opts.perturbation;
                    }
                }
                let inv = a.try_inverse().ok_or(MonolithicError::Singular(self.time))?;
                self.jac = Some(Jacobian { inv, active: active.clone() });
                self.jacobians += 1;
                built = true;
                last_step = None;
            }
            let jac = self.jac.as_mut().expect("built above");
            if let Some((df, rp)) = &last_step {
                // Good Broyden on the inverse: H += (Δf − H·Δr)·Δfᵀ·H / (Δfᵀ·H·Δr).
                let dr = &r - rp;
                let h_dr = &jac.inv * &dr;
                let den = df.dot(&h_dr);
                if den.abs() > 1e-12 * df.norm() * h_dr.norm() {
                    let u = (df - &h_dr) / den;
                    let v = jac.inv.tr_mul(df);
                    jac.inv += &u * v.transpose();
                }
            }
            r_prev = rmax;
            let delta = -(&jac.inv * &r);
            f += &delta;
            last_step = Some((delta, r));
        }
        if self.opts.reuse_iterations == 0 {
            self.jac = None;
        }
        // The train holds the converged step; the structure takes it with the converged forces.
        self.forces.copy_from_slice(&out);
        self.predictor.push(&self.forces);
        let t0 = Instant::now();
        self.structure_step(train, structure, h, response.free_end.as_ref())?;
        t_struct += since(t0);
        self.time = t1;
        self.times.train += t_train;
        self.times.structure += t_struct;
        self.times.solver += since(t_start) - t_train - t_struct;
        Ok(MonolithicStep { iterations, active: active.len(), jacobian: built, converged: accepted.is_none(), residual: accepted.unwrap_or(last_r) })
    }

    /// The structure's step with the converged forces: from the free step's end `free_end` plus the
    /// response to the forces (one solve), where the structure can; otherwise a whole step.
    fn structure_step<S: StructuralModel + ?Sized>(&self, train: &TrainModel, structure: &mut S, h: f64, free_end: Option<&StructureState>) -> Result<(), MonolithicError> {
        let loads = loads_from(train, structure.n_wheelsets(), self.time + h, &self.forces);
        let made = match free_end {
            Some(free_end) => structure.step_by_force_change(h, free_end, &loads, &loads)?,
            None => false,
        };
        if !made {
            structure.step(h, &loads, self.ground)?;
        }
        Ok(())
    }
}

/// The coupled system, owning its models.
pub struct Monolithic<S: StructuralModel> {
    /// The train.
    pub train: TrainModel,
    /// The structure.
    pub structure: S,
    /// The solver.
    pub solver: MonolithicSolver,
}

impl<S: StructuralModel> Monolithic<S> {
    /// Couple an initialised train (static equilibrium on undeformed rails) and a structure at rest,
    /// both at t = 0 (see [`MonolithicSolver::new`]).
    pub fn new(mut train: TrainModel, mut structure: S, opts: MonolithicOptions) -> Result<Self, MonolithicError> {
        let solver = MonolithicSolver::new(&mut train, &mut structure, opts)?;
        Ok(Self { train, structure, solver })
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.solver.time()
    }

    /// Set the ground acceleration and the car wind speeds at the end of the coming step.
    pub fn set_external(&mut self, ground: GroundAcceleration, wind: &[f64]) {
        self.solver.set_external(ground, wind)
    }

    /// Advance by `h`.
    pub fn step(&mut self, h: f64) -> Result<MonolithicStep, MonolithicError> {
        self.solver.step(&mut self.train, &mut self.structure, h)
    }

    /// Converged contact forces, `[Fx, Fy, Fz, Mx]` per rail, wheelset by wheelset, left first.
    pub fn forces(&self) -> &[f64] {
        self.solver.forces()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::{SimpleSpanBridge, SimpleSpanParams};
    use crate::vehicle::{ConicalContact, TrainDefinition, TrainSettings};
    use std::sync::Arc;

    fn sprung_mass_train(v: f64) -> TrainModel {
        let path = crate::vehicle::definition::shipped_trains_dir().join("sprung_mass.toml");
        let def = TrainDefinition::from_file(&path).unwrap();
        let law = Arc::new(ConicalContact::typical(0.43, 0.7465, 0.15));
        let settings = TrainSettings { speed: v, x_start: 0.0, hht_alpha: 0.0, ..Default::default() };
        let mut t = TrainModel::new(def, settings, law, None, vec![None]).unwrap();
        let n = t.wheelset_count();
        t.initialize(TrainInputs::zeros(n, t.car_count())).unwrap();
        t
    }

    #[test]
    fn sprung_mass_monolithic_matches_the_closed_form_static_limit_and_converges() {
        // At crawl speed the midspan deflection under the sprung mass tends to P·L³/(48EI).
        let v = 1.0;
        let params = SimpleSpanParams { zeta: 0.05, elements: 20, ..SimpleSpanParams::default() };
        let mut m = Monolithic::new(sprung_mass_train(v), SimpleSpanBridge::new(&params, 1).unwrap(), MonolithicOptions::default()).unwrap();
        let h = 0.01;
        let steps = (params.length / 2.0 / v / h).round() as usize;
        let mut max_it = 0;
        for _ in 0..steps {
            max_it = max_it.max(m.step(h).unwrap().iterations);
        }
        let p = 5750.0 * 9.80665;
        let stat = p * params.length.powi(3) / (48.0 * params.ei_y);
        let w = -m.structure.midspan().uz;
        assert!((w / stat - 1.0).abs() < 0.005, "midspan {w} vs static {stat}");
        assert!(max_it <= 4, "Newton iterations {max_it}");
    }
}
