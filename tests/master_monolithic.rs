//! Co-simulation (the packaged units, IQN-ILS) against the monolithic reference (the same models in
//! process, solved as one system) on the Alverca viaduct: a Shinkansen-type car with real S1002/UIC60
//! profiles enters the FE viaduct with its track at 300 km/h.

use railbridge::monolithic::{Monolithic, MonolithicOptions};
use railbridge::fmus::train::{TrainUnit, TrainUnitParams};
use railbridge::master::coupling::{Algorithm, CouplingOptions};
use railbridge::run::cosim::{run, RunConfig};
use railbridge::structure::{FeBridge, SolveOptions, StructuralModel};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn cosimulation_reproduces_the_monolithic_solution_on_alverca() {
    let (v, x_start, h, stop) = (300.0 / 3.6, -3.0, 0.001, 0.12);
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let dir = std::env::temp_dir().join(format!("railbridge-mono-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("cosim.csv");
    let k = 4; // the car's wheelsets
    let mut record = Vec::new();
    for w in 1..=k {
        for s in ["left", "right"] {
            for q in ["Fy", "Fz"] {
                record.push(format!("train.wheelset[{w}].{s}.{q}"));
            }
            for q in ["uy", "uz"] {
                record.push(format!("bridge.wheelset[{w}].{s}.{q}"));
            }
        }
    }
    let cfg = RunConfig {
        train: dist("train.fmu"),
        bridge: dist("bridge.fmu"),
        set: vec![
            ("train.file".into(), "shinkansen".into()),
            ("speed".into(), v.to_string()),
            ("x_start".into(), x_start.to_string()),
            ("bridge.file".into(), "alverca".into()),
        ],
        inputs: vec![],
        connections: None,
        coupling: CouplingOptions { algorithm: Algorithm::IqnIls, rel_tol: 1e-9, abs_tol: vec![1e-11], max_iterations: 60, ..Default::default() },
        step: h,
        stop,
        run_in: 0.0,
        record: record.clone(),
        output_interval: 0.0,
        out: out.clone(),
        log: Arc::new(|_, _, _, _| {}),
        progress: None,
    };
    let summary = run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();

    let params = TrainUnitParams { train_file: "shinkansen".into(), speed: v, x_start, ..TrainUnitParams::default() };
    let train = TrainUnit::build_model(Some(&resources), params).unwrap();
    let q0 = train.q0(0);
    let bridge = FeBridge::from_file("alverca", Some(&resources), train.wheelset_count(), SolveOptions::default()).unwrap();
    let mut mono = Monolithic::new(train, bridge, MonolithicOptions::default()).unwrap();
    let (mut df, mut du, mut peak_u, mut iters) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for r in rows.iter().skip(1) {
        iters += mono.step(h).unwrap().iterations;
        assert!((mono.time() - r[0]).abs() < 1e-9);
        let f = mono.forces();
        for w in 0..k {
            for s in 0..2 {
                let c = 1 + (2 * w + s) * 4;
                let b = (2 * w + s) * 4;
                df = df.max((f[b + 1] - r[c]).abs()).max((f[b + 2] - r[c + 1]).abs());
                let m = mono.structure.rail_motion(w, if s == 0 { railbridge::interface::Side::Left } else { railbridge::interface::Side::Right });
                du = du.max((m.uy - r[c + 2]).abs()).max((m.uz - r[c + 3]).abs());
                peak_u = peak_u.max(r[c + 2].abs()).max(r[c + 3].abs());
            }
        }
    }
    eprintln!(
        "alverca, 1 car, {} steps: forces within {:.2e} of Q0 = {q0:.0} N, rail displacements within {:.2e} of their peak {:.3} mm; co-simulation {:.2} iterations/step, monolithic Newton {:.2}",
        rows.len() - 1, df / q0, du / peak_u, peak_u * 1e3, summary.mean_iterations, iters as f64 / (rows.len() - 1) as f64
    );
    assert!(peak_u > 1e-5, "the car must load the viaduct in this window");
    assert!(df <= 1e-3 * q0, "forces differ by {df} N");
    assert!(du <= 1e-3 * peak_u, "rail displacements differ by {du} m");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn fe_influence_columns_equal_probed_steps() {
    // The monolithic condensation of an FE bridge reads its influence columns from the factorised
    // effective matrix; the definition is the change of one whole step under a unit end-of-step load.
    use railbridge::interface::{GroundAcceleration, RailLoad, Side, WheelsetLoad};
    use railbridge::structure::InfluenceCache;
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let mut b = FeBridge::from_file("alverca", Some(&resources), 3, SolveOptions::default()).unwrap();
    let h = 0.001;
    let xs = [3.31, 20.95, 45.0];
    let mut loads: Vec<WheelsetLoad> = xs.iter().map(|&x| WheelsetLoad { x, rails: [RailLoad { fx: 0.0, fy: 2e3, fz: -7e4, mx: 100.0 }; 2] }).collect();
    b.set_current_inputs(&loads, GroundAcceleration::default());
    // Some motion first, so that the state is not zero.
    for _ in 0..5 {
        b.step(h, &loads, GroundAcceleration::default()).unwrap();
    }
    let base_state = b.save_state();
    b.step(h, &loads, GroundAcceleration::default()).unwrap();
    let base: Vec<_> = (0..3).flat_map(|k| [b.rail_motion(k, Side::Left), b.rail_motion(k, Side::Right)]).collect();
    b.restore_state(&base_state).unwrap();
    let comps: Vec<(f64, Side, usize)> = [(0usize, Side::Left, 2usize), (1, Side::Right, 1), (2, Side::Left, 3), (1, Side::Left, 0)].iter().map(|&(k, s, q)| (xs[k], s, q)).collect();
    let cols = b.end_load_influence(h, &xs, &comps, &mut InfluenceCache::default()).unwrap().expect("full-order FE bridge");
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for (c, &(x, side, q)) in comps.iter().enumerate() {
        let k = xs.iter().position(|&v| v == x).unwrap();
        let mut probe = loads.clone();
        let r = &mut probe[k].rails[side.index()];
        let dv = 1e3;
        match q {
            0 => r.fx += dv,
            1 => r.fy += dv,
            2 => r.fz += dv,
            _ => r.mx += dv,
        }
        b.step(h, &probe, GroundAcceleration::default()).unwrap();
        for (i, m0) in base.iter().enumerate() {
            let m = b.rail_motion(i / 2, if i % 2 == 0 { Side::Left } else { Side::Right });
            let d = [m.uy - m0.uy, m.uz - m0.uz, m.rx - m0.rx, m.vy - m0.vy, m.vz - m0.vz, m.wx - m0.wx];
            for j in 0..6 {
                let fd = d[j] / dv;
                worst = worst.max((fd - cols[c][6 * i + j]).abs());
                scale = scale.max(fd.abs());
            }
        }
        b.restore_state(&base_state).unwrap();
    }
    loads.clear();
    eprintln!("influence columns vs probed steps: largest difference {worst:.3e} (largest entry {scale:.3e})");
    assert!(scale > 0.0 && worst <= 1e-6 * scale, "influence differs by {worst:e} of {scale:e}");
}

#[test]
fn monolithic_run_refuses_bad_settings_clearly() {
    use railbridge::monolithic::MonolithicOptions;
    use railbridge::run::monolithic::{run_monolithic, MonolithicConfig};
    use railbridge::run::DriveConfig;
    let dir = std::env::temp_dir().join(format!("railbridge-mono-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = MonolithicConfig {
        resources: Path::new(env!("CARGO_MANIFEST_DIR")).join("resources"),
        options: MonolithicOptions::default(),
        run: DriveConfig {
            set: vec![("train.file".into(), "sprung_mass".into()), ("contact.model".into(), "conical".into())],
            inputs: vec![],
            step: 0.001,
            stop: 0.002,
            run_in: 0.0,
            record: vec![],
            output_interval: 0.0,
            out: dir.join("r.csv"),
            progress: None,
        },
    };
    let err = |cfg: &MonolithicConfig| run_monolithic(cfg).err().map(|(e, _)| e.to_string()).unwrap_or_default();
    // The base case runs.
    assert!(run_monolithic(&base).is_ok(), "{}", err(&base));
    let mut c = base.clone();
    c.run.set.push(("nonsense".into(), "1".into()));
    assert_eq!(err(&c), "--set nonsense=1: neither unit has a parameter named nonsense");
    let mut c = base.clone();
    c.run.set.push(("speed".into(), "fast".into()));
    assert!(err(&c).contains("--set speed=fast: expected a number") && err(&c).contains("train variable speed"), "{}", err(&c));
    let mut c = base.clone();
    c.run.set.push(("speed".into(), "500".into()));
    assert!(err(&c).contains("expected a number in [0, 200]"), "{}", err(&c));
    let mut c = base.clone();
    c.run.set.push(("ground.ay".into(), "1".into()));
    assert_eq!(err(&c), "--set ground.ay=1: expected a parameter, but train variable ground.ay is an input (inputs come from --input signals)");
    let mut c = base.clone();
    c.run.record = vec!["train.nothing".into()];
    assert_eq!(err(&c), "--record train.nothing: no Float64 variable of that name in either unit");
    let csv = dir.join("sig.csv");
    std::fs::write(&csv, "time,span[1].wind.x\n0,0\n1,1\n").unwrap();
    let mut c = base.clone();
    c.run.inputs = vec![csv.clone()];
    assert!(err(&c).contains("column span[1].wind.x: expected ground.ay, ground.az, car[1..1].wind.u or span[1..1].wind.u"), "{}", err(&c));
    std::fs::write(&csv, "time,ground.ay\n0,0.5\n1,1\n").unwrap();
    assert!(err(&c).contains("must start from zero at the start") && err(&c).contains("ground.ay = 0.5 at t = 0 s"), "{}", err(&c));
    // A column given twice is refused, with both column numbers.
    std::fs::write(&csv, "time,ground.ay,ground.ay\n0,0,0\n1,1,2\n").unwrap();
    assert_eq!(err(&c), format!("{}:1: expected each column once but ground.ay is both column 2 and column 3", csv.display()));
    let mut c = base.clone();
    c.run.out = dir.join("no/such/dir/r.csv");
    assert!(err(&c).contains("cannot write results"), "{}", err(&c));
}

#[test]
fn connection_file_errors_name_the_file_line_and_problem() {
    let dir = std::env::temp_dir().join(format!("railbridge-conn-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let conn = dir.join("connections.toml");
    let cfg = RunConfig {
        train: dist("train.fmu"),
        bridge: dist("bridge.fmu"),
        set: vec![],
        inputs: vec![],
        connections: Some(conn.clone()),
        coupling: CouplingOptions::default(),
        step: 0.001,
        stop: 0.002,
        run_in: 0.0,
        record: vec![],
        output_interval: 0.0,
        out: dir.join("r.csv"),
        log: Arc::new(|_, _, _, _| {}),
        progress: None,
    };
    let err = || run(&cfg).err().map(|(e, _)| e.to_string()).unwrap_or_default();
    let file = conn.display().to_string();
    // An unknown variable: the line of the end at fault.
    std::fs::write(&conn, "[[connection]]\nfrom = \"train.wheelset[1].left.Fz\"\nto = \"bridge.wheelset[1].left.Fz\"\n\n[[connection]]\nfrom = \"bridge.wheelset[1].left.uy\"\nto = \"train.wheelset[1].left.uyy\"\n").unwrap();
    assert_eq!(err(), format!("{file}:7: connection bridge.wheelset[1].left.uy -> train.wheelset[1].left.uyy: train has no variable wheelset[1].left.uyy"));
    // An input wired to an input.
    std::fs::write(&conn, "[[connection]]\nfrom = \"train.ground.ay\"\nto = \"bridge.ground.ay\"\n").unwrap();
    assert_eq!(err(), format!("{file}:2: connection train.ground.ay -> bridge.ground.ay: expected train.ground.ay to be a Float64 output but it is a Float64 input"));
}
