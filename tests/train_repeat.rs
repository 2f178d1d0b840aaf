//! A coupling master repeats a communication step of the train unit from the state it saved (issue 14):
//! the unit then takes two shortcuts, a restore of the bytes it saved last puts back its kept copy
//! (no decoding, no contact evaluation) and every piece of a repeated step (the sub-steps, halved
//! around contact events) starts its Newton iterations where the earlier attempt of the same piece
//! ended, or is answered with that attempt's end when its start and inputs are bit-identical. Both may
//! change a step's result only within the Newton tolerance; this file drives the unit through
//! `FmuModel` as a master does (save, step to rails A, restore, step to rails B, restore, step to B
//! again) and compares it with a fresh unit restored through the decoded path and with a unit never
//! restored. This test's step is made in halved pieces (the sub-step event rule trips on it).
//!
//! Tolerance. A step has converged when the error left in it (the increment the iteration matrix gives
//! for its residual) is below 1e-12 m, on pieces shorter than 1 ms below 1e-12 m times (h / 1 ms)²
//! (`NewtonSettings`), so the answers of two starting points each lie within about 1e-12 m of the exact
//! solution and differ by at most 2e-12 m. Through the wheel-rail contact stiffness of about 1.3e9 N/m
//! that is 0.0026 N of contact force (0.002 N·m of moment with the 0.75 m lever of the contact
//! points); the displacement outputs get 2e-12 m. Factors (Nadal, Prud'homme, unloading) are ratios of
//! forces over loads of about 50 kN: 0.0026 N over 50 kN, doubled, 1e-7.
//! A step of P pieces whose pieces are all warm-started gathers up to P such differences, one per
//! piece, each carried on by the later pieces (the HHT-α scheme does not amplify them over a step):
//! its outputs, and the outputs of the steps after it, are compared within P times the tolerance.

use railbridge::fmi::{Causality, FmuModel, Value};
use railbridge::fmus::train::{self, TrainUnit};
use railbridge::interface::Side;
use railbridge::vehicle::car::CarCounters;
use railbridge::vehicle::train::TrainState;
use std::path::{Path, PathBuf};

const H: f64 = 1e-3;
const FORCE_TOL: f64 = 0.0026;
const MOMENT_TOL: f64 = 0.002;
const DISP_TOL: f64 = 2e-12;
const FACTOR_TOL: f64 = 1e-7;

fn resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

/// The 2-car train at 300 km/h on 4.5 mm irregularities (the Alverca benchmark's train).
fn unit(reuse: bool) -> TrainUnit {
    let mut u = TrainUnit::new(Some(&resources())).with_repeat_reuse(reuse);
    u.set(3, &Value::String("shinkansen_2car".into())).unwrap();
    u.set(1, &Value::Float64(83.3333333333)).unwrap();
    u.set(5, &Value::Float64(0.0045)).unwrap();
    u.initialize(0.0).unwrap();
    u
}

/// Rail motions at time `t` (a travelling deflection with lateral and roll parts, as on a bridge),
/// plus `delta` times a pattern that differs per wheelset and side (a coupling iteration's correction).
fn set_rails(u: &mut TrainUnit, t: f64, delta: f64) {
    let w = 2.0 * std::f64::consts::PI * 3.0;
    for k in 1..=8 {
        let phase = 0.3 * k as f64;
        for side in Side::BOTH {
            let s = side.index() as f64;
            let p = (k as f64 + 2.0 * s).sin();
            let (sn, cs) = ((w * t + phase).sin(), (w * t + phase).cos());
            let values = [
                2e-4 * sn + delta * p,
                -1.5e-3 * (1.0 - cs) + delta * (1.0 + p),
                1e-4 * sn - 0.5 * delta * p,
                2e-4 * w * cs,
                -1.5e-3 * w * sn,
                1e-4 * w * cs,
            ];
            for (q, x) in values.into_iter().enumerate() {
                u.set(train::vr_motion(k, side, q), &Value::Float64(x)).unwrap();
            }
        }
    }
}

/// Every Float64 output, by name.
fn outputs(u: &mut TrainUnit) -> Vec<(String, f64)> {
    train::description()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| match u.get(v.vr).unwrap() {
            Value::Float64(x) => (v.name.clone(), x),
            other => panic!("{}: expected a Float64, found {other}", v.name),
        })
        .collect()
}

/// The tolerance of an output by what it measures (see the file's documentation).
fn tolerance(name: &str) -> f64 {
    let last = name.rsplit('.').next().unwrap();
    match last {
        "Fx" | "Fy" | "Fz" | "Q" | "Qpeak" | "Y" | "Q0" => FORCE_TOL,
        "Mx" => MOMENT_TOL,
        "dy" | "dz" | "x" => DISP_TOL,
        _ => FACTOR_TOL,
    }
}

/// The largest difference of two output lists as a fraction of its tolerance, and where.
fn worst(a: &[(String, f64)], b: &[(String, f64)]) -> (f64, String, f64) {
    a.iter().zip(b).fold((0.0, String::new(), 0.0), |m, ((n, x), (n2, y))| {
        assert_eq!(n, n2);
        let d = (x - y).abs();
        let r = d / tolerance(n);
        if r > m.0 {
            (r, n.clone(), d)
        } else {
            m
        }
    })
}

fn bits(a: &[(String, f64)]) -> Vec<u64> {
    a.iter().map(|(_, x)| x.to_bits()).collect()
}

/// The unit's FMU-state payload (the layout of `fmus::train::TrainUnitState`).
#[derive(serde::Deserialize)]
struct Payload {
    settable: Vec<Value>,
    initialized: bool,
    start_time: f64,
    model: Option<TrainState>,
}

fn payload(bytes: &[u8]) -> Payload {
    let (p, rest) = postcard::take_from_bytes::<Payload>(bytes).expect("a train unit state");
    assert!(rest.is_empty());
    p
}

/// The largest difference of the cars' displacements (m, rad), velocities (scaled by the step: m) and
/// accelerations (scaled by the step squared) of two states.
fn state_difference(a: &[u8], b: &[u8]) -> f64 {
    let (a, b) = (payload(a), payload(b));
    assert_eq!(a.settable, b.settable);
    assert_eq!((a.initialized, a.start_time.to_bits()), (b.initialized, b.start_time.to_bits()));
    let (ma, mb) = (a.model.unwrap(), b.model.unwrap());
    assert_eq!(ma.time.to_bits(), mb.time.to_bits());
    let mut d = 0.0f64;
    for (ca, cb) in ma.cars.iter().zip(&mb.cars) {
        let (railbridge::vehicle::train::CarState::Full(fa), railbridge::vehicle::train::CarState::Full(fb)) = (ca, cb) else {
            panic!("full cars expected")
        };
        for (va, vb, scale) in [(&fa.q, &fb.q, 1.0), (&fa.v, &fb.v, H), (&fa.a, &fb.a, H * H)] {
            for (x, y) in va.iter().zip(vb) {
                d = d.max((x - y).abs() * scale);
            }
        }
    }
    d
}

fn evaluations(u: &mut TrainUnit) -> usize {
    u.model_mut().unwrap().counters().evaluations
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn a_repeated_step_through_the_kept_state_and_warm_start_agrees_with_the_decoded_and_never_restored_paths() {
    // `kept`: the shortcuts on; `never`: steps once per step; `off`: the shortcuts off, the same calls
    // as `kept`.
    let (mut kept, mut never, mut off) = (unit(true), unit(true), unit(false));
    let warm = 40;
    for i in 1..=warm {
        for u in [&mut kept, &mut never, &mut off] {
            set_rails(u, i as f64 * H, 0.0);
            u.do_step((i - 1) as f64 * H, H).unwrap();
        }
    }
    let t = warm as f64 * H;
    let t1 = t + H;
    // Rails A: a correction of 2 µm from rails B, the size of an early coupling iteration's change.
    let delta = 2e-6;
    let saved = kept.save_state();
    let saved_off = off.save_state();
    assert_eq!(saved, saved_off, "the same history gives the same state bytes");
    assert_eq!(saved, never.save_state());

    let counters = |u: &mut TrainUnit| u.model_mut().unwrap().counters();
    let repeat = |u: &mut TrainUnit, saved: &[u8]| {
        let c0 = counters(u);
        set_rails(u, t1, delta);
        u.do_step(t, H).unwrap();
        let a = outputs(u);
        let c1 = counters(u);
        let before = evaluations(u);
        u.restore_state(saved).unwrap();
        let restore_evaluations = evaluations(u) - before;
        set_rails(u, t1, 0.0);
        let c1a = counters(u);
        u.do_step(t, H).unwrap();
        let b1 = outputs(u);
        let c2 = counters(u);
        u.restore_state(saved).unwrap();
        set_rails(u, t1, 0.0);
        u.do_step(t, H).unwrap();
        let b2 = outputs(u);
        let c3 = counters(u);
        (a, b1, b2, restore_evaluations, [c0, c1, c1a, c2, c3])
    };
    let (ka, kb1, kb2, k_eval, kc) = repeat(&mut kept, &saved);
    let (fa, fb1, fb2, f_eval, fc) = repeat(&mut off, &saved_off);
    // Per attempt (A, B, B again): car steps (pieces of the two cars), Newton iterations, warm starts,
    // their iterations and failures, exact repeats, contact evaluations.
    let per = |c: &[CarCounters; 5], i: usize| {
        let (x, y) = match i {
            0 => (c[0], c[1]),
            _ => (c[i + 1], c[i + 2]),
        };
        (y.steps - x.steps, y.iterations - x.iterations, y.warm_starts - x.warm_starts, y.warm_iterations - x.warm_iterations, y.warm_failures - x.warm_failures, y.repeats - x.repeats, y.evaluations - x.evaluations)
    };
    for (name, c) in [("shortcuts on", &kc), ("off", &fc)] {
        for (i, step) in ["A", "B", "B again"].iter().enumerate() {
            let (steps, it, warm, warm_it, fail, rep, ev) = per(c, i);
            eprintln!("{name}, step {step}: {steps} car steps, {it} Newton iterations, {warm} warm starts ({warm_it} iterations, {fail} failed), {rep} exact repeats, {ev} contact evaluations");
        }
    }
    // The shortcuts were taken: no contact evaluation at the kept restore (the decoded one evaluates
    // every wheelset).
    assert_eq!(k_eval, 0, "the kept restore evaluates no contact");
    assert!(f_eval >= 8, "the decoded restore evaluates the contact of every wheelset: {f_eval}");
    // The step is made in pieces (more than one per car), the same pieces with and without shortcuts.
    let (a_steps, a_it, a_warm, _, _, a_rep, _) = per(&kc, 0);
    let (b_steps, b_it, b_warm, b_warm_it, b_fail, b_rep, b_ev) = per(&kc, 1);
    let (c_steps, c_it, _, _, _, c_rep, c_ev) = per(&kc, 2);
    let (fb_steps, fb_it, _, _, _, _, fb_ev) = per(&fc, 1);
    assert!(a_steps > 2 * 4, "the step is made in pieces: {a_steps} car steps for 2 cars");
    assert_eq!((a_steps, a_it, a_warm, a_rep), (per(&fc, 0).0, per(&fc, 0).1, 0, 0), "step A: from the predictor in both");
    // B: (almost) every piece starts from A's attempt of that piece, none fails, none is an exact
    // repeat (the inputs differ), and they need fewer Newton iterations than from the predictor
    // (measured: 458 against 502; 495 against 634 before the tangents took Broyden's secant updates,
    // which made the steps from the predictor converge faster as well) and at least 40 % fewer
    // contact evaluations (they start with the tangents A's end left, made for the pieces' sizes, so
    // refresh them less; measured: 2832 against 5548).
    assert!(10 * b_warm >= 9 * b_steps, "step B: {b_warm} of {b_steps} car steps warm-started");
    assert_eq!((b_fail, b_rep), (0, 0), "step B: warm starts failed / exact repeats");
    assert_eq!(b_warm_it, b_it, "step B: every iteration is a warm-started one's here");
    assert!(b_it < fb_it, "step B: warm-started {b_it} Newton iterations against {fb_it} from the predictor");
    assert!(5 * b_ev <= 3 * fb_ev, "step B: warm-started {b_ev} contact evaluations against {fb_ev} from the predictor");
    // B again: every piece is answered with the attempt of B exactly: no iteration, no evaluation.
    assert_eq!((c_steps, c_rep, c_it, c_ev), (b_steps, b_steps, 0, 0), "step B again: exact repeats of every piece");
    // Off: no shortcut, every attempt iterates from the predictor.
    assert_eq!((fc[4].warm_starts, fc[4].repeats), (0, 0), "off: no shortcut");
    assert_eq!(per(&fc, 2).1, fb_it, "off: B again costs what B did");
    assert_eq!(fb_steps, b_steps, "the same pieces with and without the shortcuts");
    let pieces = (b_steps / 2) as f64;

    // A fresh unit restored through the decoded path, and the unit never restored, step to rails B.
    let mut fresh = TrainUnit::new(Some(&resources()));
    fresh.restore_state(&saved).unwrap();
    set_rails(&mut fresh, t1, 0.0);
    fresh.do_step(t, H).unwrap();
    let db = outputs(&mut fresh);
    set_rails(&mut never, t1, 0.0);
    never.do_step(t, H).unwrap();
    let nb = outputs(&mut never);

    // Exact: the decoded restore repeats the never-restored step bit for bit, the unit with the
    // shortcuts off does too, and its step to A is the kept unit's (both from the predictor); the kept
    // unit's second step to B is its first, exactly.
    assert_eq!(bits(&db), bits(&nb), "decoded restore vs never restored");
    assert_eq!(bits(&fb1), bits(&nb), "shortcuts off vs never restored");
    assert_eq!(bits(&fb2), bits(&nb), "shortcuts off, repeated");
    assert_eq!(bits(&ka), bits(&fa), "first attempt (rails A) from the predictor in both");
    assert_eq!(bits(&kb2), bits(&kb1), "exact repeat");
    // Within the Newton tolerance of each of its pieces: the warm-started step to B.
    let (r, name, d) = worst(&kb1, &nb);
    eprintln!("warm-started step vs predictor: largest difference {d:e} at {name} ({r:.3} of its tolerance, {pieces} pieces)");
    assert!(r <= pieces, "warm-started step differs from the predictor's by {d} at {name} (tolerance {} per piece, {pieces} pieces)", tolerance(&name));
    // And rails A really are another step: the outputs move by far more than the tolerance.
    let (ra, name_a, da) = worst(&ka, &nb);
    eprintln!("rails A vs rails B: largest difference {da:e} at {name_a} ({ra:.0} tolerances)");
    assert!(ra > 100.0);

    // Continuing from there: every unit takes the same further steps.
    let mut largest: f64 = 0.0;
    for i in warm + 2..=warm + 40 {
        for u in [&mut kept, &mut fresh, &mut never] {
            set_rails(u, i as f64 * H, 0.0);
            u.do_step((i - 1) as f64 * H, H).unwrap();
        }
        let (k, n, f) = (outputs(&mut kept), outputs(&mut never), outputs(&mut fresh));
        assert_eq!(bits(&f), bits(&n), "decoded restore vs never restored, step {i}");
        let (r, name, d) = worst(&k, &n);
        assert!(r <= pieces, "step {i}: kept path differs from the never restored by {d} at {name} (tolerance {} per piece, {pieces} pieces)", tolerance(&name));
        largest = largest.max(r);
    }
    let (ks, ns, fs) = (kept.save_state(), never.save_state(), fresh.save_state());
    assert_eq!(fs, ns, "state bytes: decoded restore vs never restored");
    let sd = state_difference(&ks, &ns);
    eprintln!(
        "39 further steps: largest output difference {largest:.3} of its tolerance; state bytes {}, largest state difference {sd:e} m",
        if ks == ns { "equal" } else { "differ" }
    );
    assert!(sd <= pieces * DISP_TOL, "state after continuing: {sd} m apart ({pieces} pieces of {DISP_TOL} m)");
}

#[test]
fn the_repeat_switch_accepts_full_and_reuse_and_refuses_other_values_naming_the_variable() {
    // The only test of this file that sets the variable (the other builds its units with an explicit
    // setting and does not depend on it).
    let var = train::REPEAT_ENV;
    std::env::set_var(var, "full");
    assert!(!train::repeat_reuse_from_env().unwrap());
    assert!((train::UNIT.create)(None).is_ok());
    std::env::set_var(var, "reuse");
    assert!(train::repeat_reuse_from_env().unwrap());
    std::env::set_var(var, "fast");
    let e = train::repeat_reuse_from_env().unwrap_err().to_string();
    assert!(e.contains(var) && e.contains("`full`") && e.contains("`fast`"), "{e}");
    assert!((train::UNIT.create)(None).is_err(), "instantiation refuses an unknown value");
    std::env::remove_var(var);
    assert!(train::repeat_reuse_from_env().unwrap());
}
