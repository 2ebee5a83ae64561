//! JSON summaries.

use std::collections::BTreeMap;
use std::io;
use std::path::Path;

use serde::Serialize;

use crate::bvp::{BvpSolution, BvpStatus, EvalSource};

/// Writes any serializable value as pretty JSON (with a final newline).
pub fn write_json(path: impl AsRef<Path>, value: &impl Serialize) -> io::Result<()> {
    let mut s = serde_json::to_string_pretty(value).map_err(io::Error::other)?;
    s.push('\n');
    std::fs::write(path, s)
}

/// Stable snake_case name of a BVP status, as written in `summary.json`.
#[must_use]
pub fn bvp_status_name(status: &BvpStatus) -> &'static str {
    match status {
        BvpStatus::Converged => "converged",
        BvpStatus::MaxNodes => "max_nodes",
        BvpStatus::SingularJacobian => "singular_jacobian",
        BvpStatus::NotConverged => "not_converged",
        BvpStatus::NonFinite { .. } => "non_finite",
        BvpStatus::BcNotMet => "bc_not_met",
    }
}

/// A sentence explaining a status (for `message` and the terminal).
#[must_use]
pub(crate) fn bvp_status_message(status: &BvpStatus, variables: &[String]) -> String {
    match status {
        BvpStatus::Converged => "converged: residual and boundary conditions within tolerance".into(),
        BvpStatus::MaxNodes => "the mesh needed more than max_nodes nodes to meet the tolerance (raise max_nodes, or loosen tolerance)".into(),
        BvpStatus::SingularJacobian => "the Newton matrix is singular (check the boundary conditions: too few independent ones, or a bad guess)".into(),
        BvpStatus::NotConverged => "Newton's method did not converge (try a better initial guess or a continuation)".into(),
        BvpStatus::NonFinite { t, component, source } => {
            let what = match source {
                EvalSource::Rhs => "the right-hand side",
                EvalSource::RhsJacobian => "the Jacobian of the right-hand side",
                EvalSource::Bc => "the boundary condition",
                EvalSource::BcJacobian => "the Jacobian of the boundary condition",
            };
            let name = match source {
                EvalSource::Rhs | EvalSource::RhsJacobian => variables.get(*component).map_or_else(|| format!("component {component}"), |v| format!("`{v}'`")),
                _ => format!("condition {}", component + 1),
            };
            format!("{what} is not finite at t = {t} in {name}")
        }
        BvpStatus::BcNotMet => "the boundary conditions could not be met within tolerance".into(),
    }
}

/// `summary.json` of `pontryagin bvp`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BvpSummary {
    /// The problem's name (the BVP model's `name`).
    pub problem: String,
    /// See [`bvp_status_name`].
    pub status: String,
    /// The status in words, naming the variable or condition at fault.
    pub message: String,
    /// Mesh nodes of the final solution (interfaces counted twice).
    pub nodes: usize,
    /// Largest relative rms residual of the continuous extension over the intervals.
    pub max_residual: f64,
    /// Largest absolute boundary-condition residual.
    pub bc_residual: f64,
    /// Where the right-hand side jumps ([`BvpSolution::jumps`]): narrow intervals accepted
    /// with a residual above tol (they are in `max_residual`).
    pub jumps: Vec<f64>,
    /// Unknown parameters by name.
    pub parameters: BTreeMap<String, f64>,
    /// Newton iterations over all meshes.
    pub newton_iterations: usize,
    /// Mesh changes (refinement and/or coarsening).
    pub mesh_refinements: usize,
    /// Wall time of the solve, in seconds.
    pub wall_time_s: f64,
}

impl BvpSummary {
    /// The summary of a run of problem `name` with these variable and parameter names.
    #[must_use]
    pub fn new(name: &str, sol: &BvpSolution, variables: &[String], parameters: &[String]) -> Self {
        BvpSummary {
            problem: name.to_string(),
            status: bvp_status_name(&sol.status).to_string(),
            message: bvp_status_message(&sol.status, variables),
            nodes: sol.n_nodes(),
            max_residual: sol.max_residual,
            bc_residual: sol.bc_residual,
            jumps: sol.jumps.clone(),
            parameters: parameters.iter().cloned().zip(sol.p.iter().copied()).collect(),
            newton_iterations: sol.stats.newton_iterations,
            mesh_refinements: sol.stats.mesh_refinements,
            wall_time_s: sol.stats.wall_time.as_secs_f64(),
        }
    }
}
