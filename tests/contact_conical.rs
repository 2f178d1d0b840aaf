//! Analytic case: a conical wheel on a cylindrical rail head. Closed forms: the contact point is where
//! the rail slope equals the cone slope, `u = −R·sin γ` on the rail, contact angle `γ`, and the
//! rolling-radius difference of the wheelset `Δr = 2·y·tan γ` (no roll), independent of the vertical
//! load.

use railbridge::contact::*;
use railbridge::profile::FileConvention;

mod common;
use common::{write_cone_profiles, R_RAIL, TAN_G};

#[test]
fn conical_wheel_on_cylindrical_rail_follows_the_closed_forms() {
    let (wp, rp) = write_cone_profiles("conical");
    let cfg = ContactConfig {
        wheel: WheelSource::File { path: wp, convention: FileConvention::Native, smoothing: 0.0 },
        rail: RailSource::File { path: rp, convention: FileConvention::Native, smoothing: 0.0 },
        inclination: 0.0,
        creep_law: CreepLaw::None,
        ..Default::default()
    };
    let m = ContactModel::new(&cfg).unwrap();
    let gamma = TAN_G.atan();
    let vel = WheelsetVelocity { speed: 10.0, ..Default::default() };
    let rails = [RailState::default(); 2];
    let tape = 0.5 * cfg.back_to_back + cfg.flange_back;
    let origin = 0.5 * cfg.gauge + m.geometry().rail.gauge_offset;
    for &y in &[-0.004, -0.001, 0.0, 0.002, 0.005] {
        // Per wheel, at roll 0: each wheel's contact is independent of the other.
        let mut radii = [0.0; 2];
        for side in Side::BOTH {
            let (_, w) = m.settle_wheel(side, y, 0.0, 0.0, &vel, 20e3, CreepLaw::None).unwrap();
            let p = w.main_point().unwrap();
            // Rail: u = −R sin γ (gauge side), reported positive to the left: left rail u, right rail −u.
            let u = -R_RAIL * gamma.sin();
            let want_rail_y = side.sign() * u;
            assert!((p.rail_y - want_rail_y).abs() < 2e-5, "y {y} {side:?}: rail_y {} vs {want_rail_y}", p.rail_y);
            assert!((p.contact_angle - gamma).abs() < 2e-4, "angle {} vs {gamma}", p.contact_angle);
            // Wheel: lateral S with tape + S + σ·y = origin + u.
            let s = origin + u - tape - side.sign() * y;
            assert!((p.wheel_y - side.sign() * s).abs() < 2e-5, "wheel_y {} vs {}", p.wheel_y, side.sign() * s);
            radii[side.index()] = p.rolling_radius;
            let _ = rails;
        }
        let dr = radii[0] - radii[1];
        assert!((dr - 2.0 * y * TAN_G).abs() < 2e-6, "y {y}: Δr {dr} vs {}", 2.0 * y * TAN_G);
    }
    // The equivalent conicity of a cone is its slope at every amplitude.
    let ys: Vec<f64> = (-28..=28).map(|i| i as f64 * 0.25e-3).collect();
    let dr: Vec<f64> = ys.iter().map(|&y| m.rolling_radius_difference(y, 0.0, 20e3).unwrap()).collect();
    for amp in [1e-3, 3e-3, 6e-3] {
        let c = equivalent_conicity(&ys, &dr, amp).unwrap();
        assert!((c - TAN_G).abs() < 2e-3, "conicity {c} at {amp}");
    }
}
