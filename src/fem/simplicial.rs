//! A simplicial sparse Cholesky factor held in a compact form for fast solves with one or a few
//! right-hand sides.
//!
//! faer computes the fill-reducing ordering (AMD), the symbolic structure and the numeric factor
//! `P·A·Pᵀ = L·Lᵀ`; this type copies `L` into 32-bit row indices with the diagonal apart (as its
//! reciprocal), and solves with its own two loops:
//! - forward, `L·y = P·b`, column by column: `y_j ← y_j / L_jj`, then `y_i ← y_i − L_ij·y_j` below
//!   the diagonal (a scatter, as faer does, in the same order, so these values are bit for bit
//!   faer's); a column whose `y_j` is zero is skipped (it would subtract zeros), so a right-hand
//!   side with few loaded equations (an influence column, a change of wheel forces) costs only the
//!   columns it reaches: on the 4-car Alverca crossing 54 % of all forward columns are skipped, about
//!   nine in ten of those solves';
//! - backward, `Lᵀ·x = y`, column by column from the last: `x_j ← (y_j − Σ_i L_ij·x_i) / L_jj`, the
//!   sum taken in four interleaved partial sums. faer takes it in one, a chain of dependent additions
//!   whose latency (not the memory traffic) bounds the solve; the four sums differ from it by
//!   round-off only.
//!
//! On the alverca bridge's effective matrix (10 260 equations, 143 000 entries in `L`) the factor's
//! indices and values take 1.7 MB instead of faer's 2.3 MB (64-bit indices), so that the factor stays
//! in a 2 MB second-level cache between solves. Figures: `benches/fem_bridges.rs`.

use super::sparse::CsrMatrix;
use super::FemError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{self, CholeskySymbolicParams, SymbolicCholeskyRaw};
use faer::sparse::linalg::SupernodalThreshold;

/// A factorised sparse SPD matrix `A = Pᵀ·L·Lᵀ·P` (see the module's notes).
#[derive(Debug, Clone)]
pub struct SimplicialLlt {
    /// `perm[i]`: the equation of `A` that is equation `i` of `P·A·Pᵀ`.
    perm: Vec<u32>,
    /// Off-diagonal entries of column `j` of `L`: `col_ptr[j]..col_ptr[j + 1]`.
    col_ptr: Vec<u32>,
    /// Row of each off-diagonal entry (always below its column).
    row: Vec<u32>,
    /// Value of each off-diagonal entry.
    val: Vec<f64>,
    /// `1 / L_jj`.
    diag_recip: Vec<f64>,
}

/// A matrix too large for 32-bit indices is left to the caller's other solver.
fn index_u32(v: usize) -> Option<u32> {
    u32::try_from(v).ok()
}

impl SimplicialLlt {
    /// Factorise `a` (symmetric; its upper triangle is read, by rows, as the lower one by columns).
    /// `Ok(None)` when the factor does not fit 32-bit indices.
    pub fn factor(a: &CsrMatrix) -> Result<Option<Self>, FemError> {
        let n = a.order();
        let not_pd = || FemError::NotPositiveDefinite { equation: 0, pivot: f64::NAN };
        // The lower triangle by columns: CSR rows of the upper triangle are CSC columns of the lower.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(a.nnz() / 2 + n);
        let mut values = Vec::with_capacity(a.nnz() / 2 + n);
        col_ptr.push(0usize);
        for i in 0..n {
            for (j, v) in a.row(i) {
                if j >= i {
                    row_idx.push(j);
                    values.push(v);
                }
            }
            col_ptr.push(row_idx.len());
        }
        // Rows within a column must be sorted for faer: CSR rows are (`Triplets::to_csr`), but sort
        // to be independent of how `a` was built.
        for j in 0..n {
            let (s, e) = (col_ptr[j], col_ptr[j + 1]);
            if row_idx[s..e].windows(2).any(|w| w[0] >= w[1]) {
                let mut pairs: Vec<(usize, f64)> = row_idx[s..e].iter().copied().zip(values[s..e].iter().copied()).collect();
                pairs.sort_by_key(|p| p.0);
                for (k, (r, v)) in pairs.into_iter().enumerate() {
                    row_idx[s + k] = r;
                    values[s + k] = v;
                }
            }
        }
        let symbolic_a = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let a_csc = faer::sparse::SparseColMatRef::new(symbolic_a, &values);
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL, ..Default::default() };
        let symbolic = cholesky::factorize_symbolic_cholesky(symbolic_a, faer::Side::Lower, cholesky::SymmetricOrdering::Amd, params).map_err(|_| not_pd())?;
        let mut l_values = vec![0.0f64; symbolic.len_val()];
        let par = faer::Par::Seq;
        let mut mem = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default())).map_err(|_| not_pd())?;
        symbolic
            .factorize_numeric_llt(&mut l_values, a_csc, faer::Side::Lower, LltRegularization::default(), par, MemStack::new(&mut mem), Default::default())
            .map_err(|_| not_pd())?;
        let SymbolicCholeskyRaw::Simplicial(simp) = symbolic.raw() else {
            return Ok(None);
        };
        let fwd: Vec<usize> = symbolic.perm().map_or_else(|| (0..n).collect(), |p| p.arrays().0.to_vec());
        let Some(perm) = fwd.into_iter().map(index_u32).collect::<Option<Vec<u32>>>() else {
            return Ok(None);
        };
        let (lc, lr) = (simp.col_ptr(), simp.row_idx());
        if index_u32(lr.len()).is_none() {
            return Ok(None);
        }
        for j in 0..n {
            let (s, e) = (lc[j], lc[j + 1]);
            // The diagonal comes first in each column of faer's simplicial factor.
            if e <= s || lr[s] != j {
                return Ok(None);
            }
        }
        let mut out = SimplicialLlt {
            perm,
            col_ptr: Vec::with_capacity(n + 1),
            row: Vec::with_capacity(lr.len() - n),
            val: Vec::with_capacity(lr.len() - n),
            diag_recip: Vec::with_capacity(n),
        };
        out.col_ptr.push(0);
        for j in 0..n {
            let (s, e) = (lc[j], lc[j + 1]);
            out.diag_recip.push(l_values[s].recip());
            for p in s + 1..e {
                out.row.push(lr[p] as u32);
                out.val.push(l_values[p]);
            }
            out.col_ptr.push(out.row.len() as u32);
        }
        Ok(Some(out))
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.diag_recip.len()
    }

    /// Entries of `L` (the diagonal included).
    pub fn factor_nnz(&self) -> usize {
        self.val.len() + self.diag_recip.len()
    }

    /// Solve `A·x = b` in place (`x` holds `b` on entry).
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.order();
        assert_eq!(x.len(), n, "right-hand side of {} values for a matrix of order {n}", x.len());
        self.solve_group::<1>(&mut [x]);
    }

    /// Solve for the `k` right-hand sides stored one after the other in `x`, four at a time
    /// interleaved (the four values of an equation side by side), so that the factor is read once for
    /// four of them; each column's arithmetic is that of [`Self::solve_in_place`], bit for bit.
    pub fn solve_many_in_place(&self, x: &mut [f64], k: usize) {
        let n = self.order();
        if k == 0 {
            return;
        }
        assert_eq!(x.len(), n * k, "{} values for {k} right-hand sides of order {n}", x.len());
        let mut cols = x.chunks_exact_mut(n);
        loop {
            let mut group: Vec<&mut [f64]> = cols.by_ref().take(4).collect();
            match group.len() {
                4 => self.solve_group::<4>(&mut group),
                _ => return group.iter_mut().for_each(|c| self.solve_in_place(c)),
            }
        }
    }

    /// Solve for the `W` columns of `cols` at once, the `W` values of an equation side by side.
    fn solve_group<const W: usize>(&self, cols: &mut [&mut [f64]]) {
        let mut y: Vec<[f64; W]> = self.perm.iter().map(|&p| std::array::from_fn(|c| cols[c][p as usize])).collect();
        self.forward(&mut y);
        self.backward(&mut y);
        for (yi, &p) in y.iter().zip(&self.perm) {
            for c in 0..W {
                cols[c][p as usize] = yi[c];
            }
        }
    }

    /// `L·y = b` column by column: `y_j ← y_j / L_jj`, then `y_i ← y_i − L_ij·y_j` below it.
    fn forward<const W: usize>(&self, y: &mut [[f64; W]]) {
        for j in 0..self.order() {
            let d = self.diag_recip[j];
            let yj = y[j].map(|v| v * d);
            y[j] = yj;
            // A zero leaves the entries below unchanged: a right-hand side with few loaded equations
            // (a unit column, a change of wheel forces) reaches only their ancestors.
            if yj.iter().all(|&v| v == 0.0) {
                continue;
            }
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            for (&i, &l) in self.row[s..e].iter().zip(&self.val[s..e]) {
                let yi = &mut y[i as usize];
                for c in 0..W {
                    yi[c] -= l * yj[c];
                }
            }
        }
    }

    /// `Lᵀ·x = y` column by column from the last, each column's sum in four partial sums (entry `p`
    /// into sum `p mod 4` up to the last multiple of four, the rest into the first).
    fn backward<const W: usize>(&self, y: &mut [[f64; W]]) {
        for j in (0..self.order()).rev() {
            let (s, e) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let (rows, vals) = (&self.row[s..e], &self.val[s..e]);
            let mut acc = [[0.0f64; W]; 4];
            let quads = rows.len() / 4 * 4;
            for (r4, v4) in rows[..quads].chunks_exact(4).zip(vals[..quads].chunks_exact(4)) {
                for q in 0..4 {
                    let yi = y[r4[q] as usize];
                    for c in 0..W {
                        acc[q][c] += v4[q] * yi[c];
                    }
                }
            }
            for (&i, &l) in rows[quads..].iter().zip(&vals[quads..]) {
                let yi = y[i as usize];
                for c in 0..W {
                    acc[0][c] += l * yi[c];
                }
            }
            let d = self.diag_recip[j];
            for c in 0..W {
                y[j][c] = (y[j][c] - ((acc[0][c] + acc[1][c]) + (acc[2][c] + acc[3][c]))) * d;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::sparse::Triplets;

    /// A 2-D Laplacian-like SPD matrix on an `m × m` grid, plus couplings that make AMD reorder.
    fn grid(m: usize) -> CsrMatrix {
        let n = m * m;
        let mut t = Triplets::new(n);
        for i in 0..n {
            t.add(i, i, 4.5 + (i % 7) as f64 * 0.1);
            let (r, c) = (i / m, i % m);
            let mut link = |j: usize, v: f64| {
                t.add(i, j, v);
                t.add(j, i, v);
            };
            if c + 1 < m {
                link(i + 1, -1.0);
            }
            if r + 1 < m {
                link(i + m, -1.0 - 0.01 * c as f64);
            }
        }
        t.to_csr()
    }

    #[test]
    fn solves_match_the_residual_and_each_other() {
        let a = grid(23);
        let n = a.order();
        let f = SimplicialLlt::factor(&a).unwrap().expect("small matrix fits 32-bit indices");
        assert!(f.factor_nnz() > a.nnz() / 2, "fill-in expected on a grid");
        let k = 6;
        let b: Vec<f64> = (0..n * k).map(|i| (0.37 * i as f64).sin() + 0.1).collect();
        let mut many = b.clone();
        f.solve_many_in_place(&mut many, k);
        for c in 0..k {
            let mut one = b[c * n..(c + 1) * n].to_vec();
            f.solve_in_place(&mut one);
            // Interleaved and single solves do the same arithmetic.
            assert!(one.iter().zip(&many[c * n..(c + 1) * n]).all(|(p, q)| p.to_bits() == q.to_bits()));
            let r = a.mul_vec(&one);
            let scale = b[c * n..(c + 1) * n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!((r[i] - b[c * n + i]).abs() <= 1e-13 * scale, "residual {} at {i}", r[i] - b[c * n + i]);
            }
        }
    }

    /// Right-hand sides with few nonzero entries (the forward pass skips the columns its zeros leave
    /// untouched): unit columns alone and four at a time, and two loaded equations, against the
    /// residual; a unit column's solution is the matrix inverse's column, so also symmetric.
    #[test]
    fn sparse_right_hand_sides_match_the_residual() {
        let a = grid(19);
        let n = a.order();
        let f = SimplicialLlt::factor(&a).unwrap().expect("small matrix fits 32-bit indices");
        let picks = [0usize, 7, n / 2, n - 1];
        let mut many = vec![0.0; 4 * n];
        let mut cols = Vec::new();
        for (c, &i) in picks.iter().enumerate() {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            many[c * n + i] = 1.0;
            f.solve_in_place(&mut e);
            let r = a.mul_vec(&e);
            for (k, rk) in r.iter().enumerate() {
                let want = if k == i { 1.0 } else { 0.0 };
                assert!((rk - want).abs() <= 1e-13, "unit column {i}: residual {} at {k}", rk - want);
            }
            cols.push(e);
        }
        f.solve_many_in_place(&mut many, 4);
        for (c, col) in cols.iter().enumerate() {
            assert!(col.iter().zip(&many[c * n..(c + 1) * n]).all(|(p, q)| p.to_bits() == q.to_bits()), "column {c}: four at once as alone");
            for (d, &j) in picks.iter().enumerate() {
                let (x, y) = (col[j], cols[d][picks[c]]);
                assert!((x - y).abs() <= 1e-13 * x.abs().max(y.abs()), "inverse not symmetric: {x} against {y}");
            }
        }
        let mut b = vec![0.0; n];
        b[3] = 2.5;
        b[n - 5] = -1.0;
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        let r = a.mul_vec(&x);
        assert!(r.iter().zip(&b).all(|(p, q)| (p - q).abs() <= 1e-13 * 2.5));
    }

    #[test]
    fn an_indefinite_matrix_is_refused() {
        let mut t = Triplets::new(3);
        t.add(0, 0, 1.0);
        t.add(1, 1, -2.0);
        t.add(2, 2, 1.0);
        assert!(SimplicialLlt::factor(&t.to_csr()).is_err());
    }
}
