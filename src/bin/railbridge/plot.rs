//! `railbridge plot`: time histories of one or more results files as PNG and SVG, with the criterion
//! limits; several files are drawn over each other, one line per file.
use anyhow::bail;
use clap::Args;
use std::path::PathBuf;

/// Options of `railbridge plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Results file (CSV with a `time` column) of `run`, `cosim`, `monolithic` or a sweep point; give
    /// several to draw them over each other.
    #[arg(required = true)]
    pub results: Vec<PathBuf>,
    /// Signal to plot: a column name or its ending (`wheelset[2].left.nadal`); repeat for several
    /// panels. `wheelset[k].left.unloading` (or `.right`) is the wheel's own unloading 1 − Q/Q0, derived
    /// from its vertical force and `train.Q0` when the file has no such column.
    #[arg(long = "signal", required = true)]
    pub signals: Vec<String>,
    /// Legend label of each results file, in order (default: the file's path); with several files.
    #[arg(long = "label")]
    pub labels: Vec<String>,
    /// Title above the panels (with several files).
    #[arg(long)]
    pub title: Option<String>,
    /// Output files without extension (default: the first results file's, `_plot` appended).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run the command.
pub fn run(a: PlotArgs) -> anyhow::Result<()> {
    let first = &a.results[0];
    let stem = a.out.clone().unwrap_or_else(|| {
        let name = first.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "results".into());
        first.with_file_name(format!("{name}_plot"))
    });
    if !a.labels.is_empty() && a.labels.len() != a.results.len() {
        bail!("--label: expected one label per results file ({} files), got {}", a.results.len(), a.labels.len());
    }
    let files = if a.results.len() == 1 && a.labels.is_empty() && a.title.is_none() {
        railbridge::run::chart::plot(first, &a.signals, &stem)?
    } else {
        let runs: Vec<(PathBuf, String)> = a.results.iter().enumerate().map(|(i, p)| (p.clone(), a.labels.get(i).cloned().unwrap_or_else(|| p.display().to_string()))).collect();
        railbridge::run::chart::plot_runs(&runs, &a.signals, a.title.as_deref(), &stem)?
    };
    for f in files {
        println!("{}", f.display());
    }
    Ok(())
}
