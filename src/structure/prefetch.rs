//! Influence columns solved ahead of need on a thread of their own.
//!
//! The FE bridge answers a wheel load through the columns `(1 + α)·K_eff⁻¹·e_i` of the rail
//! equations it loads ([`super::InfluenceCache`]). The leading wheelset reaches new rail nodes every
//! few steps, and solving their columns (a dozen sparse solves at once) used to fall on the step that
//! needed them. Where the wheelsets will be is known a few steps ahead (they move at a steady speed),
//! so [`Prefetcher`] solves those columns on a background thread, at the lowest scheduling priority,
//! while the caller does something else (in a co-simulation, while the train iterates), and the cache
//! takes them when the step comes. A column is computed exactly as the cache computes it (the same
//! factor, the same solve, the same scaling), so the results do not depend on which thread solved it.

use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

use crate::fem::solver::SpdFactor;

/// The factorised effective matrix the columns are solved with, with its scale `1 + α` and the step
/// length it belongs to (by bits).
#[derive(Clone)]
struct Factor {
    h_bits: u64,
    factor: Arc<SpdFactor>,
    scale: f64,
}

#[derive(Default)]
struct State {
    factor: Option<Factor>,
    /// Equations waiting, oldest first, and the same as a set.
    queue: VecDeque<usize>,
    queued: HashSet<usize>,
    /// Solved columns not yet taken.
    done: HashMap<usize, Vec<f64>>,
    stop: bool,
    /// The worker ended on a panic: nothing more is solved (the cache solves on its own).
    dead: bool,
}

struct Shared {
    state: Mutex<State>,
    /// Wakes the worker (work queued, or stop).
    wake: Condvar,
    /// Wakes those waiting for the queue to empty ([`Prefetcher::wait_idle`]).
    idle: Condvar,
}

impl Shared {
    /// The state; a poisoned lock (a panic while it was held) is taken over as it is: every update
    /// leaves it consistent.
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The background solver of influence columns (see the module documentation).
pub(crate) struct Prefetcher {
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Prefetcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self.shared.lock();
        f.debug_struct("Prefetcher").field("queued", &s.queue.len()).field("done", &s.done.len()).finish()
    }
}

impl Prefetcher {
    /// Start the worker thread; `None` if the system refuses a thread (the cache then solves every
    /// column itself).
    pub(crate) fn start() -> Option<Self> {
        let shared = Arc::new(Shared { state: Mutex::new(State::default()), wake: Condvar::new(), idle: Condvar::new() });
        let theirs = Arc::clone(&shared);
        let worker = std::thread::Builder::new().name("railbridge-columns".into()).spawn(move || work(&theirs)).ok()?;
        Some(Self { shared, worker: Some(worker) })
    }

    /// Solve the columns of `eqs` (those not queued or solved already) with `factor` for steps of
    /// length `h`; columns for another step length are dropped.
    pub(crate) fn request(&self, h: f64, factor: &Arc<SpdFactor>, scale: f64, eqs: &[usize]) {
        let mut s = self.shared.lock();
        if s.dead {
            return;
        }
        let same = s.factor.as_ref().is_some_and(|f| f.h_bits == h.to_bits() && Arc::ptr_eq(&f.factor, factor) && f.scale.to_bits() == scale.to_bits());
        if !same {
            s.factor = Some(Factor { h_bits: h.to_bits(), factor: Arc::clone(factor), scale });
            s.queue.clear();
            s.queued.clear();
            s.done.clear();
        }
        let mut added = false;
        for &i in eqs {
            if !s.done.contains_key(&i) && s.queued.insert(i) {
                s.queue.push_back(i);
                added = true;
            }
        }
        drop(s);
        if added {
            self.shared.wake.notify_one();
        }
    }

    /// Take the solved columns of `eqs` for steps of length `h` (each removed from the worker's
    /// store) and withdraw those of `eqs` still queued (the caller solves them now).
    pub(crate) fn take(&self, h: f64, eqs: &[usize]) -> Vec<(usize, Vec<f64>)> {
        let mut s = self.shared.lock();
        if !s.factor.as_ref().is_some_and(|f| f.h_bits == h.to_bits()) {
            return Vec::new();
        }
        let mut out = Vec::new();
        for &i in eqs {
            if let Some(col) = s.done.remove(&i) {
                out.push((i, col));
            } else if s.queued.remove(&i) {
                s.queue.retain(|&j| j != i);
            }
        }
        out
    }

    /// Block until every queued column is solved (or the worker has ended).
    pub(crate) fn wait_idle(&self) {
        let mut s = self.shared.lock();
        while !(s.queue.is_empty() || s.dead || s.stop) {
            s = self.shared.idle.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }
}

impl Drop for Prefetcher {
    fn drop(&mut self) {
        self.shared.lock().stop = true;
        self.shared.wake.notify_all();
        if let Some(w) = self.worker.take() {
            // The worker catches its own panics; a join error cannot carry one across.
            let _ = w.join();
        }
    }
}

/// The worker: solve queued columns until told to stop; on a panic, mark the store dead and end.
fn work(shared: &Shared) {
    lower_priority();
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| loop {
        let (batch, f) = {
            let mut s = shared.lock();
            loop {
                if s.stop {
                    return;
                }
                if let (Some(f), false) = (s.factor.clone(), s.queue.is_empty()) {
                    break (s.queue.iter().take(BATCH).copied().collect::<Vec<usize>>(), f);
                }
                s = shared.wake.wait(s).unwrap_or_else(|e| e.into_inner());
            }
        };
        let cols = unit_responses(&f.factor, f.scale, &batch);
        let mut s = shared.lock();
        // Keep each only if it was not withdrawn or made stale meanwhile.
        let current = s.factor.as_ref().is_some_and(|g| g.h_bits == f.h_bits && Arc::ptr_eq(&g.factor, &f.factor));
        for (i, col) in batch.into_iter().zip(cols) {
            if current && s.queued.remove(&i) {
                s.queue.retain(|&j| j != i);
                s.done.insert(i, col);
            }
        }
        if s.queue.is_empty() {
            shared.idle.notify_all();
        }
    }));
    if run.is_err() {
        let mut s = shared.lock();
        s.dead = true;
        s.queue.clear();
        s.queued.clear();
    }
    shared.idle.notify_all();
}

/// Columns the worker solves together: the factor's solve of four interleaved right-hand sides
/// costs about 1.9 single solves on alverca (`benches/fem_bridges.rs`).
const BATCH: usize = 4;

/// The columns `scale·A⁻¹·e_i` of the factorised matrix `A` for each `i` of `eqs`, solved together
/// (each bit for bit as alone, see [`SpdFactor::solve_many_in_place`]): the computation of every
/// influence column, on this thread and on the step that needs one ([`super::InfluenceCache`]).
pub(crate) fn unit_responses(factor: &SpdFactor, scale: f64, eqs: &[usize]) -> Vec<Vec<f64>> {
    let n = factor.order();
    let mut block = vec![0.0; n * eqs.len()];
    for (k, &i) in eqs.iter().enumerate() {
        block[k * n + i] = 1.0;
    }
    factor.solve_many_in_place(&mut block, eqs.len());
    block
        .chunks_exact(n)
        .map(|c| c.iter().map(|x| x * scale).collect())
        .collect()
}

/// The worker yields to every other thread of the process (it only does work ahead of need): the
/// lowest scheduling priority for this thread (Linux, where `setpriority` applies to a thread id).
#[allow(unsafe_code)]
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: gettid has no preconditions; setpriority with PRIO_PROCESS and a thread id changes only
    // that thread's nice value, and a failure only leaves it unchanged.
    unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, 19);
    }
}
