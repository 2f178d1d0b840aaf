//! Sweeps run end to end with the packed units (dist/*.fmu, `cargo run --release -p fmu-build`):
//! points equal separate `railbridge run`s bit for bit whatever --jobs, resume after a kill, the chart
//! and plot series equal the tables, and bad input gives clear errors with the finished points kept.
//! Small and quick: the Shinkansen-type car on the v1 span, 0.25 s of simulated time per point.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_railbridge");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn units_ready() -> bool {
    Path::new("dist/train.fmu").is_file() && Path::new("dist/bridge.fmu").is_file()
}

/// A base scenario: `speed` km/h, earthquake `ag`, a short stop time.
fn scenario(speed: f64, ag: Option<f64>, stop: f64, extra: &str) -> String {
    let eq = ag.map(|a| format!("[earthquake]\nag = {a}\nseed = 3\n")).unwrap_or_default();
    format!("[train]\nfile = \"shinkansen\"\nspeed_kmh = {speed}\nx_start = -5\n[track]\nirregularity_peak = 0.0045\nseed = 2\n[bridge]\n{extra}{eq}[run]\nstop = {stop}\ncontinue_on_divergence = true\n")
}

fn sweep_file(dir: &Path, speeds: &str, ags: &str, stop: f64, extra: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), scenario(300.0, Some(1.0), stop, extra)).unwrap();
    let p = dir.join("sweep.toml");
    std::fs::write(&p, format!("base = \"base.toml\"\n[axes]\nspeed_kmh = {speeds}\nearthquake.ag = {ags}\n")).unwrap();
    p
}

fn railbridge(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "exit {:?}\nstdout: {}\nstderr: {}", o.status, String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// The table without the wall-time column (the only one that differs between two runs).
fn without_wall(table: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(table).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let w = header.iter().position(|h| *h == "wall_s").unwrap();
    std::iter::once(header.join(","))
        .chain(lines.map(|l| {
            let f = railbridge::run::sweep::split_csv(l);
            f.iter().enumerate().filter(|(i, _)| *i != w).map(|(_, s)| s.clone()).collect::<Vec<_>>().join(",")
        }))
        .collect()
}

#[test]
fn sweep_points_equal_separate_runs_whatever_jobs() {
    if !units_ready() {
        panic!("dist/train.fmu and dist/bridge.fmu are needed: cargo run --release -p fmu-build");
    }
    let d = tmp("identity");
    let sweep = sweep_file(&d, "[300, 350]", "[0, 1.2]", 0.25, "");
    let mut tables = Vec::new();
    for jobs in ["1", "2"] {
        let out = d.join(format!("jobs{jobs}"));
        ok(&railbridge(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", jobs, "--keep-histories"]));
        tables.push(without_wall(&out.join("points.csv")));
    }
    assert_eq!(tables[0], tables[1], "--jobs 1 and --jobs 2 differ");
    assert_eq!(tables[0].len(), 5);
    // Each point against a separate `railbridge run` of the same scenario.
    for (k, (speed, ag)) in [(300.0, None), (300.0, Some(1.2)), (350.0, None), (350.0, Some(1.2))].into_iter().enumerate() {
        let s = d.join(format!("p{k}.toml"));
        std::fs::write(&s, scenario(speed, ag, 0.25, "")).unwrap();
        let out = d.join(format!("run{k}"));
        ok(&railbridge(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let a = std::fs::read(out.join("results.csv")).unwrap();
        for jobs in ["1", "2"] {
            let b = std::fs::read(d.join(format!("jobs{jobs}/points/{k}/results.csv"))).unwrap();
            assert!(a == b, "point {k} (--jobs {jobs}) differs from its separate run");
        }
        // `run` writes its default plot beside its results, its series equal to the results' columns.
        assert!(std::fs::metadata(out.join("plot.png")).unwrap().len() > 1000);
        check_plot_series(&out.join("results.csv"), &out.join("plot.csv"));
    }
    // Chart of the sweep: files written, series equal to the results table.
    let dir = d.join("jobs1");
    ok(&railbridge(&["chart", dir.to_str().unwrap()]));
    check_chart(&dir);
    // Plot of a point's time histories.
    let res = dir.join("points/3/results.csv");
    ok(&railbridge(&["plot", res.to_str().unwrap(), "--signal", "wheelset[1].left.nadal", "--signal", "max.prudhomme", "--out", dir.join("p3").to_str().unwrap()]));
    for ext in ["png", "svg"] {
        assert!(std::fs::metadata(dir.join(format!("p3.{ext}"))).unwrap().len() > 1000);
    }
    check_plot_series(&res, &dir.join("p3.csv"));
    let _ = std::fs::remove_dir_all(&d);
}

/// Every column of the plot's series equals the column of the same name in the results file.
fn check_plot_series(results: &Path, series: &Path) {
    let read = |p: &Path| {
        let t = std::fs::read_to_string(p).unwrap();
        let mut l = t.lines();
        let h: Vec<String> = l.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<String>> = l.map(|r| r.split(',').map(String::from).collect()).collect();
        (h, rows)
    };
    let (rh, rr) = read(results);
    let (sh, sr) = read(series);
    assert_eq!(rr.len(), sr.len());
    assert!(sh.len() >= 2);
    for (j, name) in sh.iter().enumerate() {
        let i = rh.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name} not in {}", results.display()));
        for (a, b) in rr.iter().zip(&sr) {
            assert_eq!(a[i].parse::<f64>().unwrap(), b[j].parse::<f64>().unwrap(), "{name}");
        }
    }
}

fn check_chart(dir: &Path) {
    use railbridge::run::boundary::{boundaries, Envelope};
    let png = std::fs::read(dir.join("chart.png")).unwrap();
    assert!(png.len() > 5000 && png.starts_with(b"\x89PNG"));
    let svg = std::fs::read_to_string(dir.join("chart.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Running-safety chart"));
    let (_, rows) = railbridge::run::sweep::read_table(&dir.join("points.csv")).unwrap();
    // Markers: one per row of the table, at its speed and intensity, with its status.
    let pts = std::fs::read_to_string(dir.join("chart_points.csv")).unwrap();
    let lines: Vec<&str> = pts.lines().skip(1).collect();
    assert_eq!(lines.len(), rows.len());
    for (l, r) in lines.iter().zip(&rows) {
        let f = railbridge::run::sweep::split_csv(l);
        assert_eq!((f[0].parse::<usize>().unwrap(), f[1].parse::<f64>().unwrap(), f[2].parse::<f64>().unwrap(), f[4].as_str()), (r.point.index, r.point.speed_kmh, r.point.intensity, r.status.as_str()));
    }
    // Lines: the boundary of the table.
    let b = std::fs::read_to_string(dir.join("chart_boundary.csv")).unwrap();
    let lines: Vec<&str> = b.lines().skip(1).collect();
    let exp = boundaries(&rows, Envelope::Max);
    assert_eq!(lines.len(), exp.len());
    for (l, e) in lines.iter().zip(&exp) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0].parse::<f64>().unwrap(), e.speed_kmh);
        for (c, lim) in e.criteria.iter().enumerate() {
            assert_eq!(f[1 + 2 * c].parse::<f64>().ok(), lim.map(|x| x.value()));
        }
        assert_eq!(f[7].parse::<f64>().unwrap(), e.overall.value());
        assert_eq!(f[9], e.controlling);
    }
}

#[test]
fn resume_after_a_kill_loses_and_repeats_no_point() {
    if !units_ready() {
        panic!("dist/train.fmu and dist/bridge.fmu are needed: cargo run --release -p fmu-build");
    }
    let d = tmp("resume");
    let sweep = sweep_file(&d, "[250, 300, 350]", "[0, 1.2]", 0.2, "");
    let out = d.join("out");
    let table = out.join("points.csv");
    let mut child = Command::new(BIN).args(["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1"]).stdout(std::process::Stdio::null()).spawn().unwrap();
    let complete = |t: &Path| std::fs::read_to_string(t).map(|s| s.matches('\n').count().saturating_sub(1)).unwrap_or(0);
    while complete(&table) < 2 {
        if child.try_wait().unwrap().is_some() {
            panic!("the sweep ended before it could be killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = std::fs::read_to_string(&table).unwrap();
    let finished: Vec<&str> = before.lines().skip(1).filter(|l| !l.is_empty()).collect();
    let n_before = before.matches('\n').count() - 1;
    assert!((2..6).contains(&n_before), "{n_before} points before the kill");
    let o = ok(&railbridge(&["sweep", sweep.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2"]));
    assert!(o.contains(&format!("{} points run, {} found finished", 6 - n_before, n_before)), "{o}");
    let after = std::fs::read_to_string(&table).unwrap();
    let rows: Vec<&str> = after.lines().skip(1).collect();
    assert_eq!(rows.len(), 6);
    let idx: Vec<usize> = rows.iter().map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert_eq!(idx, (0..6).collect::<Vec<_>>(), "each point once, in order");
    for f in finished.iter().take(n_before) {
        assert!(rows.contains(f), "finished row lost or re-run: {f}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_input_gives_clear_errors_and_keeps_finished_points() {
    if !units_ready() {
        panic!("dist/train.fmu and dist/bridge.fmu are needed: cargo run --release -p fmu-build");
    }
    let d = tmp("bad");
    // A broken sweep file: file, key and problem.
    let broken = d.join("broken.toml");
    std::fs::write(&broken, "base = \"base.toml\"\n[axes]\nspeed_kmh = []\n").unwrap();
    std::fs::write(d.join("base.toml"), scenario(300.0, Some(1.0), 0.1, "")).unwrap();
    let o = railbridge(&["sweep", broken.to_str().unwrap(), "--out", d.join("x").to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains(&format!("{}: axes.speed_kmh: empty axis", broken.display())), "{e}");
    // A missing train file: every point records the error naming the file once.
    std::fs::write(d.join("base.toml"), scenario(300.0, Some(1.0), 0.1, "").replace("\"shinkansen\"", "\"t.toml\"")).unwrap();
    std::fs::write(d.join("s.toml"), "base = \"base.toml\"\n[axes]\nspeed_kmh = [300, 350]\n").unwrap();
    let out = d.join("missing");
    ok(&railbridge(&["sweep", d.join("s.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let t = std::fs::read_to_string(out.join("points.csv")).unwrap();
    assert_eq!(t.lines().count(), 3);
    assert!(t.contains("train.file: no file `t.toml`") && !t.contains("t.toml.toml"), "{t}");
    // A missing bridge file (length not given): named with its key.
    std::fs::write(d.join("base.toml"), scenario(300.0, Some(1.0), 0.1, "file = \"nowhere\"\n")).unwrap();
    let out = d.join("nobridge");
    ok(&railbridge(&["sweep", d.join("s.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let t = std::fs::read_to_string(out.join("points.csv")).unwrap();
    assert!(t.contains("bridge.file: no file `nowhere`"), "{t}");
    // An unwritable output directory (under a regular file).
    let o = railbridge(&["sweep", d.join("s.toml").to_str().unwrap(), "--out", d.join("base.toml/out").to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("base.toml/out"), "{e}");
    // A point whose unit fails (the bridge unit cannot find its bridge file), after a finished point:
    // the finished point is kept, the failed one is recorded with the unit's reason.
    std::fs::write(d.join("base.toml"), scenario(300.0, Some(1.0), 0.1, "")).unwrap();
    std::fs::write(d.join("one.toml"), "base = \"base.toml\"\n[axes]\nspeed_kmh = [300]\n").unwrap();
    let out = d.join("unit");
    ok(&railbridge(&["sweep", d.join("one.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let first = std::fs::read_to_string(out.join("points.csv")).unwrap();
    std::fs::write(d.join("base.toml"), scenario(300.0, Some(1.0), 0.1, "length = 21\nfile = \"nowhere\"\n")).unwrap();
    ok(&railbridge(&["sweep", d.join("s.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let t = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let rows: Vec<&str> = t.lines().collect();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[1], first.lines().nth(1).unwrap(), "finished point changed");
    assert!(rows[2].starts_with("1,350,") && rows[2].contains("error: ") && rows[2].contains("nowhere"), "{}", rows[2]);
    let _ = std::fs::remove_dir_all(&d);
}
