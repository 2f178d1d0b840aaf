//! A monolithic run: the train and bridge units' own models, built in process from the same
//! parameters the units take (`--set`), advanced together by [`MonolithicSolver`], as a
//! [`CoupledSystem`] of the one driver ([`drive`]): the same input signals and the same recording
//! (names, CSV layout, summary) as a co-simulation.

use super::driver::{drive, CoupledSystem, DriveConfig, RunError, RunSummary, StepReport};
use super::record::Recorded;
use crate::fmi::{Causality, FmuModel, ModelDescription, Value, VarType};
use crate::fmus::bridge::BridgeModel as BridgeUnit;
use crate::fmus::train::TrainUnit;
use crate::interface::GroundAcceleration;
use crate::master::coupling::TimeSplit;
use crate::monolithic::{MonolithicOptions, MonolithicSolver};
use std::path::{Path, PathBuf};

/// Settings of a monolithic run.
#[derive(Clone)]
pub struct MonolithicConfig {
    /// The units' `resources/` folder (trains, bridges, contact tables, aerodynamic tables).
    pub resources: PathBuf,
    /// The solver.
    pub options: MonolithicOptions,
    /// The run: start values are parameters of either unit (as in a co-simulation); the input signals'
    /// columns are `ground.ay`, `ground.az`, `car[i].wind.u`, `span[j].wind.u`.
    pub run: DriveConfig,
}

/// Run the monolithic reference to `cfg.run.stop`, streaming results to `cfg.run.out`. On failure the
/// results up to the failure are on disk and the error comes with the summary so far.
pub fn run_monolithic(cfg: &MonolithicConfig) -> Result<RunSummary, (RunError, Option<RunSummary>)> {
    cfg.run.check_times().map_err(|e| (e, None))?;
    drive(&mut MonolithicSystem::new(&cfg.resources, cfg.options), &cfg.run)
}

fn var_type(v: &crate::fmi::Variable) -> VarType {
    v.start.as_ref().map_or(v.var_type, Value::var_type)
}

fn set_start(label: &str, md: &ModelDescription, unit: &mut dyn FmuModel, name: &str, value: &str) -> Result<bool, RunError> {
    let Some(v) = md.variables.iter().find(|v| v.name == name) else { return Ok(false) };
    if v.causality != Causality::Parameter {
        let kind = match v.causality {
            Causality::Input => "an input (inputs come from --input signals)",
            Causality::Output => "an output",
            _ => "not settable",
        };
        return Err(RunError::Setup(format!("--set {name}={value}: expected a parameter, but {label} variable {name} is {kind}")));
    }
    let bad = |what: &str| RunError::Setup(format!("--set {name}={value}: expected {what} for {label} variable {name} but got \"{value}\""));
    let val = match var_type(v) {
        VarType::Float64 => {
            let x: f64 = value.parse().map_err(|_| bad("a number"))?;
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) || !x.is_finite() {
                return Err(bad(&format!("a number in [{}, {}]", v.min.unwrap_or(f64::NEG_INFINITY), v.max.unwrap_or(f64::INFINITY))));
            }
            Value::Float64(x)
        }
        VarType::Int32 => Value::Int32(value.parse().map_err(|_| bad("an integer"))?),
        VarType::String => Value::String(value.to_string()),
        VarType::Boolean => Value::Boolean(value.parse().map_err(|_| bad("true or false"))?),
        other => return Err(RunError::Setup(format!("--set {name}: variables of type {other:?} cannot be set from the command line"))),
    };
    unit.set(v.vr, &val).map_err(|e| RunError::Setup(format!("--set {name}={value}: {label}: {e}")))?;
    Ok(true)
}

/// What an input signal column drives.
#[derive(Clone, Copy)]
enum Target {
    GroundY,
    GroundZ,
    Car(usize),
    Span(usize),
}

fn target_of(name: &str, cars: usize, spans: usize) -> Option<Target> {
    let index = |prefix: &str, n: usize| -> Option<usize> {
        let i: usize = name.strip_prefix(prefix)?.strip_suffix("].wind.u")?.parse().ok()?;
        (1..=n).contains(&i).then_some(i - 1)
    };
    match name {
        "ground.ay" => Some(Target::GroundY),
        "ground.az" => Some(Target::GroundZ),
        _ => index("car[", cars).map(Target::Car).or_else(|| index("span[", spans).map(Target::Span)),
    }
}

/// The train and bridge models in process, solved as one system.
pub struct MonolithicSystem {
    train: TrainUnit,
    bridge: BridgeUnit,
    mds: [ModelDescription; 2],
    options: MonolithicOptions,
    solver: Option<MonolithicSolver>,
    cars: usize,
    spans: usize,
    /// What each signal input drives.
    targets: Vec<Target>,
    /// The external loads at the end of the coming step: ground acceleration, wind on the cars and on
    /// the spans.
    ground: GroundAcceleration,
    car_wind: Vec<f64>,
    span_wind: Vec<f64>,
    watched: Vec<Recorded>,
}

fn built<T>(x: Option<T>, what: &str) -> Result<T, RunError> {
    x.ok_or_else(|| RunError::Setup(format!("{what} was not built")))
}

impl MonolithicSystem {
    /// The units built from the resources folder, not yet initialised.
    pub fn new(resources: &Path, options: MonolithicOptions) -> Self {
        let res = Some(resources);
        Self {
            train: TrainUnit::new(res),
            bridge: BridgeUnit::new(res),
            mds: [crate::fmus::train::description(), crate::fmus::bridge::description()],
            options,
            solver: None,
            cars: 0,
            spans: 0,
            targets: Vec::new(),
            ground: GroundAcceleration::default(),
            car_wind: Vec::new(),
            span_wind: Vec::new(),
            watched: Vec::new(),
        }
    }

    fn unit(&mut self, u: usize) -> &mut dyn FmuModel {
        if u == 0 {
            &mut self.train
        } else {
            &mut self.bridge
        }
    }
}

impl CoupledSystem for MonolithicSystem {
    fn float64(&self, unit: usize, name: &str) -> Option<u32> {
        self.mds[unit].variables.iter().find(|v| v.name == name && var_type(v) == VarType::Float64).map(|v| v.vr)
    }

    fn outputs(&self, unit: usize) -> Vec<(u32, String)> {
        self.mds[unit].variables.iter().filter(|v| v.causality == Causality::Output && var_type(v) == VarType::Float64).map(|v| (v.vr, v.name.clone())).collect()
    }

    fn settable(&self) -> &'static str {
        "parameter"
    }

    fn set_start(&mut self, unit: usize, name: &str, value: &str) -> Result<bool, RunError> {
        let model: &mut dyn FmuModel = if unit == 0 { &mut self.train } else { &mut self.bridge };
        set_start(["train", "bridge"][unit], &self.mds[unit], model, name, value)
    }

    fn initialize(&mut self, start: f64) -> Result<(), RunError> {
        self.train.initialize(start).map_err(|e| RunError::Setup(format!("train: {e}")))?;
        self.bridge.initialize(start).map_err(|e| RunError::Setup(format!("bridge: {e}")))?;
        self.cars = built(self.train.model_mut(), "train: the model")?.car_count();
        self.spans = built(self.bridge.structure_mut(), "bridge: the structure")?.span_count();
        self.car_wind = vec![0.0; self.cars];
        self.span_wind = vec![0.0; self.spans];
        Ok(())
    }

    fn input(&mut self, name: &str) -> Result<usize, String> {
        let (cars, spans) = (self.cars, self.spans);
        let t = target_of(name, cars, spans).ok_or_else(|| format!("expected ground.ay, ground.az, car[1..{cars}].wind.u or span[1..{spans}].wind.u"))?;
        self.targets.push(t);
        Ok(self.targets.len() - 1)
    }

    fn set_input(&mut self, id: usize, value: f64) -> Result<(), RunError> {
        match self.targets[id] {
            Target::GroundY => self.ground.ay = value,
            Target::GroundZ => self.ground.az = value,
            Target::Car(i) => self.car_wind[i] = value,
            Target::Span(j) => self.span_wind[j] = value,
        }
        Ok(())
    }

    fn start(&mut self) -> Result<(), RunError> {
        if self.ground != GroundAcceleration::default() || self.car_wind.iter().chain(&self.span_wind).any(|&v| v != 0.0) {
            return Err(RunError::Setup(
                "the input signals must start from zero at the start (the train starts in static equilibrium on resting rails); shift or ramp them in".into(),
            ));
        }
        let t = built(self.train.model_mut(), "train: the model")?;
        let s = built(self.bridge.structure_mut(), "bridge: the structure")?;
        self.solver = Some(MonolithicSolver::new(t, s, self.options)?);
        Ok(())
    }

    fn watch(&mut self, vars: &[Recorded]) {
        self.watched = vars.to_vec();
    }

    fn read_outputs(&mut self, out: &mut [f64]) -> Result<(), RunError> {
        for j in 0..self.watched.len() {
            let (u, vr) = (self.watched[j].0, self.watched[j].1);
            out[j] = match self.unit(u).get(vr) {
                Ok(Value::Float64(x)) => x,
                Ok(other) => return Err(RunError::Setup(format!("{}: expected a Float64 but got {other}", self.watched[j].2))),
                Err(e) => return Err(RunError::Setup(format!("{}: {e}", self.watched[j].2))),
            };
        }
        Ok(())
    }

    fn step(&mut self, _t: f64, h: f64) -> Result<StepReport, RunError> {
        let solver = built(self.solver.as_mut(), "the monolithic solver")?;
        solver.set_external(self.ground, &self.car_wind);
        let tm = built(self.train.model_mut(), "train: the model")?;
        let s = built(self.bridge.structure_mut(), "bridge: the structure")?;
        s.set_wind(&self.span_wind);
        let rep = solver.step(tm, s, h)?;
        Ok(StepReport { iterations: rep.iterations, converged: rep.converged, residual: rep.residual, retries: 0 })
    }

    fn time_split(&self, _total: f64) -> TimeSplit {
        self.solver.as_ref().map_or_else(TimeSplit::default, |s| TimeSplit { first: s.times.train, second: s.times.structure, master: s.times.solver, ..TimeSplit::default() })
    }

    fn jacobians(&self) -> usize {
        self.solver.as_ref().map_or(0, |s| s.jacobians)
    }
}
