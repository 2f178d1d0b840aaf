//! Cubic splines on a uniform grid: C2 (continuous value, slope and curvature), O(1) evaluation.
//!
//! The profiles and the Hertz coefficient tables are evaluated millions of times per analysis, so they are
//! resampled once onto a uniform grid where locating the interval is one multiplication.

/// A natural cubic spline through values sampled at `x0 + i·h`, `i = 0..n`.
///
/// Value, first and second derivative are continuous everywhere inside `[x0, x0 + (n−1)·h]`; outside,
/// the spline is extended linearly from its end slope (so a search that strays past the end of a profile
/// sees a straight continuation, never a polynomial blow-up).
#[derive(Debug, Clone)]
pub struct UniformSpline {
    x0: f64,
    h: f64,
    inv_h: f64,
    t_last: f64,
    y: Vec<f64>,
    /// Per interval: y0, y1, m0·h²/6, m1·h²/6, (y1 − y0)/h, m0·h/6, m1·h/6, m0, m1 — everything one
    /// evaluation needs, in one cache line and behind one bounds check.
    seg: Vec<[f64; 9]>,
    /// Value and slope at the first and the last node (the linear extensions beyond the grid).
    ends: [f64; 4],
}

impl UniformSpline {
    /// Builds the natural spline (zero second derivative at both ends) through `y` sampled at
    /// `x0 + i·h`. Needs at least 3 values and `h > 0`; the callers check both.
    pub fn natural(x0: f64, h: f64, y: Vec<f64>) -> Self {
        let n = y.len();
        // (Below 2³¹ nodes, so that the interval index can pass through i32 in `eval` and `value`.)
        debug_assert!(n >= 3 && h > 0.0 && n < i32::MAX as usize);
        // Tridiagonal system for the interior second derivatives: m[i-1] + 4 m[i] + m[i+1] = 6/h² Δ²y.
        let mut m = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        let s = 6.0 / (h * h);
        for i in 1..n - 1 {
            let rhs = s * (y[i + 1] - 2.0 * y[i] + y[i - 1]);
            let denom = 4.0 - c[i - 1];
            c[i] = 1.0 / denom;
            d[i] = (rhs - d[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            m[i] = d[i] - c[i] * m[i + 1];
        }
        let h2_6 = h * h / 6.0;
        let h_6 = h / 6.0;
        let seg = (0..n - 1)
            .map(|i| [y[i], y[i + 1], m[i] * h2_6, m[i + 1] * h2_6, (y[i + 1] - y[i]) / h, m[i] * h_6, m[i + 1] * h_6, m[i], m[i + 1]])
            .collect();
        let mut sp = Self { x0, h, inv_h: 1.0 / h, t_last: (n - 1) as f64, y, seg, ends: [0.0; 4] };
        let (y0, d0, _) = sp.eval_in(0, 0.0);
        let (y1, d1, _) = sp.eval_in(sp.seg.len() - 1, 1.0);
        sp.ends = [y0, d0, y1, d1];
        sp
    }

    /// First abscissa, in the unit of the data.
    pub fn x_min(&self) -> f64 {
        self.x0
    }

    /// Last abscissa.
    pub fn x_max(&self) -> f64 {
        self.x0 + self.h * (self.y.len() - 1) as f64
    }

    /// Grid step.
    pub fn step(&self) -> f64 {
        self.h
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Always false: a spline has at least 3 nodes.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Node values.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// Value, first and second derivative at `x`.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let t = (x - self.x0) * self.inv_h;
        if t >= 0.0 && t < self.t_last {
            // Through i32 (one conversion instruction each way on x86-64; the grid has far fewer than
            // 2³¹ nodes, and the integer is exact either way, so the result is the same).
            let k = t as i32;
            return self.eval_in(k as usize, t - k as f64);
        }
        self.eval_outside(x, t)
    }

    #[cold]
    fn eval_outside(&self, x: f64, t: f64) -> (f64, f64, f64) {
        let [y0, d0, y1, d1] = self.ends;
        if !(t >= 0.0) {
            // Left of the grid (or NaN): linear extension.
            (y0 + d0 * (x - self.x0), d0, 0.0)
        } else {
            (y1 + d1 * (x - self.x_max()), d1, 0.0)
        }
    }

    /// Value only.
    #[inline(always)]
    pub fn value(&self, x: f64) -> f64 {
        let t = (x - self.x0) * self.inv_h;
        if t >= 0.0 && t < self.t_last {
            let k = t as i32;
            let (i, u) = (k as usize, t - k as f64);
            let v = 1.0 - u;
            let c = &self.seg[i];
            v * c[0] + u * c[1] + (v * v * v - v) * c[2] + (u * u * u - u) * c[3]
        } else {
            self.eval_outside(x, t).0
        }
    }

    #[inline(always)]
    fn eval_in(&self, i: usize, u: f64) -> (f64, f64, f64) {
        let c = &self.seg[i];
        let v = 1.0 - u;
        let val = v * c[0] + u * c[1] + (v * v * v - v) * c[2] + (u * u * u - u) * c[3];
        let d1 = c[4] + (1.0 - 3.0 * v * v) * c[5] + (3.0 * u * u - 1.0) * c[6];
        let d2 = v * c[7] + u * c[8];
        (val, d1, d2)
    }
}

/// A natural cubic spline through scattered points with strictly increasing abscissae, used once to
/// carry a measured point table onto the uniform grid.
pub(crate) fn natural_scattered(x: &[f64], y: &[f64]) -> impl Fn(f64) -> f64 {
    let x = x.to_vec();
    let y = y.to_vec();
    let n = x.len();
    let mut m = vec![0.0; n];
    if n >= 3 {
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        for i in 1..n - 1 {
            let h0 = x[i] - x[i - 1];
            let h1 = x[i + 1] - x[i];
            let a = h0;
            let b = 2.0 * (h0 + h1);
            let cc = h1;
            let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
            let denom = b - a * c[i - 1];
            c[i] = cc / denom;
            d[i] = (rhs - a * d[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            m[i] = d[i] - c[i] * m[i + 1];
        }
    }
    move |t: f64| {
        let i = match x.partition_point(|&xi| xi <= t) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        let h = x[i + 1] - x[i];
        let u = ((t - x[i]) / h).clamp(0.0, 1.0);
        let v = 1.0 - u;
        v * y[i] + u * y[i + 1] + h * h / 6.0 * ((v * v * v - v) * m[i] + (u * u * u - u) * m[i + 1])
    }
}

/// Whittaker smoother: minimises Σ (z_i − y_i)² + λ Σ (Δ² z_i)², a penalised least-squares fit whose
/// result keeps the uniform grid. Solved with a banded (pentadiagonal) Cholesky factorisation.
/// `lambda = 0` returns the data unchanged.
pub(crate) fn whittaker(y: &[f64], lambda: f64) -> Vec<f64> {
    let n = y.len();
    if lambda <= 0.0 || n < 5 {
        return y.to_vec();
    }
    // Matrix I + λ DᵀD, D the second-difference operator; symmetric with bandwidth 2.
    let mut diag = vec![0.0; n];
    let mut off1 = vec![0.0; n];
    let mut off2 = vec![0.0; n];
    for k in 0..n - 2 {
        // Row k of D: [1, -2, 1] at columns k, k+1, k+2.
        let cols = [k, k + 1, k + 2];
        let w = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in a..3 {
                let v = lambda * w[a] * w[b];
                let (i, j) = (cols[a], cols[b]);
                match j - i {
                    0 => diag[i] += v,
                    1 => off1[i] += v,
                    _ => off2[i] += v,
                }
            }
        }
    }
    for d in diag.iter_mut() {
        *d += 1.0;
    }
    // Banded LDLᵀ.
    let mut l1 = vec![0.0; n];
    let mut l2 = vec![0.0; n];
    let mut dd = vec![0.0; n];
    for i in 0..n {
        let mut di = diag[i];
        if i >= 1 {
            di -= l1[i - 1] * l1[i - 1] * dd[i - 1];
        }
        if i >= 2 {
            di -= l2[i - 2] * l2[i - 2] * dd[i - 2];
        }
        dd[i] = di;
        if i + 1 < n {
            let mut v = off1[i];
            if i >= 1 {
                v -= l1[i - 1] * l2[i - 1] * dd[i - 1];
            }
            l1[i] = v / di;
        }
        if i + 2 < n {
            l2[i] = off2[i] / di;
        }
    }
    let mut z = y.to_vec();
    for i in 0..n {
        if i >= 1 {
            z[i] -= l1[i - 1] * z[i - 1];
        }
        if i >= 2 {
            z[i] -= l2[i - 2] * z[i - 2];
        }
    }
    for i in 0..n {
        z[i] /= dd[i];
    }
    for i in (0..n).rev() {
        if i + 1 < n {
            z[i] -= l1[i] * z[i + 1];
        }
        if i + 2 < n {
            z[i] -= l2[i] * z[i + 2];
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_cubic_in_the_interior_and_its_curvature() {
        // A parabola is reproduced by the natural spline up to end effects that decay like (2-√3)^k.
        let h = 0.01;
        let y: Vec<f64> = (0..401).map(|i| {
            let x = i as f64 * h;
            0.3 * x * x - x
        }).collect();
        let s = UniformSpline::natural(0.0, h, y);
        let (v, d, c) = s.eval(2.005);
        assert!((v - (0.3 * 2.005f64.powi(2) - 2.005)).abs() < 1e-10);
        assert!((d - (0.6 * 2.005 - 1.0)).abs() < 1e-8);
        assert!((c - 0.6).abs() < 1e-6);
    }

    #[test]
    fn whittaker_keeps_a_straight_line() {
        let y: Vec<f64> = (0..50).map(|i| 2.0 * i as f64 + 1.0).collect();
        let z = whittaker(&y, 100.0);
        for (a, b) in y.iter().zip(&z) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}
