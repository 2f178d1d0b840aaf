//! The contact model: configuration → profiles and tables; one evaluation per wheelset; equilibrium
//! searches and the equivalent conicity.

use super::geometry::{GeomPoint, SidePose, WheelRailGeometry};
use super::*;
use crate::profile::{RailProfile, WheelProfile};
use std::sync::Arc;

/// Wheel–rail contact model of one wheelset type on one track (see the module docs for frames).
#[derive(Debug, Clone)]
pub struct ContactModel {
    cfg: ContactConfig,
    geom: WheelRailGeometry,
    hertz: HertzTable,
    table: Arc<CreepTable>,
    coefficients: CreepCoefficientsCache,
    e_star: f64,
}

/// Kalker coefficients tabulated against ln(a/b) for the configured ν (saves the quadratic-in-ν
/// interpolation per call).
#[derive(Debug, Clone)]
struct CreepCoefficientsCache {
    lo: f64,
    step: f64,
    values: Vec<CreepCoefficients>,
}

impl CreepCoefficientsCache {
    fn new(nu: f64) -> Self {
        let (lo, hi) = (0.1f64.ln(), 10f64.ln());
        let n = 401;
        let step = (hi - lo) / (n - 1) as f64;
        let values = (0..n).map(|i| creep_coefficients((lo + step * i as f64).exp(), nu)).collect();
        Self { lo, step, values }
    }
    #[inline]
    fn get(&self, a_over_b: f64) -> CreepCoefficients {
        self.get_ln(a_over_b.ln())
    }
    #[inline]
    fn get_ln(&self, ln_a_over_b: f64) -> CreepCoefficients {
        let t = ((ln_a_over_b - self.lo) / self.step).clamp(0.0, (self.values.len() - 1) as f64);
        let i = (t as usize).min(self.values.len() - 2);
        let w = t - i as f64;
        let (p, q) = (self.values[i], self.values[i + 1]);
        CreepCoefficients {
            c11: p.c11 + w * (q.c11 - p.c11),
            c22: p.c22 + w * (q.c22 - p.c22),
            c23: p.c23 + w * (q.c23 - p.c23),
        }
    }
}

/// Equilibrium of a wheelset under a vertical load (see [`ContactModel::settle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// The pose found.
    pub pose: WheelsetPose,
    /// The contact there.
    pub contact: WheelsetContact,
}

fn check_finite(name: &'static str, v: f64) -> Result<(), ContactError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ContactError::NonFinite { name, value: v })
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

impl ContactModel {
    /// Builds the model: profiles, splines, Hertz and creep tables.
    pub fn new(cfg: &ContactConfig) -> Result<Self, ContactError> {
        let pos = |name: &'static str, v: f64, expected: &'static str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ContactError::Config { name, value: v, expected })
            }
        };
        pos("gauge", cfg.gauge, "a positive gauge in m (1.435 standard)")?;
        pos("back_to_back", cfg.back_to_back, "a positive distance in m (1.360)")?;
        pos("r0", cfg.r0, "a positive radius in m")?;
        pos("shear_modulus", cfg.shear_modulus, "a positive modulus in Pa")?;
        pos("friction", cfg.friction, "a positive friction coefficient")?;
        pos("max_penetration", cfg.max_penetration, "a positive length in m")?;
        pos("min_speed", cfg.min_speed, "a positive speed in m/s")?;
        if !(0.0..0.5).contains(&cfg.poisson) {
            return Err(ContactError::Config { name: "poisson", value: cfg.poisson, expected: "0 ≤ ν < 0.5" });
        }
        if !(cfg.damping >= 0.0) {
            return Err(ContactError::Config { name: "damping", value: cfg.damping, expected: "χ ≥ 0 s/m" });
        }
        if !(cfg.inclination.abs() < 0.2) {
            return Err(ContactError::Config { name: "inclination", value: cfg.inclination, expected: "a slope |tan| < 0.2 (1:40 = 0.025)" });
        }
        let cant = cfg.inclination.atan();
        let wheel = match &cfg.wheel {
            WheelSource::S1002 => WheelProfile::s1002(),
            WheelSource::File { path, convention, smoothing } => WheelProfile::from_file(path, *convention, *smoothing)?,
        };
        let rail = match &cfg.rail {
            RailSource::Uic60 => RailProfile::uic60(cant)?,
            RailSource::File { path, convention, smoothing } => RailProfile::from_file(path, *convention, cant, *smoothing)?,
        };
        let geom = WheelRailGeometry::new(wheel, rail, cfg.r0, cfg.gauge, cfg.back_to_back, cfg.flange_back, cfg.flange_split);
        let table = match &cfg.creep_table_file {
            None => embedded_table()?,
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| ContactError::Table { origin: p.display().to_string(), line: 0, problem: e.to_string() })?;
                Arc::new(CreepTable::parse(&p.display().to_string(), &text)?)
            }
        };
        Ok(Self {
            cfg: cfg.clone(),
            geom,
            hertz: HertzTable::new(),
            table,
            coefficients: CreepCoefficientsCache::new(cfg.poisson),
            e_star: cfg.shear_modulus / (1.0 - cfg.poisson),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ContactConfig {
        &self.cfg
    }

    /// The profile geometry (profiles, tape-circle and rail positions).
    pub fn geometry(&self) -> &WheelRailGeometry {
        &self.geom
    }

    /// The creep table in use.
    pub fn creep_table(&self) -> &CreepTable {
        &self.table
    }

    /// Contact of both wheels of one wheelset (see the module docs for frames and signs). A wheel in
    /// flight has no points and zero force. Errors: non-finite input, negative speed, or a penetration
    /// above [`ContactConfig::max_penetration`].
    pub fn evaluate(&self, pose: &WheelsetPose, vel: &WheelsetVelocity, rails: &[RailState; 2]) -> Result<WheelsetContact, ContactError> {
        self.evaluate_with(pose, vel, rails, self.cfg.creep_law, true)
    }

    /// As [`ContactModel::evaluate`] with an explicit creep law; `check` = false skips the penetration
    /// limit (used by the equilibrium searches while they bracket).
    pub fn evaluate_with(&self, pose: &WheelsetPose, vel: &WheelsetVelocity, rails: &[RailState; 2], law: CreepLaw, check: bool) -> Result<WheelsetContact, ContactError> {
        for (n, v) in [("pose.y", pose.y), ("pose.z", pose.z), ("pose.roll", pose.roll), ("pose.yaw", pose.yaw), ("vel.speed", vel.speed), ("vel.vy", vel.vy), ("vel.vz", vel.vz), ("vel.roll_rate", vel.roll_rate), ("vel.yaw_rate", vel.yaw_rate), ("vel.spin_perturbation", vel.spin_perturbation)] {
            check_finite(n, v)?;
        }
        for r in rails {
            for (n, v) in [("rail.dy", r.dy), ("rail.dz", r.dz), ("rail.droll", r.droll), ("rail.vy", r.vy), ("rail.vz", r.vz), ("rail.wroll", r.wroll)] {
                check_finite(n, v)?;
            }
        }
        if vel.speed < 0.0 {
            return Err(ContactError::Config { name: "vel.speed", value: vel.speed, expected: "a forward speed ≥ 0 m/s" });
        }
        let mut out = WheelsetContact::default();
        for side in Side::BOTH {
            // Filled in place (the contact of a wheel is large; no copies).
            self.wheel(side, pose, vel, &rails[side.index()], law, check, &mut out.wheels[side.index()])?;
        }
        Ok(out)
    }

    /// One wheel's contact into `wc` (which must be the default, empty contact).
    #[allow(clippy::too_many_arguments)]
    fn wheel(&self, side: Side, pose: &WheelsetPose, vel: &WheelsetVelocity, rail: &RailState, law: CreepLaw, check: bool, wc: &mut WheelContact) -> Result<(), ContactError> {
        let sg = side.sign();
        let sp = SidePose {
            y: sg * pose.y,
            z: pose.z,
            roll: sg * pose.roll,
            yaw: sg * pose.yaw,
            rail_dy: sg * rail.dy,
            rail_dz: rail.dz,
            rail_droll: sg * rail.droll,
        };
        let found = self.geom.locate(&sp);
        let mut f_tot = [0.0; 3];
        let mut m_tot = [0.0; 3];
        let mut m_rail = [0.0; 3];
        let centre = [0.0, sp.y, self.cfg.r0 + sp.z];
        let rp = self.geom.rail.reference_point;
        let rail_ref = [0.0, self.geom.rail_origin_y + rp[0] + sp.rail_dy, rp[1] + sp.rail_dz];
        // Slots: 0 the deepest tread point, 1 the deepest flange point, 2 a further overlap of either kind.
        let mut slots: [Option<&GeomPoint>; MAX_POINTS] = [None; MAX_POINTS];
        for g in found.iter().flatten() {
            let want = if g.s >= self.cfg.flange_split { 0 } else { 1 };
            let slot = match slots[want] {
                None => want,
                Some(q) if g.penetration > q.penetration => {
                    slots[2] = slots[want];
                    want
                }
                Some(_) => 2,
            };
            slots[slot] = Some(g);
        }
        for (k, g) in slots.iter().enumerate() {
            let Some(g) = *g else { continue };
            let kind = if g.s >= self.cfg.flange_split { PointKind::Tread } else { PointKind::Flange };
            if check && g.penetration > self.cfg.max_penetration {
                return Err(ContactError::Penetration { side: side.name(), kind: kind.name(), penetration_mm: g.penetration * 1e3, max_mm: self.cfg.max_penetration * 1e3 });
            }
            let (pt, f, m, mr) = self.point(sg, kind, g, &sp, vel, rail, law, centre, rail_ref);
            for i in 0..3 {
                f_tot[i] += f[i];
                m_tot[i] += m[i];
                m_rail[i] += mr[i];
            }
            wc.points[k] = Some(pt);
        }
        // Back to the track frame: y components of polar vectors and x, z of moments change sign.
        wc.force_on_wheelset = [f_tot[0], sg * f_tot[1], f_tot[2]];
        wc.moment_on_wheelset = [sg * m_tot[0], m_tot[1], sg * m_tot[2]];
        wc.rail_load = RailLoad { force: [-f_tot[0], -sg * f_tot[1], -f_tot[2]], moment: [sg * m_rail[0], m_rail[1], sg * m_rail[2]] };
        wc.q = f_tot[2];
        wc.y = -sg * f_tot[1];
        Ok(())
    }

    /// Forces at one located point (left-side frame): the point (in the track frame), the force on the
    /// wheelset, its moment about the centre, the moment of the rail load about the rail reference point.
    #[allow(clippy::too_many_arguments)]
    fn point(&self, sg: f64, kind: PointKind, g: &GeomPoint, sp: &SidePose, vel: &WheelsetVelocity, rail: &RailState, law: CreepLaw, centre: [f64; 3], rail_ref: [f64; 3]) -> (ContactPoint, [f64; 3], [f64; 3], [f64; 3]) {
        let n = g.normal;
        let q = g.rail_point;
        // Hertz constants: half the sums of the principal curvatures (convex positive). Wheel
        // circumferential curvature 1/(r√(1+F'²)); the rail is straight.
        let (df, d2f) = g.wheel_slope;
        let (dh, d2h) = g.rail_slope;
        let a_curv = 0.5 / (g.radius * (1.0 + df * df).sqrt());
        let (qw, qr) = (1.0 + df * df, 1.0 + dh * dh);
        let b_wheel = -d2f / (qw * qw.sqrt());
        let b_rail = -d2h / (qr * qr.sqrt());
        // Conformal contacts: the local curvatures may nearly cancel; the overlap's measured width gives
        // the effective constant there (never below the local one).
        let b_local = 0.5 * (b_wheel + b_rail);
        let b_curv = g.lateral_hertz.map_or(b_local, |b| b.max(b_local)).max(1e-4 * a_curv);
        let (kh, a_d, b_d) = self.hertz.at_approach(a_curv, b_curv, self.e_star);
        // Kinematics (left-side frame). Wheelset angular velocity: yaw rate about z, roll rate about the
        // yawed x axis, spin about the axle.
        let (s_yaw, c_yaw) = sp.yaw.sin_cos();
        let (s_roll, c_roll) = sp.roll.sin_cos();
        let axle = [-s_yaw * c_roll, c_yaw * c_roll, s_roll];
        let omega_spin = vel.speed / self.cfg.r0 + vel.spin_perturbation;
        let roll_rate = sg * vel.roll_rate;
        let yaw_rate = sg * vel.yaw_rate;
        let w = [roll_rate * c_yaw + omega_spin * axle[0], roll_rate * s_yaw + omega_spin * axle[1], yaw_rate + omega_spin * axle[2]];
        let rc = [q[0] - centre[0], q[1] - centre[1], q[2] - centre[2]];
        let wxr = cross(w, rc);
        let vw = [vel.speed + wxr[0], sg * vel.vy + wxr[1], vel.vz + wxr[2]];
        let rail_w = sg * rail.wroll;
        let rr = [q[0] - rail_ref[0], q[1] - rail_ref[1], q[2] - rail_ref[2]];
        let vr = [0.0, sg * rail.vy - rail_w * rr[2], rail.vz + rail_w * rr[1]];
        let dv = [vw[0] - vr[0], vw[1] - vr[1], vw[2] - vr[2]];
        let t2 = [0.0, n[2], -n[1]]; // n × x
        let vref = vel.speed.max(self.cfg.min_speed);
        let xi = dv[0] / vref;
        let eta = (dv[1] * t2[1] + dv[2] * t2[2]) / vref;
        let phi = ((w[1] - 0.0) * n[1] + w[2] * n[2] + (w[0] - rail_w) * n[0]) / vref;
        // Normal force: Hertz with optional Hunt–Crossley damping; the approach rate is −Δv·n.
        let d = g.penetration;
        let d_rate = -(dv[1] * n[1] + dv[2] * n[2]);
        let sd = d.sqrt();
        let fn_el = kh * d * sd;
        let fn_ = (fn_el * (1.0 + self.cfg.damping * d_rate)).max(0.0);
        // Semi-axes at the elastic force (∝ Fn_el^(1/3) = ∝ √d).
        let (a, b) = (a_d * sd, b_d * sd);
        let tf = if fn_ > 0.0 {
            let mu = self.cfg.friction;
            let gm = self.cfg.shear_modulus;
            match law {
                CreepLaw::None => TangentialForces { fx: 0.0, fy: 0.0, mz: 0.0 },
                CreepLaw::Table => {
                    let lr = (a / b).ln();
                    self.table.forces_ln(a, b, lr, fn_, mu, gm, self.coefficients.get_ln(lr), xi, eta, phi)
                }
                CreepLaw::Fastsim(bound) => {
                    let inp = FastsimInput { a, b, fn_, mu, g: gm, c: self.coefficients.get(a / b), xi, eta, phi };
                    fastsim(&inp, bound, 40, 40)
                }
                CreepLaw::Polach => polach(a, b, fn_, mu, gm, self.coefficients.get(a / b), xi, eta, phi),
            }
        } else {
            TangentialForces { fx: 0.0, fy: 0.0, mz: 0.0 }
        };
        let f = [tf.fx, fn_ * n[1] + tf.fy * t2[1], fn_ * n[2] + tf.fy * t2[2]];
        let mut m = cross(rc, f);
        let mut mr = cross(rr, [-f[0], -f[1], -f[2]]);
        for i in 0..3 {
            m[i] += tf.mz * n[i];
            mr[i] -= tf.mz * n[i];
        }
        let contact_angle = (-n[1]).atan2(n[2]);
        let pt = ContactPoint {
            kind,
            position: [q[0], sg * q[1], q[2]],
            normal: [n[0], sg * n[1], n[2]],
            penetration: d,
            contact_angle,
            rolling_radius: g.radius,
            rail_y: sg * g.u,
            wheel_y: sg * g.s,
            a,
            b,
            kh,
            normal_force: fn_,
            creepage: [xi, sg * eta, sg * phi],
            tangential_force: [tf.fx, sg * tf.fy],
            spin_moment: sg * tf.mz,
        };
        (pt, f, m, mr)
    }

    /// Height `z` at which one wheel carries `load` (N, vertical force incl. tangential forces if `law`
    /// has them) at the given lateral position, roll and yaw; rails undisplaced.
    pub fn settle_wheel(&self, side: Side, y: f64, roll: f64, yaw: f64, vel: &WheelsetVelocity, load: f64, law: CreepLaw) -> Result<(f64, WheelContact), ContactError> {
        let (z, w) = self.settle_wheel_unchecked(side, y, roll, yaw, vel, load, law)?;
        self.check_equilibrium(side, y, &w)?;
        Ok((z, w))
    }

    fn check_equilibrium(&self, side: Side, y: f64, w: &WheelContact) -> Result<(), ContactError> {
        if let Some(p) = w.points.iter().flatten().find(|p| p.penetration > self.cfg.max_penetration) {
            return Err(ContactError::Equilibrium(format!(
                "{} wheel at y = {y} m: the load is only carried with a penetration of {:.2} mm (limit {:.2} mm) at contact angle {:.2} rad; the wheelset is beyond flange climbing",
                side.name(),
                p.penetration * 1e3,
                self.cfg.max_penetration * 1e3,
                p.contact_angle
            )));
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn settle_wheel_unchecked(&self, side: Side, y: f64, roll: f64, yaw: f64, vel: &WheelsetVelocity, load: f64, law: CreepLaw) -> Result<(f64, WheelContact), ContactError> {
        let rails = [RailState::default(); 2];
        let q_at = |z: f64| -> Result<(f64, WheelContact), ContactError> {
            let pose = WheelsetPose { y, z, roll, yaw };
            let c = self.evaluate_with(&pose, vel, &rails, law, false)?;
            let w = c.wheels[side.index()];
            Ok((w.q - load, w))
        };
        // Bracket: z_hi with q < load (lifted), z_lo with q > load.
        let mut z_hi = 0.002;
        let mut r_hi = q_at(z_hi)?.0;
        let mut tries = 0;
        while r_hi >= 0.0 {
            z_hi += 0.005;
            r_hi = q_at(z_hi)?.0;
            tries += 1;
            if tries > 10 {
                return Err(ContactError::Equilibrium(format!("{} wheel: cannot lift off at y = {y} m", side.name())));
            }
        }
        let mut z_lo = z_hi - 0.001;
        let mut r_lo = q_at(z_lo)?.0;
        tries = 0;
        while r_lo < 0.0 {
            z_hi = z_lo;
            r_hi = r_lo;
            z_lo -= 0.001;
            r_lo = q_at(z_lo)?.0;
            tries += 1;
            if tries > 60 {
                return Err(ContactError::Equilibrium(format!("{} wheel: load {load} N not reached at y = {y} m", side.name())));
            }
        }
        // Illinois (regula falsi) on the residual, with a bisection every fourth step so that a residual
        // that jumps (a contact switching between tread and flange) still closes the bracket.
        let mut side_kept = 0;
        for it in 0..200 {
            let z = if it % 4 == 3 { 0.5 * (z_hi + z_lo) } else { z_hi - r_hi * (z_hi - z_lo) / (r_hi - r_lo) };
            let (r, w) = q_at(z)?;
            if r.abs() < 1e-7 * load.abs().max(1.0) || (z_hi - z_lo).abs() < 1e-12 {
                return Ok((z, w));
            }
            if r < 0.0 {
                z_hi = z;
                r_hi = r;
                if side_kept == -1 {
                    r_lo *= 0.5;
                }
                side_kept = -1;
            } else {
                z_lo = z;
                r_lo = r;
                if side_kept == 1 {
                    r_hi *= 0.5;
                }
                side_kept = 1;
            }
        }
        Err(ContactError::Equilibrium(format!("{} wheel: height search did not converge at y = {y} m", side.name())))
    }

    /// Equilibrium of the wheelset under `load` per wheel (N) at lateral shift `y` and yaw: the height
    /// and roll at which both wheels carry the same vertical load (each wheel's own equilibrium height
    /// must agree, the wheelset being rigid). `law` decides whether tangential forces take part.
    pub fn settle(&self, y: f64, yaw: f64, vel: &WheelsetVelocity, load: f64, law: CreepLaw) -> Result<Equilibrium, ContactError> {
        let mismatch = |roll: f64| -> Result<(f64, f64), ContactError> {
            let (zl, _) = self.settle_wheel_unchecked(Side::Left, y, roll, yaw, vel, load, law)?;
            let (zr, _) = self.settle_wheel_unchecked(Side::Right, y, roll, yaw, vel, load, law)?;
            Ok((zl - zr, 0.5 * (zl + zr)))
        };
        // Bracket the roll: the left wheel's height falls as the wheelset rolls positive (left side up
        // means the left wheel must come down to touch).
        let (mut a, mut b) = (-0.002, 0.002);
        let (mut fa, mut fb) = (mismatch(a)?.0, mismatch(b)?.0);
        let mut k = 0;
        while fa * fb > 0.0 {
            a *= 2.0;
            b *= 2.0;
            fa = mismatch(a)?.0;
            fb = mismatch(b)?.0;
            k += 1;
            if k > 4 {
                return Err(ContactError::Equilibrium(format!("roll not bracketed at y = {y} m")));
            }
        }
        let mut roll = 0.0;
        for _ in 0..80 {
            roll = 0.5 * (a + b);
            let (f, _) = mismatch(roll)?;
            if f == 0.0 || (b - a) < 1e-10 {
                break;
            }
            if f * fa < 0.0 {
                b = roll;
            } else {
                a = roll;
                fa = f;
            }
        }
        let (_, z) = mismatch(roll)?;
        let pose = WheelsetPose { y, z, roll, yaw };
        let contact = self.evaluate_with(&pose, vel, &[RailState::default(); 2], law, false)?;
        for side in Side::BOTH {
            self.check_equilibrium(side, y, &contact.wheels[side.index()])?;
        }
        Ok(Equilibrium { pose, contact })
    }

    /// Rolling-radius difference `r_left − r_right` (m) at lateral shift `y`, settled under `load` with
    /// normal forces only, from each wheel's main contact point.
    pub fn rolling_radius_difference(&self, y: f64, yaw: f64, load: f64) -> Result<f64, ContactError> {
        let vel = WheelsetVelocity { speed: 1.0, ..Default::default() };
        let eq = self.settle(y, yaw, &vel, load, CreepLaw::None)?;
        let r = |i: usize| eq.contact.wheels[i].main_point().map(|p| p.rolling_radius).ok_or_else(|| ContactError::Equilibrium(format!("no contact at y = {y} m")));
        Ok(r(0)? - r(1)?)
    }
}

fn embedded_table() -> Result<Arc<CreepTable>, ContactError> {
    use std::sync::OnceLock;
    static TABLE: OnceLock<Result<Arc<CreepTable>, String>> = OnceLock::new();
    TABLE
        .get_or_init(|| CreepTable::parse("resources/contact/creep_table.txt (embedded)", EMBEDDED_CREEP_TABLE).map(Arc::new).map_err(|e| e.to_string()))
        .clone()
        .map_err(|problem| ContactError::Table { origin: "resources/contact/creep_table.txt (embedded)".into(), line: 0, problem })
}

/// Equivalent conicity for amplitude `amplitude` (m) from a rolling-radius-difference function
/// `dr(y)` sampled at `ys` (m, increasing, covering ±amplitude), by the harmonic (regression) method of
/// EN 15302: the least-squares slope of Δr against y over one period of the sinusoidal motion
/// `y = ŷ·sin θ`, sampled uniformly in θ, is `2·tan γe`.
pub fn equivalent_conicity(ys: &[f64], dr: &[f64], amplitude: f64) -> Option<f64> {
    if ys.len() < 2 || ys[0] > -amplitude || ys[ys.len() - 1] < amplitude || amplitude <= 0.0 {
        return None;
    }
    let interp = |y: f64| {
        let i = ys.partition_point(|&v| v <= y).clamp(1, ys.len() - 1);
        let t = (y - ys[i - 1]) / (ys[i] - ys[i - 1]);
        dr[i - 1] + t * (dr[i] - dr[i - 1])
    };
    let n = 720;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for k in 0..n {
        let th = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
        let y = amplitude * th.sin();
        sxy += y * interp(y);
        sxx += y * y;
    }
    Some(sxy / sxx / 2.0)
}
