//! A general finite-element bridge built from a [`BridgeDefinition`]: deck girders, piers, bearings
//! and, optionally, the ballasted track (rails as beams, pads, sleepers, ballast), with moving wheel
//! loads, uniform ground motion and crosswind on the deck.
//!
//! It implements [`StructuralModel`] on the shared [`SteppingCore`]: it supplies the load vector of
//! its inputs ([`LoadMap`]), the rail motion read from its beam lines, and the exact condensation of
//! a step onto the wheel loads for the monolithic reference.
//!
//! Geometry: the deck beam axis is at `z = 0` on the track centre line; the top of rail at
//! `deck.rail_height`; bearings and pier tops at `−deck.axis_above_bearing`. Deck and rail elements
//! run along `+x` in the global axes, so their local and global dofs coincide.
//!
//! - With a track: each rail is a line of beams on pads at every sleeper, continuous over the deck
//!   joints and over `approach_length` of track on rigid ground beyond each abutment, clamped at its
//!   ends (the rail continues there on the rigid track the train runs on off the model); each sleeper is
//!   a rigid mass on the ballast (spring–damper), the ballast a point mass on the sub-layer
//!   (spring–damper) to the deck. Wheel loads act on the rail beams at the rail head
//!   (`Mx − head_above_axis·Fy` about the rail axis) and the rail motion is read from them
//!   (`uy − head_above_axis·rx`). Wheelsets beyond the rails' ends read zeros.
//! - Without a track: the rails are rigid on the deck at `(±rail_half_distance, rail_height)`, as in
//!   [`super::SimpleSpanBridge`].

use super::bridge_file::{Bearing, BridgeDefinition, Section};
use super::stepping::{check_inputs, check_stepping, failed_equation, LoadMap, SteppingCore};
use super::model::{free_end_step, probe_columns, rigid_rail_motion, step_sensitivity_from_rest, EndStepResponse, LoadComponent, StepSensitivity, StructuralModel, StructureState};
use super::simple_span::MidspanResponse;
use super::StructureError;
use crate::interface::{GroundAcceleration, RailMotion, Side, WheelsetLoad};
use crate::fem::beam::{self, BeamProperties};
use crate::fem::modal::{lanczos_modes, Modes};
use crate::fem::model::{Assembled, BeamElement, FeModel, PointMass, SpringDamper, Support};
use crate::fem::newmark::{rayleigh_coefficients, HhtIntegrator, HhtParameters, LinearDynamics};
use crate::fem::solver::{SolverKind, SpdFactor};
use crate::fem::sparse::CsrMatrix;
use super::prefetch::{unit_responses, Prefetcher};

/// Options of the solution that are not part of the bridge's physics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Sub-steps per communication step, ≥ 1.
    pub substeps: usize,
    /// HHT-α parameter in [−1/3, 0]; 0 is Newmark average acceleration.
    pub hht_alpha: f64,
    /// The sparse direct solver (both are exact). Default: faer's sparse Cholesky, about twice as
    /// fast as the band solver per step on alverca and volga (`benches/fem_bridges.rs`).
    pub solver: SolverKind,
    /// Modal reduction: integrate the lowest `n` modes only (mass-normalised, with the projected
    /// damping `Φᵀ·C·Φ`) instead of the full model; `None` solves the full model. The modes are
    /// those of the free structure, without static correction, so local track deflection under a
    /// wheel converges slowly with `n` (see `tests/structure_modal.rs` for the error).
    pub modal_modes: Option<usize>,
    /// Solve the influence columns of the rail nodes the wheelsets will reach a few steps ahead on a
    /// background thread at the lowest priority (`structure::prefetch`), instead of on the step that
    /// first loads them. The results are bit-identical either way. Default true.
    pub prefetch: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            substeps: 1,
            hht_alpha: 0.0,
            solver: SolverKind::Sparse,
            modal_modes: None,
            prefetch: true,
        }
    }
}

/// A line of collinear beam elements along +x (a rail, or one deck girder).
#[derive(Debug, Clone)]
struct BeamLine {
    /// Node x positions, increasing.
    xs: Vec<f64>,
    /// Node indices.
    nodes: Vec<usize>,
}

impl BeamLine {
    /// Element index `e` (nodes `e`, `e+1`) and `ξ` at `x`, or `None` outside the line.
    fn locate(&self, x: f64) -> Option<(usize, f64)> {
        let (first, last) = (*self.xs.first()?, *self.xs.last()?);
        if !(x >= first && x <= last) {
            return None;
        }
        let e = match self.xs.binary_search_by(|p| p.total_cmp(&x)) {
            Ok(i) => i.min(self.xs.len() - 2),
            Err(i) => i - 1,
        };
        let le = self.xs[e + 1] - self.xs[e];
        Some((e, ((x - self.xs[e]) / le).clamp(0.0, 1.0)))
    }
}

/// Mode shapes as rows (`rows[i·N + j]` = mode `j` at equation `i`) and the projected ground loads.
#[derive(Debug, Clone)]
struct ModalBasis {
    n: usize,
    rows: Vec<f64>,
    mr: [Vec<f64>; 2],
}

/// Solved columns `K_eff⁻¹·e_i` of [`FeBridge::end_load_influence`], by equation, for one step length.
#[derive(Debug, Default)]
pub struct InfluenceCache {
    h: f64,
    /// Calls so far.
    calls: u64,
    /// Column by equation, with the call that last used it.
    columns: std::collections::HashMap<usize, (u64, Vec<f64>)>,
    /// [`StructuralModel::step_sensitivity`]: the step (its length and start and end positions) of
    /// the last call; calls for the same step count as one.
    step_key: Vec<f64>,
    /// [`StructuralModel::step_sensitivity`]: the columns' entries at the equations read, for the
    /// equations loaded, as the last call gathered them (the calls for one step, repeated with other
    /// forces, load and read the same equations).
    gathered: Option<Gathered>,
    /// [`FeBridge::end_force_rail_response`]: the rail motion's response to each unit load component
    /// of the wheelsets at the positions of the step it was formed for.
    condensed: Option<Condensed>,
    /// [`FeBridge::load_responses`]: the columns' entries at the rail equations read, kept from call
    /// to call (the wheels move on to other rail nodes a few at a time).
    rail: RailGather,
    /// Columns solved on the step that needed them since the bridge was built (a cost counter).
    solved: u64,
    /// The equations whose column was ever solved, to count those solved again after being dropped.
    ever: std::collections::HashSet<usize>,
    /// Columns solved again after being dropped (a cost counter).
    solved_again: u64,
    /// The background solver of the columns the wheelsets will need ([`InfluenceCache::ahead`]),
    /// started on the first request.
    prefetch: Option<Prefetcher>,
    /// [`InfluenceCache::ahead`]: the positions of its last call and the equations it last requested.
    ahead_from: Vec<f64>,
    ahead_eqs: Vec<usize>,
    /// Columns taken from the background solver (a cost counter).
    prefetched: u64,
}

/// The response of the rail motion at every wheelset (12 values per slot, the layout of
/// `StepSensitivity::rails`) to a unit load component `[Fx, Fy, Fz, Mx]` of each wheelset slot and rail,
/// column `8·k + 4·side + q` at `m[column·rows..]`, for the step of `key` (its length, start positions
/// and end positions); columns of wheels off the rails are zero.
#[derive(Debug)]
struct Condensed {
    key: Vec<f64>,
    rows: usize,
    m: Vec<f64>,
}

/// Entries `K_eff⁻¹[read[r], loads[c]]` at `m[c·read.len() + r]`.
#[derive(Debug)]
struct Gathered {
    loads: Vec<usize>,
    read: Vec<usize>,
    m: Vec<f64>,
}

/// The read weights of the rail outputs by entry of a gathered row ([`InfluenceCache::gather`]), slot
/// after slot: slot `s` has `at[start[s]..start[s + 1]]`, its weights with a nonzero one in order.
#[derive(Debug)]
struct ReadAt {
    start: Vec<usize>,
    at: Vec<(usize, [f64; 3])>,
}

/// Places for equations that keep theirs while they stay (rows or entries of [`RailGather`]).
#[derive(Debug, Default)]
struct Slots {
    /// The equations placed and their places, by equation.
    held: Vec<(usize, usize)>,
    /// The equation at each place, if any.
    slots: Vec<Option<usize>>,
}

impl Slots {
    /// Place the equations `eqs` (in order, each once), those placed already where they are, the others
    /// in free places (new ones at the end); the others dropped. Returns the newly placed `(place,
    /// equation)` pairs, by place for entries and the new equations in order for rows
    /// (`binary_search` on the equation then finds them).
    fn place(&mut self, eqs: &[usize]) -> Vec<(usize, usize)> {
        let mut kept = Vec::with_capacity(eqs.len());
        let mut added = Vec::new();
        let mut k = 0;
        for &e in eqs {
            while k < self.held.len() && self.held[k].0 < e {
                self.slots[self.held[k].1] = None;
                k += 1;
            }
            if k < self.held.len() && self.held[k].0 == e {
                kept.push(self.held[k]);
                k += 1;
            } else {
                added.push(e);
            }
        }
        for &(_, p) in &self.held[k..] {
            self.slots[p] = None;
        }
        let mut new = Vec::with_capacity(added.len());
        let mut free = 0;
        for e in added {
            while free < self.slots.len() && self.slots[free].is_some() {
                free += 1;
            }
            if free == self.slots.len() {
                self.slots.push(None);
            }
            self.slots[free] = Some(e);
            new.push((free, e));
        }
        // Both by equation: merged.
        let mut held = Vec::with_capacity(kept.len() + new.len());
        let (mut k, mut n) = (0, 0);
        while k < kept.len() || n < new.len() {
            if n == new.len() || (k < kept.len() && kept[k].0 < new[n].1) {
                held.push(kept[k]);
                k += 1;
            } else {
                held.push((new[n].1, new[n].0));
                n += 1;
            }
        }
        self.held = held;
        new
    }
}

/// Entries of the solved columns at the rail equations read, for [`FeBridge::load_responses`]: the
/// column of the loaded equation at row `r` at the read equation at entry `p` is `m[r·width + p]` (rows
/// and entries by [`Slots`]; free ones hold stale values, read but unused).
#[derive(Debug, Default)]
struct RailGather {
    rows: Slots,
    cols: Slots,
    width: usize,
    m: Vec<f64>,
}

impl InfluenceCache {
    /// Count a call for the step `key`: a new call unless the previous one was for the same step.
    fn count_step(&mut self, key: &[f64]) {
        if self.calls == 0 || self.step_key.len() != key.len() || self.step_key.iter().zip(key).any(|(a, b)| a.to_bits() != b.to_bits()) {
            self.calls += 1;
            self.step_key.clear();
            self.step_key.extend_from_slice(key);
        }
    }

    /// Hold the columns for steps of length `h` (those of another length are dropped).
    fn set_step_length(&mut self, h: f64) {
        if self.h != h {
            self.columns.clear();
            self.gathered = None;
            self.rail = RailGather::default();
            self.h = h;
        }
    }

    /// A call for the step of length `h` from `start_positions` with the wheelsets of `seed` at their
    /// end positions: the cache set to `h` and the call counted ([`Self::count_step`]); returns the
    /// step's key (its length, start and end positions).
    fn start_step(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad]) -> Vec<f64> {
        self.set_step_length(h);
        let key: Vec<f64> = std::iter::once(h).chain(start_positions.iter().copied()).chain(seed.iter().map(|l| l.x)).collect();
        self.count_step(&key);
        key
    }

    /// The solved columns of the equations `loaded` (in order, each once) at the equations the weights
    /// `reads` read with a nonzero weight, in `rail` (the entries it held for the loaded and read
    /// equations of the previous call kept in place, the others read from the columns): the row of
    /// each loaded equation there and the read weights by entry of a row. The columns must be solved.
    fn gather(&mut self, loaded: &[usize], reads: &[Vec<(usize, [f64; 3])>]) -> (Vec<usize>, ReadAt) {
        // A read weight of zero for all three outputs (the axial dof) adds exact zeros to a finite sum.
        let nonzero = |c: &[f64; 3]| c.iter().any(|&v| v != 0.0);
        let mut read: Vec<usize> = reads.iter().flatten().filter(|(_, c)| nonzero(c)).map(|&(j, _)| j).collect();
        read.sort_unstable();
        read.dedup();
        let g = &mut self.rail;
        let (mut new_cols, mut new_rows) = (g.cols.place(&read), g.rows.place(loaded));
        if g.cols.slots.len() > g.width {
            // More equations read than a row has room for: all gathered again, with room to spare.
            g.width = g.cols.slots.len() + 16;
            g.m.clear();
            g.rows = Slots::default();
            new_rows = g.rows.place(loaded);
            new_cols.clear();
        }
        g.m.resize(g.rows.slots.len() * g.width, 0.0);
        let width = g.width;
        // New rows in full, new entries of the others.
        let cols: Vec<(usize, usize)> = g.cols.held.iter().map(|&(j, p)| (p, j)).collect();
        for &(i, r) in &g.rows.held {
            let fresh = new_rows.binary_search_by_key(&i, |&(_, e)| e).is_ok();
            if !fresh && new_cols.is_empty() {
                continue;
            }
            let col = &self.columns[&i].1;
            let row = &mut g.m[r * width..(r + 1) * width];
            for &(p, j) in if fresh { &cols } else { &new_cols } {
                row[p] = col[j];
            }
        }
        let col_of = |j: usize| g.cols.held[g.cols.held.binary_search_by_key(&j, |&(e, _)| e).expect("every equation read is placed")].1;
        let mut start = Vec::with_capacity(reads.len() + 1);
        let mut at = Vec::with_capacity(read.len());
        start.push(0);
        for rw in reads {
            at.extend(rw.iter().filter(|(_, c)| nonzero(c)).map(|&(j, c)| (col_of(j), c)));
            start.push(at.len());
        }
        let rows = g.rows.held.iter().map(|&(_, r)| r).collect();
        (rows, ReadAt { start, at })
    }

    /// Make sure the columns of the equations `eqs` are solved (for the step length the cache holds),
    /// marking them used by the current call; drops the columns unused for [`INFLUENCE_KEEP`] calls.
    fn ensure(&mut self, core: &mut SteppingCore, asm: &Assembled, eqs: impl Iterator<Item = usize>) -> Result<(), StructureError> {
        let (now, h) = (self.calls, self.h);
        let mut missing: Vec<usize> = Vec::new();
        for i in eqs {
            match self.columns.get_mut(&i) {
                Some(entry) => entry.0 = now,
                None => missing.push(i),
            }
        }
        missing.sort_unstable();
        missing.dedup();
        if let Some(p) = &self.prefetch {
            // Those the background solver has solved (the others are withdrawn from its queue).
            let taken = p.take(h, &missing);
            self.prefetched += taken.len() as u64;
            for (i, col) in taken {
                self.solved_again += u64::from(!self.ever.insert(i));
                self.columns.insert(i, (now, col));
            }
            missing.retain(|i| !self.columns.contains_key(i));
        }
        if !missing.is_empty() {
            // Solved together: the factor is read once for all the new columns (a wheelset entering
            // a rail element needs those of both its nodes on both rails at once).
            // (The background solver's computation: its columns and these are the same bits.)
            let (factor, scale) = core.integ.shared_factor(&core.sys, h).map_err(|source| singular(asm, source))?;
            let cols = unit_responses(&factor, scale, &missing);
            self.solved += missing.len() as u64;
            for (i, col) in missing.into_iter().zip(cols) {
                self.solved_again += u64::from(!self.ever.insert(i));
                self.columns.insert(i, (now, col));
            }
        }
        if now % 100 == 0 {
            self.columns.retain(|_, (used, _)| now - *used <= INFLUENCE_KEEP);
        }
        Ok(())
    }
}

/// End positions of a repeated step within this of those the condensed rail response was formed for
/// count as the same, m (the bridge unit counts a repetition so too, see there): moving a load by 1 nm
/// changes the rail motion by the slope of the rail's deflection line times 1 nm, below 1e-12 m.
pub const POSITION_MATCH: f64 = 1e-9;

/// Calls after which an unused column of the influence cache is dropped: 1 000 steps of 1 ms, in which a
/// train at 300 km/h moves 83 m, so that every wheelset of a 2-car train reuses the columns of a rail
/// node its leading wheelset solved; a longer train solves some again. The cache then holds the columns of
/// the rail nodes within about 83 m plus the train's length (the monolithic run of the 2-car Alverca
/// crossing peaks at 214 MB resident, all included).
const INFLUENCE_KEEP: u64 = 1_000;

/// Steps ahead [`InfluenceCache::ahead`] looks: at 300 km/h and 1 ms, 2 m, three sleeper bays (the
/// columns of a bay's nodes are solved together when the first wheelset enters it, about every 7 steps).
const AHEAD_STEPS: f64 = 24.0;

impl InfluenceCache {
    /// Have the background solver solve the columns of the rail equations the wheelsets at
    /// `positions` will load [`AHEAD_STEPS`] steps from now (moving as they did since the last call),
    /// for steps of length `h`; the first call requests those of the positions in between too. Once
    /// the wheelsets stop moving, or with another number of them, nothing is requested.
    fn ahead(&mut self, core: &mut SteppingCore, layout: &FeLayout, h: f64, positions: &[f64]) -> Result<(), StructureError> {
        let first = self.ahead_from.is_empty();
        let far: Vec<f64> = if first || self.ahead_from.len() != positions.len() {
            Vec::new()
        } else {
            positions.iter().zip(&self.ahead_from).map(|(x, x0)| x + AHEAD_STEPS * (x - x0)).collect()
        };
        let moved = far.iter().zip(positions).any(|(a, b)| a != b);
        self.ahead_from.clear();
        self.ahead_from.extend_from_slice(positions);
        if !moved {
            return Ok(());
        }
        let seed = |xs: &[f64]| xs.iter().map(|&x| WheelsetLoad { x, ..Default::default() }).collect::<Vec<_>>();
        let mut eqs = layout.seed_load_equations(&seed(&far));
        if eqs == self.ahead_eqs {
            return Ok(());
        }
        self.ahead_eqs = eqs.clone();
        if self.prefetch.is_none() {
            // The first request: the bays between here and there too.
            for k in 1..AHEAD_STEPS as usize {
                let s = k as f64 / AHEAD_STEPS;
                let xs: Vec<f64> = positions.iter().zip(&far).map(|(x, f)| x + s * (f - x)).collect();
                eqs.extend(layout.seed_load_equations(&seed(&xs)));
            }
            eqs.sort_unstable();
            eqs.dedup();
        }
        eqs.retain(|i| !self.columns.contains_key(i));
        if eqs.is_empty() {
            return Ok(());
        }
        if self.prefetch.is_none() {
            match Prefetcher::start() {
                Some(p) => self.prefetch = Some(p),
                None => return Ok(()),
            }
        }
        let (factor, scale) = core.integ.shared_factor(&core.sys, h).map_err(|source| singular(&layout.asm, source))?;
        self.prefetch.as_ref().expect("started above").request(h, &factor, scale, &eqs);
        Ok(())
    }
}

impl Clone for InfluenceCache {
    /// A clone starts empty: the columns are solved again on demand.
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// Where the bridge's loads go and its motion is read (definition, equation numbering, beam lines,
/// modal basis), apart from the stepping core so that both can be borrowed at once.
#[derive(Debug, Clone)]
struct FeLayout {
    def: BridgeDefinition,
    asm: Assembled,
    /// The reduced basis when stepping in modal coordinates.
    modal: Option<ModalBasis>,
    /// One line per span (simple spans) or one for the whole deck (continuous).
    deck_lines: Vec<BeamLine>,
    /// Left and right rail beams (empty without a track).
    rails: [Option<BeamLine>; 2],
    span_starts: Vec<f64>,
    span_mids: Vec<f64>,
    /// Deck elements as (line, element) with their wind reference depth, for the wind loads.
    wind_elems: Vec<(usize, usize, f64)>,
}

/// The bridge with its state.
#[derive(Debug, Clone)]
pub struct FeBridge {
    layout: FeLayout,
    core: SteppingCore,
    options: SolveOptions,
    model: FeModel,
    /// The lowest modes: computed at construction when the damping or the modal order needs them,
    /// otherwise on the first call of [`FeBridge::modes`] (a crossing that never reads them skips
    /// the Lanczos iteration).
    modes: std::sync::OnceLock<Modes>,
    rayleigh: (f64, f64),
    deck_node_set: Vec<usize>,
    /// Solved columns of [`FeBridge::end_load_influence`] for [`StructuralModel::end_step_response`].
    influence: InfluenceCache,
}

/// The deck as built by [`build_deck`]: its beam lines and the nodes the supports and the track
/// attach to.
struct Deck {
    span_starts: Vec<f64>,
    lines: Vec<BeamLine>,
    /// Sleeper positions on the deck with their deck node (with a track).
    sleepers: Vec<(f64, Option<usize>)>,
    nodes: Vec<usize>,
    /// Per support: the deck node ending the span before it and the one starting the span after.
    end_nodes: Vec<[Option<usize>; 2]>,
}

/// The system to step, from the assembled model: modes, Rayleigh damping, full or modal order.
struct Solution {
    sys: LinearDynamics,
    modal: Option<ModalBasis>,
    mass_factor: SpdFactor,
    solver: SolverKind,
    modes: std::sync::OnceLock<Modes>,
    rayleigh: (f64, f64),
}

fn beam_props(s: &Section, ei_factor: f64, added_mass: f64, added_inertia: f64) -> BeamProperties {
    BeamProperties {
        ea: s.E * s.A,
        ei_y: ei_factor * s.E * s.Iy,
        ei_z: ei_factor * s.E * s.Iz,
        gj: s.G * s.J,
        mass: s.density * s.A + added_mass,
        im: s.density * (s.Iy + s.Iz) + added_inertia,
        shear: s
            .shear_factors
            .map(|[ky, kz]| [s.G * ky * s.A, s.G * kz * s.A]),
    }
}

fn spring(
    a: Option<usize>,
    b: Option<usize>,
    br: &Bearing,
    offsets: [[f64; 3]; 2],
) -> SpringDamper {
    SpringDamper {
        nodes: [a, b],
        stiffness: br.stiffness,
        damping: br.damping,
        offsets,
    }
}

fn lerp_f(a: f64, b: f64, tau: f64) -> f64 {
    (1.0 - tau) * a + tau * b
}

/// A singular factorisation, named by the equation it failed at.
fn singular(asm: &Assembled, source: crate::fem::FemError) -> StructureError {
    let dof = failed_equation(&source).map_or_else(String::new, |i| asm.label(i));
    StructureError::Singular { dof, source }
}

/// Deck nodes (sleeper positions with a track, or a uniform division, plus the span ends) and the
/// deck's beam lines.
fn build_deck(def: &BridgeDefinition, model: &mut FeModel) -> Deck {
    let d = &def.deck;
    let n_spans = d.spans.len();
    let mut span_starts = Vec::with_capacity(n_spans + 1);
    let mut x0 = 0.0;
    for &l in &d.spans {
        span_starts.push(x0);
        x0 += l;
    }
    span_starts.push(x0);
    let mut deck_lines: Vec<BeamLine> = Vec::new();
    let mut sleeper_deck: Vec<(f64, Option<usize>)> = Vec::new(); // (x, deck node)
    let mut deck_node_set = Vec::new();
    let mut end_nodes: Vec<[Option<usize>; 2]> = vec![[None, None]; n_spans + 1];
    let mut current: Option<BeamLine> = None;
    for (j, &l) in d.spans.iter().enumerate() {
        let xs_inner: Vec<f64> = match &def.track {
            Some(t) => {
                let n = ((l / t.sleeper_spacing).round() as usize).max(1);
                (0..n)
                    .map(|i| span_starts[j] + (i as f64 + 0.5) * l / n as f64)
                    .collect()
            }
            None => {
                let n = ((l / d.element_length).round() as usize).max(2);
                (1..n)
                    .map(|i| span_starts[j] + i as f64 * l / n as f64)
                    .collect()
            }
        };
        let start_node = match (&current, d.continuous) {
            (Some(line), true) => *line.nodes.last().expect("a line has nodes"),
            _ => {
                let n = model.add_node([span_starts[j], 0.0, 0.0]);
                deck_node_set.push(n);
                n
            }
        };
        if current.is_none() || !d.continuous {
            if let Some(line) = current.take() {
                deck_lines.push(line);
            }
            current = Some(BeamLine {
                xs: vec![span_starts[j]],
                nodes: vec![start_node],
            });
        }
        end_nodes[j][1] = Some(start_node);
        let line = current.as_mut().expect("set above");
        for &x in &xs_inner {
            let n = model.add_node([x, 0.0, 0.0]);
            deck_node_set.push(n);
            line.xs.push(x);
            line.nodes.push(n);
            if def.track.is_some() {
                sleeper_deck.push((x, Some(n)));
            }
        }
        let end = model.add_node([span_starts[j + 1], 0.0, 0.0]);
        deck_node_set.push(end);
        line.xs.push(span_starts[j + 1]);
        line.nodes.push(end);
        end_nodes[j + 1][0] = Some(end);
    }
    if let Some(line) = current.take() {
        deck_lines.push(line);
    }
    Deck { span_starts, lines: deck_lines, sleepers: sleeper_deck, nodes: deck_node_set, end_nodes }
}

/// The deck section and depth at `x`, interpolated linearly between the stations (if any).
fn station_props(d: &super::bridge_file::Deck, x: f64) -> (Section, f64) {
    let mut s = d.section;
    let st = &d.station;
    if st.is_empty() {
        return (s, d.depth);
    }
    let i = st.partition_point(|p| p.x <= x);
    let (a, b, t) = if i == 0 {
        (&st[0], &st[0], 0.0)
    } else if i == st.len() {
        (&st[i - 1], &st[i - 1], 0.0)
    } else {
        let (a, b) = (&st[i - 1], &st[i]);
        (a, b, (x - a.x) / (b.x - a.x))
    };
    s.A = lerp_f(a.A, b.A, t);
    s.Iy = lerp_f(a.Iy, b.Iy, t);
    s.Iz = lerp_f(a.Iz, b.Iz, t);
    s.J = lerp_f(a.J, b.J, t);
    (s, lerp_f(a.depth, b.depth, t))
}

/// The deck's beam elements; returns each element's (line, element, wind reference depth).
fn add_deck_elements(def: &BridgeDefinition, model: &mut FeModel, lines: &[BeamLine]) -> Vec<(usize, usize, f64)> {
    let d = &def.deck;
    let mut wind_elems = Vec::new();
    for (li, line) in lines.iter().enumerate() {
        for e in 0..line.nodes.len() - 1 {
            let xm = 0.5 * (line.xs[e] + line.xs[e + 1]);
            let (s, depth) = station_props(d, xm);
            let props = beam_props(&s, 1.0, d.added_mass, d.added_inertia);
            model.beams.push(BeamElement {
                nodes: [line.nodes[e], line.nodes[e + 1]],
                props,
                orientation: None,
                offsets: [[0.0; 3]; 2],
            });
            let exposed = d.wind.map_or(0.0, |w| w.exposed_height);
            wind_elems.push((li, e, depth + exposed));
        }
    }
    wind_elems
}

/// Supports: piers (beams from a clamped base, with the cap mass), bearings (springs, rigid where
/// infinite) and monolithic connections.
fn add_supports(def: &BridgeDefinition, model: &mut FeModel, deck: &Deck) {
    let bearing_z = -def.deck.axis_above_bearing;
    for (i, sl) in def.supports.iter().enumerate() {
        let x = deck.span_starts[i];
        let deck_ends: Vec<usize> = {
            let mut v: Vec<usize> = deck.end_nodes[i].iter().flatten().copied().collect();
            v.dedup();
            v
        };
        let top: Option<usize> = match &sl.pier {
            None => None,
            Some(p) => {
                let props = beam_props(&p.section, p.cracked_factor, 0.0, 0.0);
                let base_z = bearing_z - p.height;
                let mut prev = model.add_node([x, 0.0, base_z]);
                model.supports.push(Support {
                    node: prev,
                    fixed: [true; 6],
                });
                let monolithic = sl.bearing == "monolithic";
                for k in 1..=p.elements {
                    let z = base_z + p.height * k as f64 / p.elements as f64;
                    let (node, offsets) = if monolithic && k == p.elements {
                        (deck_ends[0], [[0.0; 3], [0.0, 0.0, bearing_z]])
                    } else {
                        (model.add_node([x, 0.0, z]), [[0.0; 3]; 2])
                    };
                    model.beams.push(BeamElement {
                        nodes: [prev, node],
                        props,
                        orientation: None,
                        offsets,
                    });
                    prev = node;
                }
                if sl.cap_mass > 0.0 {
                    model.masses.push(PointMass {
                        node: prev,
                        mass: sl.cap_mass,
                        inertia: [0.0; 3],
                    });
                }
                Some(prev)
            }
        };
        if sl.bearing != "monolithic" {
            let mut br = def.bearings[&sl.bearing];
            let rigid = br.stiffness.map(|k| k == f64::INFINITY);
            for k in &mut br.stiffness {
                if *k == f64::INFINITY {
                    *k = 0.0;
                }
            }
            for &dn in &deck_ends {
                if rigid.contains(&true) {
                    // validated: an abutment with no offset, so the deck node itself is held
                    model.supports.push(Support {
                        node: dn,
                        fixed: rigid,
                    });
                }
                model.springs.push(spring(
                    top,
                    Some(dn),
                    &br,
                    [[0.0; 3], [0.0, 0.0, bearing_z]],
                ));
            }
        }
    }
}

/// The sleeper positions of the whole track: the approach on rigid ground before the bridge, those
/// on the deck, the approach after it.
fn sleeper_positions(t: &super::bridge_file::Track, total: f64, on_deck: &[(f64, Option<usize>)]) -> Vec<(f64, Option<usize>)> {
    let na = (t.approach_length / t.sleeper_spacing).round() as usize;
    let mut sleepers: Vec<(f64, Option<usize>)> = Vec::new();
    if na > 0 {
        let sa = t.approach_length / na as f64;
        sleepers.extend((0..na).map(|i| (-t.approach_length + (i as f64 + 0.5) * sa, None)));
    }
    sleepers.extend(on_deck.iter().copied());
    if na > 0 {
        let sa = t.approach_length / na as f64;
        sleepers.extend((0..na).map(|i| (total + (i as f64 + 0.5) * sa, None)));
    }
    sleepers
}

/// The two rails: beams with a node at every sleeper, over the approaches, clamped at their ends.
fn add_rails(def: &BridgeDefinition, t: &super::bridge_file::Track, model: &mut FeModel, total: f64, sleepers: &[(f64, Option<usize>)]) -> [Option<BeamLine>; 2] {
    let d = &def.deck;
    let rail_z = d.rail_height - t.rail.head_above_axis;
    let na = (t.approach_length / t.sleeper_spacing).round() as usize;
    let rail_props = BeamProperties {
        ea: t.rail.E * t.rail.A,
        ei_y: t.rail.E * t.rail.Iy,
        ei_z: t.rail.E * t.rail.Iz,
        gj: t.rail.G * t.rail.J,
        mass: t.rail.mass,
        im: t.rail.mass * (t.rail.Iy + t.rail.Iz) / t.rail.A,
        shear: None,
    };
    let x_first = -t.approach_length;
    let x_last = total + t.approach_length;
    let mut rails: [Option<BeamLine>; 2] = [None, None];
    for side in Side::BOTH {
        let y = side.sign() * d.rail_half_distance;
        let mut line = BeamLine {
            xs: Vec::new(),
            nodes: Vec::new(),
        };
        let mut xs: Vec<f64> = sleepers.iter().map(|s| s.0).collect();
        if xs.first().is_none_or(|&x| x > x_first) {
            xs.insert(0, x_first);
        }
        if xs.last().is_none_or(|&x| x < x_last) {
            xs.push(x_last);
        }
        for x in xs {
            let n = model.add_node([x, y, rail_z]);
            line.xs.push(x);
            line.nodes.push(n);
        }
        for e in 0..line.nodes.len() - 1 {
            model.beams.push(BeamElement {
                nodes: [line.nodes[e], line.nodes[e + 1]],
                props: rail_props,
                orientation: None,
                offsets: [[0.0; 3]; 2],
            });
        }
        // The rail's ends continue on the rigid track beyond the model (where the train sees
        // zero rail motion): clamped there, so that a wheel enters the model without a jump.
        if na > 0 {
            for &n in [line.nodes[0], *line.nodes.last().expect("two nodes at least")].iter() {
                model.supports.push(Support { node: n, fixed: [true; 6] });
            }
        }
        rails[side.index()] = Some(line);
    }
    rails
}

/// At every sleeper: the sleeper mass on the rail pads, the ballast mass under it, and the layers
/// down to the deck (or the rigid ground on the approaches).
fn add_sleepers(def: &BridgeDefinition, t: &super::bridge_file::Track, model: &mut FeModel, sleepers: &[(f64, Option<usize>)], rails: &[Option<BeamLine>; 2]) {
    let d = &def.deck;
    let rail_z = d.rail_height - t.rail.head_above_axis;
    let sh = t.sleeper_height;
    for &(x, deck_node) in sleepers {
        let sleeper = model.add_node([x, 0.0, sh]);
        model.masses.push(PointMass {
            node: sleeper,
            mass: t.sleeper_mass,
            inertia: t.sleeper_inertia,
        });
        for side in Side::BOTH {
            let line = rails[side.index()].as_ref().expect("built above");
            let idx = line
                .xs
                .iter()
                .position(|&p| p == x)
                .expect("a rail node at each sleeper");
            let y = side.sign() * d.rail_half_distance;
            model.springs.push(spring(
                Some(sleeper),
                Some(line.nodes[idx]),
                &t.pad,
                [[0.0, y, rail_z - sh], [0.0; 3]],
            ));
        }
        // ballast mass: translations only (its rotations are held), at the sleeper's position
        let ballast = model.add_node([x, 0.0, sh]);
        model.masses.push(PointMass {
            node: ballast,
            mass: t.ballast_mass,
            inertia: [0.0; 3],
        });
        model.supports.push(Support {
            node: ballast,
            fixed: [false, false, false, true, true, true],
        });
        // ballast translations: sleeper to ballast mass; its rotational stiffness (the bed
        // resisting the sleeper's rotations) acts between the sleeper and the deck (or ground)
        let mut trans = t.ballast;
        let mut rot = t.ballast;
        for i in 0..6 {
            if i < 3 {
                rot.stiffness[i] = 0.0;
                rot.damping[i] = 0.0;
            } else {
                trans.stiffness[i] = 0.0;
                trans.damping[i] = 0.0;
            }
        }
        model
            .springs
            .push(spring(Some(sleeper), Some(ballast), &trans, [[0.0; 3]; 2]));
        match deck_node {
            Some(dn) => {
                model.springs.push(spring(
                    Some(dn),
                    Some(ballast),
                    &t.subballast,
                    [[0.0, 0.0, sh], [0.0; 3]],
                ));
                model.springs.push(spring(
                    Some(dn),
                    Some(sleeper),
                    &rot,
                    [[0.0, 0.0, sh], [0.0; 3]],
                ));
            }
            None => {
                model.springs.push(spring(
                    None,
                    Some(ballast),
                    &t.subballast,
                    [[0.0; 3]; 2],
                ));
                model
                    .springs
                    .push(spring(None, Some(sleeper), &rot, [[0.0; 3]; 2]));
            }
        }
    }
}

/// How many modes to compute: as many as the file asks, at least 2 and at least the modal order.
fn modes_wanted(def: &BridgeDefinition, options: &SolveOptions, n: usize) -> Result<usize, StructureError> {
    match options.modal_modes {
        Some(nm) => {
            if nm == 0 || nm > n {
                return Err(StructureError::InvalidParameter {
                    name: "modal_modes",
                    value: nm as f64,
                    expected: "between 1 and the number of free dofs",
                });
            }
            Ok(def.modes.max(nm).max(2))
        }
        None => Ok(def.modes.max(2)),
    }
}

/// The lowest modes of the full model, by Lanczos on `K` (shift 0).
fn lowest_modes(def: &BridgeDefinition, options: &SolveOptions, asm: &Assembled) -> Result<Modes, StructureError> {
    let n_wanted = modes_wanted(def, options, asm.order())?;
    lanczos_modes(&asm.k, &asm.m, n_wanted, 0.0, options.solver).map_err(|e| singular(asm, e))
}

/// The lowest modes and the Rayleigh coefficients fitted at the file's two frequencies or at the
/// first two modes. The modes are computed here only when the damping or the modal reduction needs
/// them; otherwise `K` is factorised once, so that a singular structure (a mechanism) is refused at
/// construction all the same, and the modes are left for the first [`FeBridge::modes`].
fn modes_and_damping(def: &BridgeDefinition, options: &SolveOptions, asm: &Assembled) -> Result<(std::sync::OnceLock<Modes>, (f64, f64)), StructureError> {
    let modes = std::sync::OnceLock::new();
    let needs_modes = options.modal_modes.is_some() || (def.damping.zeta > 0.0 && def.damping.frequencies.is_none());
    if needs_modes {
        let _ = modes.set(lowest_modes(def, options, asm)?);
    } else {
        SpdFactor::factor(options.solver, &asm.k).map_err(|e| singular(asm, e))?;
    }
    let rayleigh = if def.damping.zeta > 0.0 {
        let (w1, w2) = match def.damping.frequencies {
            Some([f1, f2]) => (2.0 * std::f64::consts::PI * f1, 2.0 * std::f64::consts::PI * f2),
            None => {
                let m = modes.get().expect("computed above: the damping needs them");
                (m.omega2[0].sqrt(), m.omega2[1].sqrt())
            }
        };
        rayleigh_coefficients(w1, def.damping.zeta, w2, def.damping.zeta)
    } else {
        (0.0, 0.0)
    };
    Ok((modes, rayleigh))
}

/// The system to step: the full model with Rayleigh plus discrete damping, or its projection on the
/// lowest `modal_modes` mass-normalised modes.
fn solution(def: &BridgeDefinition, options: &SolveOptions, asm: &Assembled) -> Result<Solution, StructureError> {
    let (modes, rayleigh) = modes_and_damping(def, options, asm)?;
    let n = asm.order();
    let c_r = CsrMatrix::linear_combination(rayleigh.0, &asm.m, rayleigh.1, &asm.k);
    let c = CsrMatrix::linear_combination(1.0, &c_r, 1.0, &asm.c);
    let Some(nm) = options.modal_modes else {
        let mass_factor = SpdFactor::factor(options.solver, &asm.m).map_err(|e| singular(asm, e))?;
        let sys = LinearDynamics { m: asm.m.clone(), c, k: asm.k.clone() };
        return Ok(Solution { sys, modal: None, mass_factor, solver: options.solver, modes, rayleigh });
    };
    let modes_now = modes.get().ok_or_else(|| StructureError::Model { problem: "internal: the modal reduction's modes were not computed".into() })?;
    let shapes = &modes_now.shapes[..nm];
    let mut rows = vec![0.0; n * nm];
    for (j, phi) in shapes.iter().enumerate() {
        for i in 0..n {
            rows[i * nm + j] = phi[i];
        }
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut mt = crate::fem::sparse::Triplets::new(nm);
    let mut kt = crate::fem::sparse::Triplets::new(nm);
    let mut ct = crate::fem::sparse::Triplets::new(nm);
    for j in 0..nm {
        mt.add(j, j, 1.0);
        kt.add(j, j, modes_now.omega2[j]);
        let cphi = c.mul_vec(&shapes[j]);
        for (i, phi_i) in shapes.iter().enumerate() {
            ct.add(i, j, dot(phi_i, &cphi));
        }
    }
    let mr = [
        shapes.iter().map(|p| dot(p, &asm.mr[1])).collect(),
        shapes.iter().map(|p| dot(p, &asm.mr[2])).collect(),
    ];
    let m_r = mt.to_csr();
    let mass_factor = SpdFactor::factor(SolverKind::Band, &m_r).map_err(|e| singular(asm, e))?;
    let sys = LinearDynamics { m: m_r, c: ct.to_csr(), k: kt.to_csr() };
    Ok(Solution { sys, modal: Some(ModalBasis { n: nm, rows, mr }), mass_factor, solver: SolverKind::Band, modes, rayleigh })
}

impl FeBridge {
    /// Build the bridge of a definition file for `n_wheelsets` wheelsets, at rest at `t = 0`.
    pub fn new(
        def: &BridgeDefinition,
        n_wheelsets: usize,
        options: SolveOptions,
    ) -> Result<Self, StructureError> {
        check_stepping(options.substeps, options.hht_alpha)?;
        let mut model = FeModel::default();
        let deck = build_deck(def, &mut model);
        let wind_elems = add_deck_elements(def, &mut model, &deck.lines);
        add_supports(def, &mut model, &deck);
        let mut rails: [Option<BeamLine>; 2] = [None, None];
        if let Some(t) = &def.track {
            let total = *deck.span_starts.last().expect("a bridge has spans");
            let sleepers = sleeper_positions(t, total, &deck.sleepers);
            rails = add_rails(def, t, &mut model, total, &sleepers);
            add_sleepers(def, t, &mut model, &sleepers, &rails);
        }
        let asm = model.assemble().map_err(|e| StructureError::Model {
            problem: e.to_string(),
        })?;
        let sol = solution(def, &options, &asm)?;
        let n_state = sol.sys.m.order();
        let integ = HhtIntegrator::with_solver(HhtParameters::hht(options.hht_alpha), n_state, sol.solver);
        let n_spans = def.deck.spans.len();
        let core = SteppingCore::new(sol.sys, integ, sol.mass_factor, n_wheelsets, n_spans, options.substeps, true);
        let span_starts = deck.span_starts;
        Ok(Self {
            layout: FeLayout {
                def: def.clone(),
                asm,
                modal: sol.modal,
                deck_lines: deck.lines,
                rails,
                span_mids: (0..n_spans).map(|j| 0.5 * (span_starts[j] + span_starts[j + 1])).collect(),
                span_starts,
                wind_elems,
            },
            core,
            options,
            model,
            modes: sol.modes,
            rayleigh: sol.rayleigh,
            deck_node_set: deck.nodes,
            influence: InfluenceCache::default(),
        })
    }

    /// Build from a file path or resource name (see [`BridgeDefinition::resolve`]).
    pub fn from_file(
        name_or_path: &str,
        resources: Option<&std::path::Path>,
        n_wheelsets: usize,
        options: SolveOptions,
    ) -> Result<Self, StructureError> {
        let path =
            BridgeDefinition::resolve(name_or_path, resources).map_err(StructureError::File)?;
        let def = BridgeDefinition::from_path(&path).map_err(StructureError::File)?;
        Self::new(&def, n_wheelsets, options)
    }

    /// The definition the bridge was built from.
    pub fn definition(&self) -> &BridgeDefinition {
        &self.layout.def
    }

    /// The FE model (nodes, elements).
    pub fn model(&self) -> &FeModel {
        &self.model
    }

    /// The assembled matrices (free dofs).
    pub fn assembled(&self) -> &Assembled {
        &self.layout.asm
    }

    /// The system matrices including the Rayleigh and discrete damping.
    pub fn system(&self) -> &LinearDynamics {
        &self.core.sys
    }

    /// Number of free degrees of freedom.
    pub fn dof_count(&self) -> usize {
        self.core.u.len()
    }

    /// Current displacement of the free dofs (for checks).
    pub fn displacements(&self) -> Vec<f64> {
        (0..self.layout.asm.order())
            .map(|i| self.layout.field_value(&self.core.u, i))
            .collect()
    }

    /// Number of factorisations of the effective matrix so far.
    pub fn factorisations(&self) -> usize {
        self.core.integ.factorisations()
    }

    /// Rayleigh coefficients `(a0, a1)`.
    pub fn rayleigh_coefficients(&self) -> (f64, f64) {
        self.rayleigh
    }

    /// The lowest modes (as many as the file's `modes`, at least 2 and at least the modal order),
    /// computed on the first call unless the construction needed them.
    pub fn modes(&self) -> Result<&Modes, StructureError> {
        if let Some(m) = self.modes.get() {
            return Ok(m);
        }
        let m = lowest_modes(&self.layout.def, &self.options, &self.layout.asm)?;
        Ok(self.modes.get_or_init(|| m))
    }

    /// Static displacements (free dofs) `K⁻¹·f` under the given wheel loads, a constant ground
    /// acceleration (inertia loads `−M·r·a_g`; `az = +9.81` is self-weight) and wind speeds per span.
    pub fn static_displacements(
        &self,
        loads: &[WheelsetLoad],
        ground: GroundAcceleration,
        wind: &[f64],
    ) -> Result<Vec<f64>, StructureError> {
        check_inputs(loads, ground, wind)?;
        let asm = &self.layout.asm;
        let mut f = vec![0.0; asm.order()];
        let mut w = vec![0.0; self.core.wind.len()];
        for (j, x) in w.iter_mut().enumerate() {
            *x = wind.get(j).copied().unwrap_or(0.0);
        }
        self.layout.load_vector_of(loads, ground, &w, &mut f, true);
        let factor = SpdFactor::factor(self.options.solver, &asm.k).map_err(|source| singular(asm, source))?;
        factor.solve_in_place(&mut f);
        Ok(f)
    }

    /// Displacement `[ux, uy, uz, rx, ry, rz]` of a node in a field of free-dof values (0 where held).
    pub fn node_values(&self, field: &[f64], node: usize) -> [f64; 6] {
        let mut out = [0.0; 6];
        for (d, o) in out.iter_mut().enumerate() {
            if let Some(i) = self.layout.asm.eq.get(6 * node + d).copied().flatten() {
                *o = field[i];
            }
        }
        out
    }

    /// The node of the model closest to a point (m).
    pub fn nearest_node(&self, p: [f64; 3]) -> usize {
        let d2 = |q: &[f64; 3]| (0..3).map(|i| (q[i] - p[i]).powi(2)).sum::<f64>();
        (0..self.model.nodes.len())
            .min_by(|&a, &b| d2(&self.model.nodes[a]).total_cmp(&d2(&self.model.nodes[b])))
            .unwrap_or(0)
    }

    /// Midspan response of the first span (the shape of [`super::SimpleSpanBridge::midspan`]).
    pub fn midspan(&self) -> MidspanResponse {
        self.span_midspan(0)
    }
    /// [`StructuralModel::step_sensitivity`] for wheel forces alone from the solved columns of
    /// `cache`: `Δa = (1 + α)·K_eff⁻¹·Δf` at the equations read, `Δu = β·h²·Δa`, `Δv = γ·h·Δa`, with
    /// the midspan response.
    fn sensitivity_from_columns(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad], cache: &mut InfluenceCache) -> Result<StepSensitivity, StructureError> {
        cache.start_step(h, start_positions, seed);
        let loads = self.layout.seed_load_weights(seed);
        // The equations the wheelsets' loads reach whatever their values (as the condensed response).
        let eqs = self.layout.seed_load_equations(seed);
        let n_spans = self.span_count();
        let mut out = StepSensitivity { rails: vec![0.0; 12 * seed.len()], midspan: vec![MidspanResponse::default(); n_spans] };
        if eqs.is_empty() {
            return Ok(out);
        }
        cache.ensure(&mut self.core, &self.layout.asm, eqs.iter().copied())?;
        // The equations read (rails at every wheelset, midspans), each once and in order, and Δa at
        // them, column by column (each column read at nearby entries).
        let rail_reads: Vec<Vec<(usize, [f64; 3])>> =
            seed.iter().flat_map(|l| Side::BOTH.map(|side| self.layout.rail_read_weights(side, l.x))).collect();
        let mid_reads: Vec<Vec<(usize, [f64; 4])>> = (0..n_spans)
            .map(|j| {
                let line = if self.layout.def.deck.continuous { &self.layout.deck_lines[0] } else { &self.layout.deck_lines[j] };
                self.layout.line_weights(line, self.layout.span_mids[j])
            })
            .collect();
        let mut read: Vec<usize> = rail_reads.iter().flatten().map(|&(j, _)| j).chain(mid_reads.iter().flatten().map(|&(j, _)| j)).collect();
        read.sort_unstable();
        read.dedup();
        let nr = read.len();
        if cache.gathered.as_ref().map_or(true, |g| g.loads != eqs || g.read != read) {
            // Each column is read at scattered entries: gathered once for the step's repetitions.
            let mut m = vec![0.0; eqs.len() * nr];
            for (row, i) in m.chunks_mut(nr.max(1)).zip(&eqs) {
                let col = &cache.columns[i].1;
                for (x, &j) in row.iter_mut().zip(&read) {
                    *x = col[j];
                }
            }
            cache.gathered = Some(Gathered { loads: eqs, read: read.clone(), m });
        }
        let g = cache.gathered.as_ref().expect("gathered above");
        let mut da = vec![0.0; nr];
        // The loads' equations are among those gathered (both in order).
        let mut k = 0;
        for &(i, w) in &loads {
            while g.loads[k] != i {
                k += 1;
            }
            for (d, x) in da.iter_mut().zip(&g.m[k * nr..(k + 1) * nr]) {
                *d += w * x;
            }
        }
        let da_at = |j: usize| da[read.binary_search(&j).expect("every equation read is listed")];
        let (fu, fv) = self.core.integ.response_factors(h);
        for (slot, weights) in rail_reads.iter().enumerate() {
            let mut d = [0.0; 3];
            for &(j, c) in weights {
                let a = da_at(j);
                for m in 0..3 {
                    d[m] += c[m] * a;
                }
            }
            let o = &mut out.rails[6 * slot..6 * slot + 6];
            for m in 0..3 {
                o[m] = fu * d[m];
                o[3 + m] = fv * d[m];
            }
        }
        for (m, weights) in out.midspan.iter_mut().zip(&mid_reads) {
            let (mut uy, mut uz) = (0.0, 0.0);
            for &(i, c) in weights {
                let a = da_at(i);
                uy += c[1] * a;
                uz += c[2] * a;
            }
            *m = MidspanResponse { uy: fu * uy, uz: fu * uz, ay: uy, az: uz };
        }
        Ok(out)
    }

    /// [`FeBridge::sensitivity_from_columns`] for the rail motion alone (the rail part of
    /// `StepSensitivity::rails`): the sum of the condensed response of the step's unit load components
    /// times the seed's components. The response is formed by the first call for a step (key: its
    /// length, start and end positions; end positions within [`POSITION_MATCH`] of the key's count as
    /// the same), whatever the seed's forces (a master may prepare a step's repetitions off its serial
    /// path, `CouplingOptions::overlap`), and serves its repetitions: a call then costs one multiply-add
    /// per rail output and loaded component instead of a pass over the cached columns at every
    /// equation read.
    fn rails_from_condensed(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad], cache: &mut InfluenceCache) -> Result<Vec<f64>, StructureError> {
        let key = cache.start_step(h, start_positions, seed);
        let n_start = start_positions.len();
        let same = cache.condensed.as_ref().is_some_and(|c| {
            c.key.len() == key.len()
                && c.key.iter().zip(&key).enumerate().all(|(i, (a, b))| a.to_bits() == b.to_bits() || (i > n_start && (a - b).abs() <= POSITION_MATCH))
        });
        if !same {
            // The storage of the response it replaces is reused (as that of the gather).
            let storage = cache.condensed.take().map(|c| c.m).unwrap_or_default();
            let m = self.condensed_rails(h, seed, cache, storage)?;
            cache.condensed = Some(Condensed { key, rows: 12 * seed.len(), m });
        }
        let c = cache.condensed.as_ref().expect("formed above");
        let mut rails = vec![0.0; c.rows];
        for (k, l) in seed.iter().enumerate() {
            for (side, r) in l.rails.iter().enumerate() {
                for (q, v) in [r.fx, r.fy, r.fz, r.mx].into_iter().enumerate() {
                    if v != 0.0 {
                        let col = &c.m[(8 * k + 4 * side + q) * c.rows..][..c.rows];
                        for (o, x) in rails.iter_mut().zip(col) {
                            *o += v * x;
                        }
                    }
                }
            }
        }
        Ok(rails)
    }

    /// The condensed rail response of [`Condensed`] for the wheelsets of `seed` at their positions
    /// (their forces unused), from the cached columns.
    /// `storage`: a vector whose allocation the result may reuse.
    fn condensed_rails(&mut self, h: f64, seed: &[WheelsetLoad], cache: &mut InfluenceCache, storage: Vec<f64>) -> Result<Vec<f64>, StructureError> {
        let eqs = self.layout.seed_load_equations(seed);
        if eqs.is_empty() {
            let mut out = storage;
            out.clear();
            out.resize(8 * seed.len() * 12 * seed.len(), 0.0);
            return Ok(out);
        }
        cache.ensure(&mut self.core, &self.layout.asm, eqs.iter().copied())?;
        let positions: Vec<f64> = seed.iter().map(|l| l.x).collect();
        if self.options.prefetch {
            cache.ahead(&mut self.core, &self.layout, h, &positions)?;
        }
        // Every unit load component, column 8·k + 4·side + q.
        let load_w: Vec<Vec<(usize, f64)>> = positions
            .iter()
            .flat_map(|&x| Side::BOTH.into_iter().flat_map(move |side| (0..4).map(move |q| (x, side, q))))
            .map(|(x, side, q)| {
                let mut comp = [0.0; 4];
                comp[q] = 1.0;
                self.layout.rail_load_weights(side, x, comp)
            })
            .collect();
        Ok(self.load_responses(h, &positions, &load_w, &eqs, cache, storage))
    }

    /// The rail motion `[uy, uz, rx, vy, vz, wx]` at the positions `read` (left then right rail at
    /// each) caused by each unit load component of `load_w` (its weights by equation) at the end of a
    /// step of length `h`, from the cached columns of `loaded` (every equation of `load_w`, in order,
    /// each once): `12·read.len()` values per component, one component after the other, zero for a
    /// component without weights (a wheel off the rails); in `storage`'s allocation.
    fn load_responses(&self, h: f64, read: &[f64], load_w: &[Vec<(usize, f64)>], loaded: &[usize], cache: &mut InfluenceCache, storage: Vec<f64>) -> Vec<f64> {
        let read_w: Vec<Vec<(usize, [f64; 3])>> =
            read.iter().flat_map(|&x| Side::BOTH.map(|side| self.layout.rail_read_weights(side, x))).collect();
        let rows = 6 * read_w.len();
        // The columns' entries at the equations read, gathered (each column is read at a few scattered
        // entries, many times) and kept for the next call.
        let (row_at, read_at) = cache.gather(loaded, &read_w);
        let g = &cache.rail;
        let nr = g.width;
        let (fu, fv) = self.core.integ.response_factors(h);
        let mut out = storage;
        out.clear();
        out.reserve(rows * load_w.len());
        // A group's rail outputs, appended to `out` (so that it is written once).
        let mut outputs = vec![0.0; GROUP * rows];
        // K_eff⁻¹·(each load) at the equations read, for the components of a group at once (the rail
        // outputs of the group's components then share their loads of the read weights).
        let mut a = vec![0.0; GROUP * nr.max(1)];
        for lws in load_w.chunks(GROUP) {
            if lws.iter().all(|lw| lw.is_empty()) {
                out.resize(out.len() + lws.len() * rows, 0.0);
                continue;
            }
            for (q, aq) in a.chunks_exact_mut(nr.max(1)).enumerate() {
                let Some((&(i0, w0), rest)) = lws.get(q).and_then(|lw| lw.split_first()) else {
                    aq.fill(0.0);
                    continue;
                };
                let row = |i: usize| {
                    let r = row_at[loaded.binary_search(&i).expect("every equation loaded is listed")];
                    &g.m[r * nr..(r + 1) * nr]
                };
                // The sum from zero, in the order of the weights.
                for (x, gv) in aq.iter_mut().zip(row(i0)) {
                    *x = 0.0 + w0 * gv;
                }
                for &(i, w) in rest {
                    for (x, gv) in aq.iter_mut().zip(row(i)) {
                        *x += w * gv;
                    }
                }
            }
            // (A component without weights has `a` = +0, so its outputs are +0, as zeros written.)
            rail_outputs(&read_at, &a, nr, (fu, fv), &mut outputs);
            out.extend_from_slice(&outputs[..lws.len() * rows]);
        }
        out
    }

    /// Block until the background solver of influence columns ([`SolveOptions::prefetch`]) has solved
    /// every column requested so far: for tests and benchmarks that need it to have done its work.
    pub fn wait_for_columns_ahead(&self) {
        if let Some(p) = &self.influence.prefetch {
            p.wait_idle();
        }
    }

    /// The running maximum |vertical deck acceleration| updated with the deck's current accelerations.
    fn track_max_deck_az(&mut self) {
        let mut max_az = self.core.max_deck_az.unwrap_or(0.0);
        for &node in &self.deck_node_set {
            if let Some(i) = self.layout.asm.eq[6 * node + 2] {
                max_az = max_az.max(self.layout.field_value(&self.core.a, i).abs());
            }
        }
        self.core.max_deck_az = Some(max_az);
    }

    /// [`StructuralModel::step_by_force_change`]: the end state `made` plus `Δa = (1 + α)·K_eff⁻¹·Δf`
    /// of the seed's forces on every equation (one solve with the factorised effective matrix, no
    /// matrix products: cheaper than a whole step and, on alverca, than summing the cached columns of
    /// the ~160 loaded equations of a 2-car train, which stream 13 MB; measured in process, 0.14 ms,
    /// 0.33 ms and 0.24 ms), `Δu = β·h²·Δa`, `Δv = γ·h·Δa`; the running
    /// maximum deck acceleration is that held now (the step's start) updated with the new
    /// accelerations, as a whole step does.
    fn step_from_force_change(&mut self, h: f64, made: &StructureState, loads_end: &[WheelsetLoad], seed: &[WheelsetLoad]) -> Result<bool, StructureError> {
        let n = self.core.u.len();
        if made.u.len() != n || made.v.len() != n || made.a.len() != n || made.loads.len() != loads_end.len() || made.wind.len() != self.core.wind.len() {
            return Ok(false);
        }
        let mut da = vec![0.0; n];
        for (i, w) in self.layout.seed_load_weights(seed) {
            da[i] = w;
        }
        let (fu, fv) = self.core.integ.end_load_response(&self.core.sys, h, &mut da).map_err(|source| singular(&self.layout.asm, source))?;
        self.core.take_made_step(made, loads_end, &da, fu, fv)?;
        self.track_max_deck_az();
        Ok(true)
    }

    /// The exact response of the rail motion at the end of a step of length `h` to unit end-of-step
    /// wheel loads, for the monolithic reference's condensation: column `c` is the change of the rail
    /// motion at the positions `read` (per position left then right rail, `[uy, uz, rx, vy, vz, wx]`
    /// each) caused by a unit load component `loads[c] = (x, side, q)` (`q` indexes `[Fx, Fy, Fz, Mx]`)
    /// at the end of the step. `cache` keeps the solved columns `K_eff⁻¹·e_i` between calls (the wheels
    /// stay on the same rail elements for several steps); entries not used in a call are dropped.
    /// `None` when the bridge steps in modal coordinates or in sub-steps (the caller then probes whole
    /// steps).
    pub fn end_load_influence(
        &mut self,
        h: f64,
        read: &[f64],
        loads: &[(f64, Side, usize)],
        cache: &mut InfluenceCache,
    ) -> Result<Option<Vec<Vec<f64>>>, StructureError> {
        if self.layout.modal.is_some() || self.options.substeps != 1 {
            return Ok(None);
        }
        cache.set_step_length(h);
        // Load weights: equation → coefficient, per load component.
        let load_w: Vec<Vec<(usize, f64)>> = loads
            .iter()
            .map(|&(x, side, q)| {
                let mut comp = [0.0; 4];
                comp[q] = 1.0;
                self.layout.rail_load_weights(side, x, comp)
            })
            .collect();
        // The equations loaded, each once and in order.
        let mut loaded: Vec<usize> = load_w.iter().flatten().map(|&(i, _)| i).collect();
        loaded.sort_unstable();
        loaded.dedup();
        cache.calls += 1;
        cache.ensure(&mut self.core, &self.layout.asm, loaded.iter().copied())?;
        if self.options.prefetch {
            cache.ahead(&mut self.core, &self.layout, h, read)?;
        }
        let responses = self.load_responses(h, read, &load_w, &loaded, cache, Vec::new());
        let rows = 12 * read.len();
        let out = (0..load_w.len()).map(|c| responses[c * rows..(c + 1) * rows].to_vec()).collect();
        Ok(Some(out))
    }

}

/// Load components whose rail outputs [`rail_outputs`] forms together.
const GROUP: usize = 4;

/// The rail motion `[uy, uz, rx, vy, vz, wx]` per read slot (6 per slot) of [`GROUP`] load components
/// from their end-of-step acceleration changes `a` at the gathered read equations (`nr` entries per
/// component, `read_at`: weights by gathered index) and the response factors `(fu, fv)` (`Δu = fu·Δa`,
/// `Δv = fv·Δa`): into `out`, one component after the other.
fn rail_outputs(read_at: &ReadAt, a: &[f64], nr: usize, (fu, fv): (f64, f64), out: &mut [f64]) {
    let rows = 6 * (read_at.start.len() - 1);
    let lanes: Vec<&[f64]> = a.chunks_exact(nr.max(1)).collect();
    let [a0, a1, a2, a3] = lanes[..] else { unreachable!("a holds GROUP components") };
    for (slot, w) in read_at.start.windows(2).enumerate() {
        // Each component's sum in the order of the weights, as for one component alone.
        let mut d = [[0.0; GROUP]; 3];
        for &(j, c) in &read_at.at[w[0]..w[1]] {
            let v = [a0[j], a1[j], a2[j], a3[j]];
            for m in 0..3 {
                for q in 0..GROUP {
                    d[m][q] += c[m] * v[q];
                }
            }
        }
        for q in 0..GROUP {
            let o = &mut out[q * rows + 6 * slot..q * rows + 6 * slot + 6];
            for m in 0..3 {
                o[m] = fu * d[m][q];
                o[3 + m] = fv * d[m][q];
            }
        }
    }
}

impl FeLayout {
    /// The equations the wheel loads of `seed` at their positions can reach (whatever the forces), in
    /// order, each once: a superset of those of [`FeLayout::seed_load_weights`].
    fn seed_load_equations(&self, seed: &[WheelsetLoad]) -> Vec<usize> {
        let mut eqs: Vec<usize> = Vec::new();
        for l in seed {
            for side in Side::BOTH {
                if let Some((line, _, _)) = self.rail_line_at(side, l.x) {
                    eqs.extend(self.line_weights(line, l.x).into_iter().map(|(i, _)| i));
                }
            }
        }
        eqs.sort_unstable();
        eqs.dedup();
        eqs
    }

    /// The load vector of the wheel forces of `seed` at their positions, as one weight per loaded
    /// equation (wheels on the same element share equations), in equation order.
    fn seed_load_weights(&self, seed: &[WheelsetLoad]) -> Vec<(usize, f64)> {
        let mut load_w: Vec<(usize, f64)> = Vec::new();
        for l in seed {
            for side in Side::BOTH {
                let r = l.rails[side.index()];
                let comp = [r.fx, r.fy, r.fz, r.mx];
                if comp.iter().any(|&c| c != 0.0) {
                    load_w.extend(self.rail_load_weights(side, l.x, comp));
                }
            }
        }
        load_w.sort_unstable_by_key(|&(i, _)| i);
        let mut loads: Vec<(usize, f64)> = Vec::with_capacity(load_w.len());
        for (i, w) in load_w {
            match loads.last_mut() {
                Some(last) if last.0 == i => last.1 += w,
                _ => loads.push((i, w)),
            }
        }
        loads
    }

    /// Value of a state field (`u`, `v` or `a`) at equation `i` of the full model.
    fn field_value(&self, field: &[f64], i: usize) -> f64 {
        match &self.modal {
            None => field[i],
            Some(mb) => mb.rows[i * mb.n..(i + 1) * mb.n]
                .iter()
                .zip(field)
                .map(|(p, q)| p * q)
                .sum(),
        }
    }

    /// Add a load `v` at equation `i` of the full model to a load vector (projected when modal and
    /// `full` is false).
    fn add_entry(&self, f: &mut [f64], i: usize, v: f64, full: bool) {
        match (&self.modal, full) {
            (Some(mb), false) => {
                for (fj, p) in f.iter_mut().zip(&mb.rows[i * mb.n..(i + 1) * mb.n]) {
                    *fj += p * v;
                }
            }
            _ => f[i] += v,
        }
    }

    /// The beam line a rail's load and motion use at `x`, and the map from the line's `[ux, uy, uz,
    /// rx]` at `x` to the rail reference point: `(line, e, y, z)` with the rail motion `uy − z·rx`,
    /// `uz + y·rx`, `rx` and, for a load `[Fx, Fy, Fz, Mx]`, the line load `[Fx, Fy, Fz, Mx + y·Fz − z·Fy]`.
    fn rail_line_at(&self, side: Side, x: f64) -> Option<(&BeamLine, f64, f64)> {
        match (&self.rails[side.index()], &self.def.track) {
            (Some(line), Some(t)) => line.locate(x).map(|_| (line, 0.0, t.rail.head_above_axis)),
            _ => {
                let d = &self.def.deck;
                self.deck_line_at(x).map(|l| (l, side.sign() * d.rail_half_distance, d.rail_height))
            }
        }
    }

    /// Equations and weights of a load `[Fx, Fy, Fz, Mx]` on the rail `side` at `x` (its share of the
    /// load vector; empty off the rails).
    fn rail_load_weights(&self, side: Side, x: f64, comp: [f64; 4]) -> Vec<(usize, f64)> {
        let mut lw = Vec::new();
        if let Some((line, y, z)) = self.rail_line_at(side, x) {
            let comp = [comp[0], comp[1], comp[2], comp[3] + y * comp[2] - z * comp[1]];
            for (i, c) in self.line_weights(line, x) {
                let v: f64 = (0..4).map(|k| c[k] * comp[k]).sum();
                if v != 0.0 {
                    lw.push((i, v));
                }
            }
        }
        lw
    }

    /// Equations and weights of the rail motion `[uy, uz, rx]` of the rail `side` read at `x` (empty
    /// off the rails).
    fn rail_read_weights(&self, side: Side, x: f64) -> Vec<(usize, [f64; 3])> {
        match self.rail_line_at(side, x) {
            Some((line, y, z)) => self.line_weights(line, x).into_iter().map(|(i, c)| (i, [c[1] - z * c[3], c[2] + y * c[3], c[3]])).collect(),
            None => Vec::new(),
        }
    }

    /// Equations and shape-function weights of `[ux, uy, uz, rx]` of a beam line at `x`.
    fn line_weights(&self, line: &BeamLine, x: f64) -> Vec<(usize, [f64; 4])> {
        let mut out: Vec<(usize, [f64; 4])> = Vec::with_capacity(12);
        let Some((e, xi)) = line.locate(x) else {
            return out;
        };
        let w = beam::point_weights(xi, line.xs[e + 1] - line.xs[e]);
        for b in 0..12 {
            if let Some(i) = self.asm.eq[6 * line.nodes[e + b / 6] + b % 6] {
                let c = [w[0][b], w[1][b], w[2][b], w[3][b]];
                if c.iter().any(|&v| v != 0.0) {
                    out.push((i, c));
                }
            }
        }
        out
    }

    /// Interpolate `[ux, uy, uz, rx]` of a field on a beam line at `x`.
    fn line_values(&self, line: &BeamLine, field: &[f64], x: f64) -> Option<[f64; 4]> {
        let (e, xi) = line.locate(x)?;
        let le = line.xs[e + 1] - line.xs[e];
        let w = beam::point_weights(xi, le);
        let mut out = [0.0; 4];
        for (c, wc) in w.iter().enumerate() {
            for (b, &wb) in wc.iter().enumerate() {
                let node = line.nodes[e + b / 6];
                if let Some(i) = self.asm.eq[6 * node + b % 6] {
                    if wb != 0.0 {
                        out[c] += wb * self.field_value(field, i);
                    }
                }
            }
        }
        Some(out)
    }

    /// Add `comp = [Fx, Fy, Fz, Mx]` at `x` on a beam line to `f` by the shape functions.
    fn add_point_load(
        &self,
        line: &BeamLine,
        x: f64,
        comp: [f64; 4],
        f: &mut [f64],
        full: bool,
    ) -> bool {
        let Some((e, xi)) = line.locate(x) else {
            return false;
        };
        let le = line.xs[e + 1] - line.xs[e];
        let w = beam::point_weights(xi, le);
        for (c, wc) in w.iter().enumerate() {
            for (b, &wb) in wc.iter().enumerate() {
                let node = line.nodes[e + b / 6];
                if let Some(i) = self.asm.eq[6 * node + b % 6] {
                    if wb != 0.0 && comp[c] != 0.0 {
                        self.add_entry(f, i, wb * comp[c], full);
                    }
                }
            }
        }
        true
    }

    fn deck_line_at(&self, x: f64) -> Option<&BeamLine> {
        self.deck_lines.iter().find(|l| l.locate(x).is_some())
    }

    /// Smooth crosswind speed at `x`: span values at the span midpoints, blended with a C¹
    /// smoothstep between neighbouring midpoints, constant beyond the first and last.
    fn wind_at(&self, wind: &[f64], x: f64) -> f64 {
        let mids = &self.span_mids;
        if x <= mids[0] {
            return wind[0];
        }
        for j in 0..mids.len() - 1 {
            if x <= mids[j + 1] {
                let t = (x - mids[j]) / (mids[j + 1] - mids[j]);
                let s = t * t * (3.0 - 2.0 * t);
                return wind[j] + (wind[j + 1] - wind[j]) * s;
            }
        }
        wind[wind.len() - 1]
    }

    /// The load vector of the inputs: of the full model when `full`, else of the stepped system
    /// (projected when modal).
    fn load_vector_of(
        &self,
        loads: &[WheelsetLoad],
        ground: GroundAcceleration,
        wind: &[f64],
        f: &mut [f64],
        full: bool,
    ) {
        let mr = match (&self.modal, full) {
            (Some(mb), false) => [&mb.mr[0], &mb.mr[1]],
            _ => [&self.asm.mr[1], &self.asm.mr[2]],
        };
        for i in 0..f.len() {
            f[i] = -mr[0][i] * ground.ay - mr[1][i] * ground.az;
        }
        let d = &self.def.deck;
        for load in loads {
            for side in Side::BOTH {
                let r = load.rails[side.index()];
                match (&self.rails[side.index()], &self.def.track) {
                    (Some(line), Some(t)) => {
                        let e = t.rail.head_above_axis;
                        self.add_point_load(
                            line,
                            load.x,
                            [r.fx, r.fy, r.fz, r.mx - e * r.fy],
                            f,
                            full,
                        );
                    }
                    _ => {
                        if let Some(line) = self.deck_line_at(load.x) {
                            let y = side.sign() * d.rail_half_distance;
                            let z = d.rail_height;
                            self.add_point_load(
                                line,
                                load.x,
                                [r.fx, r.fy, r.fz, r.mx + y * r.fz - z * r.fy],
                                f,
                                full,
                            );
                        }
                    }
                }
            }
        }
        if let Some(w) = &d.wind {
            if wind.iter().any(|&u| u != 0.0) {
                // 3-point Gauss quadrature of the distributed loads against the shape functions
                let gp = [
                    (0.5 - 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
                    (0.5, 8.0 / 18.0),
                    (0.5 + 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
                ];
                for &(li, e, depth) in &self.wind_elems {
                    let line = &self.deck_lines[li];
                    let le = line.xs[e + 1] - line.xs[e];
                    for &(xi, wgt) in &gp {
                        let x = line.xs[e] + xi * le;
                        let u = self.wind_at(wind, x);
                        let q = 0.5 * w.air_density * u * u.abs();
                        let comp = [
                            0.0,
                            q * w.drag * depth,
                            0.5 * w.air_density * u * u * w.lift * w.width,
                            q * w.moment * w.width * w.width,
                        ];
                        let wts = beam::point_weights(xi, le);
                        for (c, wc) in wts.iter().enumerate() {
                            for (b, &wb) in wc.iter().enumerate() {
                                let node = line.nodes[e + b / 6];
                                if let Some(i) = self.asm.eq[6 * node + b % 6] {
                                    self.add_entry(f, i, wb * comp[c] * wgt * le, full);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

}

impl LoadMap for FeLayout {
    fn load_vector(&self, loads: &[WheelsetLoad], ground: GroundAcceleration, wind: &[f64], f: &mut [f64]) {
        self.load_vector_of(loads, ground, wind, f, false)
    }

    fn equation_label(&self, i: usize) -> String {
        self.asm.label(i)
    }
}

impl StructuralModel for FeBridge {
    fn n_wheelsets(&self) -> usize {
        self.core.n_wheelsets
    }

    fn set_current_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) {
        self.core.set_current_inputs(&self.layout, loads, ground)
    }

    fn set_static_inputs(&mut self, loads: &[WheelsetLoad], ground: GroundAcceleration) -> Result<(), StructureError> {
        self.core.set_static_inputs(&self.layout, loads, ground)
    }

    /// Normal to the deck, positive blowing towards +y; missing spans read 0.
    fn set_current_wind(&mut self, u: &[f64]) {
        self.core.set_current_wind(u)
    }

    /// `span[j].wind.u` at `t + h`; the step interpolates linearly from the values held for `t`.
    fn set_wind(&mut self, u: &[f64]) {
        self.core.set_wind(u)
    }

    fn step(&mut self, h: f64, loads_end: &[WheelsetLoad], ground_end: GroundAcceleration) -> Result<(), StructureError> {
        self.core.step(&self.layout, h, loads_end, ground_end)?;
        self.track_max_deck_az();
        Ok(())
    }

    /// Rail motion at wheelset `k` (0-based) at its current `x`; zeros where no rail is modelled.
    fn rail_motion(&self, k: usize, side: Side) -> RailMotion {
        let Some(load) = self.core.loads.get(k) else {
            return RailMotion::default();
        };
        let x = load.x;
        let d = &self.layout.def.deck;
        match (&self.layout.rails[side.index()], &self.layout.def.track) {
            (Some(line), Some(t)) => {
                let (Some(u), Some(v)) = (
                    self.layout.line_values(line, &self.core.u, x),
                    self.layout.line_values(line, &self.core.v, x),
                ) else {
                    return RailMotion::default();
                };
                let e = t.rail.head_above_axis;
                RailMotion {
                    uy: u[1] - e * u[3],
                    uz: u[2],
                    rx: u[3],
                    vy: v[1] - e * v[3],
                    vz: v[2],
                    wx: v[3],
                }
            }
            _ => {
                let Some(line) = self.layout.deck_line_at(x) else {
                    return RailMotion::default();
                };
                let (Some(u), Some(v)) = (
                    self.layout.line_values(line, &self.core.u, x),
                    self.layout.line_values(line, &self.core.v, x),
                ) else {
                    return RailMotion::default();
                };
                rigid_rail_motion(u, v, side.sign() * d.rail_half_distance, d.rail_height)
            }
        }
    }

    /// Deck response at the midpoint of span `j` (0-based) on the deck axis, relative to the ground.
    fn span_midspan(&self, j: usize) -> MidspanResponse {
        if j >= self.span_count() {
            return MidspanResponse::default();
        }
        let x = 0.5 * (self.layout.span_starts[j] + self.layout.span_starts[j + 1]);
        let line = if self.layout.def.deck.continuous {
            &self.layout.deck_lines[0]
        } else {
            &self.layout.deck_lines[j]
        };
        let u = self.layout.line_values(line, &self.core.u, x).unwrap_or_default();
        let a = self.layout.line_values(line, &self.core.a, x).unwrap_or_default();
        MidspanResponse {
            uy: u[1],
            uz: u[2],
            ay: a[1],
            az: a[2],
        }
    }

    fn carries(&self, x: f64) -> bool {
        // The track runs onto the embankments for its approach length beyond each abutment.
        let def = &self.layout.def;
        let approach = def.track.as_ref().map_or(0.0, |t| t.approach_length);
        (-approach..=def.deck.spans.iter().sum::<f64>() + approach).contains(&x)
    }

    fn span_count(&self) -> usize {
        self.layout.def.deck.spans.len()
    }

    /// At most the `modes` of the file.
    fn frequencies(&self, n: usize) -> Result<Vec<f64>, StructureError> {
        Ok(self.modes()?.frequencies_hz().into_iter().take(n).collect())
    }

    /// Over the deck nodes, relative to the ground (compare with the EN 1990 Annex A2 limit of
    /// 3.5 m/s² for ballasted track).
    fn max_deck_acceleration(&self) -> Option<f64> {
        self.core.max_deck_az
    }

    fn held_positions(&self) -> Vec<f64> {
        self.core.loads.iter().map(|l| l.x).collect()
    }

    fn influence_columns_solved(&self) -> (u64, u64, u64) {
        (self.influence.solved + self.influence.prefetched, self.influence.solved_again, self.influence.prefetched)
    }

    /// Time, ground acceleration, the running maximum deck acceleration, the wind held for `t` and
    /// set for `t + h`, the wheelset inputs held for `t`, and `u`, `v`, `a` (modal coordinates when
    /// the bridge steps in modes).
    fn save_state(&self) -> StructureState {
        self.core.save_state()
    }

    fn restore_state(&mut self, state: &StructureState) -> Result<(), StructureError> {
        self.core.restore_state(state)
    }

    fn restore_own_state(&mut self, state: &StructureState) -> Result<(), StructureError> {
        self.core.restore_own_state(state)
    }

    /// Full-order single-step bridges, for wheel forces alone, from the solved columns of their
    /// factorised effective matrix (kept between calls as for [`StructuralModel::end_step_response`]);
    /// otherwise by a step from rest.
    fn step_sensitivity(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad], ground: GroundAcceleration) -> Result<StepSensitivity, StructureError> {
        if self.layout.modal.is_some() || self.options.substeps != 1 || ground != GroundAcceleration::default() {
            return step_sensitivity_from_rest(self, h, start_positions, seed, ground);
        }
        if seed.len() != self.core.n_wheelsets {
            return Err(StructureError::WheelsetCount { expected: self.core.n_wheelsets, got: seed.len() });
        }
        check_inputs(seed, ground, &[])?;
        let mut cache = std::mem::take(&mut self.influence);
        let result = self.sensitivity_from_columns(h, start_positions, seed, &mut cache);
        self.influence = cache;
        result
    }

    /// Full-order single-step bridges: from the solved columns of the factorised effective matrix, as
    /// [`StructuralModel::step_sensitivity`] (the midspan left out); `None` for modal or sub-stepped ones.
    fn end_force_rail_response(&mut self, h: f64, start_positions: &[f64], seed: &[WheelsetLoad]) -> Result<Option<Vec<f64>>, StructureError> {
        if self.layout.modal.is_some() || self.options.substeps != 1 {
            return Ok(None);
        }
        if seed.len() != self.core.n_wheelsets {
            return Err(StructureError::WheelsetCount { expected: self.core.n_wheelsets, got: seed.len() });
        }
        check_inputs(seed, GroundAcceleration::default(), &[])?;
        let mut cache = std::mem::take(&mut self.influence);
        let result = self.rails_from_condensed(h, start_positions, seed, &mut cache);
        self.influence = cache;
        Ok(Some(result?))
    }

    /// Full-order single-step bridges: by one solve of the change of forces with their factorised
    /// effective matrix; `false` for modal or sub-stepped ones.
    fn step_by_force_change(&mut self, h: f64, made: &StructureState, loads_end: &[WheelsetLoad], seed: &[WheelsetLoad]) -> Result<bool, StructureError> {
        if self.layout.modal.is_some() || self.options.substeps != 1 {
            return Ok(false);
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(StructureError::InvalidStep { h });
        }
        for l in [loads_end, seed] {
            if l.len() != self.core.n_wheelsets {
                return Err(StructureError::WheelsetCount { expected: self.core.n_wheelsets, got: l.len() });
            }
        }
        check_inputs(loads_end, made.ground, &made.wind)?;
        check_inputs(seed, GroundAcceleration::default(), &[])?;
        self.step_from_force_change(h, made, loads_end, seed)
    }

    /// Full-order single-step bridges give the columns from their factorised effective matrix
    /// ([`FeBridge::end_load_influence`]); modal or sub-stepped ones probe whole steps.
    fn end_step_response(&mut self, h: f64, g: GroundAcceleration, positions: &[f64], components: &[LoadComponent]) -> Result<EndStepResponse, StructureError> {
        // The free step's end state is kept where the step with forces can be made from it (one
        // solve of the forces instead of a second whole step).
        let by_force_change = self.layout.modal.is_none() && self.options.substeps == 1;
        let (free, free_end) = free_end_step(self, h, g, positions, by_force_change)?;
        let comps: Vec<(f64, Side, usize)> = components.iter().map(|&(k, side, q)| (positions[k], side, q)).collect();
        let mut cache = std::mem::take(&mut self.influence);
        let fast = self.end_load_influence(h, positions, &comps, &mut cache);
        self.influence = cache;
        let columns = match fast? {
            Some(columns) => columns,
            None => probe_columns(self, h, g, positions, components, &free)?,
        };
        Ok(EndStepResponse { free, columns, free_end })
    }
}
