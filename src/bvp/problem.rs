//! The problem interface: what a boundary value problem must provide to [`crate::bvp::solve`].

/// A (multipoint) boundary value problem with unknown parameters:
///
/// ```text
///   y'(t) = F_r(t, y(t), p)        for t in region r = [tau_r, tau_{r+1}],
///   bc(ya, yb, p) = 0              (n_bc = n * R + n_p equations),
/// ```
///
/// where `a = tau_0 < tau_1 < ... < tau_R = b`, the interior `tau_1..tau_{R-1}` are
/// [`interfaces`](BvpProblem::interfaces) (none for a two-point problem, `R = 1`), `y` has `n`
/// components, `p` has `n_p` unknown parameters, `ya[r] = y(tau_r^+)` is the value at the
/// left end of region `r` and `yb[r] = y(tau_{r+1}^-)` the value at its right end. `y` may
/// jump at an interface; the boundary conditions impose continuity, jumps or interior
/// conditions (the style of MATLAB's bvp4c multipoint problems).
///
/// Storage order (all slices are dense, row-major, f64):
/// - `y`, `dy`: length `n`;
/// - `ya`, `yb`: length `R * n`, region-major: `ya[r * n + i]` is component `i` of `ya[r]`;
/// - `res` (bc residual): length `n_bc = n * R + n_p`;
/// - `dfdy`: `n x n`, `dfdy[i * n + j] = dF_i / dy_j`;
/// - `dfdp`: `n x n_p`, `dfdp[i * n_p + k] = dF_i / dp_k`;
/// - `dbc_dya`, `dbc_dyb`: `n_bc x (R n)`, `dbc_dya[m * (R n) + r * n + j] = d bc_m / d ya[r]_j`;
/// - `dbc_dp`: `n_bc x n_p`, `dbc_dp[m * n_p + k] = d bc_m / d p_k`.
///
/// Output slices are NOT zeroed by the solver before a call: write every entry.
///
/// The trait is object safe and takes `&self`; an implementation that needs scratch space may
/// use interior mutability (`Cell`, `RefCell`). A model may return NaN or infinity; the
/// solver detects it and ends with [`BvpStatus::NonFinite`](crate::bvp::BvpStatus::NonFinite)
/// (during a Newton line search a non-finite trial point only shortens the step).
pub trait BvpProblem {
    /// Number of ODE components `n` (at least 1).
    fn n_states(&self) -> usize;

    /// Number of unknown parameters `n_p` (default 0).
    fn n_params(&self) -> usize {
        0
    }

    /// Interior interface times `tau_1 < ... < tau_{R-1}`, strictly inside `(a, b)`
    /// (default: none, a two-point problem). The mesh is split there.
    fn interfaces(&self) -> &[f64] {
        &[]
    }

    /// Right-hand side `dy = F_r(t, y, p)` in region `region` (0 for a two-point problem).
    fn rhs(&self, t: f64, region: usize, y: &[f64], p: &[f64], dy: &mut [f64]);

    /// Boundary (and interface) conditions `res = bc(ya, yb, p)`; see the storage order above.
    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]);

    /// Analytic Jacobians `dfdy = dF/dy` (`n x n`) and `dfdp = dF/dp` (`n x n_p`), row-major.
    /// Return `false` (the default, writing nothing) to let the solver use forward finite
    /// differences instead.
    fn rhs_jac(
        &self,
        _t: f64,
        _region: usize,
        _y: &[f64],
        _p: &[f64],
        _dfdy: &mut [f64],
        _dfdp: &mut [f64],
    ) -> bool {
        false
    }

    /// Analytic Jacobians of the boundary conditions with respect to `ya`, `yb` (each
    /// `n_bc x (R n)`) and `p` (`n_bc x n_p`), row-major. Return `false` (the default) for
    /// finite differences.
    fn bc_jac(
        &self,
        _ya: &[f64],
        _yb: &[f64],
        _p: &[f64],
        _dbc_dya: &mut [f64],
        _dbc_dyb: &mut [f64],
        _dbc_dp: &mut [f64],
    ) -> bool {
        false
    }
}

/// Number of boundary conditions required: `n_bc = n * R + n_p` with `R` regions.
#[must_use]
pub fn n_bc(problem: &dyn BvpProblem) -> usize {
    problem.n_states() * (problem.interfaces().len() + 1) + problem.n_params()
}
