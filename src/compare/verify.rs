//! [`verify`]: the indirect solution of a problem against a direct (NLP) solution of the
//! same problem (DESIGN.md 3.4, the paper's Fig. 7).

use std::time::Instant;

use super::run_message;
use crate::direct::{solve_direct, DirectError, DirectSettings, DirectSolution};
use crate::indirect::pipeline::{solve_ocp, SolveOcpError};
use crate::indirect::{OcpSolution, RunStatus, ScheduleChoice, SolveSettings};
use crate::ocp::Ocp;
use crate::report::verify::{sq_error_curve, IndirectOutcome, IndirectStates, VerifyError as StatesError, VerifySummary};

/// What [`verify`] runs.
#[derive(Debug, Clone)]
pub struct VerifySettings {
    /// Settings of the indirect solve (BVP, control law, continuation).
    pub solve: SolveSettings,
    /// Its homotopy schedule.
    pub schedule: ScheduleChoice,
    /// The direct solve.
    pub direct: DirectSettings,
}

/// What [`verify`] returns: the summary (`verify.json`), both solutions and the squared
/// state difference over time (the plotted curve).
#[derive(Debug)]
pub struct VerifyReport {
    /// The numbers of the comparison.
    pub summary: VerifySummary,
    /// The indirect solution (final, or last converged step).
    pub indirect: OcpSolution,
    /// The direct solution.
    pub direct: DirectSolution,
    /// `(t, |x_direct(t) - x_indirect(t)|^2)` sampled on the direct mesh
    /// ([`sq_error_curve`]).
    pub error_curve: (Vec<f64>, Vec<f64>),
}

/// Errors of [`verify`]: a run that cannot take place or gives nothing to compare.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The schedule asked for is not declared by the problem.
    #[error("no homotopy schedule named `{name}` (the file has: {})", known.join(", "))]
    UnknownSchedule {
        /// The name asked for.
        name: String,
        /// The problem's schedules.
        known: Vec<String>,
    },
    /// The direct method could not run.
    #[error("direct method: {0}")]
    Direct(DirectError),
    /// The indirect method could not be set up.
    #[error("indirect method: {0}")]
    Indirect(SolveOcpError),
    /// Not even the first continuation step converged.
    #[error("the indirect method found no solution: {0}")]
    NoIndirectSolution(String),
    /// The indirect states could not be interpolated.
    #[error(transparent)]
    States(#[from] StatesError),
}

/// Solves `ocp` by the direct method (first: without the `ipopt` feature this fails at
/// once) and by the indirect one, and compares them: costs, violations,
/// `int |x_direct - x_indirect|^2 dt` ([`DirectSolution::trajectory_sq_error`]) and the
/// largest state difference on the error curve.
///
/// # Errors
/// [`VerifyError`].
pub fn verify(ocp: &Ocp, settings: &VerifySettings) -> Result<VerifyReport, VerifyError> {
    if let ScheduleChoice::Named(name) = &settings.schedule {
        if ocp.homotopy.schedule(name).is_none() {
            let known = ocp.homotopy.schedules.iter().map(|s| s.name.clone()).collect();
            return Err(VerifyError::UnknownSchedule { name: name.clone(), known });
        }
    }
    let start = Instant::now();
    let direct = solve_direct(ocp, &settings.direct).map_err(VerifyError::Direct)?;
    let direct_wall = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let run = solve_ocp(ocp, &settings.solve, &settings.schedule, None)
        .map_err(VerifyError::Indirect)?;
    let indirect_wall = start.elapsed().as_secs_f64();
    let (outcome, message) = match &run.status {
        RunStatus::Solved => (IndirectOutcome::Solved, format!("solved ({} continuation steps)", run.steps.len())),
        RunStatus::Stopped { .. } => (IndirectOutcome::Stopped, run_message(&run.status)),
    };
    let Some(indirect) = run.solution else {
        return Err(VerifyError::NoIndirectSolution(message));
    };

    let interp = IndirectStates::new(ocp, &indirect)?;
    let sq_error = direct.trajectory_sq_error(&|t| interp.at(t));
    let (curve_t, curve_e, max_dx) = sq_error_curve(&direct, &interp);
    let summary = VerifySummary {
        problem: ocp.name.clone(),
        indirect_status: outcome,
        indirect_message: message,
        indirect_cost: indirect.cost,
        indirect_nodes: indirect.nodes,
        indirect_max_violation: indirect.max_violation(),
        indirect_wall_time_s: indirect_wall,
        direct_status: direct.status,
        direct_cost: direct.cost,
        direct_max_violation: direct.max_violation,
        direct_iterations: direct.nlp.stats.iterations,
        direct_wall_time_s: direct_wall,
        scheme: direct.scheme,
        intervals: settings.direct.intervals,
        direct_points: direct.t.len(),
        cost_difference: direct.cost - indirect.cost,
        trajectory_sq_error: sq_error,
        max_state_difference: max_dx,
    };
    Ok(VerifyReport { summary, indirect, direct, error_curve: (curve_t, curve_e) })
}
