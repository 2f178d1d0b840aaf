//! The exported C functions called directly (as an importer would), on the bridge unit: state machine,
//! FMU state slots and serialization, NULL handling, Int32 get/set.
#![allow(unsafe_code)]

use std::ffi::{c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use railbridge::fmi::abi::fmi3Status::{self, *};
use railbridge::fmi::abi::*;
use railbridge::fmi::exports::*;
use railbridge::fmus::bridge::{vr_force, vr_mid, vr_wheelset_x, TOKEN};
use railbridge::interface::Side;

unsafe extern "C" fn collect(env: *mut c_void, _s: fmi3Status, _c: fmi3String, msg: fmi3String) {
    // SAFETY: env is the &Mutex<Vec<String>> passed at instantiation; msg is NUL-terminated.
    let log = unsafe { &*(env as *const Mutex<Vec<String>>) };
    log.lock().unwrap().push(unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned());
}

fn instantiate(log: &Mutex<Vec<String>>, token: &str) -> fmi3Instance {
    let name = CString::new("abi").unwrap();
    let token = CString::new(token).unwrap();
    // SAFETY: valid strings and callback; log outlives the instance in every test.
    unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            1,
            0,
            0,
            null(),
            0,
            log as *const _ as *mut c_void,
            Some(collect),
            None,
        )
    }
}

fn instantiate_in(log: &Mutex<Vec<String>>, token: &str, resources: &str) -> fmi3Instance {
    let name = CString::new("abi").unwrap();
    let token = CString::new(token).unwrap();
    let res = CString::new(resources).unwrap();
    // SAFETY: valid strings and callback; log outlives the instance in every test. loggingOn is the
    // byte 2, which a C host may pass for true.
    unsafe {
        fmi3InstantiateCoSimulation(name.as_ptr(), token.as_ptr(), res.as_ptr(), 0, 2, 0, 0, null(), 0, log as *const _ as *mut c_void, Some(collect), None)
    }
}

fn last(log: &Mutex<Vec<String>>) -> String {
    log.lock().unwrap().last().cloned().unwrap_or_default()
}

struct Step(fmi3Instance, f64);

impl Step {
    fn run(&mut self, n: usize, h: f64) -> Vec<u64> {
        let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        let vrs = [vr_wheelset_x(1), vr_force(1, Side::Left, 2), vr_force(1, Side::Right, 2)];
        let out_vr = [vr_mid(1), vr_mid(3)];
        let mut out = Vec::new();
        for _ in 0..n {
            let t1 = self.1 + h;
            let vals = [50.0 * t1, -1e5, -1.1e5];
            // SAFETY: arrays of the stated lengths; out pointers valid.
            unsafe {
                assert_eq!(fmi3SetFloat64(self.0, vrs.as_ptr(), 3, vals.as_ptr(), 3), fmi3OK);
                assert_eq!(fmi3DoStep(self.0, self.1, h, 0, &mut ev, &mut term, &mut early, &mut last), fmi3OK);
                let mut y = [0.0; 2];
                assert_eq!(fmi3GetFloat64(self.0, out_vr.as_ptr(), 2, y.as_mut_ptr(), 2), fmi3OK);
                out.extend(y.map(f64::to_bits));
            }
            assert!(ev == 0 && term == 0 && early == 0 && last == t1);
            self.1 = t1;
        }
        out
    }
}

fn init(i: fmi3Instance) {
    // SAFETY: i is a live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i), fmi3OK);
    }
}

#[test]
fn version_and_instantiation() {
    // SAFETY: plain calls with valid or NULL arguments.
    unsafe {
        assert_eq!(CStr::from_ptr(fmi3GetVersion()).to_str().unwrap(), "3.0");
        let log = Mutex::new(Vec::new());
        assert!(instantiate(&log, "{wrong}").is_null());
        assert!(last(&log).contains("expected instantiationToken = one of"));
        let i = instantiate(&log, TOKEN);
        assert!(!i.is_null());
        fmi3FreeInstance(i);
        fmi3FreeInstance(null_mut());
        let mut ev = 0u8;
        let mut t = 0.0;
        assert_eq!(fmi3DoStep(null_mut(), 0.0, 1.0, 0, &mut ev, &mut ev, &mut ev, &mut t), fmi3Error);
        let name = CString::new("me").unwrap();
        let tok = CString::new(TOKEN).unwrap();
        let me = fmi3InstantiateModelExchange(name.as_ptr(), tok.as_ptr(), null(), 0, 1, &log as *const _ as *mut c_void, Some(collect));
        assert!(me.is_null());
        assert!(last(&log).contains("fmi3InstantiateModelExchange: not supported"));
    }
}

#[test]
fn state_machine_through_the_abi() {
    let log = Mutex::new(Vec::new());
    let i = instantiate(&log, TOKEN);
    // SAFETY: i is live until freed at the end.
    unsafe {
        assert_eq!(fmi3ExitInitializationMode(i), fmi3Error);
        assert!(last(&log).contains("fmi3ExitInitializationMode: not allowed in state Instantiated"), "{}", last(&log));
        assert_eq!(fmi3Reset(i), fmi3OK);
        // Int32 parameter: set in Instantiated, read back in InitializationMode.
        let vr = [8u32];
        assert_eq!(fmi3SetInt32(i, vr.as_ptr(), 1, [10i32].as_ptr(), 1), fmi3OK);
        assert_eq!(fmi3EnterInitializationMode(i, 0, 0.0, 0.0, 1, 1.0), fmi3OK);
        let mut n = [0i32];
        assert_eq!(fmi3GetInt32(i, vr.as_ptr(), 1, n.as_mut_ptr(), 1), fmi3OK);
        assert_eq!(n[0], 10);
        assert_eq!(fmi3ExitInitializationMode(i), fmi3OK);
        assert_eq!(fmi3SetInt32(i, vr.as_ptr(), 1, [12i32].as_ptr(), 1), fmi3Error);
        assert!(last(&log).contains("span.elements (vr 8) is a fixed parameter"), "{}", last(&log));
        assert_eq!(fmi3Reset(i), fmi3OK);
        init(i);
        assert_eq!(fmi3EnterEventMode(i), fmi3Error);
        assert_eq!(fmi3Reset(i), fmi3OK);
        init(i);
        assert_eq!(fmi3Terminate(i), fmi3OK);
        assert_eq!(fmi3Terminate(i), fmi3Error);
        fmi3FreeInstance(i);
    }
}

#[test]
fn fmu_state_slots_and_serialization() {
    let log = Mutex::new(Vec::new());
    let i = instantiate(&log, TOKEN);
    init(i);
    let mut s = Step(i, 0.0);
    s.run(20, 1e-3);
    // SAFETY: i and the states are live; buffers have the sizes passed.
    unsafe {
        let mut state: fmi3FMUState = null_mut();
        assert_eq!(fmi3GetFMUState(i, &mut state), fmi3OK);
        assert!(!state.is_null());
        let first = s.run(100, 1e-3);
        // Reusing a slot overwrites it in place.
        let mut again_slot = state;
        assert_eq!(fmi3GetFMUState(i, &mut again_slot), fmi3OK);
        assert_eq!(again_slot, state);
        // ... so restoring it now resumes from t = 0.12, not 0.02: re-save the earlier point instead.
        let mut size = 0usize;
        assert_eq!(fmi3SerializedFMUStateSize(i, state, &mut size), fmi3OK);
        let mut small = vec![0u8; size - 1];
        assert_eq!(fmi3SerializeFMUState(i, state, small.as_mut_ptr(), small.len()), fmi3Error);
        assert!(last(&log).contains(&format!("expected size >= {size}")), "{}", last(&log));
        assert_eq!(fmi3SetFMUState(i, state), fmi3OK); // back out of Error to t = 0.12
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(i, state, bytes.as_mut_ptr(), size), fmi3OK);
        let t_saved = s.1;
        let later = s.run(50, 1e-3);

        // A fresh instance, deserialized from the bytes, continues bit-identically.
        let j = instantiate(&log, TOKEN);
        let mut js: fmi3FMUState = null_mut();
        assert_eq!(fmi3DeserializeFMUState(j, bytes.as_ptr(), bytes.len(), &mut js), fmi3OK);
        assert_eq!(fmi3SetFMUState(j, js), fmi3OK);
        let mut sj = Step(j, t_saved);
        assert_eq!(sj.run(50, 1e-3), later);
        assert_eq!(first.len(), 200);

        // Garbage and a flipped byte are refused; the instance survives and can be restored.
        let garbage = b"nonsense";
        assert_eq!(fmi3DeserializeFMUState(j, garbage.as_ptr(), garbage.len(), &mut js), fmi3Error);
        assert!(last(&log).contains("magic"), "{}", last(&log));
        let mut flipped = bytes.clone();
        flipped[size / 2] ^= 4;
        assert_eq!(fmi3DeserializeFMUState(j, flipped.as_ptr(), size, &mut js), fmi3Error);
        assert_eq!(fmi3DeserializeFMUState(j, null(), 10, &mut js), fmi3Error);
        assert_eq!(fmi3SetFMUState(j, js), fmi3OK);

        // Free sets the slot to NULL; freeing NULL is fine.
        assert_eq!(fmi3FreeFMUState(i, &mut state), fmi3OK);
        assert!(state.is_null());
        assert_eq!(fmi3FreeFMUState(i, &mut state), fmi3OK);
        assert_eq!(fmi3FreeFMUState(j, &mut js), fmi3OK);
        fmi3FreeInstance(i);
        fmi3FreeInstance(j);
    }
}

#[test]
fn an_archive_binary_refuses_the_other_units_token() {
    use railbridge::fmi::instance::TOKEN_FILE;
    use railbridge::fmus::train;
    // A resources folder as fmu-build writes it into train.fmu: the archive's own token.
    let dir = std::env::temp_dir().join(format!("railbridge-token-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(TOKEN_FILE), format!("{}\n", train::TOKEN)).unwrap();
    let res = format!("{}/", dir.display());
    let log = Mutex::new(Vec::new());
    let i = instantiate_in(&log, TOKEN, &res);
    assert!(i.is_null(), "train.fmu's binary instantiated the bridge unit");
    let msg = last(&log);
    assert!(
        msg.contains(&format!("expected instantiationToken = {} (unit train", train::TOKEN))
            && msg.contains(&format!("but was {TOKEN} (unit bridge)"))
            && msg.contains(TOKEN_FILE)
            && msg.contains("load bridge.fmu"),
        "{msg}"
    );
    // Its own token is served.
    let i = instantiate_in(&log, train::TOKEN, &res);
    assert!(!i.is_null(), "{}", last(&log));
    // SAFETY: a live instance, freed once.
    unsafe { fmi3FreeInstance(i) };
    // Outside an archive (no token file), every registered unit is served, as before.
    std::fs::remove_file(dir.join(TOKEN_FILE)).unwrap();
    let i = instantiate_in(&log, TOKEN, &res);
    assert!(!i.is_null(), "{}", last(&log));
    // SAFETY: a live instance, freed once.
    unsafe { fmi3FreeInstance(i) };
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn c_bools_other_than_0_and_1_are_read_as_true() {
    let log = Mutex::new(Vec::new());
    let i = instantiate(&log, TOKEN);
    // SAFETY: a live instance; stopTimeDefined is the byte 7 (true for C), the step ends past stop.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i, 0, 0.0, 0.0, 7, 1e-3), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i), fmi3OK);
        let (mut ev, mut term, mut early, mut last_t) = (9u8, 9u8, 9u8, 0.0);
        assert_eq!(fmi3DoStep(i, 0.0, 2e-3, 0, &mut ev, &mut term, &mut early, &mut last_t), fmi3Error);
        assert!(last(&log).contains("stopTime = 0.001"), "{}", last(&log));
        fmi3FreeInstance(i);
    }
}
