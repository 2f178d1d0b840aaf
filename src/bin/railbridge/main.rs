//! `railbridge`: the command-line front end.
use clap::{Parser, Subcommand};

mod contact_geometry;
mod cosim;
mod monolithic;
mod moving_load;
mod chart;
mod plot;
mod run;
mod signals;
mod sweep;

/// Lateral train–structure interaction: contact geometry, FMU co-simulation and case studies.
#[derive(Parser)]
#[command(name = "railbridge", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario end to end (the built-in default one without a file) and give the running-safety verdict.
    Run(run::RunArgs),
    /// Couple a train unit and a bridge unit (FMI 3.0 Co-Simulation) with strong or explicit coupling.
    Cosim(cosim::CosimArgs),
    /// The monolithic reference: the units' own train and bridge models solved as one system by Newton.
    Monolithic(monolithic::MonolithicArgs),
    /// A constant load crosses the span of a bridge unit; compares the midspan deflection with Frýba's series.
    MovingLoad(moving_load::MovingLoadArgs),
    /// Contact-geometry functions (contact points, angles, rolling radii, Hertz ellipses) of a wheelset
    /// settled on its track for a range of lateral shifts, and the EN 15302 equivalent conicity.
    ContactGeometry(contact_geometry::Args),
    /// Write a spectrum-compatible artificial accelerogram (EN 1998-1) as an input signal CSV.
    Accelerogram(signals::AccelerogramArgs),
    /// Write a Chinese-hat crosswind gust sampled at the cars and spans as an input signal CSV.
    Gust(signals::GustArgs),
    /// Run every point of a sweep file (speeds × intensities × records) in parallel and find the running-safety boundary.
    Sweep(sweep::SweepArgs),
    /// Draw the running-safety chart of a sweep's output directory (PNG, SVG, and its series as CSV).
    Chart(chart::ChartArgs),
    /// Plot time histories of a results file with the criterion limits (PNG, SVG, and the series as CSV).
    Plot(plot::PlotArgs),
}

/// The resources folder the CLI reads trains, bridges and tables from: `RAILBRIDGE_RESOURCES` when
/// set, else the repository's `resources/` this binary was built from (the units themselves read only
/// their own archive's `resources/`).
pub fn shipped_resources() -> std::path::PathBuf {
    match std::env::var_os("RAILBRIDGE_RESOURCES") {
        Some(p) if !p.is_empty() => std::path::PathBuf::from(p),
        _ => std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/resources")),
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    // Unpacked FMUs go with the process on Ctrl-C or a kill (SIGINT, SIGTERM, SIGHUP) too.
    if let Err(e) = railbridge::master::archive::remove_unpacked_on_signals() {
        eprintln!("warning: cannot watch for SIGINT/SIGTERM to remove unpacked FMUs on them: {e}");
    }
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Cosim(a) => cosim::run(a),
        Command::Monolithic(a) => monolithic::run(a),
        Command::MovingLoad(a) => moving_load::run(a),
        Command::ContactGeometry(args) => contact_geometry::run(&args),
        Command::Accelerogram(a) => signals::accelerogram(a),
        Command::Gust(a) => signals::gust(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Chart(a) => chart::run(a),
        Command::Plot(a) => plot::run(a),
    }
}
