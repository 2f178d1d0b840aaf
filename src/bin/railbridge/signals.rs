//! `railbridge accelerogram` and `railbridge gust`: input signals for a coupled run, as CSV files with
//! the header `time,<input names>` that `railbridge cosim --input` reads.
use anyhow::{bail, Context};
use clap::Args;
use railbridge::loads::seismic::{generate, AccelerogramSpec, ElasticSpectrum};
use railbridge::loads::wind::ChineseHat;
use std::io::Write;
use std::path::PathBuf;

/// Options of `railbridge accelerogram`.
#[derive(Args, Debug)]
pub struct AccelerogramArgs {
    /// Design ground acceleration a_g, m/s² (the seed study's return periods 95/150/225/310 years:
    /// 0.862/1.050/1.250/1.420). Overridden by --return-period.
    #[arg(long, default_value_t = 1.42)]
    pub ag: f64,
    /// Return period of the seed study (95, 150, 225 or 310 years), which sets a_g.
    #[arg(long)]
    pub return_period: Option<u32>,
    /// EN 1998-1 spectrum type (1 or 2), ground type A, recommended values.
    #[arg(long, default_value_t = 1)]
    pub spectrum_type: u8,
    /// Duration, s.
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Time step, s (content up to 1/(10·dt), so that the spectrum does not depend on how the samples
    /// are read).
    #[arg(long, default_value_t = 0.0025)]
    pub dt: f64,
    /// Seed of the random phases.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Direction: y (lateral, ground.ay) or z (vertical, ground.az).
    #[arg(long, default_value = "y")]
    pub direction: String,
    /// Delay before the record starts (zeros), s: lets the train reach the bridge first.
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
    /// Output CSV.
    #[arg(long, default_value = "accelerogram.csv")]
    pub out: PathBuf,
}

/// Run `railbridge accelerogram`.
pub fn accelerogram(a: AccelerogramArgs) -> anyhow::Result<()> {
    let ag = match a.return_period {
        None => a.ag,
        Some(95) => 0.862,
        Some(150) => 1.050,
        Some(225) => 1.250,
        Some(310) => 1.420,
        Some(t) => bail!("--return-period: expected 95, 150, 225 or 310 (years) but got {t}; give --ag instead"),
    };
    let spectrum = match a.spectrum_type {
        1 => ElasticSpectrum::type1_ground_a(ag),
        2 => ElasticSpectrum::type2_ground_a(ag),
        t => bail!("--spectrum-type: expected 1 or 2 but got {t}"),
    };
    let column = match a.direction.as_str() {
        "y" => "ground.ay",
        "z" => "ground.az",
        d => bail!("--direction: expected y or z but got {d}"),
    };
    if !(a.delay >= 0.0 && a.delay.is_finite()) {
        bail!("--delay: expected a time ≥ 0 s but got {}", a.delay);
    }
    let spec = AccelerogramSpec { duration: a.duration, dt: a.dt, ..AccelerogramSpec::new(spectrum, a.seed) };
    let rec = generate(&spec)?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(&a.out).with_context(|| format!("creating {}", a.out.display()))?);
    writeln!(w, "time,{column}")?;
    if a.delay > 0.0 {
        writeln!(w, "0,0")?;
    }
    for (i, v) in rec.acc.iter().enumerate() {
        writeln!(w, "{},{v}", a.delay + i as f64 * rec.dt)?;
    }
    w.flush()?;
    let (lo, hi) = rec.ratio_range();
    println!("EN 1998-1 type {} spectrum, ground A, a_g = {ag} m/s², seed {}", a.spectrum_type, a.seed);
    println!("  PGA {:.3} m/s²; response spectrum / target between {lo:.3} and {hi:.3} for T = {}–{} s", rec.pga(), spec.period_range.0, spec.period_range.1);
    let (v, d) = rec.final_velocity_displacement();
    println!("  final ground velocity {v:.2e} m/s, displacement {d:.2e} m");
    println!("  written: {} ({column})", a.out.display());
    Ok(())
}

/// Options of `railbridge gust`.
#[derive(Args, Debug)]
pub struct GustArgs {
    /// Mean wind speed ū normal to the track, m/s.
    #[arg(long, default_value_t = 20.0)]
    pub mean: f64,
    /// Train speed, km/h.
    #[arg(long, default_value_t = 350.0)]
    pub speed_kmh: f64,
    /// Position of the first wheelset at t = 0, m (negative: before the bridge).
    #[arg(long, default_value_t = -50.0)]
    pub x_start: f64,
    /// Number of cars (inputs car[1..].wind.u).
    #[arg(long, default_value_t = 4)]
    pub cars: usize,
    /// Distance between car centres, m; car 1's centre is half of it behind the first wheelset.
    #[arg(long, default_value_t = 25.0)]
    pub car_spacing: f64,
    /// Span lengths, m, comma separated (inputs span[1..].wind.u at their midpoints).
    #[arg(long, default_value = "98,190,190,98", value_delimiter = ',')]
    pub spans: Vec<f64>,
    /// Span at whose midpoint the gust peaks (1-based).
    #[arg(long, default_value_t = 3)]
    pub peak_span: usize,
    /// Spatial decay length of the gust, m.
    #[arg(long, default_value_t = 150.0)]
    pub decay_length: f64,
    /// Temporal decay constant of the gust, s (default: none, the gust is frozen in time).
    #[arg(long, default_value_t = f64::INFINITY)]
    pub decay_time: f64,
    /// Ramp time of the wind (mean and gust) when the train enters and leaves the bridge, s.
    #[arg(long, default_value_t = 1.0)]
    pub ramp: f64,
    /// Time step of the signal, s.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Output CSV.
    #[arg(long, default_value = "wind.csv")]
    pub out: PathBuf,
}

/// Run `railbridge gust`.
pub fn gust(a: GustArgs) -> anyhow::Result<()> {
    let v = a.speed_kmh / 3.6;
    if !(v > 0.0) || a.cars == 0 || a.spans.is_empty() || a.spans.iter().any(|l| !(*l > 0.0)) {
        bail!("expected a positive --speed-kmh, at least one car and positive span lengths, got {} km/h, {} cars, spans {:?}", a.speed_kmh, a.cars, a.spans);
    }
    if a.peak_span == 0 || a.peak_span > a.spans.len() {
        bail!("--peak-span: expected 1..={} but got {}", a.spans.len(), a.peak_span);
    }
    let mids: Vec<f64> = a.spans.iter().scan(0.0, |x0, l| {
        let m = *x0 + l / 2.0;
        *x0 += l;
        Some(m)
    }).collect();
    let length: f64 = a.spans.iter().sum();
    let car_x = |c: usize, t: f64| a.x_start - (c as f64 - 0.5) * a.car_spacing + v * t;
    let peak_x = mids[a.peak_span - 1];
    let peak_t = (peak_x - car_x(1, 0.0)) / v;
    let t_enter = (0.0 - a.x_start) / v;
    let t_leave = (length - car_x(a.cars, 0.0) + 0.5 * a.car_spacing) / v;
    let gust = ChineseHat {
        decay_length: a.decay_length,
        decay_time: a.decay_time,
        ramp_in: (t_enter, t_enter + a.ramp),
        ramp_out: (t_leave, t_leave + a.ramp),
        ..ChineseHat::new(a.mean, peak_x, peak_t)
    };
    gust.validate()?;
    let stop = t_leave + a.ramp;
    let mut w = std::io::BufWriter::new(std::fs::File::create(&a.out).with_context(|| format!("creating {}", a.out.display()))?);
    write!(w, "time")?;
    for c in 1..=a.cars {
        write!(w, ",car[{c}].wind.u")?;
    }
    for j in 1..=a.spans.len() {
        write!(w, ",span[{j}].wind.u")?;
    }
    writeln!(w)?;
    let n = (stop / a.dt).ceil() as usize;
    for i in 0..=n {
        let t = i as f64 * a.dt;
        write!(w, "{t}")?;
        for c in 1..=a.cars {
            write!(w, ",{}", gust.speed(car_x(c, t), t))?;
        }
        for m in &mids {
            write!(w, ",{}", gust.speed(*m, t))?;
        }
        writeln!(w)?;
    }
    w.flush()?;
    println!("Chinese-hat gust: mean {} m/s, peak {:.1} m/s at x = {peak_x} m, t = {peak_t:.3} s (car 1 there)", a.mean, gust.peak());
    println!("  wind from t = {t_enter:.3} s (train enters) to {t_leave:.3} s (train has left), ramps of {} s", a.ramp);
    println!("  written: {} ({} cars, {} spans, until t = {stop:.3} s)", a.out.display(), a.cars, a.spans.len());
    Ok(())
}
