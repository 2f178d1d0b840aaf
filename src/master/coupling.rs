//! Coupling algorithms between two units: explicit Jacobi and Gauss–Seidel, and implicit (strong)
//! coupling with rollback by constant relaxation, Aitken's Δ² and IQN-ILS.
//!
//! The system is written as a fixed point on the *structure's outputs* at `t + h` (rail motion, `x`):
//! the first unit (the train) steps with a guess `x̃` and yields its outputs (forces, `f`); the second
//! unit (the bridge) steps with `f` and yields `x = H(x̃)`. The residual is `r = H(x̃) − x̃`. Both
//! units are restored to `t` before every repetition of the step, so that with the units' step semantics
//! (inputs are the values at `t + h`, interpolated linearly over the step) the converged iterate is the
//! implicit, monolithic solution of the coupled equations at `t + h`.

use crate::master::predict::{group_by_key, Extrapolator};
use nalgebra::{DMatrix, DVector, DVectorView};

/// Errors of the unit side (loading or calling a unit), carried through the algorithms.
pub type UnitError = Box<dyn std::error::Error + Send + Sync>;

/// What a coupling algorithm needs of a unit. Inputs and outputs are the connected variables only, in the
/// order fixed by the connection list.
pub trait CouplingUnit {
    /// Name for messages.
    fn name(&self) -> &str;
    /// Set the connected inputs (values at the end of the coming step).
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), UnitError>;
    /// Read the connected outputs.
    fn get_outputs(&mut self, out: &mut [f64]) -> Result<(), UnitError>;
    /// Advance from `t` by `h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), UnitError>;
    /// Save the current state (overwriting the previous save).
    fn save(&mut self) -> Result<(), UnitError>;
    /// Go back to the last saved state.
    fn restore(&mut self) -> Result<(), UnitError>;
    /// Whether `save`/`restore` are supported.
    fn can_roll_back(&self) -> bool;
    /// Whether [`output_derivative`](Self::output_derivative) is available (the unit provides
    /// directional derivatives). Default: no.
    fn provides_derivatives(&self) -> bool {
        false
    }
    /// The derivative of the connected outputs after the last step along the connected inputs
    /// `inputs` (indices into the connected inputs) with the `seed` values: `out[i]` =
    /// Σ_j ∂output_i/∂input_{inputs[j]}·seed[j], the state the step started from held.
    fn output_derivative(&mut self, inputs: &[usize], seed: &[f64], out: &mut [f64]) -> Result<(), UnitError> {
        let _ = (inputs, seed, out);
        Err("directional derivatives are not provided".into())
    }
}

/// Default absolute tolerance of an interface variable, by the quantity its name ends with. The figures
/// come from what the contact forces feel: the Hertz contact stiffness of a loaded wheel is about
/// 1e9 N/m, so 1e-8 m of rail displacement is about 10 N, 0.015 % of a 67 kN static wheel load. A rail
/// rotation `rx` turns the rail section about its reference point (the top of the head), so it moves
/// the contact point by its distance from that point, at most about 50 mm (flange contact): 2e-7 rad
/// moves it by 1e-8 m, and turns the contact normal by 2e-7 rad (0.013 N of lateral force). Velocities
/// act only through the creepages (1e-4 m/s is a creepage of 1e-6 at 100 m/s) and the contact damping;
/// the roll rate `wx` through the same 50 mm lever (2e-3 rad/s).
pub fn default_abs_tol(name: &str) -> f64 {
    match name.rsplit('.').next().unwrap_or("") {
        "uy" | "uz" => 1e-8,
        "rx" => 2e-7,
        "vy" | "vz" => 1e-4,
        "wx" => 2e-3,
        _ => 1e-8,
    }
}

/// The coupling algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// Both units step with the other's outputs from the previous step (explicit, no iteration).
    Jacobi,
    /// The train steps with the previous rail motion, then the bridge with the new forces (explicit).
    GaussSeidel,
    /// Implicit, fixed relaxation factor.
    Relaxation,
    /// Implicit, Aitken's dynamic relaxation.
    Aitken,
    /// Implicit, interface quasi-Newton with inverse Jacobian from a least-squares model (IQN-ILS).
    IqnIls,
    /// Implicit, interface quasi-Newton with a multi-vector inverse Jacobian carried over the time
    /// steps (IQN-IMVJ): this step's secant pairs correct the previous steps' Jacobian.
    IqnImvj,
    /// Implicit, interface Newton with the second unit's exact Jacobian (its directional
    /// derivatives) and a least-squares model of the first unit's, per wheelset, from the secant
    /// pairs of its inputs and outputs over this step and past ones.
    Newton,
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "jacobi" => Self::Jacobi,
            "gauss-seidel" => Self::GaussSeidel,
            "relaxation" => Self::Relaxation,
            "aitken" => Self::Aitken,
            "iqn-ils" => Self::IqnIls,
            "iqn-imvj" => Self::IqnImvj,
            "newton" => Self::Newton,
            _ => return Err(format!("expected one of iqn-ils, iqn-imvj, newton, aitken, relaxation, gauss-seidel, jacobi but got \"{s}\"")),
        })
    }
}

impl Algorithm {
    /// Whether the algorithm repeats steps (and so needs state rollback).
    pub fn is_implicit(self) -> bool {
        matches!(self, Self::Relaxation | Self::Aitken | Self::IqnIls | Self::IqnImvj | Self::Newton)
    }
}

/// Settings of the coupling.
#[derive(Debug, Clone)]
pub struct CouplingOptions {
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Relative residual tolerance: converged when, for every interface variable j,
    /// |r_j| ≤ `abs_tol[j]` + `rel_tol`·|x_j|. Default 1e-6: the units' own Newton tolerances are of
    /// that order, so tighter limits only cost iterations.
    pub rel_tol: f64,
    /// Absolute tolerance per interface variable (same order as the structure's outputs); one value
    /// applies to all. Default when empty: by quantity, see [`default_abs_tol`].
    pub abs_tol: Vec<f64>,
    /// Maximum iterations per step. Default 50.
    pub max_iterations: usize,
    /// Relaxation factor for `Relaxation`, and the first factor of `Aitken` and `IqnIls`. Default 0.5.
    pub omega: f64,
    /// IQN-ILS: number of past time steps whose secant pairs are reused. Default 16 (over the first
    /// second of the 2-car Alverca crossing at 4.5 mm: 4.89 iterations per step against 5.74 with 8 and 5.28 with none,
    /// with the filter below).
    pub reuse_steps: usize,
    /// IQN-ILS: QR filter threshold (a column is dropped when its part orthogonal to the kept ones is
    /// below this fraction of its norm). Default 0.1: secant pairs of earlier steps describe an interface
    /// that has moved on (the wheels pass a sleeper every 7 steps at 300 km/h), and a strict filter keeps
    /// the nearly dependent ones that mislead the update (5.07 against 5.74 iterations per step with 1e-3
    /// over that second, both with 8 steps reused).
    pub filter: f64,
    /// On non-convergence, continue with a warning instead of failing. Default false.
    pub continue_on_divergence: bool,
    /// Predictor lags: the first iterate of a step is linear extrapolation corrected by a model of the
    /// interface's last steps with this many lags (see [`crate::master::predict`]); 0 is linear
    /// extrapolation alone. Default 16: more than two sleeper-passing periods at 300 km/h (7.2 steps
    /// of 1 ms), and over the first second of the 2-car Alverca crossing the first residual halves
    /// against linear extrapolation (0.49×; 8 lags: 0.64×, 12: 0.56×).
    pub predictor_lags: usize,
    /// Predictor window: the model is fitted over this many past steps. Default 40.
    pub predictor_window: usize,
    /// IQN-ILS, IQN-IMVJ: solve the secant least squares per wheelset (the variables named
    /// `wheelset[k].…`, INTERFACE.md) rather than for the whole interface. Default true: the rail
    /// motion under a wheelset answers to that wheelset's forces hundreds of times more than to any
    /// other's, so a block keeps its own secant model and every iteration updates all of them.
    pub block_by_wheelset: bool,
    /// Implicit algorithms: make the second unit's costly part of a step (its state save and its
    /// first step from the saved state) on a second thread while the first unit makes its first
    /// iteration. The second unit steps once with the forces of the last step, goes back, and then
    /// answers the first iteration's forces as a repetition of that step from the same state; for a
    /// linear second unit (the bridge) that answer is exact, so the iterates are those of the serial
    /// scheme up to round-off. Two different units are then called at the same time from two
    /// threads (each instance by one thread at a time). Default false: on the 2-core development
    /// machine the overlapped first evaluation is slower on the Alverca crossings (4-car train
    /// 4.74 / 5.45 s against 4.26 / 4.18 s one after the other, 2-car 3.35 / 3.47 s against
    /// 3.17 / 3.14 s; with the train's cars on two threads 3.89 / 3.91 against 3.85 / 3.87 s and
    /// 3.40 / 3.47 against 2.97 / 3.00 s): the train's first iteration hides less of the bridge's work
    /// than the two threads' contention for the cores and caches costs.
    pub overlap: bool,
}

impl Default for CouplingOptions {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::IqnIls,
            rel_tol: 1e-6,
            abs_tol: Vec::new(),
            max_iterations: 50,
            omega: 0.5,
            reuse_steps: 16,
            filter: 0.1,
            continue_on_divergence: false,
            predictor_lags: 16,
            predictor_window: 40,
            block_by_wheelset: true,
            overlap: false,
        }
    }
}

/// Errors of the coupling.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    /// A unit call failed (the cause names the instance and the call).
    #[error("{cause}")]
    Unit {
        /// The unit's name.
        unit: String,
        /// The cause.
        cause: UnitError,
    },
    /// An implicit algorithm was asked of a unit without state rollback.
    #[error("{algorithm:?} coupling repeats steps and needs fmi3GetFMUState/fmi3SetFMUState, but unit {unit} declares canGetAndSetFMUState=false; use --algorithm gauss-seidel or jacobi")]
    NoRollback {
        /// The algorithm asked for.
        algorithm: Algorithm,
        /// The unit without rollback.
        unit: String,
    },
    /// A step did not converge within the iteration limit.
    #[error("coupling did not converge at t = {time} s after {iterations} iterations: residual norm {norm:.3e}, worst variable {worst} (|r| = {worst_value:.3e}, limit {worst_limit:.3e})")]
    NotConverged {
        /// Start time of the step, s.
        time: f64,
        /// Iterations made.
        iterations: usize,
        /// Euclidean norm of the last residual.
        norm: f64,
        /// Name of the interface variable with the largest residual relative to its limit.
        worst: String,
        /// Its residual.
        worst_value: f64,
        /// Its limit.
        worst_limit: f64,
    },
    /// Inconsistent sizes.
    #[error("{0}")]
    Setup(String),
}

/// Statistics of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepReport {
    /// Iterations made (1 for explicit algorithms).
    pub iterations: usize,
    /// Whether the residual met the tolerance (always true for explicit ones).
    pub converged: bool,
    /// Norm of the final residual.
    pub residual: f64,
    /// Iterates a unit refused (each retried halfway towards the best iterate).
    pub retries: usize,
}

/// Refused iterates retried per step before the unit's error stops the run.
const MAX_RETRIES: usize = 12;
/// A weighted residual this many times the step's best so far discards the secant pairs of past steps.
const BLOW_UP: f64 = 10.0;

/// Wall time spent in each side, s.
#[derive(Debug, Clone, Copy, Default)]
pub struct TimeSplit {
    /// In the first unit (train).
    pub first: f64,
    /// In the second unit (bridge).
    pub second: f64,
    /// In the algorithm itself.
    pub master: f64,
    /// Of `second`, the part spent at the same time as the first unit (the overlapped first
    /// evaluation of a step, [`CouplingOptions::overlap`]): the wall time is
    /// `first + second − alongside + master`.
    pub alongside: f64,
    /// Of `alongside`'s phases, the time the first unit had finished and waited for the second.
    pub waited: f64,
}

impl TimeSplit {
    /// The wall time the two units took: both units' times with what they spent at the same time
    /// counted once.
    pub fn units(&self) -> f64 {
        self.first + self.second - self.alongside
    }
}

/// Two units coupled: the first (train) feeds `f` to the second (bridge), which feeds `x` back.
pub struct Coupler<A: CouplingUnit, B: CouplingUnit> {
    /// The first unit (its connected inputs are the `x` variables).
    pub first: A,
    /// The second unit (its connected inputs are the `f` variables).
    pub second: B,
    opts: CouplingOptions,
    names_x: Vec<String>,
    f: Vec<f64>,
    x: Vec<f64>,
    predictor: Extrapolator,
    /// Secant pairs (ΔR, ΔX) of past time steps, newest step first.
    history: Vec<Vec<(DVector<f64>, DVector<f64>)>>,
    /// IQN-IMVJ: the interface variables in blocks (one per wheelset), whose Jacobians are kept apart.
    blocks: Vec<Vec<usize>>,
    /// IQN-IMVJ: inverse Jacobian of each block from the previous steps (maps weighted residual changes
    /// to output changes), `None` until a step has given secant pairs.
    jacobians: Vec<Option<DMatrix<f64>>>,
    omega_last: f64,
    /// Newton: the first unit's outputs per block of `blocks` (the `f` variables of that wheelset).
    f_blocks: Vec<Vec<usize>>,
    /// Newton: secant pairs of the first unit (weighted input change, output change) of past time
    /// steps, newest step first.
    train_history: Vec<Vec<(DVector<f64>, DVector<f64>)>>,
    warnings: Vec<String>,
    /// The first unit's outputs at the start of the last step (the overlapped first evaluation
    /// extrapolates from them and the current ones).
    f_before: Option<Vec<f64>>,
    /// IQN-ILS: buffers of the update.
    iqn: IqnBuffers,
    /// Time split accumulated over all steps.
    pub time: TimeSplit,
}

fn unit_err(unit: &str, cause: UnitError) -> CouplingError {
    let text = cause.to_string();
    let cause = if text.starts_with(unit) { cause } else { format!("{unit}: {text}").into() };
    CouplingError::Unit { unit: unit.into(), cause }
}

macro_rules! timed {
    ($acc:expr, $e:expr) => {{
        let t0 = std::time::Instant::now();
        let r = $e;
        $acc += t0.elapsed().as_secs_f64();
        r
    }};
}

impl<A: CouplingUnit + Send, B: CouplingUnit + Send> Coupler<A, B> {
    /// Couple `first` (n_f connected outputs = inputs of `second`) and `second` (`names_x.len()`
    /// connected outputs = inputs of `first`). Both units must be initialised, with their outputs at
    /// the start time readable.
    pub fn new(mut first: A, mut second: B, n_f: usize, names_x: Vec<String>, mut opts: CouplingOptions) -> Result<Self, CouplingError> {
        if opts.algorithm.is_implicit() {
            for (name, ok) in [(first.name().to_string(), first.can_roll_back()), (second.name().to_string(), second.can_roll_back())] {
                if !ok {
                    return Err(CouplingError::NoRollback { algorithm: opts.algorithm, unit: name });
                }
            }
        }
        let n_x = names_x.len();
        if opts.abs_tol.is_empty() {
            opts.abs_tol = names_x.iter().map(|n| default_abs_tol(n)).collect();
        } else if opts.abs_tol.len() == 1 {
            opts.abs_tol = vec![opts.abs_tol[0]; n_x];
        } else if opts.abs_tol.len() != n_x {
            return Err(CouplingError::Setup(format!("expected {n_x} absolute tolerances but got {}", opts.abs_tol.len())));
        }
        let mut f = vec![0.0; n_f];
        let mut x = vec![0.0; n_x];
        first.get_outputs(&mut f).map_err(|e| unit_err(first.name(), e))?;
        second.get_outputs(&mut x).map_err(|e| unit_err(second.name(), e))?;
        let omega_last = opts.omega;
        let blocks = if opts.block_by_wheelset { interface_blocks(&names_x) } else { vec![(0..n_x).collect()] };
        let scale: Vec<f64> = opts.abs_tol.iter().map(|&t| if t > 0.0 { 1.0 / t } else { 1.0 }).collect();
        let mut predictor = Extrapolator::new(Extrapolator::groups_by_quantity(&names_x), scale, opts.predictor_lags, opts.predictor_window);
        predictor.push(&x);
        if opts.algorithm == Algorithm::Newton && !second.provides_derivatives() {
            return Err(CouplingError::Setup(format!(
                "newton coupling needs the directional derivatives of unit {}, which declares providesDirectionalDerivatives=false; use --algorithm iqn-ils",
                second.name()
            )));
        }
        let (blocks, f_blocks) = if opts.algorithm == Algorithm::Newton { (vec![(0..n_x).collect()], vec![(0..n_f).collect()]) } else { (blocks, Vec::new()) };
        Ok(Self {
            first,
            second,
            opts,
            names_x,
            f,
            predictor,
            x,
            history: Vec::new(),
            jacobians: vec![None; blocks.len()],
            blocks,
            omega_last,
            f_blocks,
            train_history: Vec::new(),
            warnings: Vec::new(),
            f_before: None,
            iqn: IqnBuffers::default(),
            time: TimeSplit::default(),
        })
    }

    /// Name the first unit's connected outputs (`f`, in order), so that the Newton coupling keeps one
    /// block per wheelset (INTERFACE.md's `wheelset[k].…`) on both sides; without names it keeps one
    /// block for the whole interface. The other algorithms ignore them.
    pub fn with_force_names(mut self, names_f: &[String]) -> Self {
        if self.opts.algorithm == Algorithm::Newton && names_f.len() == self.f.len() && self.opts.block_by_wheelset {
            let key = |n: &str| if n.starts_with("wheelset[") { n.split('.').next().unwrap_or("").to_string() } else { String::new() };
            let x_blocks = interface_blocks(&self.names_x);
            self.f_blocks = x_blocks.iter().map(|b| {
                let k = key(&self.names_x[b[0]]);
                (0..names_f.len()).filter(|&j| key(&names_f[j]) == k).collect()
            }).collect();
            self.blocks = x_blocks;
            self.jacobians = vec![None; self.blocks.len()];
        }
        self
    }

    /// Current structure outputs `x` (rail motion).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Current train outputs `f` (forces).
    pub fn f(&self) -> &[f64] {
        &self.f
    }

    /// Warnings: steps that did not converge (with `continue_on_divergence`) and iterates a unit
    /// refused (retried).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// One evaluation of the fixed-point map from `t`: train with `x_guess`, bridge with its forces.
    fn evaluate(&mut self, t: f64, h: f64, x_guess: &[f64], x_out: &mut [f64]) -> Result<(), CouplingError> {
        let a = self.first.name().to_string();
        timed!(self.time.first, {
            self.first.set_inputs(x_guess).map_err(|e| unit_err(&a, e))?;
            self.first.do_step(t, h).map_err(|e| unit_err(&a, e))?;
            self.first.get_outputs(&mut self.f).map_err(|e| unit_err(&a, e))
        })?;
        self.second_with_forces(t, h, x_out)
    }

    /// The second unit's step from `t` with the first unit's forces, its outputs into `x_out`.
    fn second_with_forces(&mut self, t: f64, h: f64, x_out: &mut [f64]) -> Result<(), CouplingError> {
        let name = self.second.name().to_string();
        let name = name.as_str();
        timed!(self.time.second, {
            self.second.set_inputs(&self.f).map_err(|e| unit_err(name, e))?;
            self.second.do_step(t, h).map_err(|e| unit_err(name, e))?;
            self.second.get_outputs(x_out).map_err(|e| unit_err(name, e))
        })
    }

    /// The first evaluation of an implicit step with the saves made and the second unit's first step
    /// taken on a second thread while the first unit saves and steps with `x_guess`: the second unit
    /// steps with the forces of the last step and goes back to its save, so that its step with the
    /// first unit's new forces is then a repetition from the same state (a linear unit answers it
    /// from that first step and the response to the change of forces).
    fn evaluate_overlapped(&mut self, t: f64, h: f64, x_guess: &[f64], x_out: &mut [f64]) -> Result<(), CouplingError> {
        let (a, b) = (self.first.name().to_string(), self.second.name().to_string());
        // The forces of the last step extrapolated linearly (a repetition with any forces is exact for a
        // linear unit; the wheelset positions among them are then those of the coming step, to
        // round-off for a train at constant speed).
        let f_last: Vec<f64> = match &self.f_before {
            Some(fb) => self.f.iter().zip(fb).map(|(a, b)| 2.0 * a - b).collect(),
            None => self.f.clone(),
        };
        let (first, second, f) = (&mut self.first, &mut self.second, &mut self.f);
        let t0 = std::time::Instant::now();
        let (ra, (rb, tb)) = std::thread::scope(|scope| {
            let hb = scope.spawn(|| {
                let t0 = std::time::Instant::now();
                let r = (|| {
                    second.save()?;
                    second.set_inputs(&f_last)?;
                    second.do_step(t, h)?;
                    second.restore()?;
                    // The same step again from the same state: a unit that answers repetitions from
                    // its first attempt prepares what it needs for that here (the bridge solves the
                    // influence columns of the loaded equations), off the serial path.
                    second.set_inputs(&f_last)?;
                    second.do_step(t, h)?;
                    second.restore()
                })();
                (r, t0.elapsed().as_secs_f64())
            });
            let t0 = std::time::Instant::now();
            let ra = (|| {
                first.save()?;
                first.set_inputs(x_guess)?;
                first.do_step(t, h)?;
                first.get_outputs(f)
            })();
            let ta = t0.elapsed().as_secs_f64();
            ((ra, ta), hb.join().unwrap_or_else(|_| (Err("the thread of the overlapped step panicked".into()), 0.0)))
        });
        let ((ra, ta), wall) = (ra, t0.elapsed().as_secs_f64());
        // Each unit's own time; what they spent at the same time is counted once in the wall time.
        let alongside = (ta + tb - wall).clamp(0.0, ta.min(tb));
        self.time.first += ta;
        self.time.second += tb;
        self.time.alongside += alongside;
        self.time.waited += (wall - ta).max(0.0);
        ra.map_err(|e| unit_err(&a, e))?;
        rb.map_err(|e| unit_err(&b, e))?;
        self.second_with_forces(t, h, x_out)
    }

    /// One evaluation of the fixed-point map: the overlapped first one of a step when `*overlapped`
    /// (which is then cleared; after a failure both units are saved again, so that the retry can
    /// restore them), else [`Self::evaluate`].
    fn evaluate_iteration(&mut self, overlapped: &mut bool, t: f64, h: f64, x_guess: &[f64], x_out: &mut [f64]) -> Result<(), CouplingError> {
        if !std::mem::take(overlapped) {
            return self.evaluate(t, h, x_guess, x_out);
        }
        let result = self.evaluate_overlapped(t, h, x_guess, x_out);
        if result.is_err() {
            self.save_both()?;
        }
        result
    }

    fn save_both(&mut self) -> Result<(), CouplingError> {
        let (a, b) = (self.first.name().to_string(), self.second.name().to_string());
        timed!(self.time.first, self.first.save().map_err(|e| unit_err(&a, e)))?;
        timed!(self.time.second, self.second.save().map_err(|e| unit_err(&b, e)))
    }

    fn restore_both(&mut self) -> Result<(), CouplingError> {
        let (a, b) = (self.first.name().to_string(), self.second.name().to_string());
        timed!(self.time.first, self.first.restore().map_err(|e| unit_err(&a, e)))?;
        timed!(self.time.second, self.second.restore().map_err(|e| unit_err(&b, e)))
    }

    fn worst(&self, r: &[f64], x: &[f64]) -> (usize, f64) {
        let mut worst = (0, 0.0);
        for j in 0..r.len() {
            let ratio = r[j].abs() / (self.opts.abs_tol[j] + self.opts.rel_tol * x[j].abs());
            if ratio > worst.1 {
                worst = (j, ratio);
            }
        }
        worst
    }

    /// Advance the coupled system from `t` by `h`.
    pub fn step(&mut self, t: f64, h: f64) -> Result<StepReport, CouplingError> {
        let t_master = std::time::Instant::now();
        let (unit_before, n) = (self.time.units(), self.x.len());
        let f_start = (self.opts.overlap && self.opts.algorithm.is_implicit()).then(|| self.f.clone());
        let report = match self.opts.algorithm {
            Algorithm::Jacobi => {
                let (a, b) = (self.first.name().to_string(), self.second.name().to_string());
                let (x0, f0) = (self.x.clone(), self.f.clone());
                timed!(self.time.first, {
                    self.first.set_inputs(&x0).map_err(|e| unit_err(&a, e))?;
                    self.first.do_step(t, h).map_err(|e| unit_err(&a, e))
                })?;
                timed!(self.time.second, {
                    self.second.set_inputs(&f0).map_err(|e| unit_err(&b, e))?;
                    self.second.do_step(t, h).map_err(|e| unit_err(&b, e))?;
                    self.second.get_outputs(&mut self.x).map_err(|e| unit_err(&b, e))
                })?;
                timed!(self.time.first, self.first.get_outputs(&mut self.f).map_err(|e| unit_err(&a, e)))?;
                StepReport { iterations: 1, converged: true, residual: 0.0, retries: 0 }
            }
            Algorithm::GaussSeidel => {
                let x0 = self.x.clone();
                let mut out = vec![0.0; n];
                self.evaluate(t, h, &x0, &mut out)?;
                self.x = out;
                StepReport { iterations: 1, converged: true, residual: 0.0, retries: 0 }
            }
            _ => self.implicit_step(t, h)?,
        };
        if f_start.is_some() {
            self.f_before = f_start;
        }
        let unit_after = self.time.units();
        self.time.master += t_master.elapsed().as_secs_f64() - (unit_after - unit_before);
        Ok(report)
    }

    fn implicit_step(&mut self, t: f64, h: f64) -> Result<StepReport, CouplingError> {
        let n = self.x.len();
        // With the overlap the saves are made in the first evaluation, on both threads.
        let mut overlapped = self.opts.overlap;
        if !overlapped {
            self.save_both()?;
        }
        // Residuals are weighed by the absolute tolerances (displacements, rotations and velocities in
        // one least-squares problem, each in units of what it may be off by).
        let weight: Vec<f64> = self.opts.abs_tol.iter().map(|&t| if t > 0.0 { 1.0 / t } else { 1.0 }).collect();
        let mut x_guess = vec![0.0; n];
        self.predictor.predict(&mut x_guess);
        let mut x_out = vec![0.0; n];
        let mut r = vec![0.0; n];
        let mut rs = vec![0.0; n];
        let mut r_prev: Option<Vec<f64>> = None;
        let mut xo_prev: Option<Vec<f64>> = None;
        let mut cols_v: Vec<DVector<f64>> = Vec::new();
        let mut cols_w: Vec<DVector<f64>> = Vec::new();
        let mut omega = self.opts.omega;
        // Newton: the last iterate's (input, output) of the first unit, this step's secant pairs of it,
        // and the second unit's Jacobian blocks for this step (got once, after its first step).
        let mut tf_prev: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut cols_t: Vec<(DVector<f64>, DVector<f64>)> = Vec::new();
        let mut g_blocks: Option<Vec<DMatrix<f64>>> = None;
        let mut iterations = 0;
        let mut retries = 0;
        let mut norm;
        // The iterate with the smallest weighted residual so far: (norm, guess).
        let mut best: Option<(f64, Vec<f64>)> = None;
        loop {
            if iterations > 0 {
                self.restore_both()?;
            }
            iterations += 1;
            if let Err(e) = self.evaluate_iteration(&mut overlapped, t, h, &x_guess, &mut x_out) {
                // A unit refused the iterate (a guess of the rail motion no wheel can sit on, say). The
                // guess is the master's own extrapolation, not the physics: go back halfway towards the
                // best iterate so far (or the last converged motion), forget the secant model and retry.
                if retries >= MAX_RETRIES || iterations >= self.opts.max_iterations {
                    return Err(e);
                }
                retries += 1;
                let anchor = match &best {
                    Some((_, g)) if *g != x_guess => g.clone(),
                    _ => self.x.clone(),
                };
                x_guess = (0..n).map(|j| anchor[j] + 0.5 * (x_guess[j] - anchor[j])).collect();
                self.forget();
                cols_v.clear();
                cols_w.clear();
                cols_t.clear();
                tf_prev = None;
                r_prev = None;
                xo_prev = None;
                self.warnings.push(format!("t = {t} s: iterate {iterations} refused ({e}); retried halfway towards the best iterate"));
                continue;
            }
            for j in 0..n {
                r[j] = x_out[j] - x_guess[j];
                rs[j] = r[j] * weight[j];
            }
            norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            let ns = rs.iter().map(|v| v * v).sum::<f64>().sqrt();
            let (wj, ratio) = self.worst(&r, &x_out);
            if ratio <= 1.0 {
                break;
            }
            if iterations >= self.opts.max_iterations {
                let limit = self.opts.abs_tol[wj] + self.opts.rel_tol * x_out[wj].abs();
                let err = CouplingError::NotConverged {
                    time: t,
                    iterations,
                    norm,
                    worst: self.names_x[wj].clone(),
                    worst_value: r[wj].abs(),
                    worst_limit: limit,
                };
                if self.opts.continue_on_divergence {
                    self.warnings.push(err.to_string());
                    // The secant pairs of a step without a solution (a contact-point jump) describe no
                    // interface the next steps will see.
                    self.forget();
                    self.finish_step(x_out, Vec::new(), Vec::new());
                    return Ok(StepReport { iterations, converged: false, residual: norm, retries });
                }
                return Err(err);
            }
            match &best {
                Some((nb, _)) if ns > BLOW_UP * nb => {
                    // The secant model of past steps no longer describes the interface (a wheel unloads,
                    // a contact point jumps): drop it and go on with this step's own secant pairs.
                    self.forget();
                }
                Some((nb, _)) if ns >= *nb => {}
                _ => best = Some((ns, x_guess.clone())),
            }
            let next: Vec<f64> = match self.opts.algorithm {
                Algorithm::Relaxation => (0..n).map(|j| x_guess[j] + self.opts.omega * r[j]).collect(),
                Algorithm::Aitken => {
                    if let Some(rp) = &r_prev {
                        let (mut num, mut den) = (0.0, 0.0);
                        for j in 0..n {
                            let d = rs[j] - rp[j];
                            num += rp[j] * d;
                            den += d * d;
                        }
                        if den > 0.0 {
                            // Kept positive and bounded: a negative or very large factor from a non-smooth unit
                            // (contact-point jumps) would throw the iteration away from the fixed point.
                            omega = (-omega * num / den).clamp(0.02, 1.5);
                        }
                    } else {
                        omega = self.omega_last.clamp(0.05, self.opts.omega.max(0.05));
                    }
                    (0..n).map(|j| x_guess[j] + omega * r[j]).collect()
                }
                Algorithm::Newton => {
                    let nf = self.f.len();
                    if let Some((xp, fp)) = &tf_prev {
                        let dx = DVector::from_iterator(n, (0..n).map(|j| (x_guess[j] - xp[j]) * weight[j]));
                        let df = DVector::from_iterator(nf, (0..nf).map(|j| self.f[j] - fp[j]));
                        cols_t.insert(0, (dx, df));
                    }
                    tf_prev = Some((x_guess.clone(), self.f.clone()));
                    let update = self.newton_update(&r, &x_guess, &weight, &cols_t, &mut g_blocks)?;
                    update.unwrap_or_else(|| (0..n).map(|j| x_guess[j] + self.opts.omega * r[j]).collect())
                }
                _ => {
                    if let (Some(rp), Some(xp)) = (&r_prev, &xo_prev) {
                        cols_v.insert(0, DVector::from_iterator(n, (0..n).map(|j| rs[j] - rp[j])));
                        cols_w.insert(0, DVector::from_iterator(n, (0..n).map(|j| x_out[j] - xp[j])));
                    }
                    let update = if self.opts.algorithm == Algorithm::IqnImvj { self.imvj_update(&rs, &x_out, &cols_v, &cols_w) } else { self.iqn_update(&rs, &x_out, &cols_v, &cols_w) };
                    update.unwrap_or_else(|| (0..n).map(|j| x_guess[j] + self.opts.omega * r[j]).collect())
                }
            };
            r_prev = Some(rs.clone());
            xo_prev = Some(x_out.clone());
            x_guess = next;
        }
        self.omega_last = omega;
        self.finish_step(x_out, cols_v, cols_w);
        if self.opts.algorithm == Algorithm::Newton && self.opts.reuse_steps > 0 && !cols_t.is_empty() {
            self.train_history.insert(0, cols_t);
            self.train_history.truncate(self.opts.reuse_steps);
        }
        Ok(StepReport { iterations, converged: true, residual: norm, retries })
    }

    /// Drops what the quasi-Newton methods carry over from past steps.
    fn forget(&mut self) {
        self.history.clear();
        self.iqn.history_rows.clear();
        self.train_history.clear();
        self.jacobians.iter_mut().for_each(|j| *j = None);
    }

    fn finish_step(&mut self, x_out: Vec<f64>, cols_v: Vec<DVector<f64>>, cols_w: Vec<DVector<f64>>) {
        self.predictor.push(&x_out);
        self.x = x_out;
        if self.opts.algorithm == Algorithm::IqnImvj && !cols_v.is_empty() {
            for b in 0..self.blocks.len() {
                let rows = &self.blocks[b];
                let nb = rows.len();
                let vb: Vec<DVector<f64>> = cols_v.iter().map(|v| DVector::from_iterator(nb, rows.iter().map(|&j| v[j]))).collect();
                let wb: Vec<DVector<f64>> = cols_w.iter().map(|w| DVector::from_iterator(nb, rows.iter().map(|&j| w[j]))).collect();
                // J ← J + (W − J·V)·V⁺ with V⁺ = R⁻¹Qᵀ from the filtered QR of V.
                let qr = FilteredQr::new(&vb.iter().collect::<Vec<_>>(), self.opts.filter);
                if qr.kept.is_empty() {
                    continue;
                }
                let mut jac = self.jacobians[b].take().unwrap_or_else(|| DMatrix::zeros(nb, nb));
                let mut y: Vec<DVector<f64>> = Vec::with_capacity(qr.len());
                for (i, &c) in qr.kept.iter().enumerate() {
                    let mut z = &wb[c] - &jac * &vb[c];
                    for (k, yk) in y.iter().enumerate() {
                        z.axpy(-qr.r(k, i), yk, 1.0);
                    }
                    z /= qr.r(i, i);
                    y.push(z);
                }
                for (i, yi) in y.iter().enumerate() {
                    jac.ger(1.0, yi, &DVectorView::from_slice(qr.q(i), nb), 1.0);
                }
                if jac.iter().all(|v| v.is_finite()) {
                    self.jacobians[b] = Some(jac);
                }
            }
        }
        if self.opts.algorithm == Algorithm::IqnIls && self.opts.reuse_steps > 0 && !cols_v.is_empty() {
            self.history.insert(0, cols_v.into_iter().zip(cols_w).collect());
            self.history.truncate(self.opts.reuse_steps);
            self.iqn.history_rows.clear();
        }
    }

    /// IQN-IMVJ update, block by block: x̃ + W·α − J·(r + V·α), α = argmin ‖V·α + r‖ over this step's
    /// pairs, J the previous steps' inverse Jacobian (the part of the residual this step's pairs do not
    /// explain).
    fn imvj_update(&self, r: &[f64], x_out: &[f64], cols_v: &[DVector<f64>], cols_w: &[DVector<f64>]) -> Option<Vec<f64>> {
        let mut out = x_out.to_vec();
        let mut any = false;
        for (rows, jac) in self.blocks.iter().zip(&self.jacobians) {
            let nb = rows.len();
            let vb: Vec<DVector<f64>> = cols_v.iter().map(|v| DVector::from_iterator(nb, rows.iter().map(|&j| v[j]))).collect();
            let mut rest = DVector::from_iterator(nb, rows.iter().map(|&j| r[j]));
            let qr = FilteredQr::new(&vb.iter().collect::<Vec<_>>(), self.opts.filter);
            if qr.len() == 0 && jac.is_none() {
                continue;
            }
            any = true;
            let alpha = qr.solve(rest.as_slice());
            // What this step's pairs do not explain: r + V·α = r − Q·Qᵀ·r.
            for i in 0..qr.len() {
                let qi = DVectorView::from_slice(qr.q(i), nb);
                let d = qi.dot(&rest);
                rest.axpy(-d, &qi, 1.0);
            }
            for (i, &c) in qr.kept.iter().enumerate() {
                for &j in rows {
                    out[j] += alpha[i] * cols_w[c][j];
                }
            }
            if let Some(jm) = jac {
                let corr = jm * &rest;
                for (k, &j) in rows.iter().enumerate() {
                    out[j] -= corr[k];
                }
            }
        }
        (any && out.iter().all(|v| v.is_finite())).then_some(out)
    }

    /// Newton update, block by block: x̃ + Δ with `(I − G_b·J_b)·Δ_b = r_b`, `G_b` the second unit's
    /// Jacobian of the block's outputs by its inputs (the first unit's outputs of that wheelset) and
    /// `J_b = W_b·V_b⁺` the least-squares model of the first unit's Jacobian from its secant pairs
    /// (weighted input changes `V_b`, output changes `W_b`, this step's and past steps', newest first,
    /// filtered). `None` before any pair.
    fn newton_update(
        &mut self,
        r: &[f64],
        x_guess: &[f64],
        weight: &[f64],
        cols: &[(DVector<f64>, DVector<f64>)],
        g_blocks: &mut Option<Vec<DMatrix<f64>>>,
    ) -> Result<Option<Vec<f64>>, CouplingError> {
        let pairs: Vec<&(DVector<f64>, DVector<f64>)> = cols.iter().chain(self.train_history.iter().flatten()).collect();
        if pairs.is_empty() {
            return Ok(None);
        }
        if g_blocks.is_none() {
            let moved: Vec<bool> = (0..self.f.len()).map(|j| pairs.iter().any(|(_, w)| w[j] != 0.0)).collect();
            drop(pairs);
            *g_blocks = Some(self.second_jacobian(&moved)?);
        }
        let pairs: Vec<&(DVector<f64>, DVector<f64>)> = cols.iter().chain(self.train_history.iter().flatten()).collect();
        let g = g_blocks.as_ref().expect("set above");
        let mut out = x_guess.to_vec();
        for ((xb, fb), gb) in self.blocks.iter().zip(&self.f_blocks).zip(g) {
            let nb = xb.len();
            let rb = DVector::from_iterator(nb, xb.iter().map(|&j| r[j]));
            let vb: Vec<DVector<f64>> = pairs.iter().map(|(v, _)| DVector::from_iterator(nb, xb.iter().map(|&j| v[j]))).collect();
            let qr = FilteredQr::new(&vb.iter().collect::<Vec<_>>(), self.opts.filter);
            let delta = match block_newton_matrix(&qr, &pairs, xb, fb, weight, gb).and_then(|a| a.lu().solve(&rb)) {
                Some(d) if d.iter().all(|v| v.is_finite()) => d,
                _ => rb * self.opts.omega,
            };
            for (k, &j) in xb.iter().enumerate() {
                out[j] += delta[k];
            }
        }
        Ok(out.iter().all(|v| v.is_finite()).then_some(out))
    }

    /// The second unit's Jacobian blocks `G_b` (block outputs × block inputs) for the step it just
    /// took, for the inputs some secant pair moves. Blocks are far apart along the train: the columns of
    /// every other block (even, odd) are asked for together, slot by slot, and each block reads its own
    /// rows (what the others add there is the rail motion a wheelset feels of the loads two wheelsets
    /// away, negligible in a Newton direction; the units' residual stays exact).
    fn second_jacobian(&mut self, moved: &[bool]) -> Result<Vec<DMatrix<f64>>, CouplingError> {
        let n = self.x.len();
        let mut g: Vec<DMatrix<f64>> = self.blocks.iter().zip(&self.f_blocks).map(|(xb, fb)| DMatrix::zeros(xb.len(), fb.len())).collect();
        let colors = if self.blocks.len() > 2 { 2 } else { 1 };
        let slots = self.f_blocks.iter().map(Vec::len).max().unwrap_or(0);
        let mut out = vec![0.0; n];
        let b_name = self.second.name().to_string();
        for c in 0..colors {
            for s in 0..slots {
                let members: Vec<usize> = (0..self.blocks.len())
                    .filter(|&b| b % colors == c)
                    .filter(|&b| self.f_blocks[b].get(s).is_some_and(|&j| moved[j]))
                    .collect();
                let groups: Vec<Vec<usize>> = if colors == 1 { members.iter().map(|&b| vec![b]).collect() } else { vec![members] };
                for group in groups.into_iter().filter(|g| !g.is_empty()) {
                    let knowns: Vec<usize> = group.iter().map(|&b| self.f_blocks[b][s]).collect();
                    let seed = vec![1.0; knowns.len()];
                    timed!(self.time.second, self.second.output_derivative(&knowns, &seed, &mut out).map_err(|e| unit_err(&b_name, e)))?;
                    for &b in &group {
                        for (k, &i) in self.blocks[b].iter().enumerate() {
                            g[b][(k, s)] = out[i];
                        }
                    }
                }
            }
        }
        Ok(g)
    }

    /// IQN-ILS update: x̃ = x + W·α with α = argmin ‖V·α + r‖, V and W from this step's secant pairs
    /// (newest first) and those of past steps, filtered by modified Gram–Schmidt. The factorisation
    /// and the block's rows live in buffers kept from one iteration to the next.
    fn iqn_update(&mut self, r: &[f64], x_out: &[f64], cols_v: &[DVector<f64>], cols_w: &[DVector<f64>]) -> Option<Vec<f64>> {
        let n = r.len();
        let mut vs: Vec<&DVector<f64>> = cols_v.iter().collect();
        let mut ws: Vec<&DVector<f64>> = cols_w.iter().collect();
        for (v, w) in self.history.iter().flatten() {
            vs.push(v);
            ws.push(w);
        }
        if vs.is_empty() {
            return None;
        }
        let mut out = x_out.to_vec();
        let all: Vec<Vec<usize>> = if self.blocks.len() > 1 { Vec::new() } else { vec![(0..n).collect()] };
        let blocks = if self.blocks.len() > 1 { &self.blocks } else { &all };
        let IqnBuffers { rows, rc, alpha, qr, history_rows } = &mut self.iqn;
        if history_rows.is_empty() {
            history_rows.extend((0..n).map(|j| self.history.iter().flatten().any(|(v, _)| v[j] != 0.0)));
        }
        for block in blocks {
            // The least squares on the rows that are not zero in every column and in the residual (the
            // interface variables of absent wheelsets, say): the same solution, at a fraction of the cost.
            rows.clear();
            rows.extend(block.iter().copied().filter(|&j| r[j] != 0.0 || history_rows[j] || cols_v.iter().any(|v| v[j] != 0.0)));
            if rows.is_empty() {
                continue;
            }
            rc.clear();
            rc.extend(rows.iter().map(|&j| r[j]));
            let rows = &rows[..];
            qr.factor(vs.len(), rows.len(), self.opts.filter, |c, u| {
                let v = vs[c];
                for (uk, &j) in u.iter_mut().zip(rows) {
                    *uk = v[j];
                }
            });
            qr.solve_into(rc, alpha);
            let targets: &[usize] = if blocks.len() == 1 { &blocks[0] } else { block };
            for (i, &c) in qr.kept.iter().enumerate() {
                let w = ws[c];
                for &j in targets {
                    out[j] += w[j] * alpha[i];
                }
            }
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

/// Buffers of the IQN-ILS update, kept from one iteration to the next (the update factors every block
/// at every iteration).
#[derive(Debug, Default)]
struct IqnBuffers {
    /// The block's rows in the least squares.
    rows: Vec<usize>,
    /// The residual on those rows.
    rc: Vec<f64>,
    /// The least-squares coefficients.
    alpha: Vec<f64>,
    /// The factorisation of the block's secant columns.
    qr: FilteredQr,
    /// Per interface variable, whether a secant column of past steps is not zero there (empty when
    /// `Coupler::history` has changed since it was found).
    history_rows: Vec<bool>,
}

/// `I − G_b·J_b` of [`Coupler::newton_update`] for one block: `J_b = W_b·R⁻¹·Qᵀ·D_b` from the filtered
/// QR of the block's weighted input changes (`D_b` the weights); `None` without a kept pair.
fn block_newton_matrix(
    qr: &FilteredQr,
    pairs: &[&(DVector<f64>, DVector<f64>)],
    xb: &[usize],
    fb: &[usize],
    weight: &[f64],
    gb: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let (m, nb) = (qr.len(), xb.len());
    if m == 0 {
        return None;
    }
    // Y = R⁻¹·Qᵀ by back substitution, row by row (R[i][k] = `qr.r(i, k)` for k ≥ i).
    let mut y: Vec<DVector<f64>> = vec![DVector::zeros(nb); m];
    for i in (0..m).rev() {
        let mut row = DVector::from_column_slice(qr.q(i));
        for k in i + 1..m {
            row.axpy(-qr.r(i, k), &y[k].clone(), 1.0);
        }
        y[i] = row / qr.r(i, i);
    }
    // J_b (|f_b| × nb) = Σ_i w_i ⊗ (y_i ∘ D_b).
    let mut jb = DMatrix::<f64>::zeros(fb.len(), nb);
    for (i, &c) in qr.kept.iter().enumerate() {
        let w = &pairs[c].1;
        for (a, &j) in fb.iter().enumerate() {
            if w[j] != 0.0 {
                for (k, &xi) in xb.iter().enumerate() {
                    jb[(a, k)] += w[j] * y[i][k] * weight[xi];
                }
            }
        }
    }
    let mut a = -(gb * jb);
    for k in 0..nb {
        a[(k, k)] += 1.0;
    }
    Some(a)
}

/// The interface variables grouped by what precedes the first '.' of their names (INTERFACE.md's
/// `wheelset[k]`): the rail motion under one wheelset answers mostly to that wheelset's forces.
fn interface_blocks(names: &[String]) -> Vec<Vec<usize>> {
    // Variables of one wheelset together; anything else in one block of its own.
    group_by_key(names, |n| if n.starts_with("wheelset[") { n.split('.').next().unwrap_or("") } else { "" })
}

/// The dot product of two slices of equal length in the summation order of nalgebra's `dot` for
/// vectors of dynamic size (eight partial sums over the leading multiple of eight entries, combined in
/// pairs, then the remaining entries in turn): the same value as `DVector::dot`, bit for bit, without
/// the vectors.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    if let (Ok(a), Ok(b)) = (<&[f64; 12]>::try_from(a), <&[f64; 12]>::try_from(b)) {
        return dot12(a, b);
    }
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let split = n - n % 8;
    let mut acc = [0.0f64; 8];
    for (ca, cb) in a[..split].chunks_exact(8).zip(b[..split].chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += ca[k] * cb[k];
        }
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for k in split..n {
        res += a[k] * b[k];
    }
    res
}

/// [`dot`] of the wheelset blocks' 12 rows, written for the compiler to pair the products: the eight
/// partial sums of nalgebra's loop hold one product each here (its `0 + p` only changes the sign of a
/// zero, which the first addition to the `0` it starts the sum from removes again).
#[inline]
fn dot12(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let mut p = [0.0f64; 12];
    for k in 0..12 {
        p[k] = a[k] * b[k];
    }
    let mut res = 0.0;
    res += p[0] + p[4];
    res += p[1] + p[5];
    res += p[2] + p[6];
    res += p[3] + p[7];
    res += p[8];
    res += p[9];
    res += p[10];
    res += p[11];
    res
}

/// Modified Gram–Schmidt of secant columns with the filter (a column is dropped when its part
/// orthogonal to the kept ones is below `filter` times its norm). The storage is kept from one
/// factorisation to the next ([`FilteredQr::factor`]): the IQN-ILS update factors every block at every
/// iteration.
#[derive(Debug, Default)]
struct FilteredQr {
    /// Rows of the columns.
    dim: usize,
    /// Orthonormal columns, `dim` values each, one after the other.
    q: Vec<f64>,
    /// R by columns: column i in `rr[i·dim..][..=i]`.
    rr: Vec<f64>,
    /// Indices of the kept columns.
    kept: Vec<usize>,
    /// Scratch columns (the candidates being orthogonalised, [`BATCH`] of them).
    u: Vec<f64>,
    /// Their coefficients on the kept columns.
    coeffs: Vec<f64>,
}

/// Candidate columns [`FilteredQr`] orthogonalises together.
const BATCH: usize = 4;

/// `u ← u − (q·u)·q` in the operations of nalgebra's `dot` and `axpy` (see [`dot`]); returns `q·u`.
#[inline]
fn project_out(q: &[f64], u: &mut [f64]) -> f64 {
    let d = dot(q, u);
    let a = -d;
    for (uk, qk) in u.iter_mut().zip(q) {
        *uk += a * qk;
    }
    d
}

impl FilteredQr {
    fn new(vs: &[&DVector<f64>], filter: f64) -> Self {
        let mut qr = Self::default();
        let dim = vs.first().map_or(0, |v| v.len());
        qr.factor(vs.len(), dim, filter, |c, u| u.copy_from_slice(vs[c].as_slice()));
        qr
    }

    /// Factor the columns `0..count` of `dim` rows, column `c` written into its argument by
    /// `column(c, ·)` (only the columns looked at are asked for).
    fn factor(&mut self, count: usize, dim: usize, filter: f64, column: impl FnMut(usize, &mut [f64])) {
        self.dim = dim;
        self.kept.clear();
        self.q.resize(dim * dim, 0.0);
        self.rr.resize(dim * dim, 0.0);
        // The wheelset blocks' size (2 rails × 6 quantities, INTERFACE.md) with the size known to the
        // compiler; the same operations in the same order as for any other size.
        if dim == 12 {
            self.orthogonalise::<12>(count, filter, column);
        } else {
            self.orthogonalise::<0>(count, filter, column);
        }
    }

    /// The Gram–Schmidt loop of [`Self::factor`] for columns of `N` rows (`N` = 0: `self.dim`).
    ///
    /// The candidates are taken [`BATCH`] at a time: each is projected out of the columns kept before
    /// its batch alongside the others (independent chains of operations the processor overlaps), then,
    /// in turn, out of those its batch has added, and filtered. Every candidate meets the kept columns
    /// in their order with the same operations as one at a time, so the factors are those of the
    /// sequential loop, bit for bit; a batch's candidates after the factor is full are wasted work.
    fn orthogonalise<const N: usize>(&mut self, count: usize, filter: f64, mut column: impl FnMut(usize, &mut [f64])) {
        let dim = if N > 0 { N } else { self.dim };
        self.u.resize(BATCH * dim, 0.0);
        self.coeffs.resize(BATCH * dim, 0.0);
        let mut norm0 = [0.0; BATCH];
        let mut start = 0;
        // As many orthonormal columns as rows ends the loop: what any further column has orthogonal to
        // them is round-off, below the filter (the blocks have 12 rows, the columns of 16 steps are
        // several times more).
        while start < count && self.kept.len() < dim {
            let batch = BATCH.min(count - start);
            let before = self.kept.len();
            let (us, cs) = (&mut self.u[..batch * dim], &mut self.coeffs[..batch * dim]);
            for (b, u) in us.chunks_exact_mut(dim).enumerate() {
                column(start + b, u);
                norm0[b] = dot(u, u).sqrt();
            }
            for (i, qi) in self.q[..before * dim].chunks_exact(dim).enumerate() {
                for (u, coeffs) in us.chunks_exact_mut(dim).zip(cs.chunks_exact_mut(dim)) {
                    coeffs[i] = project_out(qi, u);
                }
            }
            for (b, (u, coeffs)) in us.chunks_exact_mut(dim).zip(cs.chunks_exact_mut(dim)).enumerate() {
                let m = self.kept.len();
                if m == dim {
                    break;
                }
                if norm0[b] == 0.0 || !norm0[b].is_finite() {
                    continue;
                }
                let (q, q_new) = self.q.split_at_mut(m * dim);
                for (i, qi) in q.chunks_exact(dim).enumerate().skip(before) {
                    coeffs[i] = project_out(qi, u);
                }
                let nu = dot(u, u).sqrt();
                if nu < filter * norm0[b] {
                    continue;
                }
                let r = &mut self.rr[m * dim..(m + 1) * dim];
                r[..m].copy_from_slice(&coeffs[..m]);
                r[m] = nu;
                for (qk, uk) in q_new[..dim].iter_mut().zip(u.iter()) {
                    *qk = uk / nu;
                }
                self.kept.push(start + b);
            }
            start += batch;
        }
    }

    /// Number of kept columns.
    fn len(&self) -> usize {
        self.kept.len()
    }

    /// Orthonormal column `i`.
    fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.dim..(i + 1) * self.dim]
    }

    /// Entry `i` of column `k` of R (`i ≤ k`).
    fn r(&self, i: usize, k: usize) -> f64 {
        self.rr[k * self.dim + i]
    }

    /// α minimising ‖V·α + r‖ over the kept columns: R·α = −Qᵀ·r by back substitution, into `alpha`.
    fn solve_into(&self, r: &[f64], alpha: &mut Vec<f64>) {
        let m = self.len();
        alpha.clear();
        alpha.extend((0..m).map(|i| -dot(self.q(i), r)));
        for i in (0..m).rev() {
            let mut s = alpha[i];
            for k in i + 1..m {
                s -= self.r(i, k) * alpha[k];
            }
            alpha[i] = s / self.r(i, i);
        }
    }

    /// [`Self::solve_into`] into a new vector.
    fn solve(&self, r: &[f64]) -> Vec<f64> {
        let mut alpha = Vec::new();
        self.solve_into(r, &mut alpha);
        alpha
    }
}

#[cfg(test)]
mod tests {
    //! Two oscillators coupled by a spring, split into two units and integrated by Newmark's average
    //! acceleration in each; the monolithic reference integrates the 2-DOF system with the same scheme.
    use super::*;

    /// Unit 1 ("train"): mass m1 on the spring kc to the structure's displacement (its input); it
    /// outputs the force on the structure, kc·(x1 − x2) at the end of the step.
    /// Unit 2 ("structure"): mass m2 on ground spring k2, loaded by that force; outputs x2.
    /// Both with Newmark γ = 1/2, β = 1/4; inputs interpolated linearly over the step.
    #[derive(Clone)]
    struct Osc {
        m: f64,
        k: f64,
        kc: f64,
        is_train: bool,
        s: [f64; 4], // u, v, a, input held at t
        input: f64,
        saved: [f64; 4],
        roll: bool,
        /// The last step's length (for the structure's derivative `du/df = 1/k_eff`).
        h_last: f64,
    }

    impl CouplingUnit for Osc {
        fn name(&self) -> &str {
            if self.is_train { "train" } else { "bridge" }
        }
        fn set_inputs(&mut self, v: &[f64]) -> Result<(), UnitError> {
            self.input = v[0];
            Ok(())
        }
        fn get_outputs(&mut self, out: &mut [f64]) -> Result<(), UnitError> {
            out[0] = if self.is_train { self.kc * (self.s[0] - self.s[3]) } else { self.s[0] };
            Ok(())
        }
        fn do_step(&mut self, _t: f64, h: f64) -> Result<(), UnitError> {
            let [u, v, a, _] = self.s;
            // Train: m1 a + kc (u − x2) = 0 → stiffness kc, load kc·x2(t+h).
            // Bridge: m2 a + k2 u = f(t+h).
            let (k, p) = if self.is_train { (self.kc, self.kc * self.input) } else { (self.k, self.input) };
            let keff = k + 4.0 * self.m / (h * h);
            let peff = p + self.m * (4.0 * u / (h * h) + 4.0 * v / h + a);
            let un = peff / keff;
            let an = 4.0 * (un - u) / (h * h) - 4.0 * v / h - a;
            let vn = v + 0.5 * h * (a + an);
            self.s = [un, vn, an, self.input];
            self.h_last = h;
            Ok(())
        }
        fn save(&mut self) -> Result<(), UnitError> {
            self.saved = self.s;
            Ok(())
        }
        fn restore(&mut self) -> Result<(), UnitError> {
            self.s = self.saved;
            Ok(())
        }
        fn can_roll_back(&self) -> bool {
            self.roll
        }
        fn provides_derivatives(&self) -> bool {
            !self.is_train
        }
        fn output_derivative(&mut self, inputs: &[usize], seed: &[f64], out: &mut [f64]) -> Result<(), UnitError> {
            assert!(!self.is_train && inputs == [0]);
            // u = p_eff / k_eff with p_eff = f + (terms of the start state): du/df = 1/k_eff.
            out[0] = seed[0] / (self.k + 4.0 * self.m / (self.h_last * self.h_last));
            Ok(())
        }
    }

    fn pair(roll: bool) -> (Osc, Osc) {
        // Train mass with initial displacement 0.01 m; structure at rest.
        let train = Osc { m: 1000.0, k: 0.0, kc: 2.0e6, is_train: true, s: [0.01, 0.0, -20.0, 0.0], input: 0.0, saved: [0.0; 4], roll, h_last: 0.0 };
        let bridge = Osc { m: 5000.0, k: 5.0e7, kc: 0.0, is_train: false, s: [0.0, 0.0, 4.0, 0.0], input: 0.0, saved: [0.0; 4], roll, h_last: 0.0 };
        (train, bridge)
    }

    /// The same 2-DOF system with Newmark average acceleration, solved monolithically.
    fn monolithic(h: f64, steps: usize) -> Vec<f64> {
        let m = [1000.0, 5000.0];
        let (kc, k2) = (2.0e6, 5.0e7);
        let kk = nalgebra::Matrix2::new(kc, -kc, -kc, kc + k2);
        let mm = nalgebra::Matrix2::new(m[0], 0.0, 0.0, m[1]);
        let mut u = nalgebra::Vector2::new(0.01, 0.0);
        let mut v = nalgebra::Vector2::zeros();
        let mut a = mm.try_inverse().unwrap() * (-kk * u);
        let keff = kk + mm * (4.0 / (h * h));
        let lu = keff.lu();
        let mut out = Vec::new();
        for _ in 0..steps {
            let peff = mm * (u * (4.0 / (h * h)) + v * (4.0 / h) + a);
            let un = lu.solve(&peff).unwrap();
            let an = (un - u) * (4.0 / (h * h)) - v * (4.0 / h) - a;
            v += (a + an) * (0.5 * h);
            u = un;
            a = an;
            out.push(u[1]);
        }
        out
    }

    fn run(alg: Algorithm, h: f64, steps: usize) -> (Vec<f64>, f64) {
        let (t, b) = pair(true);
        let opts = CouplingOptions { algorithm: alg, rel_tol: 1e-10, abs_tol: vec![1e-14], max_iterations: 200, ..Default::default() };
        let mut c = Coupler::new(t, b, 1, vec!["x2".into()], opts).unwrap();
        let mut xs = Vec::new();
        let mut iters = 0;
        for i in 0..steps {
            let rep = c.step(i as f64 * h, h).unwrap();
            iters += rep.iterations;
            xs.push(c.x()[0]);
        }
        (xs, iters as f64 / steps as f64)
    }

    #[test]
    fn implicit_coupling_reproduces_the_monolithic_solution() {
        let (h, steps) = (2e-4, 500);
        let reference = monolithic(h, steps);
        let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for alg in [Algorithm::IqnIls, Algorithm::IqnImvj, Algorithm::Newton, Algorithm::Aitken, Algorithm::Relaxation] {
            let (xs, it) = run(alg, h, steps);
            let err = xs.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-7 * peak, "{alg:?}: max error {err:e} vs peak {peak:e} (iterations/step {it})");
        }
    }

    #[test]
    fn iqn_ils_needs_fewer_iterations_than_constant_relaxation() {
        let (_, it_iqn) = run(Algorithm::IqnIls, 2e-4, 300);
        let (_, it_rel) = run(Algorithm::Relaxation, 2e-4, 300);
        assert!(it_iqn < it_rel, "IQN-ILS {it_iqn} vs relaxation {it_rel}");
        assert!(it_iqn <= 4.0, "IQN-ILS averaged {it_iqn} iterations per step");
        eprintln!("iterations per step: IQN-ILS {it_iqn:.2}, relaxation 0.5 {it_rel:.2}");
    }

    #[test]
    fn newton_with_the_structures_jacobian_needs_no_more_iterations_than_iqn_ils() {
        // The train's Jacobian here is constant: once one step has given its secant pair the Newton
        // model is exact and every step converges in two evaluations.
        let (_, it_newton) = run(Algorithm::Newton, 2e-4, 300);
        let (_, it_iqn) = run(Algorithm::IqnIls, 2e-4, 300);
        eprintln!("iterations per step: Newton {it_newton:.2}, IQN-ILS {it_iqn:.2}");
        assert!(it_newton <= it_iqn, "Newton {it_newton} vs IQN-ILS {it_iqn}");
        assert!(it_newton <= 2.1, "Newton averaged {it_newton} iterations per step");
    }

    #[test]
    fn newton_without_the_structures_derivatives_is_refused() {
        let (t, mut b) = pair(true);
        b.is_train = true; // a unit without derivatives
        let opts = CouplingOptions { algorithm: Algorithm::Newton, ..Default::default() };
        let e = Coupler::new(t, b, 1, vec!["x2".into()], opts).err().unwrap().to_string();
        assert!(e.contains("providesDirectionalDerivatives=false"), "{e}");
    }

    #[test]
    fn explicit_schemes_deviate_from_the_monolithic_solution() {
        // Gauss–Seidel without iteration lags the interface by one step: its error is of order h and
        // visibly larger than the implicit one (which the test above bounds by 1e-7 of the peak).
        let (h, steps) = (2e-4, 500);
        let reference = monolithic(h, steps);
        let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (xs, it) = run(Algorithm::GaussSeidel, h, steps);
        assert_eq!(it, 1.0);
        let err = xs.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err > 1e-4 * peak, "explicit error {err:e} suspiciously small");
    }

    #[test]
    fn interface_blocks_follow_the_wheelsets() {
        let names: Vec<String> = ["wheelset[1].left.uy", "wheelset[2].left.uy", "wheelset[1].right.uz", "deck.uz", "wheelset[10].left.rx", "other"].iter().map(|s| s.to_string()).collect();
        assert_eq!(interface_blocks(&names), vec![vec![0, 2], vec![1], vec![3, 5], vec![4]]);
    }

    #[test]
    fn implicit_without_rollback_is_refused() {
        let (t, b) = pair(false);
        let e = Coupler::new(t, b, 1, vec!["x2".into()], CouplingOptions::default()).err().unwrap().to_string();
        assert!(e.contains("canGetAndSetFMUState=false") && e.contains("train"), "{e}");
    }

    #[test]
    fn non_convergence_names_time_and_worst_variable() {
        let (t, b) = pair(true);
        let opts = CouplingOptions { algorithm: Algorithm::Relaxation, omega: 1.0, max_iterations: 3, rel_tol: 1e-14, abs_tol: vec![0.0], ..Default::default() };
        let mut c = Coupler::new(t, b, 1, vec!["wheelset[1].left.uy".into()], opts).unwrap();
        let e = c.step(0.0, 1e-3).unwrap_err().to_string();
        assert!(e.contains("t = 0 s") && e.contains("after 3 iterations") && e.contains("wheelset[1].left.uy"), "{e}");
    }
}
