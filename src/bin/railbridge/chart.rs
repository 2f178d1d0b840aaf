//! `railbridge chart`: the running-safety charts of a sweep's results as PNG and SVG: the overall one
//! and one per criterion, and the four side by side.
use anyhow::bail;
use clap::Args;
use std::path::PathBuf;

/// Options of `railbridge chart`.
#[derive(Args, Debug)]
pub struct ChartArgs {
    /// Output directory of `railbridge sweep` (or of the dask runner): its points.csv (and
    /// refine.csv); or a results table itself (a CSV in the format of points.csv).
    pub dir: PathBuf,
    /// Where to write the charts (default: the directory; for a table, its folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run the command.
pub fn run(a: ChartArgs) -> anyhow::Result<()> {
    let files = if a.dir.is_dir() {
        let data = railbridge::run::chart::ChartData::read(&a.dir)?;
        railbridge::run::chart::write_charts(&data, a.out.as_deref().unwrap_or(&a.dir))?
    } else if a.dir.is_file() {
        let out = a.out.clone().unwrap_or_else(|| a.dir.parent().map(|p| if p.as_os_str().is_empty() { PathBuf::from(".") } else { p.to_path_buf() }).unwrap_or_else(|| PathBuf::from(".")));
        railbridge::run::chart::chart_table(&a.dir, &out)?
    } else {
        bail!("{}: expected a sweep's output directory (with points.csv) or a results table, found nothing there", a.dir.display());
    };
    for f in files {
        println!("{}", f.display());
    }
    Ok(())
}
