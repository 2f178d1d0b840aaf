//! Tangential contact: Kalker coefficients, FASTSIM, the creep table, Polach.

use railbridge::contact::kalker::{table_axis_ratios, table_entry};
use railbridge::contact::*;

const G: f64 = 82e9;
const NU: f64 = 0.28;

/// DATA §4 check case: a = 8 mm, b = 4 mm, Fn = 82 kN, μ = 0.3.
fn check_case(eta: f64, phi: f64) -> FastsimInput {
    let (a, b) = (8e-3, 4e-3);
    FastsimInput { a, b, fn_: 82e3, mu: 0.3, g: G, c: creep_coefficients(a / b, NU), xi: 0.0, eta, phi }
}

#[test]
fn kalker_coefficients_exact_at_table_points_and_smooth_between() {
    let ratios = table_axis_ratios();
    for (row, &r) in ratios.iter().enumerate() {
        for (col, &nu) in [0.0, 0.25, 0.5].iter().enumerate() {
            let c = creep_coefficients(r, nu);
            let got = [c.c11, c.c22, c.c23];
            for k in 0..3 {
                let want = table_entry(row, k, col);
                assert!((got[k] - want).abs() < 1e-9 * want, "row {row} coef {k} nu {nu}: {} vs {want}", got[k]);
            }
        }
    }
    // Between table points: continuous (no jump over a fine sweep) and monotone where the table is
    // (C11 and C23 grow with a/b for every ν).
    let mut prev = creep_coefficients(0.1, NU);
    let n = 2000;
    for i in 1..=n {
        let r = (0.1f64.ln() + (100f64).ln() * i as f64 / n as f64).exp();
        let c = creep_coefficients(r, NU);
        assert!(c.c11 >= prev.c11 - 1e-12 && c.c23 >= prev.c23 - 1e-12, "not monotone at a/b = {r}");
        let rel = |x: f64, y: f64| (x - y).abs() / y;
        assert!(rel(c.c11, prev.c11) < 0.01 && rel(c.c22, prev.c22) < 0.01 && rel(c.c23, prev.c23) < 0.01, "jump at a/b = {r}");
        prev = c;
    }
}

/// The simplified theory on a fine strip grid, written out independently of the library: per strip,
/// the adhesion traction grows from the leading edge by the rigid slip integrated exactly over each
/// element, and is capped by the traction bound (parabolic: `true`) at the element's downstream end;
/// the force is the trapezoidal sum. Converges to the same simplified theory as FASTSIM.
fn simplified_theory_fine(inp: &FastsimInput, parabolic: bool, n: usize) -> f64 {
    let FastsimInput { a, b, fn_, mu, g, c, xi, eta, phi } = *inp;
    let l1 = 8.0 * a / (3.0 * c.c11 * g);
    let l2 = 8.0 * a / (3.0 * c.c22 * g);
    let l3 = std::f64::consts::PI * a * (a / b).sqrt() / (4.0 * c.c23 * g);
    let pi = std::f64::consts::PI;
    let p0 = if parabolic { 2.0 * fn_ / (pi * a * b) } else { 1.5 * fn_ / (pi * a * b) };
    let mut fy = 0.0;
    for j in 0..n {
        let y = -b + (j as f64 + 0.5) * 2.0 * b / n as f64;
        let ay = a * (1.0 - (y / b).powi(2)).sqrt();
        let dx = 2.0 * ay / n as f64;
        let (mut px, mut py) = (0.0f64, 0.0f64);
        let mut strip = 0.0;
        for i in 1..=n {
            let (x0, x1) = (ay - (i - 1) as f64 * dx, ay - i as f64 * dx);
            // ∫ w dx over [x1, x0] with w_x = ξ/L1 − φy/L3, w_y = η/L2 + φx/L3.
            px -= (xi / l1 - phi * y / l3) * dx;
            py -= eta / l2 * dx + phi / l3 * 0.5 * (x0 * x0 - x1 * x1);
            let r = (1.0 - (x1 / a).powi(2) - (y / b).powi(2)).max(0.0);
            let bound = mu * p0 * if parabolic { r } else { r.sqrt() };
            let m = (px * px + py * py).sqrt();
            if m > bound {
                px *= bound / m;
                py *= bound / m;
            }
            // Trapezoid over the nodes: zero traction at the leading edge, py at each x1.
            strip += py * dx;
        }
        // Half weight of the last node (the trailing edge).
        strip -= 0.5 * py * dx;
        fy += strip * 2.0 * b / n as f64;
    }
    fy
}

#[test]
fn fastsim_check_case_against_the_listed_values_and_the_converged_theory() {
    let inp = check_case(-0.000625, 0.000625e3);
    let fnmu = 0.3 * 82e3;
    let par = fastsim(&inp, TractionBound::Parabolic, 60, 60).fy / fnmu;
    let ell = fastsim(&inp, TractionBound::Elliptic, 60, 60).fy / fnmu;
    let par_fine = simplified_theory_fine(&inp, true, 600) / fnmu;
    let ell_fine = simplified_theory_fine(&inp, false, 600) / fnmu;
    println!("FASTSIM check case: parabolic {par:.4} (converged {par_fine:.4}; listed -0.6118), elliptic {ell:.4} (converged {ell_fine:.4}; listed -0.6016; exact theory -0.6074)");
    // The elliptic bound (the creep table's) reproduces the listed FASTSIM value and Kalker's exact
    // theory within 2 %.
    assert!((ell / -0.6016 - 1.0).abs() < 0.02, "elliptic {ell} vs listed -0.6016");
    assert!((ell / -0.6074 - 1.0).abs() < 0.02, "elliptic {ell} vs exact theory -0.6074");
    // Both bounds are converged on 60 × 60 (the listed parabolic −0.6118 is 6 % from the converged
    // simplified theory with DATA's flexibilities: see docs/contact.md, "FASTSIM variants").
    assert!((par / par_fine - 1.0).abs() < 0.005, "parabolic {par} vs converged {par_fine}");
    assert!((ell / ell_fine - 1.0).abs() < 0.005, "elliptic {ell} vs converged {ell_fine}");
}

/// Parabolic bound, pure creepage: the simplified theory has a closed form. Per strip of half-length
/// `a_y`, with `t` the distance from the leading edge, the traction `|υ|·t/L` meets the bound
/// `μ p0 t (2a_y − t)/a²` at `t_s = 2a_y − a²|υ|/(L μ p0)` and follows it downstream, so the strip force is
/// `|υ| t_s²/(2L) + μ p0/a² (4a_y³/3 − a_y t_s² + t_s³/3)`; integrated over the strips here by the
/// midpoint rule on 20 000 strips.
#[test]
fn fastsim_parabolic_pure_creepage_matches_the_closed_form() {
    let (a, b, fn_, mu) = (8e-3, 4e-3, 82e3, 0.3);
    let c = creep_coefficients(a / b, NU);
    let p0 = 2.0 * fn_ / (std::f64::consts::PI * a * b);
    let closed = |v: f64, l: f64| {
        let n = 20000;
        let mut f = 0.0;
        for j in 0..n {
            let y = -b + (j as f64 + 0.5) * 2.0 * b / n as f64;
            let ay = a * (1.0 - (y / b).powi(2)).sqrt();
            let ts = (2.0 * ay - a * a * v.abs() / (l * mu * p0)).clamp(0.0, 2.0 * ay);
            f += (v.abs() * ts * ts / (2.0 * l) + mu * p0 / (a * a) * (4.0 * ay.powi(3) / 3.0 - ay * ts * ts + ts.powi(3) / 3.0)) * 2.0 * b / n as f64;
        }
        f / (mu * fn_)
    };
    let l1 = 8.0 * a / (3.0 * c.c11 * G);
    let l2 = 8.0 * a / (3.0 * c.c22 * G);
    for &v in &[1e-5, 1e-4, 3e-4, 1e-3, 3e-3] {
        let mut inp = check_case(-v, 0.0);
        let fy = fastsim(&inp, TractionBound::Parabolic, 60, 60).fy / (mu * fn_);
        let want = closed(v, l2);
        assert!((fy / want - 1.0).abs() < 0.003, "lateral {v}: {fy} vs closed form {want}");
        inp.eta = 0.0;
        inp.xi = v;
        let fx = -fastsim(&inp, TractionBound::Parabolic, 60, 60).fx / (mu * fn_);
        let want = closed(v, l1);
        assert!((fx / want - 1.0).abs() < 0.003, "longitudinal {v}: {fx} vs closed form {want}");
    }
}

#[test]
fn fastsim_equals_linear_theory_at_small_creepage_and_saturates() {
    let (a, b) = (8e-3, 4e-3);
    let c = creep_coefficients(a / b, NU);
    let cc = (a * b).sqrt();
    for bound in [TractionBound::Parabolic, TractionBound::Elliptic] {
        let mut inp = check_case(0.0, 0.0);
        inp.xi = 1e-6;
        inp.eta = -2e-6;
        inp.phi = 1e-5;
        let f = fastsim(&inp, bound, 60, 60);
        // Kalker's linear theory, independent closed form.
        let fx = -G * cc * cc * c.c11 * inp.xi;
        let fy = -G * cc * cc * c.c22 * inp.eta - G * cc.powi(3) * c.c23 * inp.phi;
        assert!((f.fx / fx - 1.0).abs() < 0.01, "{bound:?} fx {} vs {fx}", f.fx);
        assert!((f.fy / fy - 1.0).abs() < 0.01, "{bound:?} fy {} vs {fy}", f.fy);
        inp.xi = 0.05;
        inp.eta = 0.03;
        let f = fastsim(&inp, bound, 60, 60);
        let m = (f.fx * f.fx + f.fy * f.fy).sqrt() / (0.3 * 82e3);
        assert!((m - 1.0).abs() < 0.01, "{bound:?} saturation {m}");
        // Direction opposes the creepage.
        assert!((f.fy / f.fx - 0.6).abs() < 0.05, "direction {}", f.fy / f.fx);
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn creep_table_resource_matches_a_fresh_generation() {
    let fresh = CreepTable::generate(CreepTableGrid::default());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/contact/creep_table.txt");
    if std::env::var_os("RAILBRIDGE_BLESS").is_some() {
        std::fs::write(path, fresh.to_text()).unwrap();
    }
    let text = std::fs::read_to_string(path).unwrap();
    let stored = CreepTable::parse(path, &text).unwrap();
    assert_eq!(stored.grid(), fresh.grid());
    assert_eq!(stored.data().len(), fresh.data().len());
    let mut worst: f64 = 0.0;
    for (s, f) in stored.data().iter().zip(fresh.data()) {
        for k in 0..3 {
            worst = worst.max((s[k] - f[k]).abs());
        }
    }
    // Stored with 5 decimals.
    assert!(worst <= 5.1e-6, "stored table differs from a fresh generation by {worst}");
    // The embedded copy is the committed file.
    assert_eq!(EMBEDDED_CREEP_TABLE, text);
}

/// Table interpolation against FASTSIM run directly, over a spread of contacts and creepages.
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn creep_table_reproduces_fastsim_within_five_percent_of_mu_fn() {
    let table = CreepTable::parse("embedded", EMBEDDED_CREEP_TABLE).unwrap();
    let mut worst: f64 = 0.0;
    let mut state = 12345u64;
    let mut rnd = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..400 {
        let ratio = (0.12f64.ln() + rnd() * (8f64 / 0.12).ln()).exp();
        let a = 5e-3 * ratio.sqrt();
        let b = 5e-3 / ratio.sqrt();
        let fn_ = 5e3 + 8e4 * rnd();
        let c = creep_coefficients(a / b, NU);
        let sc = |x: f64| (x * 2.0 - 1.0) * (x * 2.0 - 1.0).abs() * 0.01;
        let (xi, eta, phi) = (sc(rnd()), sc(rnd()), sc(rnd()) * 100.0);
        let t = table.forces(a, b, fn_, 0.3, G, c, xi, eta, phi);
        let inp = FastsimInput { a, b, fn_, mu: 0.3, g: G, c, xi, eta, phi };
        let f = fastsim(&inp, TractionBound::Elliptic, 40, 40);
        let e = ((t.fx - f.fx).powi(2) + (t.fy - f.fy).powi(2)).sqrt() / (0.3 * fn_);
        worst = worst.max(e);
    }
    println!("creep table vs FASTSIM: worst |ΔF|/(μFn) = {worst:.4}");
    // Catmull–Rom on the committed grid: median error about 0.1 %, worst about 4 % of μFn (moderate spin).
    assert!(worst < 0.05, "worst {worst}");
}

#[test]
fn creep_table_saturates_at_mu_fn() {
    let table = CreepTable::parse("embedded", EMBEDDED_CREEP_TABLE).unwrap();
    let (a, b) = (6e-3, 4e-3);
    let c = creep_coefficients(a / b, NU);
    for &(xi, eta) in &[(0.1, 0.0), (0.0, -0.2), (0.05, 0.05), (-1.0, 0.3)] {
        let t = table.forces(a, b, 5e4, 0.3, G, c, xi, eta, 0.0);
        let m = (t.fx * t.fx + t.fy * t.fy).sqrt() / (0.3 * 5e4);
        assert!(m <= 1.0 + 1e-12 && m > 0.98, "({xi}, {eta}): {m}");
        assert!(t.fx * xi <= 0.0 && t.fy * eta <= 0.0);
    }
}

#[test]
fn polach_linear_limit_and_saturation() {
    let (a, b) = (8e-3, 4e-3);
    let c = creep_coefficients(a / b, NU);
    let cc = (a * b).sqrt();
    // Pure creepages: Polach's linear limit is Kalker's (combined creepages mix C11 and C22 in his
    // method, so each is checked alone).
    let fx = polach(a, b, 82e3, 0.3, G, c, 1e-6, 0.0, 0.0).fx;
    assert!((fx / (-G * cc * cc * c.c11 * 1e-6) - 1.0).abs() < 0.01, "fx {fx}");
    let fy = polach(a, b, 82e3, 0.3, G, c, 0.0, -2e-6, 0.0).fy;
    assert!((fy / (G * cc * cc * c.c22 * 2e-6) - 1.0).abs() < 0.01, "fy {fy}");
    let fs = polach(a, b, 82e3, 0.3, G, c, 0.0, 0.0, 1e-5).fy;
    assert!((fs / (-G * cc.powi(3) * c.c23 * 1e-5) - 1.0).abs() < 0.01, "spin {fs}");
    let f = polach(a, b, 82e3, 0.3, G, c, 0.2, 0.0, 0.0);
    assert!((f.fx.abs() / (0.3 * 82e3) - 1.0).abs() < 0.01);
    // Polach against FASTSIM on the check case, spin-dominated: Polach's spin term is weaker here
    // (−0.465 against −0.598); the two are different approximations, agreement within 25 %.
    let inp = check_case(-0.000625, 0.000625e3);
    let fs = fastsim(&inp, TractionBound::Elliptic, 60, 60).fy;
    let pl = polach(a, b, 82e3, 0.3, G, c, 0.0, -0.000625, 0.625).fy;
    println!("check case: Polach {:.4}, FASTSIM elliptic {:.4}", pl / (0.3 * 82e3), fs / (0.3 * 82e3));
    assert!((pl / fs - 1.0).abs() < 0.25);
}
