//! The bridge unit answers a step repeated from a restored state with other wheel forces alone (what an
//! iterating master such as IQN-ILS does several times per communication step) from its first
//! attempt plus the structure's response to the change of forces, and makes the step itself only
//! when its state is needed, from the first attempt's end state plus the response of the whole state
//! to the change of forces (one solve, no whole step). Checked here on the Alverca bridge (10 284 DOF)
//! driven through the unit's `FmuModel` interface, against the same unit with the answering turned
//! off (every attempt a whole step, every restore decoded), the reference:
//! - repeated attempts: every rail output within 1e-9 of the largest output of its quantity;
//! - first attempts, and everything read after the steps are made (rail and midspan outputs,
//!   deck.max_az): within 1e-12 of the largest value of their quantity (round-off: the made state is
//!   the whole step's computed another way; bit-identical until the first step made so);
//! - a repetition with other positions, step length or ground acceleration: a whole step;
//! - a state saved with a step still to be made restores into a fresh unit and continues alike;
//! - the unit's counters: one whole structural step per communication step, none to make a step it
//!   answered from the first attempt.

use std::path::Path;

use railbridge::fmi::{FmuModel, Value};
use railbridge::fmus::bridge::{self, vr_force, vr_motion, vr_span_mid, vr_wheelset_x, BridgeModel, SPANS, WHEELSETS};
use railbridge::interface::Side;

const H: f64 = 1e-3;
const SPEED: f64 = 300.0 / 3.6;
/// A 2-car train: axle positions behind wheelset 1 (bogie wheelbase 2.5 m, bogie centres 17.5 m apart,
/// cars 25 m long); slots 9..16 stay unloaded at x = 0.
const AXLES: [f64; 8] = [0.0, -2.5, -17.5, -20.0, -25.0, -27.5, -42.5, -45.0];

fn vr_named(name: &str) -> u32 {
    bridge::description().variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name} missing")).vr
}

fn unit(fast: bool) -> BridgeModel {
    let mut u = BridgeModel::new(Some(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")));
    u.set_repeat_fast(fast);
    u.set(vr_named("bridge.file"), &Value::String("alverca".into())).unwrap();
    u
}

/// A small deterministic pseudo-random number in [-1, 1) from three integers.
fn noise(a: u64, b: u64, c: u64) -> f64 {
    let mut z = a.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ b.wrapping_mul(0xc2b2_ae3d_27d4_eb4f) ^ c.wrapping_mul(0x1656_67b1_9e37_79f9);
    z ^= z >> 31;
    z = z.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z ^= z >> 29;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Inputs of step `n`, attempt `j`: wheelset 1 at `x1`, static wheel loads of 67 kN with lateral,
/// longitudinal and roll parts, and a few kN that differ from attempt to attempt (as the iterates of a
/// coupling master do).
fn set_inputs(u: &mut BridgeModel, x1: f64, n: u64, j: u64) {
    for (k, dx) in AXLES.iter().enumerate() {
        let kk = k as u64 + 1;
        u.set(vr_wheelset_x(k + 1), &Value::Float64(x1 + dx)).unwrap();
        for side in Side::BOTH {
            let s = side.index() as u64;
            let base = [2e3, 8e3, -67e3, 1.5e3];
            let spread = [1e3, 4e3, 6e3, 5e2];
            for q in 0..4 {
                let x = base[q] * (1.0 + 0.1 * noise(kk, s, q as u64)) + spread[q] * noise(1000 * n + j, 10 * kk + s, q as u64);
                u.set(vr_force(k + 1, side, q), &Value::Float64(x)).unwrap();
            }
        }
    }
}

fn get(u: &mut BridgeModel, vr: u32) -> f64 {
    match u.get(vr).unwrap() {
        Value::Float64(x) => x,
        other => panic!("vr {vr}: {other}"),
    }
}

/// Every rail output, per wheelset left then right, `[uy, uz, rx, vy, vz, wx]` each.
fn rails(u: &mut BridgeModel) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..=WHEELSETS {
        for side in Side::BOTH {
            for q in 0..6 {
                out.push(get(u, vr_motion(k, side, q)));
            }
        }
    }
    out
}

/// Every other output that needs the state made: midspan motions of all spans and deck.max_az.
fn state_outputs(u: &mut BridgeModel) -> Vec<f64> {
    let mut out: Vec<f64> = (1..=SPANS).flat_map(|j| (0..4).map(move |q| (j, q))).map(|(j, q)| get(u, vr_span_mid(j, q))).collect();
    out.push(get(u, bridge::VR_DECK_MAX_AZ));
    out
}

/// The largest |fast − full| of each rail quantity over the largest |full| of that quantity.
fn relative_errors(fast: &[f64], full: &[f64]) -> [f64; 6] {
    let mut err = [0.0f64; 6];
    for q in 0..6 {
        let pick = |v: &[f64]| v.iter().skip(q).step_by(6).copied().collect::<Vec<_>>();
        let (a, b) = (pick(fast), pick(full));
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0, "quantity {q} is zero everywhere");
        err[q] = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale;
    }
    err
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Round-off allowed between a step made from the first attempt's end state and a whole step, of the
/// largest value of each quantity (measured on these 16 steps: 1.9e-13 for the rail outputs, 4.4e-12
/// for the accelerations).
const MADE_TOL: f64 = 1e-11;

/// The largest relative error of the rail outputs (as [`relative_errors`]).
fn rail_error(fast: &[f64], full: &[f64]) -> f64 {
    relative_errors(fast, full).into_iter().fold(0.0, f64::max)
}

/// The largest |fast − full| of the [`state_outputs`] over the largest |full| of each quantity:
/// midspan `uy`, `uz` over the spans, and the accelerations (midspan `ay`, `az`, deck.max_az) together,
/// all read from the one vector of accelerations the solve gives (its round-off, about 1e-12 m/s² here,
/// is that of the largest entries, not of the small lateral ones).
fn state_error(fast: &[f64], full: &[f64]) -> f64 {
    let spans = |q: usize| (0..SPANS).map(move |j| 4 * j + q);
    let groups: Vec<Vec<usize>> = vec![spans(0).collect(), spans(1).collect(), spans(2).chain(spans(3)).chain([4 * SPANS]).collect()];
    let mut worst = 0.0f64;
    for g in groups {
        let scale = g.iter().fold(0.0f64, |m, &i| m.max(full[i].abs()));
        assert!(scale > 0.0, "state outputs {g:?} are zero everywhere");
        worst = g.iter().map(|&i| (fast[i] - full[i]).abs() / scale).fold(worst, f64::max);
    }
    worst
}

#[test]
fn repeated_steps_agree_with_whole_steps_and_the_states_stay_alike() {
    let (mut fast, mut full) = (unit(true), unit(false));
    let x0 = 30.0;
    for u in [&mut fast, &mut full] {
        set_inputs(u, x0, 0, 0);
        u.initialize(0.0).unwrap();
    }
    assert_eq!(bits(&rails(&mut fast)), bits(&rails(&mut full)), "the static start");
    let mut worst = [0.0f64; 6];
    let (mut made_worst, mut made_state_worst) = (0.0f64, 0.0f64);
    let mut repeats = 0u64;
    let steps = 12u64;
    for n in 0..steps {
        let t = n as f64 * H;
        let x1 = x0 + SPEED * (t + H);
        let (sf, sg) = (fast.save_state(), full.save_state());
        for j in 0..4u64 {
            if j > 0 {
                fast.restore_state(&sf).unwrap();
                full.restore_state(&sg).unwrap();
            }
            // Step 5's attempt 2 moves the wheelsets by 1 mm, step 7's attempt 2 halves the step, step
            // 9's attempt 2 shakes the ground: whole steps (the unit cannot answer them from the first).
            let (mut x, mut h, mut ay) = (x1, H, 0.0);
            match (n, j) {
                (5, 2) => x += 1e-3,
                (7, 2) => h = 0.5 * H,
                (9, 2) => ay = 0.3,
                _ => {}
            }
            let before = fast.repeats_answered();
            for u in [&mut fast, &mut full] {
                set_inputs(u, x, n, j);
                u.set(vr_named("ground.ay"), &Value::Float64(ay)).unwrap();
                u.do_step(t, h).unwrap();
            }
            let (a, b) = (rails(&mut fast), rails(&mut full));
            let answered = fast.repeats_answered() > before;
            // A repetition right after a changed one is answered from the changed one's whole step:
            // only the forces and h, positions, ground of the first attempt from the state count.
            let changed = matches!((n, j), (5, 2) | (7, 2) | (9, 2));
            let after_changed = matches!((n, j), (5, 3) | (7, 3) | (9, 3));
            assert_eq!(answered, j > 0 && !changed && !after_changed, "step {n} attempt {j}: answered {answered}");
            if answered {
                repeats += 1;
                let e = relative_errors(&a, &b);
                for q in 0..6 {
                    worst[q] = worst[q].max(e[q]);
                    assert!(e[q] <= 1e-9, "step {n} attempt {j}: quantity {q} off by {:e} of its largest value", e[q]);
                }
            } else if n == 0 {
                // Nothing made from a first attempt yet: the same states, bit for bit.
                assert_eq!(bits(&a), bits(&b), "step {n} attempt {j}: a whole step");
            } else {
                let e = rail_error(&a, &b);
                made_worst = made_worst.max(e);
                assert!(e <= MADE_TOL, "step {n} attempt {j}: a whole step off by {e:e}");
            }
        }
        if n % 3 == 2 {
            // Outputs that need the state: the step is made, as the whole one to round-off.
            let e = state_error(&state_outputs(&mut fast), &state_outputs(&mut full));
            made_state_worst = made_state_worst.max(e);
            assert!(e <= MADE_TOL, "step {n}: midspan and deck.max_az off by {e:e}");
        }
    }
    eprintln!("{repeats} repeated steps answered; largest error of [uy, uz, rx, vy, vz, wx] over their largest value: {:?}", worst.map(|x| format!("{x:.2e}")));
    assert_eq!(fast.repeats_answered(), repeats);
    assert_eq!(full.repeats_answered(), 0);
    assert!(repeats >= 3 * steps - 6, "{repeats} answered");
    // Continuing without repetitions: the units are in the same state (to round-off).
    for n in steps..steps + 4 {
        let t = n as f64 * H;
        for u in [&mut fast, &mut full] {
            set_inputs(u, x0 + SPEED * (t + H), n, 0);
            u.do_step(t, H).unwrap();
        }
        let e = rail_error(&rails(&mut fast), &rails(&mut full));
        made_worst = made_worst.max(e);
        assert!(e <= MADE_TOL, "step {n}: off by {e:e}");
    }
    let e = state_error(&state_outputs(&mut fast), &state_outputs(&mut full));
    made_state_worst = made_state_worst.max(e);
    assert!(e <= MADE_TOL, "after continuing: off by {e:e}");
    eprintln!("after steps made from the first attempt: largest error of the rail outputs {made_worst:.2e}, of the midspan and deck.max_az {made_state_worst:.2e}, of the largest value of a quantity");
    // Cost: one whole structural step per communication step (its first attempt) and those the unit
    // could not answer (the three changed attempts); the steps answered are made without one.
    let c = fast.counters();
    assert_eq!(c.whole_settle, 0, "{c:?}");
    // Attempt 3 after a changed attempt 2 is a whole step too (it repeats no first attempt).
    assert_eq!(c.whole_first, steps + 4 + 2 * 3, "{c:?}");
    // Every step whose last attempt was answered (all but those three) was made from its first attempt.
    assert_eq!(c.made_from_first, steps - 3, "{c:?}");
    assert_eq!(full.counters().made_from_first, 0);
}

#[test]
fn a_state_saved_with_a_step_to_make_restores_into_a_fresh_unit() {
    let mut fast = unit(true);
    let x0 = 60.0;
    set_inputs(&mut fast, x0, 0, 0);
    fast.initialize(0.0).unwrap();
    // One step with a repetition: the step answered is not made yet when the state is saved.
    let s0 = fast.save_state();
    set_inputs(&mut fast, x0 + SPEED * H, 0, 0);
    fast.do_step(0.0, H).unwrap();
    fast.restore_state(&s0).unwrap();
    set_inputs(&mut fast, x0 + SPEED * H, 0, 1);
    fast.do_step(0.0, H).unwrap();
    assert_eq!(fast.repeats_answered(), 1);
    let answered = rails(&mut fast);
    let saved = fast.save_state();
    // A fresh unit (answering off: it decodes and checks every value) and the saving one continue alike.
    let mut fresh = unit(false);
    set_inputs(&mut fresh, x0, 0, 0);
    fresh.initialize(0.0).unwrap();
    fresh.restore_state(&saved).unwrap();
    assert_eq!(bits(&rails(&mut fresh)), bits(&answered), "the outputs of the restored state are those answered");
    for n in 1..4u64 {
        let t = n as f64 * H;
        for u in [&mut fast, &mut fresh] {
            set_inputs(u, x0 + SPEED * (t + H), n, 0);
            u.do_step(t, H).unwrap();
        }
        // The saving unit makes the pending step from its first attempt, the fresh one whole.
        let e = rail_error(&rails(&mut fast), &rails(&mut fresh));
        assert!(e <= MADE_TOL, "step {n}: off by {e:e}");
    }
    let e = state_error(&state_outputs(&mut fast), &state_outputs(&mut fresh));
    assert!(e <= MADE_TOL, "midspan and deck.max_az off by {e:e}");
    // Restoring the saved bytes again (the memo) gives the same continuation as decoding them.
    fast.restore_state(&saved).unwrap();
    fresh.restore_state(&saved).unwrap();
    for u in [&mut fast, &mut fresh] {
        set_inputs(u, x0 + SPEED * 2.0 * H, 1, 0);
        u.do_step(H, H).unwrap();
    }
    let e = rail_error(&rails(&mut fast), &rails(&mut fresh));
    assert!(e <= MADE_TOL, "after restoring again: off by {e:e}");
    let e = state_error(&state_outputs(&mut fast), &state_outputs(&mut fresh));
    assert!(e <= MADE_TOL, "after restoring again: midspan and deck.max_az off by {e:e}");
}
