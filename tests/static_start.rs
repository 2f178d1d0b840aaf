//! The coupled static start (issue 12, item 8): a train started on the bridge model stands in static
//! equilibrium on the flexible track, so that no safety maximum comes from the start (the transient
//! after it, at low speed and at 300 km/h: tests/start_transient.rs).
//!
//! - On the v1 span the initial midspan deflection under the train's static axle loads is the beam
//!   formula, and the rail deflection the train stands on is the span's under those loads.
//! - The units' Initialization Mode semantics: the bridge unit answers the static deflection under the
//!   loads set as its inputs; the train unit answers the forces of its static equilibrium on the rail
//!   motion set as its inputs, the same as a train built on those rails.

use railbridge::fmi::{FmuModel, Value};
use railbridge::fmus::bridge::{self, BridgeModel as BridgeUnit};
use railbridge::fmus::train::{self, TrainUnit};
use railbridge::interface::Side;
use railbridge::master::coupling::CouplingOptions;
use railbridge::run::cosim::{run, RunConfig};
use railbridge::structure::SimpleSpanParams;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

fn resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-static-start-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    (head, lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect())
}

/// Deflection (positive down) at `x` of a simply supported beam (span `l`, stiffness `ei`) under a
/// point load `p` at `a`: `p·b·x·(l² − b² − x²)/(6·l·ei)` for `x ≤ a`, `b = l − a`, and by symmetry
/// beyond.
fn beam_deflection(l: f64, ei: f64, p: f64, a: f64, x: f64) -> f64 {
    let (a, x) = if x <= a { (a, x) } else { (l - a, l - x) };
    let b = l - a;
    p * b * x * (l * l - b * b - x * x) / (6.0 * l * ei)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn on_the_v1_span_the_start_deflection_is_the_beam_formula_under_the_static_axle_loads() {
    // The 2-car train at x_start = 19 m has wheelsets 1, 2 and 3 at 19, 16.5 and 1.5 m on the 21 m span
    // (the others on rigid track). At midspan, a load P at a from the nearer support deflects the beam
    // by P·a·(3L² − 4a²)/(48·EI); Hermitian beam elements with consistent loads give the exact nodal
    // deflection of the Euler–Bernoulli beam, and midspan is a node of the 20 elements.
    let d = tmp("v1");
    let out = d.join("v1.csv");
    let mut record = vec!["bridge.span[1].mid.uz".to_string()];
    for k in 1..=4 {
        record.push(format!("train.wheelset[{k}].x"));
        for s in ["left", "right"] {
            record.push(format!("train.wheelset[{k}].{s}.Fz"));
            record.push(format!("bridge.wheelset[{k}].{s}.uz"));
            record.push(format!("train.wheelset[{k}].{s}.uz"));
        }
    }
    let set: Vec<(String, String)> =
        [("train.file", "shinkansen_2car"), ("x_start", "19"), ("speed", "83.3333333333")].into_iter().map(|(a, b)| (a.into(), b.into())).collect();
    let cfg = RunConfig {
        train: dist("train.fmu"),
        bridge: dist("bridge.fmu"),
        set,
        inputs: vec![],
        connections: None,
        coupling: CouplingOptions::default(),
        step: 0.001,
        stop: 0.001,
        run_in: 0.0,
        record,
        output_interval: 0.0,
        out: out.clone(),
        log: Arc::new(|_, _, _, _| {}),
        progress: None,
    };
    run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
    let (head, rows) = read_csv(&out);
    let at0 = |name: &str| rows[0][head.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name}"))];
    let p = SimpleSpanParams::default();
    let (l, ei) = (p.length, p.ei_y);
    let axles: Vec<(f64, f64)> = (1..=4)
        .map(|k| (at0(&format!("train.wheelset[{k}].x")), -(at0(&format!("train.wheelset[{k}].left.Fz")) + at0(&format!("train.wheelset[{k}].right.Fz")))))
        .filter(|&(x, _)| (0.0..=l).contains(&x))
        .collect();
    assert_eq!(axles.len(), 3, "{axles:?}");
    let mid: f64 = axles.iter().map(|&(a, q)| beam_deflection(l, ei, q, a, l / 2.0)).sum();
    let got = -at0("bridge.span[1].mid.uz");
    eprintln!("v1 span: midspan deflection at t = 0 {:.6} mm, beam formula under the static axle loads {:.6} mm ({:+.2e})", got * 1e3, mid * 1e3, got / mid - 1.0);
    assert!((got / mid - 1.0).abs() <= 1e-6, "midspan {got} m vs beam formula {mid} m");
    // The rail deflection under every axle on the span: the beam's (Hermitian interpolation inside the
    // 1.05 m elements: within 0.1 %), and the train stands on it (its rail inputs within the coupling
    // tolerance 1e-8 m + 1e-6·|uz| of the bridge's outputs).
    for k in 1..=3 {
        let x = at0(&format!("train.wheelset[{k}].x"));
        let w: f64 = axles.iter().map(|&(a, q)| beam_deflection(l, ei, q, a, x)).sum();
        for s in ["left", "right"] {
            let b = at0(&format!("bridge.wheelset[{k}].{s}.uz"));
            let t = at0(&format!("train.wheelset[{k}].{s}.uz"));
            assert!((-b / w - 1.0).abs() <= 1e-3, "wheelset {k} {s}: rail {b} m vs beam {w} m");
            assert!((t - b).abs() <= 1e-8 + 1e-6 * b.abs(), "wheelset {k} {s}: the train stands at {t} m, the rail is at {b} m");
        }
    }
}

#[test]
fn the_bridge_unit_answers_the_static_deflection_under_the_loads_set_in_initialization() {
    // A 170 kN axle at 6 m on the default v1 span, set before initialization: the midspan deflection is
    // P·a·(3L² − 4a²)/(48·EI), at rest; a unit given no inputs stays exactly at rest.
    let p = SimpleSpanParams::default();
    let mut u = BridgeUnit::new(None);
    u.set(bridge::vr_wheelset_x(1), &Value::Float64(6.0)).unwrap();
    for side in Side::BOTH {
        u.set(bridge::vr_force(1, side, 2), &Value::Float64(-85e3)).unwrap();
    }
    let get = |u: &mut BridgeUnit, vr: u32| match u.get(vr).unwrap() {
        Value::Float64(x) => x,
        other => panic!("{other}"),
    };
    let expected = beam_deflection(p.length, p.ei_y, 170e3, 6.0, p.length / 2.0);
    let before = -get(&mut u, bridge::vr_mid(1));
    u.initialize(0.0).unwrap();
    let after = -get(&mut u, bridge::vr_mid(1));
    assert!((before / expected - 1.0).abs() <= 1e-9, "midspan {before} vs {expected}");
    assert_eq!(before, after, "initialization keeps the static state");
    assert!(get(&mut u, bridge::vr_mid(3)).abs() <= 1e-9 * 9.81, "at rest: a = 0");
    assert_eq!(get(&mut u, bridge::vr_motion(1, Side::Left, 4)), 0.0, "at rest: v = 0");
    let mut rest = BridgeUnit::new(None);
    rest.initialize(0.0).unwrap();
    assert_eq!(get(&mut rest, bridge::vr_mid(1)), 0.0);
}

#[test]
fn the_train_unit_answers_its_static_equilibrium_on_the_rails_set_in_initialization() {
    // One Shinkansen-type car on S1002/UIC60, wheelset 1 on rails sagging by δ = 1.5 mm. Static
    // equilibrium: the four wheelsets still carry the car's weight W = 54 950 kg · g; and the vertical
    // suspension is statically determinate (each bogie pivots on its secondary springs at its centre,
    // the car body on its two bogies), so the load split hardly changes: only through second-order
    // geometric terms (the 0.6 mrad pitch of the bogie through the heights of the longitudinal springs
    // and the gravity preload), well under 0.2 % of the wheelset load.
    let res = resources();
    let fz = |u: &mut TrainUnit, k: usize| -> f64 {
        Side::BOTH
            .iter()
            .map(|&s| match u.get(train::vr_force(k, s, 2)).unwrap() {
                Value::Float64(x) => x,
                other => panic!("{other}"),
            })
            .sum()
    };
    let sag = |u: &mut TrainUnit| {
        for side in Side::BOTH {
            u.set(train::vr_motion(1, side, 1), &Value::Float64(-1.5e-3)).unwrap();
        }
    };
    let file = Value::String("shinkansen".into());
    // Built on rigid rails, read, then given the sagging rails (the master's iterations) ...
    let mut a = TrainUnit::new(Some(&res));
    a.set(3, &file).unwrap();
    let rigid: Vec<f64> = (1..=4).map(|k| fz(&mut a, k)).collect();
    sag(&mut a);
    let sagged: Vec<f64> = (1..=4).map(|k| fz(&mut a, k)).collect();
    // ... answers as a unit given the sagging rails before it was first read.
    let mut b = TrainUnit::new(Some(&res));
    b.set(3, &file).unwrap();
    sag(&mut b);
    let fresh: Vec<f64> = (1..=4).map(|k| fz(&mut b, k)).collect();
    assert_eq!(sagged, fresh);
    let weight = 54_950.0 * 9.80665;
    for f in [&rigid, &sagged] {
        let total: f64 = f.iter().sum();
        assert!((total + weight).abs() <= 1e-6 * weight, "wheel loads {f:?} sum to {total} N, weight {weight} N");
    }
    let shed = sagged[0] - rigid[0];
    eprintln!("wheelset 1 on rails 1.5 mm lower: load change {shed:.2} N of {:.0} N; wheelset 2: {:.2} N", -rigid[0], rigid[1] - sagged[1]);
    assert!(sagged != rigid, "the equilibrium is solved again on the new rails");
    assert!(shed.abs() <= 2e-3 * rigid[0].abs(), "load change {shed} N of {} N", rigid[0]);
    // Leaving Initialization Mode keeps the equilibrium on the rails set.
    a.initialize(0.0).unwrap();
    assert_eq!((1..=4).map(|k| fz(&mut a, k)).collect::<Vec<_>>(), sagged);
    assert_eq!(a.model_mut().expect("built").inputs().rails[0][0].uz, -1.5e-3);
}
