//! The generic FMI layer driven through its safe API with a tiny model of its own: an undamped
//! mass–spring oscillator under a constant force, whose closed-form solution is the reference.

use std::path::Path;
use std::sync::{Arc, Mutex};

use railbridge::fmi::abi::fmi3Status::{self, *};
use railbridge::fmi::{
    ByteReader, ByteWriter, FmuModel, Instance, InstantiateArgs, MachineState, ModelDescription, ModelError, Snapshot,
    Unit, UnitDefinition, Value, VarType, Variability, Variable,
};

const TOKEN: &str = "{test-oscillator-0001}";
const VR_M: u32 = 1;
const VR_K: u32 = 2;
const VR_X0: u32 = 3;
const VR_LABEL: u32 = 4;
const VR_ON: u32 = 5;
const VR_N: u32 = 6;
const VR_F: u32 = 10;
const VR_X: u32 = 20;
const VR_V: u32 = 21;
const VR_NAME: u32 = 22;
/// An input value that makes the model panic inside do_step (to test panic → fmi3Fatal).
const PANIC_FORCE: f64 = 13.0;

fn description() -> ModelDescription {
    ModelDescription {
        model_name: "oscillator".into(),
        model_identifier: "oscillator",
        instantiation_token: TOKEN,
        description: "test oscillator".into(),
        version: "1".into(),
        units: vec![
            UnitDefinition::new("kg", &[("kg", 1)]),
            UnitDefinition::new("m", &[("m", 1)]),
            UnitDefinition::new("s", &[("s", 1)]),
            UnitDefinition::new("N", &[("kg", 1), ("m", 1), ("s", -2)]),
            UnitDefinition::new("N/m", &[("kg", 1), ("s", -2)]),
            UnitDefinition::new("m/s", &[("m", 1), ("s", -1)]),
        ],
        default_experiment: None,
        variables: vec![
            Variable::time(0),
            Variable::parameter("m", VR_M, Value::Float64(2.0), Variability::Fixed).unit("kg").bounds(Some(1e-9), None),
            Variable::parameter("k", VR_K, Value::Float64(50.0), Variability::Tunable).unit("N/m").bounds(Some(0.0), None),
            Variable::parameter("x0", VR_X0, Value::Float64(0.1), Variability::Fixed).unit("m"),
            Variable::parameter("label", VR_LABEL, Value::String("osc".into()), Variability::Fixed),
            Variable::parameter("enabled", VR_ON, Value::Boolean(true), Variability::Tunable),
            Variable::parameter("substeps", VR_N, Value::Int32(1), Variability::Fixed).bounds(Some(1.0), Some(100.0)),
            Variable::input("F", VR_F, 0.0).unit("N"),
            Variable::output("x", VR_X).unit("m"),
            Variable::output("v", VR_V).unit("m/s"),
            Variable {
                var_type: VarType::String,
                variability: Variability::Discrete,
                ..Variable::output("name", VR_NAME)
            },
        ],
    }
}

#[derive(Default)]
struct Osc {
    m: f64,
    k: f64,
    x0: f64,
    label: String,
    on: bool,
    substeps: i32,
    f: f64,
    x: f64,
    v: f64,
}

impl FmuModel for Osc {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), ModelError> {
        match (vr, value) {
            (VR_M, Value::Float64(x)) => self.m = *x,
            (VR_K, Value::Float64(x)) => self.k = *x,
            (VR_X0, Value::Float64(x)) => self.x0 = *x,
            (VR_F, Value::Float64(x)) => self.f = *x,
            (VR_LABEL, Value::String(s)) => self.label = s.clone(),
            (VR_ON, Value::Boolean(b)) => self.on = *b,
            (VR_N, Value::Int32(n)) => self.substeps = *n,
            _ => return Err(ModelError::new(format!("cannot set vr {vr}"))),
        }
        Ok(())
    }
    fn get(&mut self, vr: u32) -> Result<Value, ModelError> {
        Ok(match vr {
            0 => Value::Float64(f64::NAN),
            VR_M => Value::Float64(self.m),
            VR_K => Value::Float64(self.k),
            VR_X0 => Value::Float64(self.x0),
            VR_F => Value::Float64(self.f),
            VR_X => Value::Float64(self.x),
            VR_V => Value::Float64(self.v),
            VR_LABEL => Value::String(self.label.clone()),
            VR_NAME => Value::String(format!("{}-{}", self.label, self.substeps)),
            VR_ON => Value::Boolean(self.on),
            VR_N => Value::Int32(self.substeps),
            _ => return Err(ModelError::new(format!("no vr {vr}"))),
        })
    }
    fn initialize(&mut self, _start: f64) -> Result<(), ModelError> {
        self.x = self.x0;
        self.v = 0.0;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        if self.f == PANIC_FORCE {
            panic!("test panic inside do_step");
        }
        // Exact propagation of m x'' + k x = F (F constant over the step).
        let w = (self.k / self.m).sqrt();
        let xs = self.f / self.k;
        let hs = h / self.substeps as f64;
        for _ in 0..self.substeps {
            let (s, c) = (w * hs).sin_cos();
            let d = self.x - xs;
            self.x = xs + d * c + self.v / w * s;
            self.v = -d * w * s + self.v * c;
        }
        Ok(())
    }
    fn save_state(&self) -> Vec<u8> {
        let mut w = ByteWriter::default();
        for x in [self.m, self.k, self.x0, self.f, self.x, self.v] {
            w.f64(x);
        }
        w.bool(self.on);
        w.u32(self.substeps as u32);
        w.u32(self.label.len() as u32);
        w.bytes(self.label.as_bytes());
        w.buf
    }
    // The layer's calls, recorded; `save_state` and `restore_state` below (the model's own calls, as
    // the layer's check of a serialized state on a scratch model) are not.
    fn save_state_keyed(&self, tag: Option<u64>) -> Vec<u8> {
        TAGS.with(|t| t.borrow_mut().push(("save", tag)));
        self.save_state()
    }
    fn restore_state_keyed(&mut self, bytes: &[u8], tag: Option<u64>) -> Result<(), ModelError> {
        TAGS.with(|t| t.borrow_mut().push(("restore", tag)));
        self.restore_state(bytes)
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let e = |e: railbridge::fmi::StateError| ModelError::new(e.to_string());
        let mut r = ByteReader::new(bytes);
        let mut f = [0.0; 6];
        for x in &mut f {
            *x = r.f64().map_err(e)?;
        }
        let on = r.bool().map_err(e)?;
        let n = r.u32().map_err(e)? as i32;
        let len = r.u32().map_err(e)? as usize;
        let label = String::from_utf8(r.take(len).map_err(e)?.to_vec()).map_err(|x| ModelError::new(x.to_string()))?;
        r.finish().map_err(e)?;
        [self.m, self.k, self.x0, self.f, self.x, self.v] = f;
        self.on = on;
        self.substeps = n;
        self.label = label;
        Ok(())
    }
}

thread_local! {
    /// The identities the layer handed to the model on this thread: ("save" | "restore", tag).
    static TAGS: std::cell::RefCell<Vec<(&'static str, Option<u64>)>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn create(_: Option<&Path>) -> Result<Box<dyn FmuModel>, ModelError> {
    Ok(Box::new(Osc::default()))
}

static UNITS: [Unit; 1] =
    [Unit { model_identifier: "oscillator", instantiation_token: TOKEN, description, create }];

type Log = Arc<Mutex<Vec<(fmi3Status, String)>>>;

fn new_instance(log: &Log) -> Box<Instance> {
    let args = InstantiateArgs { instance_name: Some("osc1"), token: Some(TOKEN), logging_on: true, ..Default::default() };
    let l = log.clone();
    Instance::instantiate(&UNITS, &args, Some(Box::new(move |s, _c, m| l.lock().unwrap().push((s, m.to_string())))))
        .expect("instantiates")
}

fn last(log: &Log) -> String {
    log.lock().unwrap().last().map(|(_, m)| m.clone()).unwrap_or_default()
}

fn init(i: &mut Instance, stop: Option<f64>) {
    assert_eq!(i.guarded("fmi3EnterInitializationMode", |i| i.enter_initialization_mode(None, 0.0, stop)), fmi3OK);
    assert_eq!(i.guarded("fmi3ExitInitializationMode", |i| i.exit_initialization_mode()), fmi3OK);
}

fn step(i: &mut Instance, t: f64, h: f64) -> fmi3Status {
    i.guarded("fmi3DoStep", |i| i.do_step(t, h).map(|_| fmi3OK))
}

fn get(i: &mut Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.guarded("fmi3GetFloat64", |i| i.get_scalars(vrs, &mut out)), fmi3OK);
    out
}

fn set(i: &mut Instance, vrs: &[u32], vals: &[f64]) -> fmi3Status {
    i.guarded("fmi3SetFloat64", |i| i.set_scalars(vrs, vals))
}

#[test]
fn description_is_consistent() {
    assert_eq!(railbridge::fmi::xml::check(&description()), Vec::<String>::new());
}

#[test]
fn oscillator_matches_closed_form_through_the_layer() {
    let log = Log::default();
    let mut i = new_instance(&log);
    assert_eq!(set(&mut i, &[VR_K, VR_F], &[200.0, 4.0]), fmi3OK);
    init(&mut i, Some(1.0));
    let h = 1e-3;
    for n in 0..1000 {
        assert_eq!(step(&mut i, n as f64 * h, h), fmi3OK, "{}", last(&log));
    }
    let [x, v] = get(&mut i, &[VR_X, VR_V])[..] else { unreachable!() };
    // x(t) = F/k + (x0 − F/k) cos ωt, ω = √(k/m).
    let (w, xs, t) = ((200.0f64 / 2.0).sqrt(), 4.0 / 200.0, 1.0);
    let x_ref = xs + (0.1 - xs) * (w * t).cos();
    let v_ref = -(0.1 - xs) * w * (w * t).sin();
    assert!((x - x_ref).abs() < 1e-12 && (v - v_ref).abs() < 1e-11, "x = {x} vs {x_ref}, v = {v} vs {v_ref}");
    assert!((i.time() - 1.0).abs() < 1e-12);
}

#[test]
fn illegal_sequences_return_error_and_name_function_and_state() {
    let log = Log::default();
    let mut i = new_instance(&log);
    assert_eq!(step(&mut i, 0.0, 0.1), fmi3Error);
    let m = last(&log);
    assert!(m.contains("fmi3DoStep") && m.contains("state Instantiated"), "{m}");
    assert_eq!(i.state(), MachineState::Error);
    // In Error, only Reset, SetFMUState, FreeInstance (and Get) are allowed.
    assert_eq!(i.guarded("fmi3EnterInitializationMode", |i| i.enter_initialization_mode(None, 0.0, None)), fmi3Error);
    assert!(last(&log).contains("state Error"), "{}", last(&log));
    assert_eq!(i.guarded("fmi3Reset", |i| i.reset()), fmi3OK);
    assert_eq!(i.state(), MachineState::Instantiated);
    // Get is not allowed in Instantiated, ExitInitializationMode not before Enter, Terminate not before.
    let mut out = [0.0];
    assert_eq!(i.guarded("fmi3GetFloat64", |i| i.get_scalars(&[VR_X], &mut out)), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(i.guarded("fmi3ExitInitializationMode", |i| i.exit_initialization_mode()), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(i.guarded("fmi3Terminate", |i| i.terminate()), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    init(&mut i, None);
    assert_eq!(i.guarded("fmi3EnterInitializationMode", |i| i.enter_initialization_mode(None, 0.0, None)), fmi3Error);
    assert!(last(&log).contains("state StepMode"));
    i.guarded("fmi3Reset", |i| i.reset());
    init(&mut i, None);
    assert_eq!(i.guarded("fmi3Terminate", |i| i.terminate()), fmi3OK);
    assert_eq!(step(&mut i, 0.0, 0.1), fmi3Error);
    assert!(last(&log).contains("state Terminated"));
}

#[test]
fn parameters_follow_the_variability_rules() {
    let log = Log::default();
    let mut i = new_instance(&log);
    init(&mut i, None);
    // Fixed parameter in StepMode: refused, naming variable and state.
    assert_eq!(set(&mut i, &[VR_M], &[3.0]), fmi3Error);
    let m = last(&log);
    assert!(m.contains("m (vr 1)") && m.contains("fixed parameter") && m.contains("StepMode"), "{m}");
    i.guarded("fmi3Reset", |i| i.reset());
    init(&mut i, None);
    // Tunable parameter and input in StepMode: accepted.
    assert_eq!(set(&mut i, &[VR_K, VR_F], &[10.0, 1.0]), fmi3OK);
    assert_eq!(get(&mut i, &[VR_K, VR_F]), vec![10.0, 1.0]);
    // Output: never settable.
    assert_eq!(set(&mut i, &[VR_X], &[1.0]), fmi3Error);
    assert!(last(&log).contains("x (vr 20) is an output"));
}

#[test]
fn bad_values_are_refused_with_expected_actual_and_variable() {
    let log = Log::default();
    let mut i = new_instance(&log);
    assert_eq!(set(&mut i, &[VR_F], &[f64::NAN]), fmi3Error);
    assert!(last(&log).contains("expected a finite value but was NaN for F (vr 10)"), "{}", last(&log));
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(set(&mut i, &[VR_F], &[f64::INFINITY]), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(set(&mut i, &[VR_M], &[-1.0]), fmi3Error);
    assert!(last(&log).contains("expected a value >= 0.000000001 but was -1 for m (vr 1)"), "{}", last(&log));
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(set(&mut i, &[VR_K, VR_F], &[1.0]), fmi3Error);
    assert!(last(&log).contains("expected nValues = 2 but was 1 for vr 2 (k)"), "{}", last(&log));
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(set(&mut i, &[999], &[1.0]), fmi3Error);
    assert!(last(&log).contains("unknown value reference 999"), "{}", last(&log));
    i.guarded("fmi3Reset", |i| i.reset());
    // Wrong type: vr 6 is an Int32.
    assert_eq!(set(&mut i, &[VR_N], &[1.0]), fmi3Error);
    assert!(last(&log).contains("type Float64 but vr 6 (substeps) is of type Int32"), "{}", last(&log));
    i.guarded("fmi3Reset", |i| i.reset());
    // An error in the second value leaves the first untouched (all checked before any is applied).
    assert_eq!(set(&mut i, &[VR_K, VR_F], &[7.0, f64::NAN]), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    init(&mut i, None);
    assert_eq!(get(&mut i, &[VR_K]), vec![50.0]);
}

#[test]
fn int_bool_and_string_round_trip() {
    let log = Log::default();
    let mut i = new_instance(&log);
    assert_eq!(i.guarded("fmi3SetInt32", |i| i.set_scalars(&[VR_N], &[4i32])), fmi3OK);
    assert_eq!(i.guarded("fmi3SetInt32", |i| i.set_scalars(&[VR_N], &[0i32])), fmi3Error);
    i.guarded("fmi3Reset", |i| i.reset());
    assert_eq!(i.guarded("fmi3SetInt32", |i| i.set_scalars(&[VR_N], &[4i32])), fmi3OK);
    assert_eq!(i.guarded("fmi3SetBoolean", |i| i.set_scalars(&[VR_ON], &[false])), fmi3OK);
    assert_eq!(i.guarded("fmi3SetString", |i| i.set_values(&[VR_LABEL], vec![Value::String("abc".into())], VarType::String)), fmi3OK);
    init(&mut i, None);
    let mut n = [0i32];
    let mut b = [true];
    assert_eq!(i.guarded("fmi3GetInt32", |i| i.get_scalars(&[VR_N], &mut n)), fmi3OK);
    assert_eq!(i.guarded("fmi3GetBoolean", |i| i.get_scalars(&[VR_ON], &mut b)), fmi3OK);
    let s = i.get_strings(&[VR_LABEL, VR_NAME], 2).unwrap().iter().map(|c| c.to_str().unwrap().to_string()).collect::<Vec<_>>();
    assert_eq!((n[0], b[0], s), (4, false, vec!["abc".to_string(), "abc-4".to_string()]));
    assert_eq!(i.guarded("fmi3GetFloat32", |i| i.unsupported_type(VarType::Float32, &[VR_X])), fmi3Error);
    assert!(last(&log).contains("type Float32 is not supported"), "{}", last(&log));
}

#[test]
fn instantiation_checks_token_and_name() {
    let log = Log::default();
    let l = log.clone();
    let sink = move || -> railbridge::fmi::LogFn {
        let l = l.clone();
        Box::new(move |s, _c, m| l.lock().unwrap().push((s, m.to_string())))
    };
    let bad = InstantiateArgs { instance_name: Some("a"), token: Some("{wrong}"), ..Default::default() };
    assert!(Instance::instantiate(&UNITS, &bad, Some(sink())).is_none());
    let m = last(&log);
    assert!(m.contains("expected instantiationToken = one of [{test-oscillator-0001} (oscillator)] but was \"{wrong}\""), "{m}");
    let empty = InstantiateArgs { instance_name: Some("  "), token: Some(TOKEN), ..Default::default() };
    assert!(Instance::instantiate(&UNITS, &empty, Some(sink())).is_none());
    assert!(last(&log).contains("non-empty instanceName"));
    let null_name = InstantiateArgs { instance_name: None, token: Some(TOKEN), ..Default::default() };
    assert!(Instance::instantiate(&UNITS, &null_name, Some(sink())).is_none());
    // NULL resourcePath and no logger: tolerated.
    let ok = InstantiateArgs { instance_name: Some("a"), token: Some(TOKEN), ..Default::default() };
    assert!(Instance::instantiate(&UNITS, &ok, None).is_some());
    let ev = InstantiateArgs { event_mode_used: true, ..ok };
    assert!(Instance::instantiate(&UNITS, &ev, Some(sink())).is_none());
    assert!(last(&log).contains("eventModeUsed"));
}

#[test]
fn do_step_checks_point_size_and_stop_time() {
    let log = Log::default();
    let mut i = new_instance(&log);
    init(&mut i, Some(0.5));
    assert_eq!(step(&mut i, 0.1, 0.1), fmi3Error);
    assert!(last(&log).contains("expected currentCommunicationPoint = 0 (within 1e-9) but was 0.1"), "{}", last(&log));
    let reset_init = |i: &mut Instance| {
        i.guarded("fmi3Reset", |i| i.reset());
        init(i, Some(0.5));
    };
    reset_init(&mut i);
    assert_eq!(step(&mut i, 0.0, -0.1), fmi3Error);
    assert!(last(&log).contains("expected communicationStepSize > 0 but was -0.1"));
    reset_init(&mut i);
    assert_eq!(step(&mut i, 0.0, 0.0), fmi3Error);
    reset_init(&mut i);
    assert_eq!(step(&mut i, 0.0, 0.6), fmi3Error);
    assert!(last(&log).contains("<= stopTime = 0.5 but was 0.6"), "{}", last(&log));
    reset_init(&mut i);
    // Up to the stop time exactly, with accumulated rounding, is fine.
    let mut t = 0.0;
    for _ in 0..5 {
        assert_eq!(step(&mut i, t, 0.1), fmi3OK, "{}", last(&log));
        t += 0.1;
    }
    // A point within the tolerance is accepted.
    reset_init(&mut i);
    assert_eq!(step(&mut i, 1e-12, 0.1), fmi3OK);
}

fn run(i: &mut Instance, t0: f64, n: usize, h: f64) -> Vec<[u64; 2]> {
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * h;
            assert_eq!(set(i, &[VR_F], &[(t * 7.0).sin()]), fmi3OK);
            assert_eq!(step(i, t, h), fmi3OK);
            let x = get(i, &[VR_X, VR_V]);
            [x[0].to_bits(), x[1].to_bits()]
        })
        .collect()
}

#[test]
fn fmu_state_round_trip_is_bit_identical_also_serialized() {
    let log = Log::default();
    let mut i = new_instance(&log);
    init(&mut i, None);
    let h = 1e-3;
    run(&mut i, 0.0, 10, h);
    let saved = i.get_fmu_state().unwrap();
    let first = run(&mut i, 10.0 * h, 100, h);
    assert_eq!(i.guarded("fmi3SetFMUState", |i| i.set_fmu_state(&saved)), fmi3OK);
    let again = run(&mut i, 10.0 * h, 100, h);
    assert_eq!(first, again);
    // Serialized into a fresh instance.
    let bytes = saved.serialize();
    let mut j = new_instance(&log);
    let s = j.deserialize_fmu_state(&bytes).unwrap();
    assert_eq!(j.guarded("fmi3SetFMUState", |j| j.set_fmu_state(&s)), fmi3OK);
    assert_eq!(j.state(), MachineState::StepMode);
    assert_eq!(run(&mut j, 10.0 * h, 100, h), first);
    // Garbage and truncated buffers are refused.
    assert!(j.deserialize_fmu_state(&bytes[..bytes.len() - 1]).is_err());
    assert!(j.deserialize_fmu_state(b"garbage").is_err());
    let mut flipped = bytes.clone();
    flipped[40] ^= 0x10;
    assert!(j.deserialize_fmu_state(&flipped).is_err());
    // A state whose model payload is wrong for the model (right envelope) is refused too.
    let bad = saved.with_model(vec![1, 2, 3]).serialize();
    let e = j.deserialize_fmu_state(&bad).unwrap_err();
    assert!(e.contains("the model refused"), "{e}");
    // Restoring out of the Error state.
    assert_eq!(step(&mut i, 99.0, h), fmi3Error);
    assert_eq!(i.guarded("fmi3SetFMUState", |i| i.set_fmu_state(&saved)), fmi3OK);
    assert_eq!(run(&mut i, 10.0 * h, 100, h), first);
}

#[test]
fn panic_in_model_becomes_fatal_and_the_process_survives() {
    let log = Log::default();
    let mut i = new_instance(&log);
    init(&mut i, None);
    assert_eq!(set(&mut i, &[VR_F], &[PANIC_FORCE]), fmi3OK);
    assert_eq!(step(&mut i, 0.0, 0.1), fmi3Fatal);
    let (status, m) = log.lock().unwrap().last().cloned().unwrap();
    assert_eq!(status, fmi3Fatal);
    assert!(m.contains("fmi3DoStep: internal error, the model panicked: test panic inside do_step"), "{m}");
    assert_eq!(i.state(), MachineState::Fatal);
    assert_eq!(i.guarded("fmi3Reset", |i| i.reset()), fmi3Error);
    assert!(last(&log).contains("state Fatal"));
}

#[test]
fn debug_logging_categories() {
    let log = Log::default();
    let mut i = new_instance(&log);
    assert_eq!(i.guarded("fmi3SetDebugLogging", |i| i.set_debug_logging(true, &["logCalls", "logEvents"])), fmi3OK);
    assert_eq!(i.guarded("fmi3SetDebugLogging", |i| i.set_debug_logging(true, &["logNonsense"])), fmi3Error);
    assert!(last(&log).contains("expected a log category in [logStatusError, logStatusWarning, logEvents, logCalls] but was \"logNonsense\""));
    // Events are logged when on, not when off.
    i.guarded("fmi3Reset", |i| i.reset());
    let n = log.lock().unwrap().len();
    i.guarded("fmi3SetDebugLogging", |i| i.set_debug_logging(false, &[]));
    init(&mut i, None);
    assert_eq!(log.lock().unwrap().len(), n);
    i.guarded("fmi3SetDebugLogging", |i| i.set_debug_logging(true, &["logEvents"]));
    i.guarded("fmi3Terminate", |i| i.terminate());
    assert!(last(&log).contains("Terminated"));
}

#[test]
fn two_instances_on_two_threads_match_one_alone() {
    let reference = {
        let log = Log::default();
        let mut i = new_instance(&log);
        init(&mut i, None);
        run(&mut i, 0.0, 2000, 1e-3)
    };
    let threads: Vec<_> = (0..2)
        .map(|_| {
            std::thread::spawn(|| {
                let log = Log::default();
                let mut i = new_instance(&log);
                init(&mut i, None);
                run(&mut i, 0.0, 2000, 1e-3)
            })
        })
        .collect();
    for t in threads {
        assert_eq!(t.join().unwrap(), reference);
    }
}

/// A state the layer made is restored with the identity the model saved it under; a clone keeps it;
/// the same state with its bytes replaced, or serialized and read back, has none (so a model that
/// trusts the identity never takes other bytes for the state it saved). Every save gets a new one.
#[test]
fn a_restore_carries_the_identity_of_the_state_it_was_saved_as() {
    let log: Log = Default::default();
    let mut i = new_instance(&log);
    init(&mut i, None);
    TAGS.with(|t| t.borrow_mut().clear());
    let saved = i.get_fmu_state().unwrap();
    let again = i.get_fmu_state().unwrap();
    let seen = TAGS.with(|t| t.borrow().clone());
    let (Some(a), Some(b)) = (seen[0].1, seen[1].1) else { panic!("saves without identity: {seen:?}") };
    assert_ne!(a, b, "two saves, two identities");
    let same_bytes = saved.with_model(saved.model().to_vec());
    let read_back = i.deserialize_fmu_state(&saved.serialize()).unwrap();
    assert_eq!((&same_bytes, &read_back), (&saved, &saved), "equal content");
    for s in [&saved, &saved.clone(), &same_bytes, &read_back, &again] {
        assert_eq!(i.guarded("fmi3SetFMUState", |i| i.set_fmu_state(s)), fmi3OK);
    }
    let restores: Vec<Option<u64>> = TAGS.with(|t| t.borrow().iter().filter(|e| e.0 == "restore").map(|e| e.1).collect());
    assert_eq!(restores, vec![Some(a), Some(a), None, None, Some(b)]);
}
