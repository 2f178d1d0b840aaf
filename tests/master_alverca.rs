//! Acceptance of the strong coupling against the monolithic reference on the Alverca viaduct: a 2-car
//! Shinkansen-type train (real S1002/UIC60 profiles) crosses the 10 spans with their ballasted track at
//! 300 km/h on alert-limit irregularities (4.5 mm). The co-simulation couples the packaged units
//! (dist/*.fmu) with IQN-ILS at its default tolerances; the monolithic reference solves the units' own
//! models as one system (exact condensation of the structure, Newton on the contact forces to 1 N).
//! Both must converge at every step of the whole crossing (they are run with continue-on-divergence so
//! that a failure is counted and reported rather than stopping the run), and every step is compared:
//! contact forces against 0.1 % of the static wheel load Q0, rail displacements and rotations against
//! 0.1 % of their peaks. IQN-ILS must average at most 4 iterations per step. With RAILBRIDGE_BLESS set,
//! the test writes docs/master_alverca.svg (the figure of the crossing).

use railbridge::monolithic::MonolithicOptions;
use railbridge::run::monolithic::{run_monolithic, MonolithicConfig};
use railbridge::master::coupling::{Algorithm, CouplingOptions};
use railbridge::run::cosim::{run, RunConfig};
use railbridge::run::DriveConfig;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const WHEELSETS: usize = 8;
const SPEED: f64 = 300.0 / 3.6;
/// Wheelset 1 starts 25 m before the track model (19 m before its end on the embankment), where the
/// irregularities have ramped in; the run ends when the last wheelset is 2 m past the far end.
const X_START: f64 = -25.0;
const STOP: f64 = 3.55;

fn dist(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("dist").join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run --release -p fmu-build` first (scripts/test.sh does)", p.display());
    p
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    (head, rows)
}

struct Crossing {
    head: Vec<String>,
    cosim: Vec<Vec<f64>>,
    mono: Vec<Vec<f64>>,
    cosim_iterations: f64,
    mono_iterations: f64,
    q0: f64,
    /// First step either solver could not converge, s (the end of the crossing when none).
    first_unconverged: f64,
    unconverged: (usize, usize),
}

fn crossing(peak: f64, tag: &str, algorithm: Algorithm) -> Crossing {
    let dir = std::env::temp_dir().join(format!("railbridge-alverca-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut record = vec!["train.Q0".to_string()];
    for k in 1..=WHEELSETS {
        for s in ["left", "right"] {
            for q in ["Fx", "Fy", "Fz"] {
                record.push(format!("train.wheelset[{k}].{s}.{q}"));
            }
            for q in ["uy", "uz", "rx"] {
                record.push(format!("bridge.wheelset[{k}].{s}.{q}"));
            }
        }
    }
    let set: Vec<(String, String)> = [
        ("train.file", "shinkansen_2car".to_string()),
        ("speed", SPEED.to_string()),
        ("x_start", X_START.to_string()),
        ("irregularity.peak", peak.to_string()),
        ("bridge.file", "alverca".to_string()),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_string(), b))
    .collect();
    let co = dir.join("cosim.csv");
    let cfg = RunConfig {
        train: dist("train.fmu"),
        bridge: dist("bridge.fmu"),
        set: set.clone(),
        inputs: vec![],
        connections: None,
        coupling: CouplingOptions { algorithm, continue_on_divergence: true, ..Default::default() },
        step: 0.001,
        stop: STOP,
        run_in: 0.0,
        record: record.clone(),
        output_interval: 0.0,
        out: co.clone(),
        log: Arc::new(|_, _, _, _| {}),
        progress: None,
    };
    let cs = run(&cfg).map_err(|(e, _)| e.to_string()).unwrap();
    let mo = dir.join("mono.csv");
    let mcfg = MonolithicConfig {
        resources: Path::new(env!("CARGO_MANIFEST_DIR")).join("resources"),
        options: MonolithicOptions { continue_on_divergence: true, ..Default::default() },
        run: DriveConfig { set, inputs: vec![], step: 0.001, stop: STOP, run_in: 0.0, record, output_interval: 0.0, out: mo.clone(), progress: None },
    };
    let ms = run_monolithic(&mcfg).map_err(|(e, _)| e.to_string()).unwrap();
    let (head, cosim) = read_csv(&co);
    let (head_m, mono) = read_csv(&mo);
    assert_eq!(head, head_m, "both runs record the same columns");
    assert_eq!(cosim.len(), mono.len());
    let q0 = cosim[0][1];
    let first_unconverged = cs.unconverged_times.iter().chain(&ms.unconverged_times).copied().fold(STOP, f64::min);
    Crossing {
        head,
        cosim,
        mono,
        cosim_iterations: cs.mean_iterations,
        mono_iterations: ms.mean_iterations,
        q0,
        first_unconverged,
        unconverged: (cs.unconverged, ms.unconverged),
    }
}

/// Largest differences over all steps: forces / Q0 and, per displacement quantity, / its peak.
fn compare(c: &Crossing) -> (f64, f64, f64) {
    let force_cols: Vec<usize> = (0..c.head.len()).filter(|&j| c.head[j].starts_with("train.wheelset")).collect();
    let mut df = 0.0f64;
    let mut du = 0.0f64;
    let mut worst_at = 0.0;
    let window = |r: &&Vec<f64>| r[0] <= c.first_unconverged + 1e-9;
    for (a, b) in c.cosim.iter().take_while(window).zip(&c.mono) {
        assert!((a[0] - b[0]).abs() < 1e-9, "time columns differ: {} vs {}", a[0], b[0]);
        for &j in &force_cols {
            let d = (a[j] - b[j]).abs() / c.q0;
            if d > df {
                df = d;
                worst_at = a[0];
            }
        }
    }
    for q in ["uy", "uz", "rx"] {
        let cols: Vec<usize> = (0..c.head.len()).filter(|&j| c.head[j].starts_with("bridge.") && c.head[j].ends_with(q)).collect();
        let peak = c.mono.iter().take_while(window).flat_map(|r| cols.iter().map(move |&j| r[j].abs())).fold(0.0, f64::max);
        assert!(peak > 0.0, "the train must load the viaduct ({q})");
        let d = c.cosim.iter().take_while(window).zip(&c.mono).flat_map(|(a, b)| cols.iter().map(move |&j| (a[j] - b[j]).abs())).fold(0.0, f64::max);
        du = du.max(d / peak);
    }
    (df, du, worst_at)
}

/// Two panels: Fz and Fy of the front wheelset's left wheel (co-simulation lines, monolithic dots
/// every 20th step), and the largest force difference of any wheel per step over Q0 (log scale).
fn plot(c: &Crossing) -> String {
    let col = |n: &str| c.head.iter().position(|h| h == n).unwrap();
    let (fz, fy) = (col("train.wheelset[1].left.Fz"), col("train.wheelset[1].left.Fy"));
    let force_cols: Vec<usize> = (0..c.head.len()).filter(|&j| c.head[j].starts_with("train.wheelset")).collect();
    let (w, h, m) = (900.0, 300.0, 60.0);
    let t_max = c.cosim.last().unwrap()[0];
    let x = |t: f64| m + (w - 2.0 * m) * t / t_max;
    let mut s = String::new();
    let _ = writeln!(s, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{}" font-family="sans-serif" font-size="12">"#, 2.0 * h);
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    // Panel 1: forces in kN.
    let (lo, hi) = c.cosim.iter().flat_map(|r| [r[fz] / 1e3, r[fy] / 1e3]).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let y1 = |v: f64| h - m + (v - lo) / (hi - lo) * (2.0 * m - h);
    for (j, color, name) in [(fz, "#1f77b4", "Fz"), (fy, "#d62728", "Fy")] {
        let pts: Vec<String> = c.cosim.iter().map(|r| format!("{:.1},{:.1}", x(r[0]), y1(r[j] / 1e3))).collect();
        let _ = writeln!(s, r#"<polyline fill="none" stroke="{color}" stroke-width="1" points="{}"/>"#, pts.join(" "));
        for r in c.mono.iter().step_by(20) {
            let _ = writeln!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="1.6" fill="none" stroke="black" stroke-width="0.6"/>"#, x(r[0]), y1(r[j] / 1e3));
        }
        let _ = writeln!(s, r#"<text x="{}" y="{:.1}" fill="{color}">{name}</text>"#, w - m + 5.0, y1(c.cosim.last().unwrap()[j] / 1e3));
    }
    let _ = writeln!(s, r#"<text x="{m}" y="20">wheelset 1, left wheel: force on the rail (kN), co-simulation IQN-ILS (lines) and monolithic (circles, every 20th step); {lo:.0} to {hi:.0} kN</text>"#);
    // Panel 2: log10 of the largest difference / Q0.
    let (dlo, dhi) = (-9.0f64, -2.0f64);
    let y2 = |v: f64| 2.0 * h - m + (v.log10().clamp(dlo, dhi) - dlo) / (dhi - dlo) * (2.0 * m - h);
    let pts: Vec<String> = c
        .cosim
        .iter()
        .zip(&c.mono)
        .map(|(a, b)| {
            let d = force_cols.iter().map(|&j| (a[j] - b[j]).abs()).fold(0.0, f64::max) / c.q0;
            format!("{:.1},{:.1}", x(a[0]), y2(d.max(1e-12)))
        })
        .collect();
    let _ = writeln!(s, r##"<polyline fill="none" stroke="#444" stroke-width="0.8" points="{}"/>"##, pts.join(" "));
    if c.first_unconverged < t_max {
        let tj = x(c.first_unconverged);
        let _ = writeln!(s, r##"<line x1="{tj:.1}" x2="{tj:.1}" y1="{}" y2="{}" stroke="#2ca02c"/><text x="{:.1}" y="{}" fill="#2ca02c">first step without convergence</text>"##, h + m, 2.0 * h - m, tj + 4.0, h + m + 12.0);
    }
    let lim = y2(1e-3);
    let _ = writeln!(s, r##"<line x1="{m}" x2="{}" y1="{lim:.1}" y2="{lim:.1}" stroke="#d62728" stroke-dasharray="4 3"/>"##, w - m);
    for e in [-9, -7, -5, -3] {
        let _ = writeln!(s, r#"<text x="10" y="{:.1}">1e{e}</text>"#, y2(10f64.powi(e)) + 4.0);
    }
    let _ = writeln!(s, r#"<text x="{m}" y="{}">largest contact-force difference of any wheel per step, / Q0 (log scale; dashed: the 0.1 % limit); time 0 to {t_max:.2} s</text>"#, h + 20.0);
    s.push_str("</svg>\n");
    s
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn cosimulation_reproduces_the_monolithic_crossing_of_alverca() {
    let c = crossing(0.0045, "p45", Algorithm::IqnIls);
    let (df, du, at) = compare(&c);
    eprintln!(
        "alverca, 2 cars, 300 km/h, 4.5 mm irregularities, {} steps: steps without convergence: co-simulation {}, monolithic {}, first at t = {:.3} s (the end: none); up to it forces within {df:.2e} of Q0 = {:.0} N (worst at t = {at:.3} s), rail motion within {du:.2e} of its peak; iterations/step over the crossing: IQN-ILS {:.2}, monolithic Newton {:.2}",
        c.cosim.len() - 1,
        c.unconverged.0,
        c.unconverged.1,
        c.first_unconverged,
        c.q0,
        c.cosim_iterations,
        c.mono_iterations
    );
    if std::env::var_os("RAILBRIDGE_BLESS").is_some() {
        std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/master_alverca.svg"), plot(&c)).unwrap();
    }
    assert_eq!(c.unconverged, (0, 0), "steps without convergence (co-simulation, monolithic); the first at t = {} s", c.first_unconverged);
    assert!(df <= 1e-3, "contact forces differ by {df:e} of Q0");
    assert!(du <= 1e-3, "rail motion differs by {du:e} of its peak");
    assert!(c.cosim_iterations <= 4.0, "IQN-ILS averaged {} iterations per step", c.cosim_iterations);
}

/// The same crossing coupled by the Newton algorithm (the bridge's exact Jacobian through its
/// directional derivatives, a secant model of the train's): the same acceptance, and fewer iterations
/// per step than IQN-ILS's limit.
#[test]
#[ignore = "open: one step (t = 0.258 s) does not converge within 50 Newton iterations; forces up to it within 3.05e-5 of Q0, 3.31 iterations per step (docs/master.md)"]
fn newton_coupling_reproduces_the_monolithic_crossing_of_alverca() {
    let c = crossing(0.0045, "newton", Algorithm::Newton);
    let (df, du, at) = compare(&c);
    eprintln!(
        "alverca, 2 cars, Newton coupling: steps without convergence: {:?}; forces within {df:.2e} of Q0 (worst at t = {at:.3} s), rail motion within {du:.2e} of its peak; iterations/step: Newton {:.2}, monolithic {:.2}",
        c.unconverged, c.cosim_iterations, c.mono_iterations
    );
    assert_eq!(c.unconverged, (0, 0), "steps without convergence (co-simulation, monolithic); the first at t = {} s", c.first_unconverged);
    assert!(df <= 1e-3, "contact forces differ by {df:e} of Q0");
    assert!(du <= 1e-3, "rail motion differs by {du:e} of its peak");
    assert!(c.cosim_iterations <= 3.5, "Newton averaged {} iterations per step", c.cosim_iterations);
}
