//! Continuation in the homotopy parameter `c` (DESIGN.md 3.6). This module only calls
//! `bvp::solve` on a family of problems `P(c)`.
//!
//! For now: the paper's fixed schedule (a list of `c` values, each solve warm-started from
//! the previous solution, every converged step kept). The automatic step control is a
//! later addition: it is another [`Schedule`] implementation (it decides the next `c` from
//! the outcome of the last step), with the same [`Continuation`] result.

use crate::bvp::{
    solve, BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStatus,
};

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
        FixedSchedule {
            values: values.to_vec(),
            pos: 0,
        }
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

/// Spacing of a [`StepControl`] schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Spacing {
    /// Steps in the value.
    #[default]
    Linear,
    /// Steps in `ln(value)` (both ends > 0), e.g. an FDA `dt` over decades.
    Logarithmic,
}

/// A minimal step control from `from` to `to` (the full predictor-corrector step control is
/// a later issue): first step `initial_fraction` of the way, after a converged step the step
/// grows by `grow` (at most `max_fraction` of the way), after a failure it is multiplied by
/// `shrink` and retried from the last converged value, giving up below `min_fraction`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepControl {
    from: f64,
    to: f64,
    spacing: Spacing,
    /// First step as a fraction of the (scaled) distance. Default 0.1.
    pub initial_fraction: f64,
    /// Smallest step fraction before giving up. Default 1e-4.
    pub min_fraction: f64,
    /// Largest step fraction. Default 0.5.
    pub max_fraction: f64,
    /// Growth after a converged step. Default 1.5.
    pub grow: f64,
    /// Reduction after a failed step. Default 0.5 (halving).
    pub shrink: f64,
    step: f64,
    last_ok: Option<f64>,
}

impl StepControl {
    /// From `from` to `to` with the default tuning.
    #[must_use]
    pub fn new(from: f64, to: f64, spacing: Spacing) -> Self {
        StepControl {
            from,
            to,
            spacing,
            initial_fraction: 0.1,
            min_fraction: 1e-4,
            max_fraction: 0.5,
            grow: 1.5,
            shrink: 0.5,
            step: 0.0,
            last_ok: None,
        }
    }

    fn fwd(&self, v: f64) -> f64 {
        match self.spacing {
            Spacing::Linear => v,
            Spacing::Logarithmic => v.ln(),
        }
    }

    fn back(&self, s: f64) -> f64 {
        match self.spacing {
            Spacing::Linear => s,
            Spacing::Logarithmic => s.exp(),
        }
    }

    /// The value `step` (scaled) beyond `base` toward `to`, landing exactly on `to`.
    fn advance(&self, base: f64) -> f64 {
        let (b, e) = (self.fwd(base), self.fwd(self.to));
        let dist = e - b;
        if dist.abs() <= self.step.abs() {
            self.to
        } else {
            self.back(b + self.step * dist.signum())
        }
    }
}

impl Schedule for StepControl {
    fn next(&mut self, last: Option<(f64, bool)>) -> Option<f64> {
        let span = (self.fwd(self.to) - self.fwd(self.from)).abs();
        match last {
            None => {
                self.step = self.initial_fraction * span;
                Some(self.from)
            }
            Some((c, true)) => {
                let first = self.last_ok.is_none();
                self.last_ok = Some(c);
                if c == self.to {
                    return None;
                }
                if !first {
                    self.step = (self.step * self.grow).min(self.max_fraction * span);
                }
                Some(self.advance(c))
            }
            Some((_, false)) => {
                let base = self.last_ok?;
                self.step *= self.shrink;
                if self.step < self.min_fraction * span {
                    return None;
                }
                Some(self.advance(base))
            }
        }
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
    Failed {
        c: f64,
        status: BvpStatus,
        diagnostic: Option<String>,
    },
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
        let g = steps
            .last()
            .map_or_else(|| guess.clone(), |s| BvpGuess::from_solution(&s.solution));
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
            failure = Some(ContinuationStatus::Failed {
                c,
                status: sol.status,
                diagnostic: family.diagnostic(),
            });
        }
    }
    if let Some(s) = steps.last() {
        family.set_c(s.c);
    }
    Ok(Continuation {
        steps,
        status: failure.unwrap_or(ContinuationStatus::Completed),
    })
}
