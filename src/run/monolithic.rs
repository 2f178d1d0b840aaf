//! A monolithic run: the train and bridge units' own models, built in process from the same
//! parameters the units take (`--set`), advanced together by [`MonolithicSolver`], with the same input
//! signals and the same recording (names, CSV layout, summary) as a co-simulation.

use crate::interface::GroundAcceleration;
use crate::monolithic::{MonolithicError, MonolithicOptions, MonolithicSolver, MonolithicTimes};
use crate::fmi::{Causality, FmuModel, ModelDescription, Value, VarType};
use crate::fmus::bridge::BridgeModel as BridgeUnit;
use crate::fmus::train::TrainUnit;
use crate::master::record::{self, Extreme, Recorder};
use crate::master::system::Signal;
use std::path::PathBuf;

/// Settings of a monolithic run.
#[derive(Clone)]
pub struct MonolithicConfig {
    /// The units' `resources/` folder (trains, bridges, contact tables, aerodynamic tables).
    pub resources: PathBuf,
    /// Start values `name = value`, set on every unit that declares the name (as in a co-simulation).
    pub set: Vec<(String, String)>,
    /// Input signals (CSV, header `time,<input names>`): `ground.ay`, `ground.az`, `car[i].wind.u`,
    /// `span[j].wind.u`.
    pub inputs: Vec<PathBuf>,
    /// The solver.
    pub options: MonolithicOptions,
    /// Time step, s.
    pub step: f64,
    /// Stop time, s.
    pub stop: f64,
    /// Recorded outputs (`unit.name` or a plain name); every output of both units when empty.
    pub record: Vec<String>,
    /// Recording interval, s (every step when 0).
    pub output_interval: f64,
    /// Results file.
    pub out: PathBuf,
    /// Called after every step with (t, stop), e.g. for a progress bar.
    pub progress: Option<std::sync::Arc<dyn Fn(f64, f64) + Send + Sync>>,
}

/// What a monolithic run reports at its end.
#[derive(Debug, Clone)]
pub struct MonolithicSummary {
    /// Steps made.
    pub steps: usize,
    /// Mean Newton iterations per step.
    pub mean_iterations: f64,
    /// Largest Newton iterations in a step.
    pub max_iterations: usize,
    /// Jacobians built.
    pub jacobians: usize,
    /// Steps that did not converge (continued with the best iterate).
    pub unconverged: usize,
    /// Times of the steps that did not converge, s.
    pub unconverged_times: Vec<f64>,
    /// Largest safety factors with where and when (as in a co-simulation).
    pub extremes: Vec<Extreme>,
    /// Wall time split.
    pub wall: MonolithicTimes,
    /// Wall time of the whole run, s.
    pub total_wall: f64,
    /// Simulated time reached, s.
    pub end_time: f64,
}

/// Errors of a monolithic run.
#[derive(Debug, thiserror::Error)]
pub enum MonolithicRunError {
    /// The settings or files.
    #[error("{0}")]
    Setup(String),
    /// The solve.
    #[error(transparent)]
    Solve(#[from] MonolithicError),
    /// Writing results.
    #[error("{path}: cannot write results: {source}")]
    Io {
        /// The results file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

fn var_type(v: &crate::fmi::Variable) -> VarType {
    v.start.as_ref().map_or(v.var_type, Value::var_type)
}

fn set_start(label: &str, md: &ModelDescription, unit: &mut dyn FmuModel, name: &str, value: &str) -> Result<bool, MonolithicRunError> {
    let Some(v) = md.variables.iter().find(|v| v.name == name) else { return Ok(false) };
    if v.causality != Causality::Parameter {
        let kind = match v.causality {
            Causality::Input => "an input (inputs come from --input signals)",
            Causality::Output => "an output",
            _ => "not settable",
        };
        return Err(MonolithicRunError::Setup(format!("--set {name}={value}: expected a parameter, but {label} variable {name} is {kind}")));
    }
    let bad = |what: &str| MonolithicRunError::Setup(format!("--set {name}={value}: expected {what} for {label} variable {name} but got \"{value}\""));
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
        other => return Err(MonolithicRunError::Setup(format!("--set {name}: variables of type {other:?} cannot be set from the command line"))),
    };
    unit.set(v.vr, &val).map_err(|e| MonolithicRunError::Setup(format!("--set {name}={value}: {label}: {e}")))?;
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

/// Run the monolithic reference to `cfg.stop`, streaming results to `cfg.out`. On failure the results
/// up to the failure are on disk and the error comes with the summary so far.
pub fn run_monolithic(cfg: &MonolithicConfig) -> Result<MonolithicSummary, (MonolithicRunError, Option<MonolithicSummary>)> {
    let e0 = |e: MonolithicRunError| (e, None);
    let setup = |m: String| e0(MonolithicRunError::Setup(m));
    if !(cfg.step > 0.0 && cfg.step.is_finite()) || !(cfg.stop > 0.0 && cfg.stop.is_finite()) {
        return Err(setup(format!("expected a positive step and stop time but got step = {} s, stop = {} s", cfg.step, cfg.stop)));
    }
    let res = Some(cfg.resources.as_path());
    let mut train = TrainUnit::new(res);
    let mut bridge = BridgeUnit::new(res);
    let mds = [crate::fmus::train::description(), crate::fmus::bridge::description()];
    let labels = ["train", "bridge"];
    for (name, value) in &cfg.set {
        let a = set_start("train", &mds[0], &mut train, name, value).map_err(e0)?;
        let b = set_start("bridge", &mds[1], &mut bridge, name, value).map_err(e0)?;
        if !(a || b) {
            return Err(setup(format!("--set {name}={value}: neither unit has a parameter named {name}")));
        }
    }
    train.initialize(0.0).map_err(|e| setup(format!("train: {e}")))?;
    bridge.initialize(0.0).map_err(|e| setup(format!("bridge: {e}")))?;
    let (cars, spans) = {
        let t = train.model_mut().ok_or_else(|| setup("train: the model was not built".into()))?;
        let c = t.car_count();
        let s = bridge.structure_mut().ok_or_else(|| setup("bridge: the structure was not built".into()))?.span_count();
        (c, s)
    };
    // Signals.
    let mut signals: Vec<(Signal, Vec<Target>)> = Vec::new();
    for p in &cfg.inputs {
        let s = Signal::read(p).map_err(|e| setup(e.to_string()))?;
        let mut targets = Vec::new();
        for (name, _) in &s.columns {
            targets.push(target_of(name, cars, spans).ok_or_else(|| {
                setup(format!("{}: column {name}: expected ground.ay, ground.az, car[1..{cars}].wind.u or span[1..{spans}].wind.u", s.file))
            })?);
        }
        signals.push((s, targets));
    }
    let external = |t: f64| -> (GroundAcceleration, Vec<f64>, Vec<f64>) {
        let (mut g, mut cw, mut sw) = (GroundAcceleration::default(), vec![0.0; cars], vec![0.0; spans]);
        for (s, targets) in &signals {
            for (c, tg) in targets.iter().enumerate() {
                let v = s.value(c, t);
                match *tg {
                    Target::GroundY => g.ay = v,
                    Target::GroundZ => g.az = v,
                    Target::Car(i) => cw[i] = v,
                    Target::Span(j) => sw[j] = v,
                }
            }
        }
        (g, cw, sw)
    };
    let (g0, cw0, sw0) = external(0.0);
    if g0 != GroundAcceleration::default() || cw0.iter().chain(&sw0).any(|&v| v != 0.0) {
        return Err(setup(
            "the input signals must start from zero at t = 0 (the train starts in static equilibrium on resting rails); shift or ramp them in".into(),
        ));
    }
    // Recording.
    let rec = record::resolve(
        &cfg.record,
        labels,
        |i, name| mds[i].variables.iter().find(|v| v.name == name && var_type(v) == VarType::Float64).map(|v| v.vr),
        |i| mds[i].variables.iter().filter(|v| v.causality == Causality::Output && var_type(v) == VarType::Float64).map(|v| (v.vr, v.name.clone())).collect(),
    )
    .map_err(setup)?;
    let io = |path: &str, source| MonolithicRunError::Io { path: path.to_string(), source };
    let mut recorder = Recorder::create(&cfg.out, &rec).map_err(|e| e0(io(&cfg.out.display().to_string(), e)))?;
    let mut row = vec![0.0; rec.len()];
    let mut record_row = |train: &mut TrainUnit, bridge: &mut BridgeUnit, t: f64, recorder: &mut Recorder| -> Result<(), MonolithicRunError> {
        for (j, (u, vr, name)) in rec.iter().enumerate() {
            let unit: &mut dyn FmuModel = if *u == 0 { train } else { bridge };
            row[j] = match unit.get(*vr) {
                Ok(Value::Float64(x)) => x,
                Ok(other) => return Err(MonolithicRunError::Setup(format!("{name}: expected a Float64 but got {other}"))),
                Err(e) => return Err(MonolithicRunError::Setup(format!("{name}: {e}"))),
            };
        }
        recorder.write_row(t, &row).map_err(|e| io(recorder.path(), e))
    };
    let t_wall = std::time::Instant::now();
    let mut solver = {
        let t = train.model_mut().expect("built above");
        let s = bridge.structure_mut().expect("built above");
        MonolithicSolver::new(t, s, cfg.options).map_err(|e| e0(e.into()))?
    };
    record_row(&mut train, &mut bridge, 0.0, &mut recorder).map_err(e0)?;
    let n_steps = (cfg.stop / cfg.step - 1e-9).ceil() as usize;
    let (mut sum_it, mut max_it, mut steps) = (0usize, 0usize, 0usize);
    let mut unconverged_times: Vec<f64> = Vec::new();
    let mut next_out = cfg.output_interval;
    let mut t = 0.0;
    let summary = |steps: usize, sum_it: usize, max_it: usize, extremes: Vec<Extreme>, solver: &MonolithicSolver, t: f64, un: &[f64]| MonolithicSummary {
        steps,
        unconverged: un.len(),
        unconverged_times: un.to_vec(),
        mean_iterations: if steps > 0 { sum_it as f64 / steps as f64 } else { 0.0 },
        max_iterations: max_it,
        jacobians: solver.jacobians,
        extremes,
        wall: solver.times,
        total_wall: t_wall.elapsed().as_secs_f64(),
        end_time: t,
    };
    for i in 0..n_steps {
        let h = if i + 1 == n_steps { cfg.stop - t } else { cfg.step };
        let (g, cw, sw) = external(t + h);
        solver.set_external(g, &cw);
        let rep = {
            let tm = train.model_mut().expect("built above");
            let s = bridge.structure_mut().expect("built above");
            s.set_wind(&sw);
            solver.step(tm, s, h)
        };
        let rep = match rep {
            Ok(r) => r,
            Err(e) => {
                recorder.flush();
                return Err((e.into(), Some(summary(steps, sum_it, max_it, recorder.extremes(), &solver, t, &unconverged_times))));
            }
        };
        t = if i + 1 == n_steps { cfg.stop } else { (i + 1) as f64 * cfg.step };
        steps += 1;
        if !rep.converged {
            unconverged_times.push(t - h);
        }
        sum_it += rep.iterations;
        max_it = max_it.max(rep.iterations);
        if let Some(p) = &cfg.progress {
            p(t, cfg.stop);
        }
        if cfg.output_interval <= 0.0 || t >= next_out - 1e-9 * cfg.step || i + 1 == n_steps {
            if let Err(e) = record_row(&mut train, &mut bridge, t, &mut recorder) {
                return Err((e, Some(summary(steps, sum_it, max_it, recorder.extremes(), &solver, t, &unconverged_times))));
            }
            while next_out <= t + 1e-9 * cfg.step && cfg.output_interval > 0.0 {
                next_out += cfg.output_interval;
            }
        }
    }
    Ok(summary(steps, sum_it, max_it, recorder.extremes(), &solver, t, &unconverged_times))
}
