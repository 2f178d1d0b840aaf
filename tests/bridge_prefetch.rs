//! The FE bridge solves the influence columns of the rail nodes the wheelsets will reach on a
//! background thread, ahead of need (`SolveOptions::prefetch`). The columns must be those the step
//! would have solved itself, bit for bit, so that no result depends on which thread solved them or
//! when: checked on the Alverca bridge (10 284 DOF) under a 2-car train's wheel loads moving at
//! 300 km/h, in the two uses of the columns (the bridge unit's condensed rail response of a step and
//! its repetitions, and the monolithic reference's end-of-step response), against the same bridge with
//! the background solver off. The background solver must also have done most of the work.

use std::path::Path;

use railbridge::interface::{GroundAcceleration, RailLoad, Side, WheelsetLoad};
use railbridge::structure::{FeBridge, LoadComponent, SolveOptions, StructuralModel};

const H: f64 = 1e-3;
const SPEED: f64 = 300.0 / 3.6;
const AXLES: [f64; 8] = [0.0, -2.5, -17.5, -20.0, -25.0, -27.5, -42.5, -45.0];
const STEPS: usize = 150;

fn bridge(prefetch: bool) -> FeBridge {
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    FeBridge::from_file("alverca", Some(&resources), AXLES.len(), SolveOptions { prefetch, ..SolveOptions::default() }).unwrap()
}

/// Wheel loads of step `n` (leading wheelset at 10 m + V·t), varying a little from step to step.
fn loads(n: usize) -> Vec<WheelsetLoad> {
    let x1 = 10.0 + SPEED * H * n as f64;
    AXLES
        .iter()
        .enumerate()
        .map(|(k, dx)| {
            let wobble = (0.37 * n as f64 + k as f64).sin();
            let rail = |s: f64| RailLoad { fx: 1e3 * wobble, fy: 4e3 * s * wobble, fz: -67e3 + 3e3 * wobble, mx: 5e2 * s };
            WheelsetLoad { x: x1 + dx, rails: [rail(1.0), rail(-1.0)] }
        })
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The bridge unit's use: per step the condensed rail response to the step's forces (formed on the
/// first call of the step, answered on the second with other forces), then the step; returns every
/// value read and the column counters.
fn unit_path(prefetch: bool) -> (Vec<u64>, (u64, u64, u64)) {
    let mut b = bridge(prefetch);
    let mut out = Vec::new();
    for n in 1..=STEPS {
        let start: Vec<f64> = loads(n - 1).iter().map(|l| l.x).collect();
        let seed = loads(n);
        let first = b.end_force_rail_response(H, &start, &seed).unwrap().unwrap();
        let mut other = seed.clone();
        other.iter_mut().for_each(|l| l.rails[0].fz *= 1.01);
        let second = b.end_force_rail_response(H, &start, &other).unwrap().unwrap();
        b.step(H, &seed, GroundAcceleration::default()).unwrap();
        out.extend(bits(&first));
        out.extend(bits(&second));
        for k in 0..AXLES.len() {
            for side in Side::BOTH {
                let m = b.rail_motion(k, side);
                out.extend(bits(&[m.uy, m.uz, m.rx, m.vy, m.vz, m.wx]));
            }
        }
        if prefetch {
            b.wait_for_columns_ahead();
        }
    }
    (out, b.influence_columns_solved())
}

/// The monolithic reference's use: per step the free end state and the response columns of every
/// wheel's vertical and lateral load, then the step.
fn monolithic_path(prefetch: bool) -> (Vec<u64>, (u64, u64, u64)) {
    let mut b = bridge(prefetch);
    let comps: Vec<LoadComponent> = (0..AXLES.len()).flat_map(|k| Side::BOTH.into_iter().flat_map(move |s| [(k, s, 1), (k, s, 2)])).collect();
    let mut out = Vec::new();
    for n in 1..=STEPS {
        let seed = loads(n);
        let positions: Vec<f64> = seed.iter().map(|l| l.x).collect();
        let r = b.end_step_response(H, GroundAcceleration::default(), &positions, &comps).unwrap();
        for c in &r.columns {
            out.extend(bits(c));
        }
        b.step(H, &seed, GroundAcceleration::default()).unwrap();
        if prefetch {
            b.wait_for_columns_ahead();
        }
    }
    (out, b.influence_columns_solved())
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn columns_solved_ahead_give_bit_identical_results() {
    for (name, path) in [("unit", unit_path as fn(bool) -> (Vec<u64>, (u64, u64, u64))), ("monolithic", monolithic_path)] {
        let (on, (solved_on, _, ahead)) = path(true);
        let (off, (solved_off, _, ahead_off)) = path(false);
        eprintln!("{name}: {solved_on} columns with the background solver ({ahead} of them solved ahead), {solved_off} without");
        assert_eq!(on.len(), off.len());
        let differ = on.iter().zip(&off).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{name}: {differ} of {} values differ with the background solver", on.len());
        assert_eq!(ahead_off, 0, "{name}: nothing is solved ahead with the background solver off");
        assert_eq!(solved_on, solved_off, "{name}: the same columns are solved");
        // Those of the first step are solved on the step (nothing was known ahead); after that the
        // leading wheelset's new bays come from the background solver.
        assert!(ahead > 0 && 2 * ahead >= solved_on - first_step_columns(), "{name}: {ahead} of {solved_on} columns solved ahead");
    }
}

/// Columns the first step of the run needs (all wheelsets' bays at once), an upper bound: 16 wheels on
/// at most 2 nodes of 4 loaded DOF each.
fn first_step_columns() -> u64 {
    (AXLES.len() * 2 * 2 * 4) as u64
}
