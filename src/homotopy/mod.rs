//! Continuation in a scalar parameter (the homotopy `c`, or any named constant such as the
//! FDA `dt`), DESIGN.md 3.6. This module only calls [`Family::solve`] on a family `P(c)`.
//!
//! Two schedules decide the values of the parameter:
//! - [`FixedSchedule`]: the paper's hand-picked list (appendix: `c = 0, 0.0415, ..., 1`),
//!   each solve warm-started from the previous solution, stopping at the first failure;
//! - [`StepControl`]: automatic step control. Predictor = secant extrapolation of the last
//!   two converged solutions (the whole BVP solution, on the last mesh), corrector = the BVP
//!   solve from that prediction. A step that converged in at most
//!   [`StepSettings::fast_iterations`] Newton iterations lets the next one grow by
//!   [`StepSettings::grow`]; one that needed more than [`StepSettings::slow_iterations`]
//!   shrinks the next; a failed step is retried from the last converged value with the step
//!   multiplied by [`StepSettings::shrink`], and below [`StepSettings::min_step`] the
//!   continuation stops with [`ContinuationStatus::GaveUp`] ([`StopReason::StepBelowMinimum`]).
//!
//! Steps are measured in the schedule's coordinate `s(v)`: `v` itself ([`Spacing::Linear`])
//! or `ln v` ([`Spacing::Logarithmic`], for a `dt` over decades), as a fraction of the
//! stage's length `|s(to) - s(from)|`. [`run`] keeps every converged step;
//! [`run_on_path`] solves the values before the last at a looser path tolerance. A step
//! after the first may grow its mesh at most [`STEP_MESH_GROWTH`]-fold.

use crate::bvp::{
    solve, BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStatus,
};

/// A one-parameter family of BVPs `P(c)`: the continuation only sets `c` and solves.
pub trait Family {
    /// Sets `c`.
    fn set_c(&mut self, c: f64);
    /// Solves the member at the current `c` from `guess` (each call independent of the
    /// earlier ones).
    ///
    /// # Errors
    /// A [`BvpSetupError`] (bad guess or settings).
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError>;
}

/// The result of one [`Family::solve`].
#[derive(Debug, Clone)]
pub struct FamilySolution {
    /// The BVP result.
    pub solution: BvpSolution,
    /// Why the solve failed beyond the BVP status (e.g. a pointwise diagnostic), if known.
    pub diagnostic: Option<String>,
}

/// [`Family::solve`] of a plain [`BvpProblem`]: `bvp::solve`, no diagnostic.
///
/// # Errors
/// A [`BvpSetupError`] (bad guess or settings).
pub fn solve_problem(
    problem: &dyn BvpProblem,
    guess: &BvpGuess,
    settings: &BvpSettings,
    observer: Option<&mut dyn BvpObserver>,
) -> Result<FamilySolution, BvpSetupError> {
    Ok(FamilySolution {
        solution: solve(problem, guess, settings, observer)?,
        diagnostic: None,
    })
}

/// The outcome of one attempted step, as a [`Schedule`] sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The parameter value of the step.
    pub value: f64,
    /// Whether the BVP solve converged.
    pub converged: bool,
    /// Newton iterations on the first mesh (the predictor's): the measure of how good
    /// the prediction was (later meshes only refine).
    pub newton_iterations: usize,
}

/// How the corrector's starting point is formed from the converged steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Predictor {
    /// The last converged solution as it is (the paper's warm start).
    WarmStart,
    /// Secant through the last two converged solutions, see [`secant_guess`]; the warm start
    /// while only one is known.
    #[default]
    Secant,
}

/// Why a continuation stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// A value of a fixed list failed (the list gives no alternative).
    ValueFailed,
    /// The automatic step fell below the minimum (`step` and `min_step` in the schedule's
    /// coordinate).
    StepBelowMinimum {
        /// The step that was to be tried next.
        step: f64,
        /// The smallest step allowed ([`StepSettings::min_step`]).
        min_step: f64,
    },
    /// [`StepSettings::max_steps`] attempts were made.
    MaxSteps {
        /// Steps attempted, converged or not.
        attempts: usize,
    },
    /// The observer asked to stop ([`ContinuationObserver::interrupted`], e.g. on SIGINT).
    Interrupted,
}

/// Decides the next value of the parameter.
pub trait Schedule {
    /// The next value after the last attempted step (`None` before the first step).
    /// `None` ends the continuation.
    fn next(&mut self, last: Option<&StepOutcome>) -> Option<f64>;
    /// Why the schedule ended before its end, if it did (asked after `next` returned
    /// `None`). Default: [`StopReason::ValueFailed`] if the last step failed (set by the
    /// caller), else none.
    fn stop_reason(&self) -> Option<StopReason> {
        None
    }
    /// The predictor to use. Default [`Predictor::WarmStart`].
    fn predictor(&self) -> Predictor {
        Predictor::WarmStart
    }
    /// The coordinate in which steps (and the secant) are linear. Default `v`.
    fn coordinate(&self, v: f64) -> f64 {
        v
    }
    /// The size of the step that proposed the last value (in the coordinate), if any.
    fn step(&self) -> Option<f64> {
        None
    }
    /// Whether `v`, the value just proposed, is the schedule's last (solved at the full
    /// tolerance by [`run_on_path`]). Default: no.
    fn is_last(&self, _v: f64) -> bool {
        false
    }
}

/// The paper's fixed zero path: a list of values, stopping at the first failure.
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
    fn next(&mut self, last: Option<&StepOutcome>) -> Option<f64> {
        if last.is_some_and(|o| !o.converged) {
            return None;
        }
        let v = self.values.get(self.pos).copied();
        self.pos += 1;
        v
    }
    fn is_last(&self, _v: f64) -> bool {
        self.pos == self.values.len()
    }
}

/// Spacing of a [`StepControl`] schedule (declared with the model's stages).
pub use crate::ocp::Spacing;

/// First step, as a fraction of the stage length. 0.2: measured on the one-link and Van der
/// Pol examples (0.1 costs 2-3 more steps; both take 0.25 from c = 0 as well).
pub const DEFAULT_INITIAL_STEP: f64 = 0.2;
/// Smallest step (fraction of the stage length) before giving up: 2^-13 of the way, i.e.
/// about 10 halvings of the initial step.
pub const DEFAULT_MIN_STEP: f64 = 1.0 / 8192.0;
/// Largest step (fraction of the stage length). 1: a stage that is easy may be done in one.
pub const DEFAULT_MAX_STEP: f64 = 1.0;
/// Growth after a fast step. 2: doubling, undone by one halving (the usual pairing of
/// step-doubling continuation codes, e.g. Allgower and Georg, "Introduction to Numerical
/// Continuation Methods", sec. 6.1, step-length adaptation by contraction counts).
pub const DEFAULT_GROW: f64 = 2.0;
/// Reduction after a failed step: halving (DESIGN.md 3.6).
pub const DEFAULT_SHRINK: f64 = 0.5;
/// "Fast" Newton convergence: at most this many iterations on the first (predicted) mesh.
/// The control law is only piecewise smooth (active-set switches), so the damped Newton
/// method needs 5-9 iterations there even for small steps on the examples (measured: with
/// 3-5 here the steps never grow and one-link takes 13-26 steps instead of 6).
pub const DEFAULT_FAST_ITERATIONS: usize = 8;
/// "Slow" Newton convergence: more than this many iterations on the first mesh shrinks the
/// next step by [`DEFAULT_SHRINK`] (the step converged, but the path is bending). Below the
/// BVP's per-mesh limit (`indirect::DEFAULT_MAX_NEWTON_ITERATIONS` = 20).
pub const DEFAULT_SLOW_ITERATIONS: usize = 16;
/// BVP tolerance of the homotopy steps before a stage's last: scipy's `solve_bvp` default
/// `tol`. The one-link path at 1e-3, then its last step at 1e-6, takes a third of the time
/// of the path at 1e-6, to the same cost (bench/README.md, "the tolerance along the path").
pub const DEFAULT_PATH_TOL: f64 = 1e-3;
/// Safety bound on attempted steps per stage.
pub const DEFAULT_MAX_STEPS: usize = 400;

/// Tuning of [`StepControl`]; steps are fractions of the stage length in the schedule's
/// coordinate. Defaults: the `DEFAULT_*` constants of this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSettings {
    /// First step. Default [`DEFAULT_INITIAL_STEP`].
    pub initial_step: f64,
    /// Smallest step before giving up. Default [`DEFAULT_MIN_STEP`].
    pub min_step: f64,
    /// Largest step. Default [`DEFAULT_MAX_STEP`].
    pub max_step: f64,
    /// Growth factor after a fast step (> 1). Default [`DEFAULT_GROW`].
    pub grow: f64,
    /// Reduction factor after a failed or slow step (in (0, 1)). Default [`DEFAULT_SHRINK`].
    pub shrink: f64,
    /// Newton iterations counted as fast. Default [`DEFAULT_FAST_ITERATIONS`].
    pub fast_iterations: usize,
    /// Newton iterations above which a converged step counts as slow. Default
    /// [`DEFAULT_SLOW_ITERATIONS`].
    pub slow_iterations: usize,
    /// Attempted steps before giving up. Default [`DEFAULT_MAX_STEPS`].
    pub max_steps: usize,
    /// The predictor. Default [`Predictor::Secant`].
    pub predictor: Predictor,
    /// BVP tolerance (`tol` and `bc_tol`) of the homotopy steps in `c` before a stage's
    /// last, where it is looser than the solve's own (see [`StepSettings::path_settings`]
    /// and [`run_on_path`]). Default [`DEFAULT_PATH_TOL`].
    pub path_tol: f64,
}

impl StepSettings {
    /// The BVP settings of the steps before a stage's last: `settings` with `tol` and
    /// `bc_tol` raised to [`StepSettings::path_tol`] where they are tighter.
    #[must_use]
    pub fn path_settings(&self, settings: &BvpSettings) -> BvpSettings {
        let mut s = settings.clone();
        s.tol = s.tol.max(self.path_tol);
        s.bc_tol = s.bc_tol.max(self.path_tol);
        s
    }

    /// Whether [`StepSettings::path_settings`] of `settings` is looser than `settings`.
    #[must_use]
    pub fn loosens(&self, settings: &BvpSettings) -> bool {
        self.path_tol > settings.tol.min(settings.bc_tol)
    }

    /// The `path_tol` that solves every step at `settings`' own tolerance.
    #[must_use]
    pub fn every_step_at_tol(settings: &BvpSettings) -> f64 {
        settings.tol.min(settings.bc_tol)
    }
}

impl Default for StepSettings {
    fn default() -> Self {
        StepSettings {
            initial_step: DEFAULT_INITIAL_STEP,
            min_step: DEFAULT_MIN_STEP,
            max_step: DEFAULT_MAX_STEP,
            grow: DEFAULT_GROW,
            shrink: DEFAULT_SHRINK,
            fast_iterations: DEFAULT_FAST_ITERATIONS,
            slow_iterations: DEFAULT_SLOW_ITERATIONS,
            max_steps: DEFAULT_MAX_STEPS,
            predictor: Predictor::Secant,
            path_tol: DEFAULT_PATH_TOL,
        }
    }
}

/// Automatic step control from `from` to `to` (see the module documentation). The first
/// value is `from` itself (solved from the caller's guess); the last is exactly `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepControl {
    from: f64,
    to: f64,
    spacing: Spacing,
    /// Tuning.
    pub settings: StepSettings,
    /// Current step (fraction of the stage length).
    step: f64,
    /// Step that proposed the last value (`None` for the start value).
    last_step: Option<f64>,
    last_ok: Option<f64>,
    attempts: usize,
    stop: Option<StopReason>,
}

impl StepControl {
    /// From `from` to `to` with the default tuning.
    #[must_use]
    pub fn new(from: f64, to: f64, spacing: Spacing) -> Self {
        Self::with_settings(from, to, spacing, StepSettings::default())
    }

    /// From `from` to `to` with `settings`.
    #[must_use]
    pub fn with_settings(from: f64, to: f64, spacing: Spacing, settings: StepSettings) -> Self {
        StepControl {
            from,
            to,
            spacing,
            step: settings.initial_step,
            settings,
            last_step: None,
            last_ok: None,
            attempts: 0,
            stop: None,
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

    /// Stage length `|s(to) - s(from)|`.
    fn span(&self) -> f64 {
        (self.fwd(self.to) - self.fwd(self.from)).abs()
    }

    /// The value `step * span` beyond `base` toward `to` in the coordinate, landing exactly
    /// on `to` when that is closer.
    fn advance(&mut self, base: f64) -> f64 {
        let (b, e) = (self.fwd(base), self.fwd(self.to));
        let dist = e - b;
        let h = self.step * self.span();
        self.last_step = Some(self.step);
        if dist.abs() <= h * (1.0 + 1e-12) {
            self.to
        } else {
            self.back(b + h * dist.signum())
        }
    }

    /// The step after a converged one with `iterations` Newton iterations:
    /// `grow * step` if fast, `shrink * step` if slow, else unchanged, within
    /// `[min_step, max_step]`.
    fn adapt(&self, iterations: usize) -> f64 {
        let s = &self.settings;
        let h = if iterations <= s.fast_iterations {
            self.step * s.grow
        } else if iterations > s.slow_iterations {
            self.step * s.shrink
        } else {
            self.step
        };
        h.clamp(s.min_step, s.max_step)
    }
}

impl Schedule for StepControl {
    fn next(&mut self, last: Option<&StepOutcome>) -> Option<f64> {
        if self.attempts >= self.settings.max_steps {
            self.stop = Some(StopReason::MaxSteps {
                attempts: self.attempts,
            });
            return None;
        }
        self.attempts += 1;
        match last {
            None => {
                self.last_step = None;
                Some(self.from)
            }
            Some(o) if o.converged => {
                let first = self.last_ok.is_none();
                self.last_ok = Some(o.value);
                if o.value == self.to {
                    return None;
                }
                if !first {
                    self.step = self.adapt(o.newton_iterations);
                }
                Some(self.advance(o.value))
            }
            Some(_) => {
                let Some(base) = self.last_ok else {
                    // The start value itself failed: nothing to shrink toward.
                    self.stop = Some(StopReason::ValueFailed);
                    return None;
                };
                self.step *= self.settings.shrink;
                if self.step < self.settings.min_step {
                    self.stop = Some(StopReason::StepBelowMinimum {
                        step: self.step * self.span(),
                        min_step: self.settings.min_step * self.span(),
                    });
                    return None;
                }
                Some(self.advance(base))
            }
        }
    }
    fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }
    fn predictor(&self) -> Predictor {
        self.settings.predictor
    }
    fn coordinate(&self, v: f64) -> f64 {
        self.fwd(v)
    }
    fn step(&self) -> Option<f64> {
        self.last_step.map(|h| h * self.span())
    }
    fn is_last(&self, v: f64) -> bool {
        v == self.to
    }
}

/// One converged step.
#[derive(Debug, Clone)]
pub struct ContinuationStep {
    /// Its parameter value.
    pub c: f64,
    /// The solution.
    pub solution: BvpSolution,
}

/// How a continuation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ContinuationStatus {
    /// Every step of the schedule converged.
    Completed,
    /// The step at `c` failed with `status` (and the family's diagnostic, if any), and the
    /// fixed schedule (or the start value) leaves no alternative.
    Failed {
        /// The parameter value of the failed step.
        c: f64,
        /// How its BVP solve ended.
        status: BvpStatus,
        /// The family's explanation of the failure (e.g. a control-law diagnostic with t).
        diagnostic: Option<String>,
    },
    /// The automatic step control gave up for `reason`; the last attempt was at `c` and
    /// ended with `status`.
    GaveUp {
        /// The parameter value of the last attempted step.
        c: f64,
        /// How its BVP solve ended.
        status: BvpStatus,
        /// The family's explanation of the failure, if any.
        diagnostic: Option<String>,
        /// Why the step control stopped.
        reason: StopReason,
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
    /// Attempted steps (converged or not).
    pub attempts: usize,
}

impl Continuation {
    /// The last converged value, if any.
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

/// One attempted step, for an observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The parameter value.
    pub value: f64,
    /// The step that led to it (in the schedule's coordinate; `None` for a start value or a
    /// fixed list).
    pub step: Option<f64>,
    /// Newton iterations of the solve (all meshes).
    pub newton_iterations: usize,
    /// Newton iterations on the first mesh (what the step control judges).
    pub first_mesh_iterations: usize,
    /// Mesh nodes of the result.
    pub nodes: usize,
    /// The BVP status.
    pub status: BvpStatus,
}

impl StepReport {
    /// Whether the step converged.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.status.is_converged()
    }
}

/// Progress of a continuation (the library prints nothing).
pub trait ContinuationObserver {
    /// After each attempted step, with its solution.
    fn on_step(&mut self, _c: f64, _solution: &BvpSolution) {}
    /// After each attempted step, with its report.
    fn on_report(&mut self, _report: &StepReport) {}
    /// Checked before each step: `true` stops the continuation with
    /// [`StopReason::Interrupted`], keeping the steps converged so far.
    fn interrupted(&self) -> bool {
        false
    }
}

/// The secant predictor: with converged `(c0, S0)` and `(c1, S1)` (`S1` the later one) and
/// the coordinate `s`, the guess for `c` on the mesh of `S1` is
/// `y(t_k) = y1_k + theta (y1_k - S0(t_k))`, `p = p1 + theta (p1 - p0)`,
/// `theta = (s(c) - s(c1)) / (s(c1) - s(c0))`, where `S0(t_k)` is `S0`'s cubic interpolant in
/// the region of node `k`. Exact when the solution is affine in `s(c)` on that mesh.
#[must_use]
pub fn secant_guess(
    prev: &ContinuationStep,
    last: &ContinuationStep,
    c: f64,
    coordinate: &dyn Fn(f64) -> f64,
) -> BvpGuess {
    let (s0, s1) = (coordinate(prev.c), coordinate(last.c));
    let theta = (coordinate(c) - s1) / (s1 - s0);
    let (a, b) = (&prev.solution, &last.solution);
    let n = b.n;
    if !theta.is_finite() || a.n != n || a.p.len() != b.p.len() || a.n_regions() != b.n_regions() {
        return BvpGuess::from_solution(b);
    }
    let mut y = b.y.clone();
    let mut old = vec![0.0; n];
    for r in 0..b.n_regions() {
        for k in b.region_start[r]..b.region_start[r + 1] {
            a.eval_in_region(b.mesh[k], r, &mut old, false);
            for i in 0..n {
                y[k * n + i] += theta * (y[k * n + i] - old[i]);
            }
        }
    }
    let p =
        b.p.iter()
            .zip(&a.p)
            .map(|(p1, p0)| p1 + theta * (p1 - p0))
            .collect();
    BvpGuess::new(b.mesh.clone(), y, p)
}

/// The corrector's start for the value `c`: the caller's `guess` for the first step, then
/// the schedule's predictor applied to the converged steps.
fn predict(
    steps: &[ContinuationStep],
    guess: &BvpGuess,
    c: f64,
    schedule: &dyn Schedule,
) -> BvpGuess {
    match steps {
        [] => guess.clone(),
        [.., prev, last] if uses_secant(steps, schedule) => secant_guess(prev, last, c, &|v| schedule.coordinate(v)),
        [.., last] => BvpGuess::from_solution(&last.solution),
    }
}

/// Whether [`predict`] extrapolates by the secant for the next value (else it starts from
/// the caller's guess or the last converged solution).
fn uses_secant(steps: &[ContinuationStep], schedule: &dyn Schedule) -> bool {
    matches!((schedule.predictor(), steps), (Predictor::Secant, [.., prev, last]) if prev.c != last.c)
}

/// Growth of the mesh within one continuation step, at most: a step from a converged
/// neighbour needs a similar mesh, and a corrector that keeps refining is failing. Measured
/// on examples/two_link_tocp_constrained.toml: the failed step at c = 0.21 refined from 380
/// to 92 098 nodes (46 s of the 60 s run) before it ended at `max_nodes`.
pub const STEP_MESH_GROWTH: usize = 16;
/// The nodes a continuation step may always use, whatever its start mesh.
pub const STEP_MESH_FLOOR: usize = 1000;

/// The node limit of a continuation step from a mesh of `nodes` nodes:
/// `max(STEP_MESH_FLOOR, STEP_MESH_GROWTH * nodes)` (and at most the settings' own).
#[must_use]
pub fn step_mesh_cap(nodes: usize) -> usize {
    STEP_MESH_FLOOR.max(STEP_MESH_GROWTH.saturating_mul(nodes))
}

/// `family` with its parameter set to `c`.
fn family_at(family: &mut dyn Family, c: f64) -> &mut dyn Family {
    family.set_c(c);
    family
}

/// One solve of `family` at `c` (already set) from `g`, reported to the observers: the
/// solution, its Newton iterations on the first mesh, and the family's diagnostic.
fn solve_reported<'b, 'c>(
    family: &dyn Family,
    c: f64,
    step: Option<f64>,
    g: &BvpGuess,
    settings: &BvpSettings,
    observer: Option<&mut (dyn ContinuationObserver + 'c)>,
    bvp_observer: Option<&mut (dyn BvpObserver + 'b)>,
) -> Result<(BvpSolution, usize, Option<String>), BvpSetupError> {
    let mut counter = FirstMeshCounter {
        inner: bvp_observer,
        iterations: 0,
        stop: observer.as_deref(),
    };
    let FamilySolution { solution: sol, diagnostic } = family.solve(g, settings, Some(&mut counter))?;
    let first = counter.iterations;
    let report = StepReport {
        value: c,
        step,
        newton_iterations: sol.stats.newton_iterations,
        first_mesh_iterations: first,
        nodes: sol.n_nodes(),
        status: sol.status,
    };
    if let Some(o) = observer {
        o.on_step(c, &sol);
        o.on_report(&report);
    }
    Ok((sol, first, diagnostic))
}

/// Counts the Newton iterations on the first mesh and forwards everything to `inner`.
struct FirstMeshCounter<'a, 'b, 'c> {
    inner: Option<&'a mut (dyn BvpObserver + 'b)>,
    iterations: usize,
    /// The continuation's observer, asked whether to stop.
    stop: Option<&'a (dyn ContinuationObserver + 'c)>,
}

impl BvpObserver for FirstMeshCounter<'_, '_, '_> {
    fn interrupted(&self) -> bool {
        self.stop.is_some_and(ContinuationObserver::interrupted)
            || self.inner.as_deref().is_some_and(BvpObserver::interrupted)
    }
    fn on_newton_iteration(&mut self, info: &crate::bvp::NewtonInfo) {
        if info.mesh_index == 0 {
            self.iterations = self.iterations.max(info.iteration);
        }
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_newton_iteration(info);
        }
    }
    fn on_mesh_refinement(&mut self, info: &crate::bvp::MeshInfo) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_mesh_refinement(info);
        }
    }
    fn on_finish(&mut self, solution: &BvpSolution) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_finish(solution);
        }
    }
}

/// Runs the continuation: for each value the schedule proposes, set it, predict a start
/// (see [`Predictor`]; the first from `guess`), solve (corrector), keep it if converged.
/// After a failed step the schedule is asked again (a fixed schedule stops; the step
/// control proposes a smaller step from the last converged value). At the end the family is
/// left at the last converged value, and the status is `Completed` if the last attempted
/// step converged.
///
/// # Errors
/// A [`BvpSetupError`] (bad guess or settings).
pub fn run(
    family: &mut dyn Family,
    schedule: &mut dyn Schedule,
    guess: &BvpGuess,
    settings: &BvpSettings,
    observer: Option<&mut dyn ContinuationObserver>,
    bvp_observer: Option<&mut dyn BvpObserver>,
) -> Result<Continuation, BvpSetupError> {
    run_on_path(family, schedule, guess, settings, settings, observer, bvp_observer)
}

/// [`run`] that solves the values before the schedule's last ([`Schedule::is_last`]) with
/// `path` and the last with `settings`: the path's solutions only need to be close enough
/// to predict the next one, and a looser tolerance keeps their meshes coarse.
///
/// # Errors
/// A [`BvpSetupError`] (bad guess or settings).
pub fn run_on_path(
    family: &mut dyn Family,
    schedule: &mut dyn Schedule,
    guess: &BvpGuess,
    settings: &BvpSettings,
    path: &BvpSettings,
    mut observer: Option<&mut dyn ContinuationObserver>,
    mut bvp_observer: Option<&mut dyn BvpObserver>,
) -> Result<Continuation, BvpSetupError> {
    let mut steps: Vec<ContinuationStep> = Vec::new();
    let mut last: Option<StepOutcome> = None;
    let mut failure: Option<(f64, BvpStatus, Option<String>)> = None;
    let mut last_status = BvpStatus::Converged;
    let mut attempts = 0;
    let mut interrupted = false;
    let mut on_path = (path.tol, path.bc_tol) != (settings.tol, settings.bc_tol);
    let mut uncapped = false;
    while let Some(c) = schedule.next(last.as_ref()) {
        if observer.as_deref().is_some_and(|o| o.interrupted()) {
            interrupted = true;
            break;
        }
        let secant = uses_secant(&steps, schedule);
        let step_settings = if on_path { path } else { settings };
        let polish = on_path && schedule.is_last(c);
        let step = schedule.step();
        let continued = !steps.is_empty() && !std::mem::take(&mut uncapped);
        let mut attempt = |g: &BvpGuess, settings: &BvpSettings| {
            family.set_c(c);
            let mut capped;
            let mut settings = settings;
            if continued {
                capped = settings.clone();
                capped.max_nodes = capped.max_nodes.min(step_mesh_cap(g.mesh.len()));
                settings = &capped;
            }
            solve_reported(&*family, c, step, g, settings, observer.as_deref_mut(), bvp_observer.as_deref_mut())
        };
        attempts += 1;
        let (mut sol, mut first, mut diagnostic) = attempt(&predict(&steps, guess, c, schedule), step_settings)?;
        if !sol.status.is_converged() && secant {
            // The secant extrapolates badly across a kink of the solution path (an active
            // arc that is born or ends between the last two values, where the path is only
            // Lipschitz): retry the same value from the last converged solution before the
            // schedule shrinks the step. Measured on examples/two_link_tocp_b_constrained.toml
            // near c = 0.9959: the secant guess fails at every step down to the minimum,
            // the last solution converges at steps of 1e-4 and 5e-4.
            let last_sol = &steps[steps.len() - 1].solution;
            attempts += 1;
            (sol, first, diagnostic) = attempt(&BvpGuess::from_solution(last_sol), step_settings)?;
        }
        let stopping = observer.as_deref().is_some_and(|o| o.interrupted());
        if polish && sol.status.is_converged() && !stopping {
            // The last value once more at the full tolerance, from its solution on the path
            // (no mesh cap: the tighter tolerance needs more nodes).
            family.set_c(c);
            (sol, _, diagnostic) = solve_reported(
                &*family,
                c,
                step,
                &BvpGuess::from_solution(&sol),
                settings,
                observer.as_deref_mut(),
                bvp_observer.as_deref_mut(),
            )?;
        }
        if on_path && !sol.status.is_converged() && !stopping {
            // A hard stretch of the path: the rest of the stage at the full tolerance, from
            // the last converged step solved again at it (the path's coarse meshes and
            // rougher predictions fail where the full tolerance's do not: measured on the
            // constrained two-link and brachistochrone problems).
            on_path = false;
            if let Some(last) = steps.last_mut() {
                let (tight, _, _) = solve_reported(
                    &*family_at(family, last.c),
                    last.c,
                    None,
                    &BvpGuess::from_solution(&last.solution),
                    settings,
                    observer.as_deref_mut(),
                    bvp_observer.as_deref_mut(),
                )?;
                if tight.status.is_converged() {
                    last.solution = tight;
                } else {
                    // The next step starts from the path's coarse mesh: no cap for it.
                    uncapped = true;
                }
            }
        }
        let ok = sol.status.is_converged();
        last_status = sol.status;
        last = Some(StepOutcome {
            value: c,
            converged: ok,
            newton_iterations: first,
        });
        if ok {
            steps.push(ContinuationStep { c, solution: sol });
            failure = None;
        } else {
            failure = Some((c, sol.status, diagnostic));
        }
    }
    // A signal during the last solve ends it unconverged, and the schedule may then give
    // up before the loop asks the observer: the run was interrupted all the same.
    if failure.is_some() && observer.as_deref().is_some_and(|o| o.interrupted()) {
        interrupted = true;
    }
    if let Some(s) = steps.last() {
        family.set_c(s.c);
    }
    let reason = if interrupted { Some(StopReason::Interrupted) } else { schedule.stop_reason() };
    let status = match (reason, failure) {
        (None | Some(StopReason::ValueFailed), None) => ContinuationStatus::Completed,
        (None | Some(StopReason::ValueFailed), Some((c, status, diagnostic))) => {
            ContinuationStatus::Failed {
                c,
                status,
                diagnostic,
            }
        }
        (Some(reason), failure) => {
            let (c, status, diagnostic) =
                failure.unwrap_or_else(|| (last.map_or(f64::NAN, |o| o.value), last_status, None));
            ContinuationStatus::GaveUp {
                c,
                status,
                diagnostic,
                reason,
            }
        }
    };
    Ok(Continuation {
        steps,
        status,
        attempts,
    })
}
