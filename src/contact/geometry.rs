//! Geometric overlap between one wheel and its rail, 3-D for the yawed and rolled wheelset, on a fixed
//! grid of the wheel profile.
//!
//! Everything here is written for the **left** wheel (lateral coordinate outward); the right wheel is
//! computed on the mirror image (`y → −y`, roll and yaw negated) by the caller.
//!
//! The rail is prismatic along `x`, so the wheel point that can touch it at a profile coordinate `S` is
//! the point of that wheel circle whose surface normal has no `x` component (the "contact locus": with
//! yaw it lies ahead of or behind the axle). The wheel profile carries a fixed grid of nodes, uniform in
//! **arc length** (the steep flange flank is sampled as densely as the tread). At every node the locus
//! point is compared with the rail: the overlap along the rail normal is `o = −(vertical gap)·cos θ`,
//! `θ` the rail's slope angle under the point (to first order in the gap, the normal distance, Eq. 3 of
//! the seed paper; a node is in contact where `o > 0`, Eq. 2).
//!
//! Each overlapping node stands for a strip of the wheel profile: its share of the integral of the
//! overlap along the profile (`area`, m²) is the exact integral of the piecewise-linear interpolant of
//! the overlap, cut at its zero crossings, plus the curvature correction that makes it exact for a
//! parabolic overlap (`∫(d − B t²)⁺ dt`). Every quantity is a continuous function of the pose: there is
//! no search, no candidate selection and no switch between representations, so the sums the contact
//! model forms over the nodes are continuous (Lipschitz) when overlaps are born, merge or split.
//!
//! Coverage: the nodes are visited at a coarse stride first; a coarse interval is refined node by node
//! unless both its ends are further from the rail than a margin that the largest curvature of the two
//! profiles over that interval cannot close (so an overlap is never skipped; `tests/contact_continuity.rs`
//! checks the sums against the visit of every node).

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

/// One overlapping node of the wheel-profile grid (left-side frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeOverlap {
    /// Index of the connected overlap region (run of consecutive overlapping nodes) it belongs to,
    /// counted from 0 in the order of increasing `s` (flange side first).
    pub region: usize,
    /// Node index on the grid.
    pub index: usize,
    /// Wheel profile coordinate, m.
    pub s: f64,
    /// Arc length along the wheel profile from its first node, m.
    pub arc: f64,
    /// Rail profile coordinate under the wheel point, m.
    pub u: f64,
    /// Overlap along the rail normal, m (> 0).
    pub overlap: f64,
    /// The node's share of the integral of the overlap along the wheel profile, m² (≥ 0).
    pub area: f64,
    /// Wheel point (contact locus), track frame (left side), m.
    pub wheel_point: [f64; 3],
    /// Rail surface point under it, track frame (left side), m; `x` equal to the wheel point's.
    pub rail_point: [f64; 3],
    /// Rail normal (into the wheel), track frame (left side); no `x` component.
    pub normal: [f64; 3],
    /// Wheel radius at the node, m.
    pub radius: f64,
    /// Hertz constant in the rolling direction, `½·1/(r·√(1+F'²))`, 1/m.
    pub a_curv: f64,
    /// Local Hertz constant across, half the sum of the profile curvatures (convex positive; negative
    /// for a conformal, concave-on-concave pair), 1/m.
    pub b_curv: f64,
    /// Wheel profile slope F'(S) and second derivative F''(S), 1 and 1/m.
    pub wheel_slope: (f64, f64),
    /// Rail profile slope and second derivative in the rail frame.
    pub rail_slope: (f64, f64),
    /// Turn of the normal of the node's share, times its area, m²·rad: the strip's force is along
    /// `area·normal + turn·τ`, `τ` the normal turned by +90° in the cross-section (`[0, −n_z, n_y]`); the
    /// normal at the centre of the share, to first order.
    pub turn: f64,
    /// The node's part of the weight `∫ o^2.5 dℓ / h` of the region's reference point, m^2.5, and its
    /// first moment along the profile about the node (towards increasing `s`), m^3.5: the weighted sum of
    /// a quantity `X` gets `weight·X + weight_moment·dX/dℓ`.
    pub(crate) weight: f64,
    pub(crate) weight_moment: f64,
    /// `dS/dℓ` at the node and the rail point's derivative along the wheel profile's arc, `dq/dℓ`.
    pub(crate) ds_dl: f64,
    pub(crate) rail_tangent: [f64; 3],
    /// Overlap of the next node along the profile, m (−∞ where the walk ends there).
    pub(crate) next_overlap: f64,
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
    nodes: Nodes,
    /// Arc-length step of the grid, m.
    step: f64,
    /// Nodes per coarse interval.
    stride: usize,
    /// Per coarse interval: the wheel's part of the refinement margin on the overlap, m.
    margin: Vec<f64>,
    /// Factor of the rail curvature in the margin, m² (`2·H²/8`).
    margin_rail: f64,
    /// Largest rail curvature per bin of [`RAIL_BIN`] along the rail profile, 1/m.
    rail_kappa: Vec<f64>,
    /// Largest rail curvature, 1/m.
    rail_kappa_max: f64,
    /// `1/step²`, 1/m², and `1/step`, 1/m.
    inv_h2: f64,
    inv_h: f64,
    /// Coarse nodes: `l`, `r` and F' (contiguous, for the vectorised first pass).
    coarse_l: Vec<f64>,
    coarse_r: Vec<f64>,
    coarse_df: Vec<f64>,
}

/// Bin width of the rail-curvature bound, m.
const RAIL_BIN: f64 = 0.5e-3;

/// The wheel-profile grid: the nodes' profile coordinates (for the window search) and, per node, what
/// the walk reads (one record per node: one bounds check and one cache line per node).
#[derive(Debug, Clone, Default)]
struct Nodes {
    s: Vec<f64>,
    data: Vec<NodeData>,
}

/// What the walk needs of one grid node.
#[derive(Debug, Clone, Copy, Default)]
struct NodeData {
    /// Lateral distance of the node's circle from the wheelset centre along the axle, `tape_y + s`, m.
    l: f64,
    /// Wheel radius at the node, `r0 + f`, m.
    r: f64,
    /// Profile slope F'(S).
    df: f64,
    /// Profile coordinate S, m.
    s: f64,
    /// Profile second derivative F''(S), 1/m.
    d2f: f64,
    /// Hertz constant in the rolling direction, 1/m.
    a_curv: f64,
    /// The wheel's part of the Hertz constant across, 1/m.
    b_wheel: f64,
    /// `dS/dℓ = 1/√(1 + F'²)` (profile coordinate per arc length).
    ds_dl: f64,
}

/// Most contact points per wheel.
pub const MAX_POINTS: usize = 3;
/// Arc-length step of the wheel-profile grid, m. Chosen by measurement (docs/contact.md, "Grid step"):
/// the strip integral is exact for a parabolic overlap at any step (a single Hertzian contact within
/// 0.2 % of `Kh·d^1.5` at 0.5 … 1.25 mm); each node's force acts along the normal at the centre of its
/// share and the reference point's weights are integrated per interval (two-point Gauss), so that on
/// the cone-on-cylinder closed form (tests/contact_conical.rs, tolerances 2e-4 rad, 20 µm, 2 µm) the
/// worst over y = −5 … 5 mm is 4.2e-5 rad, 4.4 µm and 0.06 µm at 1.25 mm (node values lumped on the
/// nodes, as before: 1.0e-4 rad, 2.9 µm, 0.05 µm at 0.5 mm; 2.1e-4 rad at 0.7 mm). The cost grows with
/// the number of overlapping nodes.
pub const NODE_STEP: f64 = 1.25e-3;
/// Nodes per coarse interval (coarse step 3.75 mm of arc).
const STRIDE: usize = 3;
/// Safety factor on the refinement margin (the coverage test checks it against the visit of every node).
const SAFETY: f64 = 2.0;
/// The two Gauss points of an interval of unit length, from its start.
const GAUSS_NEAR: f64 = 0.211_324_865_405_187_1;
const GAUSS_FAR: f64 = 0.788_675_134_594_812_9;
/// 1/3, 1/6, 1/12 (multiplications in the per-node formulas).
const THIRD: f64 = 1.0 / 3.0;
const SIXTH: f64 = 1.0 / 6.0;
const TWELFTH: f64 = 1.0 / 12.0;
/// Most coarse nodes in one visit (stack buffer; longer profiles get a longer stride).
const MAX_COARSE: usize = 128;

/// The wheelset's and the rail's frames of one evaluation (left-side frame).
pub(crate) struct Frame {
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

/// Sine and cosine of a pose's roll and yaw (formed once per wheel, shared by the geometry and the
/// kinematics).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseTrig {
    /// `roll.sin_cos()`.
    pub roll: (f64, f64),
    /// `yaw.sin_cos()`.
    pub yaw: (f64, f64),
}

impl PoseTrig {
    /// The sines and cosines of `p`'s roll and yaw.
    #[inline]
    pub fn new(p: &SidePose) -> Self {
        Self { roll: p.roll.sin_cos(), yaw: p.yaw.sin_cos() }
    }
}

/// Contact-locus point of the wheel circle at axial distance `l` with radius `r` and profile slope
/// `df`, track frame (one formula for the coarse pass and the walk, so both give the same bits).
#[inline(always)]
fn locus_point(fr: &Frame, l: f64, r: f64, df: f64) -> [f64; 3] {
    let x = (df * fr.ax_rm).clamp(-0.99, 0.99);
    let sq = (1.0 - x * x).sqrt();
    let sin_t = x * fr.cos_al - sq * fr.sin_al;
    let cos_t = sq * fr.cos_al + x * fr.sin_al;
    let mut p = [0.0; 3];
    for k in 0..3 {
        p[k] = fr.c[k] + l * fr.a[k] + r * (cos_t * fr.e1[k] + sin_t * fr.e2[k]);
    }
    p
}

impl WheelRailGeometry {
    /// Builds the geometry; `gauge` and `back_to_back` in m, `flange_back`: S of the flange back, m.
    pub fn new(wheel: WheelProfile, rail: RailProfile, r0: f64, gauge: f64, back_to_back: f64, flange_back: f64, flange_split: f64) -> Self {
        let tape_y = 0.5 * back_to_back + flange_back;
        let rail_origin_y = 0.5 * gauge + rail.gauge_offset;
        let (lo, hi) = wheel.profile.range();
        // Arc length along the profile, integrated on a 10 µm grid (Simpson per cell), then inverted.
        let sub = 1e-5;
        let n_sub = ((hi - lo) / sub).ceil() as usize;
        let ds = (hi - lo) / n_sub as f64;
        let speed = |s: f64| {
            let (_, d, _) = wheel.profile.eval(s);
            (1.0 + d * d).sqrt()
        };
        let mut arc = Vec::with_capacity(n_sub + 1);
        arc.push(0.0);
        let mut acc = 0.0;
        for k in 0..n_sub {
            let s0 = lo + k as f64 * ds;
            acc += ds / 6.0 * (speed(s0) + 4.0 * speed(s0 + 0.5 * ds) + speed(s0 + ds));
            arc.push(acc);
        }
        let total = acc;
        let n_nodes = (total / NODE_STEP).floor() as usize + 1;
        let mut nodes = Nodes::default();
        let mut k = 0;
        for i in 0..n_nodes {
            let l = i as f64 * NODE_STEP;
            while k + 1 < n_sub && arc[k + 1] < l {
                k += 1;
            }
            let t = ((l - arc[k]) / (arc[k + 1] - arc[k])).clamp(0.0, 1.0);
            let mut s = lo + (k as f64 + t) * ds;
            s = s.clamp(lo, hi);
            let (f, df, d2f) = wheel.profile.eval(s);
            let q = 1.0 + df * df;
            nodes.s.push(s);
            nodes.data.push(NodeData { l: tape_y + s, r: r0 + f, df, s, d2f, a_curv: 0.5 / ((r0 + f) * q.sqrt()), b_wheel: -d2f / (q * q.sqrt()), ds_dl: 1.0 / q.sqrt() });
        }
        let stride = STRIDE.max(n_nodes.div_ceil(MAX_COARSE - 1));
        // Refinement margin per coarse interval: the overlap between two nodes H apart can exceed the
        // chord between them by at most H²/8 times the largest |curvature| of the overlap along the profile,
        // which is at most the sum of the largest wheel curvature over the interval and the largest rail
        // curvature under it. SAFETY times that, plus 2 µm, is the margin; the rail's part is looked up per
        // evaluation from the rail coordinates of the interval's ends (bins of 0.5 mm, one bin of
        // padding on each side).
        let (ulo, uhi) = rail.profile.range();
        let n_bins = ((uhi - ulo) / RAIL_BIN).ceil() as usize + 1;
        let rail_kappa: Vec<f64> = (0..n_bins)
            .map(|b| {
                let m = 20;
                (0..=m)
                    .map(|q| {
                        let u = (ulo + (b as f64 + q as f64 / m as f64) * RAIL_BIN).min(uhi);
                        let (_, d, c) = rail.profile.eval(u);
                        c.abs() / (1.0 + d * d).powf(1.5)
                    })
                    .fold(0.0f64, f64::max)
            })
            .collect();
        let rail_kappa_max = rail_kappa.iter().copied().fold(0.0f64, f64::max);
        let h = stride as f64 * NODE_STEP;
        let n_coarse = (n_nodes - 1) / stride + 1;
        let margin_rail = SAFETY * h * h / 8.0;
        let margin = (0..n_coarse)
            .map(|j| {
                let (i0, i1) = (j * stride, ((j + 1) * stride).min(n_nodes - 1));
                let mut kw = 0.0f64;
                // Between the nodes too.
                let (s0, s1) = (nodes.s[i0], nodes.s[i1]);
                let m = 40;
                for q in 0..=m {
                    let s = s0 + (s1 - s0) * q as f64 / m as f64;
                    let (_, d, c) = wheel.profile.eval(s);
                    kw = kw.max(c.abs() / (1.0 + d * d).powf(1.5));
                }
                margin_rail * kw + 2e-6
            })
            .collect();
        let coarse_l = (0..n_coarse).map(|j| nodes.data[j * stride].l).collect();
        let coarse_r = (0..n_coarse).map(|j| nodes.data[j * stride].r).collect();
        let coarse_df = (0..n_coarse).map(|j| nodes.data[j * stride].df).collect();
        Self { wheel, rail, r0, tape_y, rail_origin_y, flange_split, nodes, step: NODE_STEP, stride, margin, margin_rail, rail_kappa, rail_kappa_max, inv_h2: 1.0 / (NODE_STEP * NODE_STEP), inv_h: 1.0 / NODE_STEP, coarse_l, coarse_r, coarse_df }
    }

    /// Largest rail curvature over the rail coordinates between `u0` and `u1` (one bin of padding), 1/m;
    /// zero beyond the profile's ends (the straight continuation).
    #[inline]
    fn rail_kappa_between(&self, u0: f64, u1: f64) -> f64 {
        let lo = self.rail.profile.range().0;
        let n = self.rail_kappa.len() as f64;
        // Truncation of the clamped (non-negative) bin coordinates: `floor` for the first bin, at least
        // `ceil` for the end (no library calls for floor and ceil on the baseline target).
        let b0 = ((u0.min(u1) - lo) / RAIL_BIN - 1.0).clamp(0.0, n) as usize;
        let b1 = ((u0.max(u1) - lo) / RAIL_BIN + 2.0).clamp(0.0, n) as usize;
        let mut k = 0.0f64;
        for b in b0..b1 {
            k = k.max(self.rail_kappa[b]);
        }
        k
    }

    /// Number of grid nodes on the wheel profile.
    pub fn node_count(&self) -> usize {
        self.nodes.s.len()
    }

    /// Arc-length step of the grid, m.
    pub fn node_step(&self) -> f64 {
        self.step
    }

    fn frame(&self, p: &SidePose) -> Frame {
        self.frame_with(p, &PoseTrig::new(p))
    }

    /// The frames of pose `p` with its roll and yaw sines and cosines already formed (shared with the
    /// kinematics of the contact model).
    pub(crate) fn frame_with(&self, p: &SidePose, trig: &PoseTrig) -> Frame {
        let (sf, cf) = trig.roll;
        let (sp, cp) = trig.yaw;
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

    /// Contact-locus point of node `nd`, track frame.
    #[inline(always)]
    fn locus(fr: &Frame, nd: &NodeData) -> [f64; 3] {
        locus_point(fr, nd.l, nd.r, nd.df)
    }

    #[inline(always)]
    fn to_rail(fr: &Frame, p: &[f64; 3]) -> (f64, f64) {
        let d = [p[1] - fr.origin[0], p[2] - fr.origin[1]];
        (d[0] * fr.eu[0] + d[1] * fr.eu[1], d[0] * fr.eh[0] + d[1] * fr.eh[1])
    }

    /// Deepest overlap of any node (m, negative: the smallest gap) and the number of overlapping nodes,
    /// for a quick look (the benchmark's "search" part).
    pub fn locate(&self, pose: &SidePose) -> (f64, usize) {
        let mut deepest = f64::NEG_INFINITY;
        let mut n = 0;
        self.overlaps(pose, false, |nd| {
            deepest = deepest.max(nd.overlap);
            n += 1;
        });
        (deepest, n)
    }

    /// Visits every overlapping node of the left-side wheel in the order of increasing `s`. With
    /// `exhaustive` every node above the rail is evaluated (the reference for the coarse-to-fine
    /// coverage); otherwise coarse intervals that cannot overlap are skipped. Returns the number of
    /// regions.
    pub fn overlaps(&self, pose: &SidePose, exhaustive: bool, visit: impl FnMut(&NodeOverlap)) -> usize {
        self.overlaps_in(&self.frame(pose), pose, exhaustive, &mut Visitor(visit))
    }

    /// [`WheelRailGeometry::overlaps`] in the frames `fr` of `pose` (formed by the caller).
    #[inline(always)]
    pub(crate) fn overlaps_in(&self, fr: &Frame, pose: &SidePose, exhaustive: bool, visit: &mut impl NodeSink) -> usize {
        let n = self.nodes.s.len();
        let m = self.stride;
        let n_coarse = (n - 1) / m + 1;
        // Coarse window: the nodes whose lateral position can lie above the rail (generous margin for
        // the wheelset's and the rail's roll).
        let (u_lo, u_hi) = self.rail.profile.range();
        let off = fr.origin[0] - self.tape_y - pose.y;
        let slack = 6e-3 + (self.r0 + 0.05) * ((pose.roll).abs() + (pose.rail_droll).abs());
        let s_lo = u_lo + off - slack;
        let s_hi = u_hi + off + slack;
        let first = self.nodes.s.partition_point(|&s| s < s_lo) / m;
        let last = (self.nodes.s.partition_point(|&s| s <= s_hi) / m + 1).min(n_coarse - 1);
        if first >= last {
            return 0;
        }
        let nc = (last - first + 1).min(MAX_COARSE);
        // Overlap along the normal above −M: v/√q > −M, squared instead of divided (q = 1 + h'²).
        // (`vv` is −1 where the node overlaps, so that the test holds for any margin.)
        let close = |cv: &CoarseEvals, k: usize, m2: f64| cv.vv[k] < m2 * cv.q[k];
        // Walk: the refined intervals, consecutive ones forming a run of fine nodes (a skipped coarse
        // interval, whose nodes cannot overlap, ends the run). The fine nodes of a run are collected in a
        // small buffer (structure of arrays); each node's share of the integral is formed from its
        // neighbours once both are known. The coarse pass runs in chunks of CHUNK nodes (small stack
        // buffers), consecutive chunks sharing their end node; the coarse nodes at the ends of a refined
        // interval are taken from it (the same formulas, so the same bits).
        let mut st = Walk { region: 0, in_region: false, regions: 0 };
        let mut run = Run::default();
        let mut c0 = 0;
        let mut cv = CoarseEvals::empty();
        while c0 + 1 < nc {
            let len = CHUNK.min(nc - c0);
            cv.fill(self, fr, first + c0, len);
            for kk in 0..len - 1 {
                let j = first + c0 + kk;
                // The wheel's part of the margin first; the rail's only where that does not decide.
                let near = |m: f64| {
                    let m2 = m * m;
                    close(&cv, kk, m2) || close(&cv, kk + 1, m2)
                };
                let refine = exhaustive || near(self.margin[j]) || (near(self.margin[j] + self.margin_rail * self.rail_kappa_max) && near(self.margin[j] + self.margin_rail * self.rail_kappa_between(cv.u[kk], cv.u[kk + 1])));
                if !refine {
                    if run.n > 0 {
                        self.flush(fr, &mut st, &mut run, true, visit);
                    }
                    continue;
                }
                let i0 = j * m;
                if run.n == 0 {
                    // A new run (otherwise its last node is this interval's first, pushed as the end of
                    // the previous interval).
                    run.first = i0;
                    run.prev_o = f64::NEG_INFINITY;
                    run.prev_iw = (0.0, 0.0);
                    run.push_coarse(&cv, kk);
                }
                for nd in &self.nodes.data[i0 + 1..i0 + m] {
                    if run.n == FINE {
                        self.flush(fr, &mut st, &mut run, false, visit);
                    }
                    let p = Self::locus(fr, nd);
                    let (up, hp) = Self::to_rail(fr, &p);
                    // Beyond the ends of the rail profile (cropped where it is steeper than 1:6: the gauge
                    // face below the contact zone, the field side) the rail continues straight, with its
                    // end slope (the spline's linear extension): a flange pressed that deep keeps its
                    // overlap, so that no node loses its force at the crop.
                    let (h, dh, d2h) = self.rail.profile.eval(up);
                    run.push(p, up, h, dh, d2h, h - hp);
                }
                if run.n == FINE {
                    self.flush(fr, &mut st, &mut run, false, visit);
                }
                run.push_coarse(&cv, kk + 1);
            }
            c0 += len - 1;
        }
        if run.n > 0 {
            self.flush(fr, &mut st, &mut run, true, visit);
        }
        st.regions
    }

    /// The reference-point weight of the interval between two nodes (overlaps `ol`, `or`, local Hertz
    /// constants `bl`, `br`): `∫ (o⁺)^2.5 dℓ / h` and its first moment about the left node, `∫ t·(o⁺)^2.5
    /// dℓ / h`, by two-point Gauss on the interval's model of the overlap: the linear interpolant plus
    /// the parabola `B·t(L − t)` with the mean of the two constants (capped as the areas' are), `L` the
    /// whole interval or, where one node does not overlap, the part up to the model's zero (with `B > 0`
    /// the parabola through both nodes, as the area's end piece). One
    /// model for both nodes (each takes its part, as of the area), continuous in the node values: it meets
    /// the end piece's as a node's overlap passes zero; zero where neither overlaps.
    #[inline(always)]
    fn interval_weight(&self, ol: f64, or: f64, bl: f64, br: f64) -> (f64, f64) {
        let h = self.step;
        let b = 0.5 * (bl + br);
        let g = |o: f64| {
            let o = o.max(0.0);
            o * o * o.sqrt()
        };
        if ol > 0.0 && or > 0.0 {
            // o(γh) = o_l + (o_r − o_l)·γ + B·h²·γ(1 − γ), γ(1 − γ) = 1/6 at both Gauss points.
            let b = b.min((ol + or) * self.inv_h2);
            let (d, c6) = (or - ol, b * h * h * SIXTH);
            let (g1, g2) = (g(ol + d * GAUSS_NEAR + c6), g(ol + d * GAUSS_FAR + c6));
            (0.5 * (g1 + g2), 0.5 * h * (g1 * GAUSS_NEAR + g2 * GAUSS_FAR))
        } else if ol > 0.0 || or > 0.0 {
            // An end piece of length t from the overlapping node a (the other, z, does not overlap).
            // With B ≤ 0 up to the interpolant's zero, o = o_a·(1 − γ) + B·t²·γ(1 − γ) at γ·t from a.
            // With B > 0 the parabola through both nodes up to its root, as the area's end piece.
            let (oa, oz) = if ol > 0.0 { (ol, or) } else { (or, ol) };
            let b = b.min((oa - oz) * self.inv_h2);
            let (t, g1, g2) = if b > 0.0 {
                let p = ((oz - oa) * self.inv_h + b * h).min(0.0);
                let t = 2.0 * oa / ((p * p + 4.0 * b * oa).sqrt() - p);
                let (t1, t2) = (GAUSS_NEAR * t, GAUSS_FAR * t);
                (t, g(oa + t1 * (p - b * t1)), g(oa + t2 * (p - b * t2)))
            } else {
                let t = h * oa / (oa - oz);
                let c6 = b * t * t * SIXTH;
                (t, g(oa * GAUSS_FAR + c6), g(oa * GAUSS_NEAR + c6))
            };
            let w = 0.5 * t * self.inv_h * (g1 + g2);
            let m = 0.5 * t * self.inv_h * t * (g1 * GAUSS_NEAR + g2 * GAUSS_FAR);
            if ol > 0.0 {
                (w, m)
            } else {
                (w, h * w - m)
            }
        } else {
            (0.0, 0.0)
        }
    }

    /// Completes the nodes of the run buffer whose neighbours are known: all of them at the end of the
    /// run (`last`, the node after the last is off the walk), otherwise all but the last, which is moved
    /// to the front of the buffer (its predecessor's overlap is kept).
    #[inline(always)]
    fn flush(&self, fr: &Frame, st: &mut Walk, run: &mut Run, last: bool, visit: &mut impl NodeSink) {
        let n = run.n;
        // The overlap along the normal and cos θ of the new nodes (a loop the compiler can vectorise).
        let data = &self.nodes.data[run.first..run.first + n];
        for k in run.settled..n {
            let c = 1.0 / (1.0 + run.dh[k] * run.dh[k]).sqrt();
            run.cos_t[k] = c;
            run.o[k] = run.v[k] * c;
            // The local Hertz constant across: half the wheel's and the rail's curvature terms.
            run.b[k] = 0.5 * (data[k].b_wheel - run.d2h[k] * c * c * c);
        }
        // The reference-point weights of the intervals between the buffered nodes (each once).
        for k in 0..n - 1 {
            (run.iw[k], run.im[k]) = self.interval_weight(run.o[k], run.o[k + 1], run.b[k], run.b[k + 1]);
        }
        let done = if last { n } else { n - 1 };
        for k in 0..done {
            if !(run.v[k] > 0.0) {
                st.close();
                continue;
            }
            if !st.in_region {
                st.in_region = true;
                st.regions += 1;
            }
            // The neighbours' overlaps and the turn of the rail normal from this node to them
            // (`n_i × n_j = c_i·c_j·(h'_j − h'_i)`, the sine of the angle; only read where the neighbour
            // is on the walk).
            let (c, dh) = (run.cos_t[k], run.dh[k]);
            let (prev, turn_prev) = if k == 0 { (run.prev_o, c * run.prev_c * (run.prev_dh - dh)) } else { (run.o[k - 1], c * run.cos_t[k - 1] * (run.dh[k - 1] - dh)) };
            let (next, turn_next) = if k + 1 < n { (run.o[k + 1], c * run.cos_t[k + 1] * (run.dh[k + 1] - dh)) } else { (f64::NEG_INFINITY, 0.0) };
            let iw_prev = if k == 0 { run.prev_iw } else { (run.iw[k - 1], run.im[k - 1]) };
            let iw_next = if k + 1 < n { (run.iw[k], run.im[k]) } else { (0.0, 0.0) };
            self.finish(fr, run, k, [prev, next], [turn_prev, turn_next], [iw_prev, iw_next], st.region, visit);
        }
        if last {
            st.close();
            run.n = 0;
            run.settled = 0;
        } else {
            run.prev_o = run.o[n - 2];
            run.prev_c = run.cos_t[n - 2];
            run.prev_dh = run.dh[n - 2];
            run.prev_iw = (run.iw[n - 2], run.im[n - 2]);
            run.first += n - 1;
            run.v[0] = run.v[n - 1];
            run.o[0] = run.o[n - 1];
            run.cos_t[0] = run.cos_t[n - 1];
            run.u[0] = run.u[n - 1];
            run.h[0] = run.h[n - 1];
            run.dh[0] = run.dh[n - 1];
            run.d2h[0] = run.d2h[n - 1];
            run.b[0] = run.b[n - 1];
            for q in 0..3 {
                run.p[q][0] = run.p[q][n - 1];
            }
            run.n = 1;
            run.settled = 1;
        }
    }

    /// Completes an overlapping node (slot `k` of the run; `nbs`: the overlaps of its neighbours before
    /// and after, −∞ where off the walk; `turns`: the turn of the rail normal from this node to them,
    /// rad; `iws`: the reference-point weights of those intervals, [`WheelRailGeometry::interval_weight`]):
    /// its share of the overlap integral, the turn of its share's normal, its weight, and its points.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn finish(&self, fr: &Frame, run: &Run, k: usize, nbs: [f64; 2], turns: [f64; 2], iws: [(f64, f64); 2], region: usize, visit: &mut impl NodeSink) {
        let h = self.step;
        let i = run.first + k;
        let nd = &self.nodes.data[i];
        let (co, cos_t, dh, d2h) = (run.o[k], run.cos_t[k], run.dh[k], run.d2h[k]);
        let b_local = run.b[k];
        // Each interval to a neighbour: the linear interpolant's positive part, plus the parabola
        // correction B·t(h − t) integrated over the overlapping length, shared by the overlap weights.
        // With it the first moment (about this node, towards the neighbour) of the node's part of the
        // interval: the rail normal, turning by `turn` from this node to the neighbour, is taken at the
        // centre of that part (linear in the turn), so that the summed force has no direction bias from
        // lumping each part on its node.
        let mut area = 0.0;
        // Σ first moment × turn / h: the node's force is k·(area·n + turn·τ), τ the normal turned by +90°.
        let mut turn = 0.0;
        // The reference point's weight ∫ o^2.5 over the node's parts of its two intervals (see
        // `interval_weight`): `share` of a whole interval (as its area), all of an end piece; and its first
        // moment about the node, signed along the profile.
        let (mut wgt, mut wmom) = (0.0, 0.0);
        let (inv_h, inv_h2) = (self.inv_h, self.inv_h2);
        for (((nb, dth), (iw, im)), next) in nbs.into_iter().zip(turns).zip(iws).zip([false, true]) {
            // The interval's moment about this node (`im` is about its left node).
            let m_here = if next { im } else { -(h * iw - im) };
            // The node's part of the interval's weights: `share` of a whole interval (as of its
            // area), all of an end piece; zero off the walk (`iw` is zero there).
            let mut frac = 1.0;
            if nb > 0.0 {
                // Whole interval overlapping: half the trapezoid, and the interval's parabola correction
                // h³·B/6 in proportion to the overlaps, with the node's own B (so that the share is
                // h³·B_i/6 when the neighbour's overlap vanishes, as below).
                // B is capped at (o_i + o_j)/h²: only where the overlaps are smaller than the parabola's
                // bulge B·h²/4 does the cap act, and it makes the formula meet the one below as o_j → 0.
                // The node's part is `share` of the interval's integral, and so of its first moment
                // h²(o_i + 2 o_j)/6 + B·h⁴/12.
                let share = co / (co + nb);
                frac = share;
                let cap = (co + nb) * inv_h2;
                let b = if b_local < cap { b_local } else { cap };
                let h2 = h * h;
                area += 0.5 * h * co + share * h2 * h * b * SIXTH;
                turn += share * h2 * ((co + 2.0 * nb) * SIXTH + b * h2 * TWELFTH) * dth;
            } else if nb > f64::NEG_INFINITY {
                // Overlap ends inside the interval. With B > 0: the parabola through both nodes with
                // curvature −2B, o(t) = o_i + p·t − B·t², p = (o_j − o_i)/h + B·h, integrated up to its
                // root (exact for a parabolic overlap; equal to the whole-interval formula above when
                // o_j → 0). Otherwise the linear interpolant up to its zero, with the correction of a
                // parabola vanishing there.
                // B is capped at (o_i − o_j)/h², so that the parabola never rises from node i
                // (p ≤ 0): a lobe between two nodes is counted from when a node overlaps, starting
                // from zero (continuous birth).
                if b_local > 0.0 {
                    let b = b_local.min((co - nb) * inv_h2);
                    let p = ((nb - co) * inv_h + b * h).min(0.0);
                    let disc = (p * p + 4.0 * b * co).sqrt();
                    let t = 2.0 * co / (disc - p);
                    area += t * (co + t * (0.5 * p - t * b * THIRD));
                    turn += t * t * (0.5 * co + t * (p * THIRD - 0.25 * t * b)) * dth;
                } else {
                    let t = h * co / (co - nb);
                    area += 0.5 * co * t + t * t * t * b_local * SIXTH;
                    turn += t * t * (co * SIXTH + t * t * b_local * TWELFTH) * dth;
                }
            }
            wgt += frac * iw;
            wmom += frac * m_here;
            // (Off the rail beyond: the rail ends, so does the overlap.)
        }
        let area = if area > 0.0 { area } else { 0.0 };
        let p = [run.p[0][k], run.p[1][k], run.p[2][k]];
        let (u, hh) = (run.u[k], run.h[k]);
        let q = [p[0], fr.origin[0] + u * fr.eu[0] + hh * fr.eh[0], fr.origin[1] + u * fr.eu[1] + hh * fr.eh[1]];
        let (nu, nh) = (-dh * cos_t, cos_t);
        let normal = [0.0, nu * fr.eu[0] + nh * fr.eh[0], nu * fr.eu[1] + nh * fr.eh[1]];
        // dq/dℓ = dS/dℓ·(e_u + h'·e_h) (the rail coordinate moves with S under the wheel point).
        let ds_dl = nd.ds_dl;
        let rail_tangent = [0.0, ds_dl * (fr.eu[0] + dh * fr.eh[0]), ds_dl * (fr.eu[1] + dh * fr.eh[1])];
        visit.node(&NodeOverlap {
            region,
            index: i,
            s: nd.s,
            arc: i as f64 * h,
            u,
            overlap: co,
            area,
            wheel_point: p,
            rail_point: q,
            normal,
            radius: nd.r,
            a_curv: nd.a_curv,
            b_curv: b_local,
            wheel_slope: (nd.df, nd.d2f),
            rail_slope: (dh, d2h),
            turn: turn * inv_h,
            weight: wgt,
            weight_moment: wmom,
            ds_dl,
            rail_tangent,
            next_overlap: nbs[1],
        });
    }
}

/// Receiver of the overlapping nodes of a walk, in the order of increasing `s`. A trait rather than a
/// closure so that its method can be inlined into the walk (the node is then never written to memory).
pub(crate) trait NodeSink {
    /// One overlapping node.
    fn node(&mut self, nd: &NodeOverlap);
}

/// A closure as a [`NodeSink`] (the public [`WheelRailGeometry::overlaps`]).
struct Visitor<F>(F);

impl<F: FnMut(&NodeOverlap)> NodeSink for Visitor<F> {
    #[inline(always)]
    fn node(&mut self, nd: &NodeOverlap) {
        (self.0)(nd)
    }
}

/// Fine nodes per run buffer ([`Run`]).
const FINE: usize = 16;

/// The fine nodes of the run being walked (structure of arrays): slot `k` is grid node `first + k`.
struct Run {
    first: usize,
    /// Filled slots.
    n: usize,
    /// Slots whose `o` and `cos_t` are formed.
    settled: usize,
    /// Overlap of the node before slot 0 (−∞ where the run starts there), its cos θ and rail slope.
    prev_o: f64,
    prev_c: f64,
    prev_dh: f64,
    /// Reference-point weight and moment of the interval before slot 0.
    prev_iw: (f64, f64),
    /// Local Hertz constant across per node, 1/m; per interval (slot k to k + 1) the reference-point
    /// weight and its moment about slot k ([`WheelRailGeometry::interval_weight`]).
    b: [f64; FINE],
    iw: [f64; FINE],
    im: [f64; FINE],
    /// Vertical overlap (rail frame), m: positive where the normal overlap is.
    v: [f64; FINE],
    /// Overlap along the rail normal, m.
    o: [f64; FINE],
    cos_t: [f64; FINE],
    u: [f64; FINE],
    h: [f64; FINE],
    dh: [f64; FINE],
    d2h: [f64; FINE],
    /// The wheel points, track frame.
    p: [[f64; FINE]; 3],
}

impl Default for Run {
    fn default() -> Self {
        Self { first: 0, n: 0, settled: 0, prev_o: f64::NEG_INFINITY, prev_c: 1.0, prev_dh: 0.0, prev_iw: (0.0, 0.0), b: [0.0; FINE], iw: [0.0; FINE], im: [0.0; FINE], v: [0.0; FINE], o: [0.0; FINE], cos_t: [0.0; FINE], u: [0.0; FINE], h: [0.0; FINE], dh: [0.0; FINE], d2h: [0.0; FINE], p: [[0.0; FINE]; 3] }
    }
}

impl Run {
    /// Appends a node (the buffer must have room).
    #[inline(always)]
    fn push(&mut self, p: [f64; 3], u: f64, h: f64, dh: f64, d2h: f64, v: f64) {
        let k = self.n;
        self.p[0][k] = p[0];
        self.p[1][k] = p[1];
        self.p[2][k] = p[2];
        self.u[k] = u;
        self.h[k] = h;
        self.dh[k] = dh;
        self.d2h[k] = d2h;
        self.v[k] = v;
        self.n = k + 1;
    }

    /// Appends coarse node `k` of `cv`.
    #[inline(always)]
    fn push_coarse(&mut self, cv: &CoarseEvals, k: usize) {
        self.push([cv.p[0][k], cv.p[1][k], cv.p[2][k]], cv.u[k], cv.h[k], cv.dh[k], cv.d2h[k], cv.v[k]);
    }
}

/// The coarse nodes of one visit evaluated against the rail (structure of arrays on the stack): the
/// wheel point, the rail coordinates under it, the rail profile there.
struct CoarseEvals {
    p: [[f64; CHUNK]; 3],
    u: [f64; CHUNK],
    h: [f64; CHUNK],
    dh: [f64; CHUNK],
    d2h: [f64; CHUNK],
    /// Vertical overlap `h − hp`, m (after the first loop: `hp`, the wheel point's height in the rail
    /// frame).
    v: [f64; CHUNK],
    /// `v²` where `v ≤ 0`, −1 where the node overlaps; `q = 1 + h'²`: for the refinement test.
    vv: [f64; CHUNK],
    q: [f64; CHUNK],
}

/// Coarse nodes per chunk of the coarse pass (`CoarseEvals`).
const CHUNK: usize = 16;

impl CoarseEvals {
    /// An empty buffer (one per visit; each chunk overwrites the slots it uses).
    fn empty() -> Self {
        let z = [0.0; CHUNK];
        CoarseEvals { p: [z; 3], u: z, h: z, dh: z, d2h: z, v: z, vv: z, q: z }
    }

    /// Fills slots `0 .. nc` with coarse nodes `first .. first + nc` (`nc ≤ CHUNK`) in the frames `fr`:
    /// in loops the compiler can vectorise, the wheel points in the rail frame, then the rail under
    /// them, then the refinement test's values.
    #[inline(always)]
    fn fill(&mut self, g: &WheelRailGeometry, fr: &Frame, first: usize, nc: usize) {
        let c = self;
        let range = first..first + nc;
        let (sl, sr, sd) = (&g.coarse_l[range.clone()], &g.coarse_r[range.clone()], &g.coarse_df[range]);
        for (k, ((&l, &r), &df)) in sl.iter().zip(sr).zip(sd).enumerate() {
            let p = locus_point(fr, l, r, df);
            let (u, hp) = WheelRailGeometry::to_rail(fr, &p);
            c.p[0][k] = p[0];
            c.p[1][k] = p[1];
            c.p[2][k] = p[2];
            c.u[k] = u;
            c.v[k] = hp;
        }
        for k in 0..nc {
            let (h, dh, d2h) = g.rail.profile.eval(c.u[k]);
            c.h[k] = h;
            c.dh[k] = dh;
            c.d2h[k] = d2h;
            c.v[k] = h - c.v[k];
        }
        for k in 0..nc {
            let v = c.v[k];
            c.vv[k] = if v > 0.0 { -1.0 } else { v * v };
            c.q[k] = 1.0 + c.dh[k] * c.dh[k];
        }
    }

}

struct Walk {
    region: usize,
    in_region: bool,
    regions: usize,
}

impl Walk {
    fn close(&mut self) {
        if self.in_region {
            self.in_region = false;
            self.region += 1;
        }
    }
}
