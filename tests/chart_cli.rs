//! `railbridge chart` and `railbridge plot` on hand-written files (no simulation, quick): the chart of a
//! results table given as a file, with `--out`, one chart per criterion and the boundaries computed by
//! hand; the plot of several results files over each other, with a wheel's unloading derived from its
//! vertical force; bad input refused with a message naming the file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_railbridge");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-chart-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn railbridge(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "exit {:?}\nstdout: {}\nstderr: {}", o.status, String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Exit status 1 (not a panic's 101) and the message on standard error.
fn refused(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "stdout: {}\nstderr: {}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

const HEADER: &str = "point,speed_kmh,ag,return_period,record,seed,nadal,nadal_signal,nadal_time,prudhomme,prudhomme_signal,prudhomme_time,unloading,unloading_signal,unloading_time,lift,lift_signal,steps,converged,mean_iterations,end_time,wall_s,status";

/// Two speeds × three intensities. By hand: at 200 km/h Nadal 0.2/0.6/1.0 crosses 0.8 at a_g = 1.5
/// (the others within up to 2); at 300 km/h Prud'homme 0.4/1.2/1.6 crosses 1.0 at 0.6/0.8 = 0.75,
/// unloading 0.2/0.5/0.95 crosses 0.9 at 1 + 0.4/0.45, Nadal within up to 2.
fn table(path: &Path) {
    let pts = [
        (200, 0.0, [0.2, 0.3, 0.1], "safe"),
        (200, 1.0, [0.6, 0.5, 0.2], "safe"),
        (200, 2.0, [1.0, 0.7, 0.3], "unsafe (nadal)"),
        (300, 0.0, [0.3, 0.4, 0.2], "safe"),
        (300, 1.0, [0.5, 1.2, 0.5], "unsafe (prudhomme)"),
        (300, 2.0, [0.7, 1.6, 0.95], "unsafe (prudhomme unloading)"),
    ];
    let mut s = format!("{HEADER}\n");
    for (k, (v, ag, c, st)) in pts.iter().enumerate() {
        s.push_str(&format!("{k},{v},{ag},,0,1,{},train.wheelset[1].left.nadal,1.0,{},train.wheelset[1].prudhomme,1.0,{},train.bogie[1].unloading,1.0,0,train.wheelset[1].left.dz,100,100,2.5,1.0,3.0,{st}\n", c[0], c[1], c[2]));
    }
    std::fs::write(path, s).unwrap();
}

/// The boundary file's rows as (speed, [nadal, prudhomme, unloading, overall], controlling).
fn boundary(path: &Path) -> Vec<(f64, [f64; 4], String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let h: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| h.iter().position(|x| *x == n).unwrap_or_else(|| panic!("no column {n} in {h:?}"));
    let (n, p, u, o, c) = (col("nadal"), col("prudhomme"), col("unloading"), col("overall"), col("controlling"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let x = |i: usize| f[i].parse::<f64>().unwrap();
            (x(0), [x(n), x(p), x(u), x(o)], f[c].to_string())
        })
        .collect()
}

#[test]
fn chart_of_a_table_file_with_out_draws_each_criterion_and_the_hand_computed_boundary() {
    let d = tmp("table");
    let t = d.join("my_results.csv");
    table(&t);
    let out = d.join("charts");
    let printed = ok(&railbridge(&["chart", t.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    for f in ["chart", "chart_nadal", "chart_prudhomme", "chart_unloading"] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(std::fs::metadata(&p).map(|m| m.len() > 1000).unwrap_or(false), "{} missing or empty", p.display());
            assert!(printed.contains(&p.display().to_string()), "{} not listed in {printed}", p.display());
        }
    }
    let png = std::fs::read(out.join("chart_panels.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // The SVG of a criterion names it in its title.
    assert!(std::fs::read_to_string(out.join("chart_prudhomme.svg")).unwrap().contains("prudhomme (limit 1)"));
    let b = boundary(&out.join("chart_boundary.csv"));
    assert_eq!(b.len(), 2);
    let want = [(200.0, [1.5, 2.0, 2.0, 1.5], "nadal"), (300.0, [2.0, 0.75, 1.0 + 0.4 / 0.45, 0.75], "prudhomme")];
    for ((v, x, c), (wv, wx, wc)) in b.iter().zip(want) {
        assert_eq!(*v, wv);
        for k in 0..4 {
            assert!((x[k] - wx[k]).abs() < 1e-12, "{v} km/h, column {k}: {} against {}", x[k], wx[k]);
        }
        assert_eq!(c, wc);
    }
    // Without --out the charts go beside the table.
    ok(&railbridge(&["chart", t.to_str().unwrap()]));
    assert!(d.join("chart_unloading.png").is_file());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn chart_refuses_a_missing_path_and_a_table_that_is_not_one() {
    let d = tmp("bad");
    let missing = d.join("nothing_here");
    let e = refused(&railbridge(&["chart", missing.to_str().unwrap()]));
    assert!(e.contains("nothing_here") && e.contains("points.csv"), "{e}");
    let t = d.join("t.csv");
    std::fs::write(&t, format!("{HEADER}\n0,200,0,,0,1,not,a,row\n")).unwrap();
    let e = refused(&railbridge(&["chart", t.to_str().unwrap()]));
    assert!(e.contains("t.csv") && e.contains("line 2"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A results file: `n` steps of 1 ms; the wheel's vertical force q(i), Nadal 0.01·i, Q0 = 60 kN.
fn results(path: &Path, n: usize, q: impl Fn(usize) -> f64) {
    let mut s = String::from("time,train.Q0,train.wheelset[2].left.Q,train.wheelset[2].left.nadal,train.wheelset[2].right.nadal\n");
    for i in 0..n {
        s.push_str(&format!("{},60000,{},{},0\n", i as f64 * 1e-3, q(i), 0.01 * i as f64));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn plot_of_several_files_draws_each_and_derives_a_wheel_unloading() {
    let d = tmp("plot");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let qa = |i: usize| 60000.0 - 1000.0 * i as f64;
    let qb = |i: usize| if i == 3 { -5.0 } else { 30000.0 };
    results(&a, 5, qa);
    results(&b, 4, qb);
    let stem = d.join("fig");
    let args = ["plot", a.to_str().unwrap(), b.to_str().unwrap(), "--label", "first, slow", "--label", "second", "--signal", "wheelset[2].left.nadal", "--signal", "wheelset[2].left.unloading", "--title", "two runs", "--out", stem.to_str().unwrap()];
    ok(&railbridge(&args));
    assert_eq!(&std::fs::read(d.join("fig.png")).unwrap()[1..4], b"PNG");
    assert!(std::fs::read_to_string(d.join("fig.svg")).unwrap().contains("two runs"));
    let csv = std::fs::read_to_string(d.join("fig.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "run,time,train.wheelset[2].left.nadal,train.wheelset[2].left.unloading");
    let rows: Vec<Vec<String>> = lines.map(railbridge::run::sweep::split_csv).collect();
    assert_eq!(rows.len(), 9);
    for (k, r) in rows.iter().enumerate() {
        let (label, i, q) = if k < 5 { ("first, slow", k, qa(k)) } else { ("second", k - 5, qb(k - 5)) };
        assert_eq!(r[0], label);
        assert!((r[1].parse::<f64>().unwrap() - i as f64 * 1e-3).abs() < 1e-15);
        assert!((r[2].parse::<f64>().unwrap() - 0.01 * i as f64).abs() < 1e-15);
        // 1 − Q/Q0, a wheel off its rail (Q < 0 is no contact) fully unloaded.
        let want = 1.0 - q.max(0.0) / 60000.0;
        assert!((r[3].parse::<f64>().unwrap() - want).abs() < 1e-15, "row {k}: {} against {want}", r[3]);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn plot_refuses_wrong_labels_and_underivable_signals() {
    let d = tmp("plotbad");
    let a = d.join("a.csv");
    results(&a, 3, |_| 1.0);
    let e = refused(&railbridge(&["plot", a.to_str().unwrap(), a.to_str().unwrap(), "--label", "one", "--signal", "nadal"]));
    assert!(e.contains("--label") && e.contains("2 files") && e.contains("got 1"), "{e}");
    // No wheelset[3] force to derive its unloading from: the file and what is missing are named.
    let e = refused(&railbridge(&["plot", a.to_str().unwrap(), "--signal", "wheelset[3].left.unloading", "--out", d.join("x").to_str().unwrap()]));
    assert!(e.contains("a.csv") && e.contains("wheelset[3].left.Q"), "{e}");
    // A zero static load cannot give an unloading.
    std::fs::write(&a, "time,train.Q0,train.wheelset[2].left.Q\n0,0,5\n").unwrap();
    let e = refused(&railbridge(&["plot", a.to_str().unwrap(), "--signal", "wheelset[2].left.unloading", "--out", d.join("y").to_str().unwrap()]));
    assert!(e.contains("a.csv") && e.contains("train.Q0") && e.contains("line 2"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
