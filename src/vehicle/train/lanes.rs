//! Threads that step cars beside the calling thread ([`TrainSettings::threads`] ≥ 2), kept from one
//! sub-step to the next.
//!
//! A sub-step's cars go into one queue. The calling thread and the lanes (threads started with the
//! train, polling for [`POLL`] and then blocking between sub-steps) take cars from it one at a time
//! until it is empty, and the caller waits only for the cars a lane has taken. So a lane that wakes
//! late, or gets no core because another thread holds it (the bridge's step beside the train,
//! `CouplingOptions::overlap`), costs nothing: the caller steps the cars the lane has not reached. The
//! cars travel by value (a boxed car is moved, not copied): safe Rust, and each car is stepped exactly
//! as the serial loop steps it, so the results do not depend on the number of threads or on which
//! thread took which car.
//!
//! [`TrainSettings::threads`]: super::TrainSettings::threads

use super::super::car::{CarLoads, CarStepError, FullCarSystem, NewtonSettings};
use super::super::contact_law::{ContactLaw, RailInput};
use super::super::integrator::Hht;
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
use std::time::{Duration, Instant};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// One car in a sub-step's queue: its index in the train, the car, its rails and loads.
pub(super) type QueuedCar = (usize, Box<FullCarSystem>, [[RailInput; 2]; 4], CarLoads);

/// The cars back with their results.
type Done = Vec<(usize, Box<FullCarSystem>, Result<(), CarStepError>)>;

/// What a sub-step's cars need besides themselves.
#[derive(Clone)]
pub(super) struct Shared {
    pub hht: Hht,
    pub newton: NewtonSettings,
    pub law: Arc<dyn ContactLaw>,
    pub time: f64,
}

/// One sub-step's queue: the cars not yet taken, the cars taken and not yet back, and those back.
struct Work {
    shared: Shared,
    state: Mutex<Queue>,
    back: Condvar,
}

struct Queue {
    jobs: Vec<QueuedCar>,
    out: usize,
    done: Done,
    /// A lane panicked while stepping a car (the car is lost).
    lost: bool,
}

fn lock(m: &Mutex<Queue>) -> MutexGuard<'_, Queue> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Take cars from `work` until none is left.
fn drain(work: &Work) {
    loop {
        let job = {
            let mut q = lock(&work.state);
            let job = q.jobs.pop();
            q.out += usize::from(job.is_some());
            job
        };
        let Some((c, mut car, rails, loads)) = job else { return };
        let s = &work.shared;
        let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| car.step(&s.hht, &s.newton, s.law.as_ref(), &rails, &loads, s.time)));
        let mut q = lock(&work.state);
        q.out -= 1;
        match stepped {
            Ok(r) => q.done.push((c, car, r)),
            Err(_) => q.lost = true,
        }
        drop(q);
        work.back.notify_all();
    }
}

/// How long a lane polls for the next sub-step before it blocks, and how long the caller polls for the
/// cars the lanes took before it blocks. A blocked thread wakes tens of µs late on a virtual machine,
/// about as long as a car's step (about 50 µs on the 4-car Alverca crossing), so the lane used to take
/// its car late and the caller to learn late that it was done. 150 µs spans most gaps between two
/// train steps of a co-simulation (the bridge's and the master's share of an iteration) and leaves
/// the core to the bridge's background column solver in the longer ones. Four alternated pairs on the
/// 4-car Alverca co-simulation: 3.51–3.88 s against 3.98–4.35 s without polling (2-car: 2.67 against
/// 3.13–3.17 s); 500 µs and 2 ms take that core from the column solver (the bridge 0.1–0.35 s slower).
const POLL: Duration = Duration::from_micros(150);

/// The next sub-step's work for a lane: polled for [`POLL`], then waited for; `None` when the train
/// is gone.
fn next_work(rx: &Receiver<Arc<Work>>) -> Option<Arc<Work>> {
    let start = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(w) => return Some(w),
            Err(TryRecvError::Disconnected) => return None,
            Err(TryRecvError::Empty) if start.elapsed() < POLL => std::hint::spin_loop(),
            Err(TryRecvError::Empty) => return rx.recv().ok(),
        }
    }
}

struct Lane {
    to: Option<Sender<Arc<Work>>>,
    handle: Option<std::thread::JoinHandle<()>>,
}

/// The lanes of a train (shared by its clones; a clone stepping while another sends them work steps
/// its cars itself).
#[derive(Clone)]
pub(super) struct Lanes(Arc<Mutex<Vec<Lane>>>);

impl std::fmt::Debug for Lanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Lanes({})", self.len())
    }
}

impl Lanes {
    /// `n` lanes besides the caller; an error says what the system refused.
    pub fn new(n: usize) -> Result<Self, String> {
        let mut lanes = Vec::with_capacity(n);
        for k in 0..n {
            let (to, rx) = mpsc::channel::<Arc<Work>>();
            let handle = std::thread::Builder::new()
                .name(format!("railbridge-cars-{}", k + 1))
                .spawn(move || {
                    while let Some(work) = next_work(&rx) {
                        drain(&work);
                    }
                })
                .map_err(|e| format!("could not start a thread for the cars: {e}"))?;
            lanes.push(Lane { to: Some(to), handle: Some(handle) });
        }
        Ok(Self(Arc::new(Mutex::new(lanes))))
    }

    /// Step the cars `jobs` on this thread and the lanes; every car comes back (in no particular
    /// order). A car lost to a panic on a lane is an error.
    pub fn run(&self, jobs: Vec<QueuedCar>, shared: &Shared) -> Result<Done, String> {
        let n = jobs.len();
        let work = Arc::new(Work { shared: shared.clone(), state: Mutex::new(Queue { jobs, out: 0, done: Vec::with_capacity(n), lost: false }), back: Condvar::new() });
        // A lane that is gone, or lanes held by another clone of the train at this moment, leave their
        // share to this thread.
        if let Ok(lanes) = self.0.try_lock() {
            for to in lanes.iter().filter_map(|l| l.to.as_ref()) {
                let _ = to.send(Arc::clone(&work));
            }
        }
        drain(&work);
        let start = Instant::now();
        let mut q = lock(&work.state);
        while q.out > 0 && start.elapsed() < POLL {
            drop(q);
            std::hint::spin_loop();
            q = lock(&work.state);
        }
        while q.out > 0 {
            q = work.back.wait(q).unwrap_or_else(|p| p.into_inner());
        }
        if q.lost {
            return Err("a thread stepping cars panicked while stepping one".into());
        }
        Ok(std::mem::take(&mut q.done))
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
