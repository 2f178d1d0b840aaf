//! The one driver of a coupled run: start values, input signals, the time loop, recording, progress
//! and the summary, over any [`CoupledSystem`] (the co-simulation of two units in [`super::cosim`],
//! the monolithic solve in [`super::monolithic`], or a caller's own).
//!
//! The sequence is fixed, so that every system sees the same calls in the same order:
//! start values ([`CoupledSystem::set_start`]) → [`CoupledSystem::initialize`] → the input-signal
//! columns resolved ([`CoupledSystem::input`]) and set to their values at t = 0 →
//! [`CoupledSystem::start`] → the recorded variables chosen ([`CoupledSystem::watch`]) and the first row
//! written at t = 0 → per step: inputs at `t + h`, [`CoupledSystem::step`], the row when due →
//! [`CoupledSystem::finish`].
//!
//! The start time is 0, or `−run_in` ([`DriveConfig::run_in`]): the system then starts that much earlier
//! (the train that much further back) and runs in to t = 0 unrecorded, so that what is recorded starts
//! from the running state rather than from a static one.
//!
//! A train unit with the derailment outputs (`derailed`, `derailment.*`, see `fmus::train`) is read
//! after every step; the step at whose end it reports a derailment is the run's last: its row is
//! written (whatever the recording interval), the run ends as a finished run and its summary says
//! which wheel derailed, when and how ([`RunSummary::derailment`]).

use super::record::{self, Extreme, Recorded, Recorder};
use super::signal::Signal;
use crate::master::coupling::{CouplingError, TimeSplit};
use crate::master::loader::LoadError;
use crate::fmus::train::DERAILMENT_OUTPUTS;
use crate::monolithic::MonolithicError;
use crate::safety::derailment::Derailment;
use std::path::PathBuf;
use std::sync::Arc;

pub use crate::master::coupling::StepReport;

/// Errors of setting up or running a coupled simulation.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Loading or calling a unit failed.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The coupling of a co-simulation failed.
    #[error(transparent)]
    Coupling(#[from] CouplingError),
    /// The monolithic solve failed.
    #[error(transparent)]
    Solve(#[from] MonolithicError),
    /// A problem with the user's settings or files.
    #[error("{0}")]
    Setup(String),
    /// Writing results failed.
    #[error("{path}: cannot write results: {source}")]
    Io {
        /// The output file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// Largest run-in, in steps (10⁷: about 3 h of simulated time at 1 ms).
pub const MAX_RUN_IN_STEPS: usize = 10_000_000;

/// Called after every step with (t, stop, the step's report), e.g. for a progress bar.
pub type Progress = Arc<dyn Fn(f64, f64, &StepReport) + Send + Sync>;

/// What a coupled system offers the driver. Units are numbered 0 (the train) and 1 (the structure);
/// value references are those of the unit's own variables.
pub trait CoupledSystem {
    /// The units' labels, which start the recorded column names.
    fn labels(&self) -> [&str; 2] {
        ["train", "bridge"]
    }
    /// Value reference of the Float64 variable `name` of unit `unit`.
    fn float64(&self, unit: usize, name: &str) -> Option<u32>;
    /// Every Float64 output of unit `unit` as (value reference, name), in declaration order.
    fn outputs(&self, unit: usize) -> Vec<(u32, String)>;
    /// What a start value may set, for messages: "variable" or "parameter".
    fn settable(&self) -> &'static str;
    /// Set the start value `name = value` on unit `unit`; `Ok(false)` when the unit has no such name.
    fn set_start(&mut self, unit: usize, name: &str, value: &str) -> Result<bool, RunError>;
    /// Called once after the start values, before the input signals are resolved, with the start
    /// time ([`DriveConfig::start_time`], s: 0 or negative).
    fn initialize(&mut self, start: f64) -> Result<(), RunError>;
    /// The input an input-signal column named `name` drives, as a handle for [`Self::set_input`]; or
    /// what names are expected.
    fn input(&mut self, name: &str) -> Result<usize, String>;
    /// Set input `id` to `value`: at t = 0 its start value, then before each step its value at the end
    /// of the step.
    fn set_input(&mut self, id: usize, value: f64) -> Result<(), RunError>;
    /// Called once with the inputs at t = 0 set: make the system ready to step.
    fn start(&mut self) -> Result<(), RunError>;
    /// The recorded variables: [`Self::read_outputs`] gives their values in this order.
    fn watch(&mut self, vars: &[Recorded]);
    /// The values of the watched variables now.
    fn read_outputs(&mut self, out: &mut [f64]) -> Result<(), RunError>;
    /// Advance from `t` by `h`.
    fn step(&mut self, t: f64, h: f64) -> Result<StepReport, RunError>;
    /// Wall time spent so far in the train, the structure and the coupling or solver, given the whole
    /// run's wall time `total` (s).
    fn time_split(&self, total: f64) -> TimeSplit;
    /// Jacobians built so far (a monolithic solve; 0 for a co-simulation).
    fn jacobians(&self) -> usize {
        0
    }
    /// Inputs neither connected nor driven by a signal (`unit.name`), kept at their start values.
    fn unconnected(&self) -> Vec<String> {
        Vec::new()
    }
    /// Called after the last step of a successful run.
    fn finish(&mut self) {}
}

/// Settings of a driven run, whatever the system.
#[derive(Clone)]
pub struct DriveConfig {
    /// Start values `name = value`, set on every unit that declares the name.
    pub set: Vec<(String, String)>,
    /// Input signals (CSV, header `time,<input names>`).
    pub inputs: Vec<PathBuf>,
    /// Time step, s.
    pub step: f64,
    /// Stop time, s.
    pub stop: f64,
    /// Run-in, s (0: none): the system starts at t = −run_in (rounded up to whole steps), with the train
    /// `speed · run_in` further back, and the results are recorded from t = 0. A train started in static
    /// equilibrium on a track that moves under it is not in its running state; started on the rigid
    /// approach and run in, it is (see `Scenario::run_in`).
    pub run_in: f64,
    /// Recorded variables (`unit.name` or a plain name); every output of both units when empty.
    pub record: Vec<String>,
    /// Recording interval, s (every step when 0).
    pub output_interval: f64,
    /// Results file.
    pub out: PathBuf,
    /// Progress callback.
    pub progress: Option<Progress>,
}

impl DriveConfig {
    /// Refuse a step or stop time that is not positive and finite, or a run-in that is not finite and
    /// at least 0 or is longer than [`MAX_RUN_IN_STEPS`] steps.
    pub fn check_times(&self) -> Result<(), RunError> {
        if !(self.step > 0.0 && self.step.is_finite()) || !(self.stop > 0.0 && self.stop.is_finite()) {
            return Err(RunError::Setup(format!("expected a positive step and stop time but got step = {} s, stop = {} s", self.step, self.stop)));
        }
        if !(self.run_in >= 0.0 && self.run_in.is_finite()) || self.run_in / self.step > MAX_RUN_IN_STEPS as f64 {
            return Err(RunError::Setup(format!(
                "expected a run-in of 0 to {MAX_RUN_IN_STEPS} steps ({} s at a step of {} s) but got {} s",
                MAX_RUN_IN_STEPS as f64 * self.step,
                self.step,
                self.run_in
            )));
        }
        Ok(())
    }

    /// Steps of the run-in: `run_in` rounded up to whole steps (a tolerance of 1e-9 step).
    pub fn run_in_steps(&self) -> usize {
        (self.run_in / self.step - 1e-9).ceil().max(0.0) as usize
    }

    /// Start time, s: 0, or minus the run-in in whole steps.
    pub fn start_time(&self) -> f64 {
        match self.run_in_steps() {
            0 => 0.0,
            n => -(n as f64) * self.step,
        }
    }
}

/// What a run reports at its end (or, after a failure, up to it).
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Steps made.
    pub steps: usize,
    /// Mean iterations per step (coupling iterations or Newton iterations).
    pub mean_iterations: f64,
    /// Largest iterations in a step.
    pub max_iterations: usize,
    /// Steps that did not converge (continued with a warning), the run-in's included.
    pub unconverged: usize,
    /// Start times of those steps, s.
    pub unconverged_times: Vec<f64>,
    /// Largest Nadal, Prud'homme and unloading factor over the recorded wheels, wheelsets and bogies,
    /// with the variable and the time (kinds without a recorded output are left out).
    pub extremes: Vec<Extreme>,
    /// Wall time: train, structure, coupling or solver (s).
    pub wall: TimeSplit,
    /// Wall time of the whole time loop, s.
    pub total_wall: f64,
    /// Jacobians built (a monolithic solve; 0 for a co-simulation).
    pub jacobians: usize,
    /// Inputs left unconnected (`unit.name`).
    pub unconnected: Vec<String>,
    /// Simulated time reached, s.
    pub end_time: f64,
    /// Steps of the run-in before t = 0 (not recorded, nor counted in `steps` and the iterations).
    pub run_in_steps: usize,
    /// The first derailment, which ended the run (None: no wheel derailed, or the train unit has no
    /// derailment outputs).
    pub derailment: Option<Derailment>,
}

/// The counters of the time loop.
struct Tally {
    run_in_steps: usize,
    steps: usize,
    sum_it: usize,
    max_it: usize,
    unconverged_times: Vec<f64>,
    t: f64,
    wall: std::time::Instant,
    derailment: Option<Derailment>,
}

impl Tally {
    fn summary(&self, system: &dyn CoupledSystem, recorder: &Recorder) -> RunSummary {
        let total_wall = self.wall.elapsed().as_secs_f64();
        RunSummary {
            steps: self.steps,
            mean_iterations: if self.steps > 0 { self.sum_it as f64 / self.steps as f64 } else { 0.0 },
            max_iterations: self.max_it,
            unconverged: self.unconverged_times.len(),
            unconverged_times: self.unconverged_times.clone(),
            extremes: recorder.extremes(),
            wall: system.time_split(total_wall),
            total_wall,
            jacobians: system.jacobians(),
            unconnected: system.unconnected(),
            end_time: self.t,
            run_in_steps: self.run_in_steps,
            derailment: self.derailment,
        }
    }
}

/// Input-signal columns with the system input each one drives.
struct Inputs(Vec<(Signal, Vec<usize>)>);

impl Inputs {
    fn resolve(system: &mut dyn CoupledSystem, files: &[PathBuf]) -> Result<Self, RunError> {
        let mut signals = Vec::new();
        for p in files {
            let s = Signal::read(p)?;
            let ids = s.columns.iter().map(|(name, _)| system.input(name).map_err(|m| RunError::Setup(format!("{}: column {name}: {m}", s.file)))).collect::<Result<_, _>>()?;
            signals.push((s, ids));
        }
        Ok(Self(signals))
    }

    /// The signal columns that are not zero at the start time `t0`, as `file: column = value`, if any.
    fn nonzero_at_start(&self, t0: f64) -> Option<String> {
        let list: Vec<String> = self
            .0
            .iter()
            .flat_map(|(s, _)| (0..s.columns.len()).filter(move |&c| s.value(c, t0) != 0.0).map(move |c| format!("{}: {} = {} at t = {t0} s", s.file, s.columns[c].0, s.value(c, t0))))
            .collect();
        (!list.is_empty()).then(|| list.join(", "))
    }

    fn apply(&self, system: &mut dyn CoupledSystem, t: f64) -> Result<(), RunError> {
        for (s, ids) in &self.0 {
            for (c, &id) in ids.iter().enumerate() {
                system.set_input(id, s.value(c, t))?;
            }
        }
        Ok(())
    }
}

/// Start values, each set on every unit that declares its name.
fn set_starts(system: &mut dyn CoupledSystem, set: &[(String, String)]) -> Result<(), RunError> {
    for (name, value) in set {
        let mut any = false;
        for u in 0..2 {
            any |= system.set_start(u, name, value)?;
        }
        if !any {
            return Err(RunError::Setup(format!("--set {name}={value}: neither unit has a {} named {name}", system.settable())));
        }
    }
    Ok(())
}

/// Everything before the first step: start values, signals, the system started, the recorder.
fn prepare(system: &mut dyn CoupledSystem, cfg: &DriveConfig) -> Result<(Inputs, Recorder, Vec<f64>, Option<Probe>), RunError> {
    cfg.check_times()?;
    set_starts(system, &cfg.set)?;
    let t0 = cfg.start_time();
    system.initialize(t0)?;
    let inputs = Inputs::resolve(system, &cfg.inputs)?;
    inputs.apply(system, t0)?;
    // A start refused over the inputs names the signals that are not zero at the start, with their files.
    system.start().map_err(|e| match e {
        RunError::Setup(m) => match inputs.nonzero_at_start(t0) {
            Some(list) => RunError::Setup(format!("{m} (not zero at the start: {list})")),
            None => RunError::Setup(m),
        },
        e => e,
    })?;
    let labels = system.labels();
    let rec = record::resolve(&cfg.record, labels, |u, n| system.float64(u, n), |u| system.outputs(u)).map_err(RunError::Setup)?;
    let (rec, probe) = with_derailment(system, rec);
    let recorder = Recorder::create(&cfg.out, &rec).map_err(|source| RunError::Io { path: cfg.out.display().to_string(), source })?;
    system.watch(&rec);
    Ok((inputs, recorder, vec![0.0; rec.len()], probe))
}

/// The columns of the train's derailment outputs ([`DERAILMENT_OUTPUTS`]) among the recorded ones.
type Probe = [usize; 7];

/// The recorded variables with the train's derailment outputs added (at the end) when it has them
/// and they are not recorded already, and their columns; `None` for a train without them.
fn with_derailment(system: &dyn CoupledSystem, mut rec: Vec<Recorded>) -> (Vec<Recorded>, Option<Probe>) {
    let label = system.labels()[0].to_string();
    let mut cols = [0; 7];
    for (i, name) in DERAILMENT_OUTPUTS.iter().enumerate() {
        let Some(vr) = system.float64(0, name) else { return (rec, None) };
        cols[i] = match rec.iter().position(|r| r.0 == 0 && r.1 == vr) {
            Some(j) => j,
            None => {
                rec.push((0, vr, record::column(&label, name)));
                rec.len() - 1
            }
        };
    }
    (rec, Some(cols))
}

/// The derailment the train reports in `row`, if it reports one.
fn derailment_in(row: &[f64], cols: &Probe) -> Result<Option<Derailment>, RunError> {
    if !(row[cols[0]] > 0.5) {
        return Ok(None);
    }
    let mut v = [0.0; 7];
    for (x, &c) in v.iter_mut().zip(&cols[1..]) {
        *x = row[c];
    }
    // The flange-contact flag is not an output: unknown.
    v[6] = -1.0;
    Derailment::from_values(&v, usize::MAX).map(Some).map_err(|e| RunError::Setup(format!("the train reports derailed = {} but its {e}", row[cols[0]])))
}

fn write_row(system: &mut dyn CoupledSystem, recorder: &mut Recorder, row: &mut [f64], t: f64) -> Result<(), RunError> {
    system.read_outputs(row)?;
    write_read_row(recorder, row, t)
}

fn write_read_row(recorder: &mut Recorder, row: &[f64], t: f64) -> Result<(), RunError> {
    recorder.write_row(t, row).map_err(|source| RunError::Io { path: recorder.path().to_string(), source })
}

/// Run `system` to `cfg.stop`, streaming results to `cfg.out`. On failure the results up to the failure
/// are on disk and the error comes with the summary so far (none when the run failed before its first
/// step).
pub fn drive(system: &mut dyn CoupledSystem, cfg: &DriveConfig) -> Result<RunSummary, (RunError, Option<RunSummary>)> {
    let (inputs, mut recorder, mut row, probe) = prepare(system, cfg).map_err(|e| (e, None))?;
    let wall = std::time::Instant::now();
    // The run-in: whole steps from the start time to t = 0, unrecorded.
    let n_in = cfg.run_in_steps();
    let mut unconverged_times = Vec::new();
    for i in 0..n_in {
        let t = (i as f64 - n_in as f64) * cfg.step;
        let rep = inputs.apply(system, t + cfg.step).and_then(|()| system.step(t, cfg.step)).map_err(|e| match e {
            RunError::Setup(m) => (RunError::Setup(format!("run-in, step at t = {t} s: {m}")), None),
            e => (e, None),
        })?;
        if !rep.converged {
            unconverged_times.push(t);
        }
        if let Some(p) = &cfg.progress {
            p(t + cfg.step, cfg.stop, &rep);
        }
    }
    let mut tally = Tally { run_in_steps: n_in, steps: 0, sum_it: 0, max_it: 0, unconverged_times, t: 0.0, wall, derailment: None };
    write_row(system, &mut recorder, &mut row, 0.0).map_err(|e| (e, None))?;
    let n_steps = (cfg.stop / cfg.step - 1e-9).ceil() as usize;
    let mut next_out = cfg.output_interval;
    for i in 0..n_steps {
        let last = i + 1 == n_steps;
        let h = if last { cfg.stop - tally.t } else { cfg.step };
        let rep = match inputs.apply(system, tally.t + h).and_then(|()| system.step(tally.t, h)) {
            Ok(r) => r,
            Err(e) => {
                recorder.flush();
                return Err((e, Some(tally.summary(system, &recorder))));
            }
        };
        tally.t = if last { cfg.stop } else { (i + 1) as f64 * cfg.step };
        tally.steps += 1;
        tally.sum_it += rep.iterations;
        tally.max_it = tally.max_it.max(rep.iterations);
        if !rep.converged {
            tally.unconverged_times.push(tally.t - h);
        }
        if let Some(p) = &cfg.progress {
            p(tally.t, cfg.stop, &rep);
        }
        // With derailment outputs the outputs are read after every step: a derailment ends the run
        // with its row written.
        let derailed = match &probe {
            Some(cols) => match system.read_outputs(&mut row).and_then(|()| derailment_in(&row, cols)) {
                Ok(d) => d,
                Err(e) => return Err((e, Some(tally.summary(system, &recorder)))),
            },
            None => None,
        };
        if cfg.output_interval <= 0.0 || tally.t >= next_out - 1e-9 * cfg.step || last || derailed.is_some() {
            let written = if probe.is_some() { write_read_row(&mut recorder, &row, tally.t) } else { write_row(system, &mut recorder, &mut row, tally.t) };
            if let Err(e) = written {
                return Err((e, Some(tally.summary(system, &recorder))));
            }
            while next_out <= tally.t + 1e-9 * cfg.step && cfg.output_interval > 0.0 {
                next_out += cfg.output_interval;
            }
        }
        if derailed.is_some() {
            tally.derailment = derailed;
            break;
        }
    }
    system.finish();
    Ok(tally.summary(system, &recorder))
}
