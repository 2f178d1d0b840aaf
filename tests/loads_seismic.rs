//! Generated accelerograms: their response spectrum must not depend on how the samples are read
//! between sampling instants (linearly, as the run's signal reader does, or band-limited, as the
//! samples of a band-limited signal imply), and they must stay compatible with the EN 1998-1 target.

use railbridge::loads::seismic::{generate, response_spectrum, AccelerogramSpec, ElasticSpectrum};

/// Band-limited (Whittaker–Shannon) reading of `acc` sampled at `dt`, evaluated `factor` times per
/// sample: x(t) = Σ_n x_n·sinc((t − n·dt)/dt), summed over every sample (no truncated kernel).
fn band_limited(acc: &[f64], factor: usize) -> Vec<f64> {
    let n = acc.len();
    let mut out = Vec::with_capacity((n - 1) * factor + 1);
    for m in 0..n - 1 {
        out.push(acc[m]);
        for k in 1..factor {
            let frac = k as f64 / factor as f64;
            // sinc(frac + m − j) = (−1)^(m−j)·sin(π·frac)/(π·(frac + m − j)).
            let s = (std::f64::consts::PI * frac).sin() / std::f64::consts::PI;
            let mut sum = 0.0;
            for (j, &x) in acc.iter().enumerate() {
                let d = frac + m as f64 - j as f64;
                let sign = if (m + j) % 2 == 0 { 1.0 } else { -1.0 };
                sum += sign * x * s / d;
            }
            out.push(sum);
        }
    }
    out.push(acc[n - 1]);
    out
}

/// Smallest and largest ratio of the band-limited to the linear reading's spectrum, and of the
/// band-limited reading's spectrum to the target, over the record's checked periods (0.04–3 s).
fn spread(spec: &AccelerogramSpec) -> [f64; 4] {
    let rec = generate(spec).unwrap();
    let factor = 8;
    let fine = band_limited(&rec.acc, factor);
    let lin = response_spectrum(&rec.acc, rec.dt, &rec.periods, spec.spectrum.xi);
    let bl = response_spectrum(&fine, rec.dt / factor as f64, &rec.periods, spec.spectrum.xi);
    let mut r = [f64::INFINITY, 0.0, f64::INFINITY, 0.0];
    for ((b, l), t) in bl.iter().zip(&lin).zip(&rec.target) {
        r = [r[0].min(b / l), r[1].max(b / l), r[2].min(b / t), r[3].max(b / t)];
    }
    r
}

/// The seed paper's strongest event, T = 310 years (a_g = 1.42 m/s², type 1, ground A), three seeds:
/// the spectrum read band-limited agrees with the spectrum read linearly within 2 % at every period
/// from 0.04 to 3 s (measured: at most 1.2 %; the former records at 0.01 s with content up to
/// 0.8 × Nyquist differed by up to 23.5 % for these seeds), and the band-limited reading stays
/// within the ±25 % single-record band around the EN 1998-1 target (measured 0.847–1.137).
#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
fn spectrum_does_not_depend_on_how_the_samples_are_read() {
    for seed in 1..=3u64 {
        let spec = AccelerogramSpec::new(ElasticSpectrum::type1_ground_a(1.42), seed);
        let [lo, hi, tlo, thi] = spread(&spec);
        eprintln!("seed {seed}: band-limited/linear {lo:.4}..{hi:.4}, band-limited/target {tlo:.3}..{thi:.3}");
        assert!(lo >= 0.98 && hi <= 1.02, "seed {seed}: band-limited/linear between {lo:.4} and {hi:.4}");
        assert!(tlo >= 0.75 && thi <= 1.25, "seed {seed}: band-limited/target between {tlo:.3} and {thi:.3}");
    }
}

/// The reference itself: the band-limited reading of a sampled sinusoid well inside the band is the
/// sinusoid (within 1e-3 of its amplitude away from the record's ends, where the finite sum is exact
/// up to the truncation of the series), and a record too coarsely sampled for its period range is
/// refused by the generator.
#[test]
fn band_limited_reference_and_sampling_rule() {
    let (dt, f) = (0.01, 7.3);
    let n = 4001;
    let x: Vec<f64> = (0..n).map(|i| (2.0 * std::f64::consts::PI * f * i as f64 * dt).sin()).collect();
    let fine = band_limited(&x, 4);
    let mut err = 0.0f64;
    for (k, v) in fine.iter().enumerate().skip(400 * 4).take(3200 * 4) {
        let t = k as f64 * dt / 4.0;
        err = err.max((v - (2.0 * std::f64::consts::PI * f * t).sin()).abs());
    }
    assert!(err < 1e-3, "{err}");
    let coarse = AccelerogramSpec { dt: 0.01, ..AccelerogramSpec::new(ElasticSpectrum::type1_ground_a(1.0), 1) };
    let e = generate(&coarse).unwrap_err().to_string();
    assert!(e.starts_with("period_range.0: expected a shortest period ≥ samples_per_period·dt"), "{e}");
}
