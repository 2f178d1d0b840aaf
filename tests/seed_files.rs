//! Every scenario and sweep file in `examples/seed/` parses, and its key values are the seed paper's
//! (`../shared/reference/lateral-train-structure-interaction.md`): Table 1's PGAs, Tables 2 and 3's
//! speeds and tracks, §4.4's Volga scenario. A file without an expectation here fails the test, so a
//! new seed file gets checked too.

use railbridge::scenario::sweep::{IntensityKind, Sweep};
use railbridge::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Table 1: PGA (m/s²) of the return periods 95, 150, 225, 310 years.
const TABLE1_PGA: [f64; 4] = [0.862, 1.050, 1.250, 1.420];
/// Track peaks (m): regular operation limit and EN 13848-5 alert limit (paper §3.3).
const REGULAR: f64 = 0.0025;
const ALERT: f64 = 0.0045;

fn seed_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/seed")
}

/// The base scenario of an Alverca earthquake file: the 10-span viaduct, the 2-car Shinkansen-type
/// train, a lateral type-1 ground-A earthquake with the train on the viaduct during the strong motion.
fn check_alverca(s: &Scenario, track: f64) {
    assert_eq!(s.bridge.file.as_deref(), Some("alverca"));
    let spans = s.spans(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")).unwrap();
    assert_eq!(spans, vec![21.0; 10], "10 spans of 21 m");
    assert_eq!(s.train.file, "shinkansen_2car");
    assert_eq!(s.track.irregularity_peak, track);
    let e = s.earthquake.as_ref().expect("an [earthquake]");
    assert_eq!((e.spectrum_type, e.direction.as_str(), e.strong_motion_on_bridge), (1, "y", true));
    assert!(s.wind.is_none());
}

fn check_volga(s: &Scenario) {
    assert_eq!(s.bridge.file.as_deref(), Some("volga"));
    let spans = s.spans(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")).unwrap();
    assert_eq!(spans, vec![98.0, 190.0, 190.0, 98.0], "98 + 2 x 190 + 98 m");
    assert_eq!(s.train.file, "shinkansen_2car");
    assert_eq!(s.track.irregularity_peak, ALERT);
    let w = s.wind.as_ref().expect("a [wind]");
    assert_eq!((w.peak_span, w.cars), (3, 2), "gust peak at the midspan of span 3, wind on both cars");
    assert!(w.ramp > 0.0, "the wind rises from zero as the train enters");
    // 34 m/s peak for a mean of 20 m/s (paper §4.4).
    let g = w.gust(0.0, 0.0);
    assert!((g.peak() / g.mean - 1.70).abs() < 1e-3, "{}", g.peak() / g.mean);
    assert!(s.earthquake.is_none());
}

fn check_sweep(name: &str, w: &Sweep) {
    let ag_axis = |w: &Sweep| {
        let a = w.intensity.as_ref().expect("an intensity axis");
        assert_eq!(a.kind, IntensityKind::Pga);
        a.values.clone()
    };
    let mut table2 = vec![0.0];
    table2.extend(TABLE1_PGA);
    match name {
        "alverca_table2.toml" | "alverca_table2_3records.toml" | "alverca_table2_7records.toml" => {
            check_alverca(&w.base, REGULAR);
            assert_eq!(w.speeds, vec![350.0]);
            assert_eq!(ag_axis(w), table2);
            let want = if name.contains("_3") { 3 } else if name.contains("_7") { 7 } else { 1 };
            assert_eq!(w.records, want);
        }
        "alverca_table3.toml" | "alverca_table3_3records.toml" | "alverca_table3_7records.toml" => {
            check_alverca(&w.base, ALERT);
            assert_eq!(w.speeds, vec![200.0, 250.0, 300.0, 350.0]);
            assert!(w.intensity.is_none());
            assert_eq!(w.base.earthquake.as_ref().unwrap().ag, TABLE1_PGA[1], "T = 150 years");
            let want = if name.contains("_3") { 3 } else if name.contains("_7") { 7 } else { 1 };
            assert_eq!(w.records, want);
        }
        "alverca_2car_chart.toml" => {
            check_alverca(&w.base, ALERT);
            assert_eq!((w.speeds[0], *w.speeds.last().unwrap()), (200.0, 375.0));
            assert_eq!(ag_axis(w), table2);
        }
        "volga_chart.toml" => {
            check_volga(&w.base);
            assert_eq!((w.speeds[0], *w.speeds.last().unwrap()), (200.0, 420.0));
            let a = w.intensity.as_ref().unwrap();
            assert_eq!(a.kind, IntensityKind::WindMean);
            assert_eq!((a.values[0], *a.values.last().unwrap()), (0.0, 25.0), "mean winds 0 to 25 m/s");
            assert!(a.values.contains(&20.0), "the extreme 20 m/s is a grid value");
        }
        other => panic!("examples/seed/{other}: no expectation in tests/seed_files.rs"),
    }
}

fn check_scenario(name: &str, s: &Scenario) {
    match name {
        "alverca_regular_350.toml" => {
            check_alverca(s, REGULAR);
            assert_eq!(s.train.speed_kmh, 350.0);
        }
        "alverca_alert_150y.toml" => {
            check_alverca(s, ALERT);
            assert_eq!(s.earthquake.as_ref().unwrap().ag, TABLE1_PGA[1]);
        }
        "volga_extreme.toml" => {
            check_volga(s);
            assert_eq!((s.train.speed_kmh, s.wind.as_ref().unwrap().mean), (420.0, 20.0));
        }
        other => panic!("examples/seed/{other}: no expectation in tests/seed_files.rs"),
    }
}

#[test]
fn every_seed_file_parses_with_the_papers_values() {
    let mut names: Vec<String> = std::fs::read_dir(seed_dir()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.ends_with(".toml")).collect();
    names.sort();
    assert!(names.len() >= 11, "{names:?}");
    for name in &names {
        let path = seed_dir().join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let table: toml::Table = text.parse().unwrap();
        if table.contains_key("axes") {
            let w = Sweep::read(&path).unwrap_or_else(|e| panic!("{e}"));
            check_sweep(name, &w);
            // Every point's scenario is valid too.
            for p in w.points() {
                w.scenario(&p).unwrap_or_else(|e| panic!("{name} point {}: {e}", p.index));
            }
        } else {
            let s = Scenario::read(&path).unwrap_or_else(|e| panic!("{e}"));
            check_scenario(name, &s);
        }
    }
}
