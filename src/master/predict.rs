//! The predictor of a coupled step: where the interface will be at the end of the coming step, from
//! where it was at the end of the past ones.
//!
//! Linear extrapolation, corrected by an autoregressive model of the recent history fitted online by
//! least squares: the second difference of every component is modelled as a combination of its last
//! `lags` first differences, with coefficients shared by the components of a group (the same quantity
//! at every wheel) and fitted over the last `window` steps. A train passing sleepers at a constant speed
//! makes the rail motion under each wheel periodic at the sleeper-passing frequency (a period of 7.2
//! steps at 300 km/h, 0.6 m sleeper spacing and 1 ms steps), which linear extrapolation cannot follow
//! and a model with more lags than the period can. Nothing of the physics is built in: the model is
//! whatever fits the last `window` steps best, and it falls back to linear extrapolation until enough
//! steps are known. A component that is exactly zero anywhere in the span the model reads (the motion
//! under a wheelset not yet on the structure) is extrapolated linearly and left out of the fit.

use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;

/// Indices of `names` grouped by `key` (in order of first appearance).
pub fn group_by_key<'a>(names: &'a [String], key: impl Fn(&'a str) -> &'a str) -> Vec<Vec<usize>> {
    let mut keys: Vec<&str> = Vec::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (j, n) in names.iter().enumerate() {
        let k = key(n);
        match keys.iter().position(|q| *q == k) {
            Some(g) => groups[g].push(j),
            None => {
                keys.push(k);
                groups.push(vec![j]);
            }
        }
    }
    groups
}

/// Online extrapolation of a vector series (see the module docs).
#[derive(Debug, Clone)]
pub struct Extrapolator {
    lags: usize,
    window: usize,
    groups: Vec<Vec<usize>>,
    scale: Vec<f64>,
    /// Past values, scaled, oldest first (at most `window + lags + 2`).
    past: VecDeque<Vec<f64>>,
    /// Per step (oldest first): that step's share of the normal equations, group after group, each
    /// as the lower triangle of AᵀA by rows (`lags·(lags + 1)/2` values) followed by Aᵀb (`lags`
    /// values); see [`Extrapolator::share`].
    contributions: VecDeque<Vec<f64>>,
}

impl Extrapolator {
    /// `groups`: component indices whose model coefficients are shared; `scale`: weight of each
    /// component in the fit (1 / its tolerance, say); `lags` = 0 is linear extrapolation alone.
    pub fn new(groups: Vec<Vec<usize>>, scale: Vec<f64>, lags: usize, window: usize) -> Self {
        Self { lags, window: window.max(1), groups, scale, past: VecDeque::new(), contributions: VecDeque::new() }
    }

    /// Values per group in a step's share of the normal equations: the lower triangle of AᵀA and Aᵀb.
    fn share(&self) -> usize {
        self.lags * (self.lags + 1) / 2 + self.lags
    }

    /// Groups of components by the last `.`-separated part of their names (`uy`, `Fz`, …).
    pub fn groups_by_quantity(names: &[String]) -> Vec<Vec<usize>> {
        group_by_key(names, |n| n.rsplit('.').next().unwrap_or(""))
    }

    /// Forget the history (after a jump of the series: a step that did not converge, say).
    pub fn clear(&mut self) {
        self.past.clear();
        self.contributions.clear();
    }

    /// Append the values at the end of a step.
    pub fn push(&mut self, x: &[f64]) {
        let scaled: Vec<f64> = x.iter().zip(&self.scale).map(|(v, s)| v * s).collect();
        self.past.push_back(scaled);
        while self.past.len() > self.window + self.lags + 2 {
            self.past.pop_front();
        }
        if self.lags == 0 {
            return;
        }
        // The newest value is a target once `lags` + 1 differences precede it.
        let l = self.past.len();
        if l >= self.lags + 3 {
            let m = l - 1;
            let p = &self.past;
            let (lags, share) = (self.lags, self.share());
            let mut contrib = vec![0.0; share * self.groups.len()];
            let mut a = vec![0.0; lags];
            for (g, part) in self.groups.iter().zip(contrib.chunks_exact_mut(share)) {
                let (ata, atb) = part.split_at_mut(share - lags);
                for &j in g {
                    if (m - lags - 1..=m).any(|i| p[i][j] == 0.0) {
                        continue;
                    }
                    let b = p[m][j] - 2.0 * p[m - 1][j] + p[m - 2][j];
                    for (k, ak) in a.iter_mut().enumerate() {
                        *ak = p[m - 1 - k][j] - p[m - 2 - k][j];
                    }
                    for r in 0..lags {
                        atb[r] += a[r] * b;
                        let row = &mut ata[r * (r + 1) / 2..][..=r];
                        for (c, e) in row.iter_mut().enumerate() {
                            *e += a[r] * a[c];
                        }
                    }
                }
            }
            self.contributions.push_back(contrib);
            while self.contributions.len() > self.window {
                self.contributions.pop_front();
            }
        }
    }

    /// The prediction of the next value into `out`; the last value while fewer than two are known.
    pub fn predict(&self, out: &mut [f64]) {
        let l = self.past.len();
        let Some(last) = self.past.back() else { return };
        if l < 2 {
            for (o, (v, s)) in out.iter_mut().zip(last.iter().zip(&self.scale)) {
                *o = v / s;
            }
            return;
        }
        let prev = &self.past[l - 2];
        // A component exactly zero a step ago has just appeared (a wheelset coming onto the structure):
        // it is held, not extrapolated from the jump.
        let mut pred: Vec<f64> = (0..last.len()).map(|j| if prev[j] == 0.0 { last[j] } else { 2.0 * last[j] - prev[j] }).collect();
        if self.lags > 0 && self.contributions.len() == self.window && l >= self.lags + 2 {
            let (lags, share) = (self.lags, self.share());
            let mut sum = vec![0.0; share];
            for (gi, g) in self.groups.iter().enumerate() {
                // The steps' shares summed oldest first (on the lower triangle only: AᵀA is symmetric).
                sum.fill(0.0);
                for c in &self.contributions {
                    for (s, v) in sum.iter_mut().zip(&c[gi * share..(gi + 1) * share]) {
                        *s += v;
                    }
                }
                let mut ata = DMatrix::<f64>::zeros(lags, lags);
                for r in 0..lags {
                    for c in 0..=r {
                        let v = sum[r * (r + 1) / 2 + c];
                        ata[(r, c)] = v;
                        ata[(c, r)] = v;
                    }
                }
                let atb = DVector::from_column_slice(&sum[share - lags..]);
                // A small ridge keeps a group with (nearly) no motion solvable.
                let ridge = 1e-9 * ata.trace() / self.lags as f64 + f64::MIN_POSITIVE;
                for d in 0..self.lags {
                    ata[(d, d)] += ridge;
                }
                let Some(ch) = ata.cholesky() else { continue };
                let coef = ch.solve(&atb);
                if !coef.iter().all(|v| v.is_finite()) {
                    continue;
                }
                for &j in g {
                    if (l - self.lags - 2..l).any(|i| self.past[i][j] == 0.0) {
                        continue;
                    }
                    let mut corr = 0.0;
                    for k in 0..self.lags {
                        corr += coef[k] * (self.past[l - 1 - k][j] - self.past[l - 2 - k][j]);
                    }
                    pred[j] += corr;
                }
            }
        }
        for (o, (v, s)) in out.iter_mut().zip(pred.iter().zip(&self.scale)) {
            *o = v / s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sinusoid plus a trend, sampled at 7.2 samples per period (what linear extrapolation misses):
    /// x_n = a·sin(ωn + φ_j) + b·n per component. A sinusoid obeys x_{n+1} = 2cos(ω)x_n − x_{n−1}
    /// exactly, so with two or more lags the fitted model predicts it to rounding, whatever the phases.
    #[test]
    fn periodic_series_is_predicted_where_linear_extrapolation_is_not() {
        let w = 2.0 * std::f64::consts::PI / 7.2;
        let series = |n: usize, j: usize| 1e-5 * (w * n as f64 + 0.7 * j as f64).sin() + 3e-7 * n as f64;
        let names: Vec<String> = (0..6).map(|j| format!("wheelset[{}].left.uz", j + 1)).collect();
        let groups = Extrapolator::groups_by_quantity(&names);
        assert_eq!(groups, vec![(0..6).collect::<Vec<_>>()]);
        let mut ar = Extrapolator::new(groups.clone(), vec![1e8; 6], 4, 20);
        let mut lin = Extrapolator::new(groups, vec![1e8; 6], 0, 20);
        let (mut worst_ar, mut worst_lin) = (0.0f64, 0.0f64);
        let mut out = vec![0.0; 6];
        for n in 0..80 {
            if n > 40 {
                ar.predict(&mut out);
                worst_ar = worst_ar.max((0..6).map(|j| (out[j] - series(n, j)).abs()).fold(0.0, f64::max));
                lin.predict(&mut out);
                worst_lin = worst_lin.max((0..6).map(|j| (out[j] - series(n, j)).abs()).fold(0.0, f64::max));
            }
            let x: Vec<f64> = (0..6).map(|j| series(n, j)).collect();
            ar.push(&x);
            lin.push(&x);
        }
        // Linear extrapolation errs by the second difference, up to (ω²)·1e-5 = 7.6e-6 m.
        assert!(worst_lin > 5e-6, "linear extrapolation error {worst_lin:e}");
        assert!(worst_ar < 1e-12, "fitted model error {worst_ar:e}");
    }

    #[test]
    fn falls_back_to_linear_extrapolation_until_the_window_is_full() {
        let mut ar = Extrapolator::new(vec![vec![0]], vec![1.0], 8, 30);
        let mut out = [0.0];
        ar.predict(&mut out);
        assert_eq!(out, [0.0]);
        ar.push(&[1.0]);
        ar.predict(&mut out);
        assert_eq!(out, [1.0]);
        ar.push(&[3.0]);
        ar.predict(&mut out);
        assert_eq!(out, [5.0]);
    }
}
