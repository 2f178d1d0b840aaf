//! The boundary finder against a synthetic sweep whose criteria are closed-form functions of the
//! speed v (km/h) and the intensity x (m/s²):
//!   nadal     = 0.3 + 0.4 (v/300)² x          (linear in x: interpolation is exact)
//!   prudhomme = 0.5 + 0.2 (v/300) x²          (convex in x: the chord crosses first, within one grid step)
//!   unloading = 0.6 + 0.05 (v/300)³ x         (linear in x)
//! Their limits (0.8, 1.0, 0.9) are reached at x_n = 1.25 (300/v)², x_p = sqrt(2.5 · 300/v),
//! x_u = 6 (300/v)³; the overall boundary is the smallest, controlled by that criterion.

use railbridge::run::boundary::{boundaries, refine, samples, speed_boundary, Envelope, Limit};
use railbridge::run::scenario::{Status, CRITERIA};
use railbridge::run::sweep::Row;
use railbridge::scenario::sweep::Point;

fn crit(v: f64, x: f64) -> [f64; 3] {
    let r = v / 300.0;
    [0.3 + 0.4 * r * r * x, 0.5 + 0.2 * r * x * x, 0.6 + 0.05 * r.powi(3) * x]
}

fn exact(v: f64) -> [f64; 3] {
    let q = 300.0 / v;
    [1.25 * q * q, (2.5 * q).sqrt(), 6.0 * q.powi(3)]
}

fn row(index: usize, v: f64, x: f64, record: usize, values: [f64; 3]) -> Row {
    let p = Point { index, speed_kmh: v, intensity: x, return_period: None, record, seed: record as u64 + 1 };
    let over: Vec<&'static str> = CRITERIA.iter().zip(values).filter(|(c, y)| *y > c.limit).map(|(c, _)| c.name).collect();
    let status = if over.is_empty() { Status::Safe } else { Status::Unsafe(over) };
    let mut r = Row::new(p, None, &status);
    r.criteria = values.iter().map(|y| (*y, "synthetic".to_string(), 1.0)).collect();
    r
}

const SPEEDS: [f64; 4] = [200.0, 250.0, 300.0, 350.0];

fn grid(h: f64, n: usize) -> Vec<Row> {
    let mut rows = Vec::new();
    for v in SPEEDS {
        for i in 0..n {
            let x = i as f64 * h;
            rows.push(row(rows.len(), v, x, 0, crit(v, x)));
        }
    }
    rows
}

#[test]
fn interpolated_boundary_matches_the_closed_form() {
    let h = 0.25;
    let rows = grid(h, 17); // x = 0 … 4 m/s²
    for b in boundaries(&rows, Envelope::Max) {
        let ex = exact(b.speed_kmh);
        for (c, l) in b.criteria.iter().enumerate() {
            match l.unwrap() {
                Limit::At(x) if c == 1 => assert!(x <= ex[c] + 1e-12 && x >= ex[c] - h, "{} km/h prudhomme {x} vs {}", b.speed_kmh, ex[c]),
                Limit::At(x) => assert!((x - ex[c]).abs() < 1e-12, "{} km/h {} {x} vs {}", b.speed_kmh, CRITERIA[c].name, ex[c]),
                Limit::Above(x) => assert!(ex[c] > x, "{} km/h {}: above {x} but exact {}", b.speed_kmh, CRITERIA[c].name, ex[c]),
                Limit::Below(x) => panic!("{} km/h {}: below {x}", b.speed_kmh, CRITERIA[c].name),
            }
        }
        let (imin, xmin) = ex.iter().cloned().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        assert_eq!(b.controlling, CRITERIA[imin].name, "{} km/h", b.speed_kmh);
        assert!((b.overall.value() - xmin).abs() <= h, "{} km/h overall {:?} vs {xmin}", b.speed_kmh, b.overall);
    }
    // At 200 km/h Prud'homme controls (x_p = 1.94 < x_n = 2.81), at 350 km/h Nadal (0.918 < 1.464).
    let b = boundaries(&rows, Envelope::Max);
    assert_eq!((b[0].controlling.as_str(), b[3].controlling.as_str()), ("prudhomme", "nadal"));
}

#[test]
fn bisection_refines_to_the_tolerance() {
    let tol = 1e-3;
    for v in SPEEDS {
        let rows = grid(1.0, 5);
        let mut s = samples(&rows, v, Envelope::Max);
        let n = refine(&mut s, tol, 40, |x| Ok::<_, ()>(samples(&[row(0, v, x, 0, crit(v, x))], v, Envelope::Max).remove(0))).unwrap();
        let b = speed_boundary(v, &s);
        let xmin = exact(v).iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(n > 0 && n <= 10, "{v} km/h: {n} bisections");
        assert!((b.overall.value() - xmin).abs() <= tol, "{v} km/h: {:?} vs {xmin}", b.overall);
    }
}

#[test]
fn records_are_enveloped_by_max_below_7_and_by_mean_from_7() {
    // Record r scales the Nadal excess by (1 + 0.1 r): the max envelope uses the largest record, the
    // mean the average factor 1 + 0.1 (n-1)/2.
    let v = 300.0;
    for (n, env, factor) in [(3usize, Envelope::Max, 1.2), (7, Envelope::Mean, 1.3)] {
        let mut rows = Vec::new();
        for i in 0..9 {
            let x = i as f64 * 0.5;
            for r in 0..n {
                let mut y = crit(v, x);
                y[0] = 0.3 + 0.4 * x * (1.0 + 0.1 * r as f64);
                rows.push(row(rows.len(), v, x, r, y));
            }
        }
        assert_eq!(Envelope::for_records(n), env);
        let b = boundaries(&rows, env);
        let ex = 0.5 / (0.4 * factor);
        assert!((b[0].criteria[0].unwrap().value() - ex).abs() < 1e-12, "{n} records: {:?} vs {ex}", b[0].criteria[0]);
    }
}

#[test]
fn a_derailed_point_bounds_the_overall_limit() {
    let v = 300.0;
    let mut rows: Vec<Row> = (0..5).map(|i| row(i, v, i as f64 * 0.1, 0, [0.4, 0.6, 0.7])).collect();
    rows[3].status = "derailed".into();
    let b = boundaries(&rows, Envelope::Max);
    assert_eq!(b[0].overall, Limit::At(0.2));
    assert_eq!(b[0].controlling, "derailed");
    // An `error: …` row is no result: left out.
    rows[3].status = "error: unit failed".into();
    assert_eq!(boundaries(&rows, Envelope::Max)[0].overall, Limit::Above(0.4));
}
