//! Sparse matrices for assembly: a triplet (coordinate) builder and a compressed-row matrix.
//!
//! Global matrices of a structure are assembled element by element into [`Triplets`]; duplicates are
//! summed when the builder is compressed into a [`CsrMatrix`]. Matrices are stored in full (both
//! triangles) even when symmetric, so that a product is one pass over the rows.

/// A matrix under assembly: a list of `(row, column, value)` entries; duplicates add up.
#[derive(Debug, Clone, Default)]
pub struct Triplets {
    n: usize,
    entries: Vec<(usize, usize, f64)>,
}

impl Triplets {
    /// An empty `n × n` matrix.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            entries: Vec::new(),
        }
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Add `value` at `(row, col)`. Indices must be below the order (checked in debug builds).
    pub fn add(&mut self, row: usize, col: usize, value: f64) {
        debug_assert!(
            row < self.n && col < self.n,
            "triplet ({row}, {col}) outside order {}",
            self.n
        );
        if value != 0.0 {
            self.entries.push((row, col, value));
        }
    }

    /// Compress into CSR, summing duplicates; entries are sorted by column within each row.
    pub fn to_csr(&self) -> CsrMatrix {
        // A stable sort by (row, column), so duplicates add up in the order they were added: a
        // counting sort by row (stable by construction), then a stable sort by column inside each
        // row. The same order as one stable sort of all entries by (row, column), in linear time for
        // the rows instead of n·log n over the whole list.
        let mut start = vec![0usize; self.n + 1];
        for &(r, _, _) in &self.entries {
            start[r + 1] += 1;
        }
        for i in 0..self.n {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let mut by_row = vec![(0usize, 0.0f64); self.entries.len()];
        for &(r, c, v) in &self.entries {
            by_row[next[r]] = (c, v);
            next[r] += 1;
        }
        let mut row_ptr = vec![0usize; self.n + 1];
        let mut cols = Vec::with_capacity(by_row.len());
        let mut vals: Vec<f64> = Vec::with_capacity(by_row.len());
        for r in 0..self.n {
            let row = &mut by_row[start[r]..start[r + 1]];
            row.sort_by_key(|e| e.0);
            let mut last = None;
            for &(c, v) in row.iter() {
                if last == Some(c) {
                    *vals.last_mut().expect("a previous entry exists") += v;
                } else {
                    cols.push(c);
                    vals.push(v);
                    last = Some(c);
                }
            }
            row_ptr[r + 1] = cols.len();
        }
        CsrMatrix {
            n: self.n,
            row_ptr,
            cols,
            vals,
        }
    }
}

/// A square matrix in compressed sparse row form.
#[derive(Debug, Clone, PartialEq)]
pub struct CsrMatrix {
    n: usize,
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl CsrMatrix {
    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// Stored entries of row `i` as `(column, value)`.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        self.cols[r.clone()]
            .iter()
            .copied()
            .zip(self.vals[r].iter().copied())
    }

    /// Entry `(i, j)`, zero when not stored.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.row(i).find(|&(c, _)| c == j).map_or(0.0, |(_, v)| v)
    }

    /// `y = A·x`.
    pub fn mul_vec_into(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.n) {
            let mut s = 0.0;
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                s += self.vals[p] * x[self.cols[p]];
            }
            *yi = s;
        }
    }

    /// `A·x` as a new vector.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        self.mul_vec_into(x, &mut y);
        y
    }

    /// `a·A + b·B` for two matrices of the same order (patterns are merged).
    pub fn linear_combination(a: f64, ma: &CsrMatrix, b: f64, mb: &CsrMatrix) -> CsrMatrix {
        assert_eq!(
            ma.n, mb.n,
            "linear combination of matrices of different order"
        );
        let mut t = Triplets::new(ma.n);
        for i in 0..ma.n {
            for (j, v) in ma.row(i) {
                t.add(i, j, a * v);
            }
            for (j, v) in mb.row(i) {
                t.add(i, j, b * v);
            }
        }
        t.to_csr()
    }

    /// Largest `|i − j|` over the stored entries (the half-bandwidth).
    pub fn half_bandwidth(&self) -> usize {
        let mut bw = 0;
        for i in 0..self.n {
            for (j, _) in self.row(i) {
                bw = bw.max(i.abs_diff(j));
            }
        }
        bw
    }

    /// The matrix as a dense nalgebra matrix (for small eigenproblems and checks).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let mut d = nalgebra::DMatrix::zeros(self.n, self.n);
        for i in 0..self.n {
            for (j, v) in self.row(i) {
                d[(i, j)] += v;
            }
        }
        d
    }

    /// The sub-matrix on the given rows and columns (in that order).
    pub fn submatrix(&self, keep: &[usize]) -> CsrMatrix {
        let mut pos = vec![usize::MAX; self.n];
        for (new, &old) in keep.iter().enumerate() {
            pos[old] = new;
        }
        let mut t = Triplets::new(keep.len());
        for (new_i, &old_i) in keep.iter().enumerate() {
            for (j, v) in self.row(old_i) {
                if pos[j] != usize::MAX {
                    t.add(new_i, pos[j], v);
                }
            }
        }
        t.to_csr()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_sum_and_product_matches_dense() {
        let mut t = Triplets::new(3);
        t.add(0, 0, 2.0);
        t.add(0, 0, 1.0);
        t.add(0, 2, -1.0);
        t.add(2, 0, -1.0);
        t.add(1, 1, 4.0);
        t.add(2, 2, 5.0);
        let a = t.to_csr();
        assert_eq!(a.get(0, 0), 3.0);
        assert_eq!(a.nnz(), 5);
        let x = [1.0, 2.0, 3.0];
        let y = a.mul_vec(&x);
        let d = a.to_dense() * nalgebra::DVector::from_row_slice(&x);
        for i in 0..3 {
            assert_eq!(y[i], d[i]);
        }
        assert_eq!(a.half_bandwidth(), 2);
    }

    /// Duplicates add up in the order they were added, as after one stable sort of all entries by
    /// (row, column): the reference below, on a pattern with many duplicates in mixed order and values
    /// of very different magnitudes (so that another summation order changes the bits).
    #[test]
    fn duplicates_add_up_in_insertion_order() {
        let n = 37;
        let mut t = Triplets::new(n);
        let mut state = 12345u64;
        for _ in 0..5000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let (r, c) = ((state >> 33) as usize % n, (state >> 17) as usize % 5);
            let c = (r + c * 7) % n;
            let v = ((state >> 40) as f64 - 8.0e6) * 10f64.powi((state % 23) as i32 - 11);
            t.add(r, c, v);
        }
        let a = t.to_csr();
        let mut sorted = t.entries.clone();
        sorted.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)));
        let mut expected: Vec<(usize, usize, f64)> = Vec::new();
        for (r, c, v) in sorted {
            match expected.last_mut() {
                Some(last) if (last.0, last.1) == (r, c) => last.2 += v,
                _ => expected.push((r, c, v)),
            }
        }
        assert_eq!(a.nnz(), expected.len());
        for (r, c, v) in expected {
            assert_eq!(a.get(r, c).to_bits(), v.to_bits(), "({r}, {c})");
        }
    }
}
