//! Profiles: analytic S1002 and UIC60 against their formulas and the benchmark point tables; curvature;
//! bad input files.

use railbridge::profile::*;
use std::path::Path;

fn tables() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/resources/contact/profiles/").to_string()
}

/// S1002 piece B (−26 … 32.158 mm): the polynomial and its derivatives, written out here.
fn s1002_b(s: f64) -> (f64, f64, f64) {
    let c = [0.0, -3.358537058e-2, 1.565681624e-3, -2.810427944e-5, 5.844240864e-8, -1.562379023e-8, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13];
    let (mut f, mut d, mut dd) = (0.0, 0.0, 0.0);
    for (k, &ck) in c.iter().enumerate() {
        let k = k as i32;
        f += ck * s.powi(k);
        if k >= 1 {
            d += ck * k as f64 * s.powi(k - 1);
        }
        if k >= 2 {
            dd += ck * (k * (k - 1)) as f64 * s.powi(k - 2);
        }
    }
    (f, d, dd)
}

#[test]
fn s1002_spline_matches_the_formula_with_its_slope_and_curvature() {
    let w = WheelProfile::s1002();
    for i in 0..=100 {
        let s_mm = -24.0 + 0.54 * i as f64;
        let (f, d, dd) = w.profile.eval(s_mm * 1e-3);
        let (fb, db, ddb) = s1002_b(s_mm);
        assert!((f * 1e3 - fb).abs() < 1e-6, "F at {s_mm}");
        assert!((d - db).abs() < 1e-5, "F' at {s_mm}: {d} vs {db}");
        // mm → m: F'' (1/m) = F''(1/mm)·1000.
        assert!((dd - ddb * 1e3).abs() < 0.02 * ddb.abs() * 1e3 + 0.02, "F'' at {s_mm}: {dd} vs {}", ddb * 1e3);
        let k = w.profile.curvature(s_mm * 1e-3);
        let kk = ddb * 1e3 / (1.0 + db * db).powf(1.5);
        assert!((k - kk).abs() < 0.02 * kk.abs() + 0.02);
    }
    // The flange flank (piece E) is a straight line at 70°: slope −2.7475, zero curvature.
    let (_, d, dd) = w.profile.eval(-0.0391);
    assert!((d + 2.747477419).abs() < 1e-3 && dd.abs() < 1.0, "flank slope {d}, F'' {dd}");
}

#[test]
fn s1002_analytic_matches_the_benchmark_table() {
    let a = WheelProfile::s1002();
    let t = WheelProfile::from_file(Path::new(&format!("{}S1002_mbench.txt", tables())), FileConvention::Contact, 0.0).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..=1150 {
        let s = -0.0575 + 1e-4 * i as f64;
        worst = worst.max((a.profile.eval(s).0 - t.profile.eval(s).0).abs());
    }
    assert!(worst < 0.05e-3, "S1002 analytic vs table: {} mm", worst * 1e3);
}

#[test]
fn uic60_canted_matches_the_benchmark_table_and_has_its_arc_curvatures() {
    let cant = (1.0f64 / 40.0).atan();
    let a = RailProfile::uic60(cant).unwrap();
    let t = RailProfile::from_file(Path::new(&format!("{}UIC60_mbench.txt", tables())), FileConvention::Contact, cant, 0.0).unwrap();
    // Compared along the normal (vertical difference × cos of the slope angle), the way a contact sees
    // it, after the best lateral alignment: both origins are "the highest point", which a flat R300
    // crown fixes only to about 0.1 mm laterally.
    let err_at_dz = |shift: f64, dz: f64| {
        let (mut worst, mut at): (f64, f64) = (0.0, 0.0);
        for i in 0..=680 {
            let u = -0.040 + 1e-4 * i as f64;
            let (ha, da, _) = a.profile.eval(u);
            let e = (ha + dz - t.profile.eval(u + shift).0).abs() / (1.0 + da * da).sqrt();
            if e > worst {
                worst = e;
                at = u;
            }
        }
        (worst, at)
    };
    let err_at = |shift: f64| err_at_dz(shift, 0.0);
    let (mut best, mut best_shift) = ((f64::MAX, 0.0), 0.0);
    for k in -30..=30 {
        let sh = k as f64 * 1e-5;
        let e = err_at(sh);
        if e.0 < best.0 {
            best = e;
            best_shift = sh;
        }
    }
    // DATA §2 says 0.03 mm; with the highest points aligned ours reaches 0.040 mm near the R80/R13
    // junctions: the table's R80 arcs sit 0.2 mm further out (see the next test). With a vertical
    // offset fitted as well the deviation halves (0.020 mm), within DATA's 0.03 mm.
    assert!(best.0 < 0.045e-3, "UIC60 analytic vs table: {} mm at u = {} mm", best.0 * 1e3, best.1 * 1e3);
    assert!(best_shift.abs() < 0.2e-3, "lateral alignment {} mm", best_shift * 1e3);
    // With a vertical offset as well (profiles placed by their arcs rather than by the highest point).
    let mut best_dz = f64::MAX;
    for k in -30..=30 {
        for m in -30..=30 {
            best_dz = best_dz.min(err_at_dz(best_shift + k as f64 * 2e-6, m as f64 * 2e-6).0);
        }
    }
    println!("UIC60 analytic vs table: {:.4} mm (highest points aligned), {:.4} mm (vertical offset fitted)", best.0 * 1e3, best_dz * 1e3);
    assert!(best_dz < 0.025e-3, "UIC60 analytic vs table with vertical alignment: {} mm", best_dz * 1e3);
    // The crown (reference point) lies 300·sin(cant) = 7.5 mm to the gauge side of the highest point.
    assert!((a.reference_point[0] + 0.3 * cant.sin()).abs() < 1e-6, "{:?}", a.reference_point);
    // Gauge point: 35.981 mm from the crown upright; canted it is 14 mm below the highest point.
    assert!((a.profile.range().0 + 0.0429).abs() < 1e-3);
    // Curvatures of the canted head (convex: negative second derivative): R300, R80, R13.
    let crown = a.reference_point[0];
    for (u_rel, r) in [(0.0, 0.300), (-5e-3, 0.300), (18e-3, 0.080), (-18e-3, 0.080), (-30e-3, 0.013)] {
        let k = a.profile.curvature(crown + u_rel);
        assert!((k + 1.0 / r).abs() < 0.03 / r, "curvature at {} mm from the crown: {k} vs {}", u_rel * 1e3, -1.0 / r);
    }
}

/// Algebraic (Kåsa) circle fit through points: centre and radius.
fn fit_circle(pts: &[(f64, f64)]) -> ((f64, f64), f64) {
    // Least squares of x² + y² + D x + E y + F = 0: normal equations, Cramer's rule.
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for &(x, y) in pts {
        let row = [x, y, 1.0];
        let t = -(x * x + y * y);
        for i in 0..3 {
            r[i] += row[i] * t;
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
        }
    }
    let det = |a: &[[f64; 3]; 3]| a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let d = det(&m);
    let mut sol = [0.0; 3];
    for k in 0..3 {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = r[i];
        }
        sol[k] = det(&mk) / d;
    }
    let (cx, cy) = (-0.5 * sol[0], -0.5 * sol[1]);
    ((cx, cy), (cx * cx + cy * cy - sol[2]).sqrt())
}

/// Why the analytic UIC60 and the benchmark's table differ by 0.04 mm: circles fitted to both (same
/// windows, inside each arc) give the same radii and R13 centres, but the table's R80 centres lie
/// ±7.70 mm from the head's centre line where DATA §2 (EN 13674-1) puts them at ±7.5005 mm (both
/// tangent to R300 and R13, the table's R300/R80 joints at ±10.50 mm instead of ±10.228 mm). The
/// quantities compared are distances between centres, independent of cant and origin.
#[test]
fn uic60_table_differs_from_the_arc_model_by_its_r80_centres() {
    let cant = (1.0f64 / 40.0).atan();
    let ours = RailProfile::uic60(cant).unwrap();
    let table = RailProfile::from_file(Path::new(&format!("{}UIC60_mbench.txt", tables())), FileConvention::Contact, cant, 0.0).unwrap();
    // Windows in mm from the crown (7.5 mm to the gauge side of the highest point once canted).
    let crown = ours.reference_point[0] * 1e3;
    let arcs = |p: &RailProfile| {
        let fit = |lo: f64, hi: f64| {
            let pts: Vec<(f64, f64)> = (0..=((hi - lo) * 10.0) as usize).map(|i| lo + 0.1 * i as f64).map(|v| (v, p.profile.eval((crown + v) * 1e-3).0 * 1e3)).collect();
            fit_circle(&pts)
        };
        [fit(-9.0, 9.0), fit(-24.5, -11.5), fit(11.5, 24.5), fit(-34.0, -27.5), fit(27.5, 34.0)]
    };
    let dist = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    for (name, p, r80_half) in [("analytic", &ours, 7.5005), ("table", &table, 7.70)] {
        let f = arcs(p);
        println!("{name}: R {:.4} {:.4} {:.4} {:.4} {:.4}; R80 centres ±{:.4} mm, R13 centres ±{:.4} mm", f[0].1, f[1].1, f[2].1, f[3].1, f[4].1, 0.5 * dist(f[1].0, f[2].0), 0.5 * dist(f[3].0, f[4].0));
        for (k, r) in [300.0, 80.0, 80.0, 13.0, 13.0].into_iter().enumerate() {
            assert!((f[k].1 - r).abs() < 0.002 * r, "{name} arc {k}: R {} vs {r}", f[k].1);
        }
        // Tangency R300–R80: centre distance 220 mm.
        assert!((dist(f[0].0, f[1].0) - 220.0).abs() < 0.05 && (dist(f[0].0, f[2].0) - 220.0).abs() < 0.05, "{name}: R300–R80 not tangent");
        assert!((0.5 * dist(f[3].0, f[4].0) - 23.016).abs() < 0.01, "{name}: R13 centres");
        assert!((0.5 * dist(f[1].0, f[2].0) - r80_half).abs() < 0.02, "{name}: R80 centres ±{} vs ±{r80_half}", 0.5 * dist(f[1].0, f[2].0));
    }
}

fn write(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("railbridge-profile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_profile_files_name_the_file_the_line_and_the_problem() {
    let good: String = (0..40).map(|i| format!("{} {}\n", -20.0 + i as f64, 0.001 * (i * i) as f64)).collect();
    let cases = [
        ("nonmono.txt", good.replace("-15 ", "-17 "), "line", "order"),
        ("nan.txt", good.replace("-10 0.1", "-10 NaN"), ":11", "finite"),
        ("gap.txt", good.lines().enumerate().filter(|(i, _)| !(10..17).contains(i)).map(|(_, l)| format!("{l}\n")).collect(), ":11", "gap"),
        ("short.txt", "1 2\n2 3\n3 4\n".to_string(), "short.txt", "at least"),
        ("words.txt", format!("lateral height\n{good}oops 1\n"), ":42", "two numbers"),
    ];
    for (name, text, where_, what) in cases {
        let p = write(name, &text);
        let err = WheelProfile::from_file(&p, FileConvention::Native, 0.0).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(where_) && err.contains(what), "{name}: {err}");
    }
    // One header line is accepted.
    let p = write("header.txt", &format!("S F\n{good}"));
    assert!(WheelProfile::from_file(&p, FileConvention::Native, 0.0).is_ok());
}
