//! The outer loop: validate, Newton on the mesh, residual control, refine, repeat.

use super::{BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution};

/// Solves `problem` from `guess` with `settings`.
///
/// Returns `Err` when the inputs can never run (see [`BvpSetupError`]); otherwise the
/// solution, whose `status` says how the run ended (a failed run carries its last iterate).
#[must_use = "the solution carries the status of the run"]
pub fn solve(
    problem: &dyn BvpProblem,
    guess: &BvpGuess,
    settings: &BvpSettings,
    observer: Option<&mut dyn BvpObserver>,
) -> Result<BvpSolution, BvpSetupError> {
    let _ = (problem, guess, settings, observer);
    todo!("being written")
}
