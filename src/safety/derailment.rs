//! Derailment detection from the wheel–rail relative displacements: a pure function of one wheel's
//! state at one instant, and a watch that keeps the first derailment of a run (wheel, time, mechanism).
//!
//! Signs follow the train unit's outputs: `dy` is the wheel-to-rail lateral displacement (wheelset
//! minus rail, positive to the left), `dz` the wheel-to-rail vertical displacement at the nominal
//! contact point (positive lifted). A wheel's **flange side** is towards the track centre: a left wheel
//! (side sign +1) moves its flange towards its rail's gauge face when `dy > 0`, a right wheel (−1) when
//! `dy < 0`; `side_sign·dy` is the lateral displacement towards the flange.
//!
//! Mechanisms, in the order they are checked:
//! 1. [`Mechanism::LateralBeyondFlange`]: `side_sign·dy ≥ lateral_limit`: the flange tip has passed the
//!    rail's gauge corner laterally (the wheel can only land on or beyond the rail head);
//! 2. [`Mechanism::FlangeClimb`]: the flange is at or past its contact with the gauge face
//!    (`side_sign·dy ≥ flange_gap`, or a flange contact reported by the contact model) and the wheel is
//!    lifted by the flange height or more (`dz ≥ flange_height`): the flange tip is on the rail head;
//! 3. [`Mechanism::Lift`]: any other wheel lifted by the flange height or more: its flange is above
//!    the rail head and no longer guides it (a jump or the start of overturning).
//!
//! Default geometry (S1002 wheel on a UIC60 rail, `../shared/reference/DATA.md` §1–2), every value a
//! parameter: flange height 28 mm (flange tip F = +28 mm at S = −55 mm); flange gap 5 mm
//! ((1435 − 1360 − 2 × 32.5)/2: gauge, back-to-back distance, flange thickness); lateral limit 19 mm
//! (the flange tip, 55 mm from the tape circle, against the rail head's gauge edge, 36 mm from the
//! crown). Rail cant and wear move these by a few millimetres.

use crate::interface::Side;

/// Geometry of the criterion, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerailmentLimits {
    /// Height of the flange above the tape circle, m. Default 0.028.
    pub flange_height: f64,
    /// Lateral displacement towards the flange at which the flange touches the gauge face, m.
    /// Default 0.005.
    pub flange_gap: f64,
    /// Lateral displacement towards the flange at which the flange tip has passed the rail's gauge
    /// corner, m. Default 0.019.
    pub lateral_limit: f64,
}

impl Default for DerailmentLimits {
    fn default() -> Self {
        Self { flange_height: 0.028, flange_gap: 0.005, lateral_limit: 0.019 }
    }
}

/// One wheel relative to its rail at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelRail {
    /// Wheel-to-rail lateral displacement (wheelset minus rail), m, positive to the left.
    pub dy: f64,
    /// Wheel-to-rail vertical displacement at the nominal contact point, m, positive lifted.
    pub dz: f64,
    /// The contact model reports a loaded flange contact point (when it is known).
    pub flange_contact: Option<bool>,
}

/// How a wheel derails.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mechanism {
    /// The flange climbed onto the rail head (flange against the gauge face, lifted by the flange height).
    FlangeClimb,
    /// The wheel moved laterally past the rail: the flange tip is beyond the rail's gauge corner.
    LateralBeyondFlange,
    /// The wheel is lifted by the flange height or more away from flange contact.
    Lift,
}

impl Mechanism {
    /// The name used in verdicts: `flange climb`, `lateral displacement beyond the flange`, `wheel lift`.
    pub fn name(self) -> &'static str {
        match self {
            Mechanism::FlangeClimb => "flange climb",
            Mechanism::LateralBeyondFlange => "lateral displacement beyond the flange",
            Mechanism::Lift => "wheel lift",
        }
    }
}

/// Whether a wheel on `side` has derailed, and how (None: it has not). NaN displacements are not a
/// derailment (a missing value never decides the verdict).
pub fn derailment(w: &WheelRail, side: Side, limits: &DerailmentLimits) -> Option<Mechanism> {
    let towards_flange = side.sign() * w.dy;
    if towards_flange >= limits.lateral_limit {
        return Some(Mechanism::LateralBeyondFlange);
    }
    if w.dz >= limits.flange_height {
        let at_flange = w.flange_contact.unwrap_or(false) || towards_flange >= limits.flange_gap;
        return Some(if at_flange { Mechanism::FlangeClimb } else { Mechanism::Lift });
    }
    None
}

/// A derailment found: which wheel, when, how, and the displacements then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derailment {
    /// Wheelset number, from 1.
    pub wheelset: usize,
    /// The wheel's side.
    pub side: Side,
    /// Time, s.
    pub time: f64,
    /// How.
    pub mechanism: Mechanism,
    /// The wheel's state then.
    pub state: WheelRail,
}

impl std::fmt::Display for Derailment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DERAILED: wheelset {} {} wheel at t = {:.4} s by {} (dy = {:.1} mm, dz = {:.1} mm)",
            self.wheelset,
            self.side.name(),
            self.time,
            self.mechanism.name(),
            self.state.dy * 1e3,
            self.state.dz * 1e3
        )
    }
}

/// Keeps the first derailment of a run: feed it every wheel at every accepted step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DerailmentWatch {
    /// The geometry.
    pub limits: DerailmentLimits,
    /// The first derailment seen, if any.
    pub first: Option<Derailment>,
}

impl DerailmentWatch {
    /// A watch with `limits`.
    pub fn new(limits: DerailmentLimits) -> Self {
        Self { limits, first: None }
    }

    /// Check the wheels `(wheelset, side, state)` at time `t`; returns the first derailment of the
    /// run once there is one (the earliest time, and at that time the first wheel in the order given).
    pub fn check<'a>(&mut self, t: f64, wheels: impl IntoIterator<Item = (usize, Side, &'a WheelRail)>) -> Option<Derailment> {
        if self.first.is_none() {
            self.first = wheels.into_iter().find_map(|(wheelset, side, state)| {
                derailment(state, side, &self.limits).map(|mechanism| Derailment { wheelset, side, time: t, mechanism, state: *state })
            });
        }
        self.first
    }
}
