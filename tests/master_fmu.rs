//! The master against the packaged units (`dist/*.fmu`, made by `cargo run --release -p fmu-build`,
//! which the test command runs before `cargo test`): loading, coupling and every bad input of the
//! co-simulation issue.

use railbridge::master::coupling::{Algorithm, CouplingOptions};
use railbridge::master::loader::{Fmu, LogSink};
use railbridge::run::cosim::{run, RunConfig};
use railbridge::run::RunError;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-master-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Copy an FMU, replacing or adding entries.
fn rewrite_fmu(src: &Path, dst: &Path, edit: impl Fn(&str, Vec<u8>) -> Option<Vec<u8>>, extra: &[(&str, &[u8])]) {
    let mut r = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..r.len() {
        let mut e = r.by_index(i).unwrap();
        let name = e.name().to_string();
        let mut data = Vec::new();
        std::io::copy(&mut e, &mut data).unwrap();
        if let Some(d) = edit(&name, data) {
            w.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
            w.write_all(&d).unwrap();
        }
    }
    for (name, data) in extra {
        w.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
        w.write_all(data).unwrap();
    }
    w.finish().unwrap();
}

fn quiet_log() -> (LogSink, Arc<Mutex<Vec<String>>>) {
    let store = Arc::new(Mutex::new(Vec::new()));
    let s = store.clone();
    (Arc::new(move |n: &str, st, c: &str, m: &str| s.lock().unwrap().push(format!("[{n}] {st:?} {c}: {m}"))), store)
}

fn config(train: PathBuf, bridge: PathBuf, out: PathBuf, alg: Algorithm, stop: f64) -> RunConfig {
    let (log, _) = quiet_log();
    RunConfig {
        train,
        bridge,
        set: vec![("train.file".into(), "sprung_mass".into()), ("contact.model".into(), "conical".into()), ("speed".into(), (100.0f64 / 3.6).to_string())],
        inputs: vec![],
        connections: None,
        coupling: CouplingOptions { algorithm: alg, ..Default::default() },
        step: 0.002,
        stop,
        run_in: 0.0,
        record: vec![],
        output_interval: 0.0,
        out,
        log,
        progress: None,
    }
}

#[test]
fn loads_both_units_and_resolves_all_functions() {
    for name in ["train.fmu", "bridge.fmu"] {
        let fmu = Fmu::load(&dist(name)).unwrap();
        assert_eq!(fmu.library().version(), "3.0");
        assert!(fmu.description.can_get_and_set_state && fmu.description.can_serialize_state);
        let (log, _) = quiet_log();
        let inst = fmu.instantiate("probe", false, log);
        assert!(inst.is_ok(), "{name}: {:?}", inst.err());
    }
}

#[test]
fn zip_slip_archive_is_refused() {
    let d = tmpdir("zipslip");
    let bad = d.join("evil.fmu");
    rewrite_fmu(&dist("bridge.fmu"), &bad, |_, data| Some(data), &[("../../evil.txt", b"x")]);
    let e = Fmu::load(&bad).err().unwrap().to_string();
    assert!(e.contains("refused entry \"../../evil.txt\"") && e.contains("'..'"), "{e}");
    assert!(!d.parent().unwrap().join("evil.txt").exists());
}

#[test]
fn malformed_model_description_names_the_line() {
    let d = tmpdir("malformed");
    let bad = d.join("bad.fmu");
    rewrite_fmu(
        &dist("bridge.fmu"),
        &bad,
        |name, data| {
            if name != "modelDescription.xml" {
                return Some(data);
            }
            let text = String::from_utf8(data).unwrap();
            // Break the fifth line's element: drop its closing bracket.
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            let i = lines.iter().position(|l| l.contains("<ModelVariables>")).unwrap();
            lines[i + 1] = lines[i + 1].replace("/>", "");
            Some(lines.join("\n").into_bytes())
        },
        &[],
    );
    let e = Fmu::load(&bad).err().unwrap().to_string();
    assert!(e.contains("modelDescription.xml:") && e.contains("malformed XML"), "{e}");
}

#[test]
fn missing_symbol_is_named() {
    let d = tmpdir("symbol");
    let c = d.join("partial.c");
    std::fs::write(&c, "const char* fmi3GetVersion(void) { return \"3.0\"; }\n").unwrap();
    let so = d.join("bridge.so");
    let st = std::process::Command::new("gcc").args(["-shared", "-fPIC", "-o"]).arg(&so).arg(&c).status().expect("gcc is needed for this test");
    assert!(st.success());
    let bin = std::fs::read(&so).unwrap();
    let bad = d.join("partial.fmu");
    rewrite_fmu(&dist("bridge.fmu"), &bad, |name, data| (!name.starts_with("binaries/")).then_some(data), &[("binaries/x86_64-linux/bridge.so", &bin)]);
    let e = Fmu::load(&bad).err().unwrap().to_string();
    assert!(e.contains("expected the FMI 3.0 function fmi3SetDebugLogging but the binary does not export it"), "{e}");
}

#[test]
fn implicit_coupling_of_a_unit_without_state_support_is_refused() {
    let d = tmpdir("nostate");
    let nostate = d.join("nostate.fmu");
    rewrite_fmu(
        &dist("bridge.fmu"),
        &nostate,
        |name, data| {
            if name == "modelDescription.xml" {
                Some(String::from_utf8(data).unwrap().replace("canGetAndSetFMUState=\"true\"", "canGetAndSetFMUState=\"false\"").into_bytes())
            } else {
                Some(data)
            }
        },
        &[],
    );
    let cfg = config(dist("train.fmu"), nostate.clone(), d.join("r.csv"), Algorithm::IqnIls, 0.01);
    let (e, _) = run(&cfg).err().unwrap();
    let msg = e.to_string();
    assert!(matches!(e, RunError::Coupling(_)) && msg.contains("canGetAndSetFMUState=false") && msg.contains("bridge"), "{msg}");
    // The explicit algorithms don't need it.
    let cfg = config(dist("train.fmu"), nostate, d.join("r2.csv"), Algorithm::GaussSeidel, 0.01);
    let s = run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
    assert_eq!(s.steps, 5);
}

#[test]
fn a_step_that_never_converges_fails_clearly_and_keeps_the_results() {
    let d = tmpdir("diverge");
    let out = d.join("r.csv");
    let mut cfg = config(dist("train.fmu"), dist("bridge.fmu"), out.clone(), Algorithm::Relaxation, 1.0);
    // The sprung mass enters the span at t = 0: the first steps carry no dynamic interface error, the
    // later ones cannot meet a zero tolerance in two iterations.
    cfg.set.push(("x_start".into(), "-0.2".into()));
    cfg.coupling = CouplingOptions { algorithm: Algorithm::Relaxation, rel_tol: 0.0, abs_tol: vec![0.0], max_iterations: 2, ..Default::default() };
    let (e, summary) = run(&cfg).err().unwrap();
    let msg = e.to_string();
    assert!(msg.contains("did not converge at t =") && msg.contains("worst variable wheelset["), "{msg}");
    let s = summary.expect("a summary up to the failure");
    let rows = std::fs::read_to_string(&out).unwrap().lines().count();
    // Header + the initial row + one row per completed step.
    assert_eq!(rows, s.steps + 2, "rows kept {rows}, steps {}", s.steps);
}

/// The sprung-mass benchmark (Biggs; Yang & Wu; DATA.md §5) solved independently: the simply
/// supported Euler–Bernoulli beam by its first `modes` modes, the sprung mass on its spring, the axle
/// following the beam, integrated by classical RK4 with a step far below the co-simulation's.
/// Returns (time, midspan deflection downward, vehicle acceleration upward) while the axle is on the span.
fn sprung_mass_modal(l: f64, ei: f64, m: f64, mv: f64, kv: f64, v: f64, modes: usize) -> Vec<(f64, f64, f64)> {
    let g = 9.80665;
    let pi = std::f64::consts::PI;
    let w: Vec<f64> = (1..=modes).map(|j| (j as f64 * pi / l).powi(2) * (ei / m).sqrt()).collect();
    // State: q_j, q̇_j, y (vehicle displacement downward from its static position on rigid track), ẏ.
    let n = 2 * modes + 2;
    let deriv = |t: f64, s: &[f64]| -> Vec<f64> {
        let x = v * t;
        let phi: Vec<f64> = (1..=modes).map(|j| (j as f64 * pi * x / l).sin()).collect();
        let u: f64 = (0..modes).map(|j| s[j] * phi[j]).sum();
        let (y, yd) = (s[2 * modes], s[2 * modes + 1]);
        // Spring force on the mass upward = kv·(y − u); on the beam downward: Mv·g + kv·(y − u).
        let p = mv * g + kv * (y - u);
        let mut d = vec![0.0; n];
        for j in 0..modes {
            d[j] = s[modes + j];
            d[modes + j] = -w[j] * w[j] * s[j] + 2.0 * p * phi[j] / (m * l);
        }
        d[2 * modes] = yd;
        d[2 * modes + 1] = -kv * (y - u) / mv;
        d
    };
    let dt = 1e-5;
    let steps = (l / v / dt).floor() as usize;
    let mut s = vec![0.0; n];
    let mut out = Vec::with_capacity(steps / 100 + 1);
    for i in 0..steps {
        let t = i as f64 * dt;
        let k1 = deriv(t, &s);
        let s2: Vec<f64> = (0..n).map(|k| s[k] + 0.5 * dt * k1[k]).collect();
        let k2 = deriv(t + 0.5 * dt, &s2);
        let s3: Vec<f64> = (0..n).map(|k| s[k] + 0.5 * dt * k2[k]).collect();
        let k3 = deriv(t + 0.5 * dt, &s3);
        let s4: Vec<f64> = (0..n).map(|k| s[k] + dt * k3[k]).collect();
        let k4 = deriv(t + dt, &s4);
        for k in 0..n {
            s[k] += dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
        }
        let t1 = t + dt;
        let mid: f64 = (0..modes).map(|j| s[j] * ((j + 1) as f64 * pi / 2.0).sin()).sum();
        let acc_up = -deriv(t1, &s)[2 * modes + 1];
        out.push((t1, mid, acc_up));
    }
    out
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn sprung_mass_cosimulated_matches_an_independent_modal_solution() {
    // DATA.md §5: L = 25 m, E = 2.87 GPa, I = 2.9 m⁴, m = 2303 kg/m, Mv = 5750 kg, kv = 1595 kN/m,
    // v = 100 km/h; no damping.
    let (l, ei, m, mv, kv, v) = (25.0, 2.87e9 * 2.9, 2303.0, 5750.0, 1.595e6, 100.0 / 3.6);
    let reference = sprung_mass_modal(l, ei, m, mv, kv, v, 12);
    let d = tmpdir("sprung");
    let out = d.join("r.csv");
    let (log, _) = quiet_log();
    let h = 0.001;
    let cfg = RunConfig {
        train: dist("train.fmu"),
        bridge: dist("bridge.fmu"),
        set: [
            ("train.file", "sprung_mass".to_string()),
            ("contact.model", "conical".to_string()),
            ("speed", v.to_string()),
            ("x_start", "0".to_string()),
            ("hht_alpha", "0".to_string()),
            ("span.L", l.to_string()),
            ("span.EIy", ei.to_string()),
            ("span.m", m.to_string()),
            ("span.zeta", "0".to_string()),
            ("span.elements", "40".to_string()),
        ]
        .into_iter()
        .map(|(a, b)| (a.to_string(), b))
        .collect(),
        inputs: vec![],
        connections: None,
        coupling: CouplingOptions { algorithm: Algorithm::IqnIls, rel_tol: 1e-9, abs_tol: vec![1e-12], ..Default::default() },
        step: h,
        stop: l / v,
        run_in: 0.0,
        record: vec!["span[1].mid.uz".into(), "wheelset[1].left.Q".into(), "wheelset[1].right.Q".into()],
        output_interval: 0.0,
        out: out.clone(),
        log,
        progress: None,
    };
    let summary = run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let g = 9.80665;
    // Co-simulation: deflection downward = −uz; vehicle acceleration upward = (Q − Mv g)/Mv (massless
    // axle: the wheel force is the spring force).
    let ours: Vec<(f64, f64, f64)> = rows.iter().map(|r| (r[0], -r[1], (r[2] + r[3] - mv * g) / mv)).collect();
    let at = |t: f64| reference[((t / 1e-5).round() as usize).clamp(1, reference.len()) - 1];
    let peak_ref_w = reference.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let peak_ref_a = reference.iter().map(|r| r.2.abs()).fold(0.0, f64::max);
    let peak_w = ours.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    let peak_a = ours.iter().map(|r| r.2.abs()).fold(0.0, f64::max);
    let max_dw = ours.iter().skip(1).map(|r| (r.1 - at(r.0).1).abs()).fold(0.0, f64::max);
    let max_da = ours.iter().skip(1).map(|r| (r.2 - at(r.0).2).abs()).fold(0.0, f64::max);
    eprintln!(
        "sprung mass: peak deflection {:.4} mm vs {:.4} mm ({:+.3} %), max deviation {:.3} % of peak; peak vehicle acceleration {:.4} vs {:.4} m/s² ({:+.3} %), max deviation {:.3} % of peak; iterations/step {:.2}",
        peak_w * 1e3, peak_ref_w * 1e3, 100.0 * (peak_w / peak_ref_w - 1.0), 100.0 * max_dw / peak_ref_w,
        peak_a, peak_ref_a, 100.0 * (peak_a / peak_ref_a - 1.0), 100.0 * max_da / peak_ref_a, summary.mean_iterations
    );
    assert!((peak_w / peak_ref_w - 1.0).abs() < 0.01, "peak deflection {peak_w} vs {peak_ref_w}");
    assert!((peak_a / peak_ref_a - 1.0).abs() < 0.01, "peak vehicle acceleration {peak_a} vs {peak_ref_a}");

    // The monolithic reference on the same models, in process: forces within 0.1 % of Q0 and
    // deflections within 0.1 % of the peak at every step.
    use railbridge::monolithic::{Monolithic, MonolithicOptions};
    use railbridge::structure::{SimpleSpanBridge, SimpleSpanParams};
    use railbridge::vehicle::{ConicalContact, TrainDefinition, TrainInputs, TrainModel, TrainSettings};
    let def = TrainDefinition::from_file(&shipped_trains_dir().join("sprung_mass.toml")).unwrap();
    let settings = TrainSettings { speed: v, x_start: 0.0, hht_alpha: 0.0, max_step: h, ..Default::default() };
    let mut train = TrainModel::new(def, settings, Arc::new(ConicalContact::typical(0.43, 0.7465, 0.15)), None, vec![None]).unwrap();
    train.initialize(TrainInputs::zeros(1, 1)).unwrap();
    let params = SimpleSpanParams { length: l, ei_y: ei, mass: m, zeta: 0.0, elements: 40, ..SimpleSpanParams::default() };
    let mut mono = Monolithic::new(train, SimpleSpanBridge::new(&params, 1).unwrap(), MonolithicOptions::default()).unwrap();
    let q0 = mv * g / 2.0;
    let (mut dq, mut dw) = (0.0f64, 0.0f64);
    for r in rows.iter().skip(1) {
        mono.step(h).unwrap();
        assert!((mono.time() - r[0]).abs() < 1e-9);
        let q_mono = -mono.forces()[2];
        dq = dq.max((q_mono - r[2]).abs());
        dw = dw.max((mono.structure.midspan().uz - r[1]).abs());
    }
    eprintln!("monolithic vs co-simulation: wheel load within {:.2e} of Q0, midspan within {:.2e} of its peak", dq / q0, dw / peak_w);
    assert!(dq <= 1e-3 * q0 && dw <= 1e-3 * peak_w);
}

/// Copy `src`'s modelDescription.xml through `edit` into a new FMU at `dst`; returns the edited text.
fn edit_description(src: &Path, dst: &Path, edit: impl Fn(&str) -> String) -> String {
    let text = std::cell::RefCell::new(String::new());
    rewrite_fmu(
        src,
        dst,
        |name, data| {
            if name != "modelDescription.xml" {
                return Some(data);
            }
            let t = edit(&String::from_utf8(data).unwrap());
            *text.borrow_mut() = t.clone();
            Some(t.into_bytes())
        },
        &[],
    );
    text.into_inner()
}

/// 1-based number of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("{needle} not found")) + 1
}

#[test]
fn a_start_value_that_is_not_a_number_is_refused_with_file_line_variable_and_value() {
    let d = tmpdir("startzero");
    let bad = d.join("zero.fmu");
    let text = edit_description(&dist("bridge.fmu"), &bad, |t| {
        let i = t.find("name=\"span.L\"").unwrap();
        let j = i + t[i..].find("start=\"21\"").unwrap();
        format!("{}start=\"zero\"{}", &t[..j], &t[j + "start=\"21\"".len()..])
    });
    let line = line_of(&text, "name=\"span.L\"");
    let e = Fmu::load(&bad).err().expect("refused").to_string();
    assert_eq!(
        e,
        format!(
            "{}!/modelDescription.xml:{line}: variable \"span.L\": attribute start=\"zero\" is not a valid Float64 (expected a number, e.g. 0, -2.5 or 1e-3)",
            bad.display()
        )
    );
}

#[test]
fn a_description_without_instantiation_token_is_refused_by_the_master_naming_the_file() {
    let d = tmpdir("notoken");
    let bad = d.join("notoken.fmu");
    let text = edit_description(&dist("bridge.fmu"), &bad, |t| {
        let i = t.find(" instantiationToken=\"").unwrap();
        let j = i + " instantiationToken=\"".len() + t[i + " instantiationToken=\"".len()..].find('"').unwrap();
        format!("{}{}", &t[..i], &t[j + 1..])
    });
    let line = line_of(&text, "<fmiModelDescription");
    let e = Fmu::load(&bad).err().expect("refused").to_string();
    assert!(
        e.starts_with(&format!("{}!/modelDescription.xml:{line}: <fmiModelDescription> lacks the required attribute instantiationToken", bad.display())),
        "{e}"
    );
}

/// Copy `src` entry by entry (compressed data as is) and add `copies` entries of `size` zero bytes.
fn add_zero_entries(src: &Path, dst: &Path, size: usize, copies: usize) {
    let mut r = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..r.len() {
        w.raw_copy_file(r.by_index_raw(i).unwrap()).unwrap();
    }
    w.start_file("resources/zeros0.bin", zip::write::SimpleFileOptions::default()).unwrap();
    let chunk = vec![0u8; 1 << 20];
    let mut left = size;
    while left > 0 {
        let n = left.min(chunk.len());
        w.write_all(&chunk[..n]).unwrap();
        left -= n;
    }
    w.finish().unwrap();
    if copies > 1 {
        // Duplicate the compressed zeros without compressing them again.
        let tmp = dst.with_extension("tmp");
        std::fs::rename(dst, &tmp).unwrap();
        let mut r = zip::ZipArchive::new(std::fs::File::open(&tmp).unwrap()).unwrap();
        let mut w = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
        for i in 0..r.len() {
            w.raw_copy_file(r.by_index_raw(i).unwrap()).unwrap();
        }
        for k in 1..copies {
            w.raw_copy_file_rename(r.by_name("resources/zeros0.bin").unwrap(), format!("resources/zeros{k}.bin")).unwrap();
        }
        w.finish().unwrap();
        std::fs::remove_file(tmp).unwrap();
    }
}

#[test]
fn zip_bombs_are_refused_on_their_declared_size_before_anything_is_written() {
    use railbridge::master::archive::{unpack_with, UnpackLimits, DIR_PREFIX};
    let d = tmpdir("bomb");
    let nothing_unpacked = |fmu: &Path| {
        let base = d.join("base");
        std::fs::create_dir_all(&base).unwrap();
        assert!(unpack_with(fmu, &base, UnpackLimits::default()).is_err());
        assert_eq!(std::fs::read_dir(&base).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with(DIR_PREFIX)).count(), 0);
    };
    // 256 MiB of zeros in one entry (about 256 KiB compressed).
    let one = d.join("one.fmu");
    add_zero_entries(&dist("bridge.fmu"), &one, 256 << 20, 1);
    let e = Fmu::load(&one).err().expect("refused").to_string();
    assert_eq!(
        e,
        format!("{}: refused entry \"resources/zeros0.bin\": it declares an unpacked size of 256 MiB, over the limit of 64 MiB (67108864 bytes) per entry", one.display())
    );
    nothing_unpacked(&one);
    // Five entries of 60 MiB: each under the per-entry cap, together over the 256 MiB total.
    let five = d.join("five.fmu");
    add_zero_entries(&dist("bridge.fmu"), &five, 60 << 20, 5);
    let e = Fmu::load(&five).err().expect("refused").to_string();
    assert!(
        e.contains("refused entry \"resources/zeros4.bin\": the entries up to it declare an unpacked size of")
            && e.ends_with("over the limit of 256 MiB (268435456 bytes) for all entries together"),
        "{e}"
    );
    nothing_unpacked(&five);
    // The shipped units are far below the caps.
    for name in ["train.fmu", "bridge.fmu"] {
        let mut r = zip::ZipArchive::new(std::fs::File::open(dist(name)).unwrap()).unwrap();
        let (total, largest) = (0..r.len()).map(|i| r.by_index_raw(i).unwrap().size()).fold((0, 0), |(t, m), s| (t + s, m.max(s)));
        eprintln!("{name}: {total} bytes unpacked, largest entry {largest} bytes");
        assert!(largest * 4 < UnpackLimits::default().per_entry && total * 4 < UnpackLimits::default().total);
    }
}

/// Unpack directories of process `pid` under `base`.
fn dirs_of(base: &Path, pid: u32) -> Vec<PathBuf> {
    let prefix = format!("{}{pid}-", railbridge::master::archive::DIR_PREFIX);
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(base).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with(&prefix)).map(|e| e.path()).collect();
    v.sort();
    v
}

/// Start a long co-simulation run of the CLI with its temporary directory in `base`, and wait until
/// it has unpacked both units and started recording.
fn start_long_run(base: &Path) -> std::process::Child {
    let out = base.join("r.csv");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(["cosim", "--train"])
        .arg(dist("train.fmu"))
        .arg("--bridge")
        .arg(dist("bridge.fmu"))
        .args(["--stop", "100000", "--out"])
        .arg(&out)
        .env("TMPDIR", base)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // A bound on the wait, not a timing assertion: loading takes well under a second normally.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    while !(out.is_file() && dirs_of(base, child.id()).len() == 2) {
        if let Some(st) = child.try_wait().unwrap() {
            panic!("the run ended early with {st}");
        }
        assert!(std::time::Instant::now() < deadline, "the run did not start within 300 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

#[test]
fn a_run_killed_with_sigkill_leaves_its_directories_and_the_next_unpack_removes_them() {
    use railbridge::master::archive::{unpack_with, UnpackLimits};
    use std::os::unix::process::ExitStatusExt;
    let base = tmpdir("sigkill");
    let mut child = start_long_run(&base);
    let pid = child.id();
    child.kill().unwrap();
    assert_eq!(child.wait().unwrap().signal(), Some(libc::SIGKILL));
    let left = dirs_of(&base, pid);
    assert_eq!(left.len(), 2, "a SIGKILL cannot be handled: the two unpack directories stay ({left:?})");
    let next = unpack_with(&dist("bridge.fmu"), &base, UnpackLimits::default()).unwrap();
    assert!(left.iter().all(|d| !d.exists()), "stale directories of the dead run remain: {left:?}");
    assert_eq!(dirs_of(&base, std::process::id()), vec![next.dir().to_path_buf()]);
    drop(next);
    assert!(dirs_of(&base, std::process::id()).is_empty());
}

#[test]
fn a_run_stopped_with_sigterm_or_sigint_removes_its_directories_and_dies_of_the_signal() {
    use std::os::unix::process::ExitStatusExt;
    for sig in [libc::SIGTERM, libc::SIGINT] {
        let base = tmpdir(&format!("signal{sig}"));
        let mut child = start_long_run(&base);
        let pid = child.id();
        // SAFETY: pid is our child, not yet reaped.
        assert_eq!(unsafe { libc::kill(pid as i32, sig) }, 0);
        assert_eq!(child.wait().unwrap().signal(), Some(sig));
        assert!(dirs_of(&base, pid).is_empty(), "signal {sig}: left {:?}", dirs_of(&base, pid));
    }
}
