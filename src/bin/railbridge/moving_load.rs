//! `railbridge moving-load`: a constant vertical load crosses the span of a bridge unit; the midspan
//! deflection is compared with Frýba's modal series for a simply supported Euler–Bernoulli beam.
use anyhow::{bail, Context};
use clap::Args;
use railbridge::master::loader::{stderr_sink, Fmu, FmuInstance};
use std::io::Write;
use std::path::PathBuf;

/// Options of `railbridge moving-load`.
#[derive(Args, Debug)]
pub struct MovingLoadArgs {
    /// The bridge unit.
    #[arg(long, default_value = "dist/bridge.fmu")]
    pub bridge: PathBuf,
    /// Running speed, km/h.
    #[arg(long, default_value_t = 300.0)]
    pub speed_kmh: f64,
    /// Total vertical load, N (half on each rail).
    #[arg(long, default_value_t = 100_000.0)]
    pub load: f64,
    /// Communication step, s.
    #[arg(long, default_value_t = 0.0005)]
    pub step: f64,
    /// Damping ratio of the span (0 for the comparison with the undamped series).
    #[arg(long, default_value_t = 0.0)]
    pub zeta: f64,
    /// Number of modes in the series.
    #[arg(long, default_value_t = 50)]
    pub modes: usize,
    /// Results CSV: time, position, FE and series midspan deflection.
    #[arg(long, default_value = "moving_load.csv")]
    pub out: PathBuf,
}

fn start_f64(fmu: &Fmu, name: &str) -> anyhow::Result<f64> {
    let v = fmu.description.variable(name).with_context(|| format!("{}: expected a parameter {name}", fmu.label()))?;
    v.start.as_deref().and_then(|s| s.parse().ok()).with_context(|| format!("{}: parameter {name} has no numeric start value", fmu.label()))
}

fn vr(fmu: &Fmu, name: &str) -> anyhow::Result<u32> {
    Ok(fmu.description.variable(name).with_context(|| format!("{}: expected a variable {name}", fmu.label()))?.vr)
}

/// Midspan deflection (positive down) of a simply supported beam under a force `p` entering at t = 0
/// with speed `v`, by the modal series, while the force is on the span.
pub fn fryba_midspan(p: f64, v: f64, l: f64, ei: f64, m: f64, t: f64, modes: usize) -> f64 {
    (1..=modes)
        .map(|j| {
            let jf = j as f64;
            let w = (jf * std::f64::consts::PI / l).powi(2) * (ei / m).sqrt();
            let om = jf * std::f64::consts::PI * v / l;
            2.0 * p / (m * l * (w * w - om * om)) * ((om * t).sin() - om / w * (w * t).sin()) * (jf * std::f64::consts::PI / 2.0).sin()
        })
        .sum()
}

/// Run the command.
pub fn run(a: MovingLoadArgs) -> anyhow::Result<()> {
    if !(a.speed_kmh > 0.0 && a.load.is_finite() && a.step > 0.0) {
        bail!("expected a positive --speed-kmh, a finite --load and a positive --step, got {} km/h, {} N, {} s", a.speed_kmh, a.load, a.step);
    }
    let fmu = Fmu::load(&a.bridge).with_context(|| format!("loading {} (build it with `cargo run --release -p fmu-build`)", a.bridge.display()))?;
    let (l, ei, m) = (start_f64(&fmu, "span.L")?, start_f64(&fmu, "span.EIy")?, start_f64(&fmu, "span.m")?);
    let v = a.speed_kmh / 3.6;
    let t_end = l / v;
    let mut inst: FmuInstance = fmu.instantiate("bridge", false, stderr_sink())?;
    inst.enter_initialization(0.0, Some(t_end + a.step), None)?;
    inst.set_f64(&[vr(&fmu, "span.zeta")?], &[a.zeta])?;
    // Every wheelset but the first stays far behind the span (off the structure: no load, zero output).
    let k_max = (1..).take_while(|k| fmu.description.variable(&format!("wheelset[{k}].x")).is_some()).count();
    for k in 2..=k_max {
        inst.set_f64(&[vr(&fmu, &format!("wheelset[{k}].x"))?], &[-1000.0])?;
    }
    let x_vr = vr(&fmu, "wheelset[1].x")?;
    let fz = [vr(&fmu, "wheelset[1].left.Fz")?, vr(&fmu, "wheelset[1].right.Fz")?];
    let uz_vr = vr(&fmu, "span[1].mid.uz")?;
    inst.set_f64(&[x_vr], &[0.0])?;
    inst.set_f64(&fz, &[-a.load / 2.0, -a.load / 2.0])?;
    inst.exit_initialization()?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(&a.out).with_context(|| format!("creating {}", a.out.display()))?);
    writeln!(w, "time,x,midspan_deflection_fe,midspan_deflection_series")?;
    let n = (t_end / a.step).floor() as usize;
    let (mut peak_fe, mut peak_series, mut max_diff) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..n {
        let t1 = (i + 1) as f64 * a.step;
        inst.set_f64(&[x_vr], &[v * t1])?;
        inst.do_step(i as f64 * a.step, a.step)?;
        let mut uz = [0.0];
        inst.get_f64(&[uz_vr], &mut uz)?;
        let fe = -uz[0];
        let series = fryba_midspan(a.load, v, l, ei, m, t1, a.modes);
        peak_fe = peak_fe.max(fe.abs());
        peak_series = peak_series.max(series.abs());
        max_diff = max_diff.max((fe - series).abs());
        writeln!(w, "{t1},{},{fe},{series}", v * t1)?;
    }
    w.flush()?;
    inst.terminate()?;
    let stat = a.load * l.powi(3) / (48.0 * ei);
    println!("moving load {:.0} kN at {} km/h over a {l} m span (EI = {ei:.4e} N·m², m = {m} kg/m, zeta = {})", a.load / 1e3, a.speed_kmh, a.zeta);
    println!("  peak midspan deflection, bridge unit    : {:.4} mm", peak_fe * 1e3);
    println!("  peak midspan deflection, Frýba series   : {:.4} mm ({} modes)", peak_series * 1e3, a.modes);
    println!("  difference of the peaks                 : {:+.3} %", 100.0 * (peak_fe - peak_series) / peak_series);
    println!("  largest difference over the crossing    : {:.3} % of the series peak", 100.0 * max_diff / peak_series);
    println!("  static deflection P·L³/(48EI)           : {:.4} mm (dynamic amplification {:.3})", stat * 1e3, peak_fe / stat);
    println!("  time history: {}", a.out.display());
    Ok(())
}
