//! Bridge definition files (TOML): the data a [`super::FeBridge`] is built from.
//!
//! A file describes the deck (spans, sections, optional variable-section stations, wind coefficients),
//! the supports (bearings or a monolithic connection, piers), and the track on the deck. Every key is
//! documented on its field below with its SI unit; `resources/bridges/*.toml` are commented examples.
//! Unknown keys, missing keys, non-positive properties and references to undefined support lines or
//! bearing types are errors naming the file, the key and the problem.

use crate::datafile::{self, dotted, FieldError, Fields};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A bridge file that could not be read or is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {key}: {problem}")]
pub struct BridgeFileError {
    /// The file (path or resource name).
    pub file: String,
    /// The key, as a dotted path (`deck.section.E`, `pier[2].support`), or `(file)` / `(syntax)`.
    pub key: String,
    /// What is wrong, with the value found.
    pub problem: String,
}

/// The whole bridge.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeDefinition {
    /// Short name.
    pub name: String,
    /// Free text: what the model represents and where its data come from.
    #[serde(default)]
    pub description: String,
    /// The deck.
    pub deck: Deck,
    /// Bearing types by name, referenced by the supports.
    #[serde(default)]
    pub bearings: BTreeMap<String, Bearing>,
    /// The support lines, in order along x: one more than the number of spans.
    pub supports: Vec<SupportLine>,
    /// The track on the deck; absent means rails rigidly attached to the deck at ±`rail_half_distance`.
    pub track: Option<Track>,
    /// Rayleigh damping of the whole structure.
    pub damping: Damping,
    /// Number of modes computed at initialization (reported as `mode[i].f`).
    #[serde(default = "default_modes")]
    pub modes: usize,
}

fn default_modes() -> usize {
    10
}

/// The deck girder.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Deck {
    /// Span lengths between support lines, m.
    pub spans: Vec<f64>,
    /// `true`: one girder continuous over the supports; `false`: each span a separate simply
    /// supported girder on its own bearings (joints at the supports).
    pub continuous: bool,
    /// Target length of the deck's beam elements, m (the track's sleepers, when present, set it).
    pub element_length: f64,
    /// Girder depth where no stations are given, m (for the wind's reference height).
    pub depth: f64,
    /// Height of the top of rail above the deck beam axis (centroid), m.
    pub rail_height: f64,
    /// Height of the deck beam axis above the bearings (the pier top), m.
    pub axis_above_bearing: f64,
    /// Lateral distance of each rail's centre line from the track centre line, m.
    #[serde(default = "default_rail_half")]
    pub rail_half_distance: f64,
    /// Section and material of the girder (uniform, or the default for stations).
    pub section: Section,
    /// Optional stations of a variable section: the geometric properties are interpolated linearly
    /// in x between stations (constant beyond the first and last).
    #[serde(default)]
    pub station: Vec<Station>,
    /// Non-structural mass on the deck (edge beams, safeguards, cables; a second track), kg/m.
    #[serde(default)]
    pub added_mass: f64,
    /// Torsional mass inertia of that added mass about the deck axis, kg·m²/m.
    #[serde(default)]
    pub added_inertia: f64,
    /// Crosswind on the deck.
    pub wind: Option<DeckWind>,
}

fn default_rail_half() -> f64 {
    0.7535
}

/// Section properties and material of a beam.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Section {
    /// Young's modulus, Pa.
    pub E: f64,
    /// Shear modulus, Pa.
    pub G: f64,
    /// Area, m².
    pub A: f64,
    /// Second moment about the horizontal (lateral) axis — vertical bending, m⁴.
    pub Iy: f64,
    /// Second moment about the vertical axis — lateral bending, m⁴.
    pub Iz: f64,
    /// Torsion constant, m⁴.
    pub J: f64,
    /// Density of the material, kg/m³.
    pub density: f64,
    /// Shear area factors `[κy, κz]` (A_s = κ·A) for Timoshenko shear deformation; absent means
    /// Euler–Bernoulli.
    pub shear_factors: Option<[f64; 2]>,
}

/// A station of a variable deck section.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Station {
    /// Position along the deck, m.
    pub x: f64,
    /// Girder depth there, m (documentation of the profile; the wind uses it).
    pub depth: f64,
    /// Area, m².
    pub A: f64,
    /// Vertical-bending second moment, m⁴.
    pub Iy: f64,
    /// Lateral-bending second moment, m⁴.
    pub Iz: f64,
    /// Torsion constant, m⁴.
    pub J: f64,
}

/// Aerodynamic coefficients of the deck section: forces per unit length `½ρU²·C·ref`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeckWind {
    /// Air density, kg/m³.
    pub air_density: f64,
    /// Drag coefficient (lateral force, positive along the wind), referred to `depth`.
    pub drag: f64,
    /// Lift coefficient (vertical force, positive up), referred to `width`.
    pub lift: f64,
    /// Moment coefficient (about x, positive by the right-hand rule), referred to `width²`.
    pub moment: f64,
    /// Exposed height above the girder (parapets, barriers, ballast and track), m: the drag's
    /// reference height is the girder depth at x plus this.
    pub exposed_height: f64,
    /// Reference width, m.
    pub width: f64,
}

/// A bearing group (all bearings of one deck end on one support), as a 6-DOF spring–damper
/// between the deck axis and the pier top (or the ground), in global axes.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bearing {
    /// Stiffness in x, y, z (N/m) and about x, y, z (N·m/rad). `inf` holds that direction rigidly;
    /// it is allowed for bearings on an abutment with `deck.axis_above_bearing = 0` only.
    pub stiffness: [f64; 6],
    /// Viscous damping in the same directions (N·s/m, N·m·s/rad).
    #[serde(default)]
    pub damping: [f64; 6],
}

/// A support line at the end of a span.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportLine {
    /// Bearing type (a key of `bearings`) under the deck end(s) here, or `"monolithic"` for a deck
    /// rigidly connected to its pier.
    pub bearing: String,
    /// The pier under this line; absent means an abutment (the bearings sit on the ground).
    pub pier: Option<Pier>,
    /// Lumped mass at the pier top (pier cap / crosshead), kg.
    #[serde(default)]
    pub cap_mass: f64,
}

/// A pier: a vertical beam fixed at its base (the ground).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pier {
    /// Height from the base to the bearing level, m.
    pub height: f64,
    /// Number of beam elements.
    pub elements: usize,
    /// Section: `Iy` is bending in the x–z plane (longitudinal), `Iz` in the y–z plane (lateral).
    pub section: Section,
    /// Factor on E·I for the effective (cracked) stiffness, in (0, 1].
    pub cracked_factor: f64,
}

/// Ballasted track on the deck.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    /// Rail section (UIC60 in the shipped files).
    pub rail: RailSection,
    /// Sleeper spacing, m.
    pub sleeper_spacing: f64,
    /// Sleeper mass, kg.
    pub sleeper_mass: f64,
    /// Sleeper rotary inertia about x, y, z, kg·m².
    pub sleeper_inertia: [f64; 3],
    /// Rail pad and fastening, per rail seat: stiffness (N/m, N·m/rad) and damping, global axes.
    pub pad: Bearing,
    /// Ballast under one sleeper: its translational stiffness and damping act between the sleeper
    /// and the ballast mass; its rotational ones (the bed resisting the sleeper's roll, pitch and yaw)
    /// between the sleeper and the deck, as the ballast mass carries no rotation.
    pub ballast: Bearing,
    /// Ballast mass under one sleeper, kg.
    pub ballast_mass: f64,
    /// Ballast mass to deck (or ground): stiffness and damping of the sub-layer (translations only;
    /// the ballast mass's rotations are held).
    pub subballast: Bearing,
    /// Height of the sleeper centre above the deck axis, m (between rail and deck).
    pub sleeper_height: f64,
    /// Length of track on rigid ground beyond each abutment, m.
    pub approach_length: f64,
}

/// Section of a rail beam.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct RailSection {
    /// Young's modulus, Pa.
    pub E: f64,
    /// Shear modulus, Pa.
    pub G: f64,
    /// Area, m².
    pub A: f64,
    /// Vertical-bending second moment, m⁴.
    pub Iy: f64,
    /// Lateral-bending second moment, m⁴.
    pub Iz: f64,
    /// Torsion constant, m⁴.
    pub J: f64,
    /// Mass per length, kg/m.
    pub mass: f64,
    /// Height of the top of the rail head above the rail's centroid, m.
    pub head_above_axis: f64,
}

/// Rayleigh damping fitted at two frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    /// Damping ratio at both target frequencies, 1.
    pub zeta: f64,
    /// The two target frequencies, Hz; absent means the first two modes of the model.
    pub frequencies: Option<[f64; 2]>,
}

impl BridgeDefinition {
    /// Parse and validate a file's text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, BridgeFileError> {
        let def: BridgeDefinition = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_string();
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            BridgeFileError {
                file: file.to_string(),
                key: match line {
                    Some(l) => format!("(line {l})"),
                    None => "(syntax)".into(),
                },
                problem: msg,
            }
        })?;
        def.validate(file)?;
        Ok(def)
    }

    /// Read and validate a file.
    pub fn from_path(path: &Path) -> Result<Self, BridgeFileError> {
        let file = path.display().to_string();
        let text = datafile::read_text(path).map_err(|e| BridgeFileError {
            file: file.clone(),
            key: "(file)".into(),
            problem: e.to_string(),
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// Resolve `bridge.file` by the one rule of [`datafile::resolve`]: a name (`alverca`, with or
    /// without `.toml`) only in `<resources>/bridges/`, a path as given.
    pub fn resolve(name_or_path: &str, resources: Option<&Path>) -> Result<PathBuf, BridgeFileError> {
        datafile::resolve(name_or_path, &datafile::BRIDGES, resources, None).map_err(|e| BridgeFileError {
            file: name_or_path.to_string(),
            key: "bridge.file".into(),
            problem: e.to_string(),
        })
    }

    /// Upper bound of the number of degrees of freedom of the FE model this file describes (six per
    /// node: deck nodes per span, pier nodes, and per sleeper a deck, sleeper, ballast and two rail
    /// nodes), computed in floating point so that no field can make it overflow.
    pub fn dof_estimate(&self) -> f64 {
        let d = &self.deck;
        let mut nodes = 0.0;
        let mut sleepers = 0.0;
        for &l in &d.spans {
            let inner = match &self.track {
                Some(t) => (l / t.sleeper_spacing).round().max(1.0),
                None => (l / d.element_length).round().max(2.0),
            };
            nodes += inner + 2.0;
            if self.track.is_some() {
                sleepers += inner;
            }
        }
        for s in &self.supports {
            if let Some(p) = &s.pier {
                nodes += p.elements as f64 + 1.0;
            }
        }
        if let Some(t) = &self.track {
            sleepers += 2.0 * (t.approach_length / t.sleeper_spacing).round();
            // rails (two per sleeper, plus their ends), sleeper and ballast masses
            nodes += 4.0 * sleepers + 4.0;
        }
        6.0 * nodes
    }

    fn validate(&self, file: &str) -> Result<(), BridgeFileError> {
        let f = Fields::new(file);
        check_deck(&f, &self.deck)?;
        for (name, b) in &self.bearings {
            check_bearing(&f, &format!("bearings.{name}"), b)?;
        }
        self.check_supports(&f)?;
        if let Some(t) = &self.track {
            check_track(&f, t, self.deck.rail_height)?;
        }
        let zeta = self.damping.zeta;
        if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
            return Err(f.error("damping.zeta", "a ratio in [0, 1)", zeta).into());
        }
        if let Some([f1, f2]) = self.damping.frequencies {
            if !(f1 > 0.0 && f2 > f1 && f2.is_finite()) {
                return Err(f.error("damping.frequencies", "0 < f1 < f2, finite (Hz)", format!("[{f1}, {f2}]")).into());
            }
        }
        f.count("modes", self.modes, 1, MAX_MODES, "the modes are computed on the full model")?;
        // Sizes derived from lengths: checked before the model (and its matrices) is allocated.
        let key = if self.track.is_some() { "track.sleeper_spacing" } else { "deck.element_length" };
        f.derived_size(
            key,
            self.dof_estimate(),
            MAX_DOF,
            "a model with a number of degrees of freedom (6 per node; nodes from the spans, sleepers, approach and piers)",
            "more than eight times the largest shipped bridge, volga with 29 490",
        )?;
        Ok(())
    }

    fn check_supports(&self, f: &Fields) -> Result<(), BridgeFileError> {
        let d = &self.deck;
        if self.supports.len() != d.spans.len() + 1 {
            return Err(f
                .error(
                    "supports",
                    format!("{} support lines (one more than the {} spans)", d.spans.len() + 1, d.spans.len()),
                    self.supports.len(),
                )
                .into());
        }
        for (i, s) in self.supports.iter().enumerate() {
            let k = format!("supports[{i}]");
            if s.bearing == "monolithic" {
                if s.pier.is_none() {
                    return Err(f.error(format!("{k}.bearing"), "a pier under the line for \"monolithic\"", "none").into());
                }
                if !d.continuous && i != 0 && i != d.spans.len() {
                    return Err(f.error(format!("{k}.bearing"), "a continuous deck (deck.continuous = true) for \"monolithic\"", "deck.continuous = false").into());
                }
            } else {
                let mut known: Vec<&str> = self.bearings.keys().map(String::as_str).collect();
                known.push("monolithic");
                f.known(&format!("{k}.bearing"), &s.bearing, &known).map(|_| ())?;
            }
            f.non_negative(&format!("{k}.cap_mass"), s.cap_mass)?;
            if let Some(b) = self.bearings.get(&s.bearing) {
                if b.stiffness.contains(&f64::INFINITY) && (s.pier.is_some() || d.axis_above_bearing != 0.0) {
                    return Err(f
                        .error(
                            format!("bearings.{}.stiffness", s.bearing),
                            "inf (rigid) only on an abutment with deck.axis_above_bearing = 0",
                            format!("inf used by {k}{}", if s.pier.is_some() { " on a pier" } else { " with an offset" }),
                        )
                        .into());
                }
            }
            if let Some(p) = &s.pier {
                f.positive(&format!("{k}.pier.height"), p.height)?;
                f.count(&format!("{k}.pier.elements"), p.elements, 1, MAX_PIER_ELEMENTS, "elements 10 cm long on a 100 m pier")?;
                check_section(f, &format!("{k}.pier.section"), &p.section)?;
                if !(p.cracked_factor > 0.0 && p.cracked_factor <= 1.0) {
                    return Err(f.error(format!("{k}.pier.cracked_factor"), "a factor in (0, 1]", p.cracked_factor).into());
                }
            }
        }
        Ok(())
    }
}

/// Most degrees of freedom of a bridge model: 250 000, more than eight times the largest shipped
/// bridge (volga: 4 915 nodes, 29 490 DOF at 6 per node, 26 508 free). The model's matrices and the
/// modes computed at initialization grow with it; a wrong `element_length` or `sleeper_spacing`
/// (1e-7 m) would otherwise allocate without bound.
pub const MAX_DOF: usize = 250_000;
/// Most modes computed at initialization: 100 (the shipped files ask for 10 to 12).
pub const MAX_MODES: usize = 100;
/// Most beam elements of one pier: 1000 (the shipped piers have 5 to 8).
pub const MAX_PIER_ELEMENTS: usize = 1000;

impl From<FieldError> for BridgeFileError {
    fn from(e: FieldError) -> Self {
        let problem = e.problem();
        BridgeFileError { file: e.file, key: e.key, problem }
    }
}

fn check_section(f: &Fields, key: &str, s: &Section) -> Result<(), FieldError> {
    for (k, v) in [("E", s.E), ("G", s.G), ("A", s.A), ("Iy", s.Iy), ("Iz", s.Iz), ("J", s.J)] {
        f.positive(&dotted(key, k), v)?;
    }
    f.non_negative(&dotted(key, "density"), s.density)?;
    if let Some(sf) = s.shear_factors {
        for (i, v) in sf.iter().enumerate() {
            f.positive(&format!("{key}.shear_factors[{i}]"), *v)?;
        }
    }
    Ok(())
}

fn check_bearing(f: &Fields, key: &str, b: &Bearing) -> Result<(), FieldError> {
    for (i, v) in b.stiffness.iter().enumerate() {
        if *v != f64::INFINITY {
            f.non_negative(&format!("{key}.stiffness[{i}]"), *v)?;
        }
    }
    for (i, v) in b.damping.iter().enumerate() {
        f.non_negative(&format!("{key}.damping[{i}]"), *v)?;
    }
    Ok(())
}

fn check_deck(f: &Fields, d: &Deck) -> Result<(), BridgeFileError> {
    f.non_empty("deck.spans", &d.spans, "span")?;
    for (i, &l) in d.spans.iter().enumerate() {
        f.positive(&format!("deck.spans[{i}]"), l)?;
    }
    f.positive("deck.element_length", d.element_length)?;
    f.positive("deck.depth", d.depth)?;
    for (k, v) in [
        ("rail_height", d.rail_height),
        ("axis_above_bearing", d.axis_above_bearing),
        ("rail_half_distance", d.rail_half_distance),
        ("added_mass", d.added_mass),
        ("added_inertia", d.added_inertia),
    ] {
        f.non_negative(&dotted("deck", k), v)?;
    }
    check_section(f, "deck.section", &d.section)?;
    let total: f64 = d.spans.iter().sum();
    f.finite("deck.spans (sum)", total)?;
    let mut last_x = f64::NEG_INFINITY;
    for (i, s) in d.station.iter().enumerate() {
        let k = format!("deck.station[{i}]");
        for (name, v) in [("depth", s.depth), ("A", s.A), ("Iy", s.Iy), ("Iz", s.Iz), ("J", s.J)] {
            f.positive(&dotted(&k, name), v)?;
        }
        if !(s.x > last_x && s.x >= 0.0 && s.x <= total) {
            return Err(f.error(format!("{k}.x"), format!("increasing positions within [0, {total}] m"), s.x).into());
        }
        last_x = s.x;
    }
    if let Some(w) = &d.wind {
        f.non_negative("deck.wind.air_density", w.air_density)?;
        f.non_negative("deck.wind.exposed_height", w.exposed_height)?;
        f.positive("deck.wind.width", w.width)?;
        for (k, v) in [("drag", w.drag), ("lift", w.lift), ("moment", w.moment)] {
            f.finite(&dotted("deck.wind", k), v)?;
        }
    }
    Ok(())
}

fn check_track(f: &Fields, t: &Track, rail_height: f64) -> Result<(), FieldError> {
    let r = &t.rail;
    for (k, v) in [("E", r.E), ("G", r.G), ("A", r.A), ("Iy", r.Iy), ("Iz", r.Iz), ("J", r.J), ("mass", r.mass)] {
        f.positive(&dotted("track.rail", k), v)?;
    }
    f.non_negative("track.rail.head_above_axis", r.head_above_axis)?;
    f.positive("track.sleeper_spacing", t.sleeper_spacing)?;
    f.positive("track.sleeper_mass", t.sleeper_mass)?;
    // A sleeper's radius of gyration between 1 mm and 10 m: a rotary inertia far below that (1e-300)
    // makes the track's mass matrix numerically singular and the run garbage.
    for (i, v) in t.sleeper_inertia.iter().enumerate() {
        f.within(&format!("track.sleeper_inertia[{i}]"), *v, 1e-6 * t.sleeper_mass, 100.0 * t.sleeper_mass, "kg·m² (sleeper_mass × (1 mm … 10 m)²)")?;
    }
    check_bearing(f, "track.pad", &t.pad)?;
    check_bearing(f, "track.ballast", &t.ballast)?;
    check_bearing(f, "track.subballast", &t.subballast)?;
    f.positive("track.ballast_mass", t.ballast_mass)?;
    f.non_negative("track.sleeper_height", t.sleeper_height)?;
    f.non_negative("track.approach_length", t.approach_length)?;
    if t.sleeper_height > rail_height {
        return Err(f.error("track.sleeper_height", format!("at most deck.rail_height = {rail_height} m"), t.sleeper_height));
    }
    Ok(())
}

#[cfg(test)]
impl BridgeDefinition {
    /// The shipped resources folder of the source tree, for this crate's unit tests only.
    pub(crate) fn source_resources() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources")
    }
}
