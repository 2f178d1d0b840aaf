//! `railbridge run`: one scenario end to end (signals generated, units coupled, safety verdict).
use anyhow::Context;
use clap::Args;
use railbridge::master::coupling::CouplingOptions;
use railbridge::master::loader::stderr_sink;
use railbridge::master::system::{self, RunConfig};
use railbridge::scenario::{Scenario, DEFAULT_SCENARIO};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

/// Options of `railbridge run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML); the built-in default scenario (examples/default.toml) when absent.
    pub scenario: Option<PathBuf>,
    /// Directory for the generated signals and the results.
    #[arg(long, default_value = "out")]
    pub dir: PathBuf,
}

/// Limits of the running-safety criteria: Nadal 0.8 and Prud'homme 1.0 (EN 14363), wheel unloading
/// 0.9 (the seed paper's reference [23]).
pub const LIMITS: [(&str, f64); 3] = [("nadal", 0.8), ("prudhomme", 1.0), ("unloading", 0.9)];

/// Run the command.
pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let (scenario, label) = match &a.scenario {
        Some(p) => (Scenario::read(p)?, p.display().to_string()),
        None => (Scenario::parse(DEFAULT_SCENARIO, "examples/default.toml")?, "built-in default scenario".to_string()),
    };
    std::fs::create_dir_all(&a.dir).with_context(|| format!("creating {}", a.dir.display()))?;
    let resources = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/resources"));
    let length = scenario.train_length(&resources)?;
    let prep = scenario.prepare(&a.dir, length)?;
    println!("{label}: {}", scenario.description);
    let out = a.dir.join("results.csv");
    let tty = std::io::stderr().is_terminal();
    let cfg = RunConfig {
        train: scenario.train.unit.clone(),
        bridge: scenario.bridge.unit.clone(),
        set: prep.set,
        inputs: prep.inputs,
        connections: None,
        coupling: CouplingOptions {
            algorithm: scenario.run.algorithm.parse().map_err(anyhow::Error::msg)?,
            continue_on_divergence: scenario.run.continue_on_divergence,
            ..Default::default()
        },
        step: scenario.run.step,
        stop: prep.stop,
        record: vec![],
        output_interval: scenario.run.output_interval,
        out: out.clone(),
        log: stderr_sink(),
        progress: tty.then(|| {
            Arc::new(|t: f64, stop: f64, _: &railbridge::master::coupling::StepReport| eprint!("\r  t = {t:7.3} s / {stop:.3} s")) as Arc<dyn Fn(f64, f64, &railbridge::master::coupling::StepReport) + Send + Sync>
        }),
    };
    let t0 = std::time::Instant::now();
    let res = system::run(&cfg);
    if tty {
        eprintln!();
    }
    let s = match res {
        Ok(s) => s,
        Err((e, s)) => {
            if let Some(s) = s {
                println!("stopped at t = {:.4} s; results so far in {}", s.end_time, out.display());
            }
            return Err(e).context("coupled run");
        }
    };
    println!("simulated {:.3} s in {:.1} s wall ({} steps, {:.2} coupling iterations per step)", s.end_time, t0.elapsed().as_secs_f64(), s.steps, s.mean_iterations);
    if s.unconverged > 0 {
        println!("  warning: {} of {} steps ended without meeting the coupling tolerance (continue_on_divergence = true)", s.unconverged, s.steps);
    }
    let mut safe = true;
    for (kind, limit) in LIMITS {
        match s.extremes.iter().find(|e| e.name.ends_with(&format!(".{kind}"))) {
            Some(e) => {
                let ok = e.value <= limit;
                safe &= ok;
                println!("  {kind:10} {:7.3} (limit {limit}) {}  at t = {:.3} s on {}", e.value, if ok { "ok  " } else { "EXCEEDED" }, e.time, e.name);
            }
            None => println!("  {kind:10} not recorded"),
        }
    }
    println!("running safety: {}", if safe { "SAFE (every criterion within its limit)" } else { "UNSAFE (a criterion exceeds its limit)" });
    println!("results: {}", out.display());
    Ok(())
}
