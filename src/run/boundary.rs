//! The running-safety boundary of a sweep: for each train speed, the largest intensity at which each
//! criterion stays within its limit (its maximum interpolated linearly to the limit between the last
//! grid point within and the first beyond), the overall boundary (the smallest of them) and the
//! criterion that controls it; optionally refined by bisection on the intensity.
//!
//! With several records per point, each criterion's value at a point is the envelope over the records:
//! the mean when there are at least 7 records, the maximum otherwise (EN 1998-1 §4.3.3.4.3 takes the
//! mean of ≥ 7 records, the most unfavourable of fewer, and asks for at least 3).

use super::scenario::CRITERIA;
use super::sweep::Row;
use std::fmt;

/// How the records of a point are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Envelope {
    /// The largest value over the records (fewer than 7 records).
    Max,
    /// The mean over the records (7 records or more).
    Mean,
}

impl Envelope {
    /// The EN 1998-1 rule for `records` records.
    pub fn for_records(records: usize) -> Self {
        if records >= 7 {
            Envelope::Mean
        } else {
            Envelope::Max
        }
    }

    /// A sentence for the outputs. `seismic`: the records are earthquake records (EN 1998-1's rule
    /// applies); otherwise they are irregularity samples of a wind sweep, combined by the same rule
    /// but with no standard behind it.
    pub fn describe(self, records: usize, seismic: bool) -> String {
        if !seismic {
            return match (self, records) {
                (_, 1) => "1 irregularity sample per point".into(),
                (Envelope::Max, n) => format!("maximum over {n} irregularity samples"),
                (Envelope::Mean, n) => format!("mean over {n} irregularity samples"),
            };
        }
        match (self, records) {
            (_, 1) => "1 record per point (EN 1998-1 asks for at least 3)".into(),
            (Envelope::Max, n) if n < 3 => format!("maximum over {n} records (EN 1998-1 asks for at least 3)"),
            (Envelope::Max, n) => format!("maximum over {n} records (EN 1998-1, fewer than 7)"),
            (Envelope::Mean, n) => format!("mean over {n} records (EN 1998-1, at least 7)"),
        }
    }
}

impl fmt::Display for Envelope {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Envelope::Max => "max",
            Envelope::Mean => "mean",
        })
    }
}

/// The criteria at one intensity of one speed, enveloped over the records.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Intensity (a_g in m/s² or mean wind in m/s).
    pub intensity: f64,
    /// Each criterion's value, in the order of [`CRITERIA`] (NaN: not known).
    pub values: Vec<f64>,
    /// `derailed` or `diverged` when a record ended so (unsafe whatever the criteria say).
    pub failed: Option<String>,
}

impl Sample {
    /// Whether the point is unsafe: a criterion beyond its limit or a failed record.
    pub fn is_unsafe(&self) -> bool {
        self.failed.is_some() || self.values.iter().zip(CRITERIA).any(|(v, c)| *v > c.limit)
    }
}

/// The samples of one speed, by increasing intensity, from the rows of the table (rows that ended in
/// `error: …` are left out).
pub fn samples(rows: &[Row], speed_kmh: f64, envelope: Envelope) -> Vec<Sample> {
    let mut xs: Vec<f64> = rows.iter().filter(|r| r.point.speed_kmh == speed_kmh && !r.is_error()).map(|r| r.point.intensity).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    xs.into_iter()
        .map(|x| {
            let at: Vec<&Row> = rows.iter().filter(|r| r.point.speed_kmh == speed_kmh && r.point.intensity == x && !r.is_error()).collect();
            let values = (0..CRITERIA.len())
                .map(|c| {
                    let v: Vec<f64> = at.iter().map(|r| r.criteria[c].0).filter(|v| v.is_finite()).collect();
                    match (v.is_empty(), envelope) {
                        (true, _) => f64::NAN,
                        (false, Envelope::Max) => v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                        (false, Envelope::Mean) => v.iter().sum::<f64>() / v.len() as f64,
                    }
                })
                .collect();
            let derailed = |r: &Row| r.status.starts_with("derailed") || r.status.starts_with("DERAILED");
            let failed = at.iter().find(|r| derailed(r) || r.status.starts_with("diverged")).map(|r| if derailed(r) { "derailed".to_string() } else { r.status.split(' ').next().unwrap_or("").to_string() });
            Sample { intensity: x, values, failed }
        })
        .collect()
}

/// A limiting intensity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// Beyond the limit already at the lowest intensity computed (given).
    Below(f64),
    /// The interpolated limiting intensity.
    At(f64),
    /// Within the limit up to the highest intensity computed (given).
    Above(f64),
}

impl Limit {
    /// The intensity.
    pub fn value(self) -> f64 {
        match self {
            Limit::Below(x) | Limit::At(x) | Limit::Above(x) => x,
        }
    }

    /// `below`, `at` or `above`.
    pub fn note(self) -> &'static str {
        match self {
            Limit::Below(_) => "below",
            Limit::At(_) => "at",
            Limit::Above(_) => "above",
        }
    }
}

/// The boundary at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedBoundary {
    /// Train speed, km/h.
    pub speed_kmh: f64,
    /// Each criterion's limiting intensity, in the order of [`CRITERIA`] (None: never computed).
    pub criteria: Vec<Option<Limit>>,
    /// The overall limiting intensity.
    pub overall: Limit,
    /// What controls it: a criterion's name, `derailed` or `diverged`, or `none` (safe throughout).
    pub controlling: String,
}

fn crossing(a: (f64, f64), b: (f64, f64), limit: f64) -> f64 {
    if b.1 == a.1 {
        return b.0;
    }
    (a.0 + (limit - a.1) * (b.0 - a.0) / (b.1 - a.1)).clamp(a.0, b.0)
}

/// One criterion's limiting intensity from its values at increasing intensities (NaN skipped).
pub fn criterion_limit(xs: &[f64], ys: &[f64], limit: f64) -> Option<Limit> {
    let pts: Vec<(f64, f64)> = xs.iter().cloned().zip(ys.iter().cloned()).filter(|p| p.1.is_finite()).collect();
    let first = pts.iter().position(|p| p.1 > limit);
    match first {
        _ if pts.is_empty() => None,
        Some(0) => Some(Limit::Below(pts[0].0)),
        Some(i) => Some(Limit::At(crossing(pts[i - 1], pts[i], limit))),
        None => Some(Limit::Above(pts[pts.len() - 1].0)),
    }
}

/// The boundary of one speed from its samples (increasing intensity).
pub fn speed_boundary(speed_kmh: f64, s: &[Sample]) -> SpeedBoundary {
    let xs: Vec<f64> = s.iter().map(|p| p.intensity).collect();
    let criteria: Vec<Option<Limit>> = CRITERIA.iter().enumerate().map(|(c, cr)| criterion_limit(&xs, &s.iter().map(|p| p.values[c]).collect::<Vec<_>>(), cr.limit)).collect();
    let (overall, controlling) = match s.iter().position(Sample::is_unsafe) {
        None => (Limit::Above(xs.last().copied().unwrap_or(0.0)), "none".to_string()),
        Some(i) => {
            let name = |c: usize| CRITERIA[c].name.to_string();
            let over: Vec<usize> = (0..CRITERIA.len()).filter(|c| s[i].values[*c] > CRITERIA[*c].limit).collect();
            let most = over.iter().copied().max_by(|a, b| (s[i].values[*a] / CRITERIA[*a].limit).total_cmp(&(s[i].values[*b] / CRITERIA[*b].limit)));
            if i == 0 {
                let ctl = s[0].failed.clone().or(most.map(name)).unwrap_or_default();
                (Limit::Below(xs[0]), ctl)
            } else if let Some(f) = s[i].failed.clone().filter(|_| over.is_empty()) {
                (Limit::At(xs[i - 1]), f)
            } else {
                let best = over
                    .iter()
                    .filter(|c| s[i - 1].values[**c].is_finite())
                    .map(|c| (crossing((xs[i - 1], s[i - 1].values[*c]), (xs[i], s[i].values[*c]), CRITERIA[*c].limit), *c))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                match best {
                    Some((x, c)) => (Limit::At(x), name(c)),
                    None => (Limit::At(xs[i - 1]), most.map(name).unwrap_or_default()),
                }
            }
        }
    };
    SpeedBoundary { speed_kmh, criteria, overall, controlling }
}

/// The boundary at every speed of the table, by increasing speed.
pub fn boundaries(rows: &[Row], envelope: Envelope) -> Vec<SpeedBoundary> {
    let mut speeds: Vec<f64> = rows.iter().map(|r| r.point.speed_kmh).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds.into_iter().map(|v| speed_boundary(v, &samples(rows, v, envelope))).collect()
}

/// Refine the overall boundary of one speed by bisection on the intensity until its bracket (last safe,
/// first unsafe intensity) is at most `tol` wide; `eval(x)` computes the sample at intensity `x`.
/// Returns the number of evaluations; `samples` gains the new ones, in order.
pub fn refine<E>(samples: &mut Vec<Sample>, tol: f64, max_evals: usize, mut eval: impl FnMut(f64) -> Result<Sample, E>) -> Result<usize, E> {
    let mut n = 0;
    while n < max_evals {
        let Some(i) = samples.iter().position(Sample::is_unsafe).filter(|i| *i > 0) else { break };
        let (lo, hi) = (samples[i - 1].intensity, samples[i].intensity);
        if hi - lo <= tol {
            break;
        }
        let s = eval(0.5 * (lo + hi))?;
        n += 1;
        samples.insert(i, s);
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_exact_for_a_linear_criterion() {
        // y = 0.5 + 0.2 x crosses 0.8 at x = 1.5.
        let xs = [0.0, 1.0, 2.0, 3.0];
        let ys: Vec<f64> = xs.iter().map(|x| 0.5 + 0.2 * x).collect();
        match criterion_limit(&xs, &ys, 0.8) {
            Some(Limit::At(x)) => assert!((x - 1.5).abs() < 1e-12, "{x}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(criterion_limit(&xs, &ys, 0.4), Some(Limit::Below(0.0)));
        assert_eq!(criterion_limit(&xs, &ys, 2.0), Some(Limit::Above(3.0)));
    }

    #[test]
    fn envelope_follows_en_1998_1() {
        assert_eq!(Envelope::for_records(3), Envelope::Max);
        assert_eq!(Envelope::for_records(7), Envelope::Mean);
        assert_eq!(Envelope::Max.describe(1, true), "1 record per point (EN 1998-1 asks for at least 3)");
        assert_eq!(Envelope::Max.describe(1, false), "1 irregularity sample per point");
        assert_eq!(Envelope::Mean.describe(8, false), "mean over 8 irregularity samples");
    }
}
