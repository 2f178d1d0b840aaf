//! `railbridge contact-geometry`: contact-geometry functions of a wheelset on its track and the
//! equivalent conicity.

use anyhow::Context;
use railbridge::contact::{equivalent_conicity, ContactConfig, ContactModel, CreepLaw, RailSource, Side, WheelSource, WheelsetVelocity};
use railbridge::profile::FileConvention;
use std::io::Write;
use std::path::PathBuf;

/// Exact CSV header of the output (one row per contact point, SI units).
pub const HEADER: &str = "y,side,point,rail_y,wheel_y,contact_angle,rolling_radius,a,b,normal_force,penetration";

/// Options of `contact-geometry`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Wheel profile: `S1002` (analytic, EN 13715) or a two-column table file (mm).
    #[arg(long, default_value = "S1002")]
    pub wheel: String,
    /// Rail profile: `UIC60` (analytic, EN 13674-1) or a two-column table file (mm).
    #[arg(long, default_value = "UIC60")]
    pub rail: String,
    /// Column convention of profile files: `contact` (CONTACT / Manchester benchmark: z down, wheel
    /// lateral towards the flange, rail already canted) or `native` (wheel S, F; rail u, h up, upright).
    #[arg(long, default_value = "contact")]
    pub profile_convention: String,
    /// Rail inclination as a slope (1:40 = 0.025).
    #[arg(long, default_value_t = 0.025)]
    pub inclination: f64,
    /// Track gauge, m (measured 14 mm below the rail top).
    #[arg(long, default_value_t = 1.435)]
    pub gauge: f64,
    /// Wheel back-to-back distance, m.
    #[arg(long, default_value_t = 1.360)]
    pub back_to_back: f64,
    /// Nominal rolling radius, m.
    #[arg(long, default_value_t = 0.46)]
    pub r0: f64,
    /// Vertical load per wheel, N.
    #[arg(long, default_value_t = 10000.0)]
    pub load: f64,
    /// Yaw angle per metre of lateral shift, rad/m (the Manchester case uses 2.4).
    #[arg(long, default_value_t = 0.0)]
    pub yaw_per_y: f64,
    /// First lateral shift, m (left positive).
    #[arg(long, default_value_t = 0.0)]
    pub y_from: f64,
    /// Last lateral shift, m.
    #[arg(long, default_value_t = 0.010)]
    pub y_to: f64,
    /// Step of the lateral shift, m.
    #[arg(long, default_value_t = 0.0005)]
    pub y_step: f64,
    /// Output CSV file; standard output if absent.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn convention(s: &str) -> anyhow::Result<FileConvention> {
    match s.to_ascii_lowercase().as_str() {
        "contact" => Ok(FileConvention::Contact),
        "native" => Ok(FileConvention::Native),
        other => anyhow::bail!("--profile-convention: expected `contact` or `native` but got `{other}`"),
    }
}

/// Builds the contact configuration from the options.
pub fn config(args: &Args) -> anyhow::Result<ContactConfig> {
    let conv = convention(&args.profile_convention)?;
    let wheel = if args.wheel.eq_ignore_ascii_case("S1002") {
        WheelSource::S1002
    } else {
        WheelSource::File { path: PathBuf::from(&args.wheel), convention: conv, smoothing: 0.0 }
    };
    let rail = if args.rail.eq_ignore_ascii_case("UIC60") || args.rail.eq_ignore_ascii_case("60E1") {
        RailSource::Uic60
    } else {
        RailSource::File { path: PathBuf::from(&args.rail), convention: conv, smoothing: 0.0 }
    };
    Ok(ContactConfig {
        wheel,
        rail,
        inclination: args.inclination,
        gauge: args.gauge,
        back_to_back: args.back_to_back,
        r0: args.r0,
        creep_law: CreepLaw::None,
        ..Default::default()
    })
}

/// Writes the CSV rows for every lateral shift to `w` and returns the conicity summary text.
pub fn write_table(args: &Args, model: &ContactModel, w: &mut dyn Write) -> anyhow::Result<String> {
    if !(args.y_step > 0.0) || !args.y_from.is_finite() || !args.y_to.is_finite() {
        anyhow::bail!("--y-step must be positive and --y-from/--y-to finite (got step {} from {} to {})", args.y_step, args.y_from, args.y_to);
    }
    if !(args.load > 0.0) {
        anyhow::bail!("--load must be a positive force in N (got {})", args.load);
    }
    let vel = WheelsetVelocity { speed: 1.0, ..Default::default() };
    writeln!(w, "{HEADER}")?;
    let n = ((args.y_to - args.y_from) / args.y_step + 1e-9).floor() as i64;
    for k in 0..=n.max(0) {
        let y = args.y_from + k as f64 * args.y_step;
        let eq = model.settle(y, args.yaw_per_y * y, &vel, args.load, CreepLaw::None).with_context(|| format!("settling the wheelset at y = {y} m"))?;
        for side in Side::BOTH {
            for p in eq.contact.wheels[side.index()].points.iter().flatten() {
                writeln!(
                    w,
                    "{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                    y,
                    side.name(),
                    p.kind.name(),
                    p.rail_y,
                    p.wheel_y,
                    p.contact_angle,
                    p.rolling_radius,
                    p.a,
                    p.b,
                    p.normal_force,
                    p.penetration
                )?;
            }
        }
    }
    // EN 15302 equivalent conicity from the Δr function over ±6.5 mm, yaw 0.
    let ys: Vec<f64> = (-26..=26).map(|i| i as f64 * 0.25e-3).collect();
    let mut dr = Vec::with_capacity(ys.len());
    for &y in &ys {
        dr.push(model.rolling_radius_difference(y, 0.0, args.load).with_context(|| format!("Δr at y = {y} m"))?);
    }
    let mut summary = String::from("equivalent conicity (EN 15302 harmonic regression of the Δr function, yaw 0):\n");
    for amp_mm in 1..=6 {
        let c = equivalent_conicity(&ys, &dr, amp_mm as f64 * 1e-3).context("conicity")?;
        summary.push_str(&format!("  amplitude {amp_mm} mm: tan γe = {c:.4}\n"));
    }
    Ok(summary)
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    run_profiles(args).with_context(|| format!("contact geometry of wheel {} on rail {}", args.wheel, args.rail))
}

fn run_profiles(args: &Args) -> anyhow::Result<()> {
    let cfg = config(args)?;
    let model = ContactModel::new(&cfg).context("building the contact model")?;
    match &args.out {
        Some(path) => {
            let mut f = std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?);
            let summary = write_table(args, &model, &mut f)?;
            f.flush()?;
            print!("{summary}");
            println!("wrote {}", path.display());
        }
        None => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            let summary = write_table(args, &model, &mut lock)?;
            eprint!("{summary}");
        }
    }
    Ok(())
}
