//! Manchester contact benchmark, case: S1002 on UIC60 1:40, y = 0 … 10 mm, against the CONTACT
//! reference solution (reference/manchester-contact-benchmark.md). The reference tables are reproduced
//! below (CONTACT's conventions: mm, z down, each rail in its own frame with `y` pointing to the right
//! of the track for both rails, so `y_ours = −y_contact` for positions on the rails and wheels and for
//! the wheelset shift; roll is the same rotation; yaw and pitch change sign).
//!
//! The test writes `docs/contact_manchester_a22.svg` (ours against the reference) and
//! `docs/contact_manchester_a22.csv`.

use railbridge::contact::*;
use railbridge::profile::FileConvention;
use std::fmt::Write as _;

// y, roll, yaw, vpitch (CONTACT frame, mm / rad / rad/s)
const STATE: [[f64; 4]; 21] = [
    [0.0, 0.00000000, 0.0000, -4.34811810],
    [0.5, -0.00002304, 0.0012, -4.34741340],
    [1.0, -0.00005049, 0.0024, -4.34657520],
    [1.5, -0.00008103, 0.0036, -4.34624400],
    [2.0, -0.00011280, 0.0048, -4.34591970],
    [2.5, -0.00014570, 0.0060, -4.34556270],
    [3.0, -0.00018030, 0.0072, -4.34515030],
    [3.5, -0.00021680, 0.0084, -4.34466880],
    [4.0, -0.00025570, 0.0096, -4.34409300],
    [4.5, -0.00029770, 0.0108, -4.34337150],
    [5.0, -0.00035540, 0.0120, -4.33536370],
    [5.5, -0.00047770, 0.0132, -4.33188640],
    [6.0, -0.00062720, 0.0144, -4.32937180],
    [6.5, -0.00437600, 0.0156, -4.27488340],
    [7.0, -0.00639300, 0.0168, -4.26356290],
    [7.5, -0.00764200, 0.0180, -4.25757470],
    [8.0, -0.00860600, 0.0192, -4.25348570],
    [8.5, -0.00940800, 0.0204, -4.25032450],
    [9.0, -0.01010113, 0.0216, -4.24775610],
    [9.5, -0.01071386, 0.0228, -4.24556650],
    [10.0, -0.01126431, 0.0240, -4.24363750],
];
// y, z_ws, delta_tr, yr, zr, yw, zw, FN, FX, FS, approach, pmax, cksi, ceta, cphi (1/mm)
const LEFT: [[f64; 15]; 21] = [
    [0.000, 0.1981, 0.0290, 8.6600, 0.1252, -1.8726, -0.0729, 9997.0, 0.2783, 253.6, 1.596E-02, 338.3, -5.665E-05, 0.000, -6.302E-05],
    [0.5000, 0.1945, 0.0211, 6.3233, 0.0668, -4.7204, -0.1451, 1.005E+04, 887.1, -2370.0, 1.859E-02, 395.3, -3.708E-04, 1.200E-03, -4.592E-05],
    [1.000, 0.1840, 0.0176, 5.2886, 0.0467, -6.2694, -0.1754, 1.005E+04, 829.2, -2893.0, 1.946E-02, 423.9, -6.297E-04, 2.400E-03, -3.848E-05],
    [1.500, 0.1695, 0.0152, 4.5657, 0.0348, -7.5089, -0.1960, 1.005E+04, 641.1, -2942.0, 2.007E-02, 446.5, -7.530E-04, 3.599E-03, -3.330E-05],
    [2.000, 0.1530, 0.0134, 4.0270, 0.0271, -8.5660, -0.2114, 1.004E+04, 546.3, -2961.0, 2.054E-02, 465.9, -8.651E-04, 4.798E-03, -2.947E-05],
    [2.500, 0.1347, 0.0121, 3.6148, 0.0219, -9.4982, -0.2235, 1.004E+04, 492.1, -2970.0, 2.094E-02, 483.1, -9.792E-04, 5.998E-03, -2.655E-05],
    [3.000, 0.1145, 0.0110, 3.2967, 0.0182, -10.3382, -0.2334, 1.003E+04, 460.5, -2974.0, 2.128E-02, 498.8, -1.103E-03, 7.197E-03, -2.432E-05],
    [3.500, 0.0924, 0.0102, 3.0525, 0.0156, -11.1063, -0.2418, 1.003E+04, 443.1, -2976.0, 2.158E-02, 513.4, -1.241E-03, 8.395E-03, -2.263E-05],
    [4.000, 0.0680, 0.0096, 2.8681, 0.0138, -11.8167, -0.2490, 1.003E+04, 436.6, -2977.0, 2.185E-02, 527.2, -1.399E-03, 9.594E-03, -2.138E-05],
    [4.500, 0.0410, 0.0091, 2.7335, 0.0125, -12.4799, -0.2554, 1.003E+04, 440.6, -2976.0, 2.209E-02, 540.2, -1.591E-03, 1.079E-02, -2.049E-05],
    [5.000, 0.0019, 0.0088, 2.6368, 0.0116, -13.1136, -0.2614, 1.003E+04, 837.8, -2889.0, 2.232E-02, 552.8, -3.462E-03, 1.198E-02, -1.990E-05],
    [5.500, -0.0865, 0.0085, 2.5580, 0.0110, -13.7601, -0.2673, 1.002E+04, 934.1, -2859.0, 2.255E-02, 565.8, -4.292E-03, 1.317E-02, -1.959E-05],
    [6.000, -0.1957, 0.0084, 2.5116, 0.0106, -14.3878, -0.2730, 1.002E+04, 973.1, -2845.0, 2.278E-02, 578.5, -4.901E-03, 1.437E-02, -1.957E-05],
    [6.500, -3.0459, 0.0064, 1.9083, 0.0061, -17.2354, -0.3006, 1.001E+04, 2260.0, -1979.0, 2.369E-02, 637.0, -1.764E-02, 1.546E-02, -2.319E-05],
    [7.000, -4.5803, 0.0064, 1.9234, 0.0062, -18.6704, -0.3175, 1.001E+04, 2327.0, -1900.0, 2.412E-02, 666.7, -2.035E-02, 1.663E-02, -2.761E-05],
    [7.500, -5.5293, 0.0070, 2.0885, 0.0073, -19.6018, -0.3303, 1.001E+04, 2327.0, -1899.0, 2.438E-02, 685.9, -2.180E-02, 1.781E-02, -3.146E-05],
    [8.000, -6.2606, 0.0077, 2.3103, 0.0089, -20.3458, -0.3418, 1.002E+04, 2310.0, -1921.0, 2.458E-02, 701.1, -2.281E-02, 1.899E-02, -3.511E-05],
    [8.500, -6.8677, 0.0086, 2.5645, 0.0110, -20.9835, -0.3527, 1.002E+04, 2285.0, -1951.0, 2.474E-02, 714.0, -2.360E-02, 2.017E-02, -3.864E-05],
    [9.000, -7.3913, 0.0095, 2.8403, 0.0135, -21.5501, -0.3634, 1.002E+04, 2257.0, -1985.0, 2.489E-02, 725.3, -2.425E-02, 2.135E-02, -4.210E-05],
    [9.500, -7.8528, 0.0105, 3.1318, 0.0164, -22.0650, -0.3739, 1.002E+04, 2227.0, -2020.0, 2.501E-02, 735.2, -2.482E-02, 2.253E-02, -4.549E-05],
    [10.00, -8.2662, 0.0115, 3.4351, 0.0197, -22.5401, -0.3844, 1.002E+04, 2196.0, -2054.0, 2.511E-02, 744.0, -2.532E-02, 2.371E-02, -4.883E-05],
];
const RIGHT: [[f64; 15]; 21] = [
    [0.000, 0.1981, -0.0290, -8.6600, 0.1252, 1.8726, -0.0729, 9997.0, 0.2783, -253.6, 1.596E-02, 338.3, -5.665E-05, 0.000, 6.302E-05],
    [0.5000, 0.1938, -0.0568, -16.0300, 0.4289, -6.0075, 0.2522, 9870.0, -880.0, -2579.0, 1.948E-02, 632.5, 4.948E-04, 1.202E-03, 1.233E-04],
    [1.000, 0.1839, -0.0696, -18.5418, 0.5753, -9.0305, 0.4288, 9827.0, -814.3, -2832.0, 2.448E-02, 741.3, 6.943E-04, 2.407E-03, 1.510E-04],
    [1.500, 0.1694, -0.0753, -19.1554, 0.6189, -10.1558, 0.5094, 9811.0, -619.8, -2877.0, 2.489E-02, 754.1, 7.903E-04, 3.612E-03, 1.633E-04],
    [2.000, 0.1529, -0.0806, -19.6178, 0.6548, -11.1296, 0.5853, 9799.0, -517.3, -2893.0, 2.480E-02, 744.8, 8.752E-04, 4.818E-03, 1.746E-04],
    [2.500, 0.1344, -0.0862, -20.0706, 0.6926, -12.0933, 0.6657, 9787.0, -456.2, -2900.0, 2.461E-02, 730.4, 9.607E-04, 6.025E-03, 1.866E-04],
    [3.000, 0.1143, -0.0923, -20.5627, 0.7367, -13.0963, 0.7553, 9774.0, -417.5, -2902.0, 2.439E-02, 713.2, 1.052E-03, 7.235E-03, 1.998E-04],
    [3.500, 0.0921, -0.0994, -21.1254, 0.7908, -14.1700, 0.8583, 9760.0, -393.1, -2901.0, 2.410E-02, 691.6, 1.154E-03, 8.447E-03, 2.150E-04],
    [4.000, 0.0676, -0.1078, -21.7944, 0.8604, -15.3505, 0.9806, 9745.0, -379.6, -2898.0, 2.370E-02, 664.4, 1.276E-03, 9.662E-03, 2.330E-04],
    [4.500, 0.0404, -0.1185, -22.6421, 0.9567, -16.7104, 1.1346, 9726.0, -376.8, -2893.0, 2.310E-02, 625.5, 1.430E-03, 1.088E-02, 2.559E-04],
    [5.000, 0.0015, -0.2905, -33.4470, 3.0041, -28.0471, 3.2592, 9619.0, -763.3, -2738.0, 2.719E-02, 1556.0, 4.174E-03, 1.255E-02, 6.188E-04],
    [5.500, -0.0866, -0.3363, -34.4157, 3.3006, -29.5701, 3.7315, 9629.0, -850.2, -2759.0, 2.926E-02, 1486.0, 4.379E-03, 1.401E-02, 7.122E-04],
    [6.000, -0.1961, -0.4176, -35.3954, 3.6882, -31.1222, 4.3352, 9709.0, -880.0, -2775.0, 2.728E-02, 1149.0, 5.077E-03, 1.580E-02, 8.744E-04],
    [6.500, -3.0468, -1.1591, -42.0394, 10.3654, -40.2622, 16.5234, 1.544E+04, -1987.0, -4170.0, 3.623E-02, 2603.0, 1.828E-02, 3.905E-02, 1.937E-03],
    [7.000, -4.5809, -1.0634, -41.4881, 9.2525, -41.1389, 18.3758, 1.403E+04, -2079.0, -3644.0, 3.563E-02, 2622.0, 1.949E-02, 3.457E-02, 1.838E-03],
    [7.500, -5.5298, -1.0006, -41.0693, 8.5526, -41.8043, 19.5093, 1.326E+04, -2086.0, -3375.0, 3.524E-02, 2630.0, 2.044E-02, 3.333E-02, 1.765E-03],
    [8.000, -6.2615, -0.9501, -40.7010, 8.0092, -42.3894, 20.3791, 1.272E+04, -2070.0, -3195.0, 3.494E-02, 2634.0, 2.127E-02, 3.300E-02, 1.701E-03],
    [8.500, -6.8687, -0.9065, -40.3617, 7.5561, -42.9279, 21.0991, 1.231E+04, -2044.0, -3064.0, 3.469E-02, 2638.0, 2.200E-02, 3.309E-02, 1.642E-03],
    [9.000, -7.3919, -0.8676, -40.0422, 7.1643, -43.4346, 21.7187, 1.197E+04, -2014.0, -2963.0, 3.447E-02, 2640.0, 2.266E-02, 3.341E-02, 1.588E-03],
    [9.500, -7.8534, -0.8321, -39.7376, 6.8178, -43.9174, 22.2644, 1.168E+04, -1981.0, -2884.0, 3.428E-02, 2641.0, 2.325E-02, 3.388E-02, 1.536E-03],
    [10.00, -8.2668, -0.7992, -39.4446, 6.5066, -44.3815, 22.7530, 1.144E+04, -1947.0, -2820.0, 3.411E-02, 2643.0, 2.378E-02, 3.445E-02, 1.486E-03],
];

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

fn solve(m: &ContactModel, law: CreepLaw) -> Vec<[Ours; 2]> {
    let mut out = Vec::new();
    for st in STATE.iter() {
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
    let ours = solve(&m, law);
    let mut report = String::from("y_mm,side,yr_ref,yr,delta_ref,delta,zw_ref,dr,fn_ref,fn,points,z_ws_ref,z_ws\n");
    let (mut worst_pos, mut worst_ang_tread, mut worst_ang_flange, mut worst_dr_tread, mut worst_dr_flange, mut worst_fn) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    let mut worst_dr_flange_pct = 0.0f64;
    for (i, o) in ours.iter().enumerate() {
        let y = STATE[i][I_Y];
        for (s, refr) in [(0usize, &LEFT[i]), (1usize, &RIGHT[i])] {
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
        let dr_ref = LEFT[i][I_ZW] - RIGHT[i][I_ZW];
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
    let _ = std::fs::create_dir_all(docs);
    write_if_changed(&format!("{docs}/contact_manchester_a22.csv"), &report, 1e-4);
    write_if_changed(&format!("{docs}/contact_manchester_a22.svg"), &plot(&ours), 0.15);
    for f in &failures {
        println!("  {f}");
    }
    assert!(failures.is_empty(), "{} deviations beyond the benchmark tolerances", failures.len());
}

/// Writes `text` to `path` unless the file already holds the same text up to numbers that differ by at
/// most `tol` (absolute, or relative for magnitudes above 1): round-off in the last printed digit (from
/// the platform's libm, say) then leaves the committed file, and the working tree, untouched.
fn write_if_changed(path: &str, text: &str, tol: f64) {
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
    if let Ok(old) = std::fs::read_to_string(path) {
        let (a, b) = (split(&old), split(text));
        let same = a.len() == b.len()
            && a.iter().zip(&b).all(|(x, y)| {
                x == y
                    || match (x.parse::<f64>(), y.parse::<f64>()) {
                        (Ok(p), Ok(q)) => (p - q).abs() <= tol * p.abs().max(1.0),
                        _ => false,
                    }
            });
        if same {
            return;
        }
    }
    std::fs::write(path, text).unwrap();
}

/// Four panels: rail contact position, contact angle, rolling-radius difference and normal force against
/// y, ours (lines) and the reference (circles).
fn plot(ours: &[[Ours; 2]]) -> String {
    let ys: Vec<f64> = STATE.iter().map(|s| s[0]).collect();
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
            let refs = if s == 0 { &LEFT } else { &RIGHT };
            ol.push(ours.iter().map(|o| get(&o[s])).collect::<Vec<_>>());
            rl.push(refs.iter().map(|r| if col == I_FN { r[col] / 1e3 } else { r[col] }).collect::<Vec<_>>());
        }
        series.push((title.to_string(), ol.iter().flat_map(|v| v.iter().zip(&ys).map(|(a, y)| [*y, *a])).collect(), rl.iter().flat_map(|v| v.iter().zip(&ys).map(|(a, y)| [*y, *a])).collect()));
        let _ = (ol, rl);
    }
    // Δr panel.
    let dr: Vec<[f64; 2]> = ours.iter().zip(&ys).map(|(o, y)| [*y, o[0].dz_w - o[1].dz_w]).collect();
    let dr_ref: Vec<[f64; 2]> = (0..21).map(|i| [ys[i], LEFT[i][I_ZW] - RIGHT[i][I_ZW]]).collect();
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
