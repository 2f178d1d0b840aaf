//! The static state of both models on the stepping core ([`StructuralModel::set_static_inputs`])
//! against independent references: the Euler–Bernoulli beam formula for the v1 span, the FE bridge's
//! own static solution for a bridge file.

use super::{BridgeDefinition, FeBridge, SimpleSpanBridge, SimpleSpanParams, SolveOptions, StructuralModel};
use crate::interface::{GroundAcceleration, RailLoad, Side, WheelsetLoad};

#[test]
fn the_fe_static_state_equals_the_static_displacements_and_stays_at_rest() {
    let res = BridgeDefinition::source_resources();
    let mut b = FeBridge::from_file("simple_span", Some(&res), 2, SolveOptions::default()).unwrap();
    let loads = [
        WheelsetLoad { x: 5.3, rails: [RailLoad { fx: 0.0, fy: 1e3, fz: -7e4, mx: 0.0 }, RailLoad { fx: 0.0, fy: 0.0, fz: -6e4, mx: 0.0 }] },
        WheelsetLoad { x: 7.8, rails: [RailLoad { fx: 0.0, fy: 0.0, fz: -7e4, mx: 0.0 }; 2] },
    ];
    b.set_static_inputs(&loads, GroundAcceleration::default()).unwrap();
    let reference = b.static_displacements(&loads, GroundAcceleration::default(), &[]).unwrap();
    let got = b.displacements();
    let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = got.iter().zip(&reference).fold(0.0f64, |m, (a, r)| m.max((a - r).abs()));
    assert!(scale > 1e-5 && worst <= 1e-9 * scale, "static state off by {worst:e} of {scale:e}");
    // At rest in equilibrium: a step with the same loads in the same place hardly moves it.
    let before = b.rail_motion(0, Side::Left);
    b.step(1e-3, &loads, GroundAcceleration::default()).unwrap();
    let after = b.rail_motion(0, Side::Left);
    assert!((after.uz - before.uz).abs() <= 1e-9 * before.uz.abs(), "{before:?} -> {after:?}");
    assert!(after.vz.abs() <= 1e-9, "{after:?}");
}

#[test]
fn no_loads_on_the_fe_bridge_leave_it_exactly_at_rest() {
    let res = BridgeDefinition::source_resources();
    let mut b = FeBridge::from_file("simple_span", Some(&res), 1, SolveOptions::default()).unwrap();
    let off = [WheelsetLoad { x: -50.0, rails: [RailLoad { fx: 0.0, fy: 0.0, fz: -7e4, mx: 0.0 }; 2] }];
    b.set_static_inputs(&off, GroundAcceleration::default()).unwrap();
    assert!(b.displacements().iter().all(|&x| x == 0.0));
    assert_eq!(b.span_midspan(0), Default::default());
}

#[test]
fn the_span_midspan_deflection_under_two_axles_is_the_beam_formula() {
    // Point loads P at a from the nearer support: w(L/2) = P·a·(3L² − 4a²)/(48·EI) each. Hermitian
    // elements with consistent loads give the exact nodal deflections of the Euler–Bernoulli beam.
    let p = SimpleSpanParams::default();
    let mut b = SimpleSpanBridge::new(&p, 2).unwrap();
    let axle = |x: f64, q: f64| WheelsetLoad { x, rails: [RailLoad { fx: 0.0, fy: 0.0, fz: -q / 2.0, mx: 0.0 }; 2] };
    let loads = [axle(4.3, 1.3e5), axle(13.7, 1.4e5)];
    b.set_static_inputs(&loads, GroundAcceleration::default()).unwrap();
    let l = p.length;
    let w = |q: f64, x: f64| {
        let a = x.min(l - x);
        q * a * (3.0 * l * l - 4.0 * a * a) / (48.0 * p.ei_y)
    };
    let expected = w(1.3e5, 4.3) + w(1.4e5, 13.7);
    let got = -b.midspan().uz;
    assert!((got / expected - 1.0).abs() < 1e-9, "midspan {got} vs {expected}");
    assert!(b.midspan().az.abs() < 1e-9 && b.rail_motion(0, Side::Left).vz == 0.0);
}

#[test]
fn a_ground_acceleration_at_the_start_is_not_a_static_load() {
    // Ground motion starts from rest: with no wheel on the span the static start is the start from
    // rest exactly (u = v = 0, a from the ground inertia as set_current_inputs gives it).
    let p = SimpleSpanParams::default();
    let g = GroundAcceleration { ay: 0.3, az: -0.1 };
    let off = [WheelsetLoad { x: -50.0, rails: [RailLoad { fx: 0.0, fy: 0.0, fz: -7e4, mx: 0.0 }; 2] }];
    let mut a = SimpleSpanBridge::new(&p, 1).unwrap();
    a.set_static_inputs(&off, g).unwrap();
    let mut b = SimpleSpanBridge::new(&p, 1).unwrap();
    b.set_current_inputs(&off, g);
    assert_eq!(a.save_state(), b.save_state());
    assert!(a.save_state().u.iter().all(|&x| x == 0.0) && a.midspan().ay != 0.0);
}
