//! Lift-off and landing against the Hertz impact solution: a car standing in static equilibrium on
//! rigid rails whose rails drop by h at t = 0; every wheelset leaves its rails, falls and lands.
//!
//! Closed form (per wheelset; two wheels, each N = kh·δ^1.5). In static equilibrium each wheel
//! carries q0 and is compressed δ0 = (q0/kh)^(2/3); the wheelset's weight and the primary preload
//! together are F0 = 2·q0. When the rails drop, the wheel is released at rest, h − δ0 above the rail,
//! and falls under F0 minus the primary spring's loss of preload k_p·s (s its fall; the bogie above
//! hardly moves in the few milliseconds: the fall of 1 mm changes the primary force by 1 % of F0,
//! there is no primary damping in the test car). Work–energy from release to the deepest compression
//! d (velocity zero again):
//!
//! `F0·S − ½·k_p·S² = 2·(2/5)·kh·d^(5/2)`,  `S = h − δ0 + d`,  peak wheel force `F_max = kh·d^(3/2)`.
//!
//! Without gravity and preload during the compression (the textbook Hertz impact, ½·m·v² =
//! (2/5)·K·d^(5/2) with v = √(2·(F0/m)·(h − δ0))) the peak is lower; both are printed.
//! The train model is stepped at 1, 0.5 and 0.25 ms; the peak is the largest wheel force of the first
//! landing over the internal sub-steps (`WheelsetOutput::q_peak`: the model halves its sub-steps
//! around the contact events and through the impact, `vehicle::train::substep`), and the first flight
//! lasts the free-fall time √(2·(h − δ0)·m_w/F0).

use railbridge::interface::RailMotion;
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::{ConicalContact, TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

const H: f64 = 0.001;

fn closed_form(q0: f64, kh: f64, kp: f64) -> (f64, f64) {
    let d0 = (q0 / kh).powf(2.0 / 3.0);
    let f0 = 2.0 * q0;
    let g = |d: f64| {
        let s = H - d0 + d;
        f0 * s - 0.5 * kp * s * s - 0.8 * kh * d.powf(2.5)
    };
    // g > 0 at d = 0, < 0 for large d: bisection.
    let (mut lo, mut hi) = (0.0, 0.01);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if g(m) > 0.0 { lo = m } else { hi = m }
    }
    let d = 0.5 * (lo + hi);
    (kh * d.powf(1.5), d0)
}

fn drop_peak(step: f64) -> (f64, f64, f64, f64) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/drop_car.toml");
    let def = TrainDefinition::from_file(&path).unwrap();
    let law = Arc::new(ConicalContact::typical(0.43, 0.75, 0.15));
    let settings = TrainSettings { speed: 10.0, max_step: step, ..Default::default() };
    let mut m = TrainModel::new(def, settings, law, None, vec![None]).unwrap();
    let n = m.wheelsets().len();
    m.initialize(TrainInputs::zeros(n, 1)).unwrap();
    let q0 = m.q0(0);
    let mut inp = TrainInputs::zeros(n, 1);
    for r in inp.rails.iter_mut() {
        *r = [RailMotion { uz: -H, ..Default::default() }; 2];
    }
    // The first flight: from the first step end without contact to the first with contact again; the
    // peak of the first landing (before the wheel leaves the rail again).
    let (mut peak, mut t_peak, mut t) = (0.0f64, 0.0, 0.0);
    let (mut off, mut on) = (None, None);
    let steps = (0.012 / step).round() as usize;
    for _ in 0..steps {
        m.step(step, inp.clone()).unwrap();
        t += step;
        let w = &m.wheelsets()[0];
        let (q, q_sub) = (w.q[0], w.q_peak[0]);
        if off.is_some() && q_sub > peak {
            peak = q_sub;
            t_peak = t;
        }
        // Lifted: no force at all, over the whole step, and the wheel above its rail.
        if off.is_some() && on.is_none() && q <= 0.0 {
            assert!(q == 0.0 && q_sub == 0.0 && w.dz[0] > 0.0, "step {step}, t {t}: lifted wheel with Q {q} N, peak {q_sub} N, dz {} m", w.dz[0]);
        }
        match (off, on) {
            (None, _) if q <= 0.0 => off = Some(t),
            (Some(_), None) if q > 0.0 => on = Some(t),
            (Some(_), Some(_)) if q <= 0.0 => break,
            _ => {}
        }
    }
    let flight = on.unwrap_or(f64::NAN) - off.unwrap_or(f64::NAN);
    (peak, q0, t_peak, flight)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn landing_peak_against_the_hertz_impact_solution() {
    let kh = ConicalContact::typical(0.43, 0.75, 0.15).kh;
    let kp = 2.0 * 5.9e5;
    let mut rows = Vec::new();
    let wheelset_mass = 1780.0;
    for step in [1e-3, 5e-4, 2.5e-4] {
        let (peak, q0, t_peak, lifted) = drop_peak(step);
        let (f_max, d0) = closed_form(q0, kh, kp);
        // Free fall of h − δ0 under F0 = 2·q0 on the wheelset's mass (the spring's loss, 1 %, left out).
        let t_fall = (2.0 * (H - d0) * wheelset_mass / (2.0 * q0)).sqrt();
        assert!((lifted - t_fall).abs() <= step + 0.02 * t_fall, "step {step}: flight {lifted} s vs free fall {t_fall} s");
        // Textbook form: the fall's kinetic energy alone into the Hertz springs.
        let ke = 2.0 * q0 * (H - d0) - 0.5 * kp * (H - d0).powi(2);
        let f_textbook = kh * (ke / (0.8 * kh)).powf(0.4).powf(1.5);
        eprintln!(
            "step {:.2} ms: peak {:.1} kN at {:.2} ms (flight {:.2} ms); closed form {:.1} kN (without gravity during the compression {:.1} kN); ratio {:.4}; q0 {:.1} kN",
            step * 1e3, peak / 1e3, t_peak * 1e3, lifted * 1e3, f_max / 1e3, f_textbook / 1e3, peak / f_max, q0 / 1e3
        );
        rows.push((step, peak / f_max));
    }
    // Step-end sampling of the 2.3 ms impact without sub-steps gave 0.797, 0.933, 0.974 of the closed
    // form at 1, 0.5, 0.25 ms. With the impact resolved by sub-steps (measured 0.9984, 0.9995, 0.9997)
    // the peak is within 1 % of the closed form at every step, and the three agree within 0.5 %.
    for &(step, ratio) in &rows {
        assert!((ratio - 1.0).abs() < 0.01, "step {step} s: {ratio:.4} of the closed form");
    }
    let (lo, hi) = rows.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(r.1), hi.max(r.1)));
    assert!(hi - lo < 0.005, "peaks at the three steps spread by {:.4} of the closed form: {rows:?}", hi - lo);
}

/// The extreme Volga scenario (examples/seed/volga_extreme.toml: 2-car train, 420 km/h, mean wind
/// 20 m/s, gust peak at span 3) at communication step `step`: a windward wheel lifts off (Q = 0 at
/// every step end over an interval, lifted all along) and lands again, and the run is judged unsafe.
/// Printed: the longest lift-off (wheel, start, duration, largest lift), its landing peak (largest
/// sub-step wheel load `Qpeak` up to 50 ms after the landing), the largest Nadal factor, and the
/// coupling iterations per step through the lift-off and landing against the run's mean.
fn volga_extreme(step: f64) {
    use railbridge::master::coupling::StepReport;
    use railbridge::run::scenario::{run_scenario, PointOptions, ProgressFn, Status};
    use railbridge::scenario::Scenario;
    use std::sync::Mutex;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = Scenario::read(&root.join("examples/seed/volga_extreme.toml")).unwrap();
    s.run.step = step;
    let dir = std::env::temp_dir().join(format!("railbridge-volga-extreme-{}-{}", step * 1e6, std::process::id()));
    let its: Arc<Mutex<Vec<(f64, usize, bool)>>> = Arc::default();
    let sink = its.clone();
    let progress: ProgressFn = Arc::new(move |t: f64, _: f64, r: &StepReport| sink.lock().unwrap().push((t, r.iterations, r.converged)));
    let opts = PointOptions { resources: root.join("resources"), log: Arc::new(|_, _, _, _| {}), progress: Some(progress) };
    let o = run_scenario(&s, &dir, &opts).unwrap_or_else(|e| panic!("the Volga run failed: {e}"));
    let text = std::fs::read_to_string(&o.results).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap_or_else(|| panic!("{n} not recorded"));
    // The longest interval of step ends with Q = 0, over the train's wheels.
    let mut best: Option<(String, usize, usize)> = None;
    for k in 1..=8 {
        for side in ["left", "right"] {
            let q = col(&format!("train.wheelset[{k}].{side}.Q"));
            let mut start = None;
            for (i, r) in rows.iter().enumerate() {
                match (r[q] <= 0.0, start) {
                    (true, None) => start = Some(i),
                    (false, Some(s0)) => {
                        if best.as_ref().map_or(true, |b| i - s0 > b.2 - b.1) {
                            best = Some((format!("wheelset[{k}].{side}"), s0, i));
                        }
                        start = None;
                    }
                    _ => {}
                }
            }
        }
    }
    let (wheel, i0, i1) = best.unwrap_or_else(|| panic!("step {step}: no wheel lifted off"));
    let dz = col(&format!("train.{wheel}.dz"));
    let qp = col(&format!("train.{wheel}.Qpeak"));
    let lift = rows[i0..i1].iter().map(|r| r[dz]).fold(f64::INFINITY, f64::min);
    let height = rows[i0..i1].iter().map(|r| r[dz]).fold(0.0, f64::max);
    let t = |i: usize| rows[i][0];
    let after = rows[i1..].iter().take_while(|r| r[0] <= t(i1) + 0.05).map(|r| r[qp]).fold(0.0, f64::max);
    let overall = (1..=8)
        .flat_map(|k| ["left", "right"].map(|s| col(&format!("train.wheelset[{k}].{s}.Qpeak"))))
        .map(|c| rows.iter().map(|r| r[c]).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let nadal = o.criteria.iter().find(|c| c.criterion.name == "nadal").map(|c| (c.value, c.time, c.signal.clone()));
    let its = its.lock().unwrap();
    let window = |a: f64, b: f64| {
        let v: Vec<usize> = its.iter().filter(|x| x.0 >= a && x.0 <= b).map(|x| x.1).collect();
        (v.iter().sum::<usize>() as f64 / v.len().max(1) as f64, v.iter().copied().max().unwrap_or(0), v.len())
    };
    let (mean_all, max_all, n_all) = window(0.0, f64::INFINITY);
    let (mean_lift, max_lift, n_lift) = window(t(i0) - 0.01, t(i1) + 0.05);
    let unconverged = its.iter().filter(|x| !x.2).count();
    eprintln!(
        "Volga extreme at {:.2} ms: {wheel} lifted from {:.3} s for {:.3} s, up to {:.1} mm (lowest {:.2} mm); landing peak {:.1} kN (largest Qpeak of the run {:.1} kN); max Nadal {nadal:?}; verdict {}",
        step * 1e3, t(i0), t(i1) - t(i0), height * 1e3, lift * 1e3, after / 1e3, overall / 1e3, o.status
    );
    eprintln!(
        "  coupling iterations per step: {mean_all:.2} mean, {max_all} max over {n_all} steps; through the lift-off and landing {mean_lift:.2} mean, {max_lift} max over {n_lift} steps; {unconverged} steps unconverged"
    );
    assert!(t(i1) - t(i0) >= 0.01, "step {step}: {wheel} lifted for only {} s", t(i1) - t(i0));
    // With the profile contact the contact point moves across the tread, so the lift at the nominal
    // contact point (`dz`) need not be positive all along; it is at the top of the flight.
    assert!(height > 0.0, "step {step}: {wheel} has Q = 0 but never rises above its rail (largest dz {height} m)");
    assert!(!matches!(o.status, Status::Safe), "step {step}: judged safe");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: the full Volga crossing (about a minute in release); runs in release")]
fn volga_extreme_lift_off_1ms() {
    volga_extreme(1e-3);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: the full Volga crossing at 0.5 ms (about a minute in release); runs in release")]
fn volga_extreme_lift_off_05ms() {
    volga_extreme(5e-4);
}
