//! Checks of the simply supported span (bridge unit v1) against closed forms.

use railbridge::interface::{GroundAcceleration, Side, WheelsetLoad};
use railbridge::structure::{SimpleSpanBridge, SimpleSpanParams, StructuralModel};
use std::f64::consts::PI;

/// A wheelset pressing with `p` in total, half on each rail, at `x`.
fn centred_load(x: f64, p: f64) -> WheelsetLoad {
    let mut l = WheelsetLoad {
        x,
        ..Default::default()
    };
    for s in Side::BOTH {
        l.rails[s.index()].fz = -0.5 * p;
    }
    l
}

#[test]
fn first_three_vertical_frequencies_match_the_euler_bernoulli_beam() {
    let p = SimpleSpanParams::default();
    let b = SimpleSpanBridge::new(&p, 1).unwrap();
    let f = b.vertical_frequencies(3);
    for (j, &fj) in f.iter().enumerate() {
        let n = (j + 1) as f64;
        let exact = (n * PI / p.length).powi(2) * (p.ei_y / p.mass).sqrt() / (2.0 * PI);
        let err = (fj - exact) / exact;
        eprintln!(
            "vertical mode {}: FE {fj:.5} Hz, exact {exact:.5} Hz, error {:.2e}",
            j + 1,
            err
        );
        assert!(err.abs() < 0.005, "mode {}: {fj} vs {exact}", j + 1);
    }
    // the vertical frequencies are among the frequencies of the whole model
    let all = b.frequencies(60).unwrap();
    for fj in f {
        assert!(
            all.iter().any(|&g| (g - fj).abs() < 1e-9 * fj),
            "{fj} not among {all:?}"
        );
    }
}

/// Frýba's modal series for the midspan deflection (positive down) under a constant force `p` moving
/// at `v` over a simply supported undamped Euler–Bernoulli beam, while the force is on the span.
fn fryba_midspan(p: f64, v: f64, t: f64, span: &SimpleSpanParams) -> f64 {
    let (l, m, ei) = (span.length, span.mass, span.ei_y);
    let mut w = 0.0;
    for j in 1..=60 {
        let jf = j as f64;
        let omega = (jf * PI / l).powi(2) * (ei / m).sqrt();
        let big_omega = jf * PI * v / l;
        let amp = 2.0 * p / (m * l * (omega * omega - big_omega * big_omega));
        w += amp
            * ((big_omega * t).sin() - big_omega / omega * (omega * t).sin())
            * (jf * PI * 0.5).sin();
    }
    w
}

/// Run a crossing and return the largest deviation from Frýba relative to Frýba's peak.
fn crossing_error(v: f64, steps: &dyn Fn(usize) -> f64) -> (f64, f64, f64) {
    let span = SimpleSpanParams {
        zeta: 0.0,
        ..Default::default()
    };
    let mut b = SimpleSpanBridge::new(&span, 1).unwrap();
    let p = 200e3;
    b.set_current_inputs(&[centred_load(0.0, p)], GroundAcceleration::default());
    let t_end = span.length / v;
    let (mut t, mut i) = (0.0, 0);
    let (mut max_dev, mut peak_ref, mut peak_fe): (f64, f64, f64) = (0.0, 0.0, 0.0);
    while t < t_end {
        let h = steps(i).min(t_end - t);
        if h < 1e-12 {
            break;
        }
        t += h;
        i += 1;
        b.step(h, &[centred_load(v * t, p)], GroundAcceleration::default())
            .unwrap();
        let fe = -b.midspan().uz;
        let reference = fryba_midspan(p, v, t, &span);
        max_dev = max_dev.max((fe - reference).abs());
        peak_ref = peak_ref.max(reference.abs());
        peak_fe = peak_fe.max(fe.abs());
    }
    (max_dev / peak_ref, peak_fe, peak_ref)
}

#[test]
fn moving_constant_load_at_100_and_300_kmh_follows_frybas_series() {
    for kmh in [100.0, 300.0] {
        let (rel, fe, reference) = crossing_error(kmh / 3.6, &|_| 5e-4);
        eprintln!("{kmh} km/h: peak FE {fe:.6e} m, Frýba {reference:.6e} m, max deviation {:.3} % of peak", 100.0 * rel);
        assert!(rel < 0.02, "{kmh} km/h: deviation {rel} of the peak");
    }
}

#[test]
fn a_varying_step_size_refactorises_and_stays_accurate() {
    let (rel, _, _) = crossing_error(300.0 / 3.6, &|i| if i % 3 == 0 { 4e-4 } else { 6e-4 });
    eprintln!(
        "300 km/h with alternating steps: max deviation {:.3} % of peak",
        100.0 * rel
    );
    assert!(rel < 0.02, "deviation {rel}");
}

#[test]
fn crawl_speed_peak_matches_the_static_midspan_deflection() {
    let span = SimpleSpanParams::default();
    let mut b = SimpleSpanBridge::new(&span, 1).unwrap();
    let (p, v, h) = (200e3, 0.5, 0.01);
    b.set_current_inputs(&[centred_load(0.0, p)], GroundAcceleration::default());
    let steps = (span.length / v / h).round() as usize;
    let mut peak: f64 = 0.0;
    for s in 1..=steps {
        b.step(
            h,
            &[centred_load(v * h * s as f64, p)],
            GroundAcceleration::default(),
        )
        .unwrap();
        peak = peak.max(-b.midspan().uz);
    }
    let stat = p * span.length.powi(3) / (48.0 * span.ei_y);
    let err = (peak - stat) / stat;
    eprintln!(
        "crawl peak {peak:.6e} m vs PL³/48EI {stat:.6e} m: error {:.3} %",
        100.0 * err
    );
    assert!(err.abs() < 0.005, "crawl peak {peak} vs {stat}");
}

fn outputs(b: &SimpleSpanBridge, n: usize) -> Vec<u64> {
    let mut o = Vec::new();
    for k in 0..n {
        for s in Side::BOTH {
            let r = b.rail_motion(k, s);
            o.extend([r.uy, r.uz, r.rx, r.vy, r.vz, r.wx].map(f64::to_bits));
        }
    }
    let m = b.midspan();
    o.extend([m.uy, m.uz, m.ay, m.az].map(f64::to_bits));
    o
}

/// Four wheelsets with lateral forces and moments, and an earthquake, moving at 80 m/s.
fn inputs(t: f64) -> (Vec<WheelsetLoad>, GroundAcceleration) {
    let loads = (0..4)
        .map(|k| {
            let mut l = centred_load(80.0 * t - 2.5 * k as f64, 140e3 + 5e3 * k as f64);
            l.rails[0].fy = 8e3 * (7.0 * t).sin();
            l.rails[1].fy = -3e3;
            l.rails[0].mx = 500.0;
            l.rails[1].fx = 1e3;
            l
        })
        .collect();
    (
        loads,
        GroundAcceleration {
            ay: 0.8 * (9.0 * t).sin(),
            az: 0.2 * (13.0 * t).cos(),
        },
    )
}

#[test]
fn save_and_restore_give_bit_identical_results() {
    let params = SimpleSpanParams {
        substeps: 3,
        hht_alpha: -0.1,
        ..Default::default()
    };
    let mut b = SimpleSpanBridge::new(&params, 4).unwrap();
    let (l0, g0) = inputs(0.0);
    b.set_current_inputs(&l0, g0);
    let h = 1e-3;
    let mut t = 0.0;
    for _ in 0..50 {
        t += h;
        let (l, g) = inputs(t);
        b.step(h, &l, g).unwrap();
    }
    let saved = b.save_state();
    let t_saved = t;
    let run = |b: &mut SimpleSpanBridge| {
        let mut t = t_saved;
        let mut rec = Vec::new();
        for i in 0..100 {
            // a step size that changes once, to include a refactorisation
            let h = if i < 60 { 1e-3 } else { 1.5e-3 };
            t += h;
            let (l, g) = inputs(t);
            b.step(h, &l, g).unwrap();
            rec.push(outputs(b, 4));
        }
        rec
    };
    let first = run(&mut b);
    b.restore_state(&saved).unwrap();
    let second = run(&mut b);
    assert_eq!(first, second, "restored run differs");
    let mut fresh = SimpleSpanBridge::new(&params, 4).unwrap();
    fresh.restore_state(&saved).unwrap();
    let third = run(&mut fresh);
    assert_eq!(first, third, "fresh instance differs");
    // the response is not trivially zero
    assert!(b.midspan().uz.abs() > 1e-5);
    // bad states are refused, naming the entry
    let mut short = saved.clone();
    short.u.pop();
    let msg = fresh.restore_state(&short).unwrap_err().to_string();
    assert!(msg.contains("field u") && msg.contains(&format!("expected {}", saved.u.len())), "{msg}");
    let mut nan = saved.clone();
    nan.loads[2].rails[0].fz = f64::NAN;
    let msg = fresh.restore_state(&nan).unwrap_err().to_string();
    assert!(msg.contains("loads[2].rails[0].fz"), "{msg}");
    let mut other = saved.clone();
    other.wind = vec![0.0];
    assert!(fresh.restore_state(&other).unwrap_err().to_string().contains("wind"));
}

#[test]
fn constant_ground_acceleration_settles_to_the_static_inertia_deflection() {
    // ramp the ground acceleration over 1 s and hold it; with 20 % damping the span settles to the
    // deflection of a uniform load q = −m·a_g: 5·q·L⁴/(384·EI) at midspan
    let span = SimpleSpanParams {
        zeta: 0.2,
        ..Default::default()
    };
    let mut b = SimpleSpanBridge::new(&span, 1).unwrap();
    let (ay, az) = (1.2, -0.6);
    let h = 2e-3;
    for s in 1..=3000 {
        let ramp = (s as f64 * h).min(1.0);
        b.step(
            h,
            &[WheelsetLoad {
                x: -100.0,
                ..Default::default()
            }],
            GroundAcceleration {
                ay: ay * ramp,
                az: az * ramp,
            },
        )
        .unwrap();
    }
    let mid = b.midspan();
    let l4 = span.length.powi(4);
    let uy = 5.0 * (-span.mass * ay) * l4 / (384.0 * span.ei_z);
    let uz = 5.0 * (-span.mass * az) * l4 / (384.0 * span.ei_y);
    eprintln!(
        "ground static: uy {:.6e} vs {uy:.6e}, uz {:.6e} vs {uz:.6e}",
        mid.uy, mid.uz
    );
    assert!((mid.uy - uy).abs() < 1e-3 * uy.abs());
    assert!((mid.uz - uz).abs() < 1e-3 * uz.abs());
    // a wheelset off the span reads zeros
    assert_eq!(b.rail_motion(0, Side::Left), Default::default());
}
