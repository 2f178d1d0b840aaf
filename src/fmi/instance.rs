//! One FMU instance: the Co-Simulation state machine, every argument check, logging, and the calls
//! into the model. Safe Rust throughout; `exports` only converts C arguments and calls in here.
//!
//! Every public operation runs through [`Instance::guarded`], which catches a panic in the model
//! (the instance becomes `Fatal`, the call returns fmi3Fatal), turns an error into fmi3Error with a
//! message `"<function>: <what was expected, what came, which variable>"`, and moves the instance into
//! the `Error` state, as the standard requires: after fmi3Error only Reset, SetFMUState, FreeInstance
//! (and Get for diagnostics) are allowed.

use std::collections::HashMap;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use super::abi::fmi3Status;
use super::model::{Causality, FmuModel, ModelDescription, Unit, Value, VarType, Variability, Variable};
use super::state::{MachineState, Snapshot};

/// Log categories declared in every unit's model description.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    ("logStatusError", "Calls that return fmi3Error or fmi3Fatal (always reported)"),
    ("logStatusWarning", "Calls that return fmi3Warning"),
    ("logEvents", "State changes: initialization, termination, reset, FMU state restored"),
    ("logCalls", "A trace of every FMI call with its arguments"),
];

/// Index of `logCalls` in [`LOG_CATEGORIES`]: the call trace, off unless asked for.
const LOG_CALLS: usize = 3;

/// Receives `(status, category, message)`; built by `exports` from the importer's callback.
pub type LogFn = Box<dyn FnMut(fmi3Status, &str, &str) + Send>;

/// Tolerance for the communication point check in `fmi3DoStep`: relative to `max(1, |t|)`, s/s.
/// Loose enough for a master that sums step sizes over 10⁷ steps, tight enough to catch a skipped step.
pub const TIME_TOLERANCE: f64 = 1e-9;

struct Logger {
    sink: Option<LogFn>,
    /// Enabled per entry of [`LOG_CATEGORIES`].
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    fn log(&mut self, status: fmi3Status, category: &str, message: &str) {
        let idx = LOG_CATEGORIES.iter().position(|(c, _)| *c == category);
        // Errors are always reported: there is no other channel to tell the importer what went wrong.
        let on = status >= fmi3Status::fmi3Error || idx.is_some_and(|i| self.enabled[i]);
        if let (true, Some(sink)) = (on, self.sink.as_mut()) {
            sink(status, category, message);
        }
    }
}

/// The result of one model-facing operation: a status, or a message for an fmi3Error.
pub type CallResult = Result<fmi3Status, String>;

/// Values that `fmi3Get*`/`fmi3Set*` carry as plain scalars.
pub trait Scalar: Copy {
    /// The FMI type.
    const TYPE: VarType;
    /// Wrap into a [`Value`].
    fn into_value(self) -> Value;
    /// Unwrap from a [`Value`] of the same type.
    fn from_value(v: &Value) -> Option<Self>;
}

macro_rules! scalar {
    ($t:ty, $variant:ident) => {
        impl Scalar for $t {
            const TYPE: VarType = VarType::$variant;
            fn into_value(self) -> Value {
                Value::$variant(self)
            }
            fn from_value(v: &Value) -> Option<Self> {
                match v {
                    Value::$variant(x) => Some(*x),
                    _ => None,
                }
            }
        }
    };
}
scalar!(f64, Float64);
scalar!(i32, Int32);
scalar!(u32, UInt32);
scalar!(i64, Int64);
scalar!(bool, Boolean);

/// Value reference → position in the description's variable list: a table indexed by the value
/// reference where the references are dense (the project's units number theirs from 0 to about 2 000),
/// otherwise a hash map. Every get and set looks each of its value references up.
enum VrIndex {
    Dense(Vec<u32>),
    Sparse(HashMap<u32, usize>),
}

impl VrIndex {
    /// Not in the table.
    const NONE: u32 = u32::MAX;

    fn new(vars: &[crate::fmi::model::Variable]) -> Self {
        let max = vars.iter().map(|v| v.vr as usize).max().unwrap_or(0);
        if max < 4 * vars.len() + 1024 && vars.len() < Self::NONE as usize {
            let mut table = vec![Self::NONE; max + 1];
            // A repeated value reference names its last variable, as in the hash map.
            for (i, v) in vars.iter().enumerate() {
                table[v.vr as usize] = i as u32;
            }
            VrIndex::Dense(table)
        } else {
            VrIndex::Sparse(vars.iter().enumerate().map(|(i, v)| (v.vr, i)).collect())
        }
    }

    #[inline]
    fn get(&self, vr: u32) -> Option<usize> {
        match self {
            VrIndex::Dense(t) => t.get(vr as usize).filter(|&&i| i != Self::NONE).map(|&i| i as usize),
            VrIndex::Sparse(m) => m.get(&vr).copied(),
        }
    }
}

/// An FMU instance.
pub struct Instance {
    name: String,
    unit: &'static Unit,
    desc: ModelDescription,
    index: VrIndex,
    model: Box<dyn FmuModel>,
    state: MachineState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    resources: Option<PathBuf>,
    logger: Logger,
    /// Strings returned by the last `fmi3GetString`; valid until the next call.
    strings_out: Vec<CString>,
}

/// The arguments of `fmi3InstantiateCoSimulation` that the layer checks.
#[derive(Debug, Clone, Default)]
pub struct InstantiateArgs<'a> {
    /// `instanceName` (None for NULL).
    pub instance_name: Option<&'a str>,
    /// `instantiationToken` (None for NULL).
    pub token: Option<&'a str>,
    /// `resourcePath` (None for NULL).
    pub resource_path: Option<&'a str>,
    /// `loggingOn`.
    pub logging_on: bool,
    /// `eventModeUsed`.
    pub event_mode_used: bool,
    /// `earlyReturnAllowed`.
    pub early_return_allowed: bool,
    /// `nRequiredIntermediateVariables`.
    pub n_required_intermediate: usize,
}

impl Instance {
    /// `fmi3InstantiateCoSimulation`: pick the unit by token among `units`, check the arguments,
    /// create the model and apply the start values. On failure, log through `log` and return `None`.
    pub fn instantiate(units: &'static [Unit], args: &InstantiateArgs<'_>, log: Option<LogFn>) -> Option<Box<Instance>> {
        const F: &str = "fmi3InstantiateCoSimulation";
        let mut logger = Logger { sink: log, enabled: [false; LOG_CATEGORIES.len()] };
        if args.logging_on {
            // All but the call trace; logCalls is opt-in through fmi3SetDebugLogging.
            logger.enabled = [true; LOG_CATEGORIES.len()];
            logger.enabled[LOG_CALLS] = false;
        }
        fn fail(logger: &mut Logger, msg: String) -> Option<Box<Instance>> {
            logger.log(fmi3Status::fmi3Error, "logStatusError", &format!("{F}: {msg}"));
            None
        }
        let name = match args.instance_name {
            None => return fail(&mut logger, "expected a non-empty instanceName but was NULL".into()),
            Some(n) if n.trim().is_empty() => return fail(&mut logger, format!("expected a non-empty instanceName but was {n:?}")),
            Some(n) => n.to_string(),
        };
        let Some(token) = args.token else {
            return fail(&mut logger, format!("instance {name:?}: expected an instantiationToken but was NULL"));
        };
        let Some(unit) = units.iter().find(|u| u.instantiation_token == token) else {
            let known: Vec<String> =
                units.iter().map(|u| format!("{} ({})", u.instantiation_token, u.model_identifier)).collect();
            return fail(&mut logger, format!(
                "instance {name:?}: expected instantiationToken = one of [{}] but was {token:?}",
                known.join(", ")
            ));
        };
        let resources = args.resource_path.filter(|p| !p.is_empty()).map(PathBuf::from);
        if let Err(msg) = check_archive_token(resources.as_deref(), units, unit) {
            return fail(&mut logger, format!("instance {name:?}: {msg}"));
        }
        if args.event_mode_used {
            return fail(&mut logger, format!(
                "instance {name:?}: expected eventModeUsed = false (unit {} declares hasEventMode=\"false\") but was true",
                unit.model_identifier
            ));
        }
        if args.n_required_intermediate > 0 {
            return fail(&mut logger, format!(
                "instance {name:?}: expected nRequiredIntermediateVariables = 0 (providesIntermediateUpdate=\"false\") but was {}",
                args.n_required_intermediate
            ));
        }
        let model = match catch_unwind(AssertUnwindSafe(|| (unit.create)(resources.as_deref()))) {
            Ok(Ok(m)) => m,
            Ok(Err(e)) => return fail(&mut logger, format!("instance {name:?}: the model could not be created: {e}")),
            Err(p) => return fail(&mut logger, format!("instance {name:?}: the model panicked while being created: {}", panic_text(&*p))),
        };
        let desc = (unit.description)();
        let index = VrIndex::new(&desc.variables);
        let mut inst = Box::new(Instance {
            name,
            unit,
            desc,
            index,
            model,
            state: MachineState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            resources,
            logger,
            strings_out: Vec::new(),
        });
        if let Err(msg) = inst.apply_start_values() {
            return fail(&mut inst.logger, msg);
        }
        let _ = args.early_return_allowed; // never returns early, so either value is fine
        inst.log_event(&format!("{F}: instance {:?} of unit {} created", inst.name, unit.model_identifier));
        Some(inst)
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current state of the state machine.
    pub fn state(&self) -> MachineState {
        self.state
    }

    /// The current communication point, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The unit's model description.
    pub fn description(&self) -> &ModelDescription {
        &self.desc
    }

    fn apply_start_values(&mut self) -> Result<(), String> {
        for v in &self.desc.variables {
            if let Some(start) = &v.start {
                self.model
                    .set(v.vr, start)
                    .map_err(|e| format!("start value {start} of {} refused by the model: {e}", v.label()))?;
            }
        }
        Ok(())
    }

    fn log_event(&mut self, msg: &str) {
        self.logger.log(fmi3Status::fmi3OK, "logEvents", msg);
    }

    /// Log an FMI call trace line (category `logCalls`); `line` runs only when that category is on.
    pub fn log_call_with(&mut self, line: impl FnOnce() -> String) {
        if self.logger.enabled[LOG_CALLS] {
            let msg = line();
            self.logger.log(fmi3Status::fmi3OK, "logCalls", &msg);
        }
    }

    /// Run `body` as the FMI function `fname`: panics become fmi3Fatal (state Fatal), errors fmi3Error
    /// (state Error), both with a log message naming the function. In state Fatal nothing runs.
    pub fn guarded(&mut self, fname: &str, body: impl FnOnce(&mut Instance) -> CallResult) -> fmi3Status {
        if self.state == MachineState::Fatal {
            let msg = format!("{fname}: not allowed in state Fatal (a model panicked earlier); only fmi3FreeInstance is");
            self.logger.log(fmi3Status::fmi3Error, "logStatusError", &msg);
            return fmi3Status::fmi3Error;
        }
        match catch_unwind(AssertUnwindSafe(|| body(&mut *self))) {
            Ok(Ok(status)) => status,
            Ok(Err(msg)) => {
                self.state = MachineState::Error;
                self.logger.log(fmi3Status::fmi3Error, "logStatusError", &format!("{fname}: {msg}"));
                fmi3Status::fmi3Error
            }
            Err(payload) => {
                self.state = MachineState::Fatal;
                let msg = format!("{fname}: internal error, the model panicked: {}", panic_text(&*payload));
                self.logger.log(fmi3Status::fmi3Fatal, "logStatusError", &msg);
                fmi3Status::fmi3Fatal
            }
        }
    }

    /// Error unless the instance is in one of `allowed`.
    pub fn require(&self, allowed: &[MachineState]) -> Result<(), String> {
        if allowed.contains(&self.state) {
            return Ok(());
        }
        let list: Vec<String> = allowed.iter().map(|s| s.to_string()).collect();
        Err(format!("not allowed in state {} (allowed in: {})", self.state, list.join(", ")))
    }

    /// `fmi3SetDebugLogging`. `categories` empty: all categories.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        if categories.is_empty() {
            self.logger.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(fmi3Status::fmi3OK);
        }
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => idx.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return Err(format!("expected a log category in [{}] but was {c:?}", known.join(", ")));
                }
            }
        }
        for i in idx {
            self.logger.enabled[i] = on;
        }
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> CallResult {
        self.require(&[MachineState::Instantiated])?;
        if let Some(t) = tolerance {
            if !t.is_finite() || t <= 0.0 {
                return Err(format!("expected tolerance > 0 and finite but was {t}"));
            }
        }
        if !start_time.is_finite() {
            return Err(format!("expected a finite startTime but was {start_time}"));
        }
        if let Some(stop) = stop_time {
            if !stop.is_finite() || stop < start_time {
                return Err(format!("expected stopTime >= startTime = {start_time} but was {stop}"));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        self.model.enter_initialization(start_time);
        self.state = MachineState::InitializationMode;
        self.log_event(&format!("fmi3EnterInitializationMode: startTime = {start_time}, stopTime = {stop_time:?}"));
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3ExitInitializationMode`: the model checks its parameters and builds itself.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.require(&[MachineState::InitializationMode])?;
        self.model.initialize(self.start_time).map_err(|e| e.to_string())?;
        self.state = MachineState::StepMode;
        self.log_event("fmi3ExitInitializationMode: now in StepMode");
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.require(&[MachineState::StepMode])?;
        self.state = MachineState::Terminated;
        self.log_event("fmi3Terminate: now Terminated");
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3Reset`: a fresh model with the start values, state Instantiated. Allowed in every state
    /// (except Fatal, which [`Instance::guarded`] refuses).
    pub fn reset(&mut self) -> CallResult {
        self.model = (self.unit.create)(self.resources.as_deref()).map_err(|e| format!("the model could not be re-created: {e}"))?;
        self.apply_start_values()?;
        self.state = MachineState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.log_event("fmi3Reset: back to Instantiated with the start values");
        Ok(fmi3Status::fmi3OK)
    }

    fn lookup(&self, vr: u32, ty: VarType) -> Result<&Variable, String> {
        let Some(i) = self.index.get(vr) else {
            return Err(format!(
                "unknown value reference {vr}: unit {} has no variable with vr {vr}",
                self.desc.model_identifier
            ));
        };
        let v = &self.desc.variables[i];
        if v.var_type != ty {
            return Err(format!("expected a variable of type {ty} but vr {vr} ({}) is of type {}", v.name, v.var_type));
        }
        Ok(v)
    }

    fn check_counts(&self, vrs: &[u32], n_values: usize) -> Result<(), String> {
        // Every variable of these units is a scalar, so one value per value reference.
        if n_values != vrs.len() {
            let which = vrs
                .first()
                .and_then(|&vr| self.index.get(vr).map(|i| format!(" for vr {vr} ({})", self.desc.variables[i].name)))
                .unwrap_or_default();
            return Err(format!("expected nValues = {} but was {n_values}{which}", vrs.len()));
        }
        Ok(())
    }

    const GET_STATES: [MachineState; 4] =
        [MachineState::InitializationMode, MachineState::StepMode, MachineState::Terminated, MachineState::Error];

    fn get_value(&mut self, vr: u32, ty: VarType) -> Result<Value, String> {
        let var = self.lookup(vr, ty)?;
        if var.causality == Causality::Independent {
            return Ok(Value::Float64(self.time));
        }
        let v = match self.model.get(vr) {
            Ok(v) => v,
            Err(e) => return Err(format!("{}: {e}", self.lookup(vr, ty)?.label())),
        };
        if v.var_type() != ty {
            return Err(format!("internal: the model returned a {} for {} of type {ty}", v.var_type(), self.lookup(vr, ty)?.label()));
        }
        Ok(v)
    }

    /// `fmi3Get<T>` for a scalar type; `out.len()` is `nValues`.
    pub fn get_scalars<T: Scalar>(&mut self, vrs: &[u32], out: &mut [T]) -> CallResult {
        self.require(&Self::GET_STATES)?;
        self.check_counts(vrs, out.len())?;
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.get_value(vr, T::TYPE)?;
            out[k] = T::from_value(&v).expect("type checked");
        }
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3GetString`: the strings stay valid until the next call of this function.
    pub fn get_strings(&mut self, vrs: &[u32], n_values: usize) -> Result<&[CString], String> {
        self.require(&Self::GET_STATES)?;
        self.check_counts(vrs, n_values)?;
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let Value::String(s) = self.get_value(vr, VarType::String)? else { unreachable!("type checked") };
            // Interior NULs cannot cross the C ABI; cut the string there.
            let s = s.split('\0').next().unwrap_or_default().to_string();
            out.push(CString::new(s).expect("no NUL"));
        }
        self.strings_out = out;
        Ok(&self.strings_out)
    }

    /// Check that `v` may be set now to `value` (state, causality, variability, finiteness, bounds).
    fn check_settable(&self, v: &Variable, value: &Value) -> Result<(), String> {
        use MachineState::*;
        let ok = match (v.causality, self.state) {
            (Causality::Parameter | Causality::Input, Instantiated | InitializationMode) => true,
            (Causality::Input, StepMode) => true,
            (Causality::Parameter, StepMode) => v.variability == Variability::Tunable,
            _ => false,
        };
        if !ok {
            let what = match (v.causality, v.variability) {
                (Causality::Parameter, Variability::Tunable) => "a tunable parameter: it can be set in Instantiated, InitializationMode or StepMode",
                (Causality::Parameter, _) => "a fixed parameter: it can be set only in Instantiated or InitializationMode",
                (Causality::Input, _) => "an input: it can be set in Instantiated, InitializationMode or StepMode",
                (Causality::Output, _) => "an output: it cannot be set",
                (Causality::Independent, _) => "the independent variable: it cannot be set in Co-Simulation",
            };
            return Err(format!("{} is {what}, but the instance is in state {}", v.label(), self.state));
        }
        v.check_value(value)
    }

    const SET_STATES: [MachineState; 3] =
        [MachineState::Instantiated, MachineState::InitializationMode, MachineState::StepMode];

    /// `fmi3Set*` for any type: all values are checked before any is applied, so an error leaves the
    /// variables untouched.
    pub fn set_values(&mut self, vrs: &[u32], values: Vec<Value>, ty: VarType) -> CallResult {
        self.require(&Self::SET_STATES)?;
        self.check_counts(vrs, values.len())?;
        for (&vr, value) in vrs.iter().zip(&values) {
            let v = self.lookup(vr, ty)?;
            self.check_settable(v, value)?;
        }
        for (&vr, value) in vrs.iter().zip(&values) {
            if let Err(e) = self.model.set(vr, value) {
                return Err(format!("{}: {e}", self.desc.variables[self.index.get(vr).expect("looked up above")].label()));
            }
        }
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3Set<T>` for a scalar type.
    pub fn set_scalars<T: Scalar>(&mut self, vrs: &[u32], values: &[T]) -> CallResult {
        let values = values.iter().map(|&x| x.into_value()).collect();
        self.set_values(vrs, values, T::TYPE)
    }

    /// Get or Set of a type no variable of this unit has (`Float32`, `Int8`, ..., `Binary`, `Clock`).
    pub fn unsupported_type(&self, ty: VarType, vrs: &[u32]) -> CallResult {
        if vrs.is_empty() {
            return Ok(fmi3Status::fmi3OK);
        }
        Err(format!(
            "type {ty} is not supported: unit {} declares no variable of type {ty} (asked for vr {})",
            self.desc.model_identifier, vrs[0]
        ))
    }

    /// `fmi3DoStep`. Returns `lastSuccessfulTime` on success (the other flags are always false).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<f64, String> {
        self.require(&[MachineState::StepMode])?;
        let tol = TIME_TOLERANCE * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tol {
            return Err(format!(
                "expected currentCommunicationPoint = {} (within {tol:e}) but was {t}",
                self.time
            ));
        }
        if !h.is_finite() || h <= 0.0 {
            return Err(format!("expected communicationStepSize > 0 but was {h}"));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(format!(
                    "expected currentCommunicationPoint + communicationStepSize <= stopTime = {stop} but was {}",
                    t + h
                ));
            }
        }
        self.model.do_step(t, h).map_err(|e| format!("step from t = {t} by h = {h} failed: {e}"))?;
        self.time = t + h;
        Ok(self.time)
    }

    /// `fmi3GetFMUState`.
    pub fn get_fmu_state(&mut self) -> Result<Snapshot, String> {
        self.require(&[
            MachineState::Instantiated,
            MachineState::InitializationMode,
            MachineState::StepMode,
            MachineState::Terminated,
        ])?;
        let tag = Snapshot::next_tag();
        let model = self.model.save_state_keyed(Some(tag));
        Ok(Snapshot::tagged(self.unit.instantiation_token.to_string(), self.state, self.time, self.start_time, self.stop_time, model, tag))
    }

    /// `fmi3SetFMUState`: restores the model, the times and the state-machine state (also out of Error).
    pub fn set_fmu_state(&mut self, s: &Snapshot) -> CallResult {
        if s.token != self.unit.instantiation_token {
            return Err(format!(
                "expected an FMU state of instantiationToken {} but it belongs to {}",
                self.unit.instantiation_token, s.token
            ));
        }
        self.model.restore_state_keyed(s.model(), s.tag()).map_err(|e| format!("the model refused the FMU state: {e}"))?;
        self.state = s.machine;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.log_event(&format!("fmi3SetFMUState: restored t = {} in state {}", s.time, s.machine));
        Ok(fmi3Status::fmi3OK)
    }

    /// `fmi3DeserializeFMUState`: parse and check bytes (the model checks its own part by restoring it
    /// into a scratch model, so a bad payload is refused here and not at SetFMUState).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<Snapshot, String> {
        let s = Snapshot::deserialize(bytes, self.unit.instantiation_token).map_err(|e| e.to_string())?;
        let mut scratch = (self.unit.create)(self.resources.as_deref()).map_err(|e| e.to_string())?;
        scratch.restore_state(s.model()).map_err(|e| format!("the model refused the serialized state: {e}"))?;
        Ok(s)
    }

    /// `fmi3GetDirectionalDerivative`: the unknowns must be Float64 outputs, the knowns Float64
    /// inputs, `seed` one value per known and `sensitivity` one per unknown; the model answers.
    pub fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], sensitivity: &mut [f64]) -> CallResult {
        if !self.desc.provides_directional_derivatives() {
            return self.unsupported("fmi3GetDirectionalDerivative (providesDirectionalDerivatives=\"false\")");
        }
        self.require(&[MachineState::InitializationMode, MachineState::StepMode])?;
        if seed.len() != knowns.len() {
            return Err(format!("expected nSeed = nKnowns = {} but was {}", knowns.len(), seed.len()));
        }
        if sensitivity.len() != unknowns.len() {
            return Err(format!("expected nSensitivity = nUnknowns = {} but was {}", unknowns.len(), sensitivity.len()));
        }
        for (what, vrs, want) in [("unknown", unknowns, Causality::Output), ("known", knowns, Causality::Input)] {
            for &vr in vrs {
                let v = self.lookup(vr, VarType::Float64)?;
                if v.causality != want {
                    return Err(format!("expected every {what} to be an {} but vr {vr} ({}) is a {}", want.name(), v.name, v.causality.name()));
                }
            }
        }
        if let Some(&bad) = seed.iter().find(|x| !x.is_finite()) {
            return Err(format!("expected finite seed values but got {bad}"));
        }
        self.model.directional_derivative(unknowns, knowns, seed, sensitivity).map_err(|e| e.to_string())?;
        Ok(fmi3Status::fmi3OK)
    }

    /// An FMI function this layer does not provide (Model Exchange, Scheduled Execution, clocks, ...).
    pub fn unsupported(&self, what: &str) -> CallResult {
        Err(format!("not supported: {what} (unit {} is Co-Simulation only, without event mode, clocks or derivatives)", self.desc.model_identifier))
    }

    /// The unit's model identifier.
    pub fn model_identifier(&self) -> &'static str {
        self.unit.model_identifier
    }
}

/// File in an archive's `resources/` naming the one instantiationToken its binary serves (written by
/// `fmu-build`: the library in each archive serves every unit, the archive only its own).
pub const TOKEN_FILE: &str = "instantiationToken.txt";

/// Refuse `unit` when the importer's `resources` folder belongs to an archive of another unit (its
/// [`TOKEN_FILE`] names another token). Without a resources folder or without that file (the library
/// linked outside an archive, as by the tests), every registered unit is served.
fn check_archive_token(resources: Option<&std::path::Path>, units: &[Unit], unit: &Unit) -> Result<(), String> {
    let Some(file) = resources.map(|r| r.join(TOKEN_FILE)).filter(|f| f.is_file()) else {
        return Ok(());
    };
    let text = std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let declared = text.trim();
    if declared == unit.instantiation_token {
        return Ok(());
    }
    let owner = units
        .iter()
        .find(|u| u.instantiation_token == declared)
        .map_or_else(|| "an unknown unit".to_string(), |u| format!("unit {}", u.model_identifier));
    Err(format!(
        "expected instantiationToken = {declared} ({owner}, the token of this archive's modelDescription.xml, from {}) but was {} (unit {}): load {}.fmu for that unit",
        file.display(),
        unit.instantiation_token,
        unit.model_identifier,
        unit.model_identifier
    ))
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}
