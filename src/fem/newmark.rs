//! Implicit time stepping of `M·a + C·v + K·u = f(t)`: Newmark's average-acceleration rule and the
//! HHT-α method (Hilber, Hughes & Taylor 1977), in acceleration form.
//!
//! HHT-α with `α ∈ [−1/3, 0]` balances the equation at `t_{n+1+α}`:
//! `M·a_{n+1} + (1+α)(C·v_{n+1} + K·u_{n+1}) − α(C·v_n + K·u_n) = (1+α)f_{n+1} − α f_n`,
//! with `β = (1−α)²/4`, `γ = 1/2 − α`; `α = 0` is the average-acceleration rule (unconditionally stable,
//! no numerical damping, second-order accurate). The effective matrix
//! `M + (1+α)(γh·C + βh²·K)` is factorised once for a step `h` and reused while `h` stays the same.

use super::solver::{SolverKind, SpdFactor};
use super::sparse::CsrMatrix;
use super::FemError;

/// The three matrices of a linear structural model, all of the same order.
#[derive(Debug, Clone)]
pub struct LinearDynamics {
    /// Mass matrix, kg (and kg·m² for rotations).
    pub m: CsrMatrix,
    /// Viscous damping matrix, N·s/m.
    pub c: CsrMatrix,
    /// Stiffness matrix, N/m.
    pub k: CsrMatrix,
}

/// Parameters of the HHT-α family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HhtParameters {
    /// α ∈ [−1/3, 0]; 0 gives Newmark average acceleration.
    pub alpha: f64,
    /// Newmark β.
    pub beta: f64,
    /// Newmark γ.
    pub gamma: f64,
}

impl HhtParameters {
    /// The HHT-α scheme with the given α (second-order accurate, unconditionally stable).
    pub fn hht(alpha: f64) -> Self {
        Self {
            alpha,
            beta: (1.0 - alpha) * (1.0 - alpha) / 4.0,
            gamma: 0.5 - alpha,
        }
    }
}

/// A stepping engine: the parameters, the cached factorisation for the current step and scratch space.
#[derive(Debug, Clone)]
pub struct HhtIntegrator {
    params: HhtParameters,
    solver: SolverKind,
    /// The factorised effective matrix and the step it is for; shared with the threads that solve
    /// influence columns ahead of need (`structure::prefetch`).
    factor: Option<(f64, std::sync::Arc<SpdFactor>)>,
    factorisations: usize,
    /// `C` and `K` on their merged pattern, made with the factor (see [`PairedRows`]).
    paired: Option<std::sync::Arc<PairedRows>>,
    rhs: Vec<f64>,
    ut: Vec<f64>,
    vt: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
}

impl HhtIntegrator {
    /// A new integrator for systems of order `n`.
    pub fn new(params: HhtParameters, n: usize) -> Self {
        Self::with_solver(params, n, SolverKind::Band)
    }

    /// A new integrator for systems of order `n` using the given direct solver.
    pub fn with_solver(params: HhtParameters, n: usize, solver: SolverKind) -> Self {
        Self {
            params,
            solver,
            factor: None,
            factorisations: 0,
            paired: None,
            rhs: vec![0.0; n],
            ut: vec![0.0; n],
            vt: vec![0.0; n],
            tmp: vec![0.0; n],
            tmp2: vec![0.0; n],
        }
    }

    /// Number of factorisations of the effective matrix made so far.
    pub fn factorisations(&self) -> usize {
        self.factorisations
    }

    /// The scheme's parameters.
    pub fn params(&self) -> HhtParameters {
        self.params
    }

    /// Whether the effective matrix for step `h` is factorised already.
    pub fn has_factor_for(&self, h: f64) -> bool {
        matches!(&self.factor, Some((hf, _)) if *hf == h)
    }

    fn ensure_factor(&mut self, sys: &LinearDynamics, h: f64) -> Result<(), FemError> {
        if self.has_factor_for(h) {
            return Ok(());
        }
        let p = self.params;
        let a = 1.0 + p.alpha;
        let kc = CsrMatrix::linear_combination(a * p.gamma * h, &sys.c, a * p.beta * h * h, &sys.k);
        let eff = CsrMatrix::linear_combination(1.0, &sys.m, 1.0, &kc);
        self.factor = Some((h, std::sync::Arc::new(SpdFactor::factor(self.solver, &eff)?)));
        self.factorisations += 1;
        self.paired = Some(std::sync::Arc::new(PairedRows::new(&sys.c, &sys.k)));
        Ok(())
    }

    /// The change of the end-of-step acceleration caused by a change `df` of the end-of-step load,
    /// in place: `Δa = (1 + α)·K_eff⁻¹·df` (the step is affine in `f_{n+1}`). Returns the factors that
    /// turn `Δa` into the changes of displacement and velocity, `(β·h², γ·h)`.
    pub fn end_load_response(&mut self, sys: &LinearDynamics, h: f64, df: &mut [f64]) -> Result<(f64, f64), FemError> {
        self.ensure_factor(sys, h)?;
        let HhtParameters { alpha, beta, gamma } = self.params;
        let (_, f) = self.factor.as_ref().expect("factorised above");
        f.solve_in_place(df);
        for x in df.iter_mut() {
            *x *= 1.0 + alpha;
        }
        Ok((beta * h * h, gamma * h))
    }

    /// The factorised effective matrix for step `h` (factorised now if needed) and the scale `1 + α`
    /// of [`HhtIntegrator::end_load_response`]: `Δa = scale·K_eff⁻¹·df`.
    pub fn shared_factor(&mut self, sys: &LinearDynamics, h: f64) -> Result<(std::sync::Arc<SpdFactor>, f64), FemError> {
        self.ensure_factor(sys, h)?;
        let (_, f) = self.factor.as_ref().expect("factorised above");
        Ok((std::sync::Arc::clone(f), 1.0 + self.params.alpha))
    }

    /// The factors `(β·h², γ·h)` of [`HhtIntegrator::end_load_response`].
    pub fn response_factors(&self, h: f64) -> (f64, f64) {
        (self.params.beta * h * h, self.params.gamma * h)
    }

    /// Advance `(u, v, a)` from `t` to `t + h` under the loads `f_n` at `t` and `f_n1` at `t + h`.
    pub fn step(
        &mut self,
        sys: &LinearDynamics,
        h: f64,
        u: &mut [f64],
        v: &mut [f64],
        a: &mut [f64],
        f_n: &[f64],
        f_n1: &[f64],
    ) -> Result<(), FemError> {
        self.ensure_factor(sys, h)?;
        let HhtParameters { alpha, beta, gamma } = self.params;
        let n = u.len();
        // predictors
        for i in 0..n {
            self.ut[i] = u[i] + h * v[i] + h * h * (0.5 - beta) * a[i];
            self.vt[i] = v[i] + h * (1.0 - gamma) * a[i];
        }
        // rhs = (1+α) f_{n+1} − α f_n − C[(1+α) ṽ − α v_n] − K[(1+α) ũ − α u_n]
        for i in 0..n {
            self.rhs[i] = (1.0 + alpha) * f_n1[i] - alpha * f_n[i];
            self.tmp[i] = (1.0 + alpha) * self.vt[i] - alpha * v[i];
        }
        for i in 0..n {
            self.tmp2[i] = (1.0 + alpha) * self.ut[i] - alpha * u[i];
        }
        self.paired.as_ref().expect("made with the factor").sub_mul(&self.tmp, &self.tmp2, &mut self.rhs);
        let (_, f) = self.factor.as_ref().expect("factorised above");
        f.solve_in_place(&mut self.rhs);
        for i in 0..n {
            a[i] = self.rhs[i];
            u[i] = self.ut[i] + beta * h * h * a[i];
            v[i] = self.vt[i] + gamma * h * a[i];
        }
        Ok(())
    }
}

/// Two matrices of one order on the union of their patterns, row by row, one value of each per
/// entry (0 where a matrix has none): `y −= C·x_c + K·x_k` in one pass over one index array instead
/// of two, with the two rows' sums as independent chains. Each sum takes its matrix's entries in
/// column order, as [`sub_mul`] does, and an added zero leaves a sum unchanged, so `y` comes out bit
/// for bit as from `sub_mul(C, x_c, y)` then `sub_mul(K, x_k, y)`.
#[derive(Debug)]
struct PairedRows {
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    c: Vec<f64>,
    k: Vec<f64>,
}

impl PairedRows {
    fn new(c: &CsrMatrix, k: &CsrMatrix) -> Self {
        let n = c.order();
        let mut out = PairedRows { row_ptr: vec![0], cols: Vec::new(), c: Vec::new(), k: Vec::new() };
        for i in 0..n {
            let (mut rc, mut rk) = (c.row(i).peekable(), k.row(i).peekable());
            loop {
                let (j, vc, vk) = match (rc.peek().copied(), rk.peek().copied()) {
                    (None, None) => break,
                    (Some((jc, vc)), Some((jk, vk))) if jc == jk => {
                        rc.next();
                        rk.next();
                        (jc, vc, vk)
                    }
                    (Some((jc, vc)), Some((jk, _))) if jc < jk => {
                        rc.next();
                        (jc, vc, 0.0)
                    }
                    (Some((jc, vc)), None) => {
                        rc.next();
                        (jc, vc, 0.0)
                    }
                    (_, Some((jk, vk))) => {
                        rk.next();
                        (jk, 0.0, vk)
                    }
                };
                out.cols.push(j as u32);
                out.c.push(vc);
                out.k.push(vk);
            }
            out.row_ptr.push(out.cols.len());
        }
        out
    }

    fn sub_mul(&self, xc: &[f64], xk: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let (s, e) = (self.row_ptr[i], self.row_ptr[i + 1]);
            let (mut sc, mut sk) = (0.0, 0.0);
            for ((&j, &c), &k) in self.cols[s..e].iter().zip(&self.c[s..e]).zip(&self.k[s..e]) {
                sc += c * xc[j as usize];
                sk += k * xk[j as usize];
            }
            *yi -= sc;
            *yi -= sk;
        }
    }
}

/// `y −= A·x` (the two passes [`PairedRows::sub_mul`] makes in one).
#[cfg(test)]
fn sub_mul(a: &CsrMatrix, x: &[f64], y: &mut [f64]) {
    for (i, yi) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, v) in a.row(i) {
            s += v * x[j];
        }
        *yi -= s;
    }
}

/// Rayleigh coefficients `(a0, a1)` of `C = a0·M + a1·K` giving damping ratios `zeta1` at `omega1` and
/// `zeta2` at `omega2` (rad/s): `ζ(ω) = a0/(2ω) + a1·ω/2`.
pub fn rayleigh_coefficients(omega1: f64, zeta1: f64, omega2: f64, zeta2: f64) -> (f64, f64) {
    let det = omega2 / omega1 - omega1 / omega2;
    let a1 = 2.0 * (zeta2 / omega1 - zeta1 / omega2) / det;
    let a0 = 2.0 * (zeta1 * omega2 - zeta2 * omega1) / det;
    (a0, a1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::sparse::Triplets;

    #[test]
    fn paired_rows_give_the_two_products_bit_for_bit() {
        // Two different patterns (C misses some of K's entries and has some K lacks) and values of
        // mixed signs and sizes, so that the order of the additions shows in the last bits.
        let n = 57;
        let (mut c, mut k) = (Triplets::new(n), Triplets::new(n));
        for i in 0..n {
            for d in [0usize, 1, 3, 8, 20] {
                let j = (i + d) % n;
                let v = ((i * 31 + d * 17) as f64).sin() * 10f64.powi((i % 5) as i32 - 2);
                if d != 3 {
                    k.add(i, j, v);
                }
                if d != 8 {
                    c.add(i, j, 0.7 * v + 1e-3 * d as f64);
                }
            }
        }
        let (c, k) = (c.to_csr(), k.to_csr());
        let xc: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos() * 1e3).collect();
        let xk: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin() - 0.2).collect();
        let y0: Vec<f64> = (0..n).map(|i| (i as f64 - 20.0) * 0.37).collect();
        let mut two = y0.clone();
        sub_mul(&c, &xc, &mut two);
        sub_mul(&k, &xk, &mut two);
        let mut one = y0;
        PairedRows::new(&c, &k).sub_mul(&xc, &xk, &mut one);
        assert!(one.iter().zip(&two).all(|(a, b)| a.to_bits() == b.to_bits()), "{one:?} against {two:?}");
    }

    fn one_dof(m: f64, c: f64, k: f64) -> LinearDynamics {
        let mk = |v: f64| {
            let mut t = Triplets::new(1);
            t.add(0, 0, v);
            t.to_csr()
        };
        LinearDynamics {
            m: mk(m),
            c: mk(c),
            k: mk(k),
        }
    }

    /// Exact response of a damped oscillator at rest under a step force F0 applied at t = 0.
    fn exact_step(t: f64, omega: f64, zeta: f64, ustat: f64) -> f64 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        ustat
            * (1.0
                - (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin()))
    }

    fn max_error(alpha: f64, h: f64) -> f64 {
        let (m, omega, zeta, f0) = (2.0, 2.0 * std::f64::consts::PI * 1.5, 0.03, 10.0);
        let k = m * omega * omega;
        let sys = one_dof(m, 2.0 * zeta * omega * m, k);
        let mut integ = HhtIntegrator::new(HhtParameters::hht(alpha), 1);
        let (mut u, mut v, mut a) = ([0.0], [0.0], [f0 / m]);
        let steps = (4.0 / h).round() as usize;
        let mut err: f64 = 0.0;
        for s in 1..=steps {
            integ
                .step(&sys, h, &mut u, &mut v, &mut a, &[f0], &[f0])
                .unwrap();
            err = err.max((u[0] - exact_step(s as f64 * h, omega, zeta, f0 / k)).abs());
        }
        err / (f0 / k)
    }

    #[test]
    fn hht_alpha_one_dof_matches_the_exact_solution_with_second_order_convergence() {
        for alpha in [0.0, -0.05, -0.3] {
            let e1 = max_error(alpha, 2e-3);
            let e2 = max_error(alpha, 1e-3);
            // 6 periods at ω·h = 0.019: phase error ≈ (ωh)²/12 per radian, amplitude decay from α
            assert!(
                e2 < 5e-4,
                "alpha {alpha}: max error {e2} of the static deflection"
            );
            let order = (e1 / e2).log2();
            eprintln!("HHT alpha {alpha}: max error {e2:.3e} of the static deflection at h = 1 ms, order {order:.2}");
            assert!(
                (1.8..2.3).contains(&order),
                "alpha {alpha}: observed order {order} ({e1} → {e2})"
            );
        }
    }

    #[test]
    fn rayleigh_coefficients_hit_both_targets() {
        let (a0, a1) = rayleigh_coefficients(10.0, 0.02, 40.0, 0.03);
        assert!((a0 / 20.0 + a1 * 5.0 - 0.02).abs() < 1e-14);
        assert!((a0 / 80.0 + a1 * 20.0 - 0.03).abs() < 1e-14);
    }
}
