//! A co-simulation of two FMUs as a [`CoupledSystem`]: the units loaded and connected by the master
//! (`crate::master::system`), coupled by its algorithms ([`Coupler`]), driven by [`drive`].

use super::driver::{drive, CoupledSystem, DriveConfig, Progress, RunError, RunSummary, StepReport};
use super::record::Recorded;
use crate::master::coupling::{Coupler, CouplingOptions, CouplingUnit, TimeSplit, UnitError};
use crate::master::initialize::{static_start, StaticStartError};
use crate::master::loader::LogSink;
use crate::master::system::{connect, connections_by_name, read_connections, Connection, FmuUnit, SetupError};
use std::path::{Path, PathBuf};

impl From<SetupError> for RunError {
    fn from(e: SetupError) -> Self {
        match e {
            SetupError::Load(e) => RunError::Load(e),
            SetupError::Invalid(m) => RunError::Setup(m),
        }
    }
}

/// Settings of a co-simulation: the units, their connections and coupling, and the run's own settings
/// (the fields of [`DriveConfig`]).
#[derive(Clone)]
pub struct RunConfig {
    /// The train unit.
    pub train: PathBuf,
    /// The structure unit.
    pub bridge: PathBuf,
    /// [`DriveConfig::set`].
    pub set: Vec<(String, String)>,
    /// [`DriveConfig::inputs`].
    pub inputs: Vec<PathBuf>,
    /// Explicit connection file (TOML with `[[connection]] from/to`); by identical names when absent.
    pub connections: Option<PathBuf>,
    /// The coupling.
    pub coupling: CouplingOptions,
    /// [`DriveConfig::step`] (the communication step).
    pub step: f64,
    /// [`DriveConfig::stop`].
    pub stop: f64,
    /// [`DriveConfig::run_in`].
    pub run_in: f64,
    /// [`DriveConfig::record`].
    pub record: Vec<String>,
    /// [`DriveConfig::output_interval`].
    pub output_interval: f64,
    /// [`DriveConfig::out`].
    pub out: PathBuf,
    /// Where unit log messages go.
    pub log: LogSink,
    /// [`DriveConfig::progress`].
    pub progress: Option<Progress>,
}

impl RunConfig {
    /// The run's own settings.
    pub fn drive_config(&self) -> DriveConfig {
        DriveConfig {
            set: self.set.clone(),
            inputs: self.inputs.clone(),
            step: self.step,
            stop: self.stop,
            run_in: self.run_in,
            record: self.record.clone(),
            output_interval: self.output_interval,
            out: self.out.clone(),
            progress: self.progress.clone(),
        }
    }
}

/// Run a co-simulation to `cfg.stop`, streaming results to `cfg.out`. On failure the results up to the
/// failure are on disk and the error is returned with the summary so far.
pub fn run(cfg: &RunConfig) -> Result<RunSummary, (RunError, Option<RunSummary>)> {
    let drive_cfg = cfg.drive_config();
    drive_cfg.check_times().map_err(|e| (e, None))?;
    let mut system = CoSimulation::new(&cfg.train, &cfg.bridge, cfg.connections.as_deref(), cfg.coupling.clone(), &cfg.log, drive_cfg.start_time(), cfg.stop).map_err(|e| (e, None))?;
    drive(&mut system, &drive_cfg)
}

/// The units before and after the coupling takes them over.
enum Stage {
    Setup([FmuUnit; 2]),
    Coupled(Box<Coupler<FmuUnit, FmuUnit>>),
    Taken,
}

/// Two FMUs coupled by the master: the train (unit 0) and the structure (unit 1).
pub struct CoSimulation {
    stage: Stage,
    coupling: CouplingOptions,
    /// Train→bridge connections, and the names of the bridge→train ones.
    n_f: usize,
    names_x: Vec<String>,
    connections: Vec<Connection>,
    /// Per signal input: the (unit, value reference) it sets, and its name.
    signal_inputs: Vec<(Vec<(usize, u32)>, String)>,
    /// The watched variables grouped by unit (value references, columns), read with one call per unit.
    groups: [(Vec<u32>, Vec<usize>); 2],
    buf: Vec<f64>,
}

impl CoSimulation {
    /// Load both units, connect them (from `connections`, or by identical names) and enter their
    /// initialization for a run from `start` to `stop`.
    pub fn new(train: &Path, bridge: &Path, connections: Option<&Path>, coupling: CouplingOptions, log: &LogSink, start: f64, stop: f64) -> Result<Self, RunError> {
        // The two archives are unpacked and loaded side by side (one unit's load does not touch the other's).
        let (train, bridge) = std::thread::scope(|s| {
            let bridge = s.spawn(|| FmuUnit::load("bridge", bridge, log));
            let train = FmuUnit::load("train", train, log);
            (train, bridge.join())
        });
        let bridge = bridge.map_err(|_| RunError::Setup("loading the bridge unit panicked".into()))?;
        let mut units = [train?, bridge?];
        let conns = match connections {
            Some(p) => read_connections(p, ["train", "bridge"])?,
            None => connections_by_name(&units),
        };
        let (n_f, names_x) = connect(&mut units, &conns)?;
        for u in units.iter_mut() {
            u.instance.enter_initialization(start, Some(stop), None)?;
        }
        Ok(Self { stage: Stage::Setup(units), coupling, n_f, names_x, connections: conns, signal_inputs: Vec::new(), groups: Default::default(), buf: Vec::new() })
    }

    /// The units; none after a failed start (the coupling took them and failed).
    fn units(&self) -> Option<[&FmuUnit; 2]> {
        match &self.stage {
            Stage::Setup([a, b]) => Some([a, b]),
            Stage::Coupled(c) => Some([&c.first, &c.second]),
            Stage::Taken => None,
        }
    }

    fn unit_mut(&mut self, u: usize) -> Result<&mut FmuUnit, RunError> {
        Ok(match &mut self.stage {
            Stage::Setup(units) => &mut units[u],
            Stage::Coupled(c) => {
                if u == 0 {
                    &mut c.first
                } else {
                    &mut c.second
                }
            }
            Stage::Taken => return Err(RunError::Setup("the co-simulation's units were lost in a failed start".into())),
        })
    }

    fn coupler(&mut self) -> Result<&mut Coupler<FmuUnit, FmuUnit>, RunError> {
        match &mut self.stage {
            Stage::Coupled(c) => Ok(c),
            _ => Err(RunError::Setup("the co-simulation was stepped before it was started".into())),
        }
    }
}

impl CoupledSystem for CoSimulation {
    fn float64(&self, unit: usize, name: &str) -> Option<u32> {
        self.units()?[unit].float64(name)
    }

    fn outputs(&self, unit: usize) -> Vec<(u32, String)> {
        self.units().map_or_else(Vec::new, |u| u[unit].outputs())
    }

    fn settable(&self) -> &'static str {
        "variable"
    }

    fn set_start(&mut self, unit: usize, name: &str, value: &str) -> Result<bool, RunError> {
        Ok(self.unit_mut(unit)?.set_start(name, value)?)
    }

    fn initialize(&mut self, _start: f64) -> Result<(), RunError> {
        // The units entered their initialization at the start time in `new`.
        Ok(())
    }

    fn input(&mut self, name: &str) -> Result<usize, String> {
        let units = self.units().ok_or("the co-simulation's units were lost in a failed start")?;
        let targets: Vec<(usize, u32)> = (0..2).filter_map(|u| units[u].float64_input(name).map(|vr| (u, vr))).collect();
        if targets.is_empty() {
            return Err("neither unit has a Float64 input of that name".into());
        }
        self.signal_inputs.push((targets, name.to_string()));
        Ok(self.signal_inputs.len() - 1)
    }

    fn set_input(&mut self, id: usize, value: f64) -> Result<(), RunError> {
        for k in 0..self.signal_inputs[id].0.len() {
            let (u, vr) = self.signal_inputs[id].0[k];
            self.unit_mut(u)?.instance.set_f64(&[vr], &[value])?;
        }
        Ok(())
    }

    fn start(&mut self) -> Result<(), RunError> {
        let Stage::Setup([mut train, mut bridge]) = std::mem::replace(&mut self.stage, Stage::Taken) else {
            return Err(RunError::Setup("the co-simulation was started twice".into()));
        };
        // The coupled static start: the train standing on the flexible track (see `master::initialize`).
        // Each unit builds its model on its first output read (the train its cars, contact tables and
        // track; the bridge its FE model and factors): those reads run side by side, and the static
        // start then finds both built. An error is the one the static start's first iteration gives.
        let (mut f, mut x) = (vec![0.0; self.n_f], vec![0.0; self.names_x.len()]);
        let (built_train, built_bridge) = std::thread::scope(|s| {
            let b = s.spawn(|| bridge.get_outputs(&mut x));
            (train.get_outputs(&mut f), b.join())
        });
        let first = |unit: &str, cause: UnitError| RunError::Setup(StaticStartError::Unit { unit: unit.into(), iteration: 1, cause }.to_string());
        built_train.map_err(|e| first(train.name(), e))?;
        built_bridge.map_err(|_| RunError::Setup("building the bridge unit's model panicked".into()))?.map_err(|e| first(bridge.name(), e))?;
        static_start(&mut train, &mut bridge, self.n_f, &self.names_x, &self.coupling).map_err(|e| RunError::Setup(e.to_string()))?;
        for u in [&mut train, &mut bridge] {
            u.instance.exit_initialization()?;
        }
        let names_f: Vec<String> = self.connections.iter().filter(|c| c.from.0 == 0).map(|c| c.to.1.clone()).collect();
        let c = Coupler::new(train, bridge, self.n_f, self.names_x.clone(), self.coupling.clone())?.with_force_names(&names_f);
        self.stage = Stage::Coupled(Box::new(c));
        Ok(())
    }

    fn watch(&mut self, vars: &[Recorded]) {
        self.groups = [0, 1].map(|u| {
            let cols: Vec<usize> = (0..vars.len()).filter(|&j| vars[j].0 == u).collect();
            (cols.iter().map(|&j| vars[j].1).collect(), cols)
        });
        self.buf = vec![0.0; vars.len()];
    }

    fn read_outputs(&mut self, out: &mut [f64]) -> Result<(), RunError> {
        let (groups, mut buf) = (std::mem::take(&mut self.groups), std::mem::take(&mut self.buf));
        let mut res = Ok(());
        for (u, (vrs, cols)) in groups.iter().enumerate() {
            if vrs.is_empty() {
                continue;
            }
            res = self.unit_mut(u).and_then(|unit| Ok(unit.instance.get_f64(vrs, &mut buf[..vrs.len()])?));
            if res.is_err() {
                break;
            }
            for (i, &j) in cols.iter().enumerate() {
                out[j] = buf[i];
            }
        }
        (self.groups, self.buf) = (groups, buf);
        res
    }

    fn step(&mut self, t: f64, h: f64) -> Result<StepReport, RunError> {
        Ok(self.coupler()?.step(t, h)?)
    }

    fn time_split(&self, total: f64) -> TimeSplit {
        match &self.stage {
            Stage::Coupled(c) => TimeSplit { master: total - c.time.units(), ..c.time },
            _ => TimeSplit { master: total, ..TimeSplit::default() },
        }
    }

    fn unconnected(&self) -> Vec<String> {
        let connected = |u: usize, n: &str| self.connections.iter().any(|c| c.to.0 == u && c.to.1 == n) || self.signal_inputs.iter().any(|(t, name)| name == n && t.iter().any(|&(v, _)| v == u));
        let Some(units) = self.units() else { return Vec::new() };
        (0..2).flat_map(|u| units[u].input_names().filter(move |n| !connected(u, n)).map(move |n| format!("{}.{n}", units[u].label))).collect()
    }

    fn finish(&mut self) {
        if let Stage::Coupled(c) = &mut self.stage {
            let _ = c.first.instance.terminate();
            let _ = c.second.instance.terminate();
        }
    }
}
