//! Threads that step cars beside the calling thread ([`TrainSettings::threads`] ≥ 2), kept from one
//! sub-step to the next.
//!
//! The calling thread steps its share of the cars itself, and each lane (a thread of its own, started
//! with the train) steps the rest: a sub-step wakes one sleeping thread per lane, not a pool whose
//! workers all have to wake while the caller sleeps. A lane blocks on its channel between batches, so
//! an idle train holds no core; the caller polls for a lane's answer for at most [`SPIN`] before it
//! blocks too. The cars travel to the lane and back by value (a boxed car is moved, not copied): safe
//! Rust, no shared mutable state; each car is stepped exactly as the serial loop steps it, so the
//! results do not depend on the number of threads.
//!
//! [`TrainSettings::threads`]: super::TrainSettings::threads

use super::super::car::{CarLoads, CarStepError, FullCarSystem, NewtonSettings};
use super::super::contact_law::{ContactLaw, RailInput};
use super::super::integrator::Hht;
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long the caller polls for a lane's answer before it blocks (a lane that finishes within it
/// answers without a wake-up).
const SPIN: Duration = Duration::from_micros(50);

/// One car's sub-step: its index in the train, the car, its rails and loads.
pub(super) type CarJob = (usize, Box<FullCarSystem>, [[RailInput; 2]; 4], CarLoads);

/// A lane's answer: each car back with its result.
type Done = Vec<(usize, Box<FullCarSystem>, Result<(), CarStepError>)>;

/// What a lane needs for a batch besides the cars.
#[derive(Clone)]
pub(super) struct Shared {
    pub hht: Hht,
    pub newton: NewtonSettings,
    pub law: Arc<dyn ContactLaw>,
    pub time: f64,
}

struct Lane {
    to: Option<Sender<(Vec<CarJob>, Shared)>>,
    from: Receiver<Done>,
    handle: Option<std::thread::JoinHandle<()>>,
}

/// The lanes of a train (shared by its clones; a clone stepping while another holds them steps
/// serially).
#[derive(Clone)]
pub(super) struct Lanes(Arc<Mutex<Vec<Lane>>>);

impl std::fmt::Debug for Lanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lanes({})", self.len())
    }
}

/// Poll `rx` for `spin`, then block; `None` when the other end is gone.
fn receive<T>(rx: &Receiver<T>, spin: Duration) -> Option<T> {
    let t0 = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(v) => return Some(v),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) if t0.elapsed() < spin => std::hint::spin_loop(),
            Err(TryRecvError::Empty) => return rx.recv().ok(),
        }
    }
}

/// Step the cars of a batch as the serial loop does.
pub(super) fn step_cars(cars: Vec<CarJob>, s: &Shared) -> Done {
    cars.into_iter()
        .map(|(c, mut car, rails, loads)| {
            let r = car.step(&s.hht, &s.newton, s.law.as_ref(), &rails, &loads, s.time);
            (c, car, r)
        })
        .collect()
}

impl Lanes {
    /// `n` lanes besides the caller; an error says what the system refused.
    pub fn new(n: usize) -> Result<Self, String> {
        let mut lanes = Vec::with_capacity(n);
        for k in 0..n {
            let (to, rx) = mpsc::channel::<(Vec<CarJob>, Shared)>();
            let (tx, from) = mpsc::channel::<Done>();
            let handle = std::thread::Builder::new()
                .name(format!("railbridge-cars-{}", k + 1))
                .spawn(move || {
                    while let Ok((cars, shared)) = rx.recv() {
                        if tx.send(step_cars(cars, &shared)).is_err() {
                            return;
                        }
                    }
                })
                .map_err(|e| format!("could not start a thread for the cars: {e}"))?;
            lanes.push(Lane { to: Some(to), from, handle: Some(handle) });
        }
        Ok(Self(Arc::new(Mutex::new(lanes))))
    }

    /// Step `batches[k + 1]` on lane `k` and `batches[0]` on this thread; every car comes back (in no
    /// particular order). `Err` hands the batches back untouched when another clone holds the lanes
    /// (the caller then steps them itself); a lane that stopped (a panic while stepping) is an
    /// `Ok(Err(..))`, its cars lost.
    pub fn run(&self, mut batches: Vec<Vec<CarJob>>, shared: &Shared) -> Result<Result<Done, String>, Vec<Vec<CarJob>>> {
        let Ok(lanes) = self.0.try_lock() else { return Err(batches) };
        let own = batches.remove(0);
        let mut sent = 0;
        for (lane, batch) in lanes.iter().zip(batches) {
            if lane.to.as_ref().is_some_and(|to| to.send((batch, shared.clone())).is_ok()) {
                sent += 1;
            } else {
                return Ok(Err("a thread stepping cars has stopped".into()));
            }
        }
        let mut done = step_cars(own, shared);
        for lane in lanes.iter().take(sent) {
            match receive(&lane.from, SPIN) {
                Some(d) => done.extend(d),
                None => return Ok(Err("a thread stepping cars stopped while stepping them".into())),
            }
        }
        Ok(Ok(done))
    }

    /// Number of lanes besides the caller.
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |l| l.len())
    }
}

impl Drop for Lane {
    fn drop(&mut self) {
        // Closing the channel ends the lane's loop.
        self.to = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
