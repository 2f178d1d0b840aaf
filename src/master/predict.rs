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
    /// The last `window` steps' shares of the normal equations in a ring of `window` slots (one
    /// allocation, read in one sweep): a slot holds, group after group, the lower triangle of AᵀA by
    /// rows (`lags·(lags + 1)/2` values) followed by Aᵀb (`lags` values); see
    /// [`Extrapolator::share`].
    contributions: Vec<f64>,
    /// The slot of the oldest share.
    oldest: usize,
    /// Slots in use.
    filled: usize,
}

impl Extrapolator {
    /// `groups`: component indices whose model coefficients are shared; `scale`: weight of each
    /// component in the fit (1 / its tolerance, say); `lags` = 0 is linear extrapolation alone.
    pub fn new(groups: Vec<Vec<usize>>, scale: Vec<f64>, lags: usize, window: usize) -> Self {
        Self { lags, window: window.max(1), groups, scale, past: VecDeque::new(), contributions: Vec::new(), oldest: 0, filled: 0 }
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
        self.oldest = 0;
        self.filled = 0;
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
            let (lags, share) = (self.lags, self.share());
            let size = share * self.groups.len();
            self.contributions.resize(size * self.window, 0.0);
            let slot = if self.filled < self.window {
                self.filled += 1;
                (self.oldest + self.filled - 1) % self.window
            } else {
                let s = self.oldest;
                self.oldest = (self.oldest + 1) % self.window;
                s
            };
            let contrib = &mut self.contributions[slot * size..(slot + 1) * size];
            contrib.fill(0.0);
            // The values the model reads, newest first: `p[k]` is the value `k` steps back.
            let p: Vec<&[f64]> = (0..lags + 2).map(|k| self.past[m - k].as_slice()).collect();
            let mut a = vec![0.0; lags];
            for (g, part) in self.groups.iter().zip(contrib.chunks_exact_mut(share)) {
                let (ata, atb) = part.split_at_mut(share - lags);
                for &j in g {
                    if p.iter().any(|v| v[j] == 0.0) {
                        continue;
                    }
                    let b = p[0][j] - 2.0 * p[1][j] + p[2][j];
                    for (k, ak) in a.iter_mut().enumerate() {
                        *ak = p[1 + k][j] - p[2 + k][j];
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
        if self.lags > 0 && self.filled == self.window && l >= self.lags + 2 {
            let (lags, share) = (self.lags, self.share());
            let size = share * self.groups.len();
            // The steps' shares summed oldest first (on the lower triangle only: AᵀA is symmetric).
            let mut total = vec![0.0; size];
            for k in 0..self.filled {
                let slot = (self.oldest + k) % self.window;
                for (t, v) in total.iter_mut().zip(&self.contributions[slot * size..(slot + 1) * size]) {
                    *t += v;
                }
            }
            // The differences the correction reads, newest first.
            let p: Vec<&[f64]> = (0..lags + 2).map(|k| self.past[l - 1 - k].as_slice()).collect();
            for (g, sum) in self.groups.iter().zip(total.chunks_exact(share)) {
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
                    if p.iter().any(|v| v[j] == 0.0) {
                        continue;
                    }
                    let mut corr = 0.0;
                    for k in 0..lags {
                        corr += coef[k] * (p[k][j] - p[k + 1][j]);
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
