//! `railbridge plot`: time histories of a results file as PNG and SVG, with the criterion limits.
use clap::Args;
use std::path::PathBuf;

/// Options of `railbridge plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Results file (CSV with a `time` column) of `run`, `cosim`, `monolithic` or a sweep point.
    pub results: PathBuf,
    /// Signal to plot: a column name or its ending (`wheelset[2].left.nadal`); repeat for several panels.
    #[arg(long = "signal", required = true)]
    pub signals: Vec<String>,
    /// Output files without extension (default: the results file's, `_plot` appended).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run the command.
pub fn run(a: PlotArgs) -> anyhow::Result<()> {
    let stem = a.out.clone().unwrap_or_else(|| {
        let name = a.results.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "results".into());
        a.results.with_file_name(format!("{name}_plot"))
    });
    for f in railbridge::run::chart::plot(&a.results, &a.signals, &stem)? {
        println!("{}", f.display());
    }
    Ok(())
}
