//! Sub-steps resolved around contact events, the peak wheel loads of a step, and the derailment
//! watch of the train model.
//!
//! **Contact events.** A wheel that lands on its rail is stopped by the Hertz spring in about 2 ms
//! (a wheelset of 1.8 t on 1e11 N/m^1.5); a 1 ms step puts one or two points on that impact and the
//! peak force depends on the step. So every internal sub-step is checked after it is taken: if any
//! wheel's contact opened or closed, its flange contact started or ended, its vertical or lateral
//! force changed by more than [`EVENT_LOAD_CHANGE`] of the car's static wheel load Q0, or its vertical
//! force exceeds [`EVENT_IMPACT_LOAD`]·Q0 at either end while changing by more than
//! [`EVENT_IMPACT_CHANGE`]·Q0 (an impact), the sub-step is undone and taken
//! as two halves, each checked the same way, until a half is no longer than [`EVENT_MIN_STEP`]
//! (15.6 µs: 1/64 of 1 ms, 1/32 of 0.5 ms, 1/16 of 0.25 ms). The inputs are interpolated linearly
//! across the halves, as across the sub-steps. Away from events nothing changes: the check compares
//! the wheels' contact at the ends of the sub-step (the end of one is the start of the next), and
//! nothing is copied for it: an undone sub-step is taken back by every car itself
//! ([`crate::vehicle::car::FullCarSystem::undo_step`], the sprung masses likewise), exactly.
//!
//! Why the impact load and not the load change alone: a piece whose two ends lie on either side of
//! the impact's peak can have nearly equal end loads and pass the change test while its peak lies
//! 50 kN above both (measured on the drop test at 1 ms: 583 kN instead of 624 kN). Above
//! [`EVENT_IMPACT_LOAD`]·Q0 the pieces are therefore halved until their load changes by less than
//! [`EVENT_IMPACT_CHANGE`]·Q0 (or down to [`EVENT_MIN_STEP`]), whatever the communication step: the
//! drop test's peak is 0.998, 0.9995, 0.9997 of the Hertz closed form at 1, 0.5, 0.25 ms
//! (`tests/liftoff_impact.rs`). Halving above the impact load whatever the change (tried first:
//! 0.9997 at every step) made a strong crosswind run at 64 sub-steps per step while the leeward
//! wheels carried a steady 2.5·Q0.
//!
//! **Outputs.** The interface publishes the values at the end of a communication step (INTERFACE.md,
//! step semantics), so the forces on the rails stay step-end values: the structure sees the same
//! forces whatever the internal resolution. The largest wheel load over the sub-steps of the last
//! step is published besides (`WheelsetOutput::q_peak`): the landing peak a step-end sample misses.
//!
//! **Derailment.** After every accepted sub-step each wheel's lateral and vertical displacement
//! relative to its rail and its flange-contact flag go to the [`DerailmentWatch`], which keeps the
//! first derailment (wheelset, side, time, mechanism); it is part of the model's state.

use super::{CarSnapshot, CarSystem, TrainError, TrainInputs, TrainModel, TrainState};

/// Every full car's wheels at one instant, as the event check compares them (see
/// [`TrainModel::wheel_contacts`]).
pub(super) type Contacts = Vec<(f64, [[WheelContact; 2]; 4])>;
use crate::interface::Side;
use crate::safety::derailment::{Derailment, DerailmentWatch, WheelRail};
use crate::vehicle::integrator::Hht;

/// A change of a wheel's vertical or lateral force within one sub-step, as a fraction of the car's
/// static wheel load, beyond which the sub-step is halved. 0.25: about 16 kN for a 63 kN wheel; at the
/// deepest halving (15.6 µs at 1 ms) a Hertz landing of 620 kN over 2.3 ms rises by about 13 kN per
/// sub-step, so the impact is resolved by about 150 sub-steps whatever the communication step.
pub const EVENT_LOAD_CHANGE: f64 = 0.25;

/// A wheel load above this multiple of the car's static wheel load Q0 marks an impact: the sub-steps
/// covering it are halved down to [`EVENT_MIN_STEP`]. 2: above the dynamic loads of regular running
/// (EN 14363 allows Q up to 90 kN + Q0, 2.4·Q0 for a 63 kN wheel, as a limit, not as a usual value).
pub const EVENT_IMPACT_LOAD: f64 = 2.0;

/// Above [`EVENT_IMPACT_LOAD`]·Q0 a piece is halved when its wheel load changes by more than this
/// fraction of Q0 (0.02: 1.3 kN for a 67 kN wheel): a load that is high but steady (the leeward
/// wheels in a strong crosswind) is not an impact and keeps its sub-steps.
pub const EVENT_IMPACT_CHANGE: f64 = 0.02;

/// Shortest piece of a sub-step halved around a contact event, s (15.625 µs: 1/64 of 1 ms); a piece of
/// this length or shorter is accepted as it is.
pub const EVENT_MIN_STEP: f64 = 1e-3 / 64.0;

/// The part `from..to` (fractions) of the communication step `t0 .. t0 + h` whose inputs go linearly
/// from `start` to `end`.
#[derive(Clone, Copy)]
pub(super) struct Span<'a> {
    pub t0: f64,
    pub h: f64,
    pub start: &'a TrainInputs,
    pub end: &'a TrainInputs,
    pub from: f64,
    pub to: f64,
}

/// Contact of one wheel at one instant, as the event check compares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WheelContact {
    q: f64,
    y: f64,
    touching: bool,
    flange: bool,
}

impl TrainModel {
    /// Take the sub-step `span` with `hht` (its size), halving it around contact events (see the
    /// module's documentation) while it is longer than [`EVENT_MIN_STEP`]. Every accepted sub-step
    /// updates the outputs, the running maxima, the derailment watch and the step's peak wheel loads
    /// `peaks`.
    /// `before`: the wheels' contact now, when the caller has it (the check of the piece before, or
    /// the parent piece's for its first half); returned: the wheels' contact at the end of the
    /// sub-step, when it was checked.
    pub(super) fn resolved_substep(&mut self, hht: &Hht, span: &Span, before: Option<Contacts>, peaks: &mut [[f64; 2]]) -> Result<Option<Contacts>, TrainError> {
        let t = span.t0 + span.h * span.to;
        let inp = if span.to == 1.0 { span.end.clone() } else { span.start.lerp(span.end, span.to) };
        let checked = hht.h > EVENT_MIN_STEP * (1.0 + 1e-9);
        let before = if checked { Some(before.unwrap_or_else(|| self.wheel_contacts())) } else { None };
        self.substep(hht, t, &inp)?;
        let mut after = None;
        if let Some(before) = before {
            let now = self.wheel_contacts();
            if contact_event(&before, &now) {
                self.undo_substep();
                let half = Hht::new(hht.alpha, 0.5 * hht.h)?;
                let mid = 0.5 * (span.from + span.to);
                let first = self.resolved_substep(&half, &Span { from: span.from, to: mid, ..*span }, Some(before), peaks)?;
                return self.resolved_substep(&half, &Span { from: mid, to: span.to, ..*span }, first, peaks);
            }
            after = Some(now);
        }
        self.time = t;
        self.update_outputs(t, &inp);
        self.watch_derailment(t);
        for (p, o) in peaks.iter_mut().zip(&self.outputs) {
            for s in 0..2 {
                p[s] = p[s].max(o.q[s]);
            }
        }
        Ok(after)
    }

    /// Take back the last sub-step of every car.
    fn undo_substep(&mut self) {
        for car in &mut self.cars {
            match car {
                CarSystem::Full(f) => {
                    f.undo_step();
                }
                CarSystem::Sprung(s) => {
                    if let Some((z, v, a, g, axle)) = s.undo.take() {
                        (s.z, s.v, s.a, s.g, s.axle) = (z, v, a, g, axle);
                    }
                }
                CarSystem::Force(_) => {}
            }
        }
    }

    /// Put the step's peak wheel loads into the outputs.
    pub(super) fn publish_peaks(&mut self, peaks: &[[f64; 2]]) {
        for (o, p) in self.outputs.iter_mut().zip(peaks) {
            o.q_peak = *p;
        }
    }

    /// The first derailment of the run, if a wheel has derailed (see [`DerailmentWatch`]).
    pub fn derailment(&self) -> Option<Derailment> {
        self.derailment.first
    }

    /// The derailment watch (its limits and its first derailment).
    pub fn derailment_watch(&self) -> &DerailmentWatch {
        &self.derailment
    }

    fn watch_derailment(&mut self, t: f64) {
        if self.derailment.first.is_some() {
            return;
        }
        let wheels: Vec<(usize, Side, WheelRail)> = self
            .outputs
            .iter()
            .enumerate()
            .filter(|(k, _)| matches!(self.cars[self.wheelset_car[*k].0], CarSystem::Full(_)))
            .flat_map(|(k, o)| Side::BOTH.map(|s| (k + 1, s, WheelRail { dy: o.dy[s.index()], dz: o.dz[s.index()], flange_contact: Some(o.flange[s.index()]) })))
            .collect();
        self.derailment.check(t, wheels.iter().map(|(k, s, w)| (*k, *s, w)));
    }

    /// The derailment and the peak wheel loads of a saved state, checked: the derailment's every value
    /// (wheelset in the train, side, finite time and displacements, mechanism code), one finite pair
    /// of peaks per wheelset.
    pub(super) fn checked_extras(&self, d: &TrainState) -> Result<(Option<Derailment>, Vec<[f64; 2]>), TrainError> {
        let derailment = match &d.derailment {
            Some(v) => Some(Derailment::from_values(v, self.wheelset_count()).map_err(TrainError::State)?),
            None => None,
        };
        if d.q_peak.len() != self.wheelset_count() {
            return Err(TrainError::State(format!("q_peak: expected {} wheelsets, found {}", self.wheelset_count(), d.q_peak.len())));
        }
        if let Some((k, p)) = d.q_peak.iter().enumerate().find(|(_, p)| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(TrainError::State(format!("q_peak[{k}]: expected finite wheel loads, found {p:?}")));
        }
        Ok((derailment, d.q_peak.clone()))
    }

    /// The step's peak wheel loads, for the saved state.
    pub(super) fn saved_peaks(&self) -> Vec<[f64; 2]> {
        self.outputs.iter().map(|o| o.q_peak).collect()
    }

    pub(super) fn car_snapshots(&self) -> Vec<CarSnapshot> {
        self.cars
            .iter()
            .map(|car| match car {
                CarSystem::Full(f) => CarSnapshot::Full(Box::new(f.snapshot())),
                CarSystem::Sprung(s) => CarSnapshot::Sprung(s.clone()),
                CarSystem::Force(_) => CarSnapshot::Force,
            })
            .collect()
    }

    /// Every full car's wheels now (car by car, wheelset by wheelset, left then right), with the
    /// car's static wheel load.
    fn wheel_contacts(&self) -> Contacts {
        self.cars
            .iter()
            .enumerate()
            .filter_map(|(c, car)| match car {
                CarSystem::Full(f) => Some((
                    self.q0[c],
                    f.contact.map(|ws| ws.wheels.map(|w| WheelContact { q: w.q, y: w.y, touching: w.in_contact, flange: w.flange_contact })),
                )),
                _ => None,
            })
            .collect()
    }

}

/// Whether a wheel's contact opened or closed, its flange contact changed, its forces changed by more
/// than [`EVENT_LOAD_CHANGE`]·Q0 from `before` to `now`, or its vertical force is above
/// [`EVENT_IMPACT_LOAD`]·Q0 at either while changing by more than [`EVENT_IMPACT_CHANGE`]·Q0.
fn contact_event(before: &Contacts, now: &Contacts) -> bool {
    now.iter().zip(before).any(|((q0, a), (_, b))| {
        let (limit, impact) = (EVENT_LOAD_CHANGE * q0, EVENT_IMPACT_LOAD * q0);
        a.iter().flatten().zip(b.iter().flatten()).any(|(x, y)| {
            x.touching != y.touching
                || x.flange != y.flange
                || (x.q - y.q).abs() > limit
                || (x.y - y.y).abs() > limit
                || (x.q.max(y.q) > impact && (x.q - y.q).abs() > EVENT_IMPACT_CHANGE * q0)
        })
    })
}
