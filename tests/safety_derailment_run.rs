//! Derailment end to end: a single car in a crosswind far beyond its overturning speed derails; the
//! run ends at the step whose end reports it, with the wheel, the time and the mechanism in the
//! summary and the verdict, and the results up to it intact, through the monolithic solve and through
//! the co-simulation of the packaged units (dist/*.fmu, `cargo run --release -p fmu-build`). The same
//! runs without wind do not derail.

use railbridge::master::coupling::CouplingOptions;
use railbridge::monolithic::MonolithicOptions;
use railbridge::run::cosim::{run, RunConfig};
use railbridge::run::monolithic::{run_monolithic, MonolithicConfig};
use railbridge::run::scenario::Status;
use railbridge::run::{DriveConfig, RunSummary};
use railbridge::safety::derailment::{DerailmentLimits, Mechanism};
use std::path::{Path, PathBuf};
use std::sync::Arc;

const H: f64 = 0.001;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-derail-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A wind signal on car 1: zero at t = 0, rising linearly to `peak` m/s at 0.4 s, then held.
fn wind(dir: &Path, peak: f64) -> PathBuf {
    let p = dir.join("wind.csv");
    std::fs::write(&p, format!("time,car[1].wind.u\n0,0\n0.4,{peak}\n10,{peak}\n")).unwrap();
    p
}

#[derive(Clone, Copy, Debug)]
enum Solver {
    Cosim,
    Monolithic,
}

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

/// The 1-car train at 300 km/h on the v1 span's track, `peak` m/s of crosswind (0: none), for `stop` s.
fn run_case(solver: Solver, peak: f64, stop: f64, output_interval: f64) -> (RunSummary, PathBuf) {
    let dir = tmp(&format!("{solver:?}-{peak}"));
    let out = dir.join("results.csv");
    let set: Vec<(String, String)> =
        vec![("train.file".into(), "shinkansen".into()), ("speed".into(), format!("{:?}", 300.0 / 3.6)), ("x_start".into(), "-30".into())];
    let inputs = if peak > 0.0 { vec![wind(&dir, peak)] } else { vec![] };
    let record = vec!["train.wheelset[1].left.dz".into(), "train.wheelset[1].right.dz".into(), "train.wheelset[1].left.Q".into()];
    let drive = DriveConfig { set, inputs, step: H, stop, run_in: 0.0, record, output_interval, out: out.clone(), progress: None };
    let sum = match solver {
        Solver::Cosim => {
            let cfg = RunConfig {
                train: dist("train.fmu"),
                bridge: dist("bridge.fmu"),
                set: drive.set,
                inputs: drive.inputs,
                connections: None,
                coupling: CouplingOptions::default(),
                step: H,
                stop,
                run_in: 0.0,
                record: drive.record,
                output_interval,
                out: out.clone(),
                log: Arc::new(|_, _, _, _| {}),
                progress: None,
            };
            run(&cfg).map_err(|(e, _)| e.to_string()).unwrap()
        }
        Solver::Monolithic => {
            let cfg = MonolithicConfig { resources: Path::new(env!("CARGO_MANIFEST_DIR")).join("resources"), options: MonolithicOptions::default(), run: drive };
            run_monolithic(&cfg).map_err(|(e, _)| e.to_string()).unwrap()
        }
    };
    (sum, out)
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    assert!(text.ends_with('\n'), "the last row is complete");
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect::<Vec<_>>()).collect::<Vec<_>>();
    for r in &rows {
        assert_eq!(r.len(), head.len(), "every row complete");
    }
    (head, rows)
}

fn check_derailed(solver: Solver) {
    let (sum, out) = run_case(solver, 90.0, 3.0, 0.01);
    let d = sum.derailment.unwrap_or_else(|| panic!("{solver:?}: no derailment in 3 s of a 90 m/s crosswind (end {} s)", sum.end_time));
    eprintln!("{solver:?}: {d}; run ended at {} s after {} steps", sum.end_time, sum.steps);
    // The run ended at the end of the step where the watch saw it, well before the stop time.
    assert!(sum.end_time < 3.0 && d.time <= sum.end_time + 1e-12 && d.time > sum.end_time - H - 1e-12, "{d} ended at {}", sum.end_time);
    assert_eq!(sum.steps as f64, (sum.end_time / H).round());
    // The mechanism holds for the wheel's displacements against the default geometry.
    let l = DerailmentLimits::default();
    let towards_flange = d.side.sign() * d.state.dy;
    match d.mechanism {
        Mechanism::LateralBeyondFlange => assert!(towards_flange >= l.lateral_limit),
        Mechanism::FlangeClimb | Mechanism::Lift => assert!(d.state.dz >= l.flange_height),
    }
    assert!((1..=4).contains(&d.wheelset));
    let text = d.to_string();
    assert!(text.starts_with(&format!("DERAILED: wheelset {} {} wheel at t = ", d.wheelset, d.side.name())) && text.contains(d.mechanism.name()), "{text}");
    // The results: every 10 ms, and the derailment step's row last; the derailment columns appended.
    let (head, rows) = read_csv(&out);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap_or_else(|| panic!("{n} not in {head:?}"));
    let (flag, time, mech) = (col("train.derailed"), col("train.derailment.time"), col("train.derailment.mechanism"));
    let last = rows.last().unwrap();
    assert!((last[0] - sum.end_time).abs() < 1e-9, "last row at {} s, run ended at {} s", last[0], sum.end_time);
    assert_eq!(last[flag], 1.0);
    assert_eq!(last[time], d.time);
    assert_eq!(last[mech], f64::from(d.mechanism.code()));
    assert!(rows[..rows.len() - 1].iter().all(|r| r[flag] == 0.0), "no derailment before the last row");
    assert!(rows.len() >= (sum.end_time / 0.01).floor() as usize, "{} rows up to {} s", rows.len(), sum.end_time);
    // The wheel's lift in the results grows to what the watch saw.
    let dz = col(&format!("train.wheelset[1].{}.dz", d.side.name()));
    if d.wheelset == 1 && d.mechanism != Mechanism::LateralBeyondFlange {
        assert!((last[dz] - d.state.dz).abs() < 0.02, "{} vs {}", last[dz], d.state.dz);
    }
    // The verdict of a scenario run with this summary.
    let status = Status::Derailed(d.to_string());
    assert_eq!(status.to_string(), format!("derailed: {}", text.strip_prefix("DERAILED: ").unwrap()));
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn crosswind_derails_the_car_monolithic() {
    check_derailed(Solver::Monolithic);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn crosswind_derails_the_car_cosimulation() {
    check_derailed(Solver::Cosim);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn no_wind_no_derailment() {
    for solver in [Solver::Monolithic, Solver::Cosim] {
        let (sum, out) = run_case(solver, 0.0, 0.3, 0.0);
        assert!(sum.derailment.is_none(), "{solver:?}: {:?}", sum.derailment);
        assert!((sum.end_time - 0.3).abs() < 1e-9);
        let (head, rows) = read_csv(&out);
        let flag = head.iter().position(|h| h == "train.derailed").unwrap();
        assert_eq!(rows.len(), 301);
        assert!(rows.iter().all(|r| r[flag] == 0.0));
    }
}
