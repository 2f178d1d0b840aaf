//! The start transient (issue 12, item 8): a train started on the bridge model at `x_start`, on smooth
//! track, must not report a safety factor that comes from the start.
//!
//! What "no start transient" means depends on the speed:
//!
//! - At low speed (18 km/h) the running response is the static one: every safety factor stays within
//!   0.01 of its value at t = 0 over the first 0.2 s.
//! - At speed the running response itself is not static (at 300 km/h the wheels passing the sleepers
//!   and the deck under the moving axles move the bogie unloading by about 0.03 in the steady state),
//!   so the value at t = 0 is not the reference. The start transient is then the difference between
//!   the run started at `x_start` and a reference run of the same train started far upstream, with
//!   every wheelset on the rigid approach track (where the static equilibrium on the rails is the
//!   steady state), compared at the same positions in space: the reference's row at which its first
//!   wheelset is where the short run's is. Over the first 0.2 s of the short run, every safety factor
//!   stays within 0.01 of the reference's. The short run starts as a scenario does by default
//!   (`train.start = "run-in"`, `Scenario::run_in`): in static equilibrium with its first wheelset 1 m
//!   before the modelled track, run in unrecorded to `x_start` at t = 0. The reference starts at
//!   −60 m, elsewhere on the rigid approach, so the two runs are not the same run.
//!
//! Both on the Alverca viaduct (track on discrete sleepers, the modelled track starting 6 m before
//! the first abutment) and on the v1 span (a 21 m beam, rigid track up to its first support), through
//! the co-simulation master with the packaged units (dist/*.fmu, made by
//! `cargo run --release -p fmu-build`) and through the monolithic run.

use railbridge::master::coupling::CouplingOptions;
use railbridge::monolithic::MonolithicOptions;
use railbridge::run::cosim::{run, RunConfig};
use railbridge::run::monolithic::{run_monolithic, MonolithicConfig};
use railbridge::run::DriveConfig;
use railbridge::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest allowed start transient of any safety factor (issue 12).
const LIMIT: f64 = 0.01;
/// Communication step, s.
const H: f64 = 0.001;
/// The checked part of each short run, s.
const WINDOW: f64 = 0.2;
/// 300 km/h, m/s: a train advances 1/12 m per step, so positions a whole number of twelfths of a metre
/// apart are reached by both runs at a step.
const FAST: f64 = 250.0 / 3.0;
/// 18 km/h, m/s.
const SLOW: f64 = 5.0;
/// Where the reference runs start: the last wheelset of the 2-car train (45 m behind the first) on
/// the rigid approach, 6 m and more before the modelled track of either bridge.
const X_REF: f64 = -60.0;

#[derive(Clone, Copy, Debug)]
enum Solver {
    Cosim,
    Monolithic,
}

#[derive(Clone, Copy, Debug)]
enum Bridge {
    Alverca,
    V1Span,
}

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-start-transient-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The recorded columns: the first wheelset's position, then every safety factor of the 2-car train
/// (8 wheelsets, 4 bogies).
fn record() -> Vec<String> {
    let mut r = vec!["train.wheelset[1].x".to_string()];
    for k in 1..=8 {
        r.push(format!("train.wheelset[{k}].left.nadal"));
        r.push(format!("train.wheelset[{k}].right.nadal"));
        r.push(format!("train.wheelset[{k}].prudhomme"));
    }
    for b in 1..=4 {
        r.push(format!("train.bogie[{b}].unloading"));
    }
    r
}

struct Table {
    head: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn read_csv(p: &Path) -> Table {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    Table { head, rows: lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect() }
}

/// The run-in a scenario of the 2-car train at 300 km/h from `x_start` on `bridge` gets by default
/// (`train.start = "run-in"`), s.
fn scenario_run_in(bridge: Bridge, x_start: f64) -> f64 {
    let file = match bridge {
        Bridge::Alverca => "file = \"alverca\"\n",
        Bridge::V1Span => "",
    };
    let text = format!("[train]\nfile = \"shinkansen_2car\"\nspeed_kmh = 300\nx_start = {x_start:?}\n[bridge]\n{file}[run]\nstep = {H:?}\n");
    let s = Scenario::parse(&text, "start_transient.toml").unwrap();
    s.run_in(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")).unwrap()
}

/// One run of the 2-car train on smooth track from `x_start` for `stop` seconds, after `run_in` s.
fn run_case(solver: Solver, bridge: Bridge, speed: f64, x_start: f64, stop: f64, run_in: f64) -> Table {
    let tag = format!("{solver:?}-{bridge:?}-{speed:.0}").to_lowercase();
    let out = tmp(&tag).join(format!("x{x_start:.4}.csv"));
    let mut set: Vec<(String, String)> = vec![
        ("train.file".into(), "shinkansen_2car".into()),
        ("speed".into(), format!("{speed:?}")),
        ("x_start".into(), format!("{x_start:?}")),
        ("irregularity.peak".into(), "0".into()),
    ];
    if let Bridge::Alverca = bridge {
        set.push(("bridge.file".into(), "alverca".into()));
    }
    let drive = DriveConfig { set, inputs: vec![], step: H, stop, run_in, record: record(), output_interval: 0.0, out: out.clone(), progress: None };
    match solver {
        Solver::Cosim => {
            let cfg = RunConfig {
                train: dist("train.fmu"),
                bridge: dist("bridge.fmu"),
                set: drive.set,
                inputs: vec![],
                connections: None,
                coupling: CouplingOptions::default(),
                step: H,
                stop,
                run_in,
                record: drive.record,
                output_interval: 0.0,
                out: out.clone(),
                log: Arc::new(|_, _, _, _| {}),
                progress: None,
            };
            run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
        }
        Solver::Monolithic => {
            let cfg = MonolithicConfig { resources: Path::new(env!("CARGO_MANIFEST_DIR")).join("resources"), options: MonolithicOptions::default(), run: drive };
            run_monolithic(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
        }
    }
    let t = read_csv(&out);
    let _ = std::fs::remove_file(&out);
    t
}

/// Largest |a − b| over the safety factors of `short`'s rows, `b` the row of `reference` `offset` rows
/// on (or the first row of `short` itself with no reference): (deviation, column, time in `short`).
fn largest_difference(short: &Table, reference: Option<(&Table, usize)>) -> (f64, String, f64) {
    assert_eq!(short.head[1], "train.wheelset[1].x");
    let mut worst = (0.0, String::new(), 0.0);
    for (i, r) in short.rows.iter().enumerate() {
        let b = match reference {
            Some((t, offset)) => {
                let b = &t.rows[i + offset];
                // The same place: the first wheelset where the short run's is.
                assert!((b[1] - r[1]).abs() <= 1e-9, "row {i}: reference at x = {}, short run at {}", b[1], r[1]);
                b
            }
            None => &short.rows[0],
        };
        for j in 2..short.head.len() {
            let d = (r[j] - b[j]).abs();
            assert!(d.is_finite(), "{} at t = {}: {} vs {}", short.head[j], r[0], r[j], b[j]);
            if d > worst.0 {
                worst = (d, short.head[j].clone(), r[0]);
            }
        }
    }
    worst
}

/// The fast case: one reference run from [`X_REF`] past every start, then a short run per start,
/// compared at the same positions.
fn fast_case(solver: Solver, bridge: Bridge, starts: &[f64]) {
    let steps = |x: f64| ((x - X_REF) / (FAST * H)).round() as usize;
    let last = starts.iter().map(|&x| steps(x)).max().unwrap();
    assert_eq!(scenario_run_in(bridge, X_REF), 0.0, "the reference starts on the rigid approach");
    let reference = run_case(solver, bridge, FAST, X_REF, (last as f64) * H + WINDOW, 0.0);
    let mut failures = Vec::new();
    for &x in starts {
        let n = steps(x);
        // x_start exactly where the reference's first wheelset is after n steps.
        let x_start = X_REF + FAST * (n as f64 * H);
        let run_in = scenario_run_in(bridge, x_start);
        // Every start checked here has a wheelset on the modelled track: the run-in is not 0.
        assert!(run_in > 0.0, "x_start = {x_start}: no run-in");
        let short = run_case(solver, bridge, FAST, x_start, WINDOW, run_in);
        let (d, col, t) = largest_difference(&short, Some((&reference, n)));
        let (s, scol, st) = largest_difference(&short, None);
        eprintln!(
            "{solver:?}, {bridge:?}, 300 km/h, x_start = {x_start:.3} m, run-in {run_in:.3} s: start transient {d:.2e} ({col} at t = {t:.3} s); change from t = 0 {s:.5} ({scol} at {st:.3} s)"
        );
        if d > LIMIT {
            failures.push(format!("x_start = {x_start}: {col} differs from the reference by {d} at t = {t} s"));
        }
    }
    assert!(failures.is_empty(), "{solver:?} on {bridge:?}:\n{}", failures.join("\n"));
}

/// The slow case: every safety factor within [`LIMIT`] of its value at t = 0.
fn slow_case(solver: Solver, bridge: Bridge, starts: &[f64]) {
    let mut failures = Vec::new();
    for &x in starts {
        // At 18 km/h the static start is the running state (`train.start = "static"`, no run-in).
        let short = run_case(solver, bridge, SLOW, x, WINDOW, 0.0);
        let (s, col, t) = largest_difference(&short, None);
        eprintln!("{solver:?}, {bridge:?}, 18 km/h, x_start = {x} m: largest change of a safety factor from t = 0 {s:.5} ({col} at t = {t:.3} s)");
        if s > LIMIT {
            failures.push(format!("x_start = {x}: {col} changed by {s} at t = {t} s"));
        }
    }
    assert!(failures.is_empty(), "{solver:?} on {bridge:?}:\n{}", failures.join("\n"));
}

/// Alverca starts: on the modelled approach track with the rear wheelsets on the rigid embankment, at
/// the first abutment, and mid-viaduct (the whole train on the spans).
const ALVERCA: [f64; 3] = [-3.0, 0.0, 105.0];
/// v1-span starts: the first wheelset at the first support, at midspan, and near the second support
/// (three wheelsets on the span).
const V1: [f64; 3] = [0.0, 10.5, 19.0];

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_at_300_kmh_cosimulation() {
    fast_case(Solver::Cosim, Bridge::Alverca, &ALVERCA);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_at_300_kmh_monolithic() {
    fast_case(Solver::Monolithic, Bridge::Alverca, &ALVERCA);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn v1_span_at_300_kmh_cosimulation() {
    fast_case(Solver::Cosim, Bridge::V1Span, &V1);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn v1_span_at_300_kmh_monolithic() {
    fast_case(Solver::Monolithic, Bridge::V1Span, &V1);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_at_18_kmh_both_solvers() {
    slow_case(Solver::Cosim, Bridge::Alverca, &ALVERCA);
    slow_case(Solver::Monolithic, Bridge::Alverca, &ALVERCA);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn v1_span_at_18_kmh_both_solvers() {
    slow_case(Solver::Cosim, Bridge::V1Span, &V1);
    slow_case(Solver::Monolithic, Bridge::V1Span, &V1);
}
