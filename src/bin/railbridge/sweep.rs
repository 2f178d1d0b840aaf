//! `railbridge sweep`: every point of a sweep file (speeds × intensities × records) in parallel, the
//! results table `DIR/points.csv`, the running-safety boundary, optionally refined by bisection.
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use railbridge::run::boundary::{boundaries, Envelope, Limit};
use railbridge::run::scenario::CRITERIA;
use railbridge::run::sweep::{refine_sweep, run_one, run_sweep, Row, SweepOptions};
use crate::shipped_resources;
use railbridge::scenario::sweep::Sweep;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Options of `railbridge sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (TOML): a base scenario and the axes.
    pub sweep: PathBuf,
    /// Output directory: points.csv, points/K/ of each point, refine.csv.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Points run at once (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only point K (numbered from 0) and write its row to DIR/points/K/row.csv (for distributed runners).
    #[arg(long)]
    pub point: Option<usize>,
    /// Keep each point's time histories and generated signals in DIR/points/K/.
    #[arg(long)]
    pub keep_histories: bool,
    /// Refine the overall boundary at each speed by bisection on the intensity to this tolerance (m/s² or m/s).
    #[arg(long)]
    pub refine: Option<f64>,
    /// Only list the points (number, speed, intensity, record, seed) and stop.
    #[arg(long)]
    pub list: bool,
}

/// Run the command.
pub fn run(a: SweepArgs) -> anyhow::Result<()> {
    let sweep = Sweep::read(&a.sweep)?;
    if a.list {
        println!("point,speed_kmh,intensity,return_period,record,seed");
        for p in sweep.points() {
            println!("{},{},{},{},{},{}", p.index, p.speed_kmh, p.intensity, p.return_period.map(|t| t.to_string()).unwrap_or_default(), p.record, p.seed);
        }
        return Ok(());
    }
    let jobs = a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)).max(1);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating the output directory {}", a.out.display()))?;
    let mut opts = SweepOptions { out: a.out.clone(), jobs, keep_histories: a.keep_histories, resources: shipped_resources(), on_point: None };
    if let Some(k) = a.point {
        let row = run_one(&sweep, k, &opts)?;
        println!("point {k}: {}", row.status);
        return Ok(());
    }
    let n = sweep.len();
    let bar = ProgressBar::with_draw_target(Some(n as u64), if std::io::stderr().is_terminal() { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() });
    bar.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} points, {msg} failed, {elapsed} elapsed, ETA {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    let failed = Arc::new(AtomicUsize::new(0));
    {
        let (bar, failed) = (bar.clone(), failed.clone());
        bar.set_message("0");
        opts.on_point = Some(Arc::new(move |r: &Row| {
            if r.is_error() || r.status.starts_with("diverged") {
                failed.fetch_add(1, Ordering::Relaxed);
            }
            bar.set_message(failed.load(Ordering::Relaxed).to_string());
            bar.inc(1);
        }));
    }
    let what = if sweep.description.is_empty() { String::new() } else { format!(" {}", sweep.description) };
    println!("{}:{what} ({n} points, {jobs} at once) -> {}", a.sweep.display(), a.out.display());
    let t0 = std::time::Instant::now();
    let rep = run_sweep(&sweep, &opts)?;
    bar.finish_and_clear();
    let errors = rep.rows.iter().filter(|r| r.is_error()).count();
    println!("{} points run, {} found finished, {} failed with an error, {:.1} s wall; table: {}", rep.ran, rep.skipped, errors, t0.elapsed().as_secs_f64(), rep.table.display());
    for r in rep.rows.iter().filter(|r| r.is_error()) {
        println!("  point {}: {}", r.point.index, r.status);
    }
    let mut rows = rep.rows;
    if let Some(tol) = a.refine {
        let extra = refine_sweep(&sweep, &rows, tol, &opts)?;
        println!("refinement: {} points in {}", extra.len(), a.out.join("refine.csv").display());
        rows.extend(extra);
    }
    print_boundary(&sweep, &rows);
    Ok(())
}

fn print_boundary(sweep: &Sweep, rows: &[Row]) {
    let env = Envelope::for_records(sweep.records);
    let wind = sweep.intensity_kind() == railbridge::scenario::sweep::IntensityKind::WindMean;
    let unit = if wind { "m/s" } else { "m/s²" };
    println!("running-safety boundary ({}), intensity in {unit}:", env.describe(sweep.records, !wind));
    let mut head = format!("  {:>9}", "km/h");
    for c in CRITERIA {
        head.push_str(&format!(" {:>12}", c.name));
    }
    println!("{head} {:>12}  controlling", "overall");
    let show = |l: Option<Limit>| match l {
        Some(Limit::At(x)) => format!("{x:.3}"),
        Some(Limit::Below(x)) => format!("< {x:.3}"),
        Some(Limit::Above(x)) => format!("> {x:.3}"),
        None => "-".into(),
    };
    for b in boundaries(rows, env) {
        let mut line = format!("  {:>9}", b.speed_kmh);
        for l in &b.criteria {
            line.push_str(&format!(" {:>12}", show(*l)));
        }
        println!("{line} {:>12}  {}", show(Some(b.overall)), b.controlling);
    }
}
