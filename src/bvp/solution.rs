//! The result of a run: status, last iterate, dense interpolant, residuals, statistics.

use std::time::Duration;

/// Which model function produced a non-finite value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalSource {
    /// `BvpProblem::rhs`.
    Rhs,
    /// `BvpProblem::rhs_jac` (or its finite-difference replacement).
    RhsJacobian,
    /// `BvpProblem::bc`.
    Bc,
    /// `BvpProblem::bc_jac` (or its finite-difference replacement).
    BcJacobian,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BvpStatus {
    /// Residual `<= tol` on every interval and bc residual `<= bc_tol`.
    Converged,
    /// The mesh needed more than `max_nodes` nodes (or more than `max_refinements`
    /// refinements) to meet `tol`.
    MaxNodes,
    /// The Newton matrix was singular to working precision.
    SingularJacobian,
    /// Newton failed on `max_newton_failures` meshes.
    NotConverged,
    /// The model returned NaN or infinity at time `t` in component `component` (of the
    /// derivative, or of the bc residual for `EvalSource::Bc*`, where `t` is `a`).
    NonFinite {
        /// Time of the evaluation (`a` for the boundary conditions).
        t: f64,
        /// Component of the derivative, or row of the bc residual.
        component: usize,
        /// The model function that produced it.
        source: EvalSource,
    },
    /// The collocation equations were solved, but the boundary conditions could not be
    /// brought below `bc_tol`.
    BcNotMet,
}

impl BvpStatus {
    /// True for [`BvpStatus::Converged`].
    #[must_use]
    pub fn is_converged(&self) -> bool {
        matches!(self, BvpStatus::Converged)
    }
}

/// Work counters of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BvpStats {
    /// Newton iterations over all meshes.
    pub newton_iterations: usize,
    /// Jacobian assemblies = ABD factorizations.
    pub jacobian_factorizations: usize,
    /// Calls of `BvpProblem::rhs` (including finite differences and residual checks).
    pub rhs_evaluations: usize,
    /// Calls of `BvpProblem::rhs_jac` that returned true.
    pub rhs_jacobian_evaluations: usize,
    /// Calls of `BvpProblem::bc`.
    pub bc_evaluations: usize,
    /// Mesh changes (refinement and/or coarsening).
    pub mesh_refinements: usize,
    /// Wall time of `solve`.
    pub wall_time: Duration,
}

/// A (possibly failed) solution. `y`, `yp` are node-major (`y[k * n + i]`), on `mesh`, which
/// contains every interface time twice (left and right limit).
#[derive(Debug, Clone, PartialEq)]
pub struct BvpSolution {
    /// How the run ended; the other fields hold the last iterate in every case.
    pub status: BvpStatus,
    /// Number of components `n`.
    pub n: usize,
    /// Node times.
    pub mesh: Vec<f64>,
    /// `region_start[r]` is the first node of region `r`; `region_start[R] = mesh.len()`.
    pub region_start: Vec<usize>,
    /// Values at the nodes, node-major.
    pub y: Vec<f64>,
    /// Derivatives `F(t_k, y_k, p)` at the nodes, node-major.
    pub yp: Vec<f64>,
    /// The unknown parameters `p` (`n_p` values).
    pub p: Vec<f64>,
    /// Relative rms residual of each interval, in mesh order, skipping the zero-length
    /// interface gaps (`mesh.len() - R` entries). Empty if the run stopped before they were
    /// computed (setup of the first iterate failed).
    pub rms_residual: Vec<f64>,
    /// `max(rms_residual)`, including the narrow intervals of `jumps`.
    pub max_residual: f64,
    /// Midpoints of the intervals accepted as resolved because they are narrower than
    /// [`crate::bvp::BvpSettings::jump_floor`] although their residual exceeds `tol`: where
    /// `F` appears to jump (empty for a right-hand side that is continuous along the
    /// solution). Empty if the rule is off.
    pub jumps: Vec<f64>,
    /// Max-abs bc residual.
    pub bc_residual: f64,
    /// Work counters.
    pub stats: BvpStats,
}

impl BvpSolution {
    /// Number of nodes.
    #[must_use]
    pub fn n_nodes(&self) -> usize {
        self.mesh.len()
    }

    /// Number of regions `R`.
    #[must_use]
    pub fn n_regions(&self) -> usize {
        self.region_start.len() - 1
    }

    /// Values at node `k`.
    #[must_use]
    pub fn y_at(&self, k: usize) -> &[f64] {
        &self.y[k * self.n..(k + 1) * self.n]
    }

    /// The region of time `t`: region `r` holds `[tau_r, tau_{r+1})`, the last region also
    /// holds `b` and everything beyond; times before `a` belong to region 0.
    #[must_use]
    pub fn region_of(&self, t: f64) -> usize {
        let r_last = self.n_regions() - 1;
        (0..r_last)
            .find(|&r| t < self.mesh[self.region_start[r + 1]])
            .unwrap_or(r_last)
    }

    /// Interval `(k, k+1)` of region `region` that contains `t` (clamped to the region).
    fn interval(&self, t: f64, region: usize) -> usize {
        let lo = self.region_start[region];
        let hi = self.region_start[region + 1] - 1; // last node of the region
        let nodes = &self.mesh[lo..=hi];
        // First node strictly greater than t, minus one, clamped to [0, len-2].
        let j = nodes.partition_point(|&s| s <= t);
        lo + j.saturating_sub(1).min(nodes.len() - 2)
    }

    /// Cubic Hermite interpolant `S(t)` (C1 within a region), in the region chosen by
    /// [`BvpSolution::region_of`]. Outside `[a, b]` the end cubic is extrapolated.
    #[must_use]
    pub fn eval(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        self.eval_in_region(t, self.region_of(t), &mut out, false);
        out
    }

    /// Derivative `S'(t)` of the interpolant (see [`BvpSolution::eval`]).
    #[must_use]
    pub fn eval_deriv(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        self.eval_in_region(t, self.region_of(t), &mut out, true);
        out
    }

    /// `S(t)` (or `S'(t)` if `deriv`) using the cubic of region `region` (e.g. to get the
    /// left limit at an interface), written to `out` (length `n`).
    pub fn eval_in_region(&self, t: f64, region: usize, out: &mut [f64], deriv: bool) {
        let k = self.interval(t, region);
        let n = self.n;
        let (t0, t1) = (self.mesh[k], self.mesh[k + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (y0, y1) = (&self.y[k * n..(k + 1) * n], &self.y[(k + 1) * n..(k + 2) * n]);
        let (f0, f1) = (&self.yp[k * n..(k + 1) * n], &self.yp[(k + 1) * n..(k + 2) * n]);
        let w = hermite_weights(s, h, deriv);
        for i in 0..n {
            out[i] = w[0] * y0[i] + w[1] * f0[i] + w[2] * y1[i] + w[3] * f1[i];
        }
    }
}

/// Weights of the cubic Hermite basis at `s = (t - t0)/h`:
/// `S = h00 y0 + h h10 f0 + h01 y1 + h h11 f1` with `h00 = 2s^3 - 3s^2 + 1`,
/// `h10 = s^3 - 2s^2 + s`, `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2`; if `deriv`, the weights of
/// `S'` (the derivatives of these divided by `h`).
#[must_use]
pub(crate) fn hermite_weights(s: f64, h: f64, deriv: bool) -> [f64; 4] {
    let s2 = s * s;
    if deriv {
        [
            (6.0 * s2 - 6.0 * s) / h,
            3.0 * s2 - 4.0 * s + 1.0,
            (-6.0 * s2 + 6.0 * s) / h,
            3.0 * s2 - 2.0 * s,
        ]
    } else {
        let s3 = s2 * s;
        [
            2.0 * s3 - 3.0 * s2 + 1.0,
            h * (s3 - 2.0 * s2 + s),
            -2.0 * s3 + 3.0 * s2,
            h * (s3 - s2),
        ]
    }
}
