//! Small NLPs with known solutions, shared by the tests and benchmarks (diffsol's pattern:
//! a model together with its reference solution).

use crate::direct::nlp::Nlp;

/// Hock–Schittkowski problem 71 (Hock and Schittkowski 1981, problem 71):
/// ```text
///   min  x1 x4 (x1 + x2 + x3) + x3
///   s.t. x1 x2 x3 x4 >= 25,  x1^2 + x2^2 + x3^2 + x4^2 = 40,  1 <= x <= 5,
///   x0 = (1, 5, 5, 1).
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct Hs071;

impl Hs071 {
    /// Optimal value f* (Hock and Schittkowski 1981).
    pub const F_OPT: f64 = 17.014_017_3;
    /// Optimal point x*.
    pub const X_OPT: [f64; 4] = [1.0, 4.742_999_63, 3.821_149_98, 1.379_408_29];
}

impl Nlp for Hs071 {
    fn n_vars(&self) -> usize {
        4
    }
    fn n_cons(&self) -> usize {
        2
    }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(1.0);
        hi.fill(5.0);
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&[25.0, 40.0]);
        hi.copy_from_slice(&[f64::INFINITY, 40.0]);
    }
    fn initial_point(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }
    fn objective(&self, x: &[f64]) -> f64 {
        x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    }
    /// grad f = (x4 (2 x1 + x2 + x3), x1 x4, x1 x4 + 1, x1 (x1 + x2 + x3)).
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
    }
    /// Dense 2 x 4, row-major.
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|i| (0..4).map(move |j| (i, j))).collect()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        v[0] = x[1] * x[2] * x[3];
        v[1] = x[0] * x[2] * x[3];
        v[2] = x[0] * x[1] * x[3];
        v[3] = x[0] * x[1] * x[2];
        for j in 0..4 {
            v[4 + j] = 2.0 * x[j];
        }
    }
    /// Dense lower triangle, row by row: (0,0), (1,0), (1,1), (2,0), ..., (3,3).
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some((0..4).flat_map(|i| (0..=i).map(move |j| (i, j))).collect())
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        // Index of (i, j), i >= j, in the row-by-row lower triangle.
        let k = |i: usize, j: usize| i * (i + 1) / 2 + j;
        v.fill(0.0);
        // Objective.
        v[k(0, 0)] += s * 2.0 * x[3];
        v[k(1, 0)] += s * x[3];
        v[k(2, 0)] += s * x[3];
        v[k(3, 0)] += s * (2.0 * x[0] + x[1] + x[2]);
        v[k(3, 1)] += s * x[0];
        v[k(3, 2)] += s * x[0];
        // g1 = x1 x2 x3 x4.
        v[k(1, 0)] += l[0] * x[2] * x[3];
        v[k(2, 0)] += l[0] * x[1] * x[3];
        v[k(2, 1)] += l[0] * x[0] * x[3];
        v[k(3, 0)] += l[0] * x[1] * x[2];
        v[k(3, 1)] += l[0] * x[0] * x[2];
        v[k(3, 2)] += l[0] * x[0] * x[1];
        // g2 = sum x^2.
        for i in 0..4 {
            v[k(i, i)] += l[1] * 2.0;
        }
    }
}
