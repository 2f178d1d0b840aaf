//! Scenario files: one coupled analysis described as data (TOML), and its preparation into a run of
//! the master (start values, generated input signals, stop time).
//!
//! Every field is documented on its struct; units are SI except where the name says otherwise
//! (`speed_kmh`). Unknown keys are errors that name the file and the key.

use crate::datafile::accelerogram::{is_at2, read_accelerogram, AccelerationUnit, RecordedAccelerogram};
use crate::loads::seismic::{arias_time, generate, pga_scale_factor, spectrum_scale_factor, AccelerogramSpec, ElasticSpectrum};
use crate::loads::wind::ChineseHat;
use crate::vehicle::TrainDefinition;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Errors of a scenario file.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax or an unknown or mistyped key (the message of the TOML reader names line and key).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What is wrong, where.
        message: String,
    },
    /// A value out of range.
    #[error("{file}: {key}: expected {expected} but got {value}")]
    Value {
        /// The file.
        file: String,
        /// The key (`section.field`).
        key: &'static str,
        /// The valid range.
        expected: &'static str,
        /// The value.
        value: String,
    },
    /// A file the scenario names is not there.
    #[error("{file}: {key}: no file `{name}` (looked for {looked})")]
    NotFound {
        /// The scenario file.
        file: String,
        /// The key that names the file.
        key: &'static str,
        /// The name given.
        name: String,
        /// The paths tried.
        looked: String,
    },
    /// A recorded accelerogram cannot be read or is malformed (the message names its file and line).
    #[error("{file}: earthquake.record: {message}")]
    Record {
        /// The scenario file.
        file: String,
        /// What is wrong, where.
        message: String,
    },
    /// Writing a generated signal failed.
    #[error("{path}: cannot write the generated signal: {source}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// The train of the scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSection {
    /// The train unit. Default `dist/train.fmu`.
    #[serde(default = "default_train_unit")]
    pub unit: PathBuf,
    /// Train file: a name in `resources/trains` or a path (the unit's `train.file`).
    pub file: String,
    /// Running speed, km/h.
    pub speed_kmh: f64,
    /// Position of the first wheelset at t = 0, m (negative: before the bridge). Default −10 m, or
    /// from `enter_at` or `earthquake.strong_motion_on_bridge` (at most one of the three is given).
    pub x_start: Option<f64>,
    /// Time at which the first wheelset enters the bridge, s (sets `x_start = −v·enter_at`).
    pub enter_at: Option<f64>,
    /// How the run starts: `"run-in"` (default) or `"static"`; see [`Scenario::run_in`].
    #[serde(default)]
    pub start: StartMode,
}

/// How a scenario's run starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartMode {
    /// The train starts in static equilibrium with every wheelset on the rigid track before the
    /// modelled one, where the static state is its running state, and runs in to `x_start` at t = 0
    /// (none when it is there already).
    #[default]
    RunIn,
    /// The train starts at `x_start` in static equilibrium on the flexible track: its running state at
    /// low speed (a few km/h), not at speed.
    Static,
}

/// Clearance between the train's first wheelset and the modelled track where a run-in starts, m.
pub const RUN_IN_CLEARANCE: f64 = 1.0;

/// Track irregularities.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSection {
    /// Peak of each synthesised irregularity, m: 0.0025 regular operation limit, 0.0045 EN 13848-5 alert
    /// limit, 0 perfect track. Default 0.
    #[serde(default)]
    pub irregularity_peak: f64,
    /// Seed of the synthesis. Default 1.
    #[serde(default = "one")]
    pub seed: i64,
}

/// The structure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeSection {
    /// The structure unit. Default `dist/bridge.fmu`.
    #[serde(default = "default_bridge_unit")]
    pub unit: PathBuf,
    /// Bridge file (the unit's `bridge.file`): a name in `resources/bridges` or a path; none for a
    /// unit without that parameter.
    pub file: Option<String>,
    /// Length of the structure along the track, m: sets the default stop time (the train has left).
    /// Default: the sum of `deck.spans` of the bridge file, or the v1 span's `span.L` (21 m unless set).
    pub length: Option<f64>,
}

/// Uniform lateral (or vertical) ground motion: a spectrum-compatible accelerogram generated for the
/// EN 1998-1 target, or a recorded one (`record`) scaled to `ag`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EarthquakeSection {
    /// Intensity, m/s²: the design ground acceleration a_g of the EN 1998-1 target spectrum (a generated
    /// record, or a record scaled with `scale_to_spectrum`), or the PGA a record is scaled to
    /// (`scale_to_pga`).
    pub ag: f64,
    /// EN 1998-1 spectrum type, 1 or 2 (ground A, recommended values). Default 1.
    #[serde(default = "one_u8")]
    pub spectrum_type: u8,
    /// Direction: "y" (lateral, the seed study) or "z". Default "y".
    #[serde(default = "default_direction")]
    pub direction: String,
    /// Seed of a generated record. Default 1. Not with `record`.
    pub seed: Option<u64>,
    /// Duration of a generated record, s. Default 20 s. Not with `record`.
    pub duration: Option<f64>,
    /// Start of the record in the analysis, s. Default 0 (already shaking when the train enters).
    #[serde(default)]
    pub delay: f64,
    /// Place the train so that its first wheelset enters the bridge when the record's strong motion
    /// starts: `delay` + the 2 s build-up of a generated record's envelope, or `delay` + the time at
    /// which a recorded accelerogram reaches 5 % of its Arias intensity. Default false.
    #[serde(default)]
    pub strong_motion_on_bridge: bool,
    /// A recorded accelerogram instead of a generated one: a PEER NGA `.AT2` file (in g) or a two-column
    /// CSV `time, acceleration` (units in `record_units`). A relative path is taken from the scenario
    /// file's folder. Needs `scale_to_pga = true` or `scale_to_spectrum`.
    pub record: Option<String>,
    /// Units of a CSV record: "g" or "m/s2" (required for a CSV; an AT2 file is in g: "g" or nothing).
    pub record_units: Option<String>,
    /// Scale the record so that its peak ground acceleration is `ag`. Default false.
    #[serde(default)]
    pub scale_to_pga: bool,
    /// Scale the record so that the mean of its 5 %-damped spectrum over the periods `from`–`to` (s)
    /// equals the mean of the EN 1998-1 target (`spectrum_type`, `ag`) over the same periods.
    pub scale_to_spectrum: Option<PeriodBand>,
    /// The record read from `record` (filled when the scenario is read; not a key of the file).
    #[serde(skip)]
    pub loaded: Option<Arc<RecordedAccelerogram>>,
}

/// A band of periods, s.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodBand {
    /// Shortest period, s.
    pub from: f64,
    /// Longest period, s.
    pub to: f64,
}

impl EarthquakeSection {
    /// Seed of a generated record (default 1).
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(1)
    }

    /// Duration of a generated record, s (default 20 s).
    pub fn duration(&self) -> f64 {
        self.duration.unwrap_or_else(default_duration)
    }

    /// The EN 1998-1 target spectrum for `ag` and `spectrum_type`.
    pub fn spectrum(&self) -> ElasticSpectrum {
        if self.spectrum_type == 2 {
            ElasticSpectrum::type2_ground_a(self.ag)
        } else {
            ElasticSpectrum::type1_ground_a(self.ag)
        }
    }
}

/// A Chinese-hat crosswind gust on the cars and the spans.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSection {
    /// Mean wind speed, m/s.
    pub mean: f64,
    /// Span lengths of the structure, m (the wind inputs `span[j].wind.u` at their midpoints).
    /// Default: `deck.spans` of the bridge file, or the one span of `bridge.length`.
    pub spans: Option<Vec<f64>>,
    /// Span whose midpoint sees the gust peak (1-based). Default 1.
    #[serde(default = "one_usize")]
    pub peak_span: usize,
    /// Number of cars with a wind input. Default 4 (the unit's).
    #[serde(default = "four")]
    pub cars: usize,
    /// Distance between car centres, m. Default 25 m.
    #[serde(default = "default_car_spacing")]
    pub car_spacing: f64,
    /// Rise (and fall) time of the wind when the train enters (and leaves) the bridge, s: the whole
    /// wind, mean and gust, is multiplied by a ramp from 0 to 1 starting when the first wheelset
    /// enters and from 1 to 0 starting when the last wheelset leaves. Default 1 s (an assumption: the
    /// seed paper gives no time).
    #[serde(default = "one_f64")]
    pub ramp: f64,
    /// Amplitude (peak) factor A of the gust, û = ū·(1 + A·I). Default 2.84 (with the default I, the
    /// seed paper's ratio û/ū = 34/20 = 1.70; not confirmed against EN 14067-6).
    pub amplitude_factor: Option<f64>,
    /// Turbulence intensity I of the gust. Default 0.2465 (back-solved from the seed paper's 1.70).
    pub turbulence_intensity: Option<f64>,
    /// Decay length L_s of the gust along the track, m. Default 150 m (an assumption).
    pub decay_length: Option<f64>,
    /// Decay time τ of the gust, s: a factor exp(−|t − t_p|/τ), t_p the time car 1 passes the peak.
    /// Default none: the gust is frozen in time (the structure of EN 14067-6's model as published
    /// secondary sources describe it); the factor has no published support.
    pub decay_time: Option<f64>,
}

impl WindSection {
    /// The gust with the section's constants (defaults of [`ChineseHat::new`] for those not given),
    /// peaking at `peak_x` at `peak_t`, without ramps.
    pub fn gust(&self, peak_x: f64, peak_t: f64) -> ChineseHat {
        let d = ChineseHat::new(self.mean, peak_x, peak_t);
        ChineseHat {
            amplitude_factor: self.amplitude_factor.unwrap_or(d.amplitude_factor),
            turbulence_intensity: self.turbulence_intensity.unwrap_or(d.turbulence_intensity),
            decay_length: self.decay_length.unwrap_or(d.decay_length),
            decay_time: self.decay_time.unwrap_or(d.decay_time),
            ..d
        }
    }
}

/// The coupling and the output.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Communication step, s. Default 1 ms.
    #[serde(default = "default_step")]
    pub step: f64,
    /// Stop time, s. Default: when the last wheelset has left the structure.
    pub stop: Option<f64>,
    /// Coupling algorithm. Default "iqn-ils".
    #[serde(default = "default_algorithm")]
    pub algorithm: String,
    /// Recording interval, s (0: every step). Default 0.
    #[serde(default)]
    pub output_interval: f64,
    /// Go on, with a warning and a count, when a step's coupling does not meet its tolerance.
    /// Default false: such a step stops the run.
    #[serde(default)]
    pub continue_on_divergence: bool,
}

impl Default for RunSection {
    fn default() -> Self {
        Self { step: default_step(), stop: None, algorithm: default_algorithm(), output_interval: 0.0, continue_on_divergence: false }
    }
}

/// A scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// The train.
    pub train: TrainSection,
    /// Track irregularities.
    #[serde(default = "default_track")]
    pub track: TrackSection,
    /// The structure.
    pub bridge: BridgeSection,
    /// Optional earthquake.
    pub earthquake: Option<EarthquakeSection>,
    /// Optional crosswind.
    pub wind: Option<WindSection>,
    /// Coupling and output.
    #[serde(default)]
    pub run: RunSection,
    /// Further start values, by variable name, set on whichever unit declares them.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Label of the file the scenario came from (for errors); not a key of the file.
    #[serde(skip)]
    pub source: String,
    /// Folder relative paths in the scenario are taken from (the scenario file's); the current folder
    /// when none. Not a key of the file.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

fn default_train_unit() -> PathBuf {
    "dist/train.fmu".into()
}
fn default_bridge_unit() -> PathBuf {
    "dist/bridge.fmu".into()
}
const DEFAULT_X_START: f64 = -10.0;
/// Start of the strong motion in the analysis, s: `delay` plus the build-up of a generated record's
/// envelope before its stationary part ([`AccelerogramSpec::new`]'s `rise`), or plus the time at which a
/// recorded accelerogram reaches 5 % of its Arias intensity.
fn strong_motion_start(e: &EarthquakeSection) -> f64 {
    match &e.loaded {
        Some(r) => e.delay + arias_time(&r.acc, r.dt, STRONG_MOTION_ARIAS_FRACTION),
        None => e.delay + AccelerogramSpec::new(ElasticSpectrum::type1_ground_a(1.0), 1).rise,
    }
}

/// Fraction of the Arias intensity at which a recorded accelerogram's strong motion starts (the start
/// of the 5–95 % significant duration).
pub const STRONG_MOTION_ARIAS_FRACTION: f64 = 0.05;
fn one() -> i64 {
    1
}
fn one_u8() -> u8 {
    1
}
fn one_usize() -> usize {
    1
}
fn one_f64() -> f64 {
    1.0
}
fn four() -> usize {
    4
}
fn default_direction() -> String {
    "y".into()
}
fn default_duration() -> f64 {
    20.0
}
fn default_car_spacing() -> f64 {
    25.0
}
fn default_step() -> f64 {
    0.001
}
fn default_algorithm() -> String {
    "iqn-ils".into()
}
fn default_track() -> TrackSection {
    TrackSection { irregularity_peak: 0.0, seed: 1 }
}

/// A ground-acceleration history: equally spaced samples from the record's start.
#[derive(Debug, Clone)]
struct GroundMotion {
    dt: f64,
    acc: Vec<f64>,
}

/// What a prepared scenario hands the master.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Start values `name = value`.
    pub set: Vec<(String, String)>,
    /// Generated input-signal files.
    pub inputs: Vec<PathBuf>,
    /// Stop time, s.
    pub stop: f64,
    /// Run-in before t = 0, s, in whole steps ([`Scenario::run_in`]).
    pub run_in: f64,
}

impl Scenario {
    /// Parse a scenario; `file` labels the errors; relative paths are taken from the current folder.
    pub fn parse(text: &str, file: &str) -> Result<Self, ScenarioError> {
        Self::parse_in(text, file, None)
    }

    /// Parse a scenario whose relative paths (`earthquake.record`) are taken from `dir` (the current
    /// folder when `None`); `file` labels the errors. A record file is read and checked here.
    pub fn parse_in(text: &str, file: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let mut s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse { file: file.into(), message: e.to_string() })?;
        s.source = file.to_string();
        s.base_dir = dir.map(Path::to_path_buf);
        s.validate(file)?;
        s.load_record()?;
        Ok(s)
    }

    /// Read a scenario file (relative paths in it are taken from its folder).
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: file.clone(), source })?;
        Self::parse_in(&text, &file, Some(path.parent().unwrap_or(Path::new("."))))
    }

    /// Read the recorded accelerogram `earthquake.record` names, if any, into `earthquake.loaded`.
    fn load_record(&mut self) -> Result<(), ScenarioError> {
        let Some(e) = &mut self.earthquake else { return Ok(()) };
        let Some(name) = &e.record else { return Ok(()) };
        let path = match &self.base_dir {
            Some(d) if Path::new(name).is_relative() => d.join(name),
            _ => PathBuf::from(name),
        };
        let unit = e.record_units.as_deref().and_then(AccelerationUnit::parse).unwrap_or(AccelerationUnit::G);
        let rec = read_accelerogram(&path, unit).map_err(|err| ScenarioError::Record { file: self.source.clone(), message: err.to_string() })?;
        e.loaded = Some(Arc::new(rec));
        Ok(())
    }

    /// Check every value (also after a sweep changed some); `file` labels the errors.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let bad = |key, expected, value: String| Err(ScenarioError::Value { file: file.into(), key, expected, value });
        if !(self.train.speed_kmh > 0.0 && self.train.speed_kmh <= 600.0) {
            return bad("train.speed_kmh", "a speed in (0, 600] km/h", self.train.speed_kmh.to_string());
        }
        if let Some(x) = self.train.x_start {
            if !x.is_finite() {
                return bad("train.x_start", "a finite position in m", x.to_string());
            }
        }
        if let Some(t) = self.train.enter_at {
            if !(t >= 0.0 && t.is_finite()) {
                return bad("train.enter_at", "an entry time ≥ 0 s", t.to_string());
            }
        }
        let on_strong = self.earthquake.as_ref().is_some_and(|e| e.strong_motion_on_bridge);
        if [self.train.x_start.is_some(), self.train.enter_at.is_some(), on_strong].iter().filter(|b| **b).count() > 1 {
            return bad("train.x_start", "at most one of train.x_start, train.enter_at and earthquake.strong_motion_on_bridge", "more than one".into());
        }
        if !(0.0..=0.05).contains(&self.track.irregularity_peak) {
            return bad("track.irregularity_peak", "a peak in [0, 0.05] m", self.track.irregularity_peak.to_string());
        }
        if let Some(l) = self.bridge.length {
            if !(l > 0.0 && l.is_finite()) {
                return bad("bridge.length", "a length > 0 m", l.to_string());
            }
        }
        if !(self.run.step > 0.0 && self.run.step <= 0.1) {
            return bad("run.step", "a step in (0, 0.1] s", self.run.step.to_string());
        }
        if let Some(stop) = self.run.stop {
            if !(stop > 0.0 && stop.is_finite()) {
                return bad("run.stop", "a stop time > 0 s", stop.to_string());
            }
        }
        if let Some(e) = &self.earthquake {
            if !(e.ag >= 0.0 && e.ag < 20.0) {
                return bad("earthquake.ag", "a ground acceleration in [0, 20) m/s²", e.ag.to_string());
            }
            if !matches!(e.spectrum_type, 1 | 2) {
                return bad("earthquake.spectrum_type", "1 or 2", e.spectrum_type.to_string());
            }
            if !matches!(e.direction.as_str(), "y" | "z") {
                return bad("earthquake.direction", "\"y\" or \"z\"", e.direction.clone());
            }
            if !(e.delay >= 0.0 && e.delay.is_finite()) {
                return bad("earthquake.delay", "a delay ≥ 0 s", e.delay.to_string());
            }
            if let Some(d) = e.duration {
                if !(d > 0.0 && d.is_finite()) {
                    return bad("earthquake.duration", "a duration > 0 s", d.to_string());
                }
            }
            Self::validate_record(e, file)?;
        }
        if let Some(w) = &self.wind {
            if !(w.mean >= 0.0 && w.mean < 100.0) {
                return bad("wind.mean", "a mean wind speed in [0, 100) m/s", w.mean.to_string());
            }
            if let Some(spans) = &w.spans {
                if spans.is_empty() || spans.iter().any(|l| !(*l > 0.0 && l.is_finite())) {
                    return bad("wind.spans", "a non-empty list of span lengths > 0 m", format!("{spans:?}"));
                }
                if w.peak_span > spans.len() {
                    return bad("wind.peak_span", "a span number between 1 and the number of spans", w.peak_span.to_string());
                }
            }
            if w.peak_span == 0 {
                return bad("wind.peak_span", "a span number between 1 and the number of spans", w.peak_span.to_string());
            }
            if !(w.ramp >= 0.0 && w.ramp.is_finite()) {
                return bad("wind.ramp", "a ramp time ≥ 0 s", w.ramp.to_string());
            }
            if let Err(e) = w.gust(0.0, 0.0).validate() {
                let key = match e.name {
                    "amplitude_factor" => "wind.amplitude_factor",
                    "turbulence_intensity" => "wind.turbulence_intensity",
                    "decay_length" => "wind.decay_length",
                    "decay_time" => "wind.decay_time",
                    _ => "wind",
                };
                return bad(key, e.expected, e.value.to_string());
            }
        }
        self.run.algorithm.parse::<crate::master::coupling::Algorithm>().map_err(|e| ScenarioError::Value {
            file: file.into(),
            key: "run.algorithm",
            expected: "iqn-ils, aitken, relaxation, gauss-seidel or jacobi",
            value: e,
        })?;
        Ok(())
    }

    /// The keys of a recorded accelerogram: all or none, consistent with each other.
    fn validate_record(e: &EarthquakeSection, file: &str) -> Result<(), ScenarioError> {
        let bad = |key, expected, value: String| Err(ScenarioError::Value { file: file.into(), key, expected, value });
        let Some(record) = &e.record else {
            let stray = [("earthquake.record_units", e.record_units.is_some()), ("earthquake.scale_to_pga", e.scale_to_pga), ("earthquake.scale_to_spectrum", e.scale_to_spectrum.is_some())];
            return match stray.iter().find(|(_, given)| *given) {
                Some((key, _)) => bad(key, "earthquake.record (it applies to a recorded accelerogram only)", "no record".into()),
                None => Ok(()),
            };
        };
        if record.trim().is_empty() {
            return bad("earthquake.record", "the path of an .AT2 or .csv file", "an empty name".into());
        }
        if let Some(seed) = e.seed {
            return bad("earthquake.seed", "no seed with earthquake.record (a seed sets a generated record)", seed.to_string());
        }
        if let Some(d) = e.duration {
            return bad("earthquake.duration", "no duration with earthquake.record (the record has its own)", d.to_string());
        }
        match (e.scale_to_pga, &e.scale_to_spectrum) {
            (true, Some(_)) => return bad("earthquake.scale_to_spectrum", "one of scale_to_pga and scale_to_spectrum, not both", "both".into()),
            (false, None) => return bad("earthquake.record", "scale_to_pga = true or scale_to_spectrum = { from, to } with it", "neither".into()),
            (_, Some(b)) if !(b.from > 0.0 && b.to > b.from && b.to.is_finite()) => {
                return bad("earthquake.scale_to_spectrum", "periods 0 < from < to in s", format!("from = {}, to = {}", b.from, b.to));
            }
            _ => {}
        }
        let at2 = is_at2(Path::new(record));
        match e.record_units.as_deref() {
            None if !at2 => bad("earthquake.record_units", "\"g\" or \"m/s2\" for a CSV record", "nothing".into()),
            Some(u) if AccelerationUnit::parse(u).is_none() => bad("earthquake.record_units", "\"g\" or \"m/s2\"", format!("\"{u}\"")),
            Some(u) if at2 && AccelerationUnit::parse(u) != Some(AccelerationUnit::G) => {
                bad("earthquake.record_units", "\"g\" or nothing for an AT2 file (AT2 files are in g)", format!("\"{u}\""))
            }
            _ => Ok(()),
        }
    }

    /// Train speed, m/s.
    pub fn speed(&self) -> f64 {
        self.train.speed_kmh / 3.6
    }

    /// Position of the first wheelset at t = 0, m: `train.x_start`, or from `train.enter_at`, or from
    /// `earthquake.strong_motion_on_bridge`, or −10 m.
    pub fn x_start(&self) -> f64 {
        if let Some(x) = self.train.x_start {
            return x;
        }
        if let Some(t) = self.train.enter_at {
            return -self.speed() * t;
        }
        match &self.earthquake {
            Some(e) if e.strong_motion_on_bridge => -self.speed() * strong_motion_start(e),
            _ => DEFAULT_X_START,
        }
    }

    /// Span lengths of the structure, m: `wind.spans`, else `deck.spans` of the bridge file, else the
    /// one span of `bridge.length`, else the v1 span (`span.L`, 21 m by default). `resources` is the
    /// folder with `bridges/` (the shipped `resources`).
    pub fn spans(&self, resources: &Path) -> Result<Vec<f64>, ScenarioError> {
        if let Some(s) = self.wind.as_ref().and_then(|w| w.spans.clone()) {
            return Ok(s);
        }
        if let Some(name) = self.bridge.file.as_deref().filter(|f| !f.is_empty()) {
            return self.bridge_file_spans(name, resources);
        }
        if let Some(l) = self.bridge.length {
            return Ok(vec![l]);
        }
        let l = match self.set.get("span.L") {
            Some(toml::Value::Float(l)) => *l,
            Some(toml::Value::Integer(l)) => *l as f64,
            _ => crate::structure::SimpleSpanParams::default().length,
        };
        Ok(vec![l])
    }

    /// Length of the structure along the track, m: `bridge.length`, else the sum of [`Self::spans`].
    pub fn bridge_length(&self, resources: &Path) -> Result<f64, ScenarioError> {
        match self.bridge.length {
            Some(l) => Ok(l),
            None => Ok(self.spans(resources)?.iter().sum()),
        }
    }

    fn bridge_file_spans(&self, name: &str, resources: &Path) -> Result<Vec<f64>, ScenarioError> {
        let (label, v) = self.bridge_file_table(name, resources)?;
        let spans = v.get("deck").and_then(|d| d.get("spans")).and_then(|s| s.as_array());
        let spans: Option<Vec<f64>> = spans.map(|a| a.iter().map(|x| x.as_float().or(x.as_integer().map(|i| i as f64))).collect::<Option<_>>()).flatten();
        match spans {
            Some(s) if !s.is_empty() && s.iter().all(|l| *l > 0.0) => Ok(s),
            _ => Err(ScenarioError::Parse { file: label, message: "deck.spans: expected a non-empty list of span lengths > 0 m".into() }),
        }
    }

    /// The bridge file `name`, found and parsed as TOML: (its path for messages, its table).
    fn bridge_file_table(&self, name: &str, resources: &Path) -> Result<(String, toml::Table), ScenarioError> {
        let path = crate::datafile::resolve(name, &crate::datafile::BRIDGES, Some(resources), None).map_err(|e| ScenarioError::NotFound {
            file: self.source.clone(),
            key: "bridge.file",
            name: name.into(),
            looked: e.looked.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
        })?;
        let path = &path;
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { file: label.clone(), source })?;
        let v: toml::Table = text.parse().map_err(|e: toml::de::Error| ScenarioError::Parse { file: label.clone(), message: e.to_string() })?;
        Ok((label, v))
    }

    /// Start values, generated signals (written into `workdir`) and the stop time. `resources` is the
    /// folder with the shipped `trains/` and `bridges/` (train length, bridge length and spans).
    pub fn prepare(&self, workdir: &Path, resources: &Path) -> Result<Prepared, ScenarioError> {
        let train_length = self.train_length(resources)?;
        let bridge_length = self.bridge_length(resources)?;
        let x_start = self.x_start();
        let v = self.speed();
        let mut set = vec![
            ("train.file".to_string(), self.train.file.clone()),
            ("speed".to_string(), v.to_string()),
            ("x_start".to_string(), x_start.to_string()),
            ("irregularity.peak".to_string(), self.track.irregularity_peak.to_string()),
            ("irregularity.seed".to_string(), self.track.seed.to_string()),
        ];
        if let Some(f) = &self.bridge.file {
            set.push(("bridge.file".into(), f.clone()));
        }
        for (k, val) in &self.set {
            let s = match val {
                toml::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            set.push((k.clone(), s));
        }
        let stop = self.run.stop.unwrap_or((bridge_length + train_length - x_start) / v);
        let run_in = self.run_in(resources)?;
        let t0 = -run_in;
        let mut inputs = Vec::new();
        let write_err = |path: &Path| {
            let p = path.display().to_string();
            move |source| ScenarioError::Write { path: p.clone(), source }
        };
        if let Some(e) = &self.earthquake {
            let rec = self.ground_motion(e)?;
            let path = workdir.join("earthquake.csv");
            let mut w = std::io::BufWriter::new(std::fs::File::create(&path).map_err(write_err(&path))?);
            let col = if e.direction == "y" { "ground.ay" } else { "ground.az" };
            let mut text = format!("time,{col}\n");
            // Zero before the record (during a run-in and a delay), as if its sample before 0 were 0.
            if t0 < -rec.dt {
                text.push_str(&format!("{t0},0\n"));
            }
            if e.delay > 0.0 {
                text.push_str("0,0\n");
            } else if t0 < 0.0 {
                text.push_str(&format!("{},0\n", -rec.dt.min(run_in)));
            }
            for (i, a) in rec.acc.iter().enumerate() {
                text.push_str(&format!("{},{a}\n", e.delay + i as f64 * rec.dt));
            }
            w.write_all(text.as_bytes()).and_then(|_| w.flush()).map_err(write_err(&path))?;
            inputs.push(path);
        }
        if let Some(wd) = &self.wind {
            let spans = self.spans(resources)?;
            if wd.peak_span > spans.len() {
                return Err(ScenarioError::Value { file: self.source.clone(), key: "wind.peak_span", expected: "a span number between 1 and the number of spans", value: wd.peak_span.to_string() });
            }
            let mids: Vec<f64> = spans.iter().scan(0.0, |x0, l| {
                let m = *x0 + l / 2.0;
                *x0 += l;
                Some(m)
            }).collect();
            let length: f64 = spans.iter().sum();
            let car_x = |c: usize, t: f64| x_start - (c as f64 - 0.5) * wd.car_spacing + v * t;
            let peak_x = mids[wd.peak_span - 1];
            let t_enter = -x_start / v;
            let t_leave = (length + train_length - x_start) / v;
            let gust = ChineseHat {
                ramp_in: (t_enter, t_enter + wd.ramp),
                ramp_out: (t_leave, t_leave + wd.ramp),
                ..wd.gust(peak_x, (peak_x - car_x(1, 0.0)) / v)
            };
            let path = workdir.join("wind.csv");
            let mut text = String::from("time");
            for c in 1..=wd.cars {
                text.push_str(&format!(",car[{c}].wind.u"));
            }
            for j in 1..=spans.len() {
                text.push_str(&format!(",span[{j}].wind.u"));
            }
            text.push('\n');
            let dt = 0.01;
            let n = ((stop - t0) / dt).ceil() as usize + 1;
            for i in 0..=n {
                let t = t0 + i as f64 * dt;
                text.push_str(&format!("{t}"));
                for c in 1..=wd.cars {
                    text.push_str(&format!(",{}", gust.speed(car_x(c, t), t)));
                }
                for m in &mids {
                    text.push_str(&format!(",{}", gust.speed(*m, t)));
                }
                text.push('\n');
            }
            std::fs::write(&path, text).map_err(write_err(&path))?;
            inputs.push(path);
        }
        Ok(Prepared { set, inputs, stop, run_in })
    }

    /// The ground acceleration of the earthquake (time step, samples in m/s²): the generated record, or
    /// the recorded one scaled to `ag`.
    fn ground_motion(&self, e: &EarthquakeSection) -> Result<GroundMotion, ScenarioError> {
        let value_err = |key: &'static str, expected: &'static str| {
            let file = self.source.clone();
            move |err: crate::loads::seismic::SeismicError| ScenarioError::Value { file: file.clone(), key, expected, value: err.to_string() }
        };
        let Some(rec) = &e.loaded else {
            if e.record.is_some() {
                return Err(ScenarioError::Record { file: self.source.clone(), message: "the record was not read (the scenario was not read by Scenario::parse)".into() });
            }
            let spec = AccelerogramSpec { duration: e.duration(), ..AccelerogramSpec::new(e.spectrum(), e.seed()) };
            let g = generate(&spec).map_err(value_err("earthquake", "valid accelerogram settings"))?;
            return Ok(GroundMotion { dt: g.dt, acc: g.acc });
        };
        let factor = match &e.scale_to_spectrum {
            Some(b) => spectrum_scale_factor(&rec.acc, rec.dt, &e.spectrum(), (b.from, b.to)).map_err(value_err("earthquake.scale_to_spectrum", "a period band the record resolves"))?,
            None => pga_scale_factor(&rec.acc, e.ag).map_err(value_err("earthquake.record", "a record with motion"))?,
        };
        Ok(GroundMotion { dt: rec.dt, acc: rec.acc.iter().map(|a| a * factor).collect() })
    }

    /// Run-in before t = 0, s, in whole steps of `run.step`: with `train.start = "run-in"` and the first
    /// wheelset at `x_start` less than [`RUN_IN_CLEARANCE`] before the modelled track (the bridge file's
    /// `track.approach_length` before the first abutment at x = 0, or the first support without a
    /// track), the time the train takes from where its first wheelset has that clearance (every
    /// wheelset on the rigid track); otherwise 0.
    ///
    /// Why: a train put in static equilibrium on a track that moves under it is not in its running
    /// state at speed (the deck and track under moving axles, the sleepers passing), so its first
    /// steps would carry a start transient; on the rigid approach the static state is the running one.
    pub fn run_in(&self, resources: &Path) -> Result<f64, ScenarioError> {
        if self.train.start == StartMode::Static {
            return Ok(0.0);
        }
        let x0 = -self.approach_length(resources)? - RUN_IN_CLEARANCE;
        let x_start = self.x_start();
        if x_start <= x0 {
            return Ok(0.0);
        }
        let steps = ((x_start - x0) / self.speed() / self.run.step).ceil();
        Ok(steps * self.run.step)
    }

    /// Length of modelled track before the first abutment, m: the bridge file's `track.approach_length`
    /// (0 without a bridge file or a track).
    fn approach_length(&self, resources: &Path) -> Result<f64, ScenarioError> {
        let Some(name) = &self.bridge.file else { return Ok(0.0) };
        let (label, v) = self.bridge_file_table(name, resources)?;
        match v.get("track").and_then(|t| t.get("approach_length")) {
            None => Ok(0.0),
            Some(x) => match x.as_float().or(x.as_integer().map(|i| i as f64)) {
                Some(l) if l >= 0.0 && l.is_finite() => Ok(l),
                _ => Err(ScenarioError::Parse { file: label, message: format!("track.approach_length: expected a length >= 0 m, found {x}") }),
            },
        }
    }

    /// Distance from the first to the last wheelset of the scenario's train, m, from its train file.
    pub fn train_length(&self, resources: &Path) -> Result<f64, ScenarioError> {
        let name = &self.train.file;
        let path = crate::vehicle::definition::resolve_train_file(name, Some(resources)).map_err(|e| ScenarioError::NotFound {
            file: self.source.clone(),
            key: "train.file",
            name: name.clone(),
            looked: e.looked.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
        })?;
        let def = TrainDefinition::from_file(&path).map_err(|e| ScenarioError::Parse { file: path.display().to_string(), message: e.to_string() })?;
        let behind = def.wheelset_positions_behind_front();
        Ok(behind.iter().cloned().fold(0.0, f64::max))
    }
}

pub mod sweep;


/// The built-in default scenario (`examples/default.toml`).
pub const DEFAULT_SCENARIO: &str = include_str!("../../examples/default.toml");

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped_resources() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources")
    }

    #[test]
    fn run_in_starts_the_first_wheelset_before_the_modelled_track() {
        let res = shipped_resources();
        let parse = |x: f64, extra: &str| Scenario::parse(&format!("[train]\nfile = \"shinkansen_2car\"\nspeed_kmh = 360\nx_start = {x:?}\n{extra}[bridge]\nfile = \"alverca\"\n[run]\nstep = 0.001\n"), "s.toml").unwrap();
        let s = parse(0.0, "");
        // Alverca models 6 m of track before its first abutment.
        let x0 = -6.0 - RUN_IN_CLEARANCE;
        let expected = ((0.0 - x0) / 100.0 / 0.001_f64).ceil() * 0.001;
        assert!((s.run_in(&res).unwrap() - expected).abs() < 1e-12, "{} vs {expected}", s.run_in(&res).unwrap());
        // Mid-viaduct: the run-in covers the distance from x0 at 100 m/s, in whole steps.
        let s = parse(105.0, "");
        let r = s.run_in(&res).unwrap();
        assert!(r >= (105.0 - x0) / 100.0 && r < (105.0 - x0) / 100.0 + 0.001, "{r}");
        // Already on the rigid approach: no run-in; a static start asked for: none either.
        assert_eq!(parse(x0 - 0.5, "").run_in(&res).unwrap(), 0.0);
        assert_eq!(parse(105.0, "start = \"static\"\n").run_in(&res).unwrap(), 0.0);
        let e = Scenario::parse("[train]\nfile = \"shinkansen_2car\"\nspeed_kmh = 360\nstart = \"later\"\n[bridge]\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("later"), "{e}");
    }

    #[test]
    fn default_scenario_parses() {
        let s = Scenario::parse(DEFAULT_SCENARIO, "default.toml").unwrap();
        assert!(s.speed() > 0.0);
    }

    #[test]
    fn unknown_key_and_bad_value_are_named() {
        let e = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 300\nspeed = 3\n[bridge]\nlength = 21\n", "s.toml").unwrap_err().to_string();
        assert!(e.starts_with("s.toml:") && e.contains("unknown field `speed`"), "{e}");
        let e = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = -3\n[bridge]\nlength = 21\n", "s.toml").unwrap_err().to_string();
        assert_eq!(e, "s.toml: train.speed_kmh: expected a speed in (0, 600] km/h but got -3");
        let e = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 300\n[bridge]\nlength = 21\n[run]\nalgorithm = \"magic\"\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("run.algorithm") && e.contains("magic"), "{e}");
    }

    #[test]
    fn stop_time_lets_the_whole_train_leave() {
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\nx_start = -10\n[bridge]\nlength = 90\n", "s.toml").unwrap();
        let d = std::env::temp_dir();
        let r = shipped_resources();
        let p = s.prepare(&d, &r).unwrap();
        let lt = s.train_length(&r).unwrap();
        // (90 m + train + 10 m) at 100 m/s.
        assert!((p.stop - (100.0 + lt) / 100.0).abs() < 1e-12, "{}", p.stop);
        assert!(p.inputs.is_empty());
    }

    #[test]
    fn length_and_spans_come_from_the_bridge_file() {
        let r = shipped_resources();
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\n[bridge]\nfile = \"alverca\"\n[wind]\nmean = 10\n", "s.toml").unwrap();
        assert_eq!(s.spans(&r).unwrap(), vec![21.0; 10]);
        assert_eq!(s.bridge_length(&r).unwrap(), 210.0);
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\n[bridge]\n", "s.toml").unwrap();
        assert_eq!(s.bridge_length(&r).unwrap(), 21.0);
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\n[bridge]\nfile = \"nowhere\"\n", "s.toml").unwrap();
        let e = s.bridge_length(&r).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: bridge.file: no file `nowhere`"), "{e}");
    }

    #[test]
    fn missing_train_file_is_named_once() {
        let s = Scenario::parse("[train]\nfile = \"t.toml\"\nspeed_kmh = 360\n[bridge]\n", "s.toml").unwrap();
        let e = s.train_length(&shipped_resources()).unwrap_err().to_string();
        assert!(e.starts_with("s.toml: train.file: no file `t.toml`") && !e.contains("t.toml.toml"), "{e}");
    }

    #[test]
    fn strong_motion_places_the_train_on_the_bridge() {
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\n[bridge]\n[earthquake]\nag = 1\ndelay = 1.5\nstrong_motion_on_bridge = true\n", "s.toml").unwrap();
        // Entry at delay + 2 s build-up = 3.5 s at 100 m/s.
        assert!((s.x_start() + 350.0).abs() < 1e-9, "{}", s.x_start());
        let s = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\nenter_at = 2\n[bridge]\n", "s.toml").unwrap();
        assert!((s.x_start() + 200.0).abs() < 1e-9);
        let e = Scenario::parse("[train]\nfile = \"shinkansen\"\nspeed_kmh = 360\nx_start = -5\nenter_at = 2\n[bridge]\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("at most one of"), "{e}");
    }
}
