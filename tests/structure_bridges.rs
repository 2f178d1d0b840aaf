//! The bridges built from files: the shipped files, bad input, static and dynamic checks against
//! hand calculations and closed forms.

use railbridge::interface::{GroundAcceleration, Side, WheelsetLoad};
use railbridge::fem::solver::SolverKind;
use railbridge::structure::{
    BridgeDefinition, FeBridge, SimpleSpanBridge, SimpleSpanParams, SolveOptions, StructuralModel,
};
use std::f64::consts::PI;

fn resources() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn definition(name: &str) -> BridgeDefinition {
    BridgeDefinition::from_path(&resources().join(format!("bridges/{name}.toml"))).unwrap()
}

fn text(name: &str) -> String {
    std::fs::read_to_string(resources().join(format!("bridges/{name}.toml"))).unwrap()
}

#[test]
fn the_shipped_files_load_and_resolve_by_name() {
    for name in ["simple_span", "alverca", "volga"] {
        let p = BridgeDefinition::resolve(name, Some(&resources())).unwrap();
        let def = BridgeDefinition::from_path(&p).unwrap();
        assert_eq!(def.name, name);
    }
    let e = BridgeDefinition::resolve("nowhere", Some(&resources()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bridge.file") && e.contains("nowhere"), "{e}");
}

#[test]
fn bad_files_are_reported_with_file_key_and_problem() {
    let base = text("alverca");
    let cases: Vec<(String, &str)> = vec![
        (
            base.replacen("modes = 12", "modes = 12\ncolour = \"red\"", 1),
            "colour",
        ),
        (base.replacen("J = 2.26 ", "", 1), "J"),
        (
            base.replacen(
                "stiffness = [1.0e7, 1.0e9, 4.0e9",
                "stiffness = [1.0e7, -1.0e9, 4.0e9",
                1,
            ),
            "bearings.elastomeric.stiffness[1]",
        ),
        (
            base.replacen(
                "bearing = \"elastomeric\"        # abutment A2",
                "bearing = \"teflon\"",
                1,
            ),
            "supports[10].bearing",
        ),
        (
            base.replacen("cracked_factor = 0.5", "cracked_factor = 1.5", 1),
            "supports[1].pier.cracked_factor",
        ),
    ];
    for (t, key) in cases {
        let e = BridgeDefinition::from_toml_str(&t, "alverca.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("alverca.toml"), "{msg}");
        assert!(msg.contains(key), "expected {key} in: {msg}");
    }
    // a mechanism: the simple span with its torsional restraint removed
    let t = text("simple_span")
        .replace(
            "inf, inf, inf, inf, 0.0, 0.0]",
            "inf, inf, inf, 0.0, 0.0, 0.0]",
        )
        .replace(
            "[0.0, inf, inf, inf, 0.0, 0.0]",
            "[0.0, inf, inf, 0.0, 0.0, 0.0]",
        );
    // Refused at construction both when the damping needs the modes (no `frequencies`: fitted at
    // the first two modes) and when they are left for the first read (the file's frequencies).
    let fitted = t.replace("frequencies = [6.25690, 25.02776]", "");
    assert_ne!(fitted, t);
    for t in [&t, &fitted] {
        let def = BridgeDefinition::from_toml_str(t, "simple_span.toml").unwrap();
        match FeBridge::new(&def, 1, SolveOptions::default()) {
            Ok(_) => panic!("a torsion mechanism was accepted"),
            Err(e) => {
                let msg = e.to_string();
                eprintln!("mechanism: {msg}");
                assert!(msg.contains("singular") && msg.contains(" rx"), "{msg}");
            }
        }
    }
}

/// Alverca gives its damping frequencies, so its modes are computed on the first read; they are the
/// modes computed at construction when the damping is fitted at the first two modes instead (the
/// same K and M, so the same Lanczos iteration, bit for bit).
#[test]
fn modes_read_later_are_the_modes_computed_at_construction() {
    let t = text("alverca");
    let fitted = t.replacen("frequencies = [1.5, 20.0]", "", 1);
    assert_ne!(fitted, t);
    let later = FeBridge::new(&definition("alverca"), 1, SolveOptions::default()).unwrap();
    let def = BridgeDefinition::from_toml_str(&fitted, "alverca.toml").unwrap();
    let built = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
    let (a, b) = (later.modes().unwrap(), built.modes().unwrap());
    assert_eq!(a.omega2, b.omega2);
    assert_eq!(a.shapes, b.shapes);
    assert_eq!(a.omega2.len(), 12, "the file's modes = 12");
    // the fitted Rayleigh damping used the same first two modes
    let (a0, a1) = built.rayleigh_coefficients();
    let (w1, w2) = (a.omega2[0].sqrt(), a.omega2[1].sqrt());
    let zeta = |w: f64| 0.5 * (a0 / w + a1 * w);
    assert!((zeta(w1) - def.damping.zeta).abs() < 1e-12 && (zeta(w2) - def.damping.zeta).abs() < 1e-12);
}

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

fn fryba_midspan(p: f64, v: f64, t: f64, l: f64, m: f64, ei: f64) -> f64 {
    (1..=60)
        .map(|j| {
            let jf = j as f64;
            let w = (jf * PI / l).powi(2) * (ei / m).sqrt();
            let o = jf * PI * v / l;
            2.0 * p / (m * l * (w * w - o * o))
                * ((o * t).sin() - o / w * (w * t).sin())
                * (jf * PI * 0.5).sin()
        })
        .sum()
}

#[test]
fn simple_span_file_reproduces_the_unit_v1_span() {
    let mut def = definition("simple_span");
    let b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
    let v1 = SimpleSpanBridge::new(&SimpleSpanParams::default(), 1).unwrap();
    let (f_file, f_v1) = (b.frequencies(6).unwrap(), v1.frequencies(6).unwrap());
    for i in 0..6 {
        assert!(
            (f_file[i] - f_v1[i]).abs() < 1e-9 * f_v1[i],
            "mode {i}: {} vs {}",
            f_file[i],
            f_v1[i]
        );
    }
    // moving load with zero damping against Frýba, crawl against PL³/48EI
    def.damping.zeta = 0.0;
    let (l, m, ei): (f64, f64, f64) = (21.0, 14_000.0, 36.0e9 * 1.2);
    for kmh in [100.0, 300.0] {
        let v = kmh / 3.6;
        let mut b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
        let p = 200e3;
        let h = 5e-4;
        let (mut dev, mut peak): (f64, f64) = (0.0, 0.0);
        let steps = (l / v / h).floor() as usize;
        for s in 1..=steps {
            let t = s as f64 * h;
            b.step(h, &[centred_load(v * t, p)], GroundAcceleration::default())
                .unwrap();
            let r = fryba_midspan(p, v, t, l, m, ei);
            dev = dev.max((-b.midspan().uz - r).abs());
            peak = peak.max(r.abs());
        }
        eprintln!(
            "simple_span file, {kmh} km/h: deviation {:.3} % of Frýba's peak {peak:.4e} m",
            100.0 * dev / peak
        );
        assert!(dev < 0.02 * peak);
    }
    let stat = 200e3 * l.powi(3) / (48.0 * ei);
    let u = FeBridge::new(&def, 1, SolveOptions::default())
        .unwrap()
        .static_displacements(
            &[centred_load(10.5, 200e3)],
            GroundAcceleration::default(),
            &[],
        )
        .unwrap();
    let b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
    let mid = b.node_values(&u, b.nearest_node([10.5, 0.0, 0.0]))[2];
    assert!((-mid - stat).abs() < 0.005 * stat, "{mid} vs {stat}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_span_self_weight_deflection_matches_a_hand_calculation() {
    let def = definition("alverca");
    let b = FeBridge::new(
        &def,
        1,
        SolveOptions {
            solver: SolverKind::Sparse,
            ..Default::default()
        },
    )
    .unwrap();
    let g = 9.81;
    let u = b
        .static_displacements(&[], GroundAcceleration { ay: 0.0, az: g }, &[])
        .unwrap();
    // hand calculation for span 5 (x = 84..105 m, between piers 4 and 5), from the file's own data
    let d = &def.deck;
    let s = d.section;
    let t = def.track.unwrap();
    let l = d.spans[4];
    let q = g
        * (s.density * s.A
            + d.added_mass
            + 2.0 * t.rail.mass
            + (t.sleeper_mass + t.ballast_mass) / t.sleeper_spacing);
    // bending with the track's share: the rails act compositely with the deck through the
    // longitudinal stiffness of pads, ballast and sub-ballast in series (Newmark's partial
    // interaction, slip modulus k per metre, no rail force at the span ends)
    let ei0 = s.E * s.Iy + 2.0 * t.rail.E * t.rail.Iy;
    let ea_d = s.E * s.A;
    let ea_r = 2.0 * t.rail.E * t.rail.A;
    let ea_star = 1.0 / (1.0 / ea_d + 1.0 / ea_r);
    let dd = d.rail_height - t.rail.head_above_axis;
    let k_slip = 1.0
        / (1.0 / (2.0 * t.pad.stiffness[0])
            + 1.0 / t.ballast.stiffness[0]
            + 1.0 / t.subballast.stiffness[0])
        / t.sleeper_spacing;
    let alpha = (k_slip * (1.0 / ea_star + dd * dd / ei0)).sqrt();
    let c = k_slip * dd / (ei0 * alpha * alpha);
    let e0 = -c * q / (alpha * alpha);
    let a_cosh = -e0 / (alpha * l / 2.0).cosh();
    let m0 = |x: f64| q * x * (l - x) / 2.0;
    let n_rail = |x: f64| a_cosh * (alpha * (x - l / 2.0)).cosh() + c * m0(x) + e0;
    let kappa = |x: f64| (m0(x) - n_rail(x) * dd) / ei0;
    // midspan deflection by virtual work: 2·∫₀^{L/2} κ(x)·x/2 dx (Simpson, 2000 intervals)
    let nseg = 2000;
    let hseg = l / 2.0 / nseg as f64;
    let mut bending = 0.0;
    for i in 0..=nseg {
        let x = i as f64 * hseg;
        let wgt = if i == 0 || i == nseg {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        bending += wgt * kappa(x) * x / 2.0;
    }
    bending *= 2.0 * hseg / 3.0;
    let bare = 5.0 * q * l.powi(4) / (384.0 * s.E * s.Iy);
    let gas = s.G * s.shear_factors.unwrap()[1] * s.A;
    let shear = q * l * l / (8.0 * gas);
    let kz = def.bearings["elastomeric"].stiffness[2];
    let bearing = 0.5 * q * l / kz;
    let pier = def.supports[4].pier.unwrap();
    let ps = pier.section;
    let ea = ps.E * ps.A;
    let reaction = q * l + def.supports[4].cap_mass * g; // two half spans and the cap
    let pier_short =
        reaction * pier.height / ea + ps.density * g * pier.height.powi(2) / (2.0 * ps.E);
    let hand = bending + shear + bearing + pier_short;
    let mid = b.node_values(&u, b.nearest_node([94.5, 0.0, 0.0]))[2];
    let err = (-mid - hand) / hand;
    eprintln!(
        "alverca self-weight midspan: FE {:.5e} m, hand {hand:.5e} m (bending {bending:.3e} with the track's composite share, {bare:.3e} without; shear {shear:.3e}, bearings {bearing:.3e}, pier {pier_short:.3e}), error {:.3} %",
        -mid,
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_settles_to_the_static_ground_deformation_and_a_pier_top_matches_hand_calculation() {
    let mut def = definition("alverca");
    def.damping = railbridge::structure::bridge_file::Damping {
        zeta: 0.4,
        frequencies: Some([1.0, 10.0]),
    };
    let mut b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
    let ay = 1.0;
    let g = |t: f64| GroundAcceleration {
        ay: ay * (t / 2.0).min(1.0),
        az: 0.0,
    };
    let h = 0.01;
    let off = [WheelsetLoad {
        x: -1000.0,
        ..Default::default()
    }];
    for s in 1..=1000 {
        b.step(h, &off, g(s as f64 * h)).unwrap();
    }
    let target = b.static_displacements(&off, g(10.0), &[]).unwrap();
    let (mut diff, mut norm): (f64, f64) = (0.0, 0.0);
    for (x, y) in b.displacements().iter().zip(&target) {
        diff = diff.max((x - y).abs());
        norm = norm.max(y.abs());
    }
    eprintln!(
        "ground ay = 1: max |u − K⁻¹(−M r a_g)| = {:.3e} of max |u| {norm:.3e}",
        diff
    );
    assert!(diff < 2e-3 * norm);

    // pier 5 top (x = 105 m), by hand: the pier is a cantilever loaded at its top by the inertia of its
    // tributary deck and track (two half spans) and its cap, acting at their heights above the top,
    // and along its height by its own inertia
    let d = &def.deck;
    let s = d.section;
    let t = def.track.unwrap();
    let l = 21.0;
    let z_top = -d.axis_above_bearing;
    let pier = def.supports[5].pier.unwrap();
    let ps = pier.section;
    let ei = pier.cracked_factor * ps.E * ps.Iz;
    let hgt = pier.height;
    let m_deck = (s.density * s.A + d.added_mass) * l;
    let m_rail = 2.0 * t.rail.mass * l;
    let m_sleeper = t.sleeper_mass / t.sleeper_spacing * l;
    let m_ballast = t.ballast_mass / t.sleeper_spacing * l;
    let rail_z = d.rail_height - t.rail.head_above_axis;
    let f_top = ay * (m_deck + m_rail + m_sleeper + m_ballast + def.supports[5].cap_mass);
    let moment = ay
        * (m_deck * (0.0 - z_top)
            + m_rail * (rail_z - z_top)
            + (m_sleeper + m_ballast) * (t.sleeper_height - z_top));
    let w = ps.density * ps.A * ay;
    let hand = -(f_top * hgt.powi(3) / (3.0 * ei)
        + moment * hgt * hgt / (2.0 * ei)
        + w * hgt.powi(4) / (8.0 * ei));
    let top = b.nearest_node([105.0, 0.0, z_top]);
    let fe = b.node_values(&b.displacements(), top)[1];
    let err = (fe - hand) / hand;
    eprintln!(
        "pier 5 top under ay = 1: FE {fe:.5e} m, hand {hand:.5e} m, error {:.3} %",
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}

#[test]
fn uniform_crosswind_bends_the_simple_span_like_a_uniform_load() {
    let mut t = text("simple_span");
    t.push_str("\n[deck.wind]\nair_density = 1.25\ndrag = 1.6\nlift = -0.2\nmoment = 0.08\nexposed_height = 1.3\nwidth = 7.0\n");
    // the [deck.wind] table must sit inside [deck]: TOML allows it anywhere as a dotted table
    let def = BridgeDefinition::from_toml_str(&t, "simple_span+wind").unwrap();
    let b = FeBridge::new(&def, 1, SolveOptions::default()).unwrap();
    let u_wind = 25.0;
    let u = b
        .static_displacements(&[], GroundAcceleration::default(), &[u_wind])
        .unwrap();
    let q = 0.5 * 1.25 * u_wind * u_wind * 1.6 * (1.70 + 1.3);
    let l: f64 = 21.0;
    let hand = 5.0 * q * l.powi(4) / (384.0 * 36.0e9 * 9.6);
    let mid = b.node_values(&u, b.nearest_node([10.5, 0.0, 0.0]));
    eprintln!("wind 25 m/s: midspan uy {:.5e} m vs {hand:.5e} m", mid[1]);
    assert!((mid[1] - hand).abs() < 1e-3 * hand);
    // lift and moment: uz = 5·q_z·L⁴/384EIy; rx at midspan = m_x·L²/(8·GJ)
    let qz = 0.5 * 1.25 * u_wind * u_wind * -0.2 * 7.0;
    let uz = 5.0 * qz * l.powi(4) / (384.0 * 36.0e9 * 1.2);
    let mx = 0.5 * 1.25 * u_wind * u_wind * 0.08 * 49.0;
    let rx = mx * l * l / (8.0 * 15.0e9 * 2.26);
    assert!((mid[2] - uz).abs() < 1e-3 * uz.abs(), "{} vs {uz}", mid[2]);
    assert!((mid[3] - rx).abs() < 1e-3 * rx.abs(), "{} vs {rx}", mid[3]);
}

fn train(t: f64, k: usize) -> Vec<WheelsetLoad> {
    // 16 wheelsets of four 25 m cars at 300 km/h entering the bridge, with some lateral force
    let v = 300.0 / 3.6;
    (0..k)
        .map(|i| {
            let car = (i / 4) as f64;
            let offs = [0.0, 2.5, 17.5, 20.0][i % 4];
            let mut l = centred_load(v * t - car * 25.0 - offs, 140e3);
            l.rails[0].fy = 5e3 * (3.0 * t + i as f64).sin();
            l.rails[1].mx = 300.0;
            l
        })
        .collect()
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn alverca_state_round_trip_is_bit_identical() {
    let def = definition("alverca");
    let opts = SolveOptions {
        substeps: 2,
        hht_alpha: -0.05,
        solver: SolverKind::Sparse,
        modal_modes: None,
        prefetch: true,
    };
    let mut b = FeBridge::new(&def, 16, opts).unwrap();
    b.set_current_wind(&[5.0; 10]);
    b.set_current_inputs(&train(0.0, 16), GroundAcceleration::default());
    let h = 2e-3;
    let mut t = 0.0;
    let ground = |t: f64| GroundAcceleration {
        ay: 0.5 * (8.0 * t).sin(),
        az: 0.1 * (11.0 * t).sin(),
    };
    for _ in 0..20 {
        t += h;
        b.set_wind(&[5.0 + t; 10]);
        b.step(h, &train(t, 16), ground(t)).unwrap();
    }
    let saved = b.save_state();
    let t0 = t;
    let run = |b: &mut FeBridge| {
        let mut t = t0;
        let mut out = Vec::new();
        for _ in 0..30 {
            t += h;
            b.set_wind(&[5.0 + t; 10]);
            b.step(h, &train(t, 16), ground(t)).unwrap();
            for k in 0..16 {
                for s in Side::BOTH {
                    let r = b.rail_motion(k, s);
                    out.extend([r.uy, r.uz, r.rx, r.vy, r.vz, r.wx].map(f64::to_bits));
                }
            }
            for j in 0..10 {
                let m = b.span_midspan(j);
                out.extend([m.uy, m.uz, m.ay, m.az].map(f64::to_bits));
            }
            out.push(b.max_deck_acceleration().expect("tracked").to_bits());
        }
        out
    };
    let first = run(&mut b);
    b.restore_state(&saved).unwrap();
    assert_eq!(first, run(&mut b));
    let mut fresh = FeBridge::new(&def, 16, opts).unwrap();
    fresh.restore_state(&saved).unwrap();
    assert_eq!(first, run(&mut fresh));
    assert!(
        b.rail_motion(0, Side::Left).uz < 0.0,
        "the leading wheelset presses its rail down"
    );
    assert!(b.factorisations() >= 1);
}

/// Harmonic ground acceleration at the resonance of a pier carrying a top mass (the pier's own mass
/// neglected: a single DOF): the steady amplitude of the relative top displacement is a_g/(2ζω²).
#[test]
fn pier_at_resonance_follows_the_single_dof_amplification() {
    use railbridge::fem::beam::BeamProperties;
    use railbridge::fem::model::{BeamElement, FeModel, PointMass, Support};
    use railbridge::fem::newmark::{
        rayleigh_coefficients, HhtIntegrator, HhtParameters, LinearDynamics,
    };
    use railbridge::fem::sparse::CsrMatrix;
    let (h_pier, ei, mass) = (10.0, 0.5 * 34.0e9 * 1.3824, 400e3);
    let mut m = FeModel::default();
    let mut prev = m.add_node([0.0; 3]);
    m.supports.push(Support {
        node: prev,
        fixed: [true; 6],
    });
    let props = BeamProperties {
        ea: 1e11,
        ei_y: ei,
        ei_z: ei,
        gj: ei,
        mass: 0.0,
        im: 0.0,
        shear: None,
    };
    for i in 1..=4 {
        let n = m.add_node([0.0, 0.0, h_pier * i as f64 / 4.0]);
        m.beams.push(BeamElement {
            nodes: [prev, n],
            props,
            orientation: None,
            offsets: [[0.0; 3]; 2],
        });
        prev = n;
    }
    // rotary inertia keeps the mass matrix definite; the intermediate nodes carry a tiny mass
    m.masses.push(PointMass {
        node: prev,
        mass,
        inertia: [1e-3; 3],
    });
    for n in 1..4 {
        m.masses.push(PointMass {
            node: n,
            mass: 1e-3,
            inertia: [1e-6; 3],
        });
    }
    let asm = m.assemble().unwrap();
    let k_top = 3.0 * ei / h_pier.powi(3);
    let omega = (k_top / mass).sqrt();
    let zeta = 0.05;
    let (a0, a1) = rayleigh_coefficients(omega, zeta, 3.0 * omega, zeta);
    let c = CsrMatrix::linear_combination(a0, &asm.m, a1, &asm.k);
    let sys = LinearDynamics {
        m: asm.m.clone(),
        c,
        k: asm.k.clone(),
    };
    let n = asm.order();
    let (mut u, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut integ = HhtIntegrator::new(HhtParameters::hht(0.0), n);
    let ag = 0.5;
    let dt = 2.0 * PI / omega / 100.0;
    let top = asm.eq[6 * prev + 1].unwrap();
    let load = |t: f64| {
        asm.mr[1]
            .iter()
            .map(|r| -r * ag * (omega * t).sin())
            .collect::<Vec<f64>>()
    };
    let periods = (12.0 / (zeta * 2.0 * PI)).ceil() as usize; // e^{−ζωt} < 1e-5 by the end
    let mut peak: f64 = 0.0;
    let steps = periods * 100;
    for s in 0..steps {
        let (t0, t1) = (s as f64 * dt, (s + 1) as f64 * dt);
        integ
            .step(&sys, dt, &mut u, &mut v, &mut a, &load(t0), &load(t1))
            .unwrap();
        if s >= steps - 200 {
            peak = peak.max(u[top].abs());
        }
    }
    let sdof = ag / (2.0 * zeta * omega * omega);
    let err = (peak - sdof) / sdof;
    eprintln!("pier at resonance ({:.3} Hz): steady amplitude {peak:.5e} m vs a_g/(2ζω²) {sdof:.5e} m, error {:.3} %", omega / (2.0 * PI), 100.0 * err);
    assert!(err.abs() < 0.02);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn the_track_is_continuous_over_the_joints_and_ties_adjacent_spans_laterally() {
    // alverca with its spans on bearings on the ground (no piers), so that only the track can tie
    // them: a lateral wheel force at midspan of span 1 moves span 2 with the track, not without it
    let mut with_track = definition("alverca");
    for s in &mut with_track.supports {
        s.pier = None;
        s.cap_mass = 0.0;
    }
    let mut without = with_track.clone();
    without.track = None;
    let mut load = WheelsetLoad {
        x: 10.5,
        ..Default::default()
    };
    load.rails[0].fy = 50e3;
    load.rails[1].fy = 50e3;
    let mut ratio = Vec::new();
    for def in [&with_track, &without] {
        let b = FeBridge::new(def, 1, SolveOptions::default()).unwrap();
        let u = b
            .static_displacements(&[load], GroundAcceleration::default(), &[])
            .unwrap();
        let loaded = b.node_values(&u, b.nearest_node([10.5, 0.0, 0.0]))[1];
        let next = b.node_values(&u, b.nearest_node([21.9, 0.0, 0.0]))[1];
        eprintln!(
            "track {}: deck uy at the load {loaded:.4e} m, at the start of span 2 {next:.4e} m",
            def.track.is_some()
        );
        ratio.push(next / loaded);
    }
    assert_eq!(ratio[1], 0.0, "without track the spans are independent");
    assert!(
        ratio[0] > 1e-3,
        "the track ties span 2 to span 1: ratio {}",
        ratio[0]
    );
}
