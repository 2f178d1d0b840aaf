//! Recorded accelerograms: a hand-written PEER NGA AT2 file (in both header forms) and a CSV are read
//! sample by sample, scaled to a PGA and to the target spectrum's mean over a period band, and used in
//! a scenario; malformed files are refused naming file, line and what was expected.

use railbridge::datafile::accelerogram::{parse_at2, parse_csv, read_accelerogram, AccelerationUnit, STANDARD_GRAVITY};
use railbridge::loads::seismic::{arias_time, pga_scale_factor, response_spectrum, spectrum_scale_factor, ElasticSpectrum};
use railbridge::scenario::Scenario;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// The samples of `tests/data/record_hand.AT2`, in g, as written in the file.
const HAND_G: [f64; 12] = [0.0, 0.01, -0.02, 0.05, -0.1, 0.02, 0.0, -0.03, 0.04, -0.01, 0.005, 0.0];

#[test]
fn hand_written_at2_is_read_sample_by_sample_in_both_header_forms() {
    for name in ["record_hand.AT2", "record_hand_old.AT2"] {
        let r = read_accelerogram(&data(name), AccelerationUnit::MetresPerSecondSquared).unwrap();
        assert_eq!(r.dt, 0.01, "{name}");
        assert_eq!(r.acc.len(), 12, "{name}");
        for (a, g) in r.acc.iter().zip(HAND_G) {
            // g × 9.80665 m/s², to the last bit of the product.
            assert!((a - g * 9.80665).abs() <= 1e-15, "{name}: {a} vs {}", g * 9.80665);
        }
        assert!(r.title.contains("HAND-WRITTEN TEST RECORD"), "{}", r.title);
    }
    // The CSV holds the same samples in m/s² from t = 2 s: the record starts at its first row.
    let c = read_accelerogram(&data("record_hand.csv"), AccelerationUnit::MetresPerSecondSquared).unwrap();
    assert!((c.dt - 0.01).abs() < 1e-12, "{}", c.dt);
    let a = read_accelerogram(&data("record_hand.AT2"), AccelerationUnit::G).unwrap();
    for (x, y) in c.acc.iter().zip(&a.acc) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

#[test]
fn scaling_to_pga_and_to_the_spectrum() {
    let r = read_accelerogram(&data("record_hand.AT2"), AccelerationUnit::G).unwrap();
    // By hand: the peak is 0.1 g, so scaling to 1.05 m/s² maps a sample of x g to x/0.1 × 1.05 m/s².
    let k = pga_scale_factor(&r.acc, 1.05).unwrap();
    assert!((k - 1.05 / (0.1 * STANDARD_GRAVITY)).abs() < 1e-15);
    let want = [0.0, 0.105, -0.21, 0.525, -1.05, 0.21, 0.0, -0.315, 0.42, -0.105, 0.0525, 0.0];
    for (a, w) in r.acc.iter().zip(want) {
        assert!((a * k - w).abs() < 1e-12, "{} vs {w}", a * k);
    }
    // Spectrum scaling: the mean of the target over the band (EN 1998-1 type 1 ground A, written out
    // here: 2.5·ag up to T_C = 0.4 s, 2.5·ag·0.4/T up to T_D = 2 s) over 40 periods evenly spaced in
    // log T from 0.2 to 2 s, divided by the record's mean spectral value over the same periods.
    let ag = 1.05;
    let periods: Vec<f64> = (0..40).map(|i| 0.2 * 10f64.powf(i as f64 / 39.0)).collect();
    let target_mean = periods.iter().map(|&t| if t <= 0.4 { 2.5 * ag } else { 2.5 * ag * 0.4 / t }).sum::<f64>() / 40.0;
    // A longer record: the hand samples repeated with a decaying sign pattern, 10 s at 0.01 s.
    let long: Vec<f64> = (0..1000).map(|i| r.acc[i % 12] * (1.0 - i as f64 / 1000.0)).collect();
    let s = spectrum_scale_factor(&long, 0.01, &ElasticSpectrum::type1_ground_a(ag), (0.2, 2.0)).unwrap();
    let got_mean = response_spectrum(&long, 0.01, &periods, 0.05).iter().sum::<f64>() / 40.0;
    assert!((s * got_mean / target_mean - 1.0).abs() < 1e-12, "scaled mean {} vs target {target_mean}", s * got_mean);
    // The band must be resolved by the samples (≥ 10·dt).
    let e = spectrum_scale_factor(&long, 0.01, &ElasticSpectrum::type1_ground_a(ag), (0.05, 2.0)).unwrap_err().to_string();
    assert!(e.contains("band.from") && e.contains("10 × the record's time step"), "{e}");
}

#[test]
fn arias_time_by_hand() {
    // Constant |a| = 1: the Arias intensity grows linearly, so 5 % of it is reached at 5 % of the
    // duration (999 steps of 0.01 s: 0.4995 s) and 95 % at 9.4905 s.
    let acc = vec![1.0; 1000];
    assert!((arias_time(&acc, 0.01, 0.05) - 0.4995).abs() < 1e-12);
    assert!((arias_time(&acc, 0.01, 0.95) - 9.4905).abs() < 1e-9);
}

#[test]
fn a_scenario_uses_the_scaled_record() {
    let s = Scenario::read(&data("record_scenario.toml")).unwrap();
    let dir = std::env::temp_dir().join(format!("railbridge-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = s.prepare(&dir, &Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")).unwrap();
    let text = std::fs::read_to_string(&p.inputs[0]).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,ground.ay"));
    // The delay of 0.5 s: a zero at t = 0, then the record from t = 0.5 s.
    assert_eq!(lines.next(), Some("0,0"));
    let want = [0.0, 0.105, -0.21, 0.525, -1.05, 0.21, 0.0, -0.315, 0.42, -0.105, 0.0525, 0.0];
    let rows: Vec<(f64, f64)> = lines.map(|l| {
        let (t, a) = l.split_once(',').unwrap();
        (t.parse().unwrap(), a.parse().unwrap())
    }).collect();
    assert_eq!(rows.len(), 12);
    for (i, ((t, a), w)) in rows.iter().zip(want).enumerate() {
        assert!((t - (0.5 + 0.01 * i as f64)).abs() < 1e-12 && (a - w).abs() < 1e-12, "row {i}: {t}, {a} vs {w}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn at2(body: &str) -> String {
    format!("PEER NGA STRONG MOTION DATABASE RECORD\nTEST\n{body}")
}

#[test]
fn malformed_records_are_refused_with_file_line_and_expectation() {
    let e = |r: Result<_, railbridge::datafile::FieldError>| r.map(|_: railbridge::datafile::accelerogram::RecordedAccelerogram| ()).unwrap_err().to_string();
    let units = e(parse_at2(&at2("VELOCITY TIME SERIES IN UNITS OF CM/S\nNPTS= 2, DT= .01 SEC\n0 0\n"), "v.AT2"));
    assert!(units.starts_with("v.AT2: line 3: expected `ACCELERATION TIME SERIES IN UNITS OF G`"), "{units}");
    let npts = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nPOINTS 2 STEP .01\n0 0\n"), "n.AT2"));
    assert!(npts.starts_with("n.AT2: line 4: expected the number of samples and the time step"), "{npts}");
    let dt = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 2, DT= -.01 SEC\n0 0\n"), "d.AT2"));
    assert!(dt.contains("line 4: expected DT in (0, 1] s, found -0.01"), "{dt}");
    let short = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 5, DT= .01 SEC\n0 .1\n.2\n"), "s.AT2"));
    assert_eq!(short, "s.AT2: line 6: expected NPTS = 5 samples, found 3 samples at the end of the file");
    let long = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 2, DT= .01 SEC\n0 .1\n.2\n"), "l.AT2"));
    assert!(long.starts_with("l.AT2: line 6: expected no more than NPTS = 2 samples"), "{long}");
    let token = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 3, DT= .01 SEC\n0 .1x .2\n"), "t.AT2"));
    assert_eq!(token, "t.AT2: line 5: expected an acceleration in g (a number), found `.1x`");
    let huge = e(parse_at2(&at2("ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 2, DT= .01 SEC\n0 98.1\n"), "h.AT2"));
    assert!(huge.contains("line 5: expected an acceleration of at most 10 g"), "{huge}");
    let header = e(parse_at2("PEER\nTEST\n", "x.AT2"));
    assert!(header.starts_with("x.AT2: line 3: expected the four header lines"), "{header}");
    let m = AccelerationUnit::MetresPerSecondSquared;
    let step = e(parse_csv("time,a\n0,0\n0.01,1\n0.03,2\n0.04,0\n", "c.csv", m));
    assert!(step.starts_with("c.csv: line 4: expected a constant time step"), "{step}");
    let fields = e(parse_csv("0,0\n0.01,1,2\n", "c.csv", m));
    assert_eq!(fields, "c.csv: line 2: expected two fields: time (s), acceleration, found 3 fields in `0.01,1,2`");
    let value = e(parse_csv("0,0\n0.01,abc\n", "c.csv", m));
    assert_eq!(value, "c.csv: line 2: expected an acceleration in m/s2 (a number), found `abc`");
    let rows = e(parse_csv("time,a\n0,0\n", "c.csv", m));
    assert!(rows.contains("expected at least two rows"), "{rows}");
    let back = e(parse_csv("0,0\n0.01,1\n0.005,2\n", "c.csv", m));
    assert_eq!(back, "c.csv: line 3: expected a time after 0.01 s (increasing), found 0.005 s");
}

#[test]
fn record_keys_are_strict() {
    let base = "[train]\nfile = \"shinkansen\"\nspeed_kmh = 300\n[bridge]\nlength = 21\n[earthquake]\nag = 1.0\n";
    let dir = data("");
    let e = |extra: &str| Scenario::parse_in(&format!("{base}{extra}"), "s.toml", Some(&dir)).unwrap_err().to_string();
    assert_eq!(e("record = \"record_hand.AT2\"\n"), "s.toml: earthquake.record: expected scale_to_pga = true or scale_to_spectrum = { from, to } with it but got neither");
    assert!(e("record = \"record_hand.AT2\"\nscale_to_pga = true\nscale_to_spectrum = { from = 0.2, to = 2 }\n").contains("not both"));
    assert!(e("record = \"record_hand.AT2\"\nscale_to_pga = true\nseed = 3\n").starts_with("s.toml: earthquake.seed: expected no seed with earthquake.record"));
    assert!(e("record = \"record_hand.csv\"\nscale_to_pga = true\n").starts_with("s.toml: earthquake.record_units: expected \"g\" or \"m/s2\" for a CSV record"));
    assert!(e("record = \"record_hand.AT2\"\nscale_to_pga = true\nrecord_units = \"m/s2\"\n").contains("AT2 files are in g"));
    assert!(e("scale_to_pga = true\n").starts_with("s.toml: earthquake.scale_to_pga: expected earthquake.record"));
    assert!(e("record = \"record_hand.AT2\"\nscale_to_spectrum = { from = 0.2, upto = 2 }\n").contains("unknown field `upto`"));
    let missing = e("record = \"nowhere.AT2\"\nscale_to_pga = true\n");
    assert!(missing.starts_with("s.toml: earthquake.record: ") && missing.contains("nowhere.AT2"), "{missing}");
    // A CSV record in m/s² reads; its strong motion places the train.
    let s = Scenario::parse_in(&format!("{base}record = \"record_hand.csv\"\nrecord_units = \"m/s2\"\nscale_to_spectrum = {{ from = 0.1, to = 0.11 }}\nstrong_motion_on_bridge = true\n"), "s.toml", Some(&dir)).unwrap();
    let r = s.earthquake.as_ref().unwrap().loaded.as_ref().unwrap();
    let t5 = arias_time(&r.acc, r.dt, 0.05);
    assert!((s.x_start() + s.speed() * t5).abs() < 1e-9, "{} vs {}", s.x_start(), -s.speed() * t5);
}
