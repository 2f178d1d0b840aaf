//! The whole train on its track: cars, contact, irregularities, loads, safety outputs, and the step
//! driver with the coupling interface's step semantics (inputs given for the end of a step,
//! interpolated linearly from the values held for its start; sub-steps of at most `max_step`).
//!
//! Wheelset k (1-based, front first) runs at `x_k(t) = x_start + V·t − d_k`, d_k its distance behind
//! wheelset 1. The rail under each wheel is displaced by the structure (inputs, `RailMotion`) plus the
//! track irregularity at x_k (seed paper Eq. 5's r̄); the wheel sees the irregularity's velocity
//! `V·dr/dx` on top of the structure's material velocity. Cars are not coupled to each other.

use super::aero::CarAero;
use super::car::{CarCounters, CarLoads, CarStepError, FullCarSnapshot, FullCarState, FullCarSystem, NewtonSettings, GRAVITY};
use super::contact_law::{ContactLaw, RailInput, WheelsetState};
use super::definition::{Car, MovingForceDef, SprungMassDef, TrainDefinition};
use super::integrator::{Hht, IntegratorError};
use crate::interface::{GroundAcceleration, RailLoad, RailMotion};
use crate::safety::{self, RunningMaxima};
use crate::track::Irregularity;
use std::sync::Arc;

mod lanes;
mod substep;
pub use substep::{EVENT_IMPACT_CHANGE, EVENT_IMPACT_LOAD, EVENT_LOAD_CHANGE, EVENT_MIN_STEP};

/// One car's sub-step inputs: its rails, its loads, and the axle motion of a sprung-mass car.
type CarInputs = ([[RailInput; 2]; 4], CarLoads, (f64, f64));

/// Settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainSettings {
    /// Running speed V, m/s.
    pub speed: f64,
    /// Position of wheelset 1 at t = 0, m.
    pub x_start: f64,
    /// Largest internal time step, m... s. Default 1 ms (resolves the 50–100 Hz wheelset modes).
    pub max_step: f64,
    /// HHT-α parameter in [−1/3, 0]. Default −0.05: light numerical damping of the stiff contact
    /// modes without visible damping below 20 Hz at 1 ms.
    pub hht_alpha: f64,
    /// Newton settings.
    pub newton: NewtonSettings,
    /// Distance over which the track irregularity grows from zero at the start, m. Default 20 m
    /// (less than a car length; 0 = full irregularity from t = 0, with the static equilibrium solved
    /// on the irregular rails).
    pub irregularity_ramp: f64,
    /// Threads the cars are stepped on: 1 (default) steps them one after the other on the caller's
    /// thread, 0 uses one thread per core, n > 1 at most n threads. The results do not depend on it.
    /// A sweep that runs one process per core should keep 1.
    pub threads: usize,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            speed: 350.0 / 3.6,
            x_start: 0.0,
            max_step: 1e-3,
            hht_alpha: -0.05,
            newton: NewtonSettings::default(),
            irregularity_ramp: 20.0,
            threads: 1,
        }
    }
}

/// A train model error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrainError {
    /// A setting is out of range.
    #[error("setting `{name}`: {problem}")]
    Setting {
        /// The setting.
        name: &'static str,
        /// What was expected and found.
        problem: String,
    },
    /// A step failed on a wheelset.
    #[error("wheelset {wheelset} (car {car}) at t = {time:.6} s: {message}")]
    Step {
        /// Global 1-based wheelset number (0 when no single wheelset is to blame).
        wheelset: usize,
        /// 1-based car number.
        car: usize,
        /// Time at the end of the failed sub-step, s.
        time: f64,
        /// Why.
        message: String,
    },
    /// Input vectors of the wrong length.
    #[error("expected {expected} {what}, found {found}")]
    Inputs {
        /// What.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// A saved state that does not fit this model (or holds a non-finite value).
    #[error("train state: {0}")]
    State(String),
}

impl From<IntegratorError> for TrainError {
    fn from(e: IntegratorError) -> Self {
        TrainError::Setting {
            name: "time_step",
            problem: e.to_string(),
        }
    }
}

/// Inputs of the train at one instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainInputs {
    /// Rail motion under every wheelset, `[left, right]`, from the structure.
    pub rails: Vec<[RailMotion; 2]>,
    /// Ground acceleration.
    pub ground: GroundAcceleration,
    /// Crosswind speed per car, m/s (positive towards +y).
    pub wind: Vec<f64>,
}

impl TrainInputs {
    /// All zero for `wheelsets` wheelsets and `cars` cars.
    pub fn zeros(wheelsets: usize, cars: usize) -> Self {
        Self {
            rails: vec![[RailMotion::default(); 2]; wheelsets],
            ground: GroundAcceleration::default(),
            wind: vec![0.0; cars],
        }
    }

    fn lerp(&self, other: &Self, s: f64) -> Self {
        let l = |a: f64, b: f64| a + s * (b - a);
        let lm = |a: &RailMotion, b: &RailMotion| RailMotion {
            uy: l(a.uy, b.uy),
            uz: l(a.uz, b.uz),
            rx: l(a.rx, b.rx),
            vy: l(a.vy, b.vy),
            vz: l(a.vz, b.vz),
            wx: l(a.wx, b.wx),
        };
        Self {
            rails: self
                .rails
                .iter()
                .zip(&other.rails)
                .map(|(a, b)| [lm(&a[0], &b[0]), lm(&a[1], &b[1])])
                .collect(),
            ground: GroundAcceleration {
                ay: l(self.ground.ay, other.ground.ay),
                az: l(self.ground.az, other.ground.az),
            },
            wind: self.wind.iter().zip(&other.wind).map(|(a, b)| l(*a, *b)).collect(),
        }
    }
}

/// Outputs of one wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetOutput {
    /// Position of the contact points, m.
    pub x: f64,
    /// Loads on the rails `[left, right]`, reduced to the rail reference points.
    pub rails: [RailLoad; 2],
    /// Vertical contact forces Q, N (pressing > 0).
    pub q: [f64; 2],
    /// Lateral contact forces Y on the rails, N (to the left > 0).
    pub y: [f64; 2],
    /// Nadal factors, 1.
    pub nadal: [f64; 2],
    /// Prud'homme factor, 1.
    pub prudhomme: f64,
    /// Wheel-to-rail lateral displacement (wheelset minus rail, incl. irregularity), m.
    pub dy: [f64; 2],
    /// Wheel-to-rail vertical displacement at the nominal contact point, m (static: minus the Hertz
    /// approach; > 0 means the wheel is lifted).
    pub dz: [f64; 2],
    /// Pose of the wheelset: lateral (m), vertical (m), roll (rad), yaw (rad).
    pub pose: [f64; 4],
    /// A flange point of the wheel carries load (the contact law's flag).
    pub flange: [bool; 2],
    /// Largest Q over the internal sub-steps of the last step, N (the landing impact's peak, which a
    /// step-end value misses).
    pub q_peak: [f64; 2],
}

/// Sprung mass on one axle.
#[derive(Debug, Clone, PartialEq)]
struct SprungSystem {
    data: SprungMassDef,
    z: f64,
    v: f64,
    a: f64,
    g: f64,
    axle: (f64, f64),
    /// `(z, v, a, g, axle)` before the last step (for undoing a sub-step; not state).
    undo: Option<(f64, f64, f64, f64, (f64, f64))>,
}

#[derive(Debug, Clone)]
enum CarSystem {
    Full(Box<FullCarSystem>),
    Sprung(SprungSystem),
    Force(MovingForceDef),
}

/// The train model.
#[derive(Debug, Clone)]
pub struct TrainModel {
    def: TrainDefinition,
    settings: TrainSettings,
    law: Arc<dyn ContactLaw>,
    irregularity: Option<Arc<Irregularity>>,
    cars: Vec<CarSystem>,
    /// For every wheelset: (car index, wheelset index in the car).
    wheelset_car: Vec<(usize, usize)>,
    /// Distance behind wheelset 1, m.
    behind: Vec<f64>,
    /// Static wheel load per car, N.
    q0: Vec<f64>,
    /// Bogies: (car, [global wheelset indices]).
    bogies: Vec<(usize, [usize; 2])>,
    time: f64,
    inputs: TrainInputs,
    outputs: Vec<WheelsetOutput>,
    unloading: Vec<f64>,
    maxima: RunningMaxima,
    /// The first derailment of the run (part of the state).
    derailment: crate::safety::derailment::DerailmentWatch,
    /// The threads besides the caller's that step cars ([`TrainSettings::threads`]; none: serial).
    lanes: Option<lanes::Lanes>,
}

impl TrainModel {
    /// Build a train at rest on the nominal geometry; call [`Self::initialize`] to find the static
    /// equilibrium. `aero` gives the crosswind data per car (None: no wind load on that car).
    pub fn new(
        def: TrainDefinition,
        settings: TrainSettings,
        law: Arc<dyn ContactLaw>,
        irregularity: Option<Arc<Irregularity>>,
        aero: Vec<Option<CarAero>>,
    ) -> Result<Self, TrainError> {
        if !(settings.speed.is_finite() && settings.speed >= 0.0) {
            return Err(TrainError::Setting {
                name: "speed",
                problem: format!("expected a speed ≥ 0 m/s, found {}", settings.speed),
            });
        }
        if !settings.x_start.is_finite() {
            return Err(TrainError::Setting {
                name: "x_start",
                problem: format!("expected a finite position, found {}", settings.x_start),
            });
        }
        Hht::new(settings.hht_alpha, settings.max_step)?;
        let threads = match settings.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        };
        let lanes = match threads {
            1 => None,
            n => Some(lanes::Lanes::new(n - 1).map_err(|problem| TrainError::Setting { name: "threads", problem })?),
        };
        let mut cars = Vec::new();
        let mut wheelset_car = Vec::new();
        let mut q0 = Vec::new();
        let mut bogies = Vec::new();
        for (c, car) in def.cars.iter().enumerate() {
            let first = wheelset_car.len();
            for w in 0..car.wheelsets() {
                wheelset_car.push((c, w));
            }
            match car {
                Car::Full(f) => {
                    if (f.wheelset.r0 - law.nominal_radius()).abs() > 1e-9
                        || (f.wheelset.contact_half_distance - law.contact_half_distance()).abs() > 1e-9
                    {
                        return Err(TrainError::Setting {
                            name: "train.file",
                            problem: format!(
                                "car {} has R0 = {} m and e = {} m but the contact law was built for R0 = {} m, e = {} m",
                                c + 1,
                                f.wheelset.r0,
                                f.wheelset.contact_half_distance,
                                law.nominal_radius(),
                                law.contact_half_distance()
                            ),
                        });
                    }
                    let aero_c = aero.get(c).cloned().flatten();
                    cars.push(CarSystem::Full(Box::new(FullCarSystem::new(f, settings.speed, aero_c))));
                    q0.push(f.total_mass() * GRAVITY / 8.0);
                    bogies.push((c, [first, first + 1]));
                    bogies.push((c, [first + 2, first + 3]));
                }
                Car::SprungMass { data, .. } => {
                    cars.push(CarSystem::Sprung(SprungSystem {
                        data: data.clone(),
                        z: 0.0,
                        v: 0.0,
                        a: 0.0,
                        g: 0.0,
                        axle: (0.0, 0.0),
                        undo: None,
                    }));
                    q0.push((data.mass + data.unsprung_mass) * GRAVITY / 2.0);
                }
                Car::MovingForce { data, .. } => {
                    cars.push(CarSystem::Force(data.clone()));
                    q0.push(data.axle_load / 2.0);
                }
            }
        }
        let behind = def.wheelset_positions_behind_front();
        let n = wheelset_car.len();
        let nc = def.cars.len();
        let nb = bogies.len();
        Ok(Self {
            def,
            settings,
            law,
            irregularity,
            cars,
            wheelset_car,
            behind,
            q0,
            bogies,
            time: 0.0,
            inputs: TrainInputs::zeros(n, nc),
            outputs: vec![WheelsetOutput::default(); n],
            unloading: vec![0.0; nb],
            maxima: RunningMaxima::default(),
            derailment: Default::default(),
            lanes,
        })
    }

    /// Number of wheelsets K.
    pub fn wheelset_count(&self) -> usize {
        self.wheelset_car.len()
    }
    /// Number of cars.
    pub fn car_count(&self) -> usize {
        self.cars.len()
    }
    /// Number of bogies (full cars only).
    pub fn bogie_count(&self) -> usize {
        self.bogies.len()
    }
    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The settings.
    pub fn settings(&self) -> &TrainSettings {
        &self.settings
    }
    /// The definition.
    pub fn definition(&self) -> &TrainDefinition {
        &self.def
    }
    /// Static wheel load Q0 of car `c` (0-based), N.
    pub fn q0(&self, c: usize) -> f64 {
        self.q0[c]
    }
    /// Outputs of every wheelset at the current time.
    pub fn wheelsets(&self) -> &[WheelsetOutput] {
        &self.outputs
    }
    /// Unloading factor of every bogie at the current time.
    pub fn unloading(&self) -> &[f64] {
        &self.unloading
    }
    /// Running maxima since t = 0.
    pub fn maxima(&self) -> RunningMaxima {
        self.maxima
    }
    /// The inputs held for the current time.
    pub fn inputs(&self) -> &TrainInputs {
        &self.inputs
    }
    /// The full-car system of car `c`, if it is a full car (for diagnostics and tests).
    pub fn full_car(&self, c: usize) -> Option<&FullCarSystem> {
        match &self.cars[c] {
            CarSystem::Full(f) => Some(f),
            _ => None,
        }
    }
    /// Mutable access to a full car's state (tests: initial perturbations).
    pub fn full_car_mut(&mut self, c: usize) -> Option<&mut FullCarSystem> {
        match &mut self.cars[c] {
            CarSystem::Full(f) => Some(f),
            _ => None,
        }
    }

    /// Longitudinal position of wheelset k (0-based) at time t, m.
    pub fn wheelset_x(&self, k: usize, t: f64) -> f64 {
        self.settings.x_start + self.settings.speed * t - self.behind[k]
    }

    fn check_inputs(&self, inputs: &TrainInputs) -> Result<(), TrainError> {
        if inputs.rails.len() != self.wheelset_count() {
            return Err(TrainError::Inputs {
                what: "wheelset rail motions",
                expected: self.wheelset_count(),
                found: inputs.rails.len(),
            });
        }
        if inputs.wind.len() != self.car_count() {
            return Err(TrainError::Inputs {
                what: "car wind speeds",
                expected: self.car_count(),
                found: inputs.wind.len(),
            });
        }
        Ok(())
    }

    fn rail_inputs(&self, k: usize, t: f64, inputs: &TrainInputs) -> [RailInput; 2] {
        let x = self.wheelset_x(k, t);
        let mut irr = self
            .irregularity
            .as_ref()
            .map(|i| i.rails(x, self.settings.speed))
            .unwrap_or_default();
        // Run-in: the irregularity grows linearly over the first `irregularity_ramp` metres travelled,
        // so the run starts from the exact static equilibrium on the nominal rails (an equilibrium on
        // irregular S1002/UIC60 track may sit on a contact-point jump and not exist).
        let ramp = self.settings.irregularity_ramp;
        if ramp > 0.0 {
            let travelled = self.settings.speed * t;
            let (f, df) = if travelled < ramp { (travelled / ramp, self.settings.speed / ramp) } else { (1.0, 0.0) };
            for s in 0..2 {
                irr.vy[s] = f * irr.vy[s] + df * irr.dy[s];
                irr.vz[s] = f * irr.vz[s] + df * irr.dz[s];
                irr.dy[s] *= f;
                irr.dz[s] *= f;
            }
        }
        let mut out = [RailInput::default(); 2];
        for s in 0..2 {
            let m = &inputs.rails[k][s];
            out[s] = RailInput {
                dy: m.uy + irr.dy[s],
                dz: m.uz + irr.dz[s],
                droll: m.rx,
                vy: m.vy + irr.vy[s],
                vz: m.vz + irr.vz[s],
                wroll: m.wx,
            };
        }
        out
    }

    fn car_rails(&self, c: usize, t: f64, inputs: &TrainInputs) -> [[RailInput; 2]; 4] {
        let mut r = [[RailInput::default(); 2]; 4];
        let mut i = 0;
        for (k, &(car, _)) in self.wheelset_car.iter().enumerate() {
            if car == c && i < 4 {
                r[i] = self.rail_inputs(k, t, inputs);
                i += 1;
            }
        }
        r
    }

    fn car_loads(&self, c: usize, inputs: &TrainInputs) -> CarLoads {
        let wind = match &self.cars[c] {
            CarSystem::Full(f) => f
                .aero
                .as_ref()
                .map(|a| a.load(self.settings.speed, inputs.wind[c]))
                .unwrap_or_default(),
            _ => Default::default(),
        };
        CarLoads {
            ground: inputs.ground,
            wind,
        }
    }

    fn first_wheelset(&self, c: usize) -> usize {
        self.wheelset_car.iter().position(|&(car, _)| car == c).unwrap_or(0)
    }

    fn car_error(&self, c: usize, t: f64, e: CarStepError) -> TrainError {
        let first = self.first_wheelset(c);
        let (wheelset, message) = match &e {
            CarStepError::Contact { wheelset, message } => (first + wheelset + 1, format!("contact failed: {message}")),
            CarStepError::NotConverged { wheelset, .. } if *wheelset < 4 => (first + wheelset + 1, e.to_string()),
            _ => (0, e.to_string()),
        };
        TrainError::Step {
            wheelset,
            car: c + 1,
            time: t,
            message,
        }
    }

    /// Set the inputs at t = 0 and find the static equilibrium of every car on its rails.
    pub fn initialize(&mut self, inputs: TrainInputs) -> Result<(), TrainError> {
        self.check_inputs(&inputs)?;
        self.time = 0.0;
        self.inputs = inputs;
        let law = self.law.clone();
        for c in 0..self.cars.len() {
            // The equilibrium is for the rail positions at the start: their velocities (structure and
            // irregularity) act from the first step on, not as steady creep in a static solution.
            let mut rails = self.car_rails(c, 0.0, &self.inputs);
            for r in rails.iter_mut().flatten() {
                r.vy = 0.0;
                r.vz = 0.0;
                r.wroll = 0.0;
            }
            let loads = self.car_loads(c, &self.inputs);
            let first = self.first_wheelset(c);
            let axle = self.sprung_axle(first, 0.0, &self.inputs);
            match &mut self.cars[c] {
                CarSystem::Full(f) => {
                    if let Err(e) = f.static_equilibrium(law.as_ref(), &rails, &loads) {
                        return Err(self.car_error(c, 0.0, e));
                    }
                }
                CarSystem::Sprung(s) => {
                    let d = &s.data;
                    s.z = axle.0 - d.mass * (GRAVITY + loads.ground.az) / d.stiffness;
                    s.v = axle.1;
                    s.a = 0.0;
                    s.g = 0.0;
                    s.axle = axle;
                }
                CarSystem::Force(_) => {}
            }
        }
        self.maxima = RunningMaxima::default();
        self.derailment.first = None;
        let inp = self.inputs.clone();
        self.update_outputs(0.0, &inp);
        Ok(())
    }

    /// Axle of a sprung mass: mean vertical rail position and velocity under wheelset k.
    fn sprung_axle(&self, k: usize, t: f64, inputs: &TrainInputs) -> (f64, f64) {
        let r = self.rail_inputs(k, t, inputs);
        (0.5 * (r[0].dz + r[1].dz), 0.5 * (r[0].vz + r[1].vz))
    }

    /// Advance by `h` (s) to the inputs `end` given for t + h.
    pub fn step(&mut self, h: f64, end: TrainInputs) -> Result<(), TrainError> {
        self.check_inputs(&end)?;
        if !(h.is_finite() && h > 0.0) {
            return Err(TrainError::Setting {
                name: "communicationStepSize",
                problem: format!("expected a positive step, found {h} s"),
            });
        }
        let n = ((h / self.settings.max_step) - 1e-9).ceil().max(1.0) as usize;
        let dt = h / n as f64;
        let hht = Hht::new(self.settings.hht_alpha, dt)?;
        let backup = self.snapshot();
        let start = self.inputs.clone();
        let t0 = self.time;
        for car in &mut self.cars {
            if let CarSystem::Full(f) = car {
                f.forget_attempts_until(t0);
            }
        }
        let mut peaks = vec![[0.0f64; 2]; self.wheelset_count()];
        // The wheels' contact at the start of the next piece, when the last piece's check found it.
        let mut contacts = None;
        for i in 1..=n {
            let span = substep::Span { t0, h, start: &start, end: &end, from: (i - 1) as f64 / n as f64, to: i as f64 / n as f64 };
            match self.resolved_substep(&hht, &span, contacts.take(), &mut peaks) {
                Ok(c) => contacts = c,
                Err(e) => {
                    // Leave the model as it was at t0: a failed step has no effect.
                    self.restore_snapshot(&backup);
                    return Err(e);
                }
            }
        }
        self.publish_peaks(&peaks);
        self.time = t0 + h;
        self.inputs = end;
        Ok(())
    }

    /// One sub-step of every car to the inputs `inp` at time `t`. The cars are independent given their
    /// rails and loads: with a thread pool ([`TrainSettings::threads`]) they are stepped in parallel,
    /// each car on one thread exactly as it is stepped serially, so the results are bit-identical to a
    /// serial run. A failure is reported for the first failing car in train order.
    fn substep(&mut self, hht: &Hht, t: f64, inp: &TrainInputs) -> Result<(), TrainError> {
        let jobs: Vec<CarInputs> = (0..self.cars.len())
            .map(|c| (self.car_rails(c, t, inp), self.car_loads(c, inp), self.sprung_axle(self.first_wheelset(c), t, inp)))
            .collect();
        let law = self.law.as_ref();
        let newton = self.settings.newton;
        let run = |(car, (rails, loads, axle)): (&mut CarSystem, &CarInputs)| match car {
            CarSystem::Full(f) => f.step(hht, &newton, law, rails, loads, t),
            CarSystem::Sprung(s) => {
                sprung_step(s, hht, *axle, loads.ground.az);
                Ok(())
            }
            CarSystem::Force(_) => Ok(()),
        };
        let full = self.cars.iter().filter(|c| matches!(c, CarSystem::Full(_))).count();
        let results: Vec<Result<(), CarStepError>> = match self.lanes.clone() {
            Some(lanes) if full > 1 => self.substep_on_lanes(&lanes, hht, t, &jobs)?,
            _ => self.cars.iter_mut().zip(jobs.iter()).map(run).collect(),
        };
        for (c, r) in results.into_iter().enumerate() {
            if let Err(e) = r {
                return Err(self.car_error(c, t, e));
            }
        }
        Ok(())
    }

    /// [`Self::substep`] with the full cars shared out between this thread and the lanes (one queue,
    /// taken from the back: the rear cars first) and the other cars stepped here.
    fn substep_on_lanes(&mut self, lanes: &lanes::Lanes, hht: &Hht, t: f64, jobs: &[CarInputs]) -> Result<Vec<Result<(), CarStepError>>, TrainError> {
        let shared = lanes::Shared { hht: *hht, newton: self.settings.newton, law: Arc::clone(&self.law), time: t };
        let mut queue: Vec<lanes::QueuedCar> = Vec::new();
        let mut results: Vec<Result<(), CarStepError>> = Vec::with_capacity(self.cars.len());
        for (c, (car, (rails, loads, axle))) in self.cars.iter_mut().zip(jobs).enumerate() {
            results.push(Ok(()));
            match car {
                CarSystem::Full(_) => {
                    let placeholder = CarSystem::Force(MovingForceDef { axle_load: 0.0, axles: 1, axle_spacing: 0.0 });
                    if let CarSystem::Full(f) = std::mem::replace(car, placeholder) {
                        queue.push((c, f, *rails, *loads));
                    }
                }
                CarSystem::Sprung(s) => sprung_step(s, hht, *axle, loads.ground.az),
                CarSystem::Force(_) => {}
            }
        }
        let done = lanes.run(queue, &shared).map_err(|problem| TrainError::Setting { name: "threads", problem })?;
        for (c, car, r) in done {
            self.cars[c] = CarSystem::Full(car);
            results[c] = r;
        }
        Ok(results)
    }

    /// Turn on or off the reuse of earlier attempts of a step from the same start by the full cars
    /// ([`FullCarSystem::set_step_reuse`]; on by default): a step repeated from the same state with the
    /// same inputs is answered with the earlier end, one with other inputs starts its Newton iterations
    /// where the nearest earlier attempt ended. Either way the result meets the same convergence test.
    pub fn set_step_reuse(&mut self, on: bool) {
        for car in &mut self.cars {
            if let CarSystem::Full(f) = car {
                f.set_step_reuse(on);
            }
        }
    }

    /// Work counters summed over the full cars (diagnostics).
    pub fn counters(&self) -> CarCounters {
        self.cars.iter().fold(CarCounters::default(), |s, c| match c {
            CarSystem::Full(f) => CarCounters {
                steps: s.steps + f.counters.steps,
                iterations: s.iterations + f.counters.iterations,
                refreshes: s.refreshes + f.counters.refreshes,
                evaluations: s.evaluations + f.counters.evaluations,
                repeats: s.repeats + f.counters.repeats,
                warm_starts: s.warm_starts + f.counters.warm_starts,
                warm_iterations: s.warm_iterations + f.counters.warm_iterations,
                warm_failures: s.warm_failures + f.counters.warm_failures,
            },
            _ => s,
        })
    }

    fn update_outputs(&mut self, t: f64, inputs: &TrainInputs) {
        for k in 0..self.wheelset_count() {
            let (c, w) = self.wheelset_car[k];
            let x = self.wheelset_x(k, t);
            let q0 = self.q0[c];
            let mut o = WheelsetOutput {
                x,
                ..Default::default()
            };
            match &self.cars[c] {
                CarSystem::Full(f) => {
                    let res = &f.contact[w];
                    let st: WheelsetState = f.wheelset_state(&f.q, &f.v, w);
                    let rails = self.rail_inputs(k, t, inputs);
                    let e = f.def.wheelset.contact_half_distance;
                    for s in 0..2 {
                        let sign = if s == 0 { 1.0 } else { -1.0 };
                        o.rails[s] = res.wheels[s].rail_load;
                        o.q[s] = res.wheels[s].q;
                        o.y[s] = res.wheels[s].y;
                        o.nadal[s] = safety::nadal(o.y[s], o.q[s], sign);
                        o.dy[s] = st.y - rails[s].dy;
                        o.dz[s] = st.z + sign * e * st.roll - rails[s].dz;
                        o.flange[s] = res.wheels[s].flange_contact;
                        o.q_peak[s] = o.q[s];
                    }
                    o.pose = [st.y, st.z, st.roll, st.yaw];
                    o.prudhomme = safety::prudhomme(o.y[0], o.y[1], q0);
                }
                CarSystem::Sprung(s) => {
                    let d = &s.data;
                    // Rail reaction on the axle: spring, damper and the axle's own weight.
                    let n = d.stiffness * (s.axle.0 - s.z) + d.damping * (s.axle.1 - s.v)
                        + d.unsprung_mass * (GRAVITY + inputs.ground.az);
                    for side in 0..2 {
                        o.q[side] = 0.5 * n;
                        o.q_peak[side] = o.q[side];
                        o.rails[side].fz = -0.5 * n;
                    }
                    o.prudhomme = 0.0;
                }
                CarSystem::Force(f) => {
                    for side in 0..2 {
                        o.q[side] = 0.5 * f.axle_load;
                        o.q_peak[side] = o.q[side];
                        o.rails[side].fz = -0.5 * f.axle_load;
                    }
                }
            }
            self.outputs[k] = o;
        }
        for (b, (c, ws)) in self.bogies.iter().enumerate() {
            let q0 = self.q0[*c];
            self.unloading[b] = safety::unloading(self.outputs[ws[0]].q, self.outputs[ws[1]].q, q0);
        }
        let nadal: Vec<f64> = self.outputs.iter().flat_map(|o| o.nadal).collect();
        let pr: Vec<f64> = self.outputs.iter().map(|o| o.prudhomme).collect();
        let un = self.unloading.clone();
        self.maxima.update(&nadal, &pr, &un);
        if self.bogies.is_empty() {
            self.maxima.unloading = self.maxima.unloading.max(0.0);
        }
    }

    /// Everything that evolves.
    pub fn save_state(&self) -> TrainState {
        let cars = self
            .cars
            .iter()
            .map(|car| match car {
                CarSystem::Full(f) => CarState::Full(f.save_state()),
                CarSystem::Sprung(s) => CarState::Sprung { z: s.z, v: s.v, a: s.a, g: s.g, axle: s.axle },
                CarSystem::Force(_) => CarState::Force,
            })
            .collect();
        TrainState { time: self.time, inputs: self.inputs.clone(), cars, maxima: self.maxima.to_array(), derailment: self.derailment.first.map(|d| d.to_values()), q_peak: self.saved_peaks() }
    }

    /// Restore a state saved by [`Self::save_state`] of a model built with the same definition. A state
    /// of another shape (cars, kinds, lengths) or with a non-finite value is refused, naming the value,
    /// and leaves the model as it was.
    pub fn restore_state(&mut self, d: &TrainState) -> Result<(), TrainError> {
        let bad = |what: String| TrainError::State(what);
        let finite = |name: &str, xs: &[f64]| match xs.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(bad(format!("{name}[{i}]: expected a finite value, found {}", xs[i]))),
            None => Ok(()),
        };
        finite("time", &[d.time])?;
        finite("maxima", &d.maxima)?;
        let (derailment, peaks) = self.checked_extras(d)?;
        if d.inputs.rails.len() != self.inputs.rails.len() || d.inputs.wind.len() != self.inputs.wind.len() {
            return Err(bad(format!(
                "expected inputs of {} wheelsets and {} cars, found {} and {}",
                self.inputs.rails.len(),
                self.inputs.wind.len(),
                d.inputs.rails.len(),
                d.inputs.wind.len()
            )));
        }
        let rails: Vec<f64> = d.inputs.rails.iter().flatten().flat_map(|m| [m.uy, m.uz, m.rx, m.vy, m.vz, m.wx]).collect();
        finite("inputs.rails", &rails)?;
        finite("inputs.ground", &[d.inputs.ground.ay, d.inputs.ground.az])?;
        finite("inputs.wind", &d.inputs.wind)?;
        if d.cars.len() != self.cars.len() {
            return Err(bad(format!("expected {} cars, found {}", self.cars.len(), d.cars.len())));
        }
        for (c, (car, saved)) in self.cars.iter().zip(&d.cars).enumerate() {
            match (car, saved) {
                (CarSystem::Full(_), CarState::Full(_)) | (CarSystem::Force(_), CarState::Force) => {}
                (CarSystem::Sprung(_), CarState::Sprung { z, v, a, g, axle }) => finite(&format!("car[{}] sprung", c + 1), &[*z, *v, *a, *g, axle.0, axle.1])?,
                _ => return Err(bad(format!("car {}: the saved kind does not match the model's", c + 1))),
            }
        }
        let backup = self.save_state();
        for (c, (car, saved)) in self.cars.iter_mut().zip(&d.cars).enumerate() {
            match (car, saved) {
                (CarSystem::Full(f), CarState::Full(s)) => {
                    if let Err(e) = f.restore_state(s) {
                        // Undo the cars restored so far.
                        self.restore_cars(&backup);
                        return Err(bad(format!("car {}: {e}", c + 1)));
                    }
                }
                (CarSystem::Sprung(s), CarState::Sprung { z, v, a, g, axle }) => {
                    (s.z, s.v, s.a, s.g, s.axle) = (*z, *v, *a, *g, *axle);
                }
                _ => {}
            }
        }
        self.time = d.time;
        self.inputs = d.inputs.clone();
        let maxima = RunningMaxima::from_array(d.maxima);
        // Contact results are a function of the restored state: recompute them.
        let t = self.time;
        let law = self.law.clone();
        for c in 0..self.cars.len() {
            let rails = self.car_rails(c, t, &self.inputs);
            if let CarSystem::Full(f) = &mut self.cars[c] {
                if let Err(e) = f.refresh_contact(law.as_ref(), &rails) {
                    return Err(self.car_error(c, t, e));
                }
            }
        }
        let inp = self.inputs.clone();
        self.update_outputs(t, &inp);
        self.maxima = maxima;
        self.derailment.first = derailment;
        self.publish_peaks(&peaks);
        Ok(())
    }

    /// An exact copy of everything that evolves together with what is derived from it (contact results,
    /// outputs), for a solver in the same process that repeats a step from the same state many times:
    /// [`Self::restore_snapshot`] puts it back without evaluating the contact again, and the model then
    /// is bit for bit what it was (a restore of [`Self::save_state`] gives the same values, recomputed).
    pub fn snapshot(&self) -> TrainSnapshot {
        let cars = self.car_snapshots();
        TrainSnapshot {
            time: self.time,
            inputs: self.inputs.clone(),
            cars,
            outputs: self.outputs.clone(),
            unloading: self.unloading.clone(),
            maxima: self.maxima,
            derailment: self.derailment,
        }
    }

    /// Put back a [`Self::snapshot`] this model took.
    pub fn restore_snapshot(&mut self, s: &TrainSnapshot) {
        for (car, saved) in self.cars.iter_mut().zip(&s.cars) {
            match (car, saved) {
                (CarSystem::Full(f), CarSnapshot::Full(st)) => f.restore_snapshot(st),
                (CarSystem::Sprung(sp), CarSnapshot::Sprung(st)) => sp.clone_from(st),
                _ => {}
            }
        }
        self.time = s.time;
        self.inputs.clone_from(&s.inputs);
        self.outputs.clone_from(&s.outputs);
        self.unloading.clone_from(&s.unloading);
        self.maxima = s.maxima;
        self.derailment = s.derailment;
    }

    /// Put the cars' states of `s` back (a state this model saved itself).
    fn restore_cars(&mut self, s: &TrainState) {
        for (car, saved) in self.cars.iter_mut().zip(&s.cars) {
            match (car, saved) {
                (CarSystem::Full(f), CarState::Full(st)) => f.restore_state(st).expect("own snapshot"),
                (CarSystem::Sprung(sp), CarState::Sprung { z, v, a, g, axle }) => (sp.z, sp.v, sp.a, sp.g, sp.axle) = (*z, *v, *a, *g, *axle),
                _ => {}
            }
        }
    }
}

/// Everything a [`TrainModel`] evolves (what [`TrainModel::save_state`] returns): serde-derived, so
/// that a new field is one line here and the FMU-state encoding follows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainState {
    /// Model time, s.
    pub time: f64,
    /// The inputs held for the current time.
    pub inputs: TrainInputs,
    /// One entry per car, in train order.
    pub cars: Vec<CarState>,
    /// Running maxima (Nadal, Prud'homme, unloading).
    pub maxima: [f64; 3],
    /// The first derailment of the run, as [`crate::safety::derailment::Derailment::to_values`].
    pub derailment: Option<[f64; 7]>,
    /// Largest wheel loads `[left, right]` of every wheelset over the last step's sub-steps, N.
    pub q_peak: Vec<[f64; 2]>,
}

/// An in-process copy of a [`TrainModel`] ([`TrainModel::snapshot`]).
#[derive(Debug, Clone)]
pub struct TrainSnapshot {
    time: f64,
    inputs: TrainInputs,
    cars: Vec<CarSnapshot>,
    outputs: Vec<WheelsetOutput>,
    unloading: Vec<f64>,
    maxima: RunningMaxima,
    derailment: crate::safety::derailment::DerailmentWatch,
}

#[derive(Debug, Clone)]
enum CarSnapshot {
    Full(Box<FullCarSnapshot>),
    Sprung(SprungSystem),
    Force,
}

/// The evolving state of one car of a [`TrainState`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum CarState {
    /// A full multibody car.
    Full(FullCarState),
    /// A sprung mass: position, velocity, acceleration, `g`, and the axle position and velocity.
    Sprung {
        /// Displacement, m.
        z: f64,
        /// Velocity, m/s.
        v: f64,
        /// Acceleration, m/s².
        a: f64,
        /// `k (z − za) + c (v − va) + M (g + az)`, N.
        g: f64,
        /// Axle position and velocity.
        axle: (f64, f64),
    },
    /// A moving force (no state).
    Force,
}

fn sprung_step(s: &mut SprungSystem, hht: &Hht, axle_end: (f64, f64), az: f64) {
    let d = &s.data;
    let alpha = hht.alpha;
    // g(z, v) = k(z − za) + c(v − va) + M(g + az); residual M a1 + (1+α) g1 − α g0 = 0, linear in z1.
    let g_of = |z: f64, v: f64| d.stiffness * (z - axle_end.0) + d.damping * (v - axle_end.1) + d.mass * (GRAVITY + az);
    let res = |z1: f64| {
        let (a1, v1) = hht.kinematics(s.z, s.v, s.a, z1);
        d.mass * a1 + (1.0 + alpha) * g_of(z1, v1) - alpha * s.g
    };
    s.undo = Some((s.z, s.v, s.a, s.g, s.axle));
    let r0 = res(s.z);
    let slope = d.mass * hht.a0() + (1.0 + alpha) * (d.stiffness + d.damping * hht.a1());
    let z1 = s.z - r0 / slope;
    let (a1, v1) = hht.kinematics(s.z, s.v, s.a, z1);
    s.g = g_of(z1, v1);
    s.z = z1;
    s.v = v1;
    s.a = a1;
    s.axle = axle_end;
}
