//! Running a sweep: every point through [`run_scenario`], in parallel, one row per finished point in
//! `DIR/points.csv` (appended and flushed at once, so a kill loses no finished point; a re-run skips
//! the points already there and retries those that ended in `error: …`).
//!
//! Each point runs in its own folder `DIR/points/K/` with its own units, so its result does not depend
//! on which thread runs it or on how many run at once: it is the run of `railbridge run` on the same
//! scenario, bit for bit.

use super::scenario::{run_scenario, PointOptions, PointOutcome, Status, CRITERIA};
use crate::master::loader::LogSink;
use crate::scenario::sweep::{Point, Sweep, SweepError};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Errors of a sweep run (a failing point is not one: it is a row with its reason).
#[derive(Debug, thiserror::Error)]
pub enum SweepRunError {
    /// The output folder or the results table cannot be written or read.
    #[error("{path}: {problem}")]
    Io {
        /// The file or folder.
        path: String,
        /// What failed.
        problem: String,
    },
    /// The results table is not that of this sweep, or is damaged.
    #[error("{path}: {problem}")]
    Table {
        /// The file.
        path: String,
        /// What is wrong.
        problem: String,
    },
    /// A point that does not exist was asked for.
    #[error("point {index}: the sweep has points 0 to {last}")]
    NoPoint {
        /// The number asked for.
        index: usize,
        /// The last point.
        last: usize,
    },
    /// The sweep itself is wrong.
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SweepRunError + '_ {
    move |e| SweepRunError::Io { path: path.display().to_string(), problem: e.to_string() }
}

/// One row of the results table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The point.
    pub point: Point,
    /// Each criterion's (maximum, signal, time), in the order of [`CRITERIA`].
    pub criteria: Vec<(f64, String, f64)>,
    /// Largest wheel lift (m) and its signal.
    pub lift: (f64, String),
    /// Steps made.
    pub steps: usize,
    /// Steps that met the coupling tolerance.
    pub converged: usize,
    /// Mean coupling iterations per step.
    pub mean_iterations: f64,
    /// Simulated time reached, s.
    pub end_time: f64,
    /// Wall time, s.
    pub wall: f64,
    /// The status text (`safe`, `unsafe (nadal)`, `derailed: wheelset k side wheel at t = … s by
    /// mechanism (…)`, `diverged at t`, `error: …`).
    pub status: String,
}

impl Row {
    /// Row of a finished or failed point (`outcome` None: nothing ran).
    pub fn new(point: Point, outcome: Option<&PointOutcome>, status: &Status) -> Self {
        let nan = || (f64::NAN, String::new(), f64::NAN);
        match outcome {
            Some(o) => Row {
                point,
                criteria: o.criteria.iter().map(|c| (c.value, c.signal.clone(), c.time)).collect(),
                lift: o.lift.clone(),
                steps: o.steps,
                converged: o.converged(),
                mean_iterations: o.mean_iterations,
                end_time: o.end_time,
                wall: o.wall,
                status: status.to_string(),
            },
            None => Row { point, criteria: CRITERIA.iter().map(|_| nan()).collect(), lift: (f64::NAN, String::new()), steps: 0, converged: 0, mean_iterations: f64::NAN, end_time: 0.0, wall: 0.0, status: status.to_string() },
        }
    }

    /// Whether the point ended in `error: …` (retried by a re-run).
    pub fn is_error(&self) -> bool {
        self.status.starts_with("error")
    }
}

/// Header of the results table of `sweep`.
pub fn header(sweep: &Sweep) -> String {
    let mut h = format!("point,speed_kmh,{},return_period,record,seed", sweep.intensity_kind().column());
    for c in CRITERIA {
        let _ = write!(h, ",{0},{0}_signal,{0}_time", c.name);
    }
    h.push_str(",lift,lift_signal,steps,converged,mean_iterations,end_time,wall_s,status");
    h
}

fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x}")
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// The row as one CSV line (no newline).
pub fn format_row(r: &Row) -> String {
    let p = &r.point;
    let mut s = format!("{},{},{},{},{},{}", p.index, p.speed_kmh, p.intensity, p.return_period.map(num).unwrap_or_default(), p.record, p.seed);
    for (v, sig, t) in &r.criteria {
        let _ = write!(s, ",{},{},{}", num(*v), quote(sig), num(*t));
    }
    let _ = write!(s, ",{},{},{},{},{},{},{},{}", num(r.lift.0), quote(&r.lift.1), r.steps, r.converged, num(r.mean_iterations), r.end_time, r.wall, quote(&r.status));
    s
}

/// Split one CSV line (fields may be quoted with `"`).
pub fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if cur.is_empty() => quoted = true,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Parse one line of the table; None when it is incomplete or damaged.
pub fn parse_row(line: &str) -> Option<Row> {
    let f = split_csv(line);
    if f.len() != 6 + 3 * CRITERIA.len() + 8 {
        return None;
    }
    let n = |s: &str| if s.is_empty() { Some(f64::NAN) } else { s.parse::<f64>().ok() };
    let point = Point {
        index: f[0].parse().ok()?,
        speed_kmh: f[1].parse().ok()?,
        intensity: f[2].parse().ok()?,
        return_period: if f[3].is_empty() { None } else { Some(f[3].parse().ok()?) },
        record: f[4].parse().ok()?,
        seed: f[5].parse().ok()?,
    };
    let mut criteria = Vec::new();
    for c in 0..CRITERIA.len() {
        let i = 6 + 3 * c;
        criteria.push((n(&f[i])?, f[i + 1].clone(), n(&f[i + 2])?));
    }
    let i = 6 + 3 * CRITERIA.len();
    Some(Row {
        point,
        criteria,
        lift: (n(&f[i])?, f[i + 1].clone()),
        steps: f[i + 2].parse().ok()?,
        converged: f[i + 3].parse().ok()?,
        mean_iterations: n(&f[i + 4])?,
        end_time: f[i + 5].parse().ok()?,
        wall: f[i + 6].parse().ok()?,
        status: f[i + 7].clone(),
    })
}

/// Read a results table: its header and its complete rows (a last line cut by a kill is left out).
pub fn read_table(path: &Path) -> Result<(String, Vec<Row>), SweepRunError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().map(|h| h.trim_end().to_string()).unwrap_or_default();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if !line.ends_with('\n') {
            break; // cut by a kill: that point is run again
        }
        let row = parse_row(line.trim_end()).ok_or_else(|| SweepRunError::Table { path: path.display().to_string(), problem: format!("line {}: not a row of a sweep table", i + 2) })?;
        rows.push(row);
    }
    Ok((header, rows))
}

/// Write a table atomically (a temporary file renamed over `path`), rows in point order.
pub fn write_table(path: &Path, header: &str, rows: &mut [Row]) -> Result<(), SweepRunError> {
    rows.sort_by_key(|r| r.point.index);
    let mut text = format!("{header}\n");
    for r in rows.iter() {
        text.push_str(&format_row(r));
        text.push('\n');
    }
    let tmp = path.with_extension("csv.tmp");
    std::fs::write(&tmp, text).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Options of a sweep run.
#[derive(Clone)]
pub struct SweepOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Points run at once (at least 1).
    pub jobs: usize,
    /// Keep each point's time histories (`points/K/results.csv`) and generated signals.
    pub keep_histories: bool,
    /// Folder with the shipped `trains/` and `bridges/`.
    pub resources: PathBuf,
    /// Called after each finished point with its row.
    pub on_point: Option<Arc<dyn Fn(&Row) + Send + Sync>>,
}

/// What a sweep run did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Every row of the table, in point order.
    pub rows: Vec<Row>,
    /// Points found finished and skipped.
    pub skipped: usize,
    /// Points run now.
    pub ran: usize,
    /// The results table.
    pub table: PathBuf,
}

/// A log sink appending unit messages to `path`.
fn file_sink(path: PathBuf) -> LogSink {
    let file = Mutex::new(None::<std::fs::File>);
    Arc::new(move |name, status, cat, msg| {
        let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
        if f.is_none() {
            *f = std::fs::OpenOptions::new().create(true).append(true).open(&path).ok();
        }
        if let Some(f) = f.as_mut() {
            let _ = writeln!(f, "[{name}] {status:?} {cat}: {msg}");
        }
    })
}

/// Run one point in `DIR/points/K/`; its row (a failure is a row too).
pub fn run_point(sweep: &Sweep, point: &Point, opts: &SweepOptions) -> Row {
    let dir = opts.out.join("points").join(point.index.to_string());
    let popts = PointOptions { resources: opts.resources.clone(), log: file_sink(dir.join("log.txt")), progress: None };
    let row = match sweep.scenario(point) {
        Err(e) => Row::new(point.clone(), None, &Status::Error(e.to_string())),
        Ok(s) => match run_scenario(&s, &dir, &popts) {
            Ok(o) => Row::new(point.clone(), Some(&o), &o.status),
            Err(e) => {
                let status = e.status();
                let outcome = match &e {
                    super::scenario::PointError::Run { outcome, .. } => outcome.as_deref(),
                    _ => None,
                };
                Row::new(point.clone(), outcome, &status)
            }
        },
    };
    if !opts.keep_histories {
        for f in ["results.csv", "earthquake.csv", "wind.csv"] {
            let _ = std::fs::remove_file(dir.join(f));
        }
    }
    row
}

/// Run the points of `sweep` not yet in `DIR/points.csv`, `opts.jobs` at a time.
pub fn run_sweep(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepReport, SweepRunError> {
    std::fs::create_dir_all(opts.out.join("points")).map_err(io_err(&opts.out))?;
    let table = opts.out.join("points.csv");
    let head = header(sweep);
    let mut done: Vec<Row> = Vec::new();
    if table.is_file() {
        let (h, rows) = read_table(&table)?;
        if h != head {
            return Err(SweepRunError::Table { path: table.display().to_string(), problem: format!("written by another sweep (header `{h}`, expected `{head}`): use another --out") });
        }
        for r in rows {
            if sweep.point(r.point.index).as_ref() != Some(&r.point) {
                return Err(SweepRunError::Table { path: table.display().to_string(), problem: format!("point {} does not match this sweep's point {}: use another --out", r.point.index, r.point.index) });
            }
            done.retain(|d| d.point.index != r.point.index);
            if !r.is_error() {
                done.push(r);
            }
        }
    }
    // Rewrite without a cut last line and without the failed points to retry, then append.
    write_table(&table, &head, &mut done)?;
    let skipped = done.len();
    let todo: Vec<Point> = sweep.points().into_iter().filter(|p| !done.iter().any(|d| d.point.index == p.index)).collect();
    let file = std::fs::OpenOptions::new().append(true).open(&table).map_err(io_err(&table))?;
    let file = Mutex::new(file);
    let appended: Mutex<Vec<Row>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<SweepRunError>> = Mutex::new(None);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.jobs.max(1)).build().map_err(|e| SweepRunError::Io { path: "threads".into(), problem: e.to_string() })?;
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|p| {
            if failure.lock().map(|f| f.is_some()).unwrap_or(true) {
                return;
            }
            let row = run_point(sweep, p, opts);
            let line = format!("{}\n", format_row(&row));
            let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
            if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()).and_then(|_| f.sync_data()) {
                *failure.lock().unwrap_or_else(|e| e.into_inner()) = Some(io_err(&table)(e));
                return;
            }
            drop(f);
            if let Some(cb) = &opts.on_point {
                cb(&row);
            }
            appended.lock().unwrap_or_else(|e| e.into_inner()).push(row);
        })
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    let new = appended.into_inner().unwrap_or_else(|e| e.into_inner());
    let ran = new.len();
    done.extend(new);
    write_table(&table, &head, &mut done)?;
    Ok(SweepReport { rows: done, skipped, ran, table })
}

/// Run point `index` alone and write its row to `DIR/points/K/row.csv` (header and row); the
/// distributed runner gathers these into `DIR/points.csv`.
pub fn run_one(sweep: &Sweep, index: usize, opts: &SweepOptions) -> Result<Row, SweepRunError> {
    let point = sweep.point(index).ok_or(SweepRunError::NoPoint { index, last: sweep.len().saturating_sub(1) })?;
    let dir = opts.out.join("points").join(index.to_string());
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let row = run_point(sweep, &point, opts);
    let path = dir.join("row.csv");
    let tmp = dir.join("row.csv.tmp");
    std::fs::write(&tmp, format!("{}\n{}\n", header(sweep), format_row(&row))).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io_err(&path))?;
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_through_the_table_format() {
        let point = Point { index: 3, speed_kmh: 250.0, intensity: 1.05, return_period: Some(150.0), record: 1, seed: 7 };
        let mut r = Row::new(point, None, &Status::Error("bad, \"really\"".into()));
        r.criteria[0] = (0.123456789, "train.wheelset[1].left.nadal".into(), 1.5);
        let line = format_row(&r);
        let back = parse_row(&line).unwrap();
        assert_eq!(format_row(&back), line);
        assert_eq!(back.status, "error: bad, \"really\"");
        assert_eq!(back.criteria[0].0, 0.123456789);
        assert!(parse_row(&line[..line.len() / 2]).is_none());
    }

    #[test]
    fn a_derailed_point_is_recorded_as_derailed_and_fails_its_intensity() {
        use crate::interface::Side;
        use crate::safety::derailment::{Derailment, Mechanism, WheelRail};
        let d = Derailment { wheelset: 2, side: Side::Right, time: 0.5052, mechanism: Mechanism::Lift, state: WheelRail { dy: 0.015, dz: 0.028, flange_contact: Some(false) } };
        let point = Point { index: 0, speed_kmh: 300.0, intensity: 20.0, return_period: None, record: 1, seed: 1 };
        let r = Row::new(point, None, &Status::Derailed(d.to_string()));
        let back = parse_row(&format_row(&r)).unwrap();
        assert_eq!(back.status, "derailed: wheelset 2 right wheel at t = 0.5052 s by wheel lift (dy = 15.0 mm, dz = 28.0 mm)");
        let samples = super::super::boundary::samples(&[back], 300.0, super::super::boundary::Envelope::Max);
        assert_eq!(samples.len(), 1);
        assert_eq!(samples[0].failed.as_deref(), Some("derailed"));
    }
}

/// Refinements per speed at most (each halves the bracket of the overall boundary).
pub const MAX_REFINEMENTS: usize = 30;

/// Refine the overall boundary at every speed by bisection on the intensity until its bracket is at
/// most `tol` wide (after [`run_sweep`], from its `rows`). The new points (all records of each new
/// intensity) are appended to `DIR/refine.csv` as they finish; points already there are reused, so an
/// interrupted refinement resumes. Their numbers start after the grid's: `len + (speed·MAX + step)·records + record`.
pub fn refine_sweep(sweep: &Sweep, rows: &[Row], tol: f64, opts: &SweepOptions) -> Result<Vec<Row>, SweepRunError> {
    use super::boundary::{refine, samples, Envelope};
    if !(tol > 0.0) {
        return Err(SweepRunError::Table { path: "--refine".into(), problem: format!("expected a tolerance > 0 but got {tol}") });
    }
    let path = opts.out.join("refine.csv");
    let head = header(sweep);
    let mut cached = if path.is_file() { read_table(&path)?.1 } else { Vec::new() };
    cached.retain(|r| !r.is_error());
    write_table(&path, &head, &mut cached)?;
    let file = Mutex::new(std::fs::OpenOptions::new().append(true).open(&path).map_err(io_err(&path))?);
    let cached = Mutex::new(cached);
    let envelope = Envelope::for_records(sweep.records);
    let kind = sweep.intensity.clone();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.jobs.max(1)).build().map_err(|e| SweepRunError::Io { path: "threads".into(), problem: e.to_string() })?;
    let results: Vec<Result<(), SweepRunError>> = pool.install(|| {
        sweep.speeds.par_iter().enumerate().with_max_len(1).map(|(si, &v)| {
            let mut s = samples(rows, v, envelope);
            let mut step = 0usize;
            refine(&mut s, tol, MAX_REFINEMENTS, |x| {
                let base = sweep.len() + (si * MAX_REFINEMENTS + step) * sweep.records;
                step += 1;
                let rp = kind.as_ref().and_then(|a| a.return_period(x));
                let points: Vec<Point> = (0..sweep.records).map(|r| Point { index: base + r, speed_kmh: v, intensity: x, return_period: rp, record: r, seed: sweep.point(r).map_or(r as u64, |p| p.seed) }).collect();
                let new: Vec<Row> = points
                    .par_iter()
                    .map(|p| {
                        if let Some(r) = cached.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|r| r.point == *p) {
                            return Ok(r.clone());
                        }
                        let row = run_point(sweep, p, opts);
                        let mut f = file.lock().unwrap_or_else(|e| e.into_inner());
                        f.write_all(format!("{}\n", format_row(&row)).as_bytes()).and_then(|_| f.flush()).map_err(io_err(&path))?;
                        if let Some(cb) = &opts.on_point {
                            cb(&row);
                        }
                        cached.lock().unwrap_or_else(|e| e.into_inner()).push(row.clone());
                        Ok(row)
                    })
                    .collect::<Result<_, SweepRunError>>()?;
                Ok(samples(&new, v, envelope).pop().unwrap_or(super::boundary::Sample { intensity: x, values: vec![f64::NAN; CRITERIA.len()], failed: Some("error".into()) }))
            })
            .map(|_| ())
        })
        .collect()
    });
    results.into_iter().collect::<Result<(), _>>()?;
    let mut all = cached.into_inner().unwrap_or_else(|e| e.into_inner());
    write_table(&path, &head, &mut all)?;
    Ok(all)
}
