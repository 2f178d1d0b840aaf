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
    /// Every mechanism, in the order of their codes 1, 2, 3.
    pub const ALL: [Mechanism; 3] = [Mechanism::FlangeClimb, Mechanism::LateralBeyondFlange, Mechanism::Lift];

    /// The code the train unit publishes (`derailment.mechanism`): 1 flange climb, 2 lateral
    /// displacement beyond the flange, 3 wheel lift (0 is "none").
    pub fn code(self) -> u8 {
        match self {
            Mechanism::FlangeClimb => 1,
            Mechanism::LateralBeyondFlange => 2,
            Mechanism::Lift => 3,
        }
    }

    /// The mechanism of a [`Self::code`]; None for any other value.
    pub fn from_code(code: f64) -> Option<Self> {
        Self::ALL.into_iter().find(|m| f64::from(m.code()) == code)
    }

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

impl Derailment {
    /// The derailment as the plain numbers a unit state or a unit's outputs carry:
    /// `[wheelset, side (+1 left, −1 right), time, mechanism code, dy, dz, flange contact (1, 0, or −1
    /// unknown)]`.
    pub fn to_values(&self) -> [f64; 7] {
        let flange = match self.state.flange_contact {
            Some(true) => 1.0,
            Some(false) => 0.0,
            None => -1.0,
        };
        [self.wheelset as f64, self.side.sign(), self.time, f64::from(self.mechanism.code()), self.state.dy, self.state.dz, flange]
    }

    /// From [`Self::to_values`], every value checked: a wheelset number from 1 to `wheelsets`, a side
    /// of ±1, a finite time, a mechanism code, finite displacements and a flange flag of 1, 0 or −1.
    /// The error names the value, what was expected and what was found.
    pub fn from_values(v: &[f64; 7], wheelsets: usize) -> Result<Self, String> {
        let bad = |what: &str, expected: String, found: f64| Err(format!("derailment {what}: expected {expected}, found {found}"));
        let k = v[0];
        if !(k.fract() == 0.0 && k >= 1.0 && k <= wheelsets as f64) {
            return bad("wheelset", format!("a wheelset number from 1 to {wheelsets}"), k);
        }
        let side = match v[1] {
            s if s == 1.0 => Side::Left,
            s if s == -1.0 => Side::Right,
            s => return bad("side", "+1 (left) or -1 (right)".into(), s),
        };
        if !v[2].is_finite() {
            return bad("time", "a finite time".into(), v[2]);
        }
        let Some(mechanism) = Mechanism::from_code(v[3]) else { return bad("mechanism", "a code 1, 2 or 3".into(), v[3]) };
        for (i, name) in [(4, "dy"), (5, "dz")] {
            if !v[i].is_finite() {
                return bad(name, "a finite displacement".into(), v[i]);
            }
        }
        let flange_contact = match v[6] {
            f if f == 1.0 => Some(true),
            f if f == 0.0 => Some(false),
            f if f == -1.0 => None,
            f => return bad("flange contact", "1, 0 or -1 (unknown)".into(), f),
        };
        Ok(Self { wheelset: k as usize, side, time: v[2], mechanism, state: WheelRail { dy: v[4], dz: v[5], flange_contact } })
    }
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
