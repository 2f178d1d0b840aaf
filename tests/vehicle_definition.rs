//! Train files: the shipped definitions load, and bad input gives errors that name the file, the key
//! and the problem.

use railbridge::vehicle::definition::{Car, TrainDefinition};
use std::path::Path;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

fn shinkansen_text() -> String {
    std::fs::read_to_string(shipped_trains_dir().join("shinkansen.toml")).unwrap()
}

fn err(text: &str) -> String {
    TrainDefinition::from_toml_str(text, Path::new("bad_train.toml")).unwrap_err().to_string()
}

#[test]
fn shipped_files_load() {
    let s = TrainDefinition::from_file(&shipped_trains_dir().join("shinkansen.toml")).unwrap();
    assert_eq!(s.cars.len(), 1);
    let Car::Full(c) = &s.cars[0] else { panic!("full car expected") };
    // DATA.md §6 values.
    assert_eq!(c.body.mass, 41750.0);
    assert_eq!(c.bogie.mass, 3040.0);
    assert_eq!(c.wheelset.mass, 1780.0);
    assert_eq!(2.0 * c.primary.kz, 1.18e6);
    assert_eq!(2.0 * c.secondary.kz, 5.3e5);
    assert_eq!(c.wheelset.r0, 0.43);
    // Wheelsets 2.5 m apart within a bogie, bogie centres 17.5 m apart.
    let x = s.wheelset_positions_behind_front();
    assert_eq!(x.len(), 4);
    assert!((x[1] - 2.5).abs() < 1e-12 && (x[2] - 17.5).abs() < 1e-12 && (x[3] - 20.0).abs() < 1e-12);
    let sm = TrainDefinition::from_file(&shipped_trains_dir().join("sprung_mass.toml")).unwrap();
    assert!(matches!(sm.cars[0], Car::SprungMass { .. }));
    let mf = TrainDefinition::from_file(&shipped_trains_dir().join("moving_force.toml")).unwrap();
    assert!(matches!(mf.cars[0], Car::MovingForce { .. }));
}

#[test]
fn count_repeats_cars_and_spacing_follows_lengths() {
    let text = shinkansen_text().replace("count = 1", "count = 4");
    let d = TrainDefinition::from_toml_str(&text, Path::new("four.toml")).unwrap();
    assert_eq!(d.cars.len(), 4);
    assert_eq!(d.wheelset_count(), 16);
    let x = d.wheelset_positions_behind_front();
    // Wheelset 5 is the first of car 2: one car length (25 m) behind wheelset 1.
    assert!((x[4] - 25.0).abs() < 1e-12, "{}", x[4]);
}

#[test]
fn unknown_key_is_named() {
    let m = err(&shinkansen_text().replace("mass = 41750.0", "mass = 41750.0\nmas = 3.0"));
    assert!(m.contains("bad_train.toml") && m.contains("mas"), "{m}");
    assert!(m.contains("unknown field"), "{m}");
}

#[test]
fn missing_mass_is_named() {
    let m = err(&shinkansen_text().replace("mass = 3040.0", ""));
    assert!(m.contains("bad_train.toml") && m.contains("missing field `mass`"), "{m}");
}

#[test]
fn negative_stiffness_is_named() {
    let m = err(&shinkansen_text().replace("ky = 7.5e6", "ky = -7.5e6"));
    assert!(m.contains("bad_train.toml") && m.contains("car[1].primary.ky") && m.contains("-7500000"), "{m}");
}

#[test]
fn inconsistent_geometry_is_named() {
    // Wheelbase longer than the bogie spacing.
    let m = err(&shinkansen_text().replace("half_wheelbase = 1.25", "half_wheelbase = 9.0"));
    assert!(m.contains("car[1].wheelset.half_wheelbase") && m.contains("inconsistent geometry"), "{m}");
    // Car body below its bogies.
    let m = err(&shinkansen_text().replace("height = 1.592", "height = 0.5"));
    assert!(m.contains("car[1].body.height") && m.contains("inconsistent geometry"), "{m}");
    // Car shorter than its outer axles.
    let m = err(&shinkansen_text().replace("length = 25.0", "length = 19.0"));
    assert!(m.contains("car[1].length") && m.contains("20 m apart"), "{m}");
    // Contact points that do not fit the gauge.
    let m = err(&shinkansen_text().replace("contact_half_distance = 0.75", "contact_half_distance = 0.5"));
    assert!(m.contains("contact_half_distance") && m.contains("gauge"), "{m}");
}

#[test]
fn file_errors_name_the_file() {
    let m = TrainDefinition::from_file(Path::new("/nonexistent/train.toml")).unwrap_err().to_string();
    assert!(m.contains("/nonexistent/train.toml"), "{m}");
}
