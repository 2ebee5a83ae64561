//! Test models with closed-form solutions, shared by unit tests, integration tests, examples
//! and benchmarks (the diffsol pattern). Each model can hide its analytic Jacobians
//! (`analytic: false`) so the finite-difference path is exercised on the same problem.

use super::{BvpProblem, BvpSolution};
use std::f64::consts::PI;

/// A problem with a known solution `y(t)` (in region `region`).
pub trait ClosedForm: BvpProblem {
    /// Writes the exact `y(t)` (length `n`).
    fn exact(&self, t: f64, region: usize, y: &mut [f64]);
}

/// Max over nodes and components of `|y_k - y(t_k)|`.
#[must_use]
pub fn max_node_error<M: ClosedForm>(model: &M, sol: &BvpSolution) -> f64 {
    let n = sol.n;
    let mut e = vec![0.0; n];
    let mut err = 0.0_f64;
    for r in 0..sol.n_regions() {
        for k in sol.region_start[r]..sol.region_start[r + 1] {
            model.exact(sol.mesh[k], r, &mut e);
            for (yj, ej) in sol.y_at(k).iter().zip(&e) {
                err = err.max((yj - ej).abs());
            }
        }
    }
    err
}

/// The error function, `erf(x) = 2/sqrt(pi) int_0^x exp(-s^2) ds`: Taylor series
/// `2/sqrt(pi) sum (-1)^k x^(2k+1) / (k! (2k+1))` for `|x| <= 3` (absolute error ~1e-13),
/// continued fraction `erfc(x) = exp(-x^2)/sqrt(pi) / (x + (1/2)/(x + 1/(x + (3/2)/(x + ...))))`
/// beyond (Abramowitz and Stegun 7.1.5 and 7.1.14), evaluated from the tail.
#[must_use]
pub fn erf(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax <= 3.0 {
        let x2 = ax * ax;
        let mut term = ax; // x^(2k+1) (-1)^k / k!
        let mut sum = ax;
        for k in 1..200 {
            term *= -x2 / k as f64;
            let add = term / (2 * k + 1) as f64;
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        2.0 / PI.sqrt() * sum
    } else {
        let mut frac = ax;
        for k in (1..60).rev() {
            frac = ax + (k as f64 / 2.0) / frac;
        }
        1.0 - (-ax * ax).exp() / PI.sqrt() / frac
    };
    v.copysign(x)
}

/// Writes `v` into `out` when `out` is non-empty.
fn put(out: &mut [f64], v: &[f64]) {
    out[..v.len()].copy_from_slice(v);
}

// ---------------------------------------------------------------------------------------

/// `y'' = k^2 y`, `y(0) = 0`, `y(1) = sinh k`; `y = sinh(k t)`. State `(y, y')`.
#[derive(Debug, Clone)]
pub struct Exponential {
    /// The rate `k` of `y = sinh(k t)`.
    pub k: f64,
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl BvpProblem for Exponential {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = self.k * self.k * y[0];
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0] - self.k.sinh();
    }
    fn rhs_jac(&self, _t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, self.k * self.k, 0.0]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        put(da, &[1.0, 0.0, 0.0, 0.0]);
        put(db, &[0.0, 0.0, 1.0, 0.0]);
        self.analytic
    }
}

impl ClosedForm for Exponential {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        y[0] = (self.k * t).sinh();
        y[1] = self.k * (self.k * t).cosh();
    }
}

// ---------------------------------------------------------------------------------------

/// `m` coupled masses, `n = 2m`: `q' = v`, `v' = K q + g(t)` on `[0, T]`, with
/// `K = tridiag(-1, 3, -1)` (a chain; eigenvalues in (1, 5): growing and decaying modes) or,
/// if `dense`, `K_ij = 3 delta_ij + (1 - delta_ij) / (2 (1 + |i - j|))` (all masses coupled;
/// symmetric, eigenvalues in (1, 5) by Gershgorin for `m <= 10`), forced so that
/// `q_j = sin(w_j t + j)`, `w_j = omega (1 + j/m)`; Dirichlet conditions `q(0)`, `q(T)`.
#[derive(Debug, Clone)]
pub struct LinearChain {
    /// Number of masses `m` (the state has `n = 2m` components, `q` then `v`).
    pub m: usize,
    /// Base frequency `omega` of the exact solution `q_j = sin(w_j t + j)`.
    pub omega: f64,
    /// End time `T` of the interval `[0, T]`.
    pub t_end: f64,
    /// `true`: the dense coupling matrix `K`; `false`: the tridiagonal chain.
    pub dense: bool,
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
    /// `K`, row-major `m x m` (built by [`LinearChain::new`]).
    k: Vec<f64>,
}

impl LinearChain {
    /// The model with `m` masses (see the type documentation).
    #[must_use]
    pub fn new(m: usize, omega: f64, t_end: f64, dense: bool, analytic: bool) -> Self {
        let mut s = LinearChain { m, omega, t_end, dense, analytic, k: Vec::new() };
        s.k = (0..m * m).map(|e| s.k_entry(e / m, e % m)).collect();
        s
    }
    fn w(&self, j: usize) -> f64 {
        self.omega * (1.0 + j as f64 / self.m as f64)
    }
    fn q(&self, j: usize, t: f64) -> f64 {
        (self.w(j) * t + j as f64).sin()
    }
    /// `K_ij`.
    #[must_use]
    pub fn k(&self, i: usize, j: usize) -> f64 {
        self.k[i * self.m + j]
    }
    fn k_entry(&self, i: usize, j: usize) -> f64 {
        let d = i.abs_diff(j);
        match (d, self.dense) {
            (0, _) => 3.0,
            (1, false) => -1.0,
            (_, false) => 0.0,
            (_, true) => 0.5 / (1.0 + d as f64),
        }
    }
}

impl BvpProblem for LinearChain {
    fn n_states(&self) -> usize {
        2 * self.m
    }
    fn rhs(&self, t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        let m = self.m;
        // dy = [v, K q + g] with g = q*'' - K q* at the exact q*: K (q - q*) - w^2 q*.
        // `dy[..m]` holds q* temporarily (one sine per component).
        for (j, d) in dy[..m].iter_mut().enumerate() {
            *d = self.q(j, t);
        }
        for j in 0..m {
            let (lo, hi) = if self.dense { (0, m) } else { (j.saturating_sub(1), (j + 2).min(m)) };
            let krow = &self.k[j * m..(j + 1) * m];
            let kd: f64 = (lo..hi).map(|l| krow[l] * (y[l] - dy[l])).sum();
            dy[m + j] = kd - self.w(j).powi(2) * dy[j];
        }
        dy[..m].copy_from_slice(&y[m..]);
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        let m = self.m;
        for j in 0..m {
            res[j] = ya[j] - self.q(j, 0.0);
            res[m + j] = yb[j] - self.q(j, self.t_end);
        }
    }
    fn rhs_jac(&self, _t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        let (m, n) = (self.m, 2 * self.m);
        dfdy.fill(0.0);
        for j in 0..m {
            dfdy[j * n + m + j] = 1.0;
            for l in 0..m {
                dfdy[(m + j) * n + l] = self.k(j, l);
            }
        }
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        let (m, n) = (self.m, 2 * self.m);
        da.fill(0.0);
        db.fill(0.0);
        for j in 0..m {
            da[j * n + j] = 1.0;
            db[(m + j) * n + j] = 1.0;
        }
        self.analytic
    }
}

impl ClosedForm for LinearChain {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        for j in 0..self.m {
            y[j] = self.q(j, t);
            y[self.m + j] = self.w(j) * (self.w(j) * t + j as f64).cos();
        }
    }
}

// ---------------------------------------------------------------------------------------

/// Sturm-Liouville eigenproblem `y'' + lambda y = 0`, `y(0) = y(pi) = 0`, `y'(0) = 1`, with
/// `p = [lambda]`: `lambda = k^2`, `y = sin(k t)/k` for the `k` the guess selects.
#[derive(Debug, Clone)]
pub struct SturmLiouville {
    /// The eigenvalue index used by [`ClosedForm::exact`] (`lambda = k^2`).
    pub k: u32,
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl BvpProblem for SturmLiouville {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -p[0] * y[0];
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0];
        res[2] = ya[1] - 1.0;
    }
    fn rhs_jac(&self, _t: f64, _r: usize, y: &[f64], p: &[f64], dfdy: &mut [f64], dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, -p[0], 0.0]);
        put(dfdp, &[0.0, -y[0]]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], dp: &mut [f64]) -> bool {
        put(da, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        put(db, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        put(dp, &[0.0, 0.0, 0.0]);
        self.analytic
    }
}

impl ClosedForm for SturmLiouville {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        let k = f64::from(self.k);
        y[0] = (k * t).sin() / k;
        y[1] = (k * t).cos();
    }
}

// ---------------------------------------------------------------------------------------

/// Shock layer `eps y'' + t y' = 0` on `[-1, 1]`, `y(-1) = -1`, `y(1) = 1`:
/// `y = erf(t / sqrt(2 eps)) / erf(1 / sqrt(2 eps))`. State `(y, y')`.
#[derive(Debug, Clone)]
pub struct ShockLayer {
    /// The layer parameter `eps > 0`; the layer at `t = 0` has width `~ sqrt(2 eps)`.
    pub eps: f64,
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl BvpProblem for ShockLayer {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -t * y[1] / self.eps;
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0] + 1.0;
        res[1] = yb[0] - 1.0;
    }
    fn rhs_jac(&self, t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, 0.0, -t / self.eps]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        put(da, &[1.0, 0.0, 0.0, 0.0]);
        put(db, &[0.0, 0.0, 1.0, 0.0]);
        self.analytic
    }
}

impl ClosedForm for ShockLayer {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        let s = 1.0 / (2.0 * self.eps).sqrt();
        let e1 = erf(s);
        y[0] = erf(t * s) / e1;
        y[1] = 2.0 / PI.sqrt() * s * (-(t * s).powi(2)).exp() / e1;
    }
}

// ---------------------------------------------------------------------------------------

/// Bratu's problem `y'' + lambda e^y = 0`, `y(0) = y(1) = 0`:
/// `y = -2 ln(cosh((t - 1/2) theta/2) / cosh(theta/4))` where `theta = sqrt(2 lambda)
/// cosh(theta/4)`; for `lambda < 3.51...` two roots, the lower (`upper = false`) and the upper.
#[derive(Debug, Clone)]
pub struct Bratu {
    /// The parameter `lambda` of `y'' + lambda e^y = 0` (no solution above `3.51...`).
    pub lambda: f64,
    /// Which branch [`ClosedForm::exact`] refers to.
    pub upper: bool,
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl Bratu {
    /// `theta` of the selected branch, by bisection of `g = theta - sqrt(2 lambda) cosh(theta/4)`
    /// on either side of its maximum `theta* = 4 asinh(4 / sqrt(2 lambda))`.
    /// NaN when `lambda` exceeds the critical value (no solution).
    #[must_use]
    pub fn theta(&self) -> f64 {
        let c = (2.0 * self.lambda).sqrt();
        let g = |th: f64| th - c * (th / 4.0).cosh();
        let top = 4.0 * (4.0 / c).asinh();
        if g(top) < 0.0 {
            return f64::NAN;
        }
        let (mut lo, mut hi) = if self.upper { (top, top) } else { (0.0, top) };
        if self.upper {
            while g(hi) > 0.0 {
                hi *= 2.0;
            }
        }
        // Invariant: g changes sign on [lo, hi].
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (g(mid) > 0.0) == (g(lo) > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

impl BvpProblem for Bratu {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.lambda * y[0].exp();
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0];
    }
    fn rhs_jac(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, -self.lambda * y[0].exp(), 0.0]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        put(da, &[1.0, 0.0, 0.0, 0.0]);
        put(db, &[0.0, 0.0, 1.0, 0.0]);
        self.analytic
    }
}

impl ClosedForm for Bratu {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        let th = self.theta();
        let u = (t - 0.5) * th / 2.0;
        y[0] = -2.0 * (u.cosh() / (th / 4.0).cosh()).ln();
        y[1] = -th * u.tanh();
    }
}

// ---------------------------------------------------------------------------------------

/// Periodic (non-separated) conditions: `y'' = y + g(t)` on `[0, 2 pi]`,
/// `y(0) = y(2 pi)`, `y'(0) = y'(2 pi)`, `g = -2 cos t - 5/2 sin 2t`;
/// `y = cos t + sin(2t)/2` (unique: `y'' = y` has no periodic solution).
#[derive(Debug, Clone)]
pub struct Periodic {
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl BvpProblem for Periodic {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = y[0] - 2.0 * t.cos() - 2.5 * (2.0 * t).sin();
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0] - yb[0];
        res[1] = ya[1] - yb[1];
    }
    fn rhs_jac(&self, _t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, 1.0, 0.0]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        put(da, &[1.0, 0.0, 0.0, 1.0]);
        put(db, &[-1.0, 0.0, 0.0, -1.0]);
        self.analytic
    }
}

impl ClosedForm for Periodic {
    fn exact(&self, t: f64, _r: usize, y: &mut [f64]) {
        y[0] = t.cos() + 0.5 * (2.0 * t).sin();
        y[1] = -t.sin() + (2.0 * t).cos();
    }
}

// ---------------------------------------------------------------------------------------

/// Multipoint problem, interface at `t = 1` on `[0, 2]`: `y'' = -y` in region 0, `y'' = y` in
/// region 1; `y(0) = 0`, `y(2) = 1`, `y` continuous at 1 and `y'` jumps by +1 there:
/// `y = A sin t` on `[0, 1]`, `y = B cosh(t-1) + C sinh(t-1)` on `[1, 2]`, with
/// `A = (1 - sinh 1)/(sin 1 cosh 1 + cos 1 sinh 1)`, `B = A sin 1`, `C = A cos 1 + 1`.
#[derive(Debug, Clone)]
pub struct TwoRegion {
    /// Whether `rhs_jac`/`bc_jac` report their analytic Jacobians (`false`: the solver
    /// falls back to finite differences on the same problem).
    pub analytic: bool,
}

impl TwoRegion {
    const INTERFACES: [f64; 1] = [1.0];
    fn coefficients() -> (f64, f64, f64) {
        let (s1, c1, sh, ch) = (1.0_f64.sin(), 1.0_f64.cos(), 1.0_f64.sinh(), 1.0_f64.cosh());
        let a = (1.0 - sh) / (s1 * ch + c1 * sh);
        (a, a * s1, a * c1 + 1.0)
    }
}

impl BvpProblem for TwoRegion {
    fn n_states(&self) -> usize {
        2
    }
    fn interfaces(&self) -> &[f64] {
        &Self::INTERFACES
    }
    fn rhs(&self, _t: f64, r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if r == 0 { -y[0] } else { y[0] };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        // ya = [ya0 (2), ya1 (2)], yb = [yb0, yb1].
        res[0] = ya[0];
        res[1] = yb[2] - 1.0;
        res[2] = ya[2] - yb[0];
        res[3] = ya[3] - yb[1] - 1.0;
    }
    fn rhs_jac(&self, _t: f64, r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        put(dfdy, &[0.0, 1.0, if r == 0 { -1.0 } else { 1.0 }, 0.0]);
        self.analytic
    }
    fn bc_jac(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], da: &mut [f64], db: &mut [f64], _dp: &mut [f64]) -> bool {
        // Rows: 4 conditions; columns: region-major (r, component), 4 each.
        #[rustfmt::skip]
        let a = [
            1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        ];
        #[rustfmt::skip]
        let b = [
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0,
            -1.0, 0.0, 0.0, 0.0,
            0.0, -1.0, 0.0, 0.0,
        ];
        put(da, &a);
        put(db, &b);
        self.analytic
    }
}

impl ClosedForm for TwoRegion {
    fn exact(&self, t: f64, r: usize, y: &mut [f64]) {
        let (a, b, c) = Self::coefficients();
        if r == 0 {
            y[0] = a * t.sin();
            y[1] = a * t.cos();
        } else {
            let s = t - 1.0;
            y[0] = b * s.cosh() + c * s.sinh();
            y[1] = b * s.sinh() + c * s.cosh();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_reference_values() {
        // Abramowitz and Stegun table 7.1.
        for (x, v) in [(0.5, 0.520_499_877_813_046_5), (1.0, 0.842_700_792_949_714_9), (2.0, 0.995_322_265_018_952_7), (3.5, 0.999_999_256_901_627_7)] {
            assert!((erf(x) - v).abs() < 1e-13, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + v).abs() < 1e-13);
        }
    }

    #[test]
    fn bratu_theta_solves_its_equation() {
        for upper in [false, true] {
            let b = Bratu { lambda: 1.0, upper, analytic: true };
            let th = b.theta();
            assert!((th - 2f64.sqrt() * (th / 4.0).cosh()).abs() < 1e-12);
        }
        assert!((Bratu { lambda: 1.0, upper: false, analytic: true }.theta() - 1.517_164_6).abs() < 1e-6);
        assert!(Bratu { lambda: 4.0, upper: false, analytic: true }.theta().is_nan());
    }
}
