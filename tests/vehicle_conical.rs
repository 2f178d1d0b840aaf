//! Vehicle equations checked with the classical conical wheelset law (closed forms independent of the
//! contact library): static loads, Klingel's kinematic wavelength, stability and smooth-track
//! response.

use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::{ConicalContact, TrainInputs, TrainModel, TrainSettings};
use std::path::Path;
use std::sync::Arc;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

const G: f64 = 9.80665;

fn shinkansen() -> TrainDefinition {
    TrainDefinition::from_file(&shipped_trains_dir().join("shinkansen.toml")).unwrap()
}

fn model(def: TrainDefinition, speed: f64, conicity: f64) -> TrainModel {
    let law = Arc::new(ConicalContact::typical(0.43, 0.75, conicity));
    let settings = TrainSettings {
        speed,
        ..Default::default()
    };
    let n = def.cars.len();
    TrainModel::new(def, settings, law, None, vec![None; n]).unwrap()
}

#[test]
fn static_loads_sum_to_weight_and_equal_q0() {
    let def = shinkansen();
    let weight = (41750.0 + 2.0 * 3040.0 + 4.0 * 1780.0) * G;
    let mut m = model(def, 350.0 / 3.6, 0.15);
    m.initialize(TrainInputs::zeros(4, 1)).unwrap();
    let total: f64 = m.wheelsets().iter().flat_map(|w| w.q).sum();
    eprintln!("static (conical law): ΣQ = {total:.2} N, W = {weight:.2} N");
    assert!((total - weight).abs() < 1e-3 * weight, "ΣQ = {total}, W = {weight}");
    let q0 = weight / 8.0;
    assert!((m.q0(0) - q0).abs() < 1e-9 * q0);
    for w in m.wheelsets() {
        for q in w.q {
            assert!((q - q0).abs() < 1e-3 * q0, "Q = {q}, Q0 = {q0}");
        }
    }
}

/// Klingel: at low speed a wheelset free of longitudinal and lateral suspension oscillates with
/// λ = 2π·√(R0·e/γ).
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn klingel_wavelength_conical() {
    let text = std::fs::read_to_string(shipped_trains_dir().join("shinkansen.toml")).unwrap();
    // Free the wheelsets laterally and in yaw: no longitudinal/lateral primary stiffness or damping.
    let text = text
        .replace("kx = 4.25e7", "kx = 0.0")
        .replace("ky = 7.5e6", "ky = 0.0")
        .replace("cy = 5.0e3", "cy = 0.0");
    let def = TrainDefinition::from_toml_str(&text, Path::new("free.toml")).unwrap();
    let gamma = 0.15;
    let v = 5.0;
    let mut m = model(def, v, gamma);
    m.initialize(TrainInputs::zeros(4, 1)).unwrap();
    {
        let car = m.full_car_mut(0).unwrap();
        car.q[6 * 3 + 1] += 0.002;
    }
    let h = 0.01;
    let mut prev = (0.0, m.full_car(0).unwrap().q[6 * 3 + 1]);
    let mut crossings = vec![];
    for _ in 0..1500 {
        m.step(h, TrainInputs::zeros(4, 1)).unwrap();
        let y = m.full_car(0).unwrap().q[6 * 3 + 1];
        let x = m.time() * v;
        if prev.1 > 0.0 && y <= 0.0 || prev.1 < 0.0 && y >= 0.0 {
            crossings.push(prev.0 + (x - prev.0) * prev.1 / (prev.1 - y));
        }
        prev = (x, y);
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let lambda = 2.0 * half;
    let exact = 2.0 * std::f64::consts::PI * (0.43f64 * 0.75 / gamma).sqrt();
    // The cone's geometric roll φ = γ·y/e adds R0·φ̇ to the lateral creepage of the contact point,
    // which stretches the wavelength by √(1 + R0·γ/e) (Klingel's formula leaves it out).
    let corrected = exact * (1.0 + 0.43 * gamma / 0.75f64).sqrt();
    eprintln!("Klingel (conical law): λ = {lambda:.3} m, Klingel {exact:.3} m, with roll-rate creepage {corrected:.3} m");
    assert!((lambda - exact).abs() < 0.05 * exact, "λ = {lambda} m, Klingel {exact} m");
    assert!((lambda - corrected).abs() < 0.01 * corrected, "λ = {lambda} m, corrected {corrected} m");
}

/// 350 km/h on smooth rigid track: a lateral velocity kick of 0.1 m/s on every wheelset decays.
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn lateral_kick_decays_at_350() {
    let mut m = model(shinkansen(), 350.0 / 3.6, 0.15);
    m.initialize(TrainInputs::zeros(4, 1)).unwrap();
    for w in 0..4 {
        m.full_car_mut(0).unwrap().v[6 * (3 + w) + 1] = 0.1;
    }
    let mut early = 0.0f64;
    let mut late = 0.0f64;
    for i in 0..800 {
        m.step(0.01, TrainInputs::zeros(4, 1)).unwrap();
        let y = (0..4).map(|w| m.full_car(0).unwrap().q[6 * (3 + w) + 1].abs()).fold(0.0, f64::max);
        if i < 50 {
            early = early.max(y);
        }
        if i >= 750 {
            late = late.max(y);
        }
    }
    eprintln!("lateral kick at 350 km/h: max |y| 0–0.5 s {early:.3e} m, 7.5–8 s {late:.3e} m");
    assert!(late < 0.25 * early, "early {early} m, late {late} m");
}
