//! Continuation in the homotopy parameter `c` (DESIGN.md 3.6). This module only calls
//! `bvp::solve` on a family of problems `P(c)`.
//!
//! For now: the paper's fixed schedule (a list of `c` values, each solve warm-started from
//! the previous solution, every converged step kept). The automatic step control is a
//! later addition: it is another [`Schedule`] implementation (it decides the next `c` from
//! the outcome of the last step), with the same [`Continuation`] result.

use crate::bvp::{solve, BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStatus};

/// A one-parameter family of BVPs `P(c)`.
pub trait Family {
    /// Sets `c`.
    fn set_c(&mut self, c: f64);
    /// The problem at the current `c`.
    fn problem(&self) -> &dyn BvpProblem;
    /// Called before each solve (e.g. to clear diagnostics); default nothing.
    fn before_solve(&self) {}
    /// A description of why the last solve failed, beyond the BVP status (default none).
    fn diagnostic(&self) -> Option<String> {
        None
    }
}

impl Family for crate::indirect::Indirect {
    fn set_c(&mut self, c: f64) {
        crate::indirect::Indirect::set_c(self, c);
    }
    fn problem(&self) -> &dyn BvpProblem {
        &self.bvp
    }
    fn before_solve(&self) {
        self.bvp.clear_diagnostic();
        self.bvp.reset_warm_start();
    }
    fn diagnostic(&self) -> Option<String> {
        self.bvp.last_diagnostic().map(|d| d.to_string())
    }
}

/// Decides the next value of `c`.
pub trait Schedule {
    /// The next `c` after the last step (`last` = `None` before the first step; the
    /// outcome says whether the last step converged). `None` ends the continuation.
    fn next(&mut self, last: Option<(f64, bool)>) -> Option<f64>;
}

/// The paper's fixed zero path: a list of `c` values, stopping at the first failure.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedSchedule {
    values: Vec<f64>,
    pos: usize,
}

impl FixedSchedule {
    /// A schedule through `values` in order.
    #[must_use]
    pub fn new(values: &[f64]) -> Self {
        FixedSchedule { values: values.to_vec(), pos: 0 }
    }

    /// The one-link zero path of the paper's appendix: `c = 0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1`.
    #[must_use]
    pub fn paper_one_link() -> Self {
        Self::new(&[0.0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1.0])
    }
}

impl Schedule for FixedSchedule {
    fn next(&mut self, last: Option<(f64, bool)>) -> Option<f64> {
        if let Some((_, false)) = last {
            return None;
        }
        let v = self.values.get(self.pos).copied();
        self.pos += 1;
        v
    }
}

/// One converged step.
#[derive(Debug, Clone)]
pub struct ContinuationStep {
    /// Its `c`.
    pub c: f64,
    /// The solution.
    pub solution: BvpSolution,
}

/// How a continuation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ContinuationStatus {
    /// Every step of the schedule converged.
    Completed,
    /// The step at `c` failed with `status` (and the family's diagnostic, if any).
    Failed { c: f64, status: BvpStatus, diagnostic: Option<String> },
}

/// The result: every converged step, in order (the last is the best solution reached).
#[derive(Debug, Clone)]
#[must_use]
pub struct Continuation {
    /// Converged steps.
    pub steps: Vec<ContinuationStep>,
    /// How it ended.
    pub status: ContinuationStatus,
}

impl Continuation {
    /// The last converged `c`, if any.
    #[must_use]
    pub fn c_reached(&self) -> Option<f64> {
        self.steps.last().map(|s| s.c)
    }
    /// The last converged solution, if any.
    #[must_use]
    pub fn last(&self) -> Option<&BvpSolution> {
        self.steps.last().map(|s| &s.solution)
    }
}

/// Progress of a continuation (the library prints nothing).
pub trait ContinuationObserver {
    /// After each attempted step.
    fn on_step(&mut self, _c: f64, _solution: &BvpSolution) {}
}

/// Runs the continuation: for each `c` the schedule proposes, set it, solve warm-started
/// from the last converged solution (the first from `guess`), keep it if converged. After
/// a failed step the schedule is asked again (a fixed schedule stops; a step-control
/// schedule may propose a smaller step). At the end the family is left at the last
/// converged `c`, and the status is `Completed` if the last attempted step converged.
///
/// # Errors
/// A [`BvpSetupError`] (bad guess or settings).
pub fn run(
    family: &mut dyn Family,
    schedule: &mut dyn Schedule,
    guess: &BvpGuess,
    settings: &BvpSettings,
    mut observer: Option<&mut dyn ContinuationObserver>,
    mut bvp_observer: Option<&mut dyn BvpObserver>,
) -> Result<Continuation, BvpSetupError> {
    let mut steps: Vec<ContinuationStep> = Vec::new();
    let mut last: Option<(f64, bool)> = None;
    let mut failure: Option<ContinuationStatus> = None;
    while let Some(c) = schedule.next(last) {
        family.set_c(c);
        family.before_solve();
        let g = steps.last().map_or_else(|| guess.clone(), |s| BvpGuess::from_solution(&s.solution));
        let sol = solve(family.problem(), &g, settings, bvp_observer.as_deref_mut())?;
        if let Some(o) = observer.as_deref_mut() {
            o.on_step(c, &sol);
        }
        let ok = sol.status.is_converged();
        last = Some((c, ok));
        if ok {
            steps.push(ContinuationStep { c, solution: sol });
            failure = None;
        } else {
            failure = Some(ContinuationStatus::Failed { c, status: sol.status, diagnostic: family.diagnostic() });
        }
    }
    if let Some(s) = steps.last() {
        family.set_c(s.c);
    }
    Ok(Continuation { steps, status: failure.unwrap_or(ContinuationStatus::Completed) })
}
