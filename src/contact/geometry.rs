//! Geometric contact search between one wheel and its rail, 3-D for the yawed and rolled wheelset.
//!
//! Everything here is written for the **left** wheel (lateral coordinate outward); the right wheel is
//! computed on the mirror image (`y → −y`, roll and yaw negated) by the caller.
//!
//! The rail is prismatic along `x`, so the wheel point that can touch it at a profile coordinate `S` is
//! the point of that wheel circle whose surface normal has no `x` component (the "contact locus": with
//! yaw it lies ahead of or behind the axle). Projected onto the cross-section, these points form a curve;
//! the contact is where the signed distance of that curve from the rail, measured along the rail normal,
//! is extremal: the wheel tangent is then perpendicular to the rail normal and the distance vector
//! parallel to it (the seed paper's Eq. 1). The penetration is that distance (Eq. 3), a contact exists
//! only where it is an overlap (Eq. 2).

use crate::profile::{RailProfile, WheelProfile};

/// Pose of the wheelset and state of the rail, mirrored onto the left side (see the module docs).
#[derive(Debug, Clone, Copy, Default)]
pub struct SidePose {
    /// Lateral displacement of the wheelset centre, outward positive, m.
    pub y: f64,
    /// Vertical displacement, up, m.
    pub z: f64,
    /// Roll, rad (mirrored).
    pub roll: f64,
    /// Yaw, rad (mirrored).
    pub yaw: f64,
    /// Rail reference point lateral displacement, outward, m.
    pub rail_dy: f64,
    /// Rail vertical displacement, m.
    pub rail_dz: f64,
    /// Rail roll, rad (mirrored).
    pub rail_droll: f64,
}

/// A located contact (left-side frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeomPoint {
    /// Wheel profile coordinate, m.
    pub s: f64,
    /// Rail profile coordinate, m.
    pub u: f64,
    /// Penetration along the normal, m (> 0: overlap).
    pub penetration: f64,
    /// Wheel point, track frame (left side), m.
    pub wheel_point: [f64; 3],
    /// Rail point, track frame (left side), m; `x` equal to the wheel point's.
    pub rail_point: [f64; 3],
    /// Rail normal (into the wheel), track frame (left side).
    pub normal: [f64; 3],
    /// Wheel radius at the point, m.
    pub radius: f64,
    /// Wheel profile slope F'(S) and second derivative F''(S), 1 and 1/m.
    pub wheel_slope: (f64, f64),
    /// Rail profile slope and second derivative in the rail frame.
    pub rail_slope: (f64, f64),
    /// Effective lateral Hertz constant (1/m) from the width of a wide overlap, where measured.
    pub lateral_hertz: Option<f64>,
}

/// Precomputed geometry of one wheel–rail pair.
#[derive(Debug, Clone)]
pub struct WheelRailGeometry {
    /// Wheel profile.
    pub wheel: WheelProfile,
    /// Rail profile.
    pub rail: RailProfile,
    /// Nominal rolling radius, m.
    pub r0: f64,
    /// Lateral position of the tape circle from the wheelset centre, m.
    pub tape_y: f64,
    /// Lateral position of the rail's highest point (profile origin), nominal, m.
    pub rail_origin_y: f64,
    /// Tread/flange split on S, m.
    pub flange_split: f64,
    scan_s: Vec<f64>,
    scan_f: Vec<(f64, f64)>,
}

/// Most contact points per wheel.
pub const MAX_POINTS: usize = 3;
/// Coarse scan step over the wheel profile, m.
const SCAN_STEP: f64 = 3.0e-3;
/// Sampling step of an overlap region for its centroid, m.
const CENTROID_STEP: f64 = 1.5e-3;
/// Narrowest half-depth region represented by its centroid, m.
const CENTROID_MIN_WIDTH: f64 = 3.0e-3;
/// Most scan points (stack buffer; longer profiles get a coarser scan).
const MAX_SCAN: usize = 128;
/// Largest vertical gap at a scan minimum still refined, m (a candidate further away cannot touch).
const SCAN_GAP: f64 = 3.0e-3;

struct Frame {
    c: [f64; 3],
    a: [f64; 3],
    e1: [f64; 3],
    e2: [f64; 3],
    sin_al: f64,
    cos_al: f64,
    ax_rm: f64,
    origin: [f64; 2],
    eu: [f64; 2],
    eh: [f64; 2],
}

impl WheelRailGeometry {
    /// Builds the geometry; `gauge` and `back_to_back` in m, `flange_back`: S of the flange back, m.
    pub fn new(wheel: WheelProfile, rail: RailProfile, r0: f64, gauge: f64, back_to_back: f64, flange_back: f64, flange_split: f64) -> Self {
        let tape_y = 0.5 * back_to_back + flange_back;
        let rail_origin_y = 0.5 * gauge + rail.gauge_offset;
        let (lo, hi) = wheel.profile.range();
        let step = SCAN_STEP.max((hi - lo) / (MAX_SCAN - 1) as f64);
        let n = (((hi - lo) / step).floor() as usize + 1).min(MAX_SCAN);
        let scan_s: Vec<f64> = (0..n).map(|i| lo + i as f64 * step).collect();
        let scan_f = scan_s.iter().map(|&s| {
            let (f, d, _) = wheel.profile.eval(s);
            (f, d)
        }).collect();
        Self { wheel, rail, r0, tape_y, rail_origin_y, flange_split, scan_s, scan_f }
    }

    fn frame(&self, p: &SidePose) -> Frame {
        let (sf, cf) = p.roll.sin_cos();
        let (sp, cp) = p.yaw.sin_cos();
        let a = [-sp * cf, cp * cf, sf];
        let e1 = [-sp * sf, cp * sf, -cf];
        let e2 = [cp, sp, 0.0];
        let (aa, bb) = (e1[0], e2[0]);
        let rm = (aa * aa + bb * bb).sqrt();
        let c = [0.0, p.y, self.r0 + p.z];
        // Rail: the section turns by rail_droll about its displaced reference point.
        let (sb, cb) = p.rail_droll.sin_cos();
        let rp = self.rail.reference_point;
        let ref0 = [self.rail_origin_y + rp[0], rp[1]];
        let refd = [ref0[0] + p.rail_dy, ref0[1] + p.rail_dz];
        let d0 = [-rp[0], -rp[1]];
        let origin = [refd[0] + cb * d0[0] - sb * d0[1], refd[1] + sb * d0[0] + cb * d0[1]];
        Frame { c, a, e1, e2, sin_al: aa / rm, cos_al: bb / rm, ax_rm: a[0] / rm, origin, eu: [cb, sb], eh: [-sb, cb] }
    }

    /// Contact-locus point at S given F, F', without the longitudinal coordinate (the scan needs only
    /// the cross-section).
    #[inline(always)]
    fn trace_yz(&self, fr: &Frame, s: f64, f: f64, df: f64) -> [f64; 3] {
        let r = self.r0 + f;
        let x = (df * fr.ax_rm).clamp(-0.99, 0.99);
        let sq = (1.0 - x * x).sqrt();
        let sin_t = x * fr.cos_al - sq * fr.sin_al;
        let cos_t = sq * fr.cos_al + x * fr.sin_al;
        let l = self.tape_y + s;
        [0.0, fr.c[1] + l * fr.a[1] + r * (cos_t * fr.e1[1] + sin_t * fr.e2[1]), fr.c[2] + l * fr.a[2] + r * (cos_t * fr.e1[2] + sin_t * fr.e2[2])]
    }

    /// Contact-locus point and its derivative with respect to S (the angle θ of the locus on the wheel
    /// circle varies with the profile slope: dθ/dS = F''·a_x/(Rm·cos(θ + α))).
    #[inline(always)]
    fn trace_d(&self, fr: &Frame, s: f64) -> ([f64; 3], [f64; 3]) {
        let (f, df, d2f) = self.wheel.profile.eval(s);
        let r = self.r0 + f;
        let x = (df * fr.ax_rm).clamp(-0.99, 0.99);
        let sq = (1.0 - x * x).sqrt();
        let sin_t = x * fr.cos_al - sq * fr.sin_al;
        let cos_t = sq * fr.cos_al + x * fr.sin_al;
        let dtheta = d2f * fr.ax_rm / sq;
        let l = self.tape_y + s;
        let mut p = [0.0; 3];
        let mut dp = [0.0; 3];
        for k in 0..3 {
            let u = cos_t * fr.e1[k] + sin_t * fr.e2[k];
            let ut = -sin_t * fr.e1[k] + cos_t * fr.e2[k];
            p[k] = fr.c[k] + l * fr.a[k] + r * u;
            dp[k] = fr.a[k] + df * u + r * dtheta * ut;
        }
        (p, dp)
    }

    #[inline(always)]
    fn to_rail(fr: &Frame, p: &[f64; 3]) -> (f64, f64) {
        let d = [p[1] - fr.origin[0], p[2] - fr.origin[1]];
        (d[0] * fr.eu[0] + d[1] * fr.eu[1], d[0] * fr.eh[0] + d[1] * fr.eh[1])
    }

    /// Vertical gap (rail frame) of the wheel locus point at S; +∞ off the rail.
    #[inline]
    fn vertical_gap(&self, fr: &Frame, s: f64) -> f64 {
        let (f, df, _) = self.wheel.profile.eval(s);
        let p = self.trace_yz(fr, s, f, df);
        let (up, hp) = Self::to_rail(fr, &p);
        let (u_lo, u_hi) = self.rail.profile.range();
        if up < u_lo || up > u_hi {
            f64::INFINITY
        } else {
            hp - self.rail.profile.value(up)
        }
    }

    /// Signed distance from the rail along its normal (negative: overlap) of the wheel point at S, the
    /// foot `u` of the normal on the rail (Newton from `u_guess`, or from the point's own `u` if NaN),
    /// the wheel point, and the derivative of the distance with respect to S.
    #[inline]
    fn distance(&self, fr: &Frame, s: f64, u_guess: f64) -> (f64, f64, [f64; 3], f64) {
        let (p, dp) = self.trace_d(fr, s);
        let (up, hp) = Self::to_rail(fr, &p);
        let mut u = if u_guess.is_nan() { up } else { u_guess };
        let (mut h, mut dh, mut d2h) = self.rail.profile.eval(u);
        for _ in 0..6 {
            let g = (up - u) + (hp - h) * dh;
            let dg = -1.0 - dh * dh + (hp - h) * d2h;
            let step = g / dg;
            u -= step;
            if step.abs() < 1e-8 {
                // Converged (quadratically: the next step would be below 1e-15 m); the rail at the
                // final foot from its Taylor expansion instead of another spline evaluation.
                h -= step * (dh - 0.5 * step * d2h);
                dh -= step * d2h;
                break;
            }
            (h, dh, d2h) = self.rail.profile.eval(u);
        }
        let inv_nn = 1.0 / (1.0 + dh * dh).sqrt();
        let dist = ((up - u) * -dh + (hp - h)) * inv_nn;
        // Normal in the track frame and the derivative of the distance: P'(S)·n.
        let (nu, nh) = (-dh * inv_nn, inv_nn);
        let ny = nu * fr.eu[0] + nh * fr.eh[0];
        let nz = nu * fr.eu[1] + nh * fr.eh[1];
        (dist, u, p, dp[1] * ny + dp[2] * nz)
    }

    /// Locates the contacts of the left-side wheel: up to [`MAX_POINTS`] overlaps, one per local minimum
    /// of the gap (the deepest minima first), returned in order of decreasing S (tread first); `None`
    /// where there is no overlap. Keeping every separate overlapping minimum (rather than one per
    /// profile region) keeps the force continuous when the contact moves from one part of the profile to
    /// another; two minima inside one connected overlap are one contact (the deeper one's centroid).
    pub fn locate(&self, pose: &SidePose) -> [Option<GeomPoint>; MAX_POINTS] {
        let fr = self.frame(pose);
        let (u_lo, u_hi) = self.rail.profile.range();
        // Coarse scan of the vertical gap, over the part of the wheel that lies above the rail.
        let n = self.scan_s.len();
        let step = self.scan_s[1] - self.scan_s[0];
        let off = fr.origin[0] - self.tape_y - pose.y;
        let margin = 4e-3;
        let i_lo = (((u_lo + off - margin - self.scan_s[0]) / step).floor().max(0.0) as usize).min(n);
        let i_hi = (((u_hi + off + margin - self.scan_s[0]) / step).ceil().max(0.0) as usize + 1).min(n);
        let mut gaps = [f64::INFINITY; MAX_SCAN];
        // Two passes: the wheel points in the rail frame (straight-line arithmetic the compiler can
        // vectorise), then the rail heights.
        let mut ups = [0.0f64; MAX_SCAN];
        let mut hps = [0.0f64; MAX_SCAN];
        {
            let (ax, c1, c2) = (fr.ax_rm, fr.cos_al, fr.sin_al);
            let (cy, cz, ay, az) = (fr.c[1] - fr.origin[0], fr.c[2] - fr.origin[1], fr.a[1], fr.a[2]);
            let (e1y, e1z, e2y, e2z) = (fr.e1[1], fr.e1[2], fr.e2[1], fr.e2[2]);
            let (euy, euz, ehy, ehz) = (fr.eu[0], fr.eu[1], fr.eh[0], fr.eh[1]);
            let ss = &self.scan_s[i_lo..i_hi];
            let sf = &self.scan_f[i_lo..i_hi];
            for (k, (&s, &(f, df))) in ss.iter().zip(sf).enumerate() {
                let r = self.r0 + f;
                let x = (df * ax).clamp(-0.99, 0.99);
                let sq = (1.0 - x * x).sqrt();
                let sin_t = x * c1 - sq * c2;
                let cos_t = sq * c1 + x * c2;
                let l = self.tape_y + s;
                let dy = cy + l * ay + r * (cos_t * e1y + sin_t * e2y);
                let dz = cz + l * az + r * (cos_t * e1z + sin_t * e2z);
                ups[k] = dy * euy + dz * euz;
                hps[k] = dy * ehy + dz * ehz;
            }
        }
        for k in 0..i_hi.saturating_sub(i_lo) {
            let up = ups[k];
            gaps[i_lo + k] = if up < u_lo || up > u_hi { f64::INFINITY } else { hps[k] - self.rail.profile.value(up) };
        }
        // The deepest local minima, sorted by gap.
        let mut cands: [(usize, f64); MAX_POINTS] = [(0, f64::INFINITY); MAX_POINTS];
        for i in i_lo.max(1)..i_hi.min(n - 1) {
            let g = gaps[i];
            if g <= gaps[i - 1] && g < gaps[i + 1] && g < SCAN_GAP && g < cands[MAX_POINTS - 1].1 {
                let mut k = MAX_POINTS - 1;
                while k > 0 && cands[k - 1].1 > g {
                    cands[k] = cands[k - 1];
                    k -= 1;
                }
                cands[k] = (i, g);
            }
        }
        let mut out: [Option<GeomPoint>; MAX_POINTS] = [None; MAX_POINTS];
        for (slot, &(i, g)) in cands.iter().enumerate() {
            if !g.is_finite() {
                break;
            }
            // Parabola through the three scan samples for the start.
            let (gm, g0, gp) = (gaps[i - 1], gaps[i], gaps[i + 1]);
            let c = gp - 2.0 * g0 + gm;
            let mut s0 = self.scan_s[i];
            if c > 0.0 && gm.is_finite() && gp.is_finite() {
                s0 -= 0.5 * step * (gp - gm) / c;
            }
            let basin = (self.scan_s[i] - 1.5 * step, self.scan_s[i] + 1.5 * step);
            // Curvature of the vertical gap from the scan parabola, a first estimate of the distance's.
            let kappa0 = if c > 0.0 && c.is_finite() { c / (step * step) } else { 0.0 };
            if let Some(p) = self.refine(&fr, s0, basin, kappa0) {
                // Two starts may converge to the same minimum, or to two minima of one connected
                // overlap (the ripple of a wide conformal overlap): that overlap is one contact, already
                // represented by the deeper point (its centroid), and counting it twice would double its
                // load. A further point is kept only where the wheel separates from the rail between them.
                if !out.iter().flatten().any(|q| (q.s - p.s).abs() < 2e-4 || self.connected(&fr, q.s, p.s)) {
                    out[slot] = Some(p);
                }
            }
        }
        // Order by decreasing S: tread first, flange last.
        out.sort_by(|a, b| match (a, b) {
            (Some(p), Some(q)) => q.s.total_cmp(&p.s),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        });
        out
    }

    /// True when the wheel overlaps the rail all the way between profile coordinates `s1` and `s2`
    /// (vertical gap sampled at most every [`CENTROID_STEP`]).
    fn connected(&self, fr: &Frame, s1: f64, s2: f64) -> bool {
        let n = (((s2 - s1).abs() / CENTROID_STEP).ceil() as usize).max(1);
        (1..n).all(|k| self.vertical_gap(fr, s1 + (s2 - s1) * k as f64 / n as f64) < 0.0)
    }

    /// From a start `s0`, finds the extremum of the normal distance (secant iteration on its derivative),
    /// then represents a wide overlap by its centroid.
    /// The search stays inside `basin` (the scan interval around the minimum), so that two nearby
    /// minima are never merged.
    /// `kappa0` estimates the curvature of the distance function (from the scan); it sets the first
    /// (Newton) step, the secant iteration continues from there.
    fn refine(&self, fr: &Frame, s0: f64, basin: (f64, f64), kappa0: f64) -> Option<GeomPoint> {
        let (plo, phi) = self.wheel.profile.range();
        let (lo, hi) = (basin.0.max(plo), basin.1.min(phi));
        let s_start = s0.clamp(lo, hi);
        let (_, u0, _, dd0) = self.distance(fr, s_start, f64::NAN);
        let first = if kappa0 > 0.0 { (-dd0 / kappa0).clamp(-1e-3, 1e-3) } else { -dd0.signum() * 1e-4 };
        let mut s_prev = s_start;
        let mut dd_prev = dd0;
        let mut s = (s_start + if first == 0.0 { 1e-6 } else { first }).clamp(lo, hi);
        let (mut dist, mut u, mut p_last, mut dd) = self.distance(fr, s, u0);
        for _ in 0..12 {
            let denom = dd - dd_prev;
            let mut step = if denom * (s - s_prev) > 0.0 { -dd * (s - s_prev) / denom } else { -dd.signum() * 5e-4 };
            step = step.clamp(-2e-3, 2e-3);
            s_prev = s;
            dd_prev = dd;
            s = (s + step).clamp(lo, hi);
            let r = self.distance(fr, s, u);
            dist = r.0;
            u = r.1;
            p_last = r.2;
            dd = r.3;
            if step.abs() < 1e-6 {
                break;
            }
        }
        if !(dist < 0.0) {
            return None;
        }
        let penetration = -dist;
        // A wide (conformal) overlap is represented by its interpenetration centre rather than by its
        // deepest point, as CONTACT places its contact reference point (Manchester benchmark): the centre
        // of the whole connected overlap region, weighted by the square of the 2-D interpenetration
        // integrated over the rolling direction, i.e. by (vertical overlap)^2.5 across the profile. The
        // Hertz approach stays the deepest overlap. Overlaps narrower than CENTROID_MIN_WIDTH at half
        // depth keep the deepest point (their centre is that point within the sampling step).
        // Curvature of the distance function from the last secant step; the half-depth region of a
        // locally parabolic overlap has half-width √(d/κ). Narrow overlaps skip the centroid sampling.
        let kappa = if s != s_prev { (dd - dd_prev) / (s - s_prev) } else { f64::INFINITY };
        let narrow = kappa > 0.0 && 2.0 * (penetration / kappa).sqrt() < 0.5 * CENTROID_MIN_WIDTH;
        let g0 = if narrow { 0.0 } else { self.vertical_gap(fr, s) };
        let mut sc = s;
        let mut half_width = None;
        if g0 < 0.0 {
            let half = 0.5 * g0;
            // Weight (−g)^2.5: CONTACT's squared-gap weighting ∫(−gap)² dx over the rolling direction, where
            // the gap grows as x²/(2R): ∫(−g − x²/2R)² dx ∝ (−g)^2.5.
            let weight = |g: f64| g * g * (-g).sqrt();
            let w0 = weight(g0);
            let (mut sw, mut sws) = (w0, w0 * s);
            let mut widths = [0.0; 2];
            for (side, dir) in [-1.0f64, 1.0].into_iter().enumerate() {
                let (mut k, mut g_in) = (1.0, g0);
                let mut in_half = true;
                loop {
                    let sk = s + dir * k * CENTROID_STEP;
                    if sk < plo || sk > phi {
                        if in_half {
                            widths[side] = (k - 1.0) * CENTROID_STEP;
                        }
                        break;
                    }
                    let g = self.vertical_gap(fr, sk);
                    if in_half && !(g < half) {
                        // Half-depth boundary between the last sample inside and this one, linearly.
                        let t = if g.is_finite() { ((half - g_in) / (g - g_in)).clamp(0.0, 1.0) } else { 0.0 };
                        widths[side] = (k - 1.0 + t) * CENTROID_STEP;
                        in_half = false;
                    }
                    if !(g < 0.0) {
                        break;
                    }
                    let wk = weight(g);
                    sw += wk;
                    sws += wk * sk;
                    g_in = g;
                    k += 1.0;
                }
            }
            let w = 0.5 * (widths[0] + widths[1]);
            if w > 0.0 {
                half_width = Some(w);
            }
            if widths[0] + widths[1] >= CENTROID_MIN_WIDTH {
                sc = sws / sw;
            }
        }
        // Effective Hertz constant across the profile from the overlap's half-depth half-width w:
        // a separation B·t² reaches half the approach at t = w·√(1+slope²), so B = d·cos²/(2w²) in the
        // contact plane (vertical overlap g0 = −d/cos). Robust where the local curvatures nearly cancel
        // (conformal flange throat against the rail's gauge corner, both R13 on S1002/UIC60).
        let lateral_hertz = half_width.map(|w| {
            let (_, dh0, _) = self.rail.profile.eval(u);
            let c2 = 1.0 / (1.0 + dh0 * dh0);
            (-g0) * c2.sqrt() * c2 / (2.0 * w * w)
        });
        // The point at the centre (the deepest point's foot and wheel point are at hand otherwise).
        let (u, p) = if sc != s {
            let (_, u, p, _) = self.distance(fr, sc, u);
            (u, p)
        } else {
            (u, p_last)
        };
        let s = sc;
        let (f, df, d2f) = self.wheel.profile.eval(s);
        let (h, dh, d2h) = self.rail.profile.eval(u);
        let nn = (1.0 + dh * dh).sqrt();
        let nr = [-dh / nn, 1.0 / nn]; // rail frame (u, h)
        let ny = nr[0] * fr.eu[0] + nr[1] * fr.eh[0];
        let nz = nr[0] * fr.eu[1] + nr[1] * fr.eh[1];
        let rail_point = [p[0], fr.origin[0] + u * fr.eu[0] + h * fr.eh[0], fr.origin[1] + u * fr.eu[1] + h * fr.eh[1]];
        Some(GeomPoint {
            s,
            u,
            penetration,
            wheel_point: p,
            rail_point,
            normal: [0.0, ny, nz],
            radius: self.r0 + f,
            wheel_slope: (df, d2f),
            rail_slope: (dh, d2h),
            lateral_hertz,
        })
    }
}
