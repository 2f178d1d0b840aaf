//! Fuzzed serialized FMU states of both units, through the instance layer that the C ABI calls: a few
//! thousand mutants per unit (bit flips, byte overwrites, special floats written over parameter
//! values, truncation and extension), the checksum recomputed for half of them so that the unit's own
//! parser and checks are reached. Every mutant must be refused with an error or, if accepted, carry
//! only parameter and input values inside their declared bounds, and the DoStep after it must return
//! (a hang guard waits for each mutant) without a panic and without a non-finite output after OK.
//!
//! Also: a state whose `time_step` is 1e-300 (the hang of issue 12, item 1) is refused naming the
//! variable, its bounds and the value; and a valid `time_step` that would split one communication
//! step into more sub-steps than the unit allows is refused by DoStep instead of running unboundedly.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use railbridge::fmi::abi::fmi3Status;
use railbridge::fmi::state::checksum;
use railbridge::fmi::{Causality, Instance, InstantiateArgs, MachineState, Snapshot, Value, VarType};

/// Mutants per unit.
const MUTANTS: usize = 2000;
/// Communication step of the fuzz runs, s.
const H: f64 = 1e-3;
/// Hang guard: one mutant (deserialize, restore, one DoStep) that has not finished after this long is
/// a hang (a normal one takes milliseconds; this bounds only a never-ending loop).
const HANG_GUARD: Duration = Duration::from_secs(120);

fn resources() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn instance(token: &str, log: &std::sync::Arc<std::sync::Mutex<Vec<String>>>) -> Box<Instance> {
    let res = resources();
    let res = res.to_str().unwrap().to_string();
    let args = InstantiateArgs {
        instance_name: Some("fuzz"),
        token: Some(token),
        resource_path: Some(&res),
        logging_on: true,
        ..Default::default()
    };
    let sink = log.clone();
    let logger: railbridge::fmi::LogFn = Box::new(move |_s, _c, m| sink.lock().unwrap().push(m.to_string()));
    Instance::instantiate(railbridge::registered_units(), &args, Some(logger)).expect("instantiate")
}

/// SplitMix64: a small deterministic generator, so every run fuzzes the same mutants.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

const SPECIALS: [f64; 12] = [1e-300, -1e-300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1.0, 0.0, 5.0, -5.0, 1e-7, 9.3e18];

/// One mutant of `good` (the serialized state, checksum last): `fix` recomputes the checksum.
fn mutate(good: &[u8], floats: &[f64], rng: &mut Rng, fix: bool) -> Vec<u8> {
    let body = good.len() - 8;
    let mut b = good[..body].to_vec();
    match rng.below(6) {
        0 => {
            let i = rng.below(b.len());
            b[i] ^= 1 << rng.below(8);
        }
        1 => {
            let i = rng.below(b.len());
            b[i] = rng.next() as u8;
        }
        2 => {
            let i = rng.below(b.len() - 8);
            b[i..i + 8].copy_from_slice(&SPECIALS[rng.below(SPECIALS.len())].to_le_bytes());
        }
        3 => {
            // Where a parameter's or input's start value is stored, write a special or a random float.
            let x = floats[rng.below(floats.len())].to_le_bytes();
            let spots: Vec<usize> = (0..b.len() - 8).filter(|&i| b[i..i + 8] == x).collect();
            if spots.is_empty() {
                let i = rng.below(b.len());
                b[i] ^= 0x80;
            } else {
                let i = spots[rng.below(spots.len())];
                let y = if rng.below(2) == 0 { SPECIALS[rng.below(SPECIALS.len())] } else { f64::from_bits(rng.next()) };
                b[i..i + 8].copy_from_slice(&y.to_le_bytes());
            }
        }
        4 => {
            let n = 1 + rng.below(16.min(b.len() - 1));
            b.truncate(b.len() - n);
        }
        _ => {
            let i = rng.below(b.len());
            let extra: Vec<u8> = (0..1 + rng.below(9)).map(|_| rng.next() as u8).collect();
            b.splice(i..i, extra);
        }
    }
    let sum = if fix { checksum(&b) } else { u64::from_le_bytes(good[body..].try_into().unwrap()) };
    b.extend(sum.to_le_bytes());
    b
}

#[derive(Debug, Default)]
struct Tally {
    refused_envelope: usize,
    refused_by_unit: usize,
    refused_bounds: usize,
    accepted: usize,
    stepped_ok: usize,
    step_errors: usize,
}

/// Fuzz one unit whose state `good` was saved in Step Mode at time `t`.
fn fuzz(token: &'static str, params: Vec<(u32, Value)>, seed: u64) -> Tally {
    let (tx, rx) = mpsc::channel::<Result<Tally, String>>();
    let (progress_tx, progress_rx) = mpsc::channel::<usize>();
    std::thread::spawn(move || {
        let result = std::panic::catch_unwind(move || {
            let log = Default::default();
            let mut inst = instance(token, &log);
            for (vr, v) in &params {
                let ty = v.var_type();
                assert_eq!(inst.set_values(&[*vr], vec![v.clone()], ty), Ok(fmi3Status::fmi3OK), "setting vr {vr}");
            }
            inst.enter_initialization_mode(None, 0.0, None).unwrap();
            inst.exit_initialization_mode().unwrap();
            inst.do_step(0.0, H).unwrap();
            let good_snapshot = inst.get_fmu_state().unwrap();
            let good = good_snapshot.serialize();
            let desc = inst.description().clone();
            let floats: Vec<f64> = desc
                .variables
                .iter()
                .filter_map(|v| match (&v.start, v.causality) {
                    (Some(Value::Float64(x)), Causality::Parameter) => Some(*x),
                    _ => None,
                })
                .collect();
            let mut rng = Rng(seed);
            let mut tally = Tally::default();
            for m in 0..MUTANTS {
                let bytes = mutate(&good, &floats, &mut rng, m % 2 == 0);
                match inst.deserialize_fmu_state(&bytes) {
                    Err(e) => {
                        if e.contains("the model refused") {
                            tally.refused_by_unit += 1;
                            if e.contains("bounds [") || e.contains("expected a finite value") {
                                tally.refused_bounds += 1;
                            }
                        } else {
                            tally.refused_envelope += 1;
                        }
                    }
                    Ok(s) => {
                        tally.accepted += 1;
                        check_accepted(&mut inst, &s, &good_snapshot, &desc, &mut tally);
                    }
                }
                progress_tx.send(m).unwrap();
            }
            tally
        });
        let _ = tx.send(result.map_err(|p| format!("panic: {:?}", p.downcast_ref::<String>())));
    });
    let mut done = 0;
    loop {
        match progress_rx.recv_timeout(HANG_GUARD) {
            Ok(m) => done = m + 1,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => panic!("{token}: mutant {done} did not return within {HANG_GUARD:?}: a hang"),
        }
    }
    let tally = rx.recv().unwrap().unwrap_or_else(|e| panic!("{token}: crashed after {done} mutants: {e}"));
    assert_eq!(done, MUTANTS);
    tally
}

/// An accepted state: restore it, every parameter and input within its declared bounds, then one step.
fn check_accepted(inst: &mut Instance, s: &Snapshot, good: &Snapshot, desc: &railbridge::fmi::ModelDescription, tally: &mut Tally) {
    inst.set_fmu_state(s).expect("a state that deserialized restores");
    for v in desc.variables.iter().filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input)) {
        let value = match v.var_type {
            VarType::Float64 => {
                let mut out = [0.0];
                inst.get_scalars(&[v.vr], &mut out).unwrap();
                Value::Float64(out[0])
            }
            VarType::Int32 => {
                let mut out = [0i32];
                inst.get_scalars(&[v.vr], &mut out).unwrap();
                Value::Int32(out[0])
            }
            _ => continue,
        };
        if let Err(e) = v.check_value(&value) {
            panic!("accepted a state with a value outside its declared bounds: {e}");
        }
    }
    if s.machine == MachineState::StepMode && s.stop_time.is_none_or(|stop| s.time + H <= stop) {
        match inst.do_step(inst.time(), H) {
            Ok(_) => {
                tally.stepped_ok += 1;
                for v in desc.variables.iter().filter(|v| v.causality == Causality::Output).take(40) {
                    let mut out = [0.0];
                    inst.get_scalars(&[v.vr], &mut out).unwrap();
                    assert!(out[0].is_finite(), "{} = {} after an OK step", v.name, out[0]);
                }
            }
            Err(_) => {
                tally.step_errors += 1;
                // Back to a usable instance for the next mutant.
                inst.set_fmu_state(good).unwrap();
            }
        }
    }
}

#[test]
fn fuzzed_train_states_never_hang_crash_or_carry_out_of_bounds_values() {
    let t = fuzz(railbridge::fmus::train::TOKEN, vec![(3, Value::String("shinkansen".into()))], 0x7a1);
    println!("train: {t:?}");
    assert_eq!(t.refused_envelope + t.refused_by_unit + t.accepted, MUTANTS);
    // The unit's checks were reached and refused out-of-bounds or non-finite values.
    assert!(t.refused_bounds > 20, "{t:?}");
}

#[test]
fn fuzzed_bridge_states_never_hang_crash_or_carry_out_of_bounds_values() {
    let t = fuzz(railbridge::fmus::bridge::TOKEN, vec![], 0xb41d);
    println!("bridge: {t:?}");
    assert_eq!(t.refused_envelope + t.refused_by_unit + t.accepted, MUTANTS);
    assert!(t.refused_bounds > 20, "{t:?}");
}

/// The bytes of `good` with the first stored `from` replaced by `to`, checksum recomputed.
fn replace_float(good: &[u8], from: f64, to: f64) -> Vec<u8> {
    let body = good.len() - 8;
    let mut b = good[..body].to_vec();
    let x = from.to_le_bytes();
    let i = (0..body - 8).find(|&i| b[i..i + 8] == x).expect("value stored in the state");
    b[i..i + 8].copy_from_slice(&to.to_le_bytes());
    let sum = checksum(&b);
    b.extend(sum.to_le_bytes());
    b
}

#[test]
fn a_state_with_time_step_1e_300_is_refused_naming_the_variable_bounds_and_value() {
    let log = Default::default();
    let mut inst = instance(railbridge::fmus::train::TOKEN, &log);
    inst.set_values(&[3], vec![Value::String("moving_force".into())], VarType::String).unwrap();
    inst.enter_initialization_mode(None, 0.0, None).unwrap();
    inst.exit_initialization_mode().unwrap();
    let good = inst.get_fmu_state().unwrap().serialize();
    // time_step's default 1 ms is the first 1e-3 stored (parameters come first, in table order).
    let bad = replace_float(&good, 1e-3, 1e-300);
    let e = inst.deserialize_fmu_state(&bad).unwrap_err();
    assert!(e.contains("time_step (vr 9)") && e.contains("bounds [0.000001, 0.1]") && e.contains("1e-300"), "{e}");
    // The unchanged state still deserializes (the test can tell the two apart).
    assert!(inst.deserialize_fmu_state(&good).is_ok());
}

#[test]
fn a_valid_time_step_cannot_make_do_step_run_unboundedly() {
    let log = Default::default();
    let mut inst = instance(railbridge::fmus::train::TOKEN, &log);
    inst.set_values(&[3], vec![Value::String("moving_force".into())], VarType::String).unwrap();
    inst.set_scalars(&[9], &[1e-6]).unwrap();
    inst.enter_initialization_mode(None, 0.0, None).unwrap();
    inst.exit_initialization_mode().unwrap();
    // 0.5 s / 1 µs = 500 000 sub-steps: more than the unit's limit of 100 000.
    let e = inst.do_step(0.0, 0.5).unwrap_err();
    assert!(e.contains("time_step (vr 9)") && e.contains("500000 sub-steps") && e.contains("100000"), "{e}");
    // 0.05 s is 50 000 sub-steps of a moving force: allowed.
    inst.reset().unwrap();
    inst.set_values(&[3], vec![Value::String("moving_force".into())], VarType::String).unwrap();
    inst.set_scalars(&[9], &[1e-6]).unwrap();
    inst.enter_initialization_mode(None, 0.0, None).unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(inst.do_step(0.0, 0.05), Ok(0.05));
}
