//! Plain data types and variable names of the coupling interface, version 1.
//!
//! Track frame: `x` along the track in the direction of travel, `y` lateral to the left, `z` up.
//! Wheelsets are numbered `k = 1..K` from the front of the train; side `Left` is the rail at `y > 0`.
//! All quantities are SI (m, s, N, N·m, rad).

/// Position of a wheelset a train does not have, m: far off any structure (the train unit reports it
/// for its unused wheelset slots, the monolithic reference fills the structure's unused slots with it).
pub const ABSENT_X: f64 = -1.0e6;

/// A rail of the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The rail at `y > 0`.
    Left,
    /// The rail at `y < 0`.
    Right,
}

impl Side {
    /// Both sides, left first (the order used in every array indexed by side).
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The name used in variable names: `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// +1 for the left rail, −1 for the right rail (sign of the rail's lateral position).
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// Force exerted by a wheel on its rail, reduced to the rail reference point (top of the rail head on
/// the rail's centre plane). A wheel pressing on the rail gives `fz < 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RailLoad {
    /// Longitudinal component, N.
    pub fx: f64,
    /// Lateral component, N (positive to the left).
    pub fy: f64,
    /// Vertical component, N (positive up; a pressing wheel gives a negative value).
    pub fz: f64,
    /// Moment about the x axis through the rail reference point, N·m.
    pub mx: f64,
}

/// Motion of the rail reference point at a wheelset's position, relative to the ground frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RailMotion {
    /// Lateral displacement, m.
    pub uy: f64,
    /// Vertical displacement, m.
    pub uz: f64,
    /// Rotation of the rail cross-section about x, rad.
    pub rx: f64,
    /// Material lateral velocity d(uy)/dt at fixed x, m/s.
    pub vy: f64,
    /// Material vertical velocity d(uz)/dt at fixed x, m/s.
    pub vz: f64,
    /// d(rx)/dt at fixed x, rad/s.
    pub wx: f64,
}

/// What the train gives the structure for one wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct WheelsetLoad {
    /// Longitudinal position of the wheelset's contact points in the track frame, m.
    pub x: f64,
    /// Loads on the left and right rails, indexed by [`Side::index`].
    pub rails: [RailLoad; 2],
}

/// Uniform seismic ground acceleration, m/s².
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct GroundAcceleration {
    /// Lateral component, m/s².
    pub ay: f64,
    /// Vertical component, m/s².
    pub az: f64,
}

/// Names of the per-wheelset coupling variables, as they appear in both units' model descriptions.
pub mod names {
    use super::Side;

    /// `wheelset[k].x`.
    pub fn wheelset_x(k: usize) -> String {
        format!("wheelset[{k}].x")
    }

    /// `wheelset[k].<side>.<quantity>`, e.g. `wheelset[1].left.Fy`.
    pub fn wheelset_side(k: usize, side: Side, quantity: &str) -> String {
        format!("wheelset[{k}].{}.{quantity}", side.name())
    }

    /// The force quantities the train sends, in order.
    pub const FORCE_QUANTITIES: [&str; 4] = ["Fx", "Fy", "Fz", "Mx"];
    /// The rail-motion quantities the structure sends, in order.
    pub const MOTION_QUANTITIES: [&str; 6] = ["uy", "uz", "rx", "vy", "vz", "wx"];
}
