//! Sparse symmetric positive-definite direct solvers behind one interface.
//!
//! Two are available and compared by `benches/fem_bridges.rs` on the bridges of the study:
//! - [`SolverKind::Band`]: the crate's band Cholesky on the RCM numbering of [`super::model`];
//! - [`SolverKind::Sparse`]: faer's simplicial sparse Cholesky (AMD fill-reducing ordering), solved
//!   by [`SimplicialLlt`]'s own loops (faer's own solver only for a factor beyond 32-bit indices).
//!
//! Measured (alverca, 10 284 DOFs; volga, 26 532 DOFs): step with 16 wheelsets 0.66 / 1.38 ms with
//! faer against 1.22 / 2.20 ms with the band solver; factorisation 11.6 / 27 ms against 35 / 50 ms.
//! `FeBridge` therefore defaults to [`SolverKind::Sparse`].
//!
//! Both are deterministic (faer is used without its thread pool), so a state round trip stays
//! bit-identical.

use super::banded::BandCholesky;
use super::simplicial::SimplicialLlt;
use super::sparse::CsrMatrix;
use super::FemError;
use faer::linalg::solvers::Solve;

/// Which factorisation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// Band Cholesky on the model's own (RCM) numbering.
    #[default]
    Band,
    /// faer's sparse Cholesky with AMD ordering.
    Sparse,
}

/// A factorised SPD matrix.
#[derive(Debug, Clone)]
pub enum SpdFactor {
    /// Band Cholesky.
    Band(BandCholesky),
    /// faer sparse LLᵀ (a factor too large for [`SimplicialLlt`]'s 32-bit indices).
    Sparse(Box<faer::sparse::linalg::solvers::Llt<usize, f64>>),
    /// faer's simplicial LLᵀ in the compact form of [`SimplicialLlt`].
    Simplicial(Box<SimplicialLlt>),
}

impl SpdFactor {
    /// Factorise `a` (symmetric; only the lower triangle is used).
    pub fn factor(kind: SolverKind, a: &CsrMatrix) -> Result<Self, FemError> {
        match kind {
            SolverKind::Band => Ok(SpdFactor::Band(BandCholesky::factor(a)?)),
            SolverKind::Sparse => {
                match SimplicialLlt::factor(a) {
                    Ok(Some(f)) => return Ok(SpdFactor::Simplicial(Box::new(f))),
                    Ok(None) => {}
                    // faer does not say where it broke down; the band factorisation does
                    Err(e) => return Err(BandCholesky::factor(a).err().unwrap_or(e)),
                }
                let n = a.order();
                let mut trip = Vec::with_capacity(a.nnz() / 2 + n);
                for i in 0..n {
                    for (j, v) in a.row(i) {
                        if j <= i {
                            trip.push(faer::sparse::Triplet::new(i, j, v));
                        }
                    }
                }
                let mat =
                    faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
                        .map_err(|_| FemError::NotPositiveDefinite {
                            equation: 0,
                            pivot: f64::NAN,
                        })?;
                match mat.sp_cholesky(faer::Side::Lower) {
                    Ok(llt) => Ok(SpdFactor::Sparse(Box::new(llt))),
                    // faer does not say where it broke down; the band factorisation does
                    Err(_) => Err(BandCholesky::factor(a).err().unwrap_or(
                        FemError::NotPositiveDefinite {
                            equation: 0,
                            pivot: f64::NAN,
                        },
                    )),
                }
            }
        }
    }

    /// Order of the factorised matrix.
    pub fn order(&self) -> usize {
        match self {
            SpdFactor::Band(f) => f.order(),
            SpdFactor::Sparse(f) => faer::linalg::solvers::ShapeCore::nrows(f.as_ref()),
            SpdFactor::Simplicial(f) => f.order(),
        }
    }

    /// Solve `A·X = B` in place for the `k` right-hand sides stored one after the other in `x`
    /// (column-major, `x.len()` a multiple of `k`): the factor is read once for several of them, and
    /// each column comes out bit for bit as from [`Self::solve_in_place`].
    pub fn solve_many_in_place(&self, x: &mut [f64], k: usize) {
        if k == 0 || x.is_empty() {
            return;
        }
        let n = x.len() / k;
        match self {
            SpdFactor::Band(f) => x.chunks_mut(n).for_each(|c| f.solve_in_place(c)),
            SpdFactor::Sparse(f) => f.solve_in_place(faer::MatMut::from_column_major_slice_mut(x, n, k)),
            SpdFactor::Simplicial(f) => f.solve_many_in_place(x, k),
        }
    }

    /// Solve `A·x = rhs` in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        match self {
            SpdFactor::Band(f) => f.solve_in_place(x),
            SpdFactor::Sparse(f) => {
                let n = x.len();
                let m = faer::MatMut::from_column_major_slice_mut(x, n, 1);
                f.solve_in_place(m);
            }
            SpdFactor::Simplicial(f) => f.solve_in_place(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::sparse::Triplets;

    #[test]
    fn both_solvers_agree() {
        let n = 40;
        let mut t = Triplets::new(n);
        for i in 0..n {
            t.add(i, i, 6.0);
            for d in [1, 7] {
                if i + d < n {
                    t.add(i, i + d, -1.0);
                    t.add(i + d, i, -1.0);
                }
            }
        }
        let a = t.to_csr();
        let rhs: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let mut x1 = rhs.clone();
        let mut x2 = rhs.clone();
        SpdFactor::factor(SolverKind::Band, &a)
            .unwrap()
            .solve_in_place(&mut x1);
        SpdFactor::factor(SolverKind::Sparse, &a)
            .unwrap()
            .solve_in_place(&mut x2);
        for i in 0..n {
            assert!((x1[i] - x2[i]).abs() < 1e-12);
        }
        let r = a.mul_vec(&x2);
        for i in 0..n {
            assert!((r[i] - rhs[i]).abs() < 1e-12);
        }
    }
}
