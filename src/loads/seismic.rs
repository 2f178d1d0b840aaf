//! Seismic actions: the EN 1998-1 horizontal elastic response spectrum, exact linear-SDOF response
//! spectra of accelerograms, and artificial spectrum-compatible accelerograms.
//!
//! The generator follows the classical approach of stationary random-phase sinusoids shaped by an
//! intensity envelope and corrected iteratively in the frequency domain until the 5 %-damped response
//! spectrum matches the target (the method of programs such as SIMQKE and SeismoArtif): each Fourier
//! amplitude is multiplied by the ratio of target to computed spectral acceleration at its frequency; a
//! baseline correction keeps the final ground velocity and displacement near zero.

use nalgebra::Matrix4;

/// Errors in seismic parameters.
#[derive(Debug, thiserror::Error)]
pub enum SeismicError {
    /// A parameter out of its range.
    #[error("{name}: expected {expected} but got {value}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// The valid range.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
}

fn check(name: &'static str, ok: bool, expected: &'static str, value: f64) -> Result<(), SeismicError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SeismicError::Parameter { name, expected, value })
    }
}

/// EN 1998-1 §3.2.2.2 horizontal elastic response spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticSpectrum {
    /// Design ground acceleration on type A ground, a_g = γ_I·a_gR, m/s².
    pub ag: f64,
    /// Soil factor S.
    pub s: f64,
    /// Lower limit of the constant-acceleration branch T_B, s.
    pub tb: f64,
    /// Upper limit of the constant-acceleration branch T_C, s.
    pub tc: f64,
    /// Start of the constant-displacement branch T_D, s.
    pub td: f64,
    /// Viscous damping ratio ξ (0.05 for the standard spectrum).
    pub xi: f64,
}

impl ElasticSpectrum {
    /// Type 1 spectrum (high-seismicity, far-field events), ground type A, recommended values
    /// (EN 1998-1 Table 3.2): S = 1.0, T_B = 0.15 s, T_C = 0.40 s, T_D = 2.0 s; ξ = 5 %.
    pub fn type1_ground_a(ag: f64) -> Self {
        Self { ag, s: 1.0, tb: 0.15, tc: 0.40, td: 2.0, xi: 0.05 }
    }

    /// Type 2 spectrum (moderate, near-field events, M ≤ 5.5), ground type A, recommended values
    /// (EN 1998-1 Table 3.3): S = 1.0, T_B = 0.05 s, T_C = 0.25 s, T_D = 1.2 s; ξ = 5 %.
    pub fn type2_ground_a(ag: f64) -> Self {
        Self { ag, s: 1.0, tb: 0.05, tc: 0.25, td: 1.2, xi: 0.05 }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), SeismicError> {
        check("ag", self.ag >= 0.0, "a ground acceleration ≥ 0 m/s²", self.ag)?;
        check("S", self.s > 0.0, "a soil factor > 0", self.s)?;
        check("TB", self.tb > 0.0, "T_B > 0 s", self.tb)?;
        check("TC", self.tc > self.tb, "T_C > T_B", self.tc)?;
        check("TD", self.td > self.tc, "T_D > T_C", self.td)?;
        check("xi", self.xi > 0.0 && self.xi < 1.0, "a damping ratio in (0, 1)", self.xi)
    }

    /// Damping correction factor η = √(10/(5 + 100ξ)) ≥ 0.55 (EN 1998-1 eq. 3.6).
    pub fn eta(&self) -> f64 {
        (10.0 / (5.0 + 100.0 * self.xi)).sqrt().max(0.55)
    }

    /// Spectral acceleration S_e(T), m/s².
    pub fn se(&self, t: f64) -> f64 {
        let (a, eta) = (self.ag * self.s, self.eta());
        if t <= self.tb {
            a * (1.0 + t / self.tb * (2.5 * eta - 1.0))
        } else if t <= self.tc {
            2.5 * a * eta
        } else if t <= self.td {
            2.5 * a * eta * self.tc / t
        } else {
            2.5 * a * eta * self.tc * self.td / (t * t)
        }
    }
}

/// Exact response of a linear SDOF oscillator to a piecewise-linear ground acceleration: one step of
/// length `dt` maps (u, v, a_n, slope) to the next values, by the exponential of the augmented system
/// matrix (no integration error for piecewise-linear input).
struct SdofStepper {
    phi: Matrix4<f64>,
}

impl SdofStepper {
    fn new(omega: f64, xi: f64, dt: f64) -> Self {
        // z = [u, v, a_g, s]: u' = v, v' = −ω²u − 2ξωv − a_g, a_g' = s, s' = 0.
        let m = Matrix4::new(
            0.0, 1.0, 0.0, 0.0, //
            -omega * omega, -2.0 * xi * omega, -1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, //
            0.0, 0.0, 0.0, 0.0,
        );
        Self { phi: (m * dt).exp() }
    }
}

/// Pseudo-acceleration response spectrum ω²·max|u| of `acc` (sampled at `dt`), m/s², at each period.
pub fn response_spectrum(acc: &[f64], dt: f64, periods: &[f64], xi: f64) -> Vec<f64> {
    let slopes: Vec<f64> = acc.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    periods
        .iter()
        .map(|&t| {
            let w = 2.0 * std::f64::consts::PI / t;
            let st = SdofStepper::new(w, xi, dt);
            let (mut u, mut v, mut umax) = (0.0f64, 0.0f64, 0.0f64);
            let p = &st.phi;
            let (p00, p01, p02, p03) = (p[(0, 0)], p[(0, 1)], p[(0, 2)], p[(0, 3)]);
            let (p10, p11, p12, p13) = (p[(1, 0)], p[(1, 1)], p[(1, 2)], p[(1, 3)]);
            for (&a, &s) in acc.iter().zip(&slopes) {
                let un = p00 * u + p01 * v + p02 * a + p03 * s;
                let vn = p10 * u + p11 * v + p12 * a + p13 * s;
                u = un;
                v = vn;
                umax = umax.max(u.abs());
            }
            w * w * umax
        })
        .collect()
}

/// Settings of the artificial accelerogram.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerogramSpec {
    /// Target spectrum.
    pub spectrum: ElasticSpectrum,
    /// Total duration, s. Default 20 s.
    pub duration: f64,
    /// Time step, s. Default 0.0025 s: with [`Self::samples_per_period`] = 10 the record carries content
    /// up to 40 Hz (T = 0.025 s), above every mode that matters for bridges and cars, and its response
    /// spectrum is the same whether the samples are read linearly or band-limited (see there).
    pub dt: f64,
    /// Samples per period of the highest generated component: the components stop at
    /// `1/(samples_per_period·dt)`. Default 10. Read linearly between samples (as the run's signal
    /// reader does), a sinusoid of frequency f keeps the fraction sinc²(f·dt) of its amplitude against
    /// its band-limited reading: 0.967 at 10 samples per period, 0.57 at the 2.5 of 0.8 × Nyquist.
    /// With fewer samples per period the short-period spectrum depends on how the record is read.
    pub samples_per_period: f64,
    /// Rise time of the intensity envelope (quadratic build-up), s. Default 2 s.
    pub rise: f64,
    /// Duration of the stationary strong-motion part, s. Default 10 s: EN 1998-1 §3.2.3.1.2 asks for
    /// a stationary part of at least 10 s.
    pub strong: f64,
    /// Decay constant of the exponential tail, 1/s. Default 0.5.
    pub decay: f64,
    /// Seed of the random phases.
    pub seed: u64,
    /// Matching iterations (the best iterate is kept). Default 30.
    pub iterations: usize,
    /// Shortest and longest matched period, s. Default 0.04–3 s: it covers 0.2·T1 to 2·T1 (EN 1998-1
    /// §3.2.3.1.2) for structures with T1 up to 1.5 s, and the car-body modes (0.7–2 s).
    pub period_range: (f64, f64),
}

impl AccelerogramSpec {
    /// Defaults for a target spectrum.
    pub fn new(spectrum: ElasticSpectrum, seed: u64) -> Self {
        Self { spectrum, duration: 20.0, dt: 0.0025, samples_per_period: 10.0, rise: 2.0, strong: 10.0, decay: 0.5, seed, iterations: 30, period_range: (0.04, 3.0) }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), SeismicError> {
        self.spectrum.validate()?;
        check("duration", self.duration > 0.0, "a duration > 0 s", self.duration)?;
        check("dt", self.dt > 0.0 && self.dt <= 0.05, "a time step in (0, 0.05] s", self.dt)?;
        check("rise", self.rise >= 0.0, "a rise time ≥ 0 s", self.rise)?;
        check("strong", self.strong > 0.0 && self.rise + self.strong <= self.duration, "a strong-motion duration > 0 with rise + strong ≤ duration", self.strong)?;
        check("decay", self.decay >= 0.0, "a decay constant ≥ 0 1/s", self.decay)?;
        check("samples_per_period", self.samples_per_period >= 2.0, "at least 2 samples per period (Nyquist)", self.samples_per_period)?;
        check(
            "period_range.0",
            self.period_range.0 >= self.samples_per_period * self.dt,
            "a shortest period ≥ samples_per_period·dt (content there must be resolved by the samples)",
            self.period_range.0,
        )?;
        check("period_range.1", self.period_range.1 > self.period_range.0, "a longest period > the shortest", self.period_range.1)
    }

    /// Intensity envelope at time t (0…1).
    pub fn envelope(&self, t: f64) -> f64 {
        if t < self.rise {
            (t / self.rise).powi(2)
        } else if t <= self.rise + self.strong {
            1.0
        } else {
            (-self.decay * (t - self.rise - self.strong)).exp()
        }
    }
}

/// A generated accelerogram with its match to the target.
#[derive(Debug, Clone)]
pub struct Accelerogram {
    /// Time step, s.
    pub dt: f64,
    /// Ground acceleration samples from t = 0, m/s².
    pub acc: Vec<f64>,
    /// Periods where the match was checked, s.
    pub periods: Vec<f64>,
    /// Target spectral accelerations at those periods, m/s².
    pub target: Vec<f64>,
    /// Achieved spectral accelerations, m/s².
    pub achieved: Vec<f64>,
}

impl Accelerogram {
    /// Peak ground acceleration, m/s².
    pub fn pga(&self) -> f64 {
        self.acc.iter().fold(0.0, |m, a| m.max(a.abs()))
    }

    /// Smallest and largest ratio achieved/target over the checked periods.
    pub fn ratio_range(&self) -> (f64, f64) {
        self.achieved.iter().zip(&self.target).map(|(a, t)| a / t).fold((f64::INFINITY, 0.0), |(lo, hi), r| (lo.min(r), hi.max(r)))
    }

    /// Final ground velocity (m/s) and displacement (m) by trapezoidal integration.
    pub fn final_velocity_displacement(&self) -> (f64, f64) {
        let (mut v, mut d) = (0.0, 0.0);
        for w in self.acc.windows(2) {
            let vn = v + 0.5 * self.dt * (w[0] + w[1]);
            d += 0.5 * self.dt * (v + vn);
            v = vn;
        }
        (v, d)
    }
}

/// SplitMix64: a small, fully specified generator, so that a seed gives the same accelerogram on every
/// platform and version.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

fn log_periods(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect()
}

/// Remove a quadratic baseline from the acceleration so that the ground velocity and displacement end
/// near zero (least-squares fit of a polynomial to the velocity, whose derivative is subtracted).
fn baseline_correct(acc: &mut [f64], dt: f64) {
    let n = acc.len();
    let mut vel = vec![0.0; n];
    for i in 1..n {
        vel[i] = vel[i - 1] + 0.5 * dt * (acc[i - 1] + acc[i]);
    }
    // Fit v ≈ c1 t + c2 t² + c3 t³ (zero at t = 0), subtract its derivative from a.
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for (i, &v) in vel.iter().enumerate() {
        let t = i as f64 * dt;
        let row = nalgebra::Vector3::new(t, t * t, t * t * t);
        ata += row * row.transpose();
        atb += row * v;
    }
    if let Some(c) = ata.lu().solve(&atb) {
        for (i, a) in acc.iter_mut().enumerate() {
            let t = i as f64 * dt;
            *a -= c[0] + 2.0 * c[1] * t + 3.0 * c[2] * t * t;
        }
    }
}

/// Generate a spectrum-compatible accelerogram.
pub fn generate(spec: &AccelerogramSpec) -> Result<Accelerogram, SeismicError> {
    spec.validate()?;
    let n = (spec.duration / spec.dt).round() as usize + 1;
    let (t_lo, t_hi) = spec.period_range;
    // Components at frequencies from 1/(2 T_hi) to the lesser of 1/(0.5 T_lo) and 1/(samples_per_period·dt).
    // A frequency spacing of a quarter of 1/duration resolves the long-period end of the spectrum.
    let df = 0.5 / spec.duration;
    let f_lo = 0.5 / t_hi;
    let f_hi = (2.0 / t_lo).min(1.0 / (spec.samples_per_period * spec.dt));
    let freqs: Vec<f64> = (1..).map(|k| k as f64 * df).skip_while(|&f| f < f_lo).take_while(|&f| f <= f_hi).collect();
    let mut rng = spec.seed ^ 0x5DEE_CE66_D1CE_4E5B;
    let phases: Vec<f64> = freqs.iter().map(|_| 2.0 * std::f64::consts::PI * splitmix(&mut rng)).collect();
    // Start from amplitudes that follow the target spectrum's shape.
    let target_at = |f: f64| spec.spectrum.se(1.0 / f);
    let mut amp: Vec<f64> = freqs.iter().map(|&f| target_at(f) * (df / f).sqrt()).collect();
    let check_periods = log_periods(t_lo, t_hi, 80);
    let target: Vec<f64> = check_periods.iter().map(|&t| spec.spectrum.se(t)).collect();
    let env: Vec<f64> = (0..n).map(|i| spec.envelope(i as f64 * spec.dt)).collect();
    // Sine tables per component are recomputed by recurrence for speed: sin(ωt+φ) stepping by ω·dt,
    // eight components at a time (independent recurrences the compiler keeps in vector registers;
    // the padding of the last block has zero amplitude).
    let synth = |amp: &[f64]| -> Vec<f64> {
        const B: usize = 8;
        let mut acc = vec![0.0; n];
        for start in (0..freqs.len()).step_by(B) {
            let (mut a, mut c, mut s, mut sn, mut cs) = ([0.0; B], [1.0; B], [0.0; B], [0.0; B], [1.0; B]);
            for j in 0..B.min(freqs.len() - start) {
                let k = start + j;
                let w = 2.0 * std::f64::consts::PI * freqs[k];
                (a[j], c[j], s[j], sn[j], cs[j]) = (amp[k], (w * spec.dt).cos(), (w * spec.dt).sin(), phases[k].sin(), phases[k].cos());
            }
            for x in acc.iter_mut() {
                let mut t = [0.0; B];
                for j in 0..B {
                    t[j] = a[j] * sn[j];
                    let ns = sn[j] * c[j] + cs[j] * s[j];
                    cs[j] = cs[j] * c[j] - sn[j] * s[j];
                    sn[j] = ns;
                }
                // A pairwise sum: no chain of dependent additions across the block.
                *x += ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
            }
        }
        for (x, e) in acc.iter_mut().zip(&env) {
            *x *= e;
        }
        baseline_correct(&mut acc, spec.dt);
        acc
    };
    // Each component is corrected by the ratio of target to achieved spectral acceleration at its own
    // period, so that neighbouring periods are controlled independently. The achieved spectrum is
    // computed on a log grid four times finer than the checked periods (1.4 % spacing over 0.04–3 s,
    // well inside the ±5 % half-power band of a 5 %-damped oscillator) and interpolated in log–log to
    // each component's period; the checked periods are every fourth grid period, so one spectrum per
    // iteration serves both the misfit and the next correction.
    let comp_periods: Vec<f64> = freqs.iter().map(|&f| (1.0 / f).clamp(t_lo, t_hi)).collect();
    let comp_target: Vec<f64> = comp_periods.iter().map(|&t| spec.spectrum.se(t)).collect();
    const REFINE: usize = 4;
    let grid = log_periods(t_lo, t_hi, REFINE * (check_periods.len() - 1) + 1);
    let on_checked = |on_grid: &[f64]| -> Vec<f64> { on_grid.iter().step_by(REFINE).copied().collect() };
    let at_components = |on_grid: &[f64]| -> Vec<f64> {
        let span = (t_hi / t_lo).ln();
        let last = grid.len() - 1;
        comp_periods
            .iter()
            .map(|&t| {
                let x = ((t / t_lo).ln() / span * last as f64).clamp(0.0, last as f64);
                let i = (x.floor() as usize).min(last - 1);
                let f = x - i as f64;
                let (a, b) = (on_grid[i].max(1e-300).ln(), on_grid[i + 1].max(1e-300).ln());
                (a + f * (b - a)).exp()
            })
            .collect()
    };
    let mut acc = synth(&amp);
    let misfit = |ach: &[f64]| ach.iter().zip(&target).map(|(a, t)| (a / t - 1.0).abs()).fold(0.0, f64::max);
    let mut on_grid = response_spectrum(&acc, spec.dt, &grid, spec.spectrum.xi);
    let mut achieved = on_checked(&on_grid);
    let mut best = (misfit(&achieved), acc.clone(), achieved.clone());
    for _ in 0..spec.iterations {
        let comp_achieved = at_components(&on_grid);
        for ((a, t), c) in amp.iter_mut().zip(&comp_target).zip(&comp_achieved) {
            *a *= (t / c.max(1e-12)).powf(0.8);
        }
        acc = synth(&amp);
        on_grid = response_spectrum(&acc, spec.dt, &grid, spec.spectrum.xi);
        achieved = on_checked(&on_grid);
        let m = misfit(&achieved);
        if m < best.0 {
            best = (m, acc.clone(), achieved.clone());
        }
    }
    // The iteration is not monotone (beating of neighbouring components): keep the best iterate.
    let (_, acc, achieved) = best;
    Ok(Accelerogram { dt: spec.dt, acc, periods: check_periods, target, achieved })
}

/// A set of `count` records with consecutive seeds from `spec.seed`, and the smallest and largest ratio
/// of their mean response spectrum to the target. EN 1998-1 §3.2.3.1.2 (4) judges artificial records as
/// a set of at least three: the mean spectrum must nowhere fall below 90 % of the target between 0.2·T1
/// and 2·T1. A single record of this generator deviates by up to about ±15 % at isolated periods (the
/// beating of neighbouring random-phase components); the mean of a set is much closer.
pub fn generate_set(spec: &AccelerogramSpec, count: usize) -> Result<(Vec<Accelerogram>, (f64, f64)), SeismicError> {
    let records: Vec<Accelerogram> = (0..count as u64).map(|i| generate(&AccelerogramSpec { seed: spec.seed.wrapping_add(i), ..spec.clone() })).collect::<Result<_, _>>()?;
    let np = records.first().map_or(0, |r| r.periods.len());
    let mut range = (f64::INFINITY, 0.0f64);
    for j in 0..np {
        let mean = records.iter().map(|r| r.achieved[j]).sum::<f64>() / count as f64;
        let r = mean / records[0].target[j];
        range = (range.0.min(r), range.1.max(r));
    }
    Ok((records, range))
}

/// Largest |a| of samples, m/s².
pub fn peak(acc: &[f64]) -> f64 {
    acc.iter().fold(0.0, |m, a| m.max(a.abs()))
}

/// Factor that scales a record to the peak ground acceleration `pga` (m/s²): `pga / max|a|`.
pub fn pga_scale_factor(acc: &[f64], pga: f64) -> Result<f64, SeismicError> {
    check("pga", pga >= 0.0, "a target PGA ≥ 0 m/s²", pga)?;
    let p = peak(acc);
    check("record peak", p > 0.0, "a record with a non-zero sample", p)?;
    Ok(pga / p)
}

/// Periods at which a spectrum is averaged over the band `[from, to]` (s): 40 periods spaced evenly in
/// log T, both ends included.
pub const BAND_PERIODS: usize = 40;

/// Factor that scales a record (sampled at `dt`) so that the mean of its 5 %-damped (the target's ξ)
/// pseudo-acceleration spectrum over the period band `band` equals the mean of the target spectrum over
/// the same periods ([`BAND_PERIODS`] periods evenly spaced in log T). The band must lie at or above
/// 10·dt, where the record's spectrum does not depend on how its samples are read.
pub fn spectrum_scale_factor(acc: &[f64], dt: f64, target: &ElasticSpectrum, band: (f64, f64)) -> Result<f64, SeismicError> {
    target.validate()?;
    check("dt", dt > 0.0, "a time step > 0 s", dt)?;
    check("band.from", band.0 >= 10.0 * dt, "a shortest period ≥ 10 × the record's time step", band.0)?;
    check("band.to", band.1 > band.0, "a longest period > the shortest", band.1)?;
    let periods = log_periods(band.0, band.1, BAND_PERIODS);
    let got: f64 = response_spectrum(acc, dt, &periods, target.xi).iter().sum();
    check("record spectrum", got > 0.0, "a record with a non-zero response spectrum over the band", got)?;
    let want: f64 = periods.iter().map(|&t| target.se(t)).sum();
    Ok(want / got)
}

/// Time (s from the record's start) at which the record's Arias intensity ∫a² dt (trapezoidal) reaches
/// `fraction` of its total: the start (5 %) and end (95 %) of its significant duration
/// (Trifunac & Brady). 0 for a record without motion.
pub fn arias_time(acc: &[f64], dt: f64, fraction: f64) -> f64 {
    let total: f64 = acc.windows(2).map(|w| 0.5 * dt * (w[0] * w[0] + w[1] * w[1])).sum();
    if !(total > 0.0) {
        return 0.0;
    }
    let mut sum = 0.0;
    for (i, w) in acc.windows(2).enumerate() {
        let inc = 0.5 * dt * (w[0] * w[0] + w[1] * w[1]);
        if sum + inc >= fraction * total {
            return (i as f64 + (fraction * total - sum) / inc) * dt;
        }
        sum += inc;
    }
    (acc.len() - 1) as f64 * dt
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spectrum_branches_follow_en1998() {
        let s = ElasticSpectrum::type1_ground_a(1.0);
        assert!((s.eta() - 1.0).abs() < 1e-12);
        assert!((s.se(0.0) - 1.0).abs() < 1e-12);
        assert!((s.se(0.3) - 2.5).abs() < 1e-12);
        assert!((s.se(1.0) - 2.5 * 0.4).abs() < 1e-12);
        assert!((s.se(4.0) - 2.5 * 0.4 * 2.0 / 16.0).abs() < 1e-12);
        let damped = ElasticSpectrum { xi: 0.10, ..s };
        assert!((damped.eta() - (10.0f64 / 15.0).sqrt()).abs() < 1e-12);
        let bad = ElasticSpectrum { tc: 0.1, ..s };
        assert!(bad.validate().unwrap_err().to_string().contains("TC: expected T_C > T_B but got 0.1"));
    }

    #[test]
    fn sdof_step_response_matches_closed_form() {
        // A sudden constant ground acceleration a0 on an undamped oscillator: u = −a0/ω²·(1 − cos ωt),
        // so max|u|·ω² = 2·a0 exactly (the step is the limit of a steep linear ramp over one sample).
        let dt = 0.001;
        let acc: Vec<f64> = (0..5000).map(|i| if i == 0 { 0.0 } else { 1.0 }).collect();
        let t = 0.5;
        let sa = response_spectrum(&acc, dt, &[t], 0.0)[0];
        // The ramp over the first sample lowers the peak by at most (ω·dt)²/24 relative.
        assert!((sa - 2.0).abs() < 1e-3, "{sa}");
    }

    #[test]
    fn sdof_harmonic_resonance_growth_matches_closed_form() {
        // Undamped resonance: a_g = A sin ωt gives u = A/(2ω²)(sin ωt − ωt cos ωt): the envelope grows
        // as A·t/(2ω); after n cycles max|u|·ω² ≈ A·π·n.
        let (tn, dt, cycles) = (0.5f64, 0.0005, 10.0);
        let w = 2.0 * std::f64::consts::PI / tn;
        let n = (cycles * tn / dt) as usize + 1;
        let acc: Vec<f64> = (0..n).map(|i| (w * i as f64 * dt).sin()).collect();
        let sa = response_spectrum(&acc, dt, &[tn], 0.0)[0];
        let exact = (0..n).map(|i| {
            let t = i as f64 * dt;
            ((w * t).sin() - w * t * (w * t).cos()).abs() / 2.0
        }).fold(0.0, f64::max);
        // The input is linear between samples, which differs from the sine by (ω·dt)²/12 relative.
        let tol = 2.0 * (w * dt).powi(2) / 12.0;
        assert!((sa - exact).abs() / exact < tol, "{sa} vs {exact}");
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "heavy: runs in release")]
    fn artificial_accelerograms_match_the_target_spectrum() {
        // The seed paper's strongest event, T = 310 years: a_g = 1.42 m/s², type 1, ground A.
        let spec = AccelerogramSpec::new(ElasticSpectrum::type1_ground_a(1.42), 7);
        let (set, (lo, hi)) = generate_set(&spec, 5).unwrap();
        eprintln!("mean of 5 records / target: {lo:.3}..{hi:.3}");
        // EN 1998-1 §3.2.3.1.2: the mean of the set nowhere below 90 % of the target; we also bound the
        // (conservative) overshoot of the mean at +15 %.
        assert!(lo >= 0.90 && hi <= 1.15, "mean achieved/target between {lo:.3} and {hi:.3}");
        for a in &set {
            // Single records: within ±25 % at every checked period (isolated beating peaks).
            let (l, h) = a.ratio_range();
            eprintln!("single record / target: {l:.3}..{h:.3}");
            assert!(l >= 0.75 && h <= 1.25, "single record between {l:.3} and {h:.3}");
            // The zero-period value (PGA) near a_g·S: within 25 % for a single record.
            let pga = a.pga();
            assert!((pga / 1.42 - 1.0).abs() < 0.25, "PGA {pga}");
            let (v, d) = a.final_velocity_displacement();
            assert!(v.abs() < 0.01 && d.abs() < 0.05, "final velocity {v} m/s, displacement {d} m");
        }
        // Same seed, same record; another seed, another record.
        let b = generate(&spec).unwrap();
        assert_eq!(set[0].acc, b.acc);
        assert_ne!(set[0].acc, set[1].acc);
        eprintln!("mean/target {lo:.3}..{hi:.3}; PGA {:?}", set.iter().map(|a| a.pga()).collect::<Vec<_>>());
    }
}
