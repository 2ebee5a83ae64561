//! Solver settings, separate from the problem, with documented defaults and validation.

use super::BvpSetupError;

/// Whether the mesh adapts to the residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeshControl {
    /// Refine/coarsen until the residual meets `tol` (the normal mode).
    #[default]
    Adaptive,
    /// Solve the collocation equations on the guess mesh only (convergence studies,
    /// comparisons on a given mesh): the status is `Converged` when Newton converged;
    /// residuals are computed and reported but not enforced.
    Fixed,
}

/// Tuning of [`crate::bvp::solve`]. Build with `BvpSettings::default()` and the `with_*`
/// methods (or set the public fields); `solve` calls [`BvpSettings::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct BvpSettings {
    /// Required relative rms residual of the continuous extension on every interval:
    /// `||(S'(t) - F(t, S(t))) / (1 + |F(t, S(t))|)||` rms over the interval `<= tol`.
    /// Default `1e-3` (scipy's `solve_bvp` default).
    pub tol: f64,
    /// Required max-abs boundary-condition residual. Default `1e-3` (scipy: `bc_tol = tol`).
    pub bc_tol: f64,
    /// Maximal number of mesh nodes (all regions together). Default 1000 (scipy's default).
    pub max_nodes: usize,
    /// Maximal Newton iterations on one mesh. Default 10.
    pub max_newton_iterations: usize,
    /// Number of meshes on which Newton may fail (the mesh is then refined from the last
    /// iterate's residuals) before the run ends with `NotConverged`. Default 3.
    pub max_newton_failures: usize,
    /// Newton stops on a mesh when, on every interval `i` and component `j`,
    /// `|Phi_ij| <= newton_tol_fraction * tol * h_i * (1 + |f_mid,ij|)` and the bc residual is
    /// `<= bc_tol`. The collocation residual `Phi_i` is an integral over the interval, hence
    /// the factor `h_i` (a fixed absolute threshold makes the mesh run away after
    /// refinement). Default `0.05`, close to scipy's `2/3 * 5e-2`.
    pub newton_tol_fraction: f64,
    /// Armijo constant `sigma` of the natural-level test: a step `alpha dx` is accepted when
    /// `||J^-1 r(x + alpha dx)||^2 <= (1 - 2 alpha sigma) ||dx||^2` (Deuflhard 2004, sec. 3.3;
    /// scipy uses the same form). Default `0.2`.
    pub armijo_sigma: f64,
    /// Factor by which a rejected damping `alpha` is multiplied. Default `0.5`.
    pub backtrack_factor: f64,
    /// Maximal number of step reductions per Newton iteration (the last trial is taken
    /// anyway). Default 4 (as scipy), i.e. `alpha >= 1/16`.
    pub max_backtracks: usize,
    /// After a full step, the factorization is kept for the next iteration (simplified Newton)
    /// when the contraction `||J^-1 r(x_new)|| / ||dx|| <= jacobian_reuse_contraction`.
    /// `0` disables reuse. Default `0.5`.
    pub jacobian_reuse_contraction: f64,
    /// Coarsen over-resolved meshes (bvp4c): two adjacent intervals whose residuals are both
    /// below `coarsen_fraction * tol` are merged when the mesh is rebuilt. Default true.
    pub coarsen: bool,
    /// See `coarsen`. The residual of the cubic extension is `O(h^3)`, so merging two
    /// intervals multiplies it by about 8; the default `0.05` keeps the merged residual
    /// below `tol / 2`.
    pub coarsen_fraction: f64,
    /// Relative step of forward finite differences: `delta_j = fd_step * max(1, |y_j|)`.
    /// Default `sqrt(machine epsilon)`.
    pub fd_step: f64,
    /// Maximal number of mesh refinements. Default 100.
    pub max_refinements: usize,
    /// Adaptive (default) or fixed mesh.
    pub mesh_control: MeshControl,
    /// Intervals narrower than `jump_width * tol * (b - a)` count as resolved whatever
    /// their residual (see [`BvpSettings::jump_floor`]); `0` turns the rule off (bvp4c's and
    /// scipy's behaviour). Where `F` jumps inside an interval (a right-hand side that is
    /// only piecewise continuous, as an optimal control law with a change of active set at
    /// a degenerate point), the relative rms residual of the `C^1` cubic extension stays
    /// of the order of the jump however small the interval gets, so residual control alone
    /// refines without end. The extension's error over such an interval is at most
    /// `h_i max|S' - F| ~ h_i rho_i (1 + |F|)`; at the default `1e-3` an accepted
    /// interval with `rho_i <= 1` adds at most a thousandth of the defect `tol (b - a)
    /// (1 + |F|)` that the residual test allows over the whole interval. Intervals
    /// accepted this way with `rho_i > tol` are listed in
    /// [`crate::bvp::BvpSolution::jumps`]. Default `1e-3`.
    pub jump_width: f64,
}

/// Default [`BvpSettings::jump_width`]: an interval narrower than `1e-3 tol (b - a)` is
/// resolved (at `tol = 1e-6`: `1e-9 (b - a)`, about 13 triplings from a mesh of 1000 nodes).
pub const DEFAULT_JUMP_WIDTH: f64 = 1e-3;

impl Default for BvpSettings {
    fn default() -> Self {
        BvpSettings {
            tol: 1e-3,
            bc_tol: 1e-3,
            max_nodes: 1000,
            max_newton_iterations: 10,
            max_newton_failures: 3,
            newton_tol_fraction: 0.05,
            armijo_sigma: 0.2,
            backtrack_factor: 0.5,
            max_backtracks: 4,
            jacobian_reuse_contraction: 0.5,
            coarsen: true,
            coarsen_fraction: 0.05,
            fd_step: f64::EPSILON.sqrt(),
            max_refinements: 100,
            mesh_control: MeshControl::Adaptive,
            jump_width: DEFAULT_JUMP_WIDTH,
        }
    }
}

impl BvpSettings {
    /// Sets `tol` and, as scipy does, `bc_tol = tol`.
    #[must_use]
    pub fn with_tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self.bc_tol = tol;
        self
    }
    /// Sets `bc_tol`.
    #[must_use]
    pub fn with_bc_tol(mut self, bc_tol: f64) -> Self {
        self.bc_tol = bc_tol;
        self
    }
    /// Sets `max_nodes`.
    #[must_use]
    pub fn with_max_nodes(mut self, max_nodes: usize) -> Self {
        self.max_nodes = max_nodes;
        self
    }
    /// Sets `max_newton_iterations`.
    #[must_use]
    pub fn with_max_newton_iterations(mut self, it: usize) -> Self {
        self.max_newton_iterations = it;
        self
    }
    /// Sets `max_newton_failures`.
    #[must_use]
    pub fn with_max_newton_failures(mut self, k: usize) -> Self {
        self.max_newton_failures = k;
        self
    }
    /// Sets `mesh_control`.
    #[must_use]
    pub fn with_mesh_control(mut self, mesh_control: MeshControl) -> Self {
        self.mesh_control = mesh_control;
        self
    }
    /// The width below which an interval counts as resolved, `jump_width * tol * (b - a)`
    /// for the interval `[a, b]` (0 when the rule is off).
    #[must_use]
    pub fn jump_floor(&self, a: f64, b: f64) -> f64 {
        self.jump_width * self.tol * (b - a).abs()
    }

    /// Sets `coarsen`.
    #[must_use]
    pub fn with_coarsen(mut self, coarsen: bool) -> Self {
        self.coarsen = coarsen;
        self
    }

    /// Checks every setting; the error names the setting and its value.
    pub fn validate(&self) -> Result<(), BvpSetupError> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(BvpSetupError::InvalidSetting { name, value, reason })
        };
        let pos = |name, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(name, v, "must be finite and > 0")
            }
        };
        pos("tol", self.tol)?;
        if self.tol >= 1.0 {
            return bad("tol", self.tol, "must be < 1 (a relative residual)");
        }
        pos("bc_tol", self.bc_tol)?;
        pos("newton_tol_fraction", self.newton_tol_fraction)?;
        pos("fd_step", self.fd_step)?;
        if self.max_nodes < 3 {
            return bad("max_nodes", self.max_nodes as f64, "must be >= 3");
        }
        if self.max_newton_iterations == 0 {
            return bad("max_newton_iterations", 0.0, "must be >= 1");
        }
        if self.max_newton_failures == 0 {
            return bad("max_newton_failures", 0.0, "must be >= 1");
        }
        if !(self.armijo_sigma > 0.0 && self.armijo_sigma < 0.5) {
            return bad("armijo_sigma", self.armijo_sigma, "must be in (0, 0.5)");
        }
        if !(self.backtrack_factor > 0.0 && self.backtrack_factor < 1.0) {
            return bad("backtrack_factor", self.backtrack_factor, "must be in (0, 1)");
        }
        if !(self.jacobian_reuse_contraction >= 0.0 && self.jacobian_reuse_contraction < 1.0) {
            return bad(
                "jacobian_reuse_contraction",
                self.jacobian_reuse_contraction,
                "must be in [0, 1)",
            );
        }
        if !(self.coarsen_fraction > 0.0 && self.coarsen_fraction < 1.0) {
            return bad("coarsen_fraction", self.coarsen_fraction, "must be in (0, 1)");
        }
        if !(self.jump_width >= 0.0 && self.jump_width.is_finite()) {
            return bad("jump_width", self.jump_width, "must be finite and >= 0");
        }
        Ok(())
    }
}
