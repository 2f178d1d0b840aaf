//! Diagnostic: looks for jumps of the contact forces of a wheel under tiny pose changes.
//!
//! `cargo run --release --example contact_continuity [CASES]`: for CASES random wheelsets (lateral shift
//! within ±7 mm, yaw within ±2 mrad, settled under 67 kN per wheel, then moved vertically by up to ±20 µm
//! with the rails displaced by up to ±0.3 mm and rolled by up to ±0.5 mrad), one pose coordinate (lateral
//! shift, height or roll) is stepped 40 times by 2e-8 m (or rad); a change of the left wheel's vertical or
//! lateral force above 300 N in one step is a jump (a smooth contact changes by about 30 N over it). Each
//! jump is printed with the contact points on both sides of it. A contact law that is continuous in the
//! pose gives none; strongly coupled runs (co-simulation and the monolithic reference alike) cannot
//! converge a step on such a jump.
//!
//! At the end the largest force step found (jump or not) is evaluated again with a step 10 and 100 times
//! smaller: a Lipschitz law shows a change 10 and 100 times smaller, a jump the same change.
use railbridge::contact::*;
use railbridge::interface::Side;

fn main() {
    let cases: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(4000);
    let m = ContactModel::new(&ContactConfig::default()).expect("the default S1002/UIC60 model");
    let vel = WheelsetVelocity { speed: 83.3, ..Default::default() };
    let mut seed: u64 = 12345;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let (d, steps) = (2e-8, 40);
    let mut jumps = 0;
    // Largest step seen: (change N, case, stepped coordinate, pose before, rails).
    let mut worst: Option<(f64, usize, usize, WheelsetPose, [RailState; 2])> = None;
    for case in 0..cases {
        let y = (rnd() - 0.5) * 0.014;
        let yaw = (rnd() - 0.5) * 0.004;
        let Ok(eq) = m.settle(y, yaw, &vel, 67e3, CreepLaw::Table) else { continue };
        let dz = (rnd() - 0.5) * 4e-5;
        let rail = |r: &mut dyn FnMut() -> f64| RailState { dy: (r() - 0.5) * 6e-4, droll: (r() - 0.5) * 1e-3, ..Default::default() };
        let rails = [rail(&mut rnd), rail(&mut rnd)];
        let which = (rnd() * 3.0) as usize;
        let pose = |k: usize| {
            let mut p = WheelsetPose { y, z: eq.pose.z + dz, roll: eq.pose.roll, yaw };
            let v = k as f64 * d;
            match which {
                0 => p.y += v,
                1 => p.z += v,
                _ => p.roll += v,
            }
            p
        };
        let forces = |k: usize| m.evaluate(&pose(k), &vel, &rails).ok().map(|c| c.wheels[Side::Left.index()]);
        let mut prev = forces(0);
        for k in 1..steps {
            let cur = forces(k);
            if let (Some(a), Some(b)) = (&prev, &cur) {
                let (fa, fb) = (a.force_on_wheelset, b.force_on_wheelset);
                let change = (fb[2] - fa[2]).abs().max((fb[1] - fa[1]).abs());
                if worst.as_ref().is_none_or(|w| change > w.0) {
                    worst = Some((change, case, which, pose(k - 1), rails));
                }
                if (fb[2] - fa[2]).abs() > 300.0 || (fb[1] - fa[1]).abs() > 300.0 {
                    jumps += 1;
                    println!("case {case}: y = {:.3} mm, yaw = {yaw:.4}, {} stepped: Fz {:.0} -> {:.0} N, Fy {:.0} -> {:.0} N", y * 1e3, ["y", "z", "roll"][which], fa[2], fb[2], fa[1], fb[1]);
                    for (label, w) in [("before", a), ("after", b)] {
                        for q in w.points.iter().flatten() {
                            println!(
                                "    {label:6} {:?}: rail_y {:.3} mm, contact angle {:.4} rad, penetration {:.2} µm, a {:.2} mm, b {:.2} mm, Fn {:.0} N",
                                q.kind,
                                q.rail_y * 1e3,
                                q.contact_angle,
                                q.penetration * 1e6,
                                q.a * 1e3,
                                q.b * 1e3,
                                q.normal_force
                            );
                        }
                    }
                    break;
                }
            }
            prev = cur;
        }
    }
    println!("{jumps} jumps in {cases} cases");
    if let Some((change, case, which, p0, rails)) = worst {
        let left = |p: &WheelsetPose| m.evaluate(p, &vel, &rails).ok().map(|c| c.wheels[Side::Left.index()]);
        let at = |h: f64| {
            let mut p = p0;
            match which {
                0 => p.y += h,
                1 => p.z += h,
                _ => p.roll += h,
            }
            p
        };
        let diff = |a: &WheelContact, b: &WheelContact| (b.force_on_wheelset[2] - a.force_on_wheelset[2]).abs().max((b.force_on_wheelset[1] - a.force_on_wheelset[1]).abs());
        println!("largest step: case {case}, {} stepped, {change:.2} N per {d:e} (pose {p0:?}, left rail {:?})", ["y", "z", "roll"][which], rails[0]);
        // Bisection onto the part of the step where the change concentrates: a Lipschitz law's change
        // halves with the interval, a jump keeps its size.
        let (mut lo, mut hi) = (0.0, d);
        for level in 1..=24 {
            let mid = 0.5 * (lo + hi);
            let (Some(a), Some(b), Some(c)) = (left(&at(lo)), left(&at(mid)), left(&at(hi))) else { break };
            if diff(&a, &b) >= diff(&b, &c) {
                hi = mid;
            } else {
                lo = mid;
            }
            if level % 8 == 0 {
                let (Some(a), Some(b)) = (left(&at(lo)), left(&at(hi))) else { break };
                let n = |w: &WheelContact| w.points.iter().flatten().count();
                println!("  after {level} halvings: {:.4} N over {:.1e} (points {} -> {})", diff(&a, &b), hi - lo, n(&a), n(&b));
            }
        }
    }
}
