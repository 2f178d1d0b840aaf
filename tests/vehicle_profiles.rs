//! The train on rigid track with the contact library (S1002/UIC60 1:40 profiles, tread and flange
//! search, Hertz, Kalker table): static loads, Klingel's wavelength with the equivalent conicity of
//! the contact geometry, stability at 350 km/h, and no response on smooth track.

use railbridge::contact::equivalent_conicity;
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::profile_contact::law_for;
use railbridge::vehicle::{ContactLaw, TrainInputs, TrainModel, TrainSettings};
use railbridge::track::irregularity::{Irregularity, IrregularitySettings};
use std::path::Path;
use std::sync::Arc;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

const G: f64 = 9.80665;

fn model(def: TrainDefinition, speed: f64) -> (TrainModel, Arc<dyn ContactLaw>) {
    let law = law_for(&def, None).unwrap();
    let settings = TrainSettings { speed, ..Default::default() };
    let n = def.cars.len();
    let mut m = TrainModel::new(def, settings, law.clone(), None, vec![None; n]).unwrap();
    let k = m.wheelset_count();
    m.initialize(TrainInputs::zeros(k, n)).unwrap();
    (m, law)
}

fn shinkansen() -> TrainDefinition {
    TrainDefinition::from_file(&shipped_trains_dir().join("shinkansen.toml")).unwrap()
}

#[test]
fn static_loads_with_profiles() {
    let (m, _) = model(shinkansen(), 350.0 / 3.6);
    let weight = (41750.0 + 2.0 * 3040.0 + 4.0 * 1780.0) * G;
    let q0 = weight / 8.0;
    let total: f64 = m.wheelsets().iter().flat_map(|w| w.q).sum();
    let worst = m.wheelsets().iter().flat_map(|w| w.q).map(|q| (q - q0).abs()).fold(0.0, f64::max);
    eprintln!("static (profiles): ΣQ = {total:.2} N, W = {weight:.2} N, largest |Q − Q0| = {worst:.2} N of {q0:.1} N");
    assert!((total - weight).abs() < 1e-3 * weight);
    assert!(worst < 1e-3 * q0);
    // Symmetric car on perfect track: left and right alike, lateral forces cancel per wheelset.
    for w in m.wheelsets() {
        assert!((w.q[0] - w.q[1]).abs() < 1e-6 * q0 && (w.y[0] + w.y[1]).abs() < 1e-6 * q0);
        assert!(w.prudhomme < 1e-6);
    }
}

/// A wheelset free of longitudinal and lateral primary stiffness, shifted by 3 mm at 5 m/s, oscillates
/// with Klingel's wavelength 2π·√(R0·e/γe), γe the equivalent conicity of S1002/UIC60 1:40 at the
/// oscillation's amplitude (harmonic method of EN 15302 on the contact library's rolling-radius
/// difference).
#[test]
fn klingel_wavelength_profiles() {
    let text = std::fs::read_to_string(shipped_trains_dir().join("shinkansen.toml")).unwrap();
    let text = text.replace("kx = 4.25e7", "kx = 0.0").replace("ky = 7.5e6", "ky = 0.0").replace("cy = 5.0e3", "cy = 0.0");
    let def = TrainDefinition::from_toml_str(&text, Path::new("free.toml")).unwrap();
    let v = 5.0;
    let (mut m, law) = model(def, v);
    let q0 = m.q0(0);
    m.full_car_mut(0).unwrap().q[6 * 3 + 1] += 0.003;
    let h = 0.01;
    let mut prev = (0.0, m.full_car(0).unwrap().q[6 * 3 + 1]);
    let mut crossings = vec![];
    let mut peaks = vec![];
    let mut peak = 0.0f64;
    for _ in 0..1000 {
        m.step(h, TrainInputs::zeros(4, 1)).unwrap();
        let y = m.full_car(0).unwrap().q[6 * 3 + 1];
        let x = m.time() * v;
        peak = peak.max(y.abs());
        if prev.1 > 0.0 && y <= 0.0 || prev.1 < 0.0 && y >= 0.0 {
            crossings.push(prev.0 + (x - prev.0) * prev.1 / (prev.1 - y));
            peaks.push(peak);
            peak = 0.0;
        }
        prev = (x, y);
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let lambda = 2.0 * half;
    let amplitude = peaks[1..].iter().sum::<f64>() / (peaks.len() - 1) as f64;
    let ys: Vec<f64> = (-45..=45).map(|i| i as f64 * 1e-4).collect();
    let dr: Vec<f64> = ys.iter().map(|&y| law.rolling_radius_difference(y, q0).unwrap()).collect();
    let gamma = equivalent_conicity(&ys, &dr, amplitude).unwrap();
    let exact = 2.0 * std::f64::consts::PI * (0.43 * 0.75 / gamma).sqrt();
    eprintln!("Klingel (profiles): λ = {lambda:.3} m at amplitude {:.2} mm, γe = {gamma:.4}, 2π√(R0·e/γe) = {exact:.3} m, ratio {:.3}",
        amplitude * 1e3, lambda / exact);
    assert!((lambda - exact).abs() < 0.05 * exact, "λ = {lambda} m, Klingel {exact} m (γe {gamma})");
}

#[test]
fn lateral_kick_decays_at_350_profiles() {
    let (mut m, _) = model(shinkansen(), 350.0 / 3.6);
    for w in 0..4 {
        m.full_car_mut(0).unwrap().v[6 * (3 + w) + 1] = 0.1;
    }
    let mut early = 0.0f64;
    let mut late = 0.0f64;
    for i in 0..400 {
        m.step(0.01, TrainInputs::zeros(4, 1)).unwrap();
        let y = (0..4).map(|w| m.full_car(0).unwrap().q[6 * (3 + w) + 1].abs()).fold(0.0, f64::max);
        if i < 50 {
            early = early.max(y);
        }
        if i >= 350 {
            late = late.max(y);
        }
    }
    eprintln!("lateral kick at 350 km/h (profiles): max |y| 0–0.5 s {early:.3e} m, 3.5–4 s {late:.3e} m, steps accepted at contact jumps: {}",
        m.full_car(0).unwrap().stalled_steps);
    assert!(late < 0.05 * early, "early {early} m, late {late} m");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn smooth_track_static_safety_profiles() {
    let (mut m, _) = model(shinkansen(), 350.0 / 3.6);
    let start: Vec<_> = m.wheelsets().to_vec();
    let static_max = m.maxima();
    let q0 = m.q0(0);
    let mut dev = 0.0f64;
    for _ in 0..100 {
        m.step(0.01, TrainInputs::zeros(4, 1)).unwrap();
        for (w, s) in m.wheelsets().iter().zip(&start) {
            for i in 0..2 {
                dev = dev.max((w.q[i] - s.q[i]).abs()).max((w.y[i] - s.y[i]).abs());
            }
        }
    }
    let mx = m.maxima();
    eprintln!("smooth track (profiles), 1 s at 350 km/h: max |ΔQ|,|ΔY| {dev:.3e} N; static maxima {static_max:?}, after {mx:?}");
    assert!(dev < 1e-4 * q0, "{dev}");
    assert!((mx.nadal - static_max.nadal).abs() < 1e-6 && (mx.prudhomme - static_max.prudhomme).abs() < 1e-6);
    assert!((mx.unloading - static_max.unloading).abs() < 1e-6 && mx.unloading < 1e-3);
}

/// 300 km/h over synthetic irregularities at the regular-operation and alert peaks (2.5, 4.5 mm): the
/// contact forces are a smooth function of the pose, so every Newton step converges to its 1e-9
/// tolerance (before one connected conformal overlap was counted once, 83 and 60 of the 1500 steps
/// stalled at contact jumps).
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn irregular_track_newton_converges_profiles() {
    for peak in [0.0025, 0.0045] {
        let def = shinkansen();
        let law = law_for(&def, None).unwrap();
        let irr = Irregularity::synthesize(&IrregularitySettings { peak: Some(peak), ..Default::default() }).unwrap();
        let settings = TrainSettings { speed: 300.0 / 3.6, ..Default::default() };
        let mut m = TrainModel::new(def, settings, law, Some(Arc::new(irr)), vec![None]).unwrap();
        m.initialize(TrainInputs::zeros(4, 1)).unwrap();
        for _ in 0..1500 {
            m.step(0.001, TrainInputs::zeros(4, 1)).unwrap();
        }
        let stalled = m.full_car(0).unwrap().stalled_steps;
        eprintln!("irregular track {:.1} mm at 300 km/h, 1.5 s: {stalled} stalled steps", peak * 1e3);
        assert_eq!(stalled, 0, "peak {peak} m");
    }
}
