//! Sweep files: the shipped example and the strictness of the format (file, key, problem).

use railbridge::scenario::sweep::{IntensityKind, Sweep};
use std::path::Path;

#[test]
fn sweep_quick_is_at_most_6_points_on_the_v1_span() {
    let s = Sweep::read(Path::new("examples/sweep_quick.toml")).unwrap();
    assert!(s.len() <= 6, "{} points", s.len());
    assert_eq!(s.intensity.as_ref().unwrap().kind, IntensityKind::ReturnPeriod);
    // The v1 span: no bridge file, 21 m.
    assert!(s.base.bridge.file.is_none());
    assert_eq!(s.base.bridge_length(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")).unwrap(), 21.0);
    // The seed study's Table 1: 95 years 0.862 m/s², 310 years 1.42 m/s².
    let pga: Vec<f64> = s.points().iter().map(|p| p.intensity).collect();
    assert_eq!(&pga[..2], &[0.862, 1.42]);
    for p in s.points() {
        let sc = s.scenario(&p).unwrap();
        // The train enters the span when the strong motion starts (2 s build-up of the record).
        assert!((sc.x_start() + sc.speed() * 2.0).abs() < 1e-9);
    }
}

#[test]
fn a_wind_sweep_takes_its_spans_from_the_bridge_file() {
    let text = "[scenario]\n[scenario.train]\nfile = \"shinkansen_2car\"\nspeed_kmh = 300\n[scenario.bridge]\nfile = \"alverca\"\n[scenario.wind]\nmean = 10\n[axes]\nspeed_kmh = [200, 300]\nwind.mean = { from = 0, to = 20, step = 5 }\n";
    let s = Sweep::parse(text, "w.toml", Path::new(".")).unwrap();
    assert_eq!(s.len(), 10);
    assert_eq!(s.intensity_kind(), IntensityKind::WindMean);
    let sc = s.scenario(&s.point(3).unwrap()).unwrap();
    assert_eq!(sc.wind.as_ref().unwrap().mean, 15.0);
    let r = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    assert_eq!(sc.spans(&r).unwrap().len(), 10);
    let d = std::env::temp_dir().join(format!("railbridge-sweep-wind-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = sc.prepare(&d, &r).unwrap();
    let wind = std::fs::read_to_string(&p.inputs[0]).unwrap();
    assert!(wind.lines().next().unwrap().ends_with("span[10].wind.u"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn strictness() {
    let base = "[scenario.train]\nfile = \"shinkansen\"\nspeed_kmh = 300\n[scenario.bridge]\n";
    let e = |x: &str| Sweep::parse(&format!("{x}\n{base}"), "f.toml", Path::new(".")).unwrap_err().to_string();
    assert_eq!(e("[axes]\nspeed_kmh = { from = 200, to = 300, step = 0 }"), "f.toml: axes.speed_kmh: expected from ≤ to and step > 0 but got from = 200, to = 300, step = 0");
    assert_eq!(e("[axes]\nspeed_kmh = [300, 200]"), "f.toml: axes.speed_kmh: expected increasing values but got [300.0, 200.0]");
    assert_eq!(e("[axes]\nspeed_kmh = [700]"), "f.toml: axes.speed_kmh: expected speeds in km/h in [0.000000001, 600] but got 700");
    assert!(e("records = 0\n[axes]\nspeed_kmh = [200]").starts_with("f.toml: records: expected a whole number"));
    assert!(e("[axes]\nspeed_kmh = { from = 200, to = 300, step = 10, by = 2 }").starts_with("f.toml: axes.speed_kmh.by: unknown key"));
    assert!(e("[axes]\n").starts_with("f.toml: axes: no axis"));
    let e = Sweep::parse("base = \"x.toml\"\n[axes]\nspeed_kmh = [200]\n[scenario.train]\nfile = \"a\"\nspeed_kmh = 1\n[scenario.bridge]\n", "f.toml", Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("not both"), "{e}");
    let e = Sweep::parse("[axes]\nspeed_kmh = [200]\n[scenario.train]\nfile = \"a\"\nspeed = 1\n[scenario.bridge]\n", "f.toml", Path::new(".")).unwrap_err().to_string();
    assert!(e.starts_with("f.toml [scenario]: ") && e.contains("unknown field `speed`"), "{e}");
}
