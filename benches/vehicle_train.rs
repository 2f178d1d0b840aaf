//! Wall time per simulated second of the train model: one car (4 wheelsets, 8 wheels with contact
//! search at every Newton iteration) and a 4-car train, on rigid track at Δt = 1 ms, smooth and with
//! 2.5 mm irregularities. (A 4-car train with the profile contact on 2.5 mm irregularities at 350 km/h
//! is not benchmarked: a step stalls on the S1002/UIC60 contact-point jump beyond the stall tolerance,
//! see docs/train.md.) Each iteration simulates 1 s (100 communication steps of 10 ms, each split
//! into 10 sub-steps of 1 ms).

use criterion::{criterion_group, criterion_main, Criterion};
use railbridge::track::{Irregularity, IrregularitySettings};
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::{ConicalContact, ContactLaw, TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

fn law(def: &TrainDefinition, kind: &str) -> Arc<dyn ContactLaw> {
    match kind {
        "conical" => Arc::new(ConicalContact::typical(0.43, 0.75, 0.15)),
        _ => railbridge::vehicle::profile_contact::law_for(def, None).expect("profile contact"),
    }
}

fn model(file: &str, kind: &str, peak: Option<f64>) -> TrainModel {
    let def = TrainDefinition::from_file(&shipped_trains_dir().join(file)).unwrap();
    let irr = peak.map(|p| {
        Arc::new(Irregularity::synthesize(&IrregularitySettings { peak: Some(p), seed: 5, ..Default::default() }).unwrap())
    });
    let l = law(&def, kind);
    let n = def.cars.len();
    let settings = TrainSettings { speed: 350.0 / 3.6, x_start: 100.0, max_step: 1e-3, ..Default::default() };
    let mut m = TrainModel::new(def, settings, l, irr, vec![None; n]).unwrap();
    let k = m.wheelset_count();
    m.initialize(TrainInputs::zeros(k, n)).unwrap();
    m
}

fn one_second(m: &mut TrainModel) {
    let (k, n) = (m.wheelset_count(), m.car_count());
    for _ in 0..100 {
        m.step(0.01, TrainInputs::zeros(k, n)).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("train_1s_dt1ms");
    g.sample_size(10);
    for (name, file, kind, peak) in [
        ("1car_profiles_smooth", "shinkansen.toml", "profiles", None),
        ("1car_profiles_irregular2.5mm", "shinkansen.toml", "profiles", Some(2.5e-3)),
        ("4car_profiles_smooth", "shinkansen_4car.toml", "profiles", None),
        ("1car_conical_irregular2.5mm", "shinkansen.toml", "conical", Some(2.5e-3)),
        ("4car_conical_irregular2.5mm", "shinkansen_4car.toml", "conical", Some(2.5e-3)),
    ] {
        let base = model(file, kind, peak);
        g.bench_function(name, |b| {
            b.iter_batched(|| base.clone(), |mut m| one_second(&mut m), criterion::BatchSize::LargeInput)
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
