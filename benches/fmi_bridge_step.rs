//! Cost of one communication step of the bridge unit through the exported C functions, as a master
//! pays it: set all 16 × 9 wheelset inputs and the ground, fmi3DoStep, get all 16 × 12 rail outputs;
//! and the FMU-state calls a fixed-point master makes every iteration (get + set state). Both on the
//! v1 span (`bridge.file` empty) and on the `alverca` FE bridge (10 spans with track, from the
//! resources folder given at instantiation). On alverca also a whole communication step as an
//! iterating master (IQN-ILS) makes it: fmi3GetFMUState, a first attempt and three repetitions with
//! other wheel forces, each after fmi3SetFMUState (the unit answers the repetitions from the first
//! attempt and makes the last one from its end state when the next step needs it).
#![allow(unsafe_code)]

use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};

use criterion::{criterion_group, criterion_main, Criterion};
use railbridge::interface::Side;
use railbridge::fmi::abi::fmi3FMUState;
use railbridge::fmi::abi::fmi3Status::fmi3OK;
use railbridge::fmi::exports::*;
use railbridge::fmi::abi::{fmi3Instance, fmi3ValueReference};
use railbridge::fmus::bridge::{vr_force, vr_motion, vr_wheelset_x, TOKEN, WHEELSETS};

/// `bridge.file`'s value reference (modelDescription/bridge.xml).
const VR_BRIDGE_FILE: u32 = 12;

/// A bridge instance in Step Mode; `file` sets `bridge.file` (resources: the source tree's).
fn instance(file: Option<&str>) -> fmi3Instance {
    let name = CString::new("bench").unwrap();
    let token = CString::new(TOKEN).unwrap();
    let res = CString::new(concat!(env!("CARGO_MANIFEST_DIR"), "/resources/")).unwrap();
    // SAFETY: valid arguments; the instance lives until freed by the caller.
    let inst = unsafe {
        fmi3InstantiateCoSimulation(name.as_ptr(), token.as_ptr(), res.as_ptr(), 0, 0, 0, 0, null(), 0, null_mut(), None, None)
    };
    assert!(!inst.is_null());
    unsafe {
        if let Some(f) = file {
            let f = CString::new(f).unwrap();
            let p: [*const c_char; 1] = [f.as_ptr()];
            assert_eq!(fmi3SetString(inst, &VR_BRIDGE_FILE, 1, p.as_ptr(), 1), fmi3OK);
        }
        assert_eq!(fmi3EnterInitializationMode(inst, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(inst), fmi3OK);
    }
    inst
}

/// Every wheelset's inputs (position, then four force components per wheel) and outputs (six
/// rail-motion components per wheel) by value reference, with their values.
struct Wheelsets {
    in_vr: Vec<fmi3ValueReference>,
    out_vr: Vec<fmi3ValueReference>,
    vals: Vec<f64>,
    out: Vec<f64>,
}

impl Wheelsets {
    fn new() -> Self {
        let mut in_vr = Vec::new();
        let mut out_vr = Vec::new();
        for k in 1..=WHEELSETS {
            in_vr.push(vr_wheelset_x(k));
            for s in [Side::Left, Side::Right] {
                in_vr.extend((0..4).map(|q| vr_force(k, s, q)));
                out_vr.extend((0..6).map(|q| vr_motion(k, s, q)));
            }
        }
        let (vals, out) = (vec![0.0; in_vr.len()], vec![0.0; out_vr.len()]);
        Self { in_vr, out_vr, vals, out }
    }

    /// Set all 144 inputs for the end of the step from `t` by `h` (the train, 16 wheelsets 2.5 m apart
    /// at 80 m/s, restarting at `x0` after `run` metres so that it stays on the bridge; vertical forces
    /// `fz` on the left and right wheels), fmi3DoStep, get all 192 outputs.
    fn attempt(&mut self, inst: fmi3Instance, x0: f64, run: f64, t: f64, h: f64, fz: (f64, f64)) {
        for (k, chunk) in self.vals.chunks_mut(9).enumerate() {
            chunk[0] = x0 + (80.0 * (t + h)) % run + 2.5 * (WHEELSETS - 1 - k) as f64;
            chunk[3] = fz.0;
            chunk[7] = fz.1;
        }
        let (mut a, mut b, mut e, mut last) = (0u8, 0u8, 0u8, 0.0);
        // SAFETY: a live instance; arrays of the lengths passed; out pointers valid.
        unsafe {
            assert_eq!(fmi3SetFloat64(inst, self.in_vr.as_ptr(), self.in_vr.len(), self.vals.as_ptr(), self.vals.len()), fmi3OK);
            assert_eq!(fmi3DoStep(inst, t, h, 0, &mut a, &mut b, &mut e, &mut last), fmi3OK);
            assert_eq!(fmi3GetFloat64(inst, self.out_vr.as_ptr(), self.out_vr.len(), self.out.as_mut_ptr(), self.out.len()), fmi3OK);
        }
    }
}

/// Set all 144 wheelset inputs, fmi3DoStep, get all 192 rail outputs, step after step.
fn step_case(c: &mut Criterion, label: &str, inst: fmi3Instance, x0: f64, run: f64) {
    let mut w = Wheelsets::new();
    let h = 5e-4;
    let mut t = 0.0;
    c.bench_function(label, |bn| {
        bn.iter(|| {
            w.attempt(inst, x0, run, t, h, (-8e4, -8e4));
            t += h;
        })
    });
}

/// One communication step of an iterating master: save the state, then four attempts (set the inputs,
/// fmi3DoStep, get the outputs), the last three after restoring the state and with wheel forces a few
/// kN apart.
fn iterated_case(c: &mut Criterion, label: &str, inst: fmi3Instance, x0: f64, run: f64) {
    let mut w = Wheelsets::new();
    let h = 1e-3;
    let mut t = 0.0;
    let mut state: fmi3FMUState = null_mut();
    c.bench_function(label, |bn| {
        bn.iter(|| {
            // SAFETY: a live instance; the slot is ours.
            unsafe { assert_eq!(fmi3GetFMUState(inst, &mut state), fmi3OK) };
            for attempt in 0..4 {
                if attempt > 0 {
                    // SAFETY: the state was returned by fmi3GetFMUState of this instance.
                    unsafe { assert_eq!(fmi3SetFMUState(inst, state), fmi3OK) };
                }
                w.attempt(inst, x0, run, t, h, (-8e4 + 2e3 * attempt as f64, -8e4 - 1e3 * attempt as f64));
            }
            t += h;
        })
    });
    // SAFETY: the slot was returned by fmi3GetFMUState of this instance.
    unsafe {
        fmi3FreeFMUState(inst, &mut state);
    }
}

fn bench(c: &mut Criterion) {
    let inst = instance(None);
    step_case(c, "bridge: set 144 inputs + fmi3DoStep + get 192 outputs (20 elements, K = 16)", inst, -40.0, 100.0);
    let mut state: fmi3FMUState = null_mut();
    c.bench_function("bridge: fmi3GetFMUState (reused slot) + fmi3SetFMUState", |bn| {
        bn.iter(|| unsafe {
            // SAFETY: live instance; the slot is ours.
            assert_eq!(fmi3GetFMUState(inst, &mut state), fmi3OK);
            assert_eq!(fmi3SetFMUState(inst, state), fmi3OK);
        })
    });
    unsafe {
        fmi3FreeFMUState(inst, &mut state);
        fmi3FreeInstance(inst);
    }
    let fe = instance(Some("alverca"));
    step_case(c, "bridge alverca (FE, 10 spans, track): set 144 inputs + fmi3DoStep + get 192 outputs (K = 16)", fe, 5.0, 150.0);
    let mut state: fmi3FMUState = null_mut();
    c.bench_function("bridge alverca: fmi3GetFMUState (reused slot) + fmi3SetFMUState", |bn| {
        bn.iter(|| unsafe {
            // SAFETY: live instance; the slot is ours.
            assert_eq!(fmi3GetFMUState(fe, &mut state), fmi3OK);
            assert_eq!(fmi3SetFMUState(fe, state), fmi3OK);
        })
    });
    unsafe {
        fmi3FreeFMUState(fe, &mut state);
        fmi3FreeInstance(fe);
    }
    // A fresh instance: the iterated case counts its time from 0, and fmi3DoStep checks the
    // communication point against the instance's time.
    let fe = instance(Some("alverca"));
    iterated_case(c, "bridge alverca: iterated communication step (get state, 4 attempts with set state, K = 16)", fe, 5.0, 150.0);
    unsafe {
        fmi3FreeInstance(fe);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
