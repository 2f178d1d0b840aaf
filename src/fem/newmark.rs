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
    rhs: Vec<f64>,
    ut: Vec<f64>,
    vt: Vec<f64>,
    tmp: Vec<f64>,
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
            rhs: vec![0.0; n],
            ut: vec![0.0; n],
            vt: vec![0.0; n],
            tmp: vec![0.0; n],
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

    /// [`HhtIntegrator::end_load_response`] for `k` load changes stored one after the other in `df`
    /// (column-major), solved together.
    pub fn end_load_responses(&mut self, sys: &LinearDynamics, h: f64, df: &mut [f64], k: usize) -> Result<(f64, f64), FemError> {
        self.ensure_factor(sys, h)?;
        let HhtParameters { alpha, beta, gamma } = self.params;
        let (_, f) = self.factor.as_ref().expect("factorised above");
        f.solve_many_in_place(df, k);
        for x in df.iter_mut() {
            *x *= 1.0 + alpha;
        }
        Ok((beta * h * h, gamma * h))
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
        sub_mul(&sys.c, &self.tmp, &mut self.rhs);
        for i in 0..n {
            self.tmp[i] = (1.0 + alpha) * self.ut[i] - alpha * u[i];
        }
        sub_mul(&sys.k, &self.tmp, &mut self.rhs);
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

/// `y −= A·x`.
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
