//! The production contact law: the contact library (`crate::contact`) with real wheel and rail
//! profiles, up to three points per wheel (tread, flange, a further separate overlap), Hertz normal forces and Kalker creep forces
//! from the creep table, behind the vehicle's [`ContactLaw`] trait.
//!
//! The wheelset's longitudinal velocity perturbation enters as a spin perturbation −vx/R0 (see
//! [`WheelsetState::spin_perturbation`]), so the library's longitudinal creepage sees `vx − R0·Δω`.
//!
//! **Conformal contacts.** S1002 on UIC60 1:40 is nearly conformal across the rail head around the
//! centred position. The library bounds such patches itself (effective lateral Hertz constant from the
//! overlap width, centroid of wide overlaps, one contact per connected overlap) and sums all of a
//! wheel's points into its force, moment and rail load; this adapter passes them through unscaled (an
//! earlier 20 mm semi-axis cap here scaled the wheel's force a second time and is gone).

use super::contact_law::{ContactLaw, ContactLawError, RailInput, WheelResult, WheelsetForces, WheelsetState};
use super::definition::{Car, TrainDefinition};
use crate::contact::{ContactConfig, ContactModel, RailSource, RailState, WheelSource, WheelsetPose, WheelsetVelocity};
use crate::interface::RailLoad;
use std::sync::Arc;

/// The contact library as a vehicle contact law.
#[derive(Debug, Clone)]
pub struct ProfileContact {
    model: ContactModel,
    e: f64,
}

impl ProfileContact {
    /// Wrap a contact model; `e` is half the distance between the tape circles, m.
    pub fn new(model: ContactModel, e: f64) -> Self {
        Self { model, e }
    }
    /// The wrapped contact model.
    pub fn model(&self) -> &ContactModel {
        &self.model
    }
}

/// Errors building the profile contact law.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileContactError {
    /// A profile name the train file may not use.
    #[error("contact.{key}: expected {expected}, found `{found}`")]
    Profile {
        /// `wheel_profile` or `rail_profile`.
        key: &'static str,
        /// Accepted values.
        expected: &'static str,
        /// The value.
        found: String,
    },
    /// The contact library refused the configuration.
    #[error("contact model: {0}")]
    Contact(String),
}

/// The contact configuration for a train: its profiles, gauge, inclination and friction, and the
/// R0 of its (first full) car's wheelsets.
pub fn config_for(def: &TrainDefinition, friction: Option<f64>) -> Result<(ContactConfig, f64), ProfileContactError> {
    let c = &def.contact;
    let mut cfg = ContactConfig::default();
    cfg.wheel = match c.wheel_profile.to_ascii_uppercase().as_str() {
        "S1002" => WheelSource::S1002,
        _ => {
            return Err(ProfileContactError::Profile { key: "wheel_profile", expected: "S1002", found: c.wheel_profile.clone() });
        }
    };
    cfg.rail = match c.rail_profile.to_ascii_uppercase().as_str() {
        "UIC60" | "60E1" => RailSource::Uic60,
        _ => {
            return Err(ProfileContactError::Profile { key: "rail_profile", expected: "UIC60", found: c.rail_profile.clone() });
        }
    };
    cfg.inclination = c.rail_inclination;
    cfg.gauge = c.gauge;
    cfg.friction = friction.unwrap_or(c.friction);
    let (r0, e) = def
        .cars
        .iter()
        .find_map(|car| match car {
            Car::Full(f) => Some((f.wheelset.r0, f.wheelset.contact_half_distance)),
            _ => None,
        })
        .unwrap_or((0.43, 0.75));
    cfg.r0 = r0;
    Ok((cfg, e))
}

/// The profile contact law for a train.
pub fn law_for(def: &TrainDefinition, friction: Option<f64>) -> Result<Arc<dyn ContactLaw>, ProfileContactError> {
    let (cfg, e) = config_for(def, friction)?;
    let model = ContactModel::new(&cfg).map_err(|e| ProfileContactError::Contact(e.to_string()))?;
    Ok(Arc::new(ProfileContact::new(model, e)))
}

impl ContactLaw for ProfileContact {
    fn evaluate(&self, s: &WheelsetState, rails: &[RailInput; 2]) -> Result<WheelsetForces, ContactLawError> {
        let pose = WheelsetPose { y: s.y, z: s.z, roll: s.roll, yaw: s.yaw };
        let vel = WheelsetVelocity {
            speed: s.speed,
            vy: s.vy,
            vz: s.vz,
            roll_rate: s.roll_rate,
            yaw_rate: s.yaw_rate,
            spin_perturbation: s.spin_perturbation,
        };
        let r = |i: usize| RailState {
            dy: rails[i].dy,
            dz: rails[i].dz,
            droll: rails[i].droll,
            vy: rails[i].vy,
            vz: rails[i].vz,
            wroll: rails[i].wroll,
        };
        let c = self.model.evaluate(&pose, &vel, &[r(0), r(1)]).map_err(|e| ContactLawError(e.to_string()))?;
        let mut out = WheelsetForces { force: c.total_force(), moment: c.total_moment(), ..Default::default() };
        for i in 0..2 {
            let w = &c.wheels[i];
            // The library sums every slot (tread, flange, a further overlap) into the wheel's force,
            // moment and rail load, and bounds conformal patches itself; they pass through unscaled.
            out.wheels[i] = WheelResult {
                q: w.q,
                y: w.y,
                rail_load: RailLoad {
                    fx: w.rail_load.force[0],
                    fy: w.rail_load.force[1],
                    fz: w.rail_load.force[2],
                    mx: w.rail_load.moment[0],
                },
                in_contact: w.points.iter().flatten().any(|p| p.normal_force > 0.0),
                flange_contact: w.in_flange_contact(),
            };
        }
        let all = out.force.iter().chain(out.moment.iter()).all(|v| v.is_finite());
        if !all {
            return Err(ContactLawError("the contact library returned a non-finite force".into()));
        }
        Ok(out)
    }
    fn contact_half_distance(&self) -> f64 {
        self.e
    }
    fn nominal_radius(&self) -> f64 {
        self.model.config().r0
    }
    fn rolling_radius_difference(&self, y: f64, load: f64) -> Option<f64> {
        self.model.rolling_radius_difference(y, 0.0, load).ok()
    }
}
