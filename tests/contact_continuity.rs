//! Continuity of the wheel–rail contact law: the wheel forces and moments are Lipschitz functions of the
//! wheelset pose and the rail state (fine sweeps across the tread → flange transition and of the rail's
//! roll and shift), a single non-conformal contact carries exactly the Hertz force `Kh·d^1.5`, and the
//! coarse-to-fine visit of the wheel-profile grid never misses an overlapping node.
//!
//! Lipschitz bound used below: the normal stiffness of the contact, `dF/dδ = Σ k_i·Δℓ` over the
//! overlapping strips (`k_i = ¾·Kh·√B` the strip stiffness calibrated on Hertz, `Δℓ` the grid step),
//! which for a Hertzian overlap of half-width `w = √(d/B)` is `¾·Kh·√B·2w = 1.5·Kh·√d`, exactly the
//! Hertz stiffness `dF/dδ` (and for a conformal overlap the stiffness of its actual width), plus the
//! change of the strips' stiffness with the rail curvature under them (`Σ area_i·|∂k_i/∂u|`). A pose step
//! moves the wheel surface by at most `Δ = |Δy| + |Δz| + R·|Δroll|` relative to the rail (R = 0.8 m, a
//! lever arm longer than that of any contact point about the wheelset centre or the rail), so the
//! change of the contact force in one step is at most `2·(dF/dδ)max·Δ`, the factor 2 covering the
//! turning of the normals and the strips that start or stop overlapping within the step; moments get
//! that bound times 0.8 m plus `F·Δ` (the points of application move with the wheel). A jump of the old
//! law (hundreds of N to MN over 2e-8 m) exceeds this bound by orders of magnitude.

use railbridge::contact::geometry::SidePose;
use railbridge::contact::*;

/// Lipschitz constant of the left wheel's normal force at a pose (N/m, see the module docs): the normal
/// stiffness `Σ k_i·Δℓ`, with one more step at each end of every overlap for the strips that can start
/// overlapping, plus `Σ area_i·|∂k_i/∂u|`, the change of the strip stiffness with the rail curvature under
/// the strip as the wheel moves over the rail (steep where the rail profile changes from one arc to the
/// next).
fn lipschitz(m: &ContactModel, k: &StripStiffness, pose: &WheelsetPose, rail: &RailState) -> f64 {
    let sp = SidePose { y: pose.y, z: pose.z, roll: pose.roll, yaw: pose.yaw, rail_dy: rail.dy, rail_dz: rail.dz, rail_droll: rail.droll };
    let g = m.geometry();
    // Rail curvature term of the Hertz constant across, and its derivative along the rail (the spline's
    // curvature is linear within each 0.1 mm cell: a 10 nm difference is its exact slope there).
    let b_rail = |u: f64| {
        let (_, d, c) = g.rail.profile.eval(u);
        -c / (1.0 + d * d).powf(1.5)
    };
    let (mut sum, mut kmax, mut regions) = (0.0, 0.0f64, 0usize);
    g.overlaps(&sp, false, |n| {
        let kk = k.at(n.a_curv, n.b_curv);
        let eps = 1e-8;
        let db = 0.5 * ((b_rail(n.u + eps) - b_rail(n.u)).abs().max((b_rail(n.u) - b_rail(n.u - eps)).abs())) / eps;
        let rel = 1e-4;
        let bb = n.b_curv.abs().max(1e-6);
        let dk_db = ((k.at(n.a_curv, n.b_curv + rel * bb) - kk).abs().max((kk - k.at(n.a_curv, n.b_curv - rel * bb)).abs())) / (rel * bb);
        sum += kk * g.node_step() + n.area * dk_db * db;
        kmax = kmax.max(kk);
        regions = regions.max(n.region + 1);
    });
    sum + 2.0 * regions as f64 * kmax * g.node_step()
}

fn model(law: CreepLaw) -> ContactModel {
    ContactModel::new(&ContactConfig { creep_law: law, ..Default::default() }).unwrap()
}

fn vel() -> WheelsetVelocity {
    WheelsetVelocity { speed: 83.3, ..Default::default() }
}

/// Largest step of the left wheel's force and moment along a path of poses, against the bound.
struct Sweep {
    worst_ratio: f64,
    worst_df: f64,
    worst_dm: f64,
    f_max: f64,
    k_max: f64,
    flange_seen: bool,
    tread_seen: bool,
}

fn sweep(m: &ContactModel, poses: &[(WheelsetPose, [RailState; 2], f64)]) -> Sweep {
    let v = vel();
    let cfg = m.config();
    let k = StripStiffness::new(&HertzTable::new(), cfg.shear_modulus / (1.0 - cfg.poisson));
    let mut out = Sweep { worst_ratio: 0.0, worst_df: 0.0, worst_dm: 0.0, f_max: 0.0, k_max: 0.0, flange_seen: false, tread_seen: false };
    let cs: Vec<WheelContact> = poses.iter().map(|(p, r, _)| m.evaluate(p, &v, r).unwrap().wheels[0]).collect();
    let ks: Vec<f64> = poses.iter().map(|(p, r, _)| lipschitz(m, &k, p, &r[0])).collect();
    for c in &cs {
        let f = c.force_on_wheelset;
        out.f_max = out.f_max.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt());
        for p in c.points.iter().flatten() {
            out.flange_seen |= p.kind == PointKind::Flange;
            out.tread_seen |= p.kind == PointKind::Tread;
        }
    }
    for k in 1..cs.len() {
        let (a, b) = (&cs[k - 1], &cs[k]);
        let d = poses[k].2;
        let df = (0..3).map(|i| (b.force_on_wheelset[i] - a.force_on_wheelset[i]).abs()).fold(0.0, f64::max);
        let dm = (0..3).map(|i| (b.moment_on_wheelset[i] - a.moment_on_wheelset[i]).abs()).fold(0.0, f64::max);
        let dr = (0..3).map(|i| (b.rail_load.moment[i] - a.rail_load.moment[i]).abs()).fold(0.0, f64::max);
        let stiffness = ks[k - 1].max(ks[k]);
        out.k_max = out.k_max.max(stiffness);
        let bound = 2.0 * stiffness * d;
        out.worst_df = out.worst_df.max(df);
        out.worst_dm = out.worst_dm.max(dm.max(dr));
        // Moments: the force bound times the lever arm (0.8 m), plus the largest force times the step
        // (the points of application move with the wheel).
        let bound_m = 0.8 * bound + out.f_max * d;
        let ratio = (df / bound).max(dm / bound_m).max(dr / bound_m);
        if ratio > out.worst_ratio && std::env::var("RB_DEBUG").is_ok() {
            println!("  step {k}: df {df:.2} dm {dm:.2} dr {dr:.2} bound {bound:.2} bound_m {bound_m:.2} L {:.3e} {:.3e}", ks[k - 1], ks[k]);
        }
        out.worst_ratio = out.worst_ratio.max(ratio);
    }
    out
}

/// Step measure of a pose change (see the module docs).
fn step_size(a: &WheelsetPose, b: &WheelsetPose, ra: &RailState, rb: &RailState) -> f64 {
    (b.y - a.y).abs() + (b.z - a.z).abs() + 0.8 * (b.roll - a.roll).abs() + (rb.dy - ra.dy).abs() + (rb.dz - ra.dz).abs() + 0.8 * (rb.droll - ra.droll).abs()
}

fn path(list: Vec<(WheelsetPose, [RailState; 2])>) -> Vec<(WheelsetPose, [RailState; 2], f64)> {
    let mut out = Vec::with_capacity(list.len());
    for k in 0..list.len() {
        let d = if k == 0 { 0.0 } else { step_size(&list[k - 1].0, &list[k].0, &list[k - 1].1[0], &list[k].1[0]) };
        out.push((list[k].0, list[k].1, d));
    }
    out
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn tread_to_flange_sweep_is_lipschitz() {
    let m = model(CreepLaw::Table);
    let v = vel();
    let yaw = 0.001;
    // Settled poses every 0.25 mm from 4 to 8 mm; between them height and roll are interpolated
    // linearly, so the path is continuous, and it is walked in 1 µm steps of y.
    let grid = settled_grid(&m, &v, yaw, 0.004, 16);
    let rails = [RailState::default(); 2];
    let mut list = Vec::new();
    for k in 0..=4000 {
        let y = 0.004 + 1e-6 * k as f64;
        let j = (((y - 0.004) / 0.25e-3) as usize).min(15);
        let t = (y - grid[j].0) / (grid[j + 1].0 - grid[j].0);
        let z = grid[j].1 + t * (grid[j + 1].1 - grid[j].1);
        let roll = grid[j].2 + t * (grid[j + 1].2 - grid[j].2);
        list.push((WheelsetPose { y, z, roll, yaw }, rails));
    }
    let s = sweep(&m, &path(list));
    println!(
        "tread → flange sweep: worst |ΔF| {:.1} N, |ΔM| {:.1} N·m per 1 µm step; ratio to the bound {:.3} (F max {:.0} N, L max {:.3e} N/m)",
        s.worst_df, s.worst_dm, s.worst_ratio, s.f_max, s.k_max
    );
    assert!(s.tread_seen && s.flange_seen, "the sweep must cross from tread to flange contact");
    assert!(s.worst_ratio < 1.0, "force step {:.1} N exceeds the Lipschitz bound (ratio {:.3})", s.worst_df, s.worst_ratio);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn rail_roll_and_shift_sweeps_are_lipschitz() {
    let m = model(CreepLaw::Table);
    let v = vel();
    for &y in &[0.0, 0.0055, 0.0062, 0.0068] {
        let eq = m.settle(y, 0.0015, &v, 67e3, CreepLaw::Table).unwrap();
        // Rail roll ±1.5 mrad in 1e-7 rad steps.
        let list: Vec<_> = (0..=30000).map(|k| (eq.pose, [RailState { droll: -1.5e-3 + 1e-7 * k as f64, ..Default::default() }, RailState::default()])).collect();
        let s = sweep(&m, &path(list));
        println!("y = {:.1} mm, rail roll sweep: worst |ΔF| {:.1} N, |ΔM| {:.1} N·m per 1e-7 rad; ratio {:.3} (L max {:.3e} N/m)", y * 1e3, s.worst_df, s.worst_dm, s.worst_ratio, s.k_max);
        assert!(s.worst_ratio < 1.0, "y = {y}: rail roll sweep ratio {:.3}", s.worst_ratio);
        // Rail shift ±0.6 mm in 0.1 µm steps (the gauge widens or narrows under the wheel).
        let list: Vec<_> = (0..=12000).map(|k| (eq.pose, [RailState { dy: -0.6e-3 + 1e-7 * k as f64, ..Default::default() }, RailState::default()])).collect();
        let s = sweep(&m, &path(list));
        println!("y = {:.1} mm, rail shift sweep: worst |ΔF| {:.1} N, |ΔM| {:.1} N·m per 0.1 µm; ratio {:.3} (L max {:.3e} N/m)", y * 1e3, s.worst_df, s.worst_dm, s.worst_ratio, s.k_max);
        assert!(s.worst_ratio < 1.0, "y = {y}: rail shift sweep ratio {:.3}", s.worst_ratio);
    }
}

/// Wheelsets settled under 67 kN per wheel at `n` + 1 lateral shifts 0.25 mm apart from `y0`: (y, z,
/// roll) each.
fn settled_grid(m: &ContactModel, v: &WheelsetVelocity, yaw: f64, y0: f64, n: usize) -> Vec<(f64, f64, f64)> {
    (0..=n)
        .map(|i| {
            let y = y0 + 0.25e-3 * i as f64;
            let eq = m.settle(y, yaw, v, 67e3, CreepLaw::Table).unwrap();
            (y, eq.pose.z, eq.pose.roll)
        })
        .collect()
}

mod common;
use common::{write_cone_profiles, R_RAIL, TAN_G};

/// A conical wheel (1:20) on a cylindrical rail head (R 40 mm), upright: a single non-conformal contact
/// whose overlap is exactly parabolic across.
fn cone_model() -> ContactModel {
    let (wp, rp) = write_cone_profiles("continuity");
    use railbridge::profile::FileConvention;
    ContactModel::new(&ContactConfig {
        wheel: WheelSource::File { path: wp, convention: FileConvention::Native, smoothing: 0.0 },
        rail: RailSource::File { path: rp, convention: FileConvention::Native, smoothing: 0.0 },
        inclination: 0.0,
        creep_law: CreepLaw::None,
        ..Default::default()
    })
    .unwrap()
}

/// Independent reference (closed form): at zero roll and yaw the cone's generator is the straight line
/// `z = z_w + (y − y_t)·tanγ` in the cross-section and the rail head a circle of radius R about
/// `(y_r, −R)`; the approach is `d = R − dist(centre, line)`, the contact where the foot of the centre
/// meets the line, the Hertz constants `A = cos γ/(2r)`, `B = 1/(2R)`, and `Kh` from the exact
/// elliptic-integral solution: the wheel's normal force must be `Kh·d^1.5` within 0.5 %.
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn single_non_conformal_contact_carries_the_hertz_force() {
    let m = cone_model();
    let g = m.geometry();
    let cfg = m.config().clone();
    let e_star = cfg.shear_modulus / (1.0 - cfg.poisson);
    let v = WheelsetVelocity { speed: 10.0, ..Default::default() };
    let gamma = TAN_G.atan();
    let mut worst = 0.0f64;
    for load in [5e3, 10e3, 20e3, 50e3, 80e3, 120e3] {
        for y in [0.0, 0.0013, -0.0021] {
            let (z, w) = m.settle_wheel(Side::Left, y, 0.0, 0.0, &v, load, CreepLaw::None).unwrap();
            // Left wheel: generator through (y + y_t, z) with slope tanγ (F = −S·tanγ, z_point = z − F).
            let (y0, z0) = (y + g.tape_y, z);
            let (yc, zc) = (g.rail_origin_y, -R_RAIL);
            let dist = (TAN_G * (yc - y0) - (zc - z0)).abs() / (1.0 + TAN_G * TAN_G).sqrt();
            let d = R_RAIL - dist;
            // Foot of the centre on the line: S of the contact and the radius there.
            let t = ((yc - y0) + TAN_G * (zc - z0)) / (1.0 + TAN_G * TAN_G);
            let radius = cfg.r0 - t * TAN_G;
            let a_curv = 0.5 * gamma.cos() / radius;
            let b_curv = 0.5 / R_RAIL;
            let kh = hertz_exact(a_curv, b_curv, 1.0, e_star).unwrap().kh;
            let want = kh * d.powf(1.5);
            let p = w.main_point().unwrap();
            let got = p.normal_force;
            let err = got / want - 1.0;
            worst = worst.max(err.abs());
            assert_eq!(w.points.iter().flatten().count(), 1);
            assert!(err.abs() < 5e-3, "{load} N, y {y}: strip sum {got} vs Hertz {want} (d = {d})");
            // The reported ellipse is Hertz's at that force.
            let h = hertz_exact(a_curv, b_curv, got, e_star).unwrap();
            assert!((p.a / h.a - 1.0).abs() < 5e-3 && (p.b / h.b - 1.0).abs() < 5e-3, "ellipse {} {} vs {} {}", p.a, p.b, h.a, h.b);
        }
    }
    println!("cone on cylinder: strip sum vs Kh·d^1.5 worst {:.3} % (5 … 120 kN)", 100.0 * worst);
}

/// The coarse-to-fine visit of the wheel-profile grid finds exactly the overlapping nodes that the visit
/// of every node finds, with the same shares of the overlap integral, over random poses (tread, flange,
/// two-point contacts, rolled and shifted rails, deep penetrations).
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn coarse_to_fine_visit_misses_no_overlap() {
    let m = model(CreepLaw::None);
    let g = m.geometry();
    let v = vel();
    let mut seed: u64 = 987654321;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut checked = 0;
    let mut nodes_total = 0;
    for _ in 0..600 {
        let y = (rnd() - 0.5) * 0.018;
        let yaw = (rnd() - 0.5) * 0.006;
        let Ok(eq) = m.settle(y.clamp(-0.0075, 0.0075), yaw, &v, 30e3 + 90e3 * rnd(), CreepLaw::None) else { continue };
        for side in [1.0, -1.0] {
            let sp = SidePose {
                y: side * y,
                z: eq.pose.z + (rnd() - 0.7) * 4e-4,
                roll: side * eq.pose.roll + (rnd() - 0.5) * 4e-3,
                yaw: side * yaw,
                rail_dy: (rnd() - 0.5) * 2e-3,
                rail_dz: (rnd() - 0.5) * 4e-4,
                rail_droll: (rnd() - 0.5) * 6e-3,
            };
            let mut fine = Vec::new();
            let mut coarse = Vec::new();
            g.overlaps(&sp, true, |n| fine.push((n.index, n.area, n.region)));
            g.overlaps(&sp, false, |n| coarse.push((n.index, n.area, n.region)));
            assert_eq!(fine, coarse, "pose {sp:?}");
            nodes_total += fine.len();
            checked += 1;
        }
    }
    println!("coarse-to-fine = exhaustive on {checked} wheel poses ({nodes_total} overlapping nodes)");
    assert!(checked > 800 && nodes_total > 10 * checked);
}

/// Two overlap lobes (tread and flange root) merge into one region and split again as the wheelset
/// shifts between 4.4 and 4.9 mm: the creep forces, blended across the waist between the lobes, must not
/// jump there. At every step where the number of reported points changes, the force change is compared
/// with the changes of the 20 steps around it (where the points stay the same): a jump would stand out
/// (before the blending: up to 750 N against about 1 N per 0.02 µm step).
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn creep_forces_are_continuous_when_lobes_merge_or_split() {
    let m = model(CreepLaw::Table);
    let v = vel();
    let rails = [RailState::default(); 2];
    let mut events = 0;
    let mut worst_ratio = 0.0f64;
    for &(yaw, dz) in &[(0.001, 0.0), (-0.001, 0.0), (-0.001, 1e-5), (0.002, -5e-6)] {
        let grid = settled_grid(&m, &v, yaw, 0.0044, 2);
        let n = 25000;
        let mut forces = Vec::with_capacity(n + 1);
        let mut counts = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let y = 0.0044 + 2e-8 * k as f64;
            let j = (((y - 0.0044) / 0.25e-3) as usize).min(1);
            let t = (y - grid[j].0) / 0.25e-3;
            let pose = WheelsetPose { y, z: grid[j].1 + t * (grid[j + 1].1 - grid[j].1) + dz, roll: grid[j].2 + t * (grid[j + 1].2 - grid[j].2), yaw };
            let w = m.evaluate(&pose, &v, &rails).unwrap().wheels[0];
            forces.push(w.force_on_wheelset);
            counts.push(w.points.iter().flatten().count());
        }
        let step = |k: usize| (0..3).map(|i| (forces[k][i] - forces[k - 1][i]).abs()).fold(0.0, f64::max);
        for k in 1..=n {
            if counts[k] != counts[k - 1] {
                let around = (k.saturating_sub(10).max(1)..=(k + 10).min(n)).filter(|&q| q != k && counts[q] == counts[q - 1]).map(step).fold(0.0, f64::max);
                let ratio = step(k) / (3.0 * around + 1.0);
                println!("yaw {yaw}, dz {dz}: y = {:.5} mm, points {} -> {}: step {:.2} N, steps around ≤ {around:.2} N", (0.0044 + 2e-8 * k as f64) * 1e3, counts[k - 1], counts[k], step(k));
                worst_ratio = worst_ratio.max(ratio);
                events += 1;
            }
        }
    }
    assert!(events >= 4, "the sweeps must cross region births and merges ({events})");
    assert!(worst_ratio < 1.0, "a force step where the regions change exceeds 3 × the steps around it + 1 N (ratio {worst_ratio:.2})");
}
