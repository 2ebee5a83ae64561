//! [`verify`]: the indirect solution of a problem against a direct (NLP) solution of the
//! same problem (DESIGN.md 3.4, the paper's Fig. 7).

use std::time::Instant;

use super::run_message;
use crate::direct::{solve_direct, DirectError, DirectSettings, DirectSolution};
use crate::indirect::pipeline::{solve_ocp, SolveOcpError};
use crate::indirect::{OcpSolution, RunStatus, ScheduleChoice, SolveSettings};
use crate::ocp::Ocp;
use crate::report::verify::{sq_error_curve, IndirectOutcome, IndirectStates, Verdict, VerifyError as StatesError, VerifySummary};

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

/// Agreement floor of the verdict, relative to `1 + |J|`: the tolerances of both solvers
/// (IPOPT `tol = 1e-8` on the scaled NLP; the BVP's `tol = 1e-6` puts the indirect cost
/// within about 2e-8) and the offset of an FDA row `g(x + f dt) <= 0` from the direct
/// method's `g <= 0` (3.2e-7 on one_link at `dt = 1e-3`, bench/reference/direct_reference.json).
pub const VERDICT_FLOOR: f64 = 1e-6;
/// Safety factor on the direct method's mesh error `|J_N - J_{N/2}|`: with Hermite-Simpson
/// (order 4 on smooth arcs) the error of `J_N` is about a fifteenth of it; at the
/// junctions of a state constraint the order drops towards 1, where it is about equal.
pub const VERDICT_MESH_FACTOR: f64 = 2.0;

/// The largest `|J_direct - J_indirect|` that counts as agreement:
/// `VERDICT_MESH_FACTOR |J_N - J_{N/2}| + |bias| + VERDICT_FLOOR (1 + |J_N|)`, with `bias`
/// the indirect run's own estimated offsets (the regularization's and the soft rows' bias
/// estimates).
#[must_use]
pub fn agreement_bound(direct: f64, coarse: f64, bias: f64) -> f64 {
    VERDICT_MESH_FACTOR * (direct - coarse).abs() + bias.abs() + VERDICT_FLOOR * (1.0 + direct.abs())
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
    // The same scheme on half the intervals: the direct method's own mesh error.
    let coarse = DirectSettings {
        intervals: (settings.direct.intervals / 2).max(2),
        ..settings.direct.clone()
    };
    let direct_coarse = solve_direct(ocp, &coarse)
        .ok()
        .filter(|d| d.status.is_success() && d.cost.is_finite())
        .map(|d| d.cost);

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
    let certified = indirect.certificate.as_ref().is_none_or(|c| c.failure.is_none());
    let bias = run.regularization.as_ref().and_then(|r| r.bias_estimate).unwrap_or(0.0).abs()
        + run.designed.as_ref().and_then(|d| d.soft_rows.as_ref()).and_then(|r| r.bias_estimate).unwrap_or(0.0).abs();
    let bound = direct_coarse.map(|jc| agreement_bound(direct.cost, jc, bias));
    let difference = direct.cost - indirect.cost;
    let (verdict, reason) = if outcome != IndirectOutcome::Solved {
        (Verdict::Inconclusive, format!("the indirect method stopped: {message}"))
    } else if !certified {
        (Verdict::Inconclusive, "the indirect solution's certificate fails".to_owned())
    } else if !direct.status.is_success() || !direct.cost.is_finite() {
        (Verdict::Inconclusive, format!("the direct method did not solve: {}", direct.status))
    } else {
        match bound {
            None => (Verdict::Inconclusive, "the direct method did not solve on half the intervals (no mesh error)".to_owned()),
            Some(b) if difference.abs() <= b => (
                Verdict::Agree,
                format!("|J_direct - J_indirect| = {:.3e} <= {b:.3e} (the direct mesh error and tolerance)", difference.abs()),
            ),
            Some(b) => (
                Verdict::Disagree,
                format!(
                    "|J_direct - J_indirect| = {:.3e} > {b:.3e}: more than the direct method's own mesh error and \
                     tolerance (another local optimum, or a wrong one)",
                    difference.abs()
                ),
            ),
        }
    };
    let by_name = |names: &[String], values: &[f64]| names.iter().cloned().zip(values.iter().copied()).collect();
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
        cost_difference: difference,
        trajectory_sq_error: sq_error,
        max_state_difference: max_dx,
        indirect_parameters: by_name(&indirect.param_names, &indirect.parameters),
        direct_parameters: by_name(&indirect.param_names, &direct.parameters),
        final_times: [indirect.final_time, direct.final_time],
        direct_coarse_cost: direct_coarse,
        direct_mesh_error: direct_coarse.map(|jc| (direct.cost - jc).abs()),
        agreement_bound: bound,
        verdict,
        verdict_reason: reason,
    };
    Ok(VerifyReport { summary, indirect, direct, error_curve: (curve_t, curve_e) })
}
