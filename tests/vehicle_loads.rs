//! Steady crosswind and steady lateral ground acceleration: after the transient, the rails carry
//! exactly the applied loads (closed-form equilibrium of the whole car about the track centre line
//! at rail level), with the conical contact law whose contact points sit at ±e on the rail tops.

use railbridge::vehicle::aero::{AeroTable, CarAero};
use railbridge::vehicle::definition::TrainDefinition;
use railbridge::vehicle::car::NewtonSettings;
use railbridge::vehicle::{ConicalContact, TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

/// The shipped train files of the source tree.
fn shipped_trains_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains")
}

/// The shipped aerodynamic tables of the source tree.
fn shipped_aero_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/aero")
}

const G: f64 = 9.80665;

/// Run 15 s (loads ramped over 2 s) and return the model and the rail-force sums ΣY, ΣQ, Σ(Q_L − Q_R)
/// averaged over the last 4 s (two periods of the car body's sway), and the largest violation of the
/// car's exact lateral momentum balance ΣY = F_wind − Σ m·(ay + ÿ) over the whole run.
fn run(wind: f64, ay: f64) -> (TrainModel, CarAero, (f64, f64, f64), f64, f64) {
    let def = TrainDefinition::from_file(&shipped_trains_dir().join("shinkansen.toml")).unwrap();
    let aero = CarAero {
        area: 10.0,
        height: 3.0,
        air_density: 1.225,
        table: AeroTable::from_file(&shipped_aero_dir().join("default.csv")).unwrap(),
    };
    let law = Arc::new(ConicalContact::typical(0.43, 0.75, 0.15));
    // Newmark (α = 0): the momentum balance then holds exactly at every step end.
    let settings = TrainSettings { speed: 300.0 / 3.6, hht_alpha: 0.0, ..Default::default() };
    let mut m = TrainModel::new(def, settings, law, None, vec![Some(aero.clone())]).unwrap();
    m.initialize(TrainInputs::zeros(4, 1)).unwrap();
    let mut avg = (0.0, 0.0, 0.0);
    let mut shift = 0.0;
    let mut count = 0.0;
    let mut balance = 0.0f64;
    for n in 1..=1500 {
        let s = (n as f64 / 200.0).min(1.0);
        let mut inp = TrainInputs::zeros(4, 1);
        inp.wind[0] = s * wind;
        inp.ground.ay = s * ay;
        m.step(0.01, inp.clone()).unwrap();
        let (sy, sq, dq) = sums(&m);
        let car = m.full_car(0).unwrap();
        let inertia: f64 = (0..7).map(|b| car.matrices.mass[6 * b] * (inp.ground.ay + car.a[6 * b + 1])).sum();
        let wind_y = aero.load(300.0 / 3.6, inp.wind[0]).fy;
        balance = balance.max((sy - wind_y + inertia).abs());
        if n > 1100 {
            avg = (avg.0 + sy, avg.1 + sq, avg.2 + dq);
            // Moment about the track centre line of the weights at the displaced centres of gravity,
            // plus the shift of the contact points with their wheelsets.
            let weights: f64 = (0..7).map(|b| car.matrices.mass[6 * b] * G * car.q[6 * b + 1]).sum();
            let contacts: f64 = m.wheelsets().iter().map(|o| o.pose[0] * (o.q[0] + o.q[1])).sum();
            shift += weights - contacts;
            count += 1.0;
        }
    }
    (m, aero, (avg.0 / count, avg.1 / count, avg.2 / count), balance, shift / count)
}

fn sums(m: &TrainModel) -> (f64, f64, f64) {
    let w = m.wheelsets();
    let sy: f64 = w.iter().map(|o| o.y[0] + o.y[1]).sum();
    let sq: f64 = w.iter().map(|o| o.q[0] + o.q[1]).sum();
    let dq: f64 = w.iter().map(|o| o.q[0] - o.q[1]).sum();
    (sy, sq, dq)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn steady_crosswind_equilibrium() {
    let u = 15.0;
    let (m, aero, (sy, sq, dq), balance, shift) = run(u, 0.0);
    let load = aero.load(300.0 / 3.6, u);
    let weight = (41750.0 + 2.0 * 3040.0 + 4.0 * 1780.0) * G;
    // Lateral: the rails take the side force; vertical: weight minus lift; roll about the track centre
    // at rail level: e·Σ(Q_L − Q_R) = −M_O + Σ m·g·y (weights at the displaced centres of gravity,
    // minus the contact points' shift with their wheelsets).
    eprintln!("crosswind {u} m/s: ΣY {sy:.1} N (side force {:.1}), ΣQ {sq:.1} N (W − lift {:.1}), e·ΣΔQ {:.1} N·m (−M_O {:.1} + weight shift {shift:.1})",
        load.fy, weight - load.fz, 0.75 * dq, -load.mx);
    eprintln!("lateral momentum balance violation {balance:.3e} N");
    assert!(balance < 1e-6 * weight, "{balance}");
    assert!((sy - load.fy).abs() < 0.01 * load.fy.abs());
    assert!((sq - (weight - load.fz)).abs() < 1e-3 * weight);
    assert!((0.75 * dq + load.mx - shift).abs() < 0.01 * load.mx.abs());
    assert!(shift > 0.05 * load.mx.abs(), "the car body leans to the lee side: {shift}");
    // The windward (right) wheels unload.
    assert!(m.unloading().iter().all(|&u| u > 0.05), "{:?}", m.unloading());
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn steady_lateral_ground_acceleration() {
    let ay = 0.5;
    let (_, _, (sy, _, dq), balance, shift) = run(0.0, ay);
    let masses = [(41750.0, 1.592), (3040.0, 0.578), (3040.0, 0.578), (1780.0, 0.43), (1780.0, 0.43), (1780.0, 0.43), (1780.0, 0.43)];
    let mtot: f64 = masses.iter().map(|(m, _)| m).sum();
    let moment: f64 = masses.iter().map(|(m, h)| m * h * ay).sum();
    // The balance holds to the Newton tolerance: an error e left in a body's displacement leaves
    // m·e/(β·h²) of its inertial force (Newmark β = 1/4, 1 ms sub-steps), 0.22 N for the whole car
    // at 1e-12 m; measured 4.0e-3 N. A wrong inertial load would break it by m·ay, 28 kN.
    let h = TrainSettings::default().max_step;
    let bound = NewtonSettings::default().tolerance * mtot / (0.25 * h * h);
    eprintln!("lateral momentum balance violation {balance:.3e} N (bound {bound:.3e} N)");
    assert!(balance < bound, "{balance}");
    // Inertial loads −m·ay at the centres of gravity; the rails take ΣY = −M·ay and
    // e·Σ(Q_L − Q_R) = −Σ m·h·ay + Σ m·g·y.
    eprintln!("ground ay {ay}: ΣY {sy:.1} N (−M·ay {:.1}), e·ΣΔQ {:.1} N·m (−Σmh·ay {:.1} + weight shift {shift:.1})", -mtot * ay, 0.75 * dq, -moment);
    assert!((sy + mtot * ay).abs() < 0.01 * mtot * ay);
    assert!((0.75 * dq + moment - shift).abs() < 0.01 * moment);
}
