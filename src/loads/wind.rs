//! Crosswind: a deterministic "Chinese hat" gust (the shape of the extreme-gust model of EN 14067-6) on
//! top of a mean wind, sampled at the cars and at the spans to feed the units' `car[c].wind.u` and
//! `span[j].wind.u` inputs.
//!
//! The wind speed normal to the track at position `x` along it and time `t` is
//!
//! `u(x, t) = r(t)·[ū + (û − ū)·exp(−|x − x_p| / L_s)·exp(−|t − t_p| / τ)]`,  `û = ū·(1 + A·I)`
//!
//! - The gust has a fixed amplitude (the seed paper: about 99 % probability of the amplitude) and is
//!   **frozen**: stationary in time and varying along the track, so a car feels it only by running
//!   through it (how secondary sources describe the standard's model; `τ` is infinite by default, and
//!   a finite `τ` is a variant without published support).
//! - `r(t)` is the exposure ramp and multiplies the **whole** wind, mean and gust: 0 before the train
//!   enters the bridge, rising linearly to 1, and back to 0 after the train has left (seed paper §4.4:
//!   "the wind speed starts to rise from zero to the mean speed when the train enters the bridge and
//!   falls to zero again when the train leaves"). The gust is a profile of the total wind speed (its
//!   peak û is the total, 34 m/s for a mean of 20 m/s), so it is ramped with it; ramping only the mean
//!   would leave a gust without its mean wind, blowing on the train before it reaches the bridge.
//!
//! EN 14067-6's own formula (its Annex I) was not available to the project: `A`, `I`, `L_s`, `τ` and
//! the ramps are parameters, and every default below is an assumption stated with its origin
//! (`../shared/reference/crosswind.md` collects what is known). Everything is SI.

/// Errors in gust parameters.
#[derive(Debug, thiserror::Error)]
#[error("{name}: expected {expected} but got {value}")]
pub struct WindError {
    /// Parameter name.
    pub name: &'static str,
    /// The valid range.
    pub expected: &'static str,
    /// The value given.
    pub value: f64,
}

/// The gust model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChineseHat {
    /// Mean wind speed normal to the track ū, m/s.
    pub mean: f64,
    /// Amplitude (peak) factor A. Default 2.84, an assumption: the standard's value was not
    /// available; with the default I it gives û = 1.70·ū, the seed paper's ratio (34 m/s peak for a
    /// 20 m/s mean, §4.4). Only the product A·I = 0.70 is supported by that ratio.
    pub amplitude_factor: f64,
    /// Turbulence intensity I = σ_u/ū. Default 0.2465: back-solved from the seed paper's 1.70 with
    /// A = 2.84 (EN 1991-1-4's I = 1/ln(z/z0) gives it for z0 ≈ 0.07 m at z = 4 m), so not
    /// independent evidence.
    pub turbulence_intensity: f64,
    /// Position of the gust peak along the track, m.
    pub peak_x: f64,
    /// Time of the gust peak, s.
    pub peak_t: f64,
    /// Spatial decay length L_s along the track, m. Default 150 m (assumption: a train at 420 km/h then
    /// feels the gust above half its amplitude for about 1.8 s, and above 10 % for about 6 s, in line
    /// with the duration of flange contact, about 3 s, in the seed paper's extreme case).
    pub decay_length: f64,
    /// Temporal decay constant τ, s. Default infinite: the gust is frozen in time (see the module
    /// docs); a finite τ adds the factor exp(−|t − t_p|/τ), which has no published support.
    pub decay_time: f64,
    /// Times at which the wind (mean and gust) starts to rise and has fully risen, s (linear ramp).
    pub ramp_in: (f64, f64),
    /// Times at which the wind (mean and gust) starts to fall and has fully fallen, s (linear ramp).
    pub ramp_out: (f64, f64),
}

impl ChineseHat {
    /// A gust of mean speed `mean` peaking at `peak_x` (at `peak_t`, which matters only with a finite
    /// `decay_time`), with the default constants and the wind on all the time.
    pub fn new(mean: f64, peak_x: f64, peak_t: f64) -> Self {
        Self {
            mean,
            amplitude_factor: 2.84,
            turbulence_intensity: 0.2465,
            peak_x,
            peak_t,
            decay_length: 150.0,
            decay_time: f64::INFINITY,
            ramp_in: (f64::NEG_INFINITY, f64::NEG_INFINITY),
            ramp_out: (f64::INFINITY, f64::INFINITY),
        }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<(), WindError> {
        let c = |name, ok: bool, expected, value: f64| if ok && !value.is_nan() { Ok(()) } else { Err(WindError { name, expected, value }) };
        c("mean", self.mean >= 0.0 && self.mean.is_finite(), "a mean wind speed ≥ 0 m/s", self.mean)?;
        c("amplitude_factor", self.amplitude_factor >= 0.0, "A ≥ 0", self.amplitude_factor)?;
        c("turbulence_intensity", (0.0..1.0).contains(&self.turbulence_intensity), "I in [0, 1)", self.turbulence_intensity)?;
        c("decay_length", self.decay_length > 0.0, "L_s > 0 m", self.decay_length)?;
        c("decay_time", self.decay_time > 0.0, "τ > 0 s", self.decay_time)?;
        c("ramp_in", self.ramp_in.1 >= self.ramp_in.0, "an end ≥ its start", self.ramp_in.1)?;
        c("ramp_out", self.ramp_out.1 >= self.ramp_out.0 && self.ramp_out.0 >= self.ramp_in.1, "a ramp-out after the ramp-in", self.ramp_out.0)
    }

    /// Peak gust speed û = ū·(1 + A·I), m/s.
    pub fn peak(&self) -> f64 {
        self.mean * (1.0 + self.amplitude_factor * self.turbulence_intensity)
    }

    /// Exposure ramp r(t) (0…1) that multiplies the whole wind.
    pub fn ramp(&self, t: f64) -> f64 {
        let up = |(a, b): (f64, f64)| if t <= a { 0.0 } else if t >= b { 1.0 } else { (t - a) / (b - a) };
        up(self.ramp_in) * (1.0 - up(self.ramp_out))
    }

    /// Wind speed normal to the track at `x` and `t`, m/s: `r(t)·[ū + (û − ū)·e^(−|x−x_p|/L_s)·e^(−|t−t_p|/τ)]`.
    pub fn speed(&self, x: f64, t: f64) -> f64 {
        let g = (self.peak() - self.mean) * (-(x - self.peak_x).abs() / self.decay_length).exp() * (-(t - self.peak_t).abs() / self.decay_time).exp();
        self.ramp(t) * (self.mean + g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_amplitude_and_decay() {
        let g = ChineseHat { decay_time: 2.0, ..ChineseHat::new(20.0, 433.0, 3.0) };
        assert!((g.peak() - 34.0).abs() < 0.01, "{}", g.peak());
        // Frozen by default: the same at any time.
        let frozen = ChineseHat::new(20.0, 433.0, 3.0);
        assert_eq!(frozen.speed(583.0, 3.0), frozen.speed(583.0, 300.0));
        assert!((g.speed(433.0, 3.0) - g.peak()).abs() < 1e-12);
        // One decay length away in space and one decay time away in time: e^-1 and e^-2 of the gust.
        let e1 = 20.0 + 14.0 * (-1.0f64).exp();
        assert!((g.speed(583.0, 3.0) - e1).abs() < 0.01);
        let e2 = 20.0 + 14.0 * (-2.0f64).exp();
        assert!((g.speed(283.0, 5.0) - e2).abs() < 0.01);
        assert!((g.speed(1e6, 3.0) - 20.0).abs() < 1e-9);
    }

    #[test]
    fn ramps_bring_the_wind_in_and_out() {
        let g = ChineseHat { ramp_in: (0.0, 1.0), ramp_out: (5.0, 6.0), ..ChineseHat::new(20.0, 0.0, 100.0) };
        assert_eq!(g.speed(1e6, -1.0), 0.0);
        assert!((g.speed(1e6, 0.5) - 10.0).abs() < 1e-9);
        assert!((g.speed(1e6, 3.0) - 20.0).abs() < 1e-9);
        assert_eq!(g.speed(1e6, 7.0), 0.0);
        let bad = ChineseHat { decay_time: 0.0, ..g };
        assert_eq!(bad.validate().unwrap_err().to_string(), "decay_time: expected τ > 0 s but got 0");
    }
}
