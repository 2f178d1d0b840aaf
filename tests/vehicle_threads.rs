//! The cars of a train stepped on several threads give bit for bit the results of the serial run, and
//! the car's evolving state (with its contact tangents) repeats a step bit for bit after a restore.

use railbridge::track::{Irregularity, IrregularitySettings};
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::{TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

fn model(threads: usize) -> TrainModel {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains");
    let def = TrainDefinition::from_file(&dir.join("shinkansen_4car.toml")).unwrap();
    let irr = Arc::new(Irregularity::synthesize(&IrregularitySettings { peak: Some(2.5e-3), seed: 3, ..Default::default() }).unwrap());
    let law = railbridge::vehicle::profile_contact::law_for(&def, None).unwrap();
    let settings = TrainSettings { speed: 300.0 / 3.6, x_start: 100.0, irregularity_ramp: 5.0, threads, ..Default::default() };
    let n = def.cars.len();
    let mut m = TrainModel::new(def, settings, law, Some(irr), vec![None; n]).unwrap();
    let k = m.wheelset_count();
    m.initialize(TrainInputs::zeros(k, n)).unwrap();
    m
}

fn outputs(m: &TrainModel) -> Vec<u64> {
    m.wheelsets().iter().flat_map(|o| [o.q[0], o.q[1], o.y[0], o.y[1], o.pose[0], o.pose[3]]).map(f64::to_bits).collect()
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn parallel_cars_are_bit_identical_to_serial() {
    let (mut serial, mut parallel, mut all) = (model(1), model(2), model(0));
    let (k, n) = (serial.wheelset_count(), serial.car_count());
    for step in 0..150 {
        for m in [&mut serial, &mut parallel, &mut all] {
            m.step(2e-3, TrainInputs::zeros(k, n)).unwrap();
        }
        assert_eq!(outputs(&serial), outputs(&parallel), "2 threads differ at step {step}");
        assert_eq!(outputs(&serial), outputs(&all), "one thread per core differs at step {step}");
    }
    // The run is not trivial: the irregularities move the wheels.
    let y: f64 = serial.wheelsets().iter().map(|o| o.pose[0].abs()).fold(0.0, f64::max);
    assert!(y > 1e-5, "largest lateral wheelset displacement {y}");
    assert_eq!(serial.save_state(), parallel.save_state());
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn a_restored_state_repeats_a_step_bit_for_bit() {
    let mut m = model(1);
    let (k, n) = (m.wheelset_count(), m.car_count());
    for _ in 0..40 {
        m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    }
    let saved = m.save_state();
    let snap = m.snapshot();
    // The state carries the contact tangents the next step starts from.
    let railbridge::vehicle::train::CarState::Full(car) = &saved.cars[0] else { panic!("a full car") };
    assert_eq!(car.tangent.len(), railbridge::vehicle::car::TANGENT_VALUES);
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    let first = (outputs(&m), m.save_state());
    // Another step in between changes the tangents the model holds.
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    m.restore_state(&saved).unwrap();
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    assert_eq!((outputs(&m), m.save_state()), first, "after restore_state");
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    m.restore_snapshot(&snap);
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    assert_eq!((outputs(&m), m.save_state()), first, "after restore_snapshot");
}

#[test]
fn a_state_with_a_bad_tangent_is_refused_naming_it() {
    let mut m = model(1);
    let (k, n) = (m.wheelset_count(), m.car_count());
    m.step(1e-3, TrainInputs::zeros(k, n)).unwrap();
    let good = m.save_state();
    let before = outputs(&m);
    let mut bad = good.clone();
    let railbridge::vehicle::train::CarState::Full(car) = &mut bad.cars[1] else { panic!("a full car") };
    car.tangent[7] = f64::NAN;
    let e = m.restore_state(&bad).unwrap_err().to_string();
    assert!(e.contains("car 2") && e.contains("tangent[7]") && e.contains("finite"), "{e}");
    let railbridge::vehicle::train::CarState::Full(car) = &mut bad.cars[1] else { panic!("a full car") };
    car.tangent.truncate(5);
    let e = m.restore_state(&bad).unwrap_err().to_string();
    assert!(e.contains("tangent") && e.contains("144") && e.contains('5'), "{e}");
    assert_eq!(outputs(&m), before, "a refused state changes nothing");
}
