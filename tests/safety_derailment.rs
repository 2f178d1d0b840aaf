//! The derailment criterion (`safety::derailment`) on hand-built wheel states: each mechanism at and
//! just short of its threshold, on both sides, and the watch that keeps the first derailment of a run.

use railbridge::interface::Side;
use railbridge::safety::derailment::{derailment, DerailmentLimits, DerailmentWatch, Mechanism, WheelRail};

fn w(dy_mm: f64, dz_mm: f64) -> WheelRail {
    WheelRail { dy: dy_mm * 1e-3, dz: dz_mm * 1e-3, flange_contact: None }
}

#[test]
fn default_geometry_is_the_s1002_on_uic60_one() {
    let l = DerailmentLimits::default();
    // Flange height: the S1002 flange tip, F(−55 mm) = AG + BG = 16 + 12 = 28 mm above the tape circle.
    let tip = railbridge::profile::s1002_mm(-55.0);
    assert!((tip - 28.0).abs() < 1e-3 && (l.flange_height - tip * 1e-3).abs() < 1e-6, "{tip}");
    // Flange gap per side: (gauge 1435 − back-to-back 1360 − 2 × flange thickness 32.5)/2 = 5 mm.
    assert!((l.flange_gap - (1435.0 - 1360.0 - 2.0 * 32.5) / 2.0 * 1e-3).abs() < 1e-12);
    // Lateral limit: flange tip 55 mm from the tape circle, rail head gauge edge 36 mm from the crown.
    assert!((l.lateral_limit - (55.0 - 36.0) * 1e-3).abs() < 1e-12);
}

#[test]
fn each_mechanism_at_its_threshold_on_both_sides() {
    let l = DerailmentLimits::default();
    let d = |s: WheelRail, side| derailment(&s, side, &l);
    // Centred, running normally: nothing.
    assert_eq!(d(w(0.0, 0.0), Side::Left), None);
    assert_eq!(d(w(4.0, -0.1), Side::Right), None);
    // Flange against the gauge face (left wheel, wheelset moved left 6 mm), lifted by the flange height.
    assert_eq!(d(w(6.0, 28.0), Side::Left), Some(Mechanism::FlangeClimb));
    assert_eq!(d(w(6.0, 27.9), Side::Left), None);
    // The right wheel's flange side is −y.
    assert_eq!(d(w(-6.0, 30.0), Side::Right), Some(Mechanism::FlangeClimb));
    // Lifted as high but moved away from its flange: a lift (jump, overturning), not a climb.
    assert_eq!(d(w(6.0, 30.0), Side::Right), Some(Mechanism::Lift));
    assert_eq!(d(w(0.0, 50.0), Side::Left), Some(Mechanism::Lift));
    // A flange contact reported by the contact model makes the lift a climb whatever dy says.
    assert_eq!(d(WheelRail { flange_contact: Some(true), ..w(0.0, 28.5) }, Side::Left), Some(Mechanism::FlangeClimb));
    // Lateral: the flange tip past the rail's gauge corner, lifted or not.
    assert_eq!(d(w(19.0, 0.0), Side::Left), Some(Mechanism::LateralBeyondFlange));
    assert_eq!(d(w(18.9, 0.0), Side::Left), None);
    assert_eq!(d(w(-19.5, 35.0), Side::Right), Some(Mechanism::LateralBeyondFlange));
    assert_eq!(d(w(-25.0, 0.0), Side::Left), None, "moving away from the flange is not this mechanism");
    // A missing value decides nothing.
    assert_eq!(d(w(f64::NAN, f64::NAN), Side::Left), None);
}

#[test]
fn the_watch_keeps_the_first_derailment_with_wheel_time_and_mechanism() {
    let mut watch = DerailmentWatch::new(DerailmentLimits::default());
    let ok = w(2.0, 0.0);
    // Step 1: every wheel fine. Step 2: wheelset 2's right wheel climbs. Step 3: another wheel too.
    assert_eq!(watch.check(0.001, [(1, Side::Left, &ok), (1, Side::Right, &ok)]), None);
    let climb = w(-7.0, 28.4);
    let first = watch.check(0.002, [(1, Side::Left, &ok), (2, Side::Right, &climb)]).unwrap();
    assert_eq!((first.wheelset, first.side, first.time, first.mechanism), (2, Side::Right, 0.002, Mechanism::FlangeClimb));
    let lateral = w(30.0, 0.0);
    let later = watch.check(0.003, [(1, Side::Left, &lateral)]).unwrap();
    assert_eq!(later, first, "the first derailment is kept");
    assert_eq!(first.to_string(), "DERAILED: wheelset 2 right wheel at t = 0.0020 s by flange climb (dy = -7.0 mm, dz = 28.4 mm)");
}
