//! Whole-model behaviour: wheel in flight, absurd input, symmetry, force bookkeeping.

use railbridge::contact::*;

fn model() -> ContactModel {
    ContactModel::new(&ContactConfig::default()).unwrap()
}

fn vel() -> WheelsetVelocity {
    WheelsetVelocity { speed: 50.0, vy: 0.02, roll_rate: 0.001, yaw_rate: -0.003, spin_perturbation: 0.01, ..Default::default() }
}

#[test]
fn a_wheel_in_flight_has_no_point_and_zero_force() {
    let m = model();
    let rails = [RailState::default(); 2];
    // Lifted 5 mm: both wheels in flight.
    let c = m.evaluate(&WheelsetPose { z: 0.005, ..Default::default() }, &vel(), &rails).unwrap();
    for w in &c.wheels {
        assert!(w.points.iter().all(Option::is_none));
        assert_eq!(w.force_on_wheelset, [0.0; 3]);
        assert_eq!(w.q, 0.0);
        assert_eq!(w.y, 0.0);
    }
    // Rolled positive (left side up by 0.3 mm): the left wheel is in flight, the right one carries.
    let eq = m.settle(0.0, 0.0, &vel(), 50e3, CreepLaw::Table).unwrap();
    let pose = WheelsetPose { roll: 0.0004, ..eq.pose };
    let c = m.evaluate(&pose, &vel(), &rails).unwrap();
    assert!(c.wheels[0].points.iter().all(Option::is_none) && c.wheels[0].q == 0.0);
    assert!(c.wheels[1].q > 50e3);
}

#[test]
fn absurd_penetration_and_nan_give_clear_errors() {
    let m = model();
    let rails = [RailState::default(); 2];
    let err = m.evaluate(&WheelsetPose { z: -0.006, ..Default::default() }, &vel(), &rails).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ContactError::Penetration { .. }), "{msg}");
    assert!(msg.contains("mm") && msg.contains("exceeds"), "{msg}");
    let err = m.evaluate(&WheelsetPose { y: f64::NAN, ..Default::default() }, &vel(), &rails).unwrap_err();
    assert!(matches!(err, ContactError::NonFinite { name: "pose.y", .. }), "{err}");
    let bad = [RailState { dz: f64::INFINITY, ..Default::default() }, RailState::default()];
    assert!(m.evaluate(&WheelsetPose::default(), &vel(), &bad).is_err());
    // Just below the limit: finite forces, never NaN.
    let c = m.evaluate(&WheelsetPose { z: -0.0025, ..Default::default() }, &vel(), &rails).unwrap();
    for w in &c.wheels {
        assert!(w.force_on_wheelset.iter().chain(&w.moment_on_wheelset).all(|v| v.is_finite()));
    }
}

#[test]
fn mirrored_pose_gives_mirrored_contact() {
    let m = model();
    let v = vel();
    let eq = m.settle(0.004, 0.001, &v, 60e3, CreepLaw::Table).unwrap();
    let pose = eq.pose;
    let rails = [RailState { dy: 2e-4, dz: -5e-5, droll: 1e-3, vy: 0.01, vz: 0.0, wroll: 0.01 }, RailState { dy: -1e-4, dz: 3e-5, droll: -2e-3, vy: -0.02, vz: 0.01, wroll: 0.0 }];
    let c = m.evaluate(&pose, &v, &rails).unwrap();
    // Mirror image: y, roll, yaw and the lateral/roll rates change sign; the sides swap.
    let mp = WheelsetPose { y: -pose.y, z: pose.z, roll: -pose.roll, yaw: -pose.yaw };
    let mv = WheelsetVelocity { vy: -v.vy, roll_rate: -v.roll_rate, yaw_rate: -v.yaw_rate, ..v };
    let mirror_rail = |r: &RailState| RailState { dy: -r.dy, dz: r.dz, droll: -r.droll, vy: -r.vy, vz: r.vz, wroll: -r.wroll };
    let mr = [mirror_rail(&rails[1]), mirror_rail(&rails[0])];
    let d = m.evaluate(&mp, &mv, &mr).unwrap();
    for s in 0..2 {
        let (a, b) = (&c.wheels[s], &d.wheels[1 - s]);
        let f = [b.force_on_wheelset[0], -b.force_on_wheelset[1], b.force_on_wheelset[2]];
        let mm = [-b.moment_on_wheelset[0], b.moment_on_wheelset[1], -b.moment_on_wheelset[2]];
        for k in 0..3 {
            assert!((a.force_on_wheelset[k] - f[k]).abs() < 1e-6 * 1e5, "force {k}: {} vs {}", a.force_on_wheelset[k], f[k]);
            assert!((a.moment_on_wheelset[k] - mm[k]).abs() < 1e-6 * 1e5, "moment {k}");
        }
        assert!((a.q - b.q).abs() < 1e-3 && (a.y + b.y).abs() < 1e-3);
    }
}

#[test]
fn forces_moments_and_rail_loads_are_consistent() {
    let m = model();
    let v = vel();
    let eq = m.settle(0.007, 0.002, &v, 60e3, CreepLaw::Table).unwrap();
    let rails = [RailState::default(); 2];
    let c = m.evaluate(&eq.pose, &v, &rails).unwrap();
    // Flange contact on the left wheel at y = 7 mm.
    assert!(c.wheels[0].points.iter().flatten().any(|p| p.kind == PointKind::Flange), "expected a left flange contact");
    let cfg = m.config();
    let centre = [0.0, eq.pose.y, cfg.r0 + eq.pose.z];
    for (s, w) in c.wheels.iter().enumerate() {
        let mut f = [0.0; 3];
        let mut mo = [0.0; 3];
        for p in w.points.iter().flatten() {
            // Rebuild each point's force from its normal, normal force and tangential forces.
            let n = p.normal;
            let t2 = [0.0, n[2], -n[1]]; // n × x in the track frame
            let fp = [p.tangential_force[0], p.normal_force * n[1] + p.tangential_force[1] * t2[1], p.normal_force * n[2] + p.tangential_force[1] * t2[2]];
            let r = [p.position[0] - centre[0], p.position[1] - centre[1], p.position[2] - centre[2]];
            let cr = [r[1] * fp[2] - r[2] * fp[1], r[2] * fp[0] - r[0] * fp[2], r[0] * fp[1] - r[1] * fp[0]];
            for k in 0..3 {
                f[k] += fp[k];
                mo[k] += cr[k] + p.spin_moment * n[k];
            }
            assert!(p.normal_force > 0.0 && p.a > 0.0 && p.b > 0.0);
            let t = (p.tangential_force[0].powi(2) + p.tangential_force[1].powi(2)).sqrt();
            assert!(t <= cfg.friction * p.normal_force * (1.0 + 1e-9), "tangential {t} above μ·Fn");
        }
        for k in 0..3 {
            assert!((f[k] - w.force_on_wheelset[k]).abs() < 1e-6 * 1e5, "side {s} force {k}");
            assert!((mo[k] - w.moment_on_wheelset[k]).abs() < 1e-6 * 1e5, "side {s} moment {k}: {} vs {}", mo[k], w.moment_on_wheelset[k]);
            assert!((w.rail_load.force[k] + w.force_on_wheelset[k]).abs() < 1e-9);
        }
        // Q is the vertical force including the tangential contributions; Y the lateral on the rail.
        assert!((w.q - w.force_on_wheelset[2]).abs() < 1e-9 && (w.y + w.force_on_wheelset[1]).abs() < 1e-9);
        // INTERFACE: a wheel pressing on the rail gives Fz < 0.
        assert!(w.rail_load.force[2] < 0.0);
    }
    // The settled wheelset carries 60 kN on each wheel.
    assert!((c.wheels[0].q / 60e3 - 1.0).abs() < 1e-6 && (c.wheels[1].q / 60e3 - 1.0).abs() < 1e-6);
}

#[test]
fn analytic_profiles_agree_with_the_benchmark_tables() {
    use railbridge::profile::FileConvention;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/contact/profiles/");
    let files = ContactModel::new(&ContactConfig {
        wheel: WheelSource::File { path: format!("{dir}S1002_mbench.txt").into(), convention: FileConvention::Contact, smoothing: 0.0 },
        rail: RailSource::File { path: format!("{dir}UIC60_mbench.txt").into(), convention: FileConvention::Contact, smoothing: 0.0 },
        ..Default::default()
    })
    .unwrap();
    let analytic = model();
    // Same contact on the tread at y = 3 mm within the benchmark's geometric tolerance (1 mm, 0.01 rad).
    let v = vel();
    let a = analytic.settle(0.003, 0.0, &v, 50e3, CreepLaw::None).unwrap();
    let b = files.settle(0.003, 0.0, &v, 50e3, CreepLaw::None).unwrap();
    for s in 0..2 {
        let (p, q) = (a.contact.wheels[s].main_point().unwrap(), b.contact.wheels[s].main_point().unwrap());
        assert!((p.rail_y - q.rail_y).abs() < 1e-3, "side {s}: {} vs {}", p.rail_y, q.rail_y);
        assert!((p.contact_angle - q.contact_angle).abs() < 0.01);
        assert!((p.rolling_radius - q.rolling_radius).abs() < 2e-4);
    }
    // Gauge offsets and tape-circle distance follow from DATA §2 (1435 mm gauge, tape circles 1500 mm apart).
    let (ga, gf) = (analytic.geometry(), files.geometry());
    assert!((ga.tape_y - 0.75).abs() < 1e-12);
    assert!((ga.rail.gauge_offset - gf.rail.gauge_offset).abs() < 1e-4, "{} vs {}", ga.rail.gauge_offset, gf.rail.gauge_offset);
}

#[test]
fn hunt_crossley_damping_scales_the_hertz_force_with_the_approach_rate() {
    let chi = 0.5; // s/m
    let damped = ContactModel::new(&ContactConfig { damping: chi, creep_law: CreepLaw::None, ..Default::default() }).unwrap();
    let plain = ContactModel::new(&ContactConfig { creep_law: CreepLaw::None, ..Default::default() }).unwrap();
    let eq = plain.settle(0.0, 0.0, &WheelsetVelocity { speed: 30.0, ..Default::default() }, 50e3, CreepLaw::None).unwrap();
    // Wheelset moving down at 0.1 m/s: approach rate 0.1·n_z on each wheel.
    let v = WheelsetVelocity { speed: 30.0, vz: -0.1, ..Default::default() };
    let rails = [RailState::default(); 2];
    let a = plain.evaluate(&eq.pose, &v, &rails).unwrap();
    let b = damped.evaluate(&eq.pose, &v, &rails).unwrap();
    for s in 0..2 {
        let (p, q) = (a.wheels[s].main_point().unwrap(), b.wheels[s].main_point().unwrap());
        let rate = 0.1 * p.normal[2];
        // The damping acts on every strip of the patch at its own approach rate along its own normal;
        // across the ~12 mm wide tread patch the rail normal turns by about ±0.03 rad, so the
        // force-weighted rate differs from the rate along the mean normal by ⟨δ²⟩/2 ≈ 3e-4 of it
        // (measured: 1.5e-5 on the ratio): the bound is 2e-3 of the damping term χ·rate = 0.05.
        assert!((q.normal_force / p.normal_force - (1.0 + chi * rate)).abs() < 2e-3 * chi * rate.abs(), "{} vs {}", q.normal_force / p.normal_force, 1.0 + chi * rate);
    }
    // Separating fast enough, the damped force is clamped at zero, never negative.
    let v = WheelsetVelocity { speed: 30.0, vz: 5.0, ..Default::default() };
    let c = damped.evaluate(&eq.pose, &v, &rails).unwrap();
    assert!(c.wheels.iter().all(|w| w.q == 0.0));
}

/// The wheel load grows smoothly and monotonically as the wheelset is lowered, also where the contact
/// sits in the conformal flange throat (S1002 throat R13 against the UIC60 gauge corner R13) and where it
/// moves from one part of the profile to another.
#[test]
fn wheel_load_is_monotone_and_free_of_jumps_when_lowering() {
    let m = ContactModel::new(&ContactConfig { creep_law: CreepLaw::None, ..Default::default() }).unwrap();
    let v = WheelsetVelocity { speed: 1.0, ..Default::default() };
    let rails = [RailState::default(); 2];
    for &(y, roll) in &[(-0.00625, -0.0008), (-0.006, 0.0), (-0.0065, -0.002), (0.003, 0.0), (-0.007, -0.004)] {
        let mut prev: Option<f64> = None;
        let mut started = false;
        for k in 0..200 {
            let z = 0.003 - k as f64 * 2.5e-5;
            let c = m.evaluate_with(&WheelsetPose { y, z, roll, yaw: 0.0 }, &v, &rails, CreepLaw::None, false).unwrap();
            let q = c.wheels[1].q;
            if let Some(p) = prev {
                assert!(q >= p - 1e-6 * p.abs().max(1.0), "y {y} roll {roll}: Q fell from {p} to {q} at z = {z}");
                if started && p > 5e3 {
                    assert!(q < 4.0 * p, "y {y} roll {roll}: Q jumped from {p} to {q} at z = {z}");
                }
            }
            started |= q > 0.0;
            prev = Some(q);
            if q > 1.5e5 {
                break;
            }
        }
        assert!(started, "y {y}: never in contact");
    }
}
