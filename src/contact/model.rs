//! The contact model: configuration → profiles and tables; one evaluation per wheelset; equilibrium
//! searches and the equivalent conicity.

use super::geometry::{Frame, NodeOverlap, NodeSink, PoseTrig, SidePose, WheelRailGeometry};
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
    stiffness: StripStiffness,
    e_star: f64,
}

/// Most overlap regions accumulated per wheel (a further one is added to the last).
const MAX_REGIONS: usize = 8;

/// Floor of the lateral Hertz constant relative to the rolling one, `B ≥ B_FLOOR·A`, for the strip
/// stiffness and the ellipse of conformal zones (where the local curvatures nearly cancel or the pair is
/// concave). The strip stiffness varies as `(B/A)^(1/4)` times a slowly varying ellipse factor there, so
/// the floor changes it little (docs/contact.md gives the figures).
pub const B_FLOOR: f64 = 0.1;

/// Stiffness of a strip of the wheel profile per unit overlap area (Pa), `k = ¾·Kh(A, B)·√B`: for a
/// lateral overlap profile `d − B·t²`, `∫(d − B·t²)⁺ dt = (4/3)·d^1.5/√B`, so `Σ k·o·Δℓ = Kh·d^1.5`, the
/// Hertz force. `Kh` scales as `(curvature)^−½`, so `k` depends on the ratio `B/A` only (times E*); it is
/// tabulated against `x = B/(A+B)` (one division per look-up, no roots; `B` floored at [`B_FLOOR`]·A, so
/// `x ≥ 1/11`, away from the `k ∝ B^¼` root at `B → 0`) up to `B/A = 100` (1 601 nodes to `B/A = 1000`,
/// so that the natural end condition's error has died out where the spline is used). Beyond, where
/// `k ∝ (B/A)^¼ ∝ (1 − x)^−¼`, a second spline carries `k·z` against `z = (1 − x)^¼` up to `B/A = 1e5`
/// (the Hertz table's range), shifted to meet the first at `B/A = 100` (continuous; the shift is below
/// 1e-7 of `k`). Both are within 1e-6 of the Hertz table.
#[derive(Debug, Clone)]
pub struct StripStiffness {
    spline: crate::profile::UniformSpline,
    x_min: f64,
    x_max: f64,
    /// `k·z` against `z = (1 − x)^¼` for `x > x_max`, and its shift.
    far: crate::profile::UniformSpline,
    z_min: f64,
    shift: f64,
}

/// Largest `B/A` of the strip-stiffness spline in `B/(A+B)` ([`StripStiffness`]).
const STIFFNESS_SPLINE_RATIO: f64 = 100.0;

impl StripStiffness {
    /// Tabulates `k` for `E*` (Pa) with the given Hertz table.
    pub fn new(hertz: &HertzTable, e_star: f64) -> Self {
        let x_of = |ratio: f64| ratio / (1.0 + ratio);
        let x_min = x_of(B_FLOOR);
        let x_max = x_of(STIFFNESS_SPLINE_RATIO);
        let x_end = x_of(10.0 * STIFFNESS_SPLINE_RATIO);
        // With A = 1, B = x/(1 − x).
        let exact = |x: f64| {
            let b = x / (1.0 - x);
            0.75 * hertz.at_approach(1.0, b, e_star).0 * b.sqrt()
        };
        let n = 1601;
        let h = (x_end - x_min) / (n - 1) as f64;
        let ks = (0..n).map(|i| exact(x_min + h * i as f64)).collect();
        let spline = crate::profile::UniformSpline::natural(x_min, h, ks);
        // The far spline in z = (1 − x)^¼ = (1 + B/A)^−¼, from B/A = 1e5 to 10 (overlapping the first).
        let z_of = |ratio: f64| (1.0 + ratio).powf(-0.25);
        let (z_min, z_max) = (z_of(1.0 / HertzTable::MIN_RATIO), z_of(10.0));
        let m = 801;
        let hz = (z_max - z_min) / (m - 1) as f64;
        let gs = (0..m)
            .map(|i| {
                let z = z_min + hz * i as f64;
                z * exact(1.0 - z.powi(4))
            })
            .collect();
        let far = crate::profile::UniformSpline::natural(z_min, hz, gs);
        let z_c = (1.0 - x_max).sqrt().sqrt();
        let shift = spline.value(x_max) - far.value(z_c) / z_c;
        Self { spline, x_min, x_max, far, z_min, shift }
    }

    /// `k` (Pa) for the Hertz constants `a_curv` (> 0) and `b_curv` (any sign, floored), 1/m.
    #[inline(always)]
    pub fn at(&self, a_curv: f64, b_curv: f64) -> f64 {
        let floor = B_FLOOR * a_curv;
        // (`max` without the NaN case: the inputs are finite.)
        let b = if b_curv > floor { b_curv } else { floor };
        let x = b / (a_curv + b);
        if x <= self.x_max {
            self.spline.value(if x > self.x_min { x } else { self.x_min })
        } else {
            self.beyond(x)
        }
    }

    /// `k` beyond the first spline (`B/A` > 100), from the far spline.
    #[cold]
    fn beyond(&self, x: f64) -> f64 {
        let z = (1.0 - x).sqrt().sqrt().max(self.z_min);
        self.far.value(z) / z + self.shift
    }
}

/// Sums over the nodes of one overlap region (left-side frame).
#[derive(Debug, Clone, Copy, Default)]
struct Region {
    /// Normal force on the wheel (with damping), N.
    f: [f64; 3],
    /// Elastic part, N.
    fel: [f64; 3],
    /// Moment of `f` about the wheelset centre, N·m.
    m: [f64; 3],
    /// Weight Σ o^2.5 and the weighted sums of the rail point, s, u, radius, A, B.
    w: f64,
    wq: [f64; 3],
    ws: f64,
    wu: f64,
    wr: f64,
    wa: f64,
    wb: f64,
    /// Σ area, Σ area·ℓ, Σ area·ℓ² (spread of the overlap along the profile).
    area: f64,
    area_l: f64,
    area_l2: f64,
    /// Largest overlap, m.
    omax: f64,
}

/// A split of a region at its deepest waist (a local minimum of the overlap between two lobes): the
/// part before the waist, the largest overlap after it, and the blending weight β = (overlap at the
/// waist)/(smaller of the two lobes' peaks) ∈ [0, 1). The region's creep forces are
/// `(1 − β)·(T(left) + T(right)) + β·T(whole)`: at β = 0 (the lobes just touch) they are the two separate
/// patches' forces, at β → 1 (the waist fills up and vanishes) the single patch's: continuous when lobes
/// merge or split.
#[derive(Debug, Clone, Copy, Default)]
struct Split {
    left: Region,
    right_omax: f64,
    beta: f64,
}

/// A candidate waist while a region is streamed.
#[derive(Debug, Clone, Copy, Default)]
struct Snap {
    prefix: Region,
    o_min: f64,
    max_left: f64,
    max_right: f64,
}

/// A region's patch: normal, reference point, profile coordinates, ellipse, creepages, creep forces.
struct Patch {
    n: [f64; 3],
    q: [f64; 3],
    s_c: f64,
    u_c: f64,
    radius: f64,
    a: f64,
    b: f64,
    kh: f64,
    creepage: (f64, f64, f64),
    /// Creep force on the wheel, N, and its moment about the wheelset centre (with the spin moment), N·m.
    ft: [f64; 3],
    mt: [f64; 3],
}

/// Candidate waists kept per region (the deepest).
const SNAPS: usize = 3;
/// Blending weights above this are taken as 1 (a shallow ripple of one patch; the difference is at most
/// 0.1 % of the difference between the split and the whole patch's creep forces).
const BETA_WHOLE: f64 = 0.999;

/// Waist tracking of the region being streamed.
#[derive(Debug, Clone, Copy, Default)]
struct Waists {
    region: usize,
    snaps: [Snap; SNAPS],
    n: usize,
    tent: Region,
    tent_max_left: f64,
    prev_o: f64,
    prev_desc: bool,
    max_so_far: f64,
}

impl Waists {
    /// Starts tracking region `region`.
    #[inline(always)]
    fn reset(&mut self, region: usize) {
        self.region = region;
        self.n = 0;
        self.tent_max_left = 0.0;
        self.prev_o = 0.0;
        self.prev_desc = false;
        self.max_so_far = 0.0;
    }

    /// A node with overlap `o` of the region arrives (`o_next`: the next node's overlap, −∞ off the
    /// walk); `acc` is the region's sum before it.
    #[inline(always)]
    fn node(&mut self, o: f64, o_next: f64, acc: &Region) {
        if self.prev_desc && o >= self.prev_o {
            // The previous node was a local minimum of the overlap: a candidate waist (the part before
            // it is the left lobe).
            let snap = Snap { prefix: self.tent, o_min: self.prev_o, max_left: self.tent_max_left, max_right: o };
            if self.n < SNAPS {
                self.snaps[self.n] = snap;
                self.n += 1;
            } else {
                let (mut k_max, mut o_max) = (0, f64::MIN);
                for (k, sn) in self.snaps.iter().enumerate() {
                    if sn.o_min > o_max {
                        (k_max, o_max) = (k, sn.o_min);
                    }
                }
                if snap.o_min < o_max {
                    self.snaps[k_max] = snap;
                }
            }
        }
        for sn in self.snaps.iter_mut().take(self.n) {
            if o > sn.max_right {
                sn.max_right = o;
            }
        }
        let desc = self.max_so_far > 0.0 && o < self.prev_o;
        if desc {
            // The prefix is kept only where the next node shows this one to be a local minimum, the
            // only case in which it is read (the copy is large).
            if o_next >= o {
                self.tent = *acc;
            }
            self.tent_max_left = self.max_so_far;
        }
        self.prev_o = o;
        self.prev_desc = desc;
        if o > self.max_so_far {
            self.max_so_far = o;
        }
    }

    /// The region is complete: its split at the deepest waist (smallest β), if any.
    fn split(&self) -> Option<Split> {
        let mut best: Option<Split> = None;
        for sn in self.snaps.iter().take(self.n) {
            let beta = sn.o_min / sn.max_left.min(sn.max_right);
            if beta < BETA_WHOLE && best.is_none_or(|b| beta < b.beta) {
                best = Some(Split { left: sn.prefix, right_omax: sn.max_right, beta });
            }
        }
        best
    }
}

impl Region {
    fn minus(&self, o: &Region) -> Region {
        let mut r = *self;
        for i in 0..3 {
            r.f[i] -= o.f[i];
            r.fel[i] -= o.fel[i];
            r.m[i] -= o.m[i];
            r.wq[i] -= o.wq[i];
        }
        r.w -= o.w;
        r.ws -= o.ws;
        r.wu -= o.wu;
        r.wr -= o.wr;
        r.wa -= o.wa;
        r.wb -= o.wb;
        r.area -= o.area;
        r.area_l -= o.area_l;
        r.area_l2 -= o.area_l2;
        r
    }

    fn absorb(&mut self, o: &Region) {
        for i in 0..3 {
            self.f[i] += o.f[i];
            self.fel[i] += o.fel[i];
            self.m[i] += o.m[i];
            self.wq[i] += o.wq[i];
        }
        self.w += o.w;
        self.ws += o.ws;
        self.wu += o.wu;
        self.wr += o.wr;
        self.wa += o.wa;
        self.wb += o.wb;
        self.area += o.area;
        self.area_l += o.area_l;
        self.area_l2 += o.area_l2;
        self.omax = self.omax.max(o.omax);
    }
}

/// What one wheel's evaluation needs ([`ContactModel::wheel`]).
struct WheelInput<'a> {
    side: Side,
    pose: &'a WheelsetPose,
    vel: &'a WheelsetVelocity,
    rail: &'a RailState,
    law: CreepLaw,
    /// Whether the penetration limit is checked.
    check: bool,
}

/// The first stage of a wheel's evaluation: the pose mirrored onto the left side, the wheelset's and the
/// rail's frames, the rigid-body velocities (one set of roll and yaw sines and cosines for all).
struct WheelFrames {
    sg: f64,
    pose: SidePose,
    frame: Frame,
    centre: [f64; 3],
    kin: Kinematics,
}

impl WheelFrames {
    #[inline]
    fn new(model: &ContactModel, inp: &WheelInput) -> Self {
        let (pose, rail) = (inp.pose, inp.rail);
        let sg = inp.side.sign();
        let sp = SidePose {
            y: sg * pose.y,
            z: pose.z,
            roll: sg * pose.roll,
            yaw: sg * pose.yaw,
            rail_dy: sg * rail.dy,
            rail_dz: rail.dz,
            rail_droll: sg * rail.droll,
        };
        let trig = PoseTrig::new(&sp);
        let frame = model.geom.frame_with(&sp, &trig);
        let centre = [0.0, sp.y, model.cfg.r0 + sp.z];
        let rp = model.geom.rail.reference_point;
        let rail_ref = [0.0, model.geom.rail_origin_y + rp[0] + sp.rail_dy, rp[1] + sp.rail_dz];
        let kin = Kinematics::new(sg, &trig, inp.vel, rail, model.cfg.r0, centre, rail_ref);
        Self { sg, pose: sp, frame, centre, kin }
    }
}

/// The strip sums of one wheel: the regions, their splits at a waist, the deepest overlap and its `s`.
struct StripSums {
    regs: [Region; MAX_REGIONS],
    splits: [Option<Split>; MAX_REGIONS],
    n_regs: usize,
    deepest: (f64, f64),
}

/// The strip sums being formed while the walk streams the overlapping nodes past
/// ([`ContactModel::strip_sums`]).
struct Sums<'a> {
    model: &'a ContactModel,
    kin: &'a Kinematics,
    centre: [f64; 3],
    chi: f64,
    waists: Waists,
    out: &'a mut StripSums,
}

impl NodeSink for Sums<'_> {
    #[inline(always)]
    fn node(&mut self, nd: &NodeOverlap) {
        let (kin, centre, chi) = (self.kin, self.centre, self.chi);
        let waists = &mut self.waists;
        let out = &mut *self.out;
        let r = nd.region.min(MAX_REGIONS - 1);
        if nd.region != waists.region || out.n_regs == 0 {
            if out.n_regs > 0 && waists.region < MAX_REGIONS - 1 {
                out.splits[waists.region] = waists.split();
            }
            // (The candidates and the tentative prefix are read only once written in this region.)
            waists.reset(nd.region);
        }
        out.n_regs = out.n_regs.max(r + 1);
        let acc = &mut out.regs[r];
        waists.node(nd.overlap, nd.next_overlap, acc);
        let k = self.model.stiffness.at(nd.a_curv, nd.b_curv);
        let fel = k * nd.area;
        let q = nd.rail_point;
        let n = nd.normal;
        // The elastic force along the normal at the centre of the node's share (`area·n + turn·τ`, τ the
        // normal turned by +90°, see `NodeOverlap::turn`), in the cross-section (no x component).
        let ke = k * nd.turn;
        let fe = [fel * n[1] - ke * n[2], fel * n[2] + ke * n[1]];
        let f = if chi > 0.0 {
            let dv = kin.slip(q);
            let rate = -(dv[1] * n[1] + dv[2] * n[2]);
            let g = (1.0 + chi * rate).max(0.0);
            [g * fe[0], g * fe[1]]
        } else {
            fe
        };
        // The moment about the centre is the cross product with the zero x component written out.
        let rc = [q[0] - centre[0], q[1] - centre[1], q[2] - centre[2]];
        let m = [rc[1] * f[1] - rc[2] * f[0], -(rc[0] * f[1]), rc[0] * f[0]];
        let o = nd.overlap;
        // The reference point's weight and its first moment along the profile (see `NodeOverlap::weight`).
        let (w, wm) = (nd.weight, nd.weight_moment);
        let dq = nd.rail_tangent;
        acc.f[1] += f[0];
        acc.f[2] += f[1];
        for i in 0..3 {
            acc.m[i] += m[i];
            acc.wq[i] += w * q[i] + wm * dq[i];
        }
        acc.fel[1] += fe[0];
        acc.fel[2] += fe[1];
        acc.w += w;
        // (dS/dℓ, the rail coordinate as S, the radius r0 + F(S).)
        let ms = wm * nd.ds_dl;
        acc.ws += w * nd.s + ms;
        acc.wu += w * nd.u + ms;
        acc.wr += w * nd.radius + ms * nd.wheel_slope.0;
        acc.wa += w * nd.a_curv;
        acc.wb += w * nd.b_curv;
        acc.area += nd.area;
        acc.area_l += nd.area * nd.arc;
        acc.area_l2 += nd.area * nd.arc * nd.arc;
        // (`max` without the NaN case, here and below: the overlaps are finite.)
        if o > acc.omax {
            acc.omax = o;
        }
        if o > out.deepest.0 {
            out.deepest = (o, nd.s);
        }
    }
}

/// Rigid-body velocities of the wheelset and the rail (left-side frame).
struct Kinematics {
    /// Wheelset angular velocity, rad/s.
    w: [f64; 3],
    /// Wheelset centre velocity, m/s.
    v: [f64; 3],
    centre: [f64; 3],
    rail_w: f64,
    rail_v: [f64; 2],
    rail_ref: [f64; 3],
    speed: f64,
}

impl Kinematics {
    fn new(sg: f64, trig: &PoseTrig, vel: &WheelsetVelocity, rail: &RailState, r0: f64, centre: [f64; 3], rail_ref: [f64; 3]) -> Self {
        // Wheelset angular velocity: yaw rate about z, roll rate about the yawed x axis, spin about the axle.
        let (s_yaw, c_yaw) = trig.yaw;
        let (s_roll, c_roll) = trig.roll;
        let axle = [-s_yaw * c_roll, c_yaw * c_roll, s_roll];
        let omega_spin = vel.speed / r0 + vel.spin_perturbation;
        let roll_rate = sg * vel.roll_rate;
        let yaw_rate = sg * vel.yaw_rate;
        let w = [roll_rate * c_yaw + omega_spin * axle[0], roll_rate * s_yaw + omega_spin * axle[1], yaw_rate + omega_spin * axle[2]];
        Self { w, v: [vel.speed, sg * vel.vy, vel.vz], centre, rail_w: sg * rail.wroll, rail_v: [sg * rail.vy, rail.vz], rail_ref, speed: vel.speed }
    }

    /// Velocity of the wheel material relative to the rail material at `q`, m/s.
    #[inline(always)]
    fn slip(&self, q: [f64; 3]) -> [f64; 3] {
        let rc = [q[0] - self.centre[0], q[1] - self.centre[1], q[2] - self.centre[2]];
        let wxr = cross(self.w, rc);
        let rr = [q[1] - self.rail_ref[1], q[2] - self.rail_ref[2]];
        let vr = [0.0, self.rail_v[0] - self.rail_w * rr[1], self.rail_v[1] + self.rail_w * rr[0]];
        [self.v[0] + wxr[0] - vr[0], self.v[1] + wxr[1] - vr[1], self.v[2] + wxr[2] - vr[2]]
    }

    /// Creepages ξ, η (1) and φ (1/m) at `q` with normal `n`.
    fn creepages(&self, q: [f64; 3], n: [f64; 3], min_speed: f64) -> (f64, f64, f64) {
        let dv = self.slip(q);
        let t2 = [0.0, n[2], -n[1]];
        let vref = self.speed.max(min_speed);
        let xi = dv[0] / vref;
        let eta = (dv[1] * t2[1] + dv[2] * t2[2]) / vref;
        let phi = (self.w[1] * n[1] + self.w[2] * n[2] + (self.w[0] - self.rail_w) * n[0]) / vref;
        (xi, eta, phi)
    }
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
        let hertz = HertzTable::new();
        let stiffness = StripStiffness::new(&hertz, cfg.shear_modulus / (1.0 - cfg.poisson));
        Ok(Self {
            cfg: cfg.clone(),
            geom,
            hertz,
            table,
            coefficients: CreepCoefficientsCache::new(cfg.poisson),
            stiffness,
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
            let inp = WheelInput { side, pose, vel, rail: &rails[side.index()], law, check };
            self.wheel(&inp, &mut out.wheels[side.index()])?;
        }
        Ok(out)
    }

    /// One wheel's contact into `wc` (which must be the default, empty contact), in the stages of the
    /// pipeline: profiles and frames of the mirrored pose ([`WheelFrames::new`]) → locate the overlap and
    /// form the undeformed distance at every node of the grid, summed strip by strip into regions
    /// ([`ContactModel::strip_sums`]) → at most [`MAX_POINTS`] regions ([`ContactModel::reported_regions`])
    /// → per region the creepages and creep forces ([`ContactModel::point`]) → the wheel's force, moment
    /// and rail load ([`ContactModel::assemble`]).
    fn wheel(&self, inp: &WheelInput, wc: &mut WheelContact) -> Result<(), ContactError> {
        let wf = WheelFrames::new(self, inp);
        let mut sums = StripSums { regs: [Region::default(); MAX_REGIONS], splits: [None; MAX_REGIONS], n_regs: 0, deepest: (0.0, 0.0) };
        self.strip_sums(&wf, &mut sums);
        if inp.check && sums.deepest.0 > self.cfg.max_penetration {
            let kind = if sums.deepest.1 >= self.cfg.flange_split { PointKind::Tread } else { PointKind::Flange };
            return Err(ContactError::Penetration { side: inp.side.name(), kind: kind.name(), penetration_mm: sums.deepest.0 * 1e3, max_mm: self.cfg.max_penetration * 1e3 });
        }
        let n_list = self.reported_regions(&mut sums);
        self.assemble(&wf, inp.law, &sums.regs[..n_list], &sums.splits[..n_list], wc);
        Ok(())
    }

    /// Locate and undeformed distance: the overlapping nodes of the wheel-profile grid
    /// (`WheelRailGeometry::overlaps`), summed into their regions. Node `i` carries
    /// `k_i·area_i·(1 + χ·ḋ_i)` along its rail normal, `k_i` the strip stiffness of [`StripStiffness`]
    /// (calibrated so that one Hertzian overlap carries exactly `Kh·d^1.5`); force, moment about the
    /// wheelset centre and the weighted sums of the reference point are sums over the nodes, so they are
    /// continuous in the pose and the rail state. Waists are tracked while the nodes stream past.
    /// `out` must be empty (no regions).
    fn strip_sums(&self, wf: &WheelFrames, out: &mut StripSums) {
        let mut sink = Sums { model: self, kin: &wf.kin, centre: wf.centre, chi: self.cfg.damping, waists: Waists::default(), out };
        self.geom.overlaps_in(&wf.frame, &wf.pose, false, &mut sink);
        let (waists, out) = (sink.waists, sink.out);
        if out.n_regs > 0 && waists.region < MAX_REGIONS - 1 {
            out.splits[waists.region] = waists.split();
        }
    }

    /// The regions that carry force (every node's damped force clamped at zero is no contact), at most
    /// [`MAX_POINTS`]: the region with the smallest force joins its nearer neighbour (sums add, so the
    /// normal forces and moments are unchanged; only the creep forces are computed for the joint region).
    /// They are compacted in place to the front of `sums` (no copies of the region array); returns their
    /// number.
    fn reported_regions(&self, sums: &mut StripSums) -> usize {
        let mut n_list = 0;
        for k in 0..sums.n_regs {
            let r = &sums.regs[k];
            if r.f[1] != 0.0 || r.f[2] != 0.0 {
                if k != n_list {
                    sums.regs[n_list] = sums.regs[k];
                    sums.splits[n_list] = sums.splits[k];
                }
                n_list += 1;
            }
        }
        let (regs, splits) = (&mut sums.regs, &mut sums.splits);
        while n_list > MAX_POINTS {
            let fm = |r: &Region| r.f[1].hypot(r.f[2]);
            let (mut i_min, mut f_min) = (0, f64::INFINITY);
            for (i, r) in regs.iter().take(n_list).enumerate() {
                if fm(r) < f_min {
                    (i_min, f_min) = (i, fm(r));
                }
            }
            let sc = |r: &Region| r.ws / r.w;
            let j = if i_min == 0 {
                1
            } else if i_min == n_list - 1 || (sc(&regs[i_min]) - sc(&regs[i_min - 1])).abs() <= (sc(&regs[i_min + 1]) - sc(&regs[i_min])).abs() {
                i_min - 1
            } else {
                i_min + 1
            };
            // The joint region keeps the two parts' creep forces (β = 0), as while they were reported
            // separately.
            let (left, right) = if j < i_min { (regs[j], regs[i_min]) } else { (regs[i_min], regs[j]) };
            let mut joint = left;
            joint.absorb(&right);
            regs[j] = joint;
            splits[j] = Some(Split { left, right_omax: right.omax, beta: 0.0 });
            for i in i_min..n_list - 1 {
                regs[i] = regs[i + 1];
                splits[i] = splits[i + 1];
            }
            n_list -= 1;
        }
        n_list
    }

    /// Creepage and forces: each reported region as a contact point with its creep forces, in its slot
    /// (0 the tread point with the largest normal force, 1 the flange point with the largest, 2 or any
    /// free slot the others); the wheel's force and moment, and the rail load (the opposite force, its
    /// moment about the rail reference point), mapped back to the track frame.
    fn assemble(&self, wf: &WheelFrames, law: CreepLaw, regs: &[Region], splits: &[Option<Split>], wc: &mut WheelContact) {
        let (sg, centre, rail_ref) = (wf.sg, wf.centre, wf.kin.rail_ref);
        let mut f_tot = [0.0; 3];
        let mut m_tot = [0.0; 3];
        let mut pts: [Option<ContactPoint>; MAX_POINTS] = [None; MAX_POINTS];
        for (k, (r, split)) in regs.iter().zip(splits).enumerate() {
            let (pt, f, m) = self.point(sg, r, split.as_ref(), &wf.kin, law, centre);
            for i in 0..3 {
                f_tot[i] += f[i];
                m_tot[i] += m[i];
            }
            pts[k] = Some(pt);
        }
        let n_list = regs.len();
        let mut order: [usize; MAX_POINTS] = [0, 1, 2];
        order[..n_list].sort_by(|&a, &b| {
            let (p, q) = (pts[a].as_ref().unwrap(), pts[b].as_ref().unwrap());
            q.normal_force.total_cmp(&p.normal_force)
        });
        for &k in order.iter().take(n_list) {
            let p = pts[k].take().unwrap();
            let want = if p.kind == PointKind::Tread { 0 } else { 1 };
            let slot = [want, 2, 1 - want].into_iter().find(|&s| wc.points[s].is_none()).unwrap_or(2);
            wc.points[slot] = Some(p);
        }
        let d = [centre[0] - rail_ref[0], centre[1] - rail_ref[1], centre[2] - rail_ref[2]];
        let dm = cross(d, f_tot);
        let m_rail = [-(m_tot[0] + dm[0]), -(m_tot[1] + dm[1]), -(m_tot[2] + dm[2])];
        // Back to the track frame: y components of polar vectors and x, z of moments change sign.
        wc.force_on_wheelset = [f_tot[0], sg * f_tot[1], f_tot[2]];
        wc.moment_on_wheelset = [sg * m_tot[0], m_tot[1], sg * m_tot[2]];
        wc.rail_load = RailLoad { force: [-f_tot[0], -sg * f_tot[1], -f_tot[2]], moment: [sg * m_rail[0], m_rail[1], sg * m_rail[2]] };
        wc.q = f_tot[2];
        wc.y = -sg * f_tot[1];
    }

    /// One region as a contact point (left-side frame): the point (in the track frame), the force on
    /// the wheelset (normal sum plus creep forces) and its moment about the centre. A region with a
    /// waist blends its creep forces between its two lobes and the whole (see [`Split`]).
    fn point(&self, sg: f64, r: &Region, split: Option<&Split>, kin: &Kinematics, law: CreepLaw, centre: [f64; 3]) -> (ContactPoint, [f64; 3], [f64; 3]) {
        let whole = self.patch(r, kin, law, centre);
        let (mut ft, mut mt) = (whole.ft, whole.mt);
        if let Some(sp) = split {
            let mut right = r.minus(&sp.left);
            right.omax = sp.right_omax;
            let (mut fs, mut ms) = ([0.0; 3], [0.0; 3]);
            for part in [&sp.left, &right] {
                if part.w > 0.0 && part.area > 0.0 && part.f[1].hypot(part.f[2]) > 0.0 {
                    let p = self.patch(part, kin, law, centre);
                    for i in 0..3 {
                        fs[i] += p.ft[i];
                        ms[i] += p.mt[i];
                    }
                }
            }
            let b = sp.beta;
            for i in 0..3 {
                ft[i] = (1.0 - b) * fs[i] + b * ft[i];
                mt[i] = (1.0 - b) * ms[i] + b * mt[i];
            }
        }
        let n = whole.n;
        let t2 = [0.0, n[2], -n[1]];
        let f = [ft[0] + r.f[0], ft[1] + r.f[1], ft[2] + r.f[2]];
        let m = [r.m[0] + mt[0], r.m[1] + mt[1], r.m[2] + mt[2]];
        // Reported: the force in the region's frame (normal, x, t2), and the point and the couple about
        // the normal that reproduce force and moment exactly: with ρ the arm from the centre,
        // ρ × F + s·n = M gives s = M·F/(n·F) and ρ on the line ρ₀ + λF, ρ₀ = F × (M − s·n)/|F|², taken
        // nearest to the region's point (without creep forces: that point itself).
        let fnorm = f[1] * n[1] + f[2] * n[2];
        let f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        let spin = (m[0] * f[0] + m[1] * f[1] + m[2] * f[2]) / fnorm;
        let v = [m[0] - spin * n[0], m[1] - spin * n[1], m[2] - spin * n[2]];
        let rho0 = cross(f, v);
        let rho0 = [rho0[0] / f2, rho0[1] / f2, rho0[2] / f2];
        let dq = [whole.q[0] - centre[0] - rho0[0], whole.q[1] - centre[1] - rho0[1], whole.q[2] - centre[2] - rho0[2]];
        let lambda = (dq[0] * f[0] + dq[1] * f[1] + dq[2] * f[2]) / f2;
        let q = [centre[0] + rho0[0] + lambda * f[0], centre[1] + rho0[1] + lambda * f[1], centre[2] + rho0[2] + lambda * f[2]];
        let kind = if whole.s_c >= self.cfg.flange_split { PointKind::Tread } else { PointKind::Flange };
        let contact_angle = (-n[1]).atan2(n[2]);
        let (xi, eta, phi) = whole.creepage;
        let pt = ContactPoint {
            kind,
            position: [q[0], sg * q[1], q[2]],
            normal: [n[0], sg * n[1], n[2]],
            penetration: r.omax,
            contact_angle,
            rolling_radius: whole.radius,
            rail_y: sg * whole.u_c,
            wheel_y: sg * whole.s_c,
            a: whole.a,
            b: whole.b,
            kh: whole.kh,
            normal_force: fnorm,
            creepage: [xi, sg * eta, sg * phi],
            tangential_force: [f[0], sg * (f[1] * t2[1] + f[2] * t2[2])],
            spin_moment: sg * spin,
        };
        (pt, f, m)
    }

    /// The contact patch of a region (left-side frame): normal, reference point, Hertz ellipse,
    /// creepages there and the creep forces with their moment about the centre.
    fn patch(&self, r: &Region, kin: &Kinematics, law: CreepLaw, centre: [f64; 3]) -> Patch {
        let fmag = r.f[1].hypot(r.f[2]);
        let n = [0.0, r.f[1] / fmag, r.f[2] / fmag];
        let t2 = [0.0, n[2], -n[1]]; // n × x
        // The (overlap)^2.5-weighted centre (CONTACT's reference point), moved within the contact plane
        // onto the line of action of the summed normal force.
        let inv_w = 1.0 / r.w;
        let rc = [r.wq[0] * inv_w, r.wq[1] * inv_w, r.wq[2] * inv_w];
        let arm = [rc[0] - centre[0], rc[1] - centre[1], rc[2] - centre[2]];
        let mc = cross(arm, r.f);
        let r0 = [r.m[0] - mc[0], r.m[1] - mc[1], r.m[2] - mc[2]];
        let alpha = -(r0[1] * t2[1] + r0[2] * t2[2]) / fmag;
        let beta = r0[0] / fmag;
        let q = [rc[0] + alpha, rc[1] + beta * t2[1], rc[2] + beta * t2[2]];
        let (s_c, u_c, radius) = (r.ws * inv_w, r.wu * inv_w, r.wr * inv_w);
        // Hertz ellipse of the region: the constants at the centre; across, at least the constant of a
        // parabola with the region's overlap spread (second moment of the overlap along the profile,
        // w²/5 for a parabolic overlap of half-width w and depth d: B = d/(5·var)), which is what a wide
        // conformal overlap behaves like.
        let a_curv = r.wa * inv_w;
        let mean_l = r.area_l / r.area;
        // (Plus h²/12: each node stands for a strip of width h, whose own spread the node sums miss.)
        let h = self.geom.node_step();
        let var = (r.area_l2 / r.area - mean_l * mean_l).max(0.0) + h * h / 12.0;
        let b_spread = if var > 0.0 { r.omax / (5.0 * var) } else { 0.0 };
        // The spread enters with a factor 0.8, so that for a non-conformal, parabolic overlap (where the
        // node sums give B_spread within about 10 % of the local B) the local constants decide, exactly
        // as in Hertz; it takes over where the local B is far below what the overlap's width shows.
        let b_curv = (r.wb * inv_w).max(0.8 * b_spread).max(B_FLOOR * a_curv);
        let (kh, a_d, b_d) = self.hertz.at_approach(a_curv, b_curv, self.e_star);
        let fel = r.fel[1].hypot(r.fel[2]);
        let d_eff = (fel / kh).powf(2.0 / 3.0);
        let sd = d_eff.sqrt();
        let (a, b) = (a_d * sd, b_d * sd);
        let (xi, eta, phi) = kin.creepages(q, n, self.cfg.min_speed);
        let fn_ = fmag;
        let tf = if fn_ > 0.0 && a > 0.0 && b > 0.0 {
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
        let ft = [tf.fx, tf.fy * t2[1], tf.fy * t2[2]];
        let arm_q = [q[0] - centre[0], q[1] - centre[1], q[2] - centre[2]];
        let mq = cross(arm_q, ft);
        let mt = [mq[0] + tf.mz * n[0], mq[1] + tf.mz * n[1], mq[2] + tf.mz * n[2]];
        Patch { n, q, s_c, u_c, radius, a, b, kh, creepage: (xi, eta, phi), ft, mt }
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
