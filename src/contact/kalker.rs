//! Kalker's linear creep coefficients C11, C22, C23 (Kalker 1990, Table E.3), interpolated linearly in
//! the semi-axis ratio and quadratically in 1/C over Poisson's ratio (DATA §4).

/// One row of Kalker's table: C11, C22, C23 for ν = 0, 0.25, 0.5.
type Row = [[f64; 3]; 3];

/// Rows for a/b = 0.1 … 0.9 (a: semi-axis in the rolling direction), then a = b, then b/a = 0.9 … 0.1.
/// Order within a row: [C11; C22; C23], each for ν = 0, 0.25, 0.5. C23 at a/b = 0.8, ν = 0.25 is 1.25
/// (not the 1.15 misprint of a widely copied table).
// Kalker's published coefficients: the 3.14 entries are table values, not π.
#[allow(clippy::approx_constant)]
const TABLE: [Row; 19] = [
    [[2.51, 3.31, 4.85], [2.51, 2.52, 2.53], [0.334, 0.473, 0.731]],
    [[2.59, 3.37, 4.81], [2.59, 2.63, 2.66], [0.483, 0.603, 0.809]],
    [[2.68, 3.44, 4.80], [2.68, 2.75, 2.81], [0.607, 0.715, 0.889]],
    [[2.78, 3.53, 4.82], [2.78, 2.88, 2.98], [0.720, 0.823, 0.977]],
    [[2.88, 3.62, 4.83], [2.88, 3.01, 3.14], [0.827, 0.929, 1.07]],
    [[2.98, 3.72, 4.91], [2.98, 3.14, 3.31], [0.930, 1.03, 1.18]],
    [[3.09, 3.81, 4.97], [3.09, 3.28, 3.48], [1.03, 1.14, 1.29]],
    [[3.19, 3.91, 5.05], [3.19, 3.41, 3.65], [1.13, 1.25, 1.40]],
    [[3.29, 4.01, 5.12], [3.29, 3.54, 3.82], [1.23, 1.36, 1.51]],
    [[3.40, 4.12, 5.20], [3.40, 3.67, 3.98], [1.33, 1.47, 1.63]],
    [[3.51, 4.22, 5.30], [3.51, 3.81, 4.16], [1.44, 1.59, 1.77]],
    [[3.65, 4.36, 5.42], [3.65, 3.99, 4.39], [1.58, 1.75, 1.94]],
    [[3.82, 4.54, 5.58], [3.82, 4.21, 4.67], [1.76, 1.95, 2.18]],
    [[4.06, 4.78, 5.80], [4.06, 4.50, 5.04], [2.01, 2.23, 2.50]],
    [[4.37, 5.10, 6.11], [4.37, 4.90, 5.56], [2.35, 2.62, 2.96]],
    [[4.84, 5.57, 6.57], [4.84, 5.48, 6.31], [2.88, 3.24, 3.70]],
    [[5.57, 6.34, 7.34], [5.57, 6.40, 7.51], [3.79, 4.32, 5.01]],
    [[6.96, 7.78, 8.82], [6.96, 8.14, 9.79], [5.72, 6.63, 7.89]],
    [[10.7, 11.7, 12.9], [10.7, 12.8, 16.0], [12.2, 14.6, 18.0]],
];

/// Kalker's coefficients at one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepCoefficients {
    /// Longitudinal, 1.
    pub c11: f64,
    /// Lateral, 1.
    pub c22: f64,
    /// Spin–lateral, 1.
    pub c23: f64,
}

/// Position in the table of the axis ratio `a/b` as a fractional row index 0 … 18, clamped to the
/// table's range 0.1 ≤ a/b ≤ 10 (outside it the coefficients are held at the end rows).
fn row_position(a_over_b: f64) -> f64 {
    if a_over_b <= 1.0 {
        // Rows 0..9 hold g = a/b = 0.1 … 1.0 in steps of 0.1.
        let g = a_over_b.clamp(0.1, 1.0);
        (g - 0.1) / 0.1
    } else {
        // Rows 9..18 hold g = b/a = 1.0 … 0.1.
        let g = (1.0 / a_over_b).clamp(0.1, 1.0);
        9.0 + (1.0 - g) / 0.1
    }
}

/// Quadratic Lagrange interpolation of 1/C through ν = 0, 0.25, 0.5.
fn over_nu(c: [f64; 3], nu: f64) -> f64 {
    let y = [1.0 / c[0], 1.0 / c[1], 1.0 / c[2]];
    let (x0, x1, x2) = (0.0, 0.25, 0.5);
    let l0 = (nu - x1) * (nu - x2) / ((x0 - x1) * (x0 - x2));
    let l1 = (nu - x0) * (nu - x2) / ((x1 - x0) * (x1 - x2));
    let l2 = (nu - x0) * (nu - x1) / ((x2 - x0) * (x2 - x1));
    1.0 / (y[0] * l0 + y[1] * l1 + y[2] * l2)
}

/// Creep coefficients for semi-axis ratio `a/b` (a in the rolling direction) and Poisson's ratio `nu`
/// (0 ≤ ν ≤ 0.5).
pub fn creep_coefficients(a_over_b: f64, nu: f64) -> CreepCoefficients {
    let p = row_position(a_over_b);
    let i = (p.floor() as usize).min(17);
    let t = (p - i as f64).clamp(0.0, 1.0);
    let at = |row: &Row, k: usize| over_nu(row[k], nu);
    let lerp = |k: usize| (1.0 - t) * at(&TABLE[i], k) + t * at(&TABLE[i + 1], k);
    CreepCoefficients { c11: lerp(0), c22: lerp(1), c23: lerp(2) }
}

/// The table's axis ratios a/b, for tests and documentation.
pub fn table_axis_ratios() -> [f64; 19] {
    let mut r = [0.0; 19];
    for (k, v) in r.iter_mut().enumerate() {
        *v = if k <= 9 { 0.1 * (k + 1) as f64 } else { 1.0 / (1.0 - 0.1 * (k - 9) as f64) };
    }
    r
}

/// The table's raw entry (row, coefficient 0 = C11 / 1 = C22 / 2 = C23, ν column 0/1/2), for tests.
pub fn table_entry(row: usize, coefficient: usize, nu_column: usize) -> f64 {
    TABLE[row][coefficient][nu_column]
}
