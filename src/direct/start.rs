//! The direct start (issue #17 item 4): a coarse Hermite-Simpson NLP solved by IPOPT, its
//! states, controls and defect-multiplier costates (second-order estimates,
//! [`DirectSolution::costates`]) taken as the guess of the indirect solve
//! ([`crate::indirect::solve_ocp_from`]), which then tries the real problem from them.

use std::time::Instant;

use super::{solve_direct, DirectError, DirectSettings, DirectSolution, NlpStatus};
use crate::indirect::{guess_is_used, solve_ocp_from, GuessStage, OcpGuess, WarmPath, WarmStartReport, OcpRun, ScheduleChoice, SolveObserver, SolveOcpError, SolveSettings};
use crate::ocp::Ocp;

/// Mesh intervals of the coarse direct solve (Hermite-Simpson: `2 N + 1` points). Coarse,
/// since it only has to put Newton inside the indirect solution's basin; 50 is also the
/// direct method's default mesh (`DirectSettings::default`).
pub const DIRECT_START_INTERVALS: usize = 50;

/// The direct solution as a guess in the user's variables: states, controls, costates,
/// parameters, and its final time (the last point).
#[must_use]
pub fn guess_from_direct(ocp: &Ocp, d: &DirectSolution, source: &str) -> OcpGuess {
    let mut guess = OcpGuess {
        t: d.t.clone(),
        columns: Vec::new(),
        parameters: ocp.parameters.iter().map(|p| p.name.clone()).zip(d.parameters.iter().copied()).collect(),
        boundary_multipliers: Vec::new(),
        source: source.to_owned(),
    };
    guess.add_columns(ocp.states.iter().map(|s| s.name.clone()), &d.states);
    if d.costates.iter().all(|l| l.len() == ocp.states.len()) && !d.costates.is_empty() {
        guess.add_columns(ocp.states.iter().map(|s| format!("lambda_{}", s.name)), &d.costates);
    }
    guess.add_columns(ocp.controls.iter().map(|u| u.name.clone()), &d.controls);
    guess
}

/// Errors of [`solve_from_direct`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DirectStartError {
    /// The direct NLP could not be set up or run (e.g. IPOPT not built).
    #[error("direct start: {0}")]
    Direct(#[from] DirectError),
    /// The direct solve ended without a usable point.
    #[error("direct start: IPOPT ended with {status:?} on {intervals} intervals; no usable guess")]
    NoGuess {
        /// How IPOPT ended.
        status: NlpStatus,
        /// The mesh.
        intervals: usize,
    },
    /// The indirect solve from it.
    #[error(transparent)]
    Indirect(#[from] SolveOcpError),
}

/// Solves the coarse direct problem (`intervals` Hermite-Simpson intervals, IPOPT's default
/// settings at its quiet level), then the indirect problem from its solution
/// ([`solve_ocp_from`]: the real problem first, the continuation if that fails). The run's
/// `warm_start` carries the direct stage.
///
/// # Errors
/// [`DirectStartError`].
pub fn solve_from_direct(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    intervals: usize,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, DirectStartError> {
    if !guess_is_used(ocp, schedule) {
        // The indirect solve would not use the direct solution: skip the NLP.
        let mut run = crate::indirect::solve_ocp(ocp, settings, schedule, observer)?;
        run.warm_start = Some(WarmStartReport {
            source: "direct solution (not computed)".into(),
            with_costates: false,
            path: WarmPath::NotUsed,
            stage: None,
        });
        return Ok(run);
    }
    let start = Instant::now();
    let ds = DirectSettings { intervals, ..DirectSettings::default() };
    let d = solve_direct(ocp, &ds)?;
    let stage = GuessStage {
        method: "direct Hermite-Simpson + IPOPT".into(),
        intervals,
        status: format!("{:?}", d.status),
        cost: d.cost,
        iterations: d.nlp.stats.iterations,
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    let usable = !d.t.is_empty() && d.states.iter().flatten().chain(d.costates.iter().flatten()).all(|v| v.is_finite());
    if !usable {
        return Err(DirectStartError::NoGuess { status: d.status, intervals });
    }
    let source = format!("direct solution ({intervals} Hermite-Simpson intervals)");
    let guess = guess_from_direct(ocp, &d, &source);
    let mut run = solve_ocp_from(ocp, settings, schedule, &guess, observer)?;
    if let Some(w) = run.warm_start.as_mut() {
        w.stage = Some(stage);
    }
    Ok(run)
}
