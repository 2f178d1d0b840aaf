//! `railbridge run`: one scenario end to end (signals generated, units coupled, safety verdict), and
//! the default plot of its criteria beside its results.
use anyhow::Context;
use clap::Args;
use railbridge::master::coupling::StepReport;
use railbridge::master::loader::stderr_sink;
use railbridge::run::scenario::{run_scenario, PointError, PointOptions, PointOutcome, ProgressFn};
use crate::shipped_resources;
use railbridge::scenario::{Scenario, DEFAULT_SCENARIO};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

/// Options of `railbridge run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML); the built-in default scenario (examples/default.toml) when absent.
    pub scenario: Option<PathBuf>,
    /// Directory for the generated signals, the results and the plot.
    #[arg(long = "out", alias = "dir", default_value = "out")]
    pub out: PathBuf,
    /// Do not write the default plot (plot.png, plot.svg, plot.csv).
    #[arg(long)]
    pub no_plot: bool,
}

/// Run the command.
pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let (scenario, label) = match &a.scenario {
        Some(p) => (Scenario::read(p)?, p.display().to_string()),
        None => (Scenario::parse(DEFAULT_SCENARIO, "examples/default.toml")?, "built-in default scenario".to_string()),
    };
    println!("{label}: {}", scenario.description);
    let tty = std::io::stderr().is_terminal();
    let progress: Option<ProgressFn> = tty.then(|| Arc::new(|t: f64, stop: f64, _: &StepReport| eprint!("\r  t = {t:7.3} s / {stop:.3} s")) as ProgressFn);
    let opts = PointOptions { resources: shipped_resources(), log: stderr_sink(), progress };
    let res = run_scenario(&scenario, &a.out, &opts);
    if tty {
        eprintln!();
    }
    let o = match res {
        Ok(o) => o,
        Err(PointError::Run { error, outcome }) => {
            if let Some(o) = outcome {
                println!("stopped at t = {:.4} s; results so far in {}", o.end_time, o.results.display());
            }
            return Err(error).context("coupled run");
        }
        Err(e) => return Err(e).with_context(|| format!("preparing {label} in {}", a.out.display())),
    };
    report(&o);
    if !a.no_plot {
        let signals: Vec<String> = o.criteria.iter().filter(|c| !c.signal.is_empty()).map(|c| c.signal.clone()).collect();
        if !signals.is_empty() {
            let files = railbridge::run::chart::plot(&o.results, &signals, &a.out.join("plot")).context("default plot")?;
            println!("plot: {}", files[0].display());
        }
    }
    Ok(())
}

fn report(o: &PointOutcome) {
    println!("simulated {:.3} s in {:.1} s wall ({} steps, {:.2} coupling iterations per step)", o.end_time, o.wall, o.steps, o.mean_iterations);
    if o.unconverged > 0 {
        println!("  warning: {} of {} steps ended without meeting the coupling tolerance (continue_on_divergence = true)", o.unconverged, o.steps);
    }
    for c in &o.criteria {
        let (kind, limit) = (c.criterion.name, c.criterion.limit);
        if c.signal.is_empty() {
            println!("  {kind:10} not recorded");
        } else {
            println!("  {kind:10} {:7.3} (limit {limit}) {}  at t = {:.3} s on {}", c.value, if c.exceeded() { "EXCEEDED" } else { "ok  " }, c.time, c.signal);
        }
    }
    let derailed = matches!(o.status, railbridge::run::scenario::Status::Derailed(_));
    let safe = o.criteria.iter().all(|c| !c.exceeded()) && !derailed;
    println!("running safety: {}", if derailed { "UNSAFE (derailed)" } else if safe { "SAFE (every criterion within its limit)" } else { "UNSAFE (a criterion exceeds its limit)" });
    if let railbridge::run::scenario::Status::Derailed(d) = &o.status {
        println!("  {d}");
    }
    println!("results: {}", o.results.display());
}
