//! A coupled run of two FMUs: connections by name or from a file, start values, input signals from
//! CSV files, streamed recording, and the run summary.

use super::coupling::{CouplingError, CouplingOptions, CouplingUnit, Coupler, StepReport, UnitError};
use super::description::{ImportedCausality, ImportedVarType};
use super::loader::{Fmu, FmuInstance, LoadError, LogSink, SavedState};
use std::path::{Path, PathBuf};

/// Errors of setting up or running a coupled simulation.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Loading or calling a unit failed.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The coupling failed.
    #[error(transparent)]
    Coupling(#[from] CouplingError),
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

/// A unit of the run, with its connected inputs and outputs.
pub struct FmuUnit {
    /// Short name used in messages ("train", "bridge").
    pub label: String,
    /// The loaded FMU.
    pub fmu: Fmu,
    /// Its instance.
    pub instance: FmuInstance,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    saved: Option<SavedState>,
    /// Accumulated time of `do_step` calls alone (s).
    pub step_time: f64,
}

impl CouplingUnit for FmuUnit {
    fn name(&self) -> &str {
        &self.label
    }
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), UnitError> {
        Ok(self.instance.set_f64(&self.inputs, values)?)
    }
    fn get_outputs(&mut self, out: &mut [f64]) -> Result<(), UnitError> {
        Ok(self.instance.get_f64(&self.outputs, out)?)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), UnitError> {
        let t0 = std::time::Instant::now();
        let (status, terminate) = self.instance.do_step(t, h)?;
        self.step_time += t0.elapsed().as_secs_f64();
        if terminate {
            return Err(format!("fmi3DoStep at t = {t} s asked to terminate the simulation").into());
        }
        if status == super::loader::Status::Discard {
            return Err(format!("fmi3DoStep at t = {t} s, h = {h} s returned fmi3Discard (see the unit's log)").into());
        }
        Ok(())
    }
    fn save(&mut self) -> Result<(), UnitError> {
        let s = self.instance.get_state(self.saved.take())?;
        self.saved = Some(s);
        Ok(())
    }
    fn restore(&mut self) -> Result<(), UnitError> {
        let s = self.saved.as_ref().ok_or("restore before any save")?;
        Ok(self.instance.set_state(s)?)
    }
    fn can_roll_back(&self) -> bool {
        self.fmu.description.can_get_and_set_state
    }
}

impl Drop for FmuUnit {
    fn drop(&mut self) {
        if let Some(s) = self.saved.take() {
            let _ = self.instance.free_state(s);
        }
    }
}

/// One connection: output `from` of one unit feeds input `to` of the other.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    /// `unit.variable`, e.g. `train.wheelset[1].left.Fz`.
    pub from: String,
    /// `unit.variable`, e.g. `bridge.wheelset[1].left.Fz`.
    pub to: String,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ConnectionFile {
    connection: Vec<Connection>,
}

/// A time series for inputs, read from CSV: header `time,<name>,...`, time increasing, SI units.
#[derive(Debug, Clone)]
pub struct Signal {
    /// Where it came from.
    pub file: String,
    /// Times, s.
    pub time: Vec<f64>,
    /// Columns: (variable name, values).
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Signal {
    /// Read a CSV time series.
    pub fn read(path: &Path) -> Result<Self, RunError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| RunError::Setup(format!("{file}: cannot read the signal file: {e}")))?;
        Self::parse(&text, &file)
    }

    /// Parse CSV text; `file` labels the errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, RunError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or_else(|| RunError::Setup(format!("{file}: empty: expected a header line time,<variable>,...")))?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        if names.first().map(String::as_str) != Some("time") || names.len() < 2 {
            return Err(RunError::Setup(format!("{file}:1: expected a header time,<variable>,... but found \"{header}\"")));
        }
        let mut time = Vec::new();
        let mut cols = vec![Vec::new(); names.len() - 1];
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != names.len() {
                return Err(RunError::Setup(format!("{file}:{}: expected {} values but found {}", i + 1, names.len(), fields.len())));
            }
            for (j, f) in fields.iter().enumerate() {
                let v: f64 = f.trim().parse().map_err(|_| RunError::Setup(format!("{file}:{}: column {}: expected a number but found \"{}\"", i + 1, names[j], f.trim())))?;
                if !v.is_finite() {
                    return Err(RunError::Setup(format!("{file}:{}: column {}: expected a finite number but found {v}", i + 1, names[j])));
                }
                if j == 0 {
                    if let Some(&last) = time.last() {
                        if v <= last {
                            return Err(RunError::Setup(format!("{file}:{}: expected time > {last} (increasing) but found {v}", i + 1)));
                        }
                    }
                    time.push(v);
                } else {
                    cols[j - 1].push(v);
                }
            }
        }
        if time.len() < 2 {
            return Err(RunError::Setup(format!("{file}: expected at least two rows of data but found {}", time.len())));
        }
        Ok(Self { file: file.into(), time, columns: names.into_iter().skip(1).zip(cols).collect() })
    }

    /// Value of column `c` at time `t`, linearly interpolated; held constant outside the series.
    pub fn value(&self, c: usize, t: f64) -> f64 {
        let (ts, vs) = (&self.time, &self.columns[c].1);
        if t <= ts[0] {
            return vs[0];
        }
        if t >= ts[ts.len() - 1] {
            return vs[vs.len() - 1];
        }
        let i = ts.partition_point(|&x| x <= t) - 1;
        let w = (t - ts[i]) / (ts[i + 1] - ts[i]);
        vs[i] + w * (vs[i + 1] - vs[i])
    }
}

/// Settings of a coupled run.
#[derive(Clone)]
pub struct RunConfig {
    /// The train unit.
    pub train: PathBuf,
    /// The structure unit.
    pub bridge: PathBuf,
    /// Start values `name = value`, set on every unit that declares the name.
    pub set: Vec<(String, String)>,
    /// Input signals.
    pub inputs: Vec<PathBuf>,
    /// Explicit connection file (TOML with `[[connection]] from/to`); by identical names when absent.
    pub connections: Option<PathBuf>,
    /// The coupling.
    pub coupling: CouplingOptions,
    /// Communication step, s.
    pub step: f64,
    /// Stop time, s.
    pub stop: f64,
    /// Recorded variables (`unit.name` or a plain name); every output of both units when empty.
    pub record: Vec<String>,
    /// Recording interval, s (every step when 0).
    pub output_interval: f64,
    /// Results file.
    pub out: PathBuf,
    /// Where unit log messages go.
    pub log: LogSink,
    /// Called after every step with (t, stop, report), e.g. for a progress bar.
    pub progress: Option<std::sync::Arc<dyn Fn(f64, f64, &StepReport) + Send + Sync>>,
}

pub use super::record::Extreme;

/// What a run reports at its end.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Steps made.
    pub steps: usize,
    /// Mean iterations per step.
    pub mean_iterations: f64,
    /// Largest iterations in a step.
    pub max_iterations: usize,
    /// Steps that did not converge (continued with a warning).
    pub unconverged: usize,
    /// Start times of those steps, s.
    pub unconverged_times: Vec<f64>,
    /// Largest Nadal, Prud'homme and unloading factor over the recorded wheels, wheelsets and bogies,
    /// with the variable and the time (kinds without a recorded output are left out).
    pub extremes: Vec<Extreme>,
    /// Wall time: train, bridge, master (s).
    pub wall: (f64, f64, f64),
    /// Inputs left unconnected (unit.name).
    pub unconnected: Vec<String>,
    /// Simulated time reached, s.
    pub end_time: f64,
}

use super::record::{split_unit, Recorder};

fn load_unit(label: &str, path: &Path, log: &LogSink) -> Result<FmuUnit, RunError> {
    let fmu = Fmu::load(path)?;
    let instance = fmu.instantiate(label, false, log.clone())?;
    Ok(FmuUnit { label: label.into(), fmu, instance, inputs: vec![], outputs: vec![], saved: None, step_time: 0.0 })
}

fn set_start(u: &mut FmuUnit, name: &str, value: &str) -> Result<bool, RunError> {
    let Some(v) = u.fmu.description.variable(name).cloned() else { return Ok(false) };
    let bad = |what: &str| RunError::Setup(format!("--set {name}={value}: expected {what} for {} variable {name} of {} but got \"{value}\"", u.label, u.label));
    match v.ty {
        ImportedVarType::Float64 => u.instance.set_f64(&[v.vr], &[value.parse().map_err(|_| bad("a number"))?])?,
        ImportedVarType::Int32 => u.instance.set_i32(&[v.vr], &[value.parse().map_err(|_| bad("an integer"))?])?,
        ImportedVarType::Int64 => u.instance.set_i64(&[v.vr], &[value.parse().map_err(|_| bad("an integer"))?])?,
        ImportedVarType::Boolean => u.instance.set_bool(&[v.vr], &[value.parse().map_err(|_| bad("true or false"))?])?,
        ImportedVarType::String => u.instance.set_string(v.vr, value)?,
        _ => return Err(RunError::Setup(format!("--set {name}: variables of type {:?} cannot be set from the command line", v.ty))),
    }
    Ok(true)
}

/// Run a coupled simulation to `cfg.stop`, streaming results to `cfg.out`. On failure the results up to
/// the failure are on disk and the error is returned with the summary so far.
pub fn run(cfg: &RunConfig) -> Result<RunSummary, (RunError, Option<RunSummary>)> {
    run_inner(cfg)
}

fn run_inner(cfg: &RunConfig) -> Result<RunSummary, (RunError, Option<RunSummary>)> {
    let e0 = |e: RunError| (e, None);
    if !(cfg.step > 0.0 && cfg.step.is_finite()) || !(cfg.stop > 0.0 && cfg.stop.is_finite()) {
        return Err(e0(RunError::Setup(format!("expected a positive step and stop time but got step = {} s, stop = {} s", cfg.step, cfg.stop))));
    }
    let mut units = [load_unit("train", &cfg.train, &cfg.log).map_err(e0)?, load_unit("bridge", &cfg.bridge, &cfg.log).map_err(e0)?];
    let labels = ["train", "bridge"];
    // Connections.
    let conns: Vec<(usize, String, usize, String)> = match &cfg.connections {
        Some(p) => {
            let label = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|e| e0(RunError::Setup(format!("{label}: cannot read: {e}"))))?;
            let f: ConnectionFile = toml::from_str(&text).map_err(|e| e0(RunError::Setup(format!("{label}: {e}"))))?;
            let mut v = Vec::new();
            for c in f.connection {
                let (fu, fname) = split_unit(&c.from, &labels).ok_or_else(|| e0(RunError::Setup(format!("{label}: connection from \"{}\": expected train.<name> or bridge.<name>", c.from))))?;
                let (tu, tname) = split_unit(&c.to, &labels).ok_or_else(|| e0(RunError::Setup(format!("{label}: connection to \"{}\": expected train.<name> or bridge.<name>", c.to))))?;
                if fu == tu {
                    return Err(e0(RunError::Setup(format!("{label}: connection {} -> {} stays inside one unit", c.from, c.to))));
                }
                v.push((fu, fname.to_string(), tu, tname.to_string()));
            }
            v
        }
        None => {
            let mut v = Vec::new();
            for (a, b) in [(0usize, 1usize), (1, 0)] {
                for var in &units[a].fmu.description.variables {
                    if var.causality == ImportedCausality::Output && var.ty == ImportedVarType::Float64 {
                        if let Some(t) = units[b].fmu.description.variable(&var.name) {
                            if t.causality == ImportedCausality::Input {
                                v.push((a, var.name.clone(), b, var.name.clone()));
                            }
                        }
                    }
                }
            }
            v
        }
    };
    for (fu, fname, tu, tname) in &conns {
        for (u, n, want) in [(*fu, fname, ImportedCausality::Output), (*tu, tname, ImportedCausality::Input)] {
            let var = units[u].fmu.description.variable(n).ok_or_else(|| e0(RunError::Setup(format!("connection {}.{fname} -> {}.{tname}: {} has no variable {n}", labels[*fu], labels[*tu], labels[u]))))?;
            if var.causality != want || var.ty != ImportedVarType::Float64 {
                return Err(e0(RunError::Setup(format!("connection {}.{fname} -> {}.{tname}: expected {}.{n} to be a Float64 {want:?} but it is a {:?} {:?}", labels[*fu], labels[*tu], labels[u], var.ty, var.causality))));
            }
        }
    }
    let x_conns: Vec<_> = conns.iter().filter(|c| c.0 == 1).collect();
    let f_conns: Vec<_> = conns.iter().filter(|c| c.0 == 0).collect();
    if x_conns.is_empty() || f_conns.is_empty() {
        return Err(e0(RunError::Setup(format!(
            "expected connections both ways between train and bridge but found {} train→bridge and {} bridge→train; do the units follow the coupling interface's names?",
            f_conns.len(),
            x_conns.len()
        ))));
    }
    let vr = |u: &FmuUnit, n: &str| u.fmu.description.variable(n).map(|v| v.vr).expect("checked above");
    units[0].outputs = f_conns.iter().map(|c| vr(&units[0], &c.1)).collect();
    units[1].inputs = f_conns.iter().map(|c| vr(&units[1], &c.3)).collect();
    units[1].outputs = x_conns.iter().map(|c| vr(&units[1], &c.1)).collect();
    units[0].inputs = x_conns.iter().map(|c| vr(&units[0], &c.3)).collect();
    let names_x: Vec<String> = x_conns.iter().map(|c| c.3.clone()).collect();

    // Signals.
    let mut signals: Vec<(Signal, Vec<Vec<(usize, u32)>>)> = Vec::new();
    for p in &cfg.inputs {
        let s = Signal::read(p).map_err(e0)?;
        let mut targets = Vec::new();
        for (name, _) in &s.columns {
            let t: Vec<(usize, u32)> = (0..2)
                .filter_map(|u| units[u].fmu.description.variable(name).filter(|v| v.causality == ImportedCausality::Input && v.ty == ImportedVarType::Float64).map(|v| (u, v.vr)))
                .collect();
            if t.is_empty() {
                return Err(e0(RunError::Setup(format!("{}: column {name}: neither unit has a Float64 input of that name", s.file))));
            }
            targets.push(t);
        }
        signals.push((s, targets));
    }
    let connected: std::collections::HashSet<(usize, String)> = conns.iter().map(|c| (c.2, c.3.clone())).chain(signals.iter().flat_map(|(s, t)| s.columns.iter().zip(t).flat_map(|((n, _), t)| t.iter().map(move |(u, _)| (*u, n.clone()))))).collect();
    let unconnected: Vec<String> = (0..2)
        .flat_map(|u| units[u].fmu.description.variables.iter().filter(|v| v.causality == ImportedCausality::Input).map(move |v| (u, v.name.clone())))
        .filter(|k| !connected.contains(k))
        .map(|(u, n)| format!("{}.{n}", labels[u]))
        .collect();

    // Initialization.
    for u in units.iter_mut() {
        u.instance.enter_initialization(0.0, Some(cfg.stop), None).map_err(|e| e0(e.into()))?;
    }
    for (name, value) in &cfg.set {
        let mut any = false;
        for u in units.iter_mut() {
            any |= set_start(u, name, value).map_err(e0)?;
        }
        if !any {
            return Err(e0(RunError::Setup(format!("--set {name}={value}: neither unit has a variable named {name}"))));
        }
    }
    let apply_signals = |units: &mut [FmuUnit; 2], t: f64| -> Result<(), RunError> {
        for (s, targets) in &signals {
            for (c, tg) in targets.iter().enumerate() {
                let v = s.value(c, t);
                for &(u, vr) in tg {
                    units[u].instance.set_f64(&[vr], &[v])?;
                }
            }
        }
        Ok(())
    };
    apply_signals(&mut units, 0.0).map_err(e0)?;
    // Exchange the initial interface once: the train's positions and static forces go to the bridge.
    let mut f0 = vec![0.0; units[0].outputs.len()];
    units[0].instance.get_f64(&units[0].outputs.clone(), &mut f0).map_err(|e| e0(e.into()))?;
    units[1].instance.set_f64(&units[1].inputs.clone(), &f0).map_err(|e| e0(e.into()))?;
    for u in units.iter_mut() {
        u.instance.exit_initialization().map_err(|e| e0(e.into()))?;
    }
    let [train, bridge] = units;

    // Recording.
    let rec = super::record::resolve(
        &cfg.record,
        labels,
        |i, name| [&train, &bridge][i].fmu.description.variable(name).filter(|v| v.ty == ImportedVarType::Float64).map(|v| v.vr),
        |i| {
            [&train, &bridge][i].fmu.description.variables.iter().filter(|v| v.causality == ImportedCausality::Output && v.ty == ImportedVarType::Float64).map(|v| (v.vr, v.name.clone())).collect()
        },
    )
    .map_err(|m| e0(RunError::Setup(m)))?;
    let out_label = cfg.out.display().to_string();
    let io = |source| RunError::Io { path: out_label.clone(), source };
    let mut recorder = Recorder::create(&cfg.out, &rec).map_err(|e| e0(io(e)))?;

    let mut coupler = Coupler::new(train, bridge, f_conns.len(), names_x, cfg.coupling.clone()).map_err(|e| e0(e.into()))?;
    let mut row = vec![0.0; rec.len()];
    // One Get call per unit and row: the recorded variables grouped by unit, with their columns.
    let groups: [(Vec<u32>, Vec<usize>); 2] = [0, 1].map(|u| {
        let cols: Vec<usize> = (0..rec.len()).filter(|&j| rec[j].0 == u).collect();
        (cols.iter().map(|&j| rec[j].1).collect(), cols)
    });
    let mut buf = vec![0.0; rec.len()];
    let mut record_row = |c: &mut Coupler<FmuUnit, FmuUnit>, t: f64, recorder: &mut Recorder| -> Result<(), RunError> {
        for (u, (vrs, cols)) in groups.iter().enumerate() {
            if vrs.is_empty() {
                continue;
            }
            let inst = if u == 0 { &mut c.first.instance } else { &mut c.second.instance };
            inst.get_f64(vrs, &mut buf[..vrs.len()])?;
            for (i, &j) in cols.iter().enumerate() {
                row[j] = buf[i];
            }
        }
        recorder.write_row(t, &row).map_err(io)
    };
    let t_wall = std::time::Instant::now();
    record_row(&mut coupler, 0.0, &mut recorder).map_err(e0)?;
    let n_steps = (cfg.stop / cfg.step - 1e-9).ceil() as usize;
    let (mut sum_it, mut max_it, mut unconverged, mut steps) = (0usize, 0usize, 0usize, 0usize);
    let mut unconverged_times: Vec<f64> = Vec::new();
    let mut next_out = cfg.output_interval;
    let mut t = 0.0;
    let summary = |steps: usize, sum_it: usize, max_it: usize, unconverged: usize, extremes: Vec<Extreme>, c: &Coupler<FmuUnit, FmuUnit>, t: f64, un: &[f64]| RunSummary {
        steps,
        unconverged_times: un.to_vec(),
        mean_iterations: if steps > 0 { sum_it as f64 / steps as f64 } else { 0.0 },
        max_iterations: max_it,
        unconverged,
        extremes,
        wall: (c.time.first, c.time.second, t_wall.elapsed().as_secs_f64() - c.time.first - c.time.second),
        unconnected: unconnected.clone(),
        end_time: t,
    };
    for i in 0..n_steps {
        let h = if i + 1 == n_steps { cfg.stop - t } else { cfg.step };
        let res = (|| -> Result<StepReport, RunError> {
            let [a, b] = [&mut coupler.first, &mut coupler.second];
            for (s, targets) in &signals {
                for (c, tg) in targets.iter().enumerate() {
                    let v = s.value(c, t + h);
                    for &(u, vr) in tg {
                        let inst = if u == 0 { &mut a.instance } else { &mut b.instance };
                        inst.set_f64(&[vr], &[v])?;
                    }
                }
            }
            Ok(coupler.step(t, h)?)
        })();
        let rep = match res {
            Ok(r) => r,
            Err(e) => {
                recorder.flush();
                return Err((e, Some(summary(steps, sum_it, max_it, unconverged, recorder.extremes(), &coupler, t, &unconverged_times))));
            }
        };
        t = if i + 1 == n_steps { cfg.stop } else { (i + 1) as f64 * cfg.step };
        steps += 1;
        sum_it += rep.iterations;
        max_it = max_it.max(rep.iterations);
        unconverged += usize::from(!rep.converged);
        if !rep.converged {
            unconverged_times.push(t - h);
        }
        if let Some(p) = &cfg.progress {
            p(t, cfg.stop, &rep);
        }
        if cfg.output_interval <= 0.0 || t >= next_out - 1e-9 * cfg.step || i + 1 == n_steps {
            if let Err(e) = record_row(&mut coupler, t, &mut recorder) {
                return Err((e, Some(summary(steps, sum_it, max_it, unconverged, recorder.extremes(), &coupler, t, &unconverged_times))));
            }
            while next_out <= t + 1e-9 * cfg.step && cfg.output_interval > 0.0 {
                next_out += cfg.output_interval;
            }
        }
    }
    let _ = coupler.first.instance.terminate();
    let _ = coupler.second.instance.terminate();
    Ok(summary(steps, sum_it, max_it, unconverged, recorder.extremes(), &coupler, t, &unconverged_times))
}

/// Parse `NAME=VALUE`.
pub fn parse_set(s: &str) -> Result<(String, String), String> {
    let (n, v) = s.split_once('=').ok_or_else(|| format!("expected NAME=VALUE but got \"{s}\""))?;
    Ok((n.trim().to_string(), v.trim().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signal_interpolates_and_holds() {
        let s = Signal::parse("time,ground.ay\n0,0\n1,2\n2,-2\n", "a.csv").unwrap();
        assert_eq!(s.value(0, 0.5), 1.0);
        assert_eq!(s.value(0, 1.5), 0.0);
        assert_eq!(s.value(0, 5.0), -2.0);
        assert_eq!(s.value(0, -1.0), 0.0);
    }

    #[test]
    fn signal_errors_name_file_line_and_column() {
        let e = Signal::parse("time,ground.ay\n0,0\n1,x\n", "a.csv").unwrap_err().to_string();
        assert_eq!(e, "a.csv:3: column ground.ay: expected a number but found \"x\"");
        let e = Signal::parse("time,ground.ay\n0,0\n0,1\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:3: expected time > 0"), "{e}");
        let e = Signal::parse("t,ground.ay\n0,0\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:1: expected a header time,"), "{e}");
        let e = Signal::parse("time,a,b\n0,0\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv:2: expected 3 values but found 2"), "{e}");
    }

    #[test]
    fn set_parsing() {
        assert_eq!(parse_set("speed=83.3").unwrap(), ("speed".into(), "83.3".into()));
        assert!(parse_set("speed").is_err());
    }
}
