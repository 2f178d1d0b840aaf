//! `railbridge cosim`: couple a train unit and a bridge unit.
use anyhow::Context;
use clap::Args;
use railbridge::master::coupling::{Algorithm, CouplingOptions};
use railbridge::master::loader::stderr_sink;
use railbridge::run::cosim::{self, RunConfig};
use railbridge::run::signal::parse_set;
use railbridge::run::{Progress, RunSummary, StepReport};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

/// Options of `railbridge cosim`.
#[derive(Args, Debug)]
pub struct CosimArgs {
    /// The train unit (FMI 3.0 Co-Simulation), e.g. dist/train.fmu.
    #[arg(long)]
    pub train: PathBuf,
    /// The structure unit: any FMI 3.0 Co-Simulation unit that meets the coupling interface.
    #[arg(long)]
    pub bridge: PathBuf,
    /// Start value NAME=VALUE, set on whichever unit declares NAME (both if both do).
    #[arg(long = "set", value_parser = parse_set)]
    pub set: Vec<(String, String)>,
    /// Input signal CSV (header time,<input names>), e.g. a ground acceleration.
    #[arg(long = "input")]
    pub inputs: Vec<PathBuf>,
    /// Explicit connection file (TOML, [[connection]] from = "train.X", to = "bridge.X");
    /// by default outputs feed inputs of the same name.
    #[arg(long)]
    pub connections: Option<PathBuf>,
    /// Coupling algorithm: iqn-ils, iqn-imvj, aitken, relaxation, gauss-seidel or jacobi.
    #[arg(long, default_value = "iqn-ils")]
    pub algorithm: Algorithm,
    /// Communication step, s.
    #[arg(long, default_value_t = 0.001)]
    pub step: f64,
    /// Stop time, s.
    #[arg(long, default_value_t = 1.0)]
    pub stop: f64,
    /// Run-in, s: start this long before t = 0 (the train `speed · run_in` further back, the signals
    /// read from the start time) and record from t = 0. 0: a static start at `x_start`.
    #[arg(long, default_value_t = 0.0)]
    pub run_in: f64,
    /// Relative interface tolerance.
    #[arg(long, default_value_t = 1e-6)]
    pub rel_tol: f64,
    /// Absolute interface tolerance for every variable (m, rad, m/s, rad/s); by default per quantity:
    /// 1e-8 m for displacements, 2e-7 rad for rail rotations, 1e-4 m/s for velocities, 2e-3 rad/s for
    /// roll rates (equivalent contact-point movements; see the master's documentation).
    #[arg(long)]
    pub abs_tol: Option<f64>,
    /// Maximum coupling iterations per step.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Relaxation factor (constant relaxation; first factor of Aitken and IQN-ILS).
    #[arg(long, default_value_t = 0.5)]
    pub omega: f64,
    /// IQN-ILS: past time steps reused.
    #[arg(long, default_value_t = 16)]
    pub reuse: usize,
    /// IQN-ILS: QR filter threshold (a secant column is dropped when its part orthogonal to the newer
    /// ones is below this fraction of its norm).
    #[arg(long, default_value_t = 0.1)]
    pub filter: f64,
    #[command(flatten)]
    pub predictor: PredictorArgs,
    /// IQN-ILS, IQN-IMVJ: one secant least-squares problem for the whole interface instead of one per
    /// wheelset.
    #[arg(long)]
    pub no_blocks: bool,
    /// Implicit algorithms: make the bridge's save and first step of each step on a second thread
    /// while the train makes its first iteration (`on`), or call the units one after the other only
    /// (`off`, the default: faster on the Alverca crossings on two cores; the results agree within
    /// the coupling tolerance).
    #[arg(long, value_enum, default_value_t = Overlap::Off)]
    pub overlap: Overlap,
    /// Go on with a warning when a step does not converge, instead of stopping.
    #[arg(long)]
    pub continue_on_divergence: bool,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Threads the train steps its cars on (the train unit's `threads`): 0, the default, one per
    /// core; 1 steps them on the calling thread alone (the unit's own default, for a master that
    /// runs many units side by side). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// The `--set` list with the train's `threads` (`--threads`) added, unless `--set` gives it.
pub fn with_threads(mut set: Vec<(String, String)>, threads: usize) -> Vec<(String, String)> {
    if !set.iter().any(|(k, _)| k == "threads" || k == "train.threads") {
        set.push(("threads".to_string(), threads.to_string()));
    }
    set
}

/// The predictor options of `cosim` and `monolithic`.
#[derive(Args, Debug)]
pub struct PredictorArgs {
    /// Predictor: lags of the model fitted to the interface's last steps (0: linear extrapolation).
    #[arg(long, default_value_t = 16)]
    pub predictor_lags: usize,
    /// Predictor: past steps the model is fitted over.
    #[arg(long, default_value_t = 40)]
    pub predictor_window: usize,
}

/// `--overlap`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overlap {
    /// The bridge's costly part beside the train's first iteration.
    On,
    /// The units one after the other.
    Off,
}

/// The recording options of `cosim` and `monolithic`.
#[derive(Args, Debug)]
pub struct OutputArgs {
    /// Variables to record (unit.name or a name); every output of both units when none is given.
    #[arg(long = "record")]
    pub record: Vec<String>,
    /// Recording interval, s (0: every step).
    #[arg(long, default_value_t = 0.0)]
    pub output_interval: f64,
    /// Results CSV.
    #[arg(long, default_value = "results.csv")]
    pub out: PathBuf,
}

/// The end of a run command: its summary printed (after a failure too, with what the results file
/// kept), and its error with `what` as the context.
pub fn finish<S, E: std::error::Error + Send + Sync + 'static>(
    result: Result<S, (E, Option<S>)>,
    print: impl Fn(&S),
    end_time: impl Fn(&S) -> f64,
    out: &std::path::Path,
    what: impl FnOnce() -> String,
) -> anyhow::Result<()> {
    match result {
        Ok(s) => {
            print(&s);
            println!("results: {}", out.display());
            Ok(())
        }
        Err((e, s)) => {
            if let Some(s) = s {
                print(&s);
                println!("results up to t = {:.4} s kept in {}", end_time(&s), out.display());
            }
            Err(e).with_context(what)
        }
    }
}

/// Print the largest safety factors of a run, with where and when.
pub fn print_extremes(extremes: &[railbridge::run::record::Extreme]) {
    for e in extremes {
        println!("largest {:32} {:8.4} at t = {:.4} s", e.name, e.value, e.time);
    }
}

/// Run the command.
pub fn run(a: CosimArgs) -> anyhow::Result<()> {
    let coupling = CouplingOptions {
        algorithm: a.algorithm,
        rel_tol: a.rel_tol,
        abs_tol: a.abs_tol.into_iter().collect(),
        max_iterations: a.max_iterations,
        omega: a.omega,
        reuse_steps: a.reuse,
        filter: a.filter,
        continue_on_divergence: a.continue_on_divergence,
        predictor_lags: a.predictor.predictor_lags,
        predictor_window: a.predictor.predictor_window,
        block_by_wheelset: !a.no_blocks,
        overlap: a.overlap == Overlap::On,
    };
    let tty = std::io::stderr().is_terminal();
    let cfg = RunConfig {
        train: a.train.clone(),
        bridge: a.bridge.clone(),
        set: with_threads(a.set, a.threads),
        inputs: a.inputs,
        connections: a.connections,
        coupling,
        step: a.step,
        stop: a.stop,
        run_in: a.run_in,
        record: a.output.record,
        output_interval: a.output.output_interval,
        out: a.output.out.clone(),
        log: stderr_sink(),
        progress: tty.then(|| {
            Arc::new(move |t: f64, stop: f64, rep: &StepReport| {
                eprint!("\r  t = {t:8.4} s / {stop} s  ({:5.1} %)  iterations {:3}", 100.0 * t / stop, rep.iterations);
            }) as Progress
        }),
    };
    let result = cosim::run(&cfg);
    if tty {
        eprintln!();
    }
    let print = |s: &RunSummary| {
        if !s.unconnected.is_empty() {
            println!("unconnected inputs (kept at their start values): {}", s.unconnected.join(", "));
        }
        println!("steps {}  iterations per step: mean {:.2}, max {}  unconverged steps {}", s.steps, s.mean_iterations, s.max_iterations, s.unconverged);
        println!(
            "wall time: train {:.3} s, bridge {:.3} s ({:.3} s of it alongside the train, which then waited {:.3} s), master {:.3} s",
            s.wall.first, s.wall.second, s.wall.alongside, s.wall.waited, s.wall.master
        );
        print_extremes(&s.extremes);
    };
    finish(result, print, |s| s.end_time, &a.output.out, || format!("co-simulation of {} with {}", a.train.display(), a.bridge.display()))
}
