//! A third structural model, added by implementing the one trait only: a rigid deck on a vertical
//! spring (one degree of freedom, Newmark average acceleration). It is checked against the closed
//! form of a suddenly applied load, and solved with the sprung-mass vehicle by the monolithic
//! reference (which probes it through the trait's default condensation), against the closed-form
//! response of the coupled two-mass system.

use railbridge::interface::{GroundAcceleration, RailMotion, Side, WheelsetLoad};
use railbridge::monolithic::{Monolithic, MonolithicOptions};
use railbridge::structure::{MidspanResponse, StructuralModel, StructureError, StructureState};
use railbridge::vehicle::{ConicalContact, TrainDefinition, TrainInputs, TrainModel, TrainSettings};
use std::sync::Arc;

/// A deck of mass `mass` on a vertical spring–damper; wheel loads on `[0, length]` push it, the
/// ground acceleration loads it with `−mass·az`. The rails move with the deck.
#[derive(Debug, Clone)]
struct SpringDeck {
    mass: f64,
    stiffness: f64,
    damping: f64,
    length: f64,
    time: f64,
    u: f64,
    v: f64,
    a: f64,
    loads: Vec<WheelsetLoad>,
    ground: GroundAcceleration,
}

impl SpringDeck {
    fn new(mass: f64, stiffness: f64, damping: f64, length: f64, n_wheelsets: usize) -> Self {
        let loads = vec![WheelsetLoad::default(); n_wheelsets];
        Self { mass, stiffness, damping, length, time: 0.0, u: 0.0, v: 0.0, a: 0.0, loads, ground: GroundAcceleration::default() }
    }

    fn force(&self, loads: &[WheelsetLoad], ground: GroundAcceleration) -> f64 {
        let on_deck = loads.iter().filter(|l| self.carries(l.x));
        on_deck.map(|l| l.rails[0].fz + l.rails[1].fz).sum::<f64>() - self.mass * ground.az
    }
}

impl StructuralModel for SpringDeck {
    fn n_wheelsets(&self) -> usize {
        self.loads.len()
    }

    fn set_current_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) {
        for (k, slot) in self.loads.iter_mut().enumerate() {
            *slot = loads.get(k).copied().unwrap_or_default();
        }
        self.ground = ground;
        self.a = (self.force(&self.loads, ground) - self.damping * self.v - self.stiffness * self.u) / self.mass;
    }

    fn step(&mut self, h: f64, loads_end: &[WheelsetLoad], ground_end: GroundAcceleration) -> Result<(), StructureError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StructureError::InvalidStep { h });
        }
        if loads_end.len() != self.loads.len() {
            return Err(StructureError::WheelsetCount { expected: self.loads.len(), got: loads_end.len() });
        }
        let f1 = self.force(loads_end, ground_end);
        let (m, c, k) = (self.mass, self.damping, self.stiffness);
        let (u0, v0, a0) = (self.u, self.v, self.a);
        let k_eff = k + 2.0 * c / h + 4.0 * m / (h * h);
        let u1 = (f1 + m * (4.0 * u0 / (h * h) + 4.0 * v0 / h + a0) + c * (2.0 * u0 / h + v0)) / k_eff;
        if !u1.is_finite() {
            return Err(StructureError::NonFiniteSolution { time: self.time + h });
        }
        self.v = 2.0 * (u1 - u0) / h - v0;
        self.a = 4.0 * (u1 - u0) / (h * h) - 4.0 * v0 / h - a0;
        self.u = u1;
        self.time += h;
        self.loads.copy_from_slice(loads_end);
        self.ground = ground_end;
        Ok(())
    }

    fn rail_motion(&self, k: usize, _side: Side) -> RailMotion {
        match self.loads.get(k) {
            Some(l) if self.carries(l.x) => RailMotion { uz: self.u, vz: self.v, ..Default::default() },
            _ => RailMotion::default(),
        }
    }

    fn carries(&self, x: f64) -> bool {
        (0.0..=self.length).contains(&x)
    }

    fn span_count(&self) -> usize {
        1
    }

    fn span_midspan(&self, j: usize) -> MidspanResponse {
        if j == 0 {
            MidspanResponse { uz: self.u, az: self.a, ..Default::default() }
        } else {
            MidspanResponse::default()
        }
    }

    fn frequencies(&self, n: usize) -> Result<Vec<f64>, StructureError> {
        let f = (self.stiffness / self.mass).sqrt() / (2.0 * std::f64::consts::PI);
        Ok([f].into_iter().take(n).collect())
    }

    fn save_state(&self) -> StructureState {
        StructureState {
            time: self.time,
            ground: self.ground,
            loads: self.loads.clone(),
            u: vec![self.u],
            v: vec![self.v],
            a: vec![self.a],
            ..Default::default()
        }
    }

    fn restore_state(&mut self, s: &StructureState) -> Result<(), StructureError> {
        s.check(self.loads.len(), 0, 1, false)?;
        self.time = s.time;
        self.ground = s.ground;
        self.loads.copy_from_slice(&s.loads);
        (self.u, self.v, self.a) = (s.u[0], s.v[0], s.a[0]);
        Ok(())
    }
}

#[test]
fn a_suddenly_applied_load_on_the_spring_deck_follows_the_damped_closed_form() {
    // u(t) = F/K·(1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²)·sin ω_d t)) from rest, behind the trait object
    let (m, k, zeta) = (20_000.0, 2.0e7, 0.05);
    let omega = (k / m as f64).sqrt();
    let c = 2.0 * zeta * omega * m;
    let mut deck: Box<dyn StructuralModel> = Box::new(SpringDeck::new(m, k, c, 30.0, 2));
    let mut load = WheelsetLoad { x: 12.0, ..Default::default() };
    load.rails[0].fz = -60e3;
    load.rails[1].fz = -40e3;
    let loads = [load, WheelsetLoad { x: -5.0, ..load }]; // the second one is off the deck
    deck.set_current_inputs(&loads, GroundAcceleration::default());
    let (h, f) = (1e-4, -100e3);
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let mut worst = 0.0f64;
    for s in 1..=10_000 {
        deck.step(h, &loads, GroundAcceleration::default()).unwrap();
        let t = s as f64 * h;
        let exact = f / k * (1.0 - (-zeta * omega * t).exp() * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
        worst = worst.max((deck.rail_motion(0, Side::Left).uz - exact).abs());
    }
    eprintln!("spring deck, sudden load: largest deviation {:.3e} of the static deflection", worst / (f / k).abs());
    assert!(worst < 1e-3 * (f / k).abs(), "largest deviation {worst} m of a static {} m", f / k);
    assert_eq!(deck.rail_motion(1, Side::Right), RailMotion::default(), "off the deck");
    // its state goes through the unit's flat envelope and back, and a bad one is refused by name
    let saved = deck.save_state();
    let back = StructureState::from_f64s(&saved.to_f64s()).unwrap();
    deck.restore_state(&back).unwrap();
    assert_eq!(deck.save_state(), saved);
    let mut bad = saved.clone();
    bad.a[0] = f64::NAN;
    assert!(deck.restore_state(&bad).unwrap_err().to_string().contains("a[0]"));
}

#[test]
fn the_monolithic_reference_solves_a_train_on_the_spring_deck_like_the_two_mass_closed_form() {
    // The sprung mass (m on kv, massless axle on the rail) starts in static equilibrium on rigid
    // rails and is put on the undamped spring deck (M, K) at rest: with z the deck and w the body
    // displacement, M·z'' + (K + kv)·z − kv·w = −m·g and m·w'' + kv·(w − z) = 0, from rest at 0.
    // Static solution z = w = −m·g/K; the rest is the sum of the two modes' cosines.
    let (m, kv, g) = (5750.0, 1.595e6, 9.80665);
    let (big_m, k) = (20_000.0, 2.0e7);
    let h = 5e-4;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/trains/sprung_mass.toml");
    let def = TrainDefinition::from_file(&path).unwrap();
    let settings = TrainSettings { speed: 1.0, x_start: 10.0, hht_alpha: 0.0, max_step: h, ..Default::default() };
    let law = Arc::new(ConicalContact::typical(0.43, 0.7465, 0.15));
    let mut train = TrainModel::new(def, settings, law, None, vec![None]).unwrap();
    train.initialize(TrainInputs::zeros(1, 1)).unwrap();
    let mut mono = Monolithic::new(train, SpringDeck::new(big_m, k, 0.0, 100.0, 1), MonolithicOptions::default()).unwrap();

    // closed form: ω² from M·m·ω⁴ − ((K + kv)·m + kv·M)·ω² + K·kv = 0, modes φ = [1, kv/(kv − ω²·m)]
    let (qa, qb, qc) = (big_m * m, (k + kv) * m + kv * big_m, k * kv);
    let disc = (qb * qb - 4.0 * qa * qc).sqrt();
    let zs = -m * g / k;
    let modes: Vec<(f64, f64)> = [(qb - disc) / (2.0 * qa), (qb + disc) / (2.0 * qa)]
        .into_iter()
        .map(|w2| {
            let r = kv / (kv - w2 * m);
            let modal_mass = big_m + m * r * r;
            // amplitude of the mode from x(0) = 0: q₀ = φᵀ·M·(0 − x_s)/m_i, read at the deck (φ_z = 1)
            let q0 = -(big_m * zs + m * r * zs) / modal_mass;
            (w2.sqrt(), q0)
        })
        .collect();
    let exact = |t: f64| zs + modes.iter().map(|&(w, q0)| q0 * (w * t).cos()).sum::<f64>();

    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for s in 1..=2000 {
        mono.step(h).unwrap();
        let z = mono.structure.rail_motion(0, Side::Left).uz;
        let ze = exact(s as f64 * h);
        worst = worst.max((z - ze).abs());
        peak = peak.max(ze.abs());
    }
    eprintln!("spring deck under the sprung mass, monolithic: largest deviation {:.3e} of the peak {peak:.4e} m", worst / peak);
    assert!(peak > 1.5 * zs.abs(), "the sudden load overshoots the static deflection: peak {peak}, static {zs}");
    assert!(worst < 5e-3 * peak, "deck deflection deviates by {worst} m from the closed form (peak {peak} m)");
}
