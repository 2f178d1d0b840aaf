//! `railbridge monolithic`: the monolithic reference on the units' own models, with the options and
//! outputs of `cosim` where they apply.
use clap::Args;
use railbridge::monolithic::MonolithicOptions;
use railbridge::run::monolithic::{run_monolithic, MonolithicConfig};
use railbridge::run::signal::parse_set;
use railbridge::run::{DriveConfig, Progress, RunSummary, StepReport};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

/// Options of `railbridge monolithic`.
#[derive(Args, Debug)]
pub struct MonolithicArgs {
    /// Start value NAME=VALUE of a train or bridge parameter (the units' names: train.file, speed,
    /// x_start, irregularity.peak, bridge.file, ...), set on whichever unit declares NAME.
    #[arg(long = "set", value_parser = parse_set)]
    pub set: Vec<(String, String)>,
    /// Input signal CSV (header time,<input names>): ground.ay, ground.az, car[i].wind.u, span[j].wind.u.
    #[arg(long = "input")]
    pub inputs: Vec<PathBuf>,
    /// The units' resources folder (trains, bridges, contact and aerodynamic tables).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/resources"))]
    pub resources: PathBuf,
    /// Time step, s (the units' communication step).
    #[arg(long, default_value_t = 0.001)]
    pub step: f64,
    /// Stop time, s.
    #[arg(long, default_value_t = 1.0)]
    pub stop: f64,
    /// Run-in, s: start this long before t = 0 (the train `speed · run_in` further back, the signals
    /// read from the start time) and record from t = 0. 0: a static start at `x_start`.
    #[arg(long, default_value_t = 0.0)]
    pub run_in: f64,
    /// Newton tolerance on every contact-force component, N.
    #[arg(long, default_value_t = 1.0)]
    pub tolerance: f64,
    /// Maximum Newton iterations per step.
    #[arg(long, default_value_t = 20)]
    pub max_iterations: usize,
    /// Keep the Jacobian over steps while Newton converges within this many iterations (0: rebuild at every step).
    #[arg(long, default_value_t = 8)]
    pub reuse_iterations: usize,
    /// Go on with the best iterate and a warning when a step does not converge, instead of stopping.
    #[arg(long)]
    pub continue_on_divergence: bool,
    #[command(flatten)]
    pub predictor: crate::cosim::PredictorArgs,
    #[command(flatten)]
    pub output: crate::cosim::OutputArgs,
    /// Threads the train steps its cars on (the train's `threads`): 0, the default, one per core; 1
    /// the calling thread alone. Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Run the command.
pub fn run(a: MonolithicArgs) -> anyhow::Result<()> {
    let tty = std::io::stderr().is_terminal();
    let cfg = MonolithicConfig {
        resources: a.resources.clone(),
        options: MonolithicOptions { tolerance: a.tolerance, max_iterations: a.max_iterations, reuse_iterations: a.reuse_iterations, continue_on_divergence: a.continue_on_divergence, predictor_lags: a.predictor.predictor_lags, predictor_window: a.predictor.predictor_window, ..Default::default() },
        run: DriveConfig {
            set: crate::cosim::with_threads(a.set, a.threads),
            inputs: a.inputs,
            step: a.step,
            stop: a.stop,
        run_in: a.run_in,
            record: a.output.record,
            output_interval: a.output.output_interval,
            out: a.output.out.clone(),
            progress: tty.then(|| Arc::new(|t: f64, stop: f64, _: &StepReport| eprint!("\r  t = {t:8.4} s / {stop} s  ({:5.1} %)", 100.0 * t / stop)) as Progress),
        },
    };
    let result = run_monolithic(&cfg);
    if tty {
        eprintln!();
    }
    let print = |s: &RunSummary| {
        println!("steps {}  Newton iterations per step: mean {:.2}, max {}  Jacobians built {}  unconverged steps {}", s.steps, s.mean_iterations, s.max_iterations, s.jacobians, s.unconverged);
        println!(
            "wall time {:.3} s: train {:.3} s, structure {:.3} s, solver {:.3} s ({:.3} s per simulated second)",
            s.total_wall,
            s.wall.first,
            s.wall.second,
            s.wall.master,
            if s.end_time > 0.0 { s.total_wall / s.end_time } else { 0.0 }
        );
        crate::cosim::print_extremes(&s.extremes);
    };
    crate::cosim::finish(result, print, |s| s.end_time, &a.output.out, || "monolithic run".to_string())
}
