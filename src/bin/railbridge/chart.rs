//! `railbridge chart`: the running-safety chart of a sweep's results as PNG and SVG.
use clap::Args;
use std::path::PathBuf;

/// Options of `railbridge chart`.
#[derive(Args, Debug)]
pub struct ChartArgs {
    /// Output directory of `railbridge sweep` (or of the dask runner): its points.csv (and refine.csv).
    pub dir: PathBuf,
}

/// Run the command.
pub fn run(a: ChartArgs) -> anyhow::Result<()> {
    for f in railbridge::run::chart::chart(&a.dir)? {
        println!("{}", f.display());
    }
    Ok(())
}
