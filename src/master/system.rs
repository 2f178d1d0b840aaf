//! The FMU side of a co-simulation: a loaded unit with its connected variables ([`FmuUnit`]), its start
//! values, and the connections between two units, by identical names or from a connection file. The
//! run itself (signals, recording, the time loop) is the driver's: `crate::run::cosim`.

use super::coupling::{CouplingUnit, UnitError};
use super::description::{ImportedCausality, ImportedVarType};
use super::loader::{Fmu, FmuInstance, LoadError, LogSink, SavedState};
use std::path::Path;

/// Errors of loading and connecting two units.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Loading or calling a unit failed.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A problem with the user's settings or files.
    #[error("{0}")]
    Invalid(String),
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
    fn provides_derivatives(&self) -> bool {
        self.fmu.description.provides_directional_derivatives
    }
    fn output_derivative(&mut self, inputs: &[usize], seed: &[f64], out: &mut [f64]) -> Result<(), UnitError> {
        let knowns: Vec<u32> = inputs.iter().map(|&j| self.inputs[j]).collect();
        Ok(self.instance.directional_derivative(&self.outputs, &knowns, seed, out)?)
    }
}

impl Drop for FmuUnit {
    fn drop(&mut self) {
        if let Some(s) = self.saved.take() {
            let _ = self.instance.free_state(s);
        }
    }
}

impl FmuUnit {
    /// Load the FMU at `path` and instantiate it as `label`, its log messages going to `log`.
    pub fn load(label: &str, path: &Path, log: &LogSink) -> Result<Self, LoadError> {
        let fmu = Fmu::load(path)?;
        let instance = fmu.instantiate(label, false, log.clone())?;
        Ok(Self { label: label.into(), fmu, instance, inputs: vec![], outputs: vec![], saved: None, step_time: 0.0 })
    }

    /// Set the start value of variable `name` from its text; `Ok(false)` when the unit has no such
    /// variable.
    pub fn set_start(&mut self, name: &str, value: &str) -> Result<bool, SetupError> {
        let Some(v) = self.fmu.description.variable(name).cloned() else { return Ok(false) };
        let label = &self.label;
        let bad = |what: &str| SetupError::Invalid(format!("--set {name}={value}: expected {what} for {label} variable {name} of {label} but got \"{value}\""));
        let inst = &mut self.instance;
        match v.ty {
            ImportedVarType::Float64 => inst.set_f64(&[v.vr], &[value.parse().map_err(|_| bad("a number"))?])?,
            ImportedVarType::Int32 => inst.set_i32(&[v.vr], &[value.parse().map_err(|_| bad("an integer"))?])?,
            ImportedVarType::Int64 => inst.set_i64(&[v.vr], &[value.parse().map_err(|_| bad("an integer"))?])?,
            ImportedVarType::Boolean => inst.set_bool(&[v.vr], &[value.parse().map_err(|_| bad("true or false"))?])?,
            ImportedVarType::String => inst.set_string(v.vr, value)?,
            _ => return Err(SetupError::Invalid(format!("--set {name}: variables of type {:?} cannot be set from the command line", v.ty))),
        }
        Ok(true)
    }

    /// Value reference of the Float64 variable `name`.
    pub fn float64(&self, name: &str) -> Option<u32> {
        self.fmu.description.variable(name).filter(|v| v.ty == ImportedVarType::Float64).map(|v| v.vr)
    }

    /// Value reference of the Float64 input `name`.
    pub fn float64_input(&self, name: &str) -> Option<u32> {
        self.fmu.description.variable(name).filter(|v| v.causality == ImportedCausality::Input && v.ty == ImportedVarType::Float64).map(|v| v.vr)
    }

    /// Every Float64 output as (value reference, name), in declaration order.
    pub fn outputs(&self) -> Vec<(u32, String)> {
        self.fmu.description.variables.iter().filter(|v| v.causality == ImportedCausality::Output && v.ty == ImportedVarType::Float64).map(|v| (v.vr, v.name.clone())).collect()
    }

    /// Every input's name, in declaration order.
    pub fn input_names(&self) -> impl Iterator<Item = &str> {
        self.fmu.description.variables.iter().filter(|v| v.causality == ImportedCausality::Input).map(|v| v.name.as_str())
    }

    /// Send the connected outputs of `self` to the connected inputs of `to` once (the initial exchange).
    pub fn send_outputs(&mut self, to: &mut FmuUnit) -> Result<(), LoadError> {
        let mut v = vec![0.0; self.outputs.len()];
        self.instance.get_f64(&self.outputs, &mut v)?;
        to.instance.set_f64(&to.inputs, &v)
    }
}

/// One connection: output `from` of one unit feeds input `to` of the other.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Unit index (0 train, 1 bridge) and variable name of the output.
    pub from: (usize, String),
    /// Unit index and variable name of the input.
    pub to: (usize, String),
    /// The connection file, for messages; empty for a connection by identical names.
    pub file: String,
    /// Lines of `from` and `to` in the file (1-based; 0 for a connection by identical names).
    pub lines: [usize; 2],
}

impl Connection {
    /// Where end `end` (0 `from`, 1 `to`) was given, as a message prefix (`file:line: `), empty for a
    /// connection by identical names.
    fn at(&self, end: usize) -> String {
        if self.file.is_empty() {
            String::new()
        } else {
            format!("{}:{}: ", self.file, self.lines[end])
        }
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConnection {
    from: toml::Spanned<String>,
    to: toml::Spanned<String>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ConnectionFile {
    connection: Vec<RawConnection>,
}

/// `unit.name` split at a unit's label: (unit index, name).
pub fn split_unit<'a>(s: &'a str, labels: &[&str]) -> Option<(usize, &'a str)> {
    labels.iter().position(|l| s.starts_with(l) && s[l.len()..].starts_with('.')).map(|i| (i, &s[labels[i].len() + 1..]))
}

/// Read a connection file (TOML, `[[connection]] from = "train.X", to = "bridge.X"`); every connection
/// remembers its line.
pub fn read_connections(path: &Path, labels: [&str; 2]) -> Result<Vec<Connection>, SetupError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SetupError::Invalid(format!("{file}: cannot read: {e}")))?;
    let f: ConnectionFile = toml::from_str(&text).map_err(|e| SetupError::Invalid(format!("{file}: {e}")))?;
    let mut v = Vec::new();
    for c in f.connection {
        let line = |s: &toml::Spanned<String>| text[..s.span().start.min(text.len())].matches('\n').count() + 1;
        let lines = [line(&c.from), line(&c.to)];
        let end = |s: &str, what: &str, line: usize| {
            split_unit(s, &labels)
                .map(|(u, n)| (u, n.to_string()))
                .ok_or_else(|| SetupError::Invalid(format!("{file}:{line}: connection {what} \"{s}\": expected train.<name> or bridge.<name>")))
        };
        let (from, to) = (end(c.from.get_ref(), "from", lines[0])?, end(c.to.get_ref(), "to", lines[1])?);
        if from.0 == to.0 {
            return Err(SetupError::Invalid(format!("{file}:{}: connection {} -> {} stays inside one unit", lines[1], c.from.get_ref(), c.to.get_ref())));
        }
        v.push(Connection { from, to, file: file.clone(), lines });
    }
    Ok(v)
}

/// The connections by identical names: every Float64 output of one unit feeds the other's input of the
/// same name (train to bridge first).
pub fn connections_by_name(units: &[FmuUnit; 2]) -> Vec<Connection> {
    let mut v = Vec::new();
    for (a, b) in [(0usize, 1usize), (1, 0)] {
        for (_, name) in units[a].outputs() {
            if units[b].fmu.description.variable(&name).is_some_and(|t| t.causality == ImportedCausality::Input) {
                v.push(Connection { from: (a, name.clone()), to: (b, name), file: String::new(), lines: [0; 2] });
            }
        }
    }
    v
}

/// Check `conns` against the units (an output feeds an input, both Float64) and wire them: the train's
/// outputs feed the bridge's inputs and back. Gives the number of train→bridge connections and the
/// names of the bridge→train ones (the interface variables `x`, at the train's inputs).
pub fn connect(units: &mut [FmuUnit; 2], conns: &[Connection]) -> Result<(usize, Vec<String>), SetupError> {
    for c in conns {
        for (end, (u, n), want) in [(0, &c.from, ImportedCausality::Output), (1, &c.to, ImportedCausality::Input)] {
            let what = format!("{}connection {}.{} -> {}.{}", c.at(end), units[c.from.0].label, c.from.1, units[c.to.0].label, c.to.1);
            let label = &units[*u].label;
            let var = units[*u].fmu.description.variable(n).ok_or_else(|| SetupError::Invalid(format!("{what}: {label} has no variable {n}")))?;
            if var.causality != want || var.ty != ImportedVarType::Float64 {
                let kind = |c: ImportedCausality| format!("{c:?}").to_lowercase();
                return Err(SetupError::Invalid(format!(
                    "{what}: expected {label}.{n} to be a Float64 {} but it is a {:?} {}",
                    kind(want),
                    var.ty,
                    kind(var.causality)
                )));
            }
        }
    }
    let f_conns: Vec<&Connection> = conns.iter().filter(|c| c.from.0 == 0).collect();
    let x_conns: Vec<&Connection> = conns.iter().filter(|c| c.from.0 == 1).collect();
    if x_conns.is_empty() || f_conns.is_empty() {
        return Err(SetupError::Invalid(format!(
            "expected connections both ways between train and bridge but found {} train→bridge and {} bridge→train; do the units follow the coupling interface's names?",
            f_conns.len(),
            x_conns.len()
        )));
    }
    let vrs = |u: &FmuUnit, list: &[&Connection], input: bool| -> Vec<u32> {
        list.iter().map(|c| u.fmu.description.variable(if input { &c.to.1 } else { &c.from.1 }).map(|v| v.vr).expect("checked above")).collect()
    };
    let [train, bridge] = units;
    train.outputs = vrs(train, &f_conns, false);
    bridge.inputs = vrs(bridge, &f_conns, true);
    bridge.outputs = vrs(bridge, &x_conns, false);
    train.inputs = vrs(train, &x_conns, true);
    Ok((f_conns.len(), x_conns.iter().map(|c| c.to.1.clone()).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connection_lines_are_found() {
        let dir = std::env::temp_dir().join(format!("railbridge-conn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("c.toml");
        std::fs::write(&p, "# wires\n[[connection]]\nfrom = \"train.a\"\nto = \"bridge.a\"\n\n[[connection]]\nto = \"train.b\"\nfrom = \"bridge.b\"\n").unwrap();
        let c = read_connections(&p, ["train", "bridge"]).unwrap();
        let file = p.display().to_string();
        assert_eq!(c[0], Connection { from: (0, "a".into()), to: (1, "a".into()), file: file.clone(), lines: [3, 4] });
        assert_eq!(c[1], Connection { from: (1, "b".into()), to: (0, "b".into()), file: file.clone(), lines: [8, 7] });
        std::fs::write(&p, "[[connection]]\nfrom = \"train.a\"\nto = \"train.b\"\n").unwrap();
        let e = read_connections(&p, ["train", "bridge"]).unwrap_err().to_string();
        assert_eq!(e, format!("{file}:3: connection train.a -> train.b stays inside one unit"));
        std::fs::write(&p, "[[connection]]\nfrom = \"car.a\"\nto = \"train.b\"\n").unwrap();
        let e = read_connections(&p, ["train", "bridge"]).unwrap_err().to_string();
        assert_eq!(e, format!("{file}:2: connection from \"car.a\": expected train.<name> or bridge.<name>"));
    }
}
