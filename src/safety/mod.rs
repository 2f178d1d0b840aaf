//! Running-safety criteria (seed paper §3.5, EN 14363 / UIC 518 forms):
//! - Nadal per wheel: `Y/Q`, with Y the lateral force that pushes that wheel's rail outwards (the
//!   force that makes that wheel's flange climb); limit 0.8;
//! - Prud'homme per wheelset: `|ΣY| / (10 kN + 2·Q0/3)`, Q0 the static wheel load; limit 1.0;
//! - unloading per bogie: `1 − (Qi + Qj)/(2·Q0)`, Qi, Qj the loads of the most unloaded wheel of each
//!   of the bogie's two wheelsets; limit 0.9;
//! - running maxima over all wheels, wheelsets and bogies since t = 0.
//!
//! A wheel carrying less than [`LIFT_LOAD`] is lifted: its Nadal factor is reported as 0 (it has no
//! flange force to climb with) while its unloading shows the lift.
//!
//! [`derailment`]: flange climb, lateral displacement beyond the flange and wheel lift, from the
//! wheel–rail relative displacements.

pub mod derailment;

/// Below this vertical load (N) a wheel counts as lifted for the Nadal factor.
pub const LIFT_LOAD: f64 = 1.0;

/// Prud'homme's constant term, N (10 kN).
pub const PRUDHOMME_CONSTANT: f64 = 10.0e3;

/// Nadal factor of a wheel on side `side_sign` (+1 left, −1 right): `side_sign·Y/Q`, where Y (N) is
/// the lateral force on the rail, positive to the left, and Q (N) the vertical force, positive when
/// pressing. Outward rail loading gives a positive factor.
pub fn nadal(y: f64, q: f64, side_sign: f64) -> f64 {
    if q < LIFT_LOAD {
        0.0
    } else {
        side_sign * y / q
    }
}

/// Prud'homme factor of a wheelset: `|y_left + y_right| / (10 kN + 2·q0/3)`, forces in N.
pub fn prudhomme(y_left: f64, y_right: f64, q0: f64) -> f64 {
    (y_left + y_right).abs() / (PRUDHOMME_CONSTANT + 2.0 * q0 / 3.0)
}

/// Unloading factor of a bogie from the wheel loads `[left, right]` of its two wheelsets (N) and the
/// static wheel load q0 (N): `1 − (min(Q₁) + min(Q₂)) / (2·q0)`.
pub fn unloading(first: [f64; 2], second: [f64; 2], q0: f64) -> f64 {
    let qi = first[0].min(first[1]).max(0.0);
    let qj = second[0].min(second[1]).max(0.0);
    1.0 - (qi + qj) / (2.0 * q0)
}

/// Running maxima of the three criteria.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningMaxima {
    /// Largest Nadal factor of any wheel, 1.
    pub nadal: f64,
    /// Largest Prud'homme factor of any wheelset, 1.
    pub prudhomme: f64,
    /// Largest unloading factor of any bogie, 1.
    pub unloading: f64,
}

impl Default for RunningMaxima {
    fn default() -> Self {
        Self {
            nadal: f64::NEG_INFINITY,
            prudhomme: f64::NEG_INFINITY,
            unloading: f64::NEG_INFINITY,
        }
    }
}

impl RunningMaxima {
    /// Fold in the current values.
    pub fn update(&mut self, nadal: &[f64], prudhomme: &[f64], unloading: &[f64]) {
        for &v in nadal {
            self.nadal = self.nadal.max(v);
        }
        for &v in prudhomme {
            self.prudhomme = self.prudhomme.max(v);
        }
        for &v in unloading {
            self.unloading = self.unloading.max(v);
        }
    }

    /// As a flat array (nadal, prudhomme, unloading), for state snapshots.
    pub fn to_array(&self) -> [f64; 3] {
        [self.nadal, self.prudhomme, self.unloading]
    }

    /// From [`Self::to_array`].
    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            nadal: a[0],
            prudhomme: a[1],
            unloading: a[2],
        }
    }
}
