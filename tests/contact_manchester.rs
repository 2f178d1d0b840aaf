//! Manchester contact benchmark, case: S1002 on UIC60 1:40, y = 0 … 10 mm, against the CONTACT
//! reference solution (reference/manchester-contact-benchmark.md). The reference tables are reproduced
//! below (CONTACT's conventions: mm, z down, each rail in its own frame with `y` pointing to the right
//! of the track for both rails, so `y_ours = −y_contact` for positions on the rails and wheels and for
//! the wheelset shift; roll is the same rotation; yaw and pitch change sign).
//!
//! The reference values are read from `tests/data/manchester_a22_state.csv` (the prescribed states) and
//! `tests/data/manchester_a22_contact.csv` (CONTACT's results per wheel).
//!
//! The figure `docs/contact_manchester_a22.svg` (ours against the reference) and its data
//! `docs/contact_manchester_a22.csv` are written only when `RAILBRIDGE_BLESS` is set (as the creep-table
//! test does); otherwise the test checks that the committed data still match the results (up to
//! round-off in the printed digits), so the figure cannot drift from the code unnoticed.

use railbridge::contact::*;
use railbridge::profile::FileConvention;
use std::fmt::Write as _;

/// The reference: the prescribed states (y, roll, yaw, vpitch; CONTACT frame, mm / rad / rad/s) and
/// CONTACT's results per wheel (the columns of `tests/data/manchester_a22_contact.csv` after `side`),
/// read from the committed data files (transcribed from reference/manchester-contact-benchmark.md).
struct Reference {
    state: Vec<[f64; 4]>,
    left: Vec<[f64; 15]>,
    right: Vec<[f64; 15]>,
}

/// Data rows of a CSV file (comment lines `#` and the header skipped) as `(line number, fields)`.
fn rows(path: &str) -> Vec<(usize, Vec<String>)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: cannot read the reference data: {e}"));
    let mut out = Vec::new();
    let mut header = true;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if header {
            header = false;
            continue;
        }
        out.push((i + 1, line.split(',').map(|f| f.trim().to_string()).collect()));
    }
    out
}

/// `N` numbers from `fields`, with the file and line named on a bad row.
fn numbers<const N: usize>(path: &str, line: usize, fields: &[String]) -> [f64; N] {
    assert_eq!(fields.len(), N, "{path}:{line}: expected {N} numeric columns, found {}", fields.len());
    let mut v = [0.0; N];
    for (k, f) in fields.iter().enumerate() {
        v[k] = f.parse().unwrap_or_else(|_| panic!("{path}:{line}: column {}: expected a number, found {f:?}", k + 1));
    }
    v
}

fn reference() -> Reference {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let sp = format!("{dir}/manchester_a22_state.csv");
    let state: Vec<[f64; 4]> = rows(&sp).iter().map(|(l, f)| numbers(&sp, *l, f)).collect();
    let cp = format!("{dir}/manchester_a22_contact.csv");
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for (l, f) in rows(&cp) {
        let v = numbers::<15>(&cp, l, &f[1..]);
        match f[0].as_str() {
            "left" => left.push(v),
            "right" => right.push(v),
            other => panic!("{cp}:{l}: side: expected left or right, found {other:?}"),
        }
    }
    assert_eq!(state.len(), 21, "{sp}: expected the 21 cases y = 0 … 10 mm, found {}", state.len());
    for (name, t) in [("left", &left), ("right", &right)] {
        assert_eq!(t.len(), state.len(), "{cp}: expected one {name} row per case ({}), found {}", state.len(), t.len());
        for (i, (r, st)) in t.iter().zip(&state).enumerate() {
            assert!((r[0] - st[0]).abs() < 1e-9, "{cp}: {name} row {}: y = {} mm, the state file has {} mm", i + 1, r[0], st[0]);
        }
    }
    Reference { state, left, right }
}

const I_Y: usize = 0;
const I_DELTA: usize = 2;
const I_YR: usize = 3;
const I_ZW: usize = 6;
const I_FN: usize = 7;

fn model(law: CreepLaw) -> ContactModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/contact/profiles/");
    let smoothing = std::env::var("RB_SMOOTH").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let cfg = ContactConfig {
        wheel: WheelSource::File { path: format!("{dir}S1002_mbench.txt").into(), convention: FileConvention::Contact, smoothing },
        rail: RailSource::File { path: format!("{dir}UIC60_mbench.txt").into(), convention: FileConvention::Contact, smoothing },
        r0: 0.46,
        friction: 0.30,
        shear_modulus: 82e9,
        poisson: 0.28,
        creep_law: law,
        ..Default::default()
    };
    ContactModel::new(&cfg).unwrap()
}

/// One row of our results for one wheel, in CONTACT's sign conventions for easy comparison.
#[derive(Debug, Clone, Copy)]
struct Ours {
    z_ws: f64,
    delta: f64,
    yr: f64,
    dz_w: f64,
    fn_total: f64,
    fn_main: f64,
    points: usize,
}

fn solve(m: &ContactModel, law: CreepLaw, rf: &Reference) -> Vec<[Ours; 2]> {
    let mut out = Vec::new();
    for st in rf.state.iter() {
        let (yb, roll, yaw_c, pitch) = (st[0] * 1e-3, st[1], st[2], st[3]);
        let vel = WheelsetVelocity { speed: 2.0, spin_perturbation: -pitch - 2.0 / 0.46, ..Default::default() };
        let mut pair = [None, None];
        for side in Side::BOTH {
            let (z, w) = m.settle_wheel(side, -yb, roll, -yaw_c, &vel, 10e3, law).unwrap();
            let p = *w.main_point().unwrap();
            let sg = side.sign();
            pair[side.index()] = Some(Ours {
                z_ws: -z * 1e3,
                delta: sg * p.contact_angle,
                yr: -p.rail_y * 1e3,
                dz_w: (p.rolling_radius - 0.46) * 1e3,
                fn_total: w.points.iter().flatten().map(|q| q.normal_force).sum(),
                fn_main: p.normal_force,
                points: w.points.iter().flatten().count(),
            });
        }
        out.push([pair[0].unwrap(), pair[1].unwrap()]);
    }
    out
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn manchester_a22_against_contact() {
    let law = CreepLaw::Table;
    let m = model(law);
    let rf = reference();
    let ours = solve(&m, law, &rf);
    let mut report = String::from("y_mm,side,yr_ref,yr,delta_ref,delta,zw_ref,dr,fn_ref,fn,points,z_ws_ref,z_ws\n");
    let (mut worst_pos, mut worst_ang_tread, mut worst_ang_flange, mut worst_dr_tread, mut worst_dr_flange, mut worst_fn) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    let mut worst_dr_flange_pct = 0.0f64;
    for (i, o) in ours.iter().enumerate() {
        let y = rf.state[i][I_Y];
        for (s, refr) in [(0usize, &rf.left[i]), (1usize, &rf.right[i])] {
            let w = o[s];
            let _ = writeln!(report, "{y},{},{},{:.4},{},{:.5},{},{:.4},{},{:.0},{},{},{:.4}", ["left", "right"][s], refr[I_YR], w.yr, refr[I_DELTA], w.delta, refr[I_ZW], w.dz_w, refr[I_FN], w.fn_total, w.points, refr[1], w.z_ws);
            let dpos = (w.yr - refr[I_YR]).abs();
            worst_pos = worst_pos.max(dpos);
            // Benchmark tolerance 1 mm everywhere. The conformal case (y = 0.5 mm, right wheel: a 17 mm wide,
            // 10–20 µm deep overlap) is placed at the overlap's interpenetration centre, as CONTACT does.
            if dpos > 1.0 {
                failures.push(format!("y = {y} {}: rail position {:.3} vs {:.3} mm", ["left", "right"][s], w.yr, refr[I_YR]));
            }
            let dang = (w.delta - refr[I_DELTA]).abs();
            let tread = y <= 4.5 || s == 0;
            if tread {
                worst_ang_tread = worst_ang_tread.max(dang);
            } else {
                worst_ang_flange = worst_ang_flange.max(dang);
            }
            if dang > if tread { 0.01 } else { 0.05 } {
                failures.push(format!("y = {y} {}: contact angle {:.4} vs {:.4} rad", ["left", "right"][s], w.delta, refr[I_DELTA]));
            }
            // CONTACT reports one patch per wheel; where our search finds two points of one connected
            // overlap (y = 5 mm, right wheel: flange root and the tread next to it) their sum is that patch.
            let dfn = (w.fn_total / refr[I_FN] - 1.0).abs();
            worst_fn = worst_fn.max(dfn);
            if dfn > 0.05 {
                failures.push(format!("y = {y} {}: normal force {:.0} vs {:.0} N ({} points)", ["left", "right"][s], w.fn_total, refr[I_FN], w.points));
            }
        }
        // Rolling-radius difference left − right; CONTACT's zw is the radius increase at the contact.
        let dr_ref = rf.left[i][I_ZW] - rf.right[i][I_ZW];
        let dr = o[0].dz_w - o[1].dz_w;
        let e = (dr - dr_ref).abs();
        if y <= 4.5 {
            worst_dr_tread = worst_dr_tread.max(e);
            if e > 0.2 {
                failures.push(format!("y = {y}: Δr {dr:.4} vs {dr_ref:.4} mm"));
            }
        } else {
            worst_dr_flange = worst_dr_flange.max(e);
            worst_dr_flange_pct = worst_dr_flange_pct.max(100.0 * e / dr_ref.abs());
            if e > 0.5 && e > 0.05 * dr_ref.abs() {
                failures.push(format!("y = {y}: Δr {dr:.4} vs {dr_ref:.4} mm"));
            }
        }
    }
    // The jump to flange contact between y = 6.0 and 6.5 mm on the right wheel.
    let jump_ok = ours[12][1].delta.abs() < 0.6 && ours[13][1].delta.abs() > 1.0;
    if !jump_ok {
        failures.push(format!("jump: right contact angle {:.3} at 6.0 mm, {:.3} at 6.5 mm", ours[12][1].delta, ours[13][1].delta));
    }
    println!("Manchester A-2.2: worst rail position {worst_pos:.3} mm; angle tread {worst_ang_tread:.4} rad, flange {worst_ang_flange:.4} rad; Δr tread {worst_dr_tread:.3} mm, flange {worst_dr_flange:.3} mm ({worst_dr_flange_pct:.1} %); normal force {:.2} %", worst_fn * 100.0);
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/docs");
    let csv = format!("{docs}/contact_manchester_a22.csv");
    if std::env::var_os("RAILBRIDGE_BLESS").is_some() {
        write_if_changed(&csv, &report, 1e-4);
        write_if_changed(&format!("{docs}/contact_manchester_a22.svg"), &plot(&ours, &rf), 0.15);
    } else if !same_numbers(&std::fs::read_to_string(&csv).unwrap_or_default(), &report, 1e-4) {
        failures.push(format!("{csv} no longer matches the results (run the test with RAILBRIDGE_BLESS=1 to rewrite it and its figure)"));
    }
    for f in &failures {
        println!("  {f}");
    }
    assert!(failures.is_empty(), "{} deviations beyond the benchmark tolerances", failures.len());
}

/// Whether two texts are the same up to numbers that differ by at most `tol` (absolute, or relative for
/// magnitudes above 1): round-off in the last printed digit (from the platform's libm, say).
fn same_numbers(old: &str, new: &str, tol: f64) -> bool {
    let split = |t: &str| -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = String::new();
        let mut num = false;
        for ch in t.chars() {
            let is_num = ch.is_ascii_digit() || ch == '.' || ch == '-' || ch == 'e' || ch == 'E' || ch == '+';
            if is_num != num && !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            num = is_num;
            cur.push(ch);
        }
        out.push(cur);
        out
    };
    let (a, b) = (split(old), split(new));
    a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            x == y
                || match (x.parse::<f64>(), y.parse::<f64>()) {
                    (Ok(p), Ok(q)) => (p - q).abs() <= tol * p.abs().max(1.0),
                    _ => false,
                }
        })
}

/// Writes `text` to `path` unless the file already holds the same text up to round-off
/// ([`same_numbers`]), so that blessing an unchanged result leaves the committed file untouched.
fn write_if_changed(path: &str, text: &str, tol: f64) {
    if std::fs::read_to_string(path).is_ok_and(|old| same_numbers(&old, text, tol)) {
        return;
    }
    std::fs::write(path, text).unwrap();
}

/// Four panels: rail contact position, contact angle, rolling-radius difference and normal force against
/// y, ours (lines) and the reference (circles).
fn plot(ours: &[[Ours; 2]], rf: &Reference) -> String {
    let ys: Vec<f64> = rf.state.iter().map(|s| s[0]).collect();
    type Get = fn(&Ours) -> f64;
    let panels: [(&str, Get, usize); 3] = [
        ("contact position on the rail yr (mm)", |o| o.yr, I_YR),
        ("contact angle (rad)", |o| o.delta, I_DELTA),
        ("normal force (kN)", |o| o.fn_main / 1e3, I_FN),
    ];
    let (w, h) = (460.0, 300.0);
    let mut svg = String::new();
    let _ = write!(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"11\">", 2.0 * w, 2.0 * h);
    let _ = write!(svg, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let mut series: Vec<(String, Vec<[f64; 2]>, Vec<[f64; 2]>)> = Vec::new();
    for (title, get, col) in panels {
        let mut ol = Vec::new();
        let mut rl = Vec::new();
        for s in 0..2 {
            let refs = if s == 0 { &rf.left } else { &rf.right };
            ol.push(ours.iter().map(|o| get(&o[s])).collect::<Vec<_>>());
            rl.push(refs.iter().map(|r| if col == I_FN { r[col] / 1e3 } else { r[col] }).collect::<Vec<_>>());
        }
        series.push((title.to_string(), ol.iter().flat_map(|v| v.iter().zip(&ys).map(|(a, y)| [*y, *a])).collect(), rl.iter().flat_map(|v| v.iter().zip(&ys).map(|(a, y)| [*y, *a])).collect()));
        let _ = (ol, rl);
    }
    // Δr panel.
    let dr: Vec<[f64; 2]> = ours.iter().zip(&ys).map(|(o, y)| [*y, o[0].dz_w - o[1].dz_w]).collect();
    let dr_ref: Vec<[f64; 2]> = (0..ys.len()).map(|i| [ys[i], rf.left[i][I_ZW] - rf.right[i][I_ZW]]).collect();
    series.push(("rolling-radius difference r_left − r_right (mm)".into(), dr, dr_ref));
    for (k, (title, ol, rl)) in series.iter().enumerate() {
        let (ox, oy) = ((k % 2) as f64 * w, (k / 2) as f64 * h);
        let all: Vec<f64> = ol.iter().chain(rl.iter()).map(|p| p[1]).collect();
        let (lo, hi) = all.iter().fold((f64::MAX, f64::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
        let pad = 0.05 * (hi - lo).max(1e-9);
        let (lo, hi) = (lo - pad, hi + pad);
        let (x0, x1, y0, y1) = (ox + 55.0, ox + w - 15.0, oy + h - 35.0, oy + 25.0);
        let px = |x: f64| x0 + (x1 - x0) * x / 10.0;
        let py = |v: f64| y0 + (y1 - y0) * (v - lo) / (hi - lo);
        let _ = write!(svg, "<text x=\"{}\" y=\"{}\" font-weight=\"bold\">{}</text>", x0, oy + 15.0, title);
        let _ = write!(svg, "<rect x=\"{x0}\" y=\"{y1}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888\"/>", x1 - x0, y0 - y1);
        for t in 0..=5 {
            let v = lo + (hi - lo) * t as f64 / 5.0;
            let _ = write!(svg, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3}</text>", x0 - 4.0, py(v) + 4.0, v);
            let xv = 2.0 * t as f64;
            let _ = write!(svg, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", px(xv), y0 + 14.0, xv);
        }
        let _ = write!(svg, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">wheelset shift y (mm, CONTACT frame)</text>", 0.5 * (x0 + x1), y0 + 28.0);
        let n = ys.len();
        let chunks: Vec<&[[f64; 2]]> = if ol.len() == 2 * n { vec![&ol[..n], &ol[n..]] } else { vec![&ol[..]] };
        for (c, pts) in chunks.iter().enumerate() {
            let color = if c == 0 { "#1f77b4" } else { "#d62728" };
            let d: Vec<String> = pts.iter().map(|p| format!("{:.1},{:.1}", px(p[0]), py(p[1]))).collect();
            let _ = write!(svg, "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"/>", d.join(" "));
        }
        let rchunks: Vec<&[[f64; 2]]> = if rl.len() == 2 * n { vec![&rl[..n], &rl[n..]] } else { vec![&rl[..]] };
        for (c, pts) in rchunks.iter().enumerate() {
            let color = if c == 0 { "#1f77b4" } else { "#d62728" };
            for p in pts.iter() {
                let _ = write!(svg, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"none\" stroke=\"{color}\"/>", px(p[0]), py(p[1]));
            }
        }
    }
    let _ = write!(svg, "<text x=\"10\" y=\"{}\">lines: railbridge, circles: CONTACT reference (Manchester A-2.2); blue left wheel, red right wheel (Δr: wheelset)</text>", 2.0 * h - 4.0);
    svg.push_str("</svg>");
    svg
}
