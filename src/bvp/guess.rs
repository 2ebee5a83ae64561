//! Initial guesses: mesh, values at the nodes and parameters.

use super::{BvpProblem, BvpSolution};

/// An initial guess for [`crate::bvp::solve`].
///
/// - `mesh`: node times, increasing from `a` to `b`; each interface time of the problem
///   appears exactly twice (left-limit node, then right-limit node), no other time repeats.
///   The nodes between two interfaces form one region; every region needs at least 2 nodes.
/// - `y`: node-major values, `y[k * n + i]` is component `i` at node `k` (`mesh.len() * n`).
/// - `p`: the `n_p` parameters.
///
/// `solve` validates all of this and returns a `BvpSetupError` naming the bad entry.
#[derive(Debug, Clone, PartialEq)]
pub struct BvpGuess {
    /// Node times, increasing, interfaces twice.
    pub mesh: Vec<f64>,
    /// Node-major values: `y[k * n + i]` is component `i` at node `k`.
    pub y: Vec<f64>,
    /// Guesses of the `n_p` unknown parameters.
    pub p: Vec<f64>,
}

impl BvpGuess {
    /// A guess from raw parts (see the struct documentation for the layout).
    #[must_use]
    pub fn new(mesh: Vec<f64>, y: Vec<f64>, p: Vec<f64>) -> Self {
        BvpGuess { mesh, y, p }
    }

    /// The mesh for `problem` on `[a, b]`: each region (split at `problem.interfaces()`)
    /// gets `nodes_per_region` equally spaced nodes (interfaces appear twice).
    /// Regions get at least 2 nodes.
    #[must_use]
    pub fn uniform_mesh(problem: &dyn BvpProblem, a: f64, b: f64, nodes_per_region: usize) -> Vec<f64> {
        let mut bounds = Vec::with_capacity(problem.interfaces().len() + 2);
        bounds.push(a);
        bounds.extend_from_slice(problem.interfaces());
        bounds.push(b);
        let m = nodes_per_region.max(2);
        let mut mesh = Vec::with_capacity(m * (bounds.len() - 1));
        for w in bounds.windows(2) {
            for k in 0..m {
                let s = k as f64 / (m - 1) as f64;
                mesh.push(if k + 1 == m { w[1] } else { w[0] + s * (w[1] - w[0]) });
            }
        }
        mesh
    }

    /// Guess `y(t) = f(t, region)` on [`BvpGuess::uniform_mesh`]; `f(t, region, y)` writes the
    /// `n` values at time `t` in region `region` (an interface node is evaluated once with
    /// the left region's index and once with the right one's).
    #[must_use]
    pub fn from_fn(
        problem: &dyn BvpProblem,
        a: f64,
        b: f64,
        nodes_per_region: usize,
        p: &[f64],
        mut f: impl FnMut(f64, usize, &mut [f64]),
    ) -> Self {
        let n = problem.n_states();
        let mesh = Self::uniform_mesh(problem, a, b, nodes_per_region);
        let per = nodes_per_region.max(2);
        let mut y = vec![0.0; mesh.len() * n];
        for (k, &t) in mesh.iter().enumerate() {
            f(t, k / per, &mut y[k * n..(k + 1) * n]);
        }
        BvpGuess { mesh, y, p: p.to_vec() }
    }

    /// The constant guess `y(t) = y0` on [`BvpGuess::uniform_mesh`].
    #[must_use]
    pub fn constant(
        problem: &dyn BvpProblem,
        a: f64,
        b: f64,
        nodes_per_region: usize,
        y0: &[f64],
        p: &[f64],
    ) -> Self {
        Self::from_fn(problem, a, b, nodes_per_region, p, |_, _, y| {
            let m = y.len().min(y0.len());
            y[..m].copy_from_slice(&y0[..m]);
        })
    }

    /// Warm start from a previous solution, on its mesh (continuation uses this).
    #[must_use]
    pub fn from_solution(solution: &BvpSolution) -> Self {
        BvpGuess {
            mesh: solution.mesh.clone(),
            y: solution.y.clone(),
            p: solution.p.clone(),
        }
    }

    /// Replaces the parameters.
    #[must_use]
    pub fn with_params(mut self, p: &[f64]) -> Self {
        self.p = p.to_vec();
        self
    }
}
