//! One scenario end to end: its signals generated, the units coupled, each running-safety criterion's
//! maximum (value, signal, time) and the verdict. `railbridge run` and every point of a sweep call
//! [`run_scenario`], so a sweep point and a separate run of the same scenario are the same run.

use crate::master::coupling::{CouplingError, CouplingOptions, StepReport};
use crate::master::loader::LogSink;
use crate::run::cosim::{self, RunConfig};
use crate::run::{RunError, RunSummary};
use crate::scenario::{Scenario, ScenarioError};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A running-safety criterion and its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// Name, the ending of its outputs (`…nadal`).
    pub name: &'static str,
    /// Limit: the criterion is met while its maximum stays at or below it.
    pub limit: f64,
}

/// Limits of the running-safety criteria: Nadal 0.8 and Prud'homme 1.0 (EN 14363), wheel unloading
/// 0.9 (the seed paper's reference [23]).
pub const CRITERIA: [Criterion; 3] = [
    Criterion { name: "nadal", limit: 0.8 },
    Criterion { name: "prudhomme", limit: 1.0 },
    Criterion { name: "unloading", limit: 0.9 },
];

/// Lift of a wheel above its rail taken as a derailment, m: the flange height of the S1002 wheel
/// (28 mm); a wheel lifted higher has its flange above the rail head.
pub const DERAILMENT_LIFT: f64 = 0.028;

/// The maximum of one criterion over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct CriterionMax {
    /// The criterion.
    pub criterion: Criterion,
    /// Its largest value (NaN when no output of the kind was recorded).
    pub value: f64,
    /// The output where it occurred (`unit.name`), empty when not recorded.
    pub signal: String,
    /// When, s.
    pub time: f64,
}

impl CriterionMax {
    /// Whether the maximum exceeds the limit.
    pub fn exceeded(&self) -> bool {
        self.value > self.criterion.limit
    }
}

/// The verdict of one point.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Every criterion within its limit.
    Safe,
    /// These criteria exceed their limits.
    Unsafe(Vec<&'static str>),
    /// A wheel derailed: the text starts with `DERAILED:` and names the wheel, the time and the
    /// mechanism (the train's derailment watch, or a recorded wheel lift beyond [`DERAILMENT_LIFT`]
    /// for a train unit without derailment outputs). Displayed (the sweeps' `status` column) as
    /// `derailed: wheelset k side wheel at t = … s by mechanism (…)`.
    Derailed(String),
    /// The coupling failed to converge at this time, s.
    Diverged(f64),
    /// Another failure (setup, a unit's error, writing).
    Error(String),
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Safe => write!(f, "safe"),
            Status::Unsafe(c) => write!(f, "unsafe ({})", c.join(" ")),
            Status::Derailed(d) => write!(f, "derailed: {}", d.strip_prefix("DERAILED: ").unwrap_or(d)),
            Status::Diverged(t) => write!(f, "diverged at {t}"),
            Status::Error(e) => write!(f, "error: {}", e.replace(['\n', '\r'], " ")),
        }
    }
}

/// Progress callback of a run: (t, stop, step report).
pub type ProgressFn = Arc<dyn Fn(f64, f64, &StepReport) + Send + Sync>;

/// Options of [`run_scenario`].
#[derive(Clone)]
pub struct PointOptions {
    /// Folder with the shipped `trains/` and `bridges/` (train and bridge lengths).
    pub resources: PathBuf,
    /// Where unit log messages go.
    pub log: LogSink,
    /// Called after every step.
    pub progress: Option<ProgressFn>,
}

/// What one run gave.
#[derive(Debug, Clone)]
pub struct PointOutcome {
    /// Each criterion's maximum, in the order of [`CRITERIA`].
    pub criteria: Vec<CriterionMax>,
    /// Largest wheel lift above the rail, m, with its output (NaN, empty when not recorded).
    pub lift: (f64, String),
    /// The first derailment, which ended the run.
    pub derailment: Option<crate::safety::derailment::Derailment>,
    /// The verdict.
    pub status: Status,
    /// Steps made.
    pub steps: usize,
    /// Steps that ended without meeting the coupling tolerance.
    pub unconverged: usize,
    /// Mean coupling iterations per step.
    pub mean_iterations: f64,
    /// Simulated time reached, s.
    pub end_time: f64,
    /// Stop time asked for, s.
    pub stop: f64,
    /// Wall time of the run, s.
    pub wall: f64,
    /// The results (time histories) file; what was recorded until a failure is kept.
    pub results: PathBuf,
}

impl PointOutcome {
    /// Steps that met the coupling tolerance.
    pub fn converged(&self) -> usize {
        self.steps - self.unconverged
    }
}

/// A run that did not finish.
#[derive(Debug, thiserror::Error)]
pub enum PointError {
    /// The scenario could not be prepared (nothing was run).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The coupled run failed; `outcome` holds what was reached (status `diverged at t` or `error: …`)
    /// when the run had started.
    #[error("coupled run: {error}")]
    Run {
        /// The cause.
        error: RunError,
        /// What was reached until the failure.
        outcome: Option<Box<PointOutcome>>,
    },
}

impl PointError {
    /// The status of the failed point: `diverged at t` for a coupling that did not converge, otherwise
    /// `error: …`.
    pub fn status(&self) -> Status {
        match self {
            PointError::Run { error: RunError::Coupling(CouplingError::NotConverged { time, .. }), .. } => Status::Diverged(*time),
            e => Status::Error(e.to_string()),
        }
    }
}

/// Run scenario `s` with its generated signals and its results (`results.csv`) in `dir` (created).
pub fn run_scenario(s: &Scenario, dir: &Path, opts: &PointOptions) -> Result<PointOutcome, PointError> {
    std::fs::create_dir_all(dir).map_err(|source| ScenarioError::Write { path: dir.display().to_string(), source })?;
    let prep = s.prepare(dir, &opts.resources)?;
    let out = dir.join("results.csv");
    let algorithm = s.run.algorithm.parse().map_err(|value| ScenarioError::Value { file: s.source.clone(), key: "run.algorithm", expected: "a coupling algorithm", value })?;
    let cfg = RunConfig {
        train: s.train.unit.clone(),
        bridge: s.bridge.unit.clone(),
        set: prep.set,
        inputs: prep.inputs,
        connections: None,
        coupling: CouplingOptions { algorithm, continue_on_divergence: s.run.continue_on_divergence, ..Default::default() },
        step: s.run.step,
        stop: prep.stop,
        run_in: prep.run_in,
        record: vec![],
        output_interval: s.run.output_interval,
        out: out.clone(),
        log: opts.log.clone(),
        progress: opts.progress.clone(),
    };
    let t0 = std::time::Instant::now();
    let res = cosim::run(&cfg);
    let wall = t0.elapsed().as_secs_f64();
    match res {
        Ok(sum) => Ok(outcome(&sum, prep.stop, wall, out, None)),
        Err((error, sum)) => {
            let outcome = sum.map(|sum| Box::new(outcome(&sum, prep.stop, wall, out, Some(&error))));
            Err(PointError::Run { error, outcome })
        }
    }
}

fn outcome(sum: &RunSummary, stop: f64, wall: f64, results: PathBuf, failure: Option<&RunError>) -> PointOutcome {
    let criteria: Vec<CriterionMax> = CRITERIA
        .iter()
        .map(|c| {
            let suffix = format!(".{}", c.name);
            match sum.extremes.iter().find(|e| e.name.ends_with(&suffix)) {
                Some(e) => CriterionMax { criterion: *c, value: e.value, signal: e.name.clone(), time: e.time },
                None => CriterionMax { criterion: *c, value: f64::NAN, signal: String::new(), time: f64::NAN },
            }
        })
        .collect();
    let lift = largest_lift(&results);
    let status = match failure {
        Some(RunError::Coupling(CouplingError::NotConverged { time, .. })) => Status::Diverged(*time),
        Some(e) => Status::Error(e.to_string()),
        None if sum.derailment.is_some() => Status::Derailed(sum.derailment.map(|d| d.to_string()).unwrap_or_default()),
        None if lift.0 > DERAILMENT_LIFT => Status::Derailed(format!(
            "DERAILED: {} lifted {:.1} mm above its rail in the recorded results (more than the {:.0} mm flange height)",
            lift.1,
            lift.0 * 1e3,
            DERAILMENT_LIFT * 1e3
        )),
        None => {
            let over: Vec<&'static str> = criteria.iter().filter(|c| c.exceeded()).map(|c| c.criterion.name).collect();
            if over.is_empty() {
                Status::Safe
            } else {
                Status::Unsafe(over)
            }
        }
    };
    PointOutcome {
        criteria,
        lift,
        derailment: sum.derailment,
        status,
        steps: sum.steps,
        unconverged: sum.unconverged,
        mean_iterations: sum.mean_iterations,
        end_time: sum.end_time,
        stop,
        wall,
        results,
    }
}

/// Largest value of the recorded wheel lifts (the wheels' columns ending in `.dz`) of a results file.
fn largest_lift(results: &Path) -> (f64, String) {
    let Ok(text) = std::fs::read_to_string(results) else { return (f64::NAN, String::new()) };
    let mut lines = text.lines();
    let Some(header) = lines.next() else { return (f64::NAN, String::new()) };
    let cols: Vec<(usize, &str)> = header.split(',').enumerate().filter(|(_, n)| n.ends_with(".dz") && n.contains("wheelset[")).collect();
    let mut best = (f64::NAN, String::new());
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        for (i, name) in &cols {
            if let Some(x) = v.get(*i).and_then(|s| s.parse::<f64>().ok()) {
                if !(x <= best.0) {
                    best = (x, name.to_string());
                }
            }
        }
    }
    best
}
