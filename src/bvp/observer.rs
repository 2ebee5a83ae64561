//! Progress hooks: the library prints nothing; a caller that wants progress passes an
//! observer to [`crate::bvp::solve`].

use super::BvpSolution;

/// One Newton iteration on the current mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonInfo {
    /// Index of the current mesh (0 = the guess mesh).
    pub mesh_index: usize,
    /// Iteration on this mesh (1-based).
    pub iteration: usize,
    /// Number of nodes of the mesh.
    pub nodes: usize,
    /// Scaled natural-level norm `||J^-1 r||` of the Newton correction.
    pub step_norm: f64,
    /// Accepted damping factor.
    pub alpha: f64,
    /// Whether the factorization of a previous iteration was reused.
    pub jacobian_reused: bool,
    /// Max-abs bc residual at the new iterate.
    pub bc_residual: f64,
}

/// A mesh change.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshInfo {
    /// Index of the new mesh.
    pub mesh_index: usize,
    /// Nodes of the old mesh.
    pub nodes_before: usize,
    /// Nodes of the new mesh.
    pub nodes_after: usize,
    /// Max relative rms residual on the old mesh (the reason for the change).
    pub max_residual: f64,
    /// Intervals that received one new node (at the midpoint).
    pub refined_once: usize,
    /// Intervals that received two new nodes (at a third and two thirds).
    pub refined_twice: usize,
    /// Nodes removed by coarsening.
    pub removed: usize,
}

/// Observer of a run; every method has a no-op default.
pub trait BvpObserver {
    /// After every Newton iteration.
    fn on_newton_iteration(&mut self, _info: &NewtonInfo) {}
    /// After the mesh was refined/coarsened.
    fn on_mesh_refinement(&mut self, _info: &MeshInfo) {}
    /// Once, with the final solution.
    fn on_finish(&mut self, _solution: &BvpSolution) {}
    /// Checked after each mesh's Newton run: `true` ends the solve as
    /// [`BvpStatus::NotConverged`](crate::bvp::BvpStatus::NotConverged) without refining
    /// further (a caller stopping on a signal).
    fn interrupted(&self) -> bool {
        false
    }
}
