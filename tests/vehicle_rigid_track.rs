//! Smooth rigid track: a train started in static equilibrium stays there (no dynamic response, every
//! safety factor at its static value); a sprung mass follows the closed-form base-excited oscillator.

use railbridge::interface::RailMotion;
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::{ConicalContact, TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn smooth_track_no_dynamic_response() {
    let def = TrainDefinition::from_file(&shipped_trains_dir().join("shinkansen.toml")).unwrap();
    let law = Arc::new(ConicalContact::typical(0.43, 0.75, 0.15));
    let settings = TrainSettings {
        speed: 350.0 / 3.6,
        ..Default::default()
    };
    let mut m = TrainModel::new(def, settings, law, None, vec![None]).unwrap();
    m.initialize(TrainInputs::zeros(4, 1)).unwrap();
    let q0 = m.q0(0);
    let start: Vec<_> = m.wheelsets().to_vec();
    let static_max = m.maxima();
    let mut dev_q = 0.0f64;
    let mut dev_y = 0.0f64;
    let mut dev_pose = 0.0f64;
    for _ in 0..200 {
        m.step(0.01, TrainInputs::zeros(4, 1)).unwrap();
        for (w, s) in m.wheelsets().iter().zip(&start) {
            for i in 0..2 {
                dev_q = dev_q.max((w.q[i] - s.q[i]).abs());
                dev_y = dev_y.max((w.y[i] - s.y[i]).abs());
            }
            for i in 0..4 {
                dev_pose = dev_pose.max((w.pose[i] - s.pose[i]).abs());
            }
        }
    }
    eprintln!("smooth track, 2 s at 350 km/h: max |ΔQ| {dev_q:.3e} N, |ΔY| {dev_y:.3e} N, pose {dev_pose:.3e}");
    assert!(dev_q < 1e-6 * q0 && dev_y < 1e-6 * q0, "ΔQ {dev_q}, ΔY {dev_y}");
    assert!(dev_pose < 1e-9, "pose drift {dev_pose}");
    let mx = m.maxima();
    // Safety factors stay at their static values: Nadal = the cone's static Y/Q, Prud'homme 0,
    // unloading 0.
    assert!((mx.nadal - static_max.nadal).abs() < 1e-9, "{mx:?} vs {static_max:?}");
    assert!((mx.nadal - 0.15).abs() < 1e-6, "static Nadal of a 0.15 cone: {}", mx.nadal);
    assert!(mx.prudhomme < 1e-9 && mx.unloading.abs() < 1e-6, "{mx:?}");
}

#[test]
fn sprung_mass_follows_base_excitation() {
    // Both rails move vertically as A·sin(ωt); the sprung mass starts in static equilibrium.
    // Relative coordinate r = z − za + Mg/k: r̈ + ωn² r = A ω² sin ωt, r(0) = ṙ(0) = 0, so
    // r = A ω²/(ωn² − ω²)·(sin ωt − (ω/ωn) sin ωn t) and the wheel load is Q = (M g − k r)/2 per rail.
    let def = TrainDefinition::from_file(&shipped_trains_dir().join("sprung_mass.toml")).unwrap();
    let law = Arc::new(ConicalContact::typical(0.43, 0.75, 0.15));
    let settings = TrainSettings {
        speed: 100.0 / 3.6,
        hht_alpha: 0.0,
        max_step: 2e-4,
        ..Default::default()
    };
    let mut m = TrainModel::new(def, settings, law, None, vec![None]).unwrap();
    let (mass, k) = (5750.0f64, 1.595e6f64);
    let wn = (k / mass).sqrt();
    let (a, w) = (0.002, 2.0 * std::f64::consts::PI * 3.0);
    let rail = |t: f64| {
        let r = RailMotion {
            uz: a * (w * t).sin(),
            vz: a * w * (w * t).cos(),
            ..Default::default()
        };
        let mut inp = TrainInputs::zeros(1, 1);
        inp.rails[0] = [r, r];
        inp
    };
    m.initialize(rail(0.0)).unwrap();
    let g = 9.80665;
    let mut worst = 0.0f64;
    let h = 0.002;
    for n in 1..=500 {
        let t = n as f64 * h;
        m.step(h, rail(t)).unwrap();
        let r = a * w * w / (wn * wn - w * w) * ((w * t).sin() - (w / wn) * (wn * t).sin());
        let q = 0.5 * (mass * g - k * r);
        worst = worst.max((m.wheelsets()[0].q[0] - q).abs());
    }
    let amp = (k * a * w * w / (wn * wn - w * w)).abs();
    eprintln!("sprung mass: largest |Q − closed form| {worst:.3e} N (dynamic amplitude ~{amp:.0} N)");
    assert!(worst < 1e-3 * amp, "{worst} vs amplitude {amp}");
}
