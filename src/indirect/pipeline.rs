//! The whole indirect solve of an [`Ocp`]: normal form, chain, BVP, the problem's
//! continuation schedule (stages in `c` or in a named constant), mapping back.

use super::settings::{ScheduleChoice, SolveSettings};
use super::{Indirect, IndirectError, OcpSolution};
use crate::bvp::{BvpGuess, BvpObserver, BvpSettings, BvpSetupError, BvpSolution, BvpStatus};
use crate::homotopy::{
    self, ContinuationObserver, Family, FamilySolution, FixedSchedule, Schedule, Spacing, StepControl, StepReport, StepSettings,
    StopReason,
};
use crate::ocp::SettingsError;
use crate::ocp::{self, ContinuationParameter, Ocp, Stage, StagePath};

/// Nodes of the zero guess (the paper's appendix uses 15).
pub const ZERO_GUESS_NODES: usize = 15;

/// One converged continuation step in the user's variables.
#[derive(Debug, Clone)]
pub struct HomotopyStep {
    /// Index of the stage.
    pub stage: usize,
    /// The continued scalar: `c` or a constant's name.
    pub parameter: String,
    /// Its value at this step.
    pub value: f64,
    /// The solution at that step.
    pub solution: OcpSolution,
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// Every stage reached its end: the final solution solves the real problem.
    Solved,
    /// A stage stopped: the solution is the last converged one, at `value` of `parameter`.
    Stopped {
        /// Index of the stage that stopped.
        stage: usize,
        /// The scalar that stage continues (`c` or a constant's name).
        parameter: String,
        /// The value that failed.
        failed_at: f64,
        /// The last converged value of this stage, if any.
        reached: Option<f64>,
        /// How the BVP solve at `failed_at` ended.
        status: BvpStatus,
        /// The control law's diagnostic, if any.
        diagnostic: Option<String>,
    },
}

/// The result of [`solve_ocp`].
#[derive(Debug, Clone)]
#[must_use]
pub struct OcpRun {
    /// How it ended.
    pub status: RunStatus,
    /// The final solution, or the last converged one when a stage stopped; when no step
    /// converged, the last iterate of the failed solve (a single solve at `c = 1`) or `None`.
    /// Check [`OcpRun::status`], or use [`OcpRun::optimum`].
    pub solution: Option<OcpSolution>,
    /// Every converged step, in order (the grey lines of the paper's figures).
    pub steps: Vec<HomotopyStep>,
    /// The schedule used (`None`: a single solve at c = 1; `Some("default")`: the automatic
    /// `c: 0 -> 1` chosen when the file declares none, see [`solve_ocp`]).
    pub schedule: Option<String>,
    /// Why the continuation stopped early (`None` when solved).
    pub stop: Option<StopReason>,
    /// Attempted continuation steps (converged or not), over all stages.
    pub attempts: usize,
    /// What the solver's automatic regularization did (`None`: the problem's own
    /// continuation ran; see [`super::regularize`]).
    pub regularization: Option<super::regularize::RegularizationReport>,
    /// What the solver's designed continuation built and ran (`None`: the problem's own
    /// continuation or a single solve ran; see [`super::plan::designed_continuation`]).
    pub designed: Option<super::regularize::DesignedReport>,
    /// The solver's exact rewrites of the stated problem ([`crate::ocp::Ocp::prepare_plain`];
    /// empty: solved as stated). The solutions are in the stated problem's variables.
    pub rewrites: Vec<crate::ocp::PlainRewrite>,
    /// What the solver ran once more, one sentence each (empty: nothing): after its
    /// certificate refuted a first result, or after a stage in `c` stopped at the path
    /// tolerance.
    pub retried: Vec<String>,
    /// How the run used its guess ([`super::warm::solve_ocp_from`]; `None`: no guess).
    pub warm_start: Option<super::warm::WarmStartReport>,
}

impl OcpRun {
    /// The solution of the real problem: `Some` only when every stage reached its end
    /// ([`RunStatus::Solved`]) and its certificate holds ([`super::certificate`]), so a
    /// stopped run's last converged step, a failed solve's iterate or a refuted extremal is
    /// never taken for the optimum.
    #[must_use]
    pub fn optimum(&self) -> Option<&OcpSolution> {
        self.solution
            .as_ref()
            .filter(|s| self.status == RunStatus::Solved && s.certificate.as_ref().is_none_or(|c| c.failure.is_none()))
    }
}

/// Errors of [`solve_ocp`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveOcpError {
    /// The problem cannot be transformed.
    #[error(transparent)]
    Setup(#[from] IndirectError),
    /// The BVP solver refused its inputs.
    #[error(transparent)]
    Bvp(#[from] BvpSetupError),
    /// No schedule of that name.
    #[error("the problem has no homotopy schedule named `{0}`")]
    UnknownSchedule(String),
    /// A stage on a constant that cannot act.
    #[error(transparent)]
    InertStage(#[from] InertStage),
    /// The settings are invalid ([`SolveSettings::validate`]).
    #[error("invalid solver settings: {0}")]
    Settings(#[from] SettingsError),
    /// The initial guess does not fit the problem ([`super::warm::solve_ocp_from`]).
    #[error(transparent)]
    Guess(#[from] super::warm::GuessError),
}

/// A continuation stage on a constant that appears nowhere in the transformed problem (see
/// [`Indirect::uses_constant`]): it would solve the same problem at every step.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "stage {} of schedule `{schedule}` moves the constant `{constant}`, which appears nowhere \
     in the transformed problem (dynamics, costs, constraints, bounds, boundary conditions): \
     the stage would change nothing",
    stage + 1
)]
pub struct InertStage {
    /// The schedule's name.
    pub schedule: String,
    /// The stage's index (from 0; the message counts from 1).
    pub stage: usize,
    /// The constant.
    pub constant: String,
}

/// Refuses a schedule with a stage on a constant that `ind` does not use.
///
/// # Errors
/// The first such stage.
pub(crate) fn check_stages(ind: &Indirect, sched: Option<&ocp::Schedule>) -> Result<(), InertStage> {
    let Some(sched) = sched else { return Ok(()) };
    for (stage, st) in sched.stages.iter().enumerate() {
        if let ContinuationParameter::Constant(name) = &st.parameter {
            if !ind.uses_constant(name) {
                return Err(InertStage {
                    schedule: sched.name.clone(),
                    stage,
                    constant: name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// Continuation in a named constant (e.g. the FDA `dt`): a [`Family`] whose parameter is
/// the constant `name` of the problem (the homotopy `c` stays as it is).
pub struct ConstantFamily<'a> {
    ind: &'a mut Indirect,
    name: String,
}

impl<'a> ConstantFamily<'a> {
    /// The family of `ind` in its constant `name`.
    #[must_use]
    pub fn new(ind: &'a mut Indirect, name: &str) -> Self {
        ConstantFamily {
            ind,
            name: name.to_owned(),
        }
    }
}

impl Family for ConstantFamily<'_> {
    fn set_c(&mut self, v: f64) {
        self.ind.set_constant(&self.name, v);
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError> {
        Family::solve(&*self.ind, guess, settings, observer)
    }
}

/// Progress of [`solve_ocp`] (the library prints nothing).
pub trait SolveObserver {
    /// At the start of stage `stage`, which moves `parameter` from `from` to `to`.
    fn on_stage(&mut self, _stage: usize, _parameter: &str, _from: f64, _to: f64) {}
    /// After each attempted continuation step.
    fn on_step(&mut self, _stage: usize, _parameter: &str, _value: f64, _bvp: &BvpSolution) {}
    /// After each attempted continuation step: value, step size, Newton iterations, nodes,
    /// status.
    fn on_report(&mut self, _stage: usize, _parameter: &str, _report: &StepReport) {}
    /// Checked before each continuation step: `true` stops the run, which ends `Stopped`
    /// with [`OcpRun::stop`] = [`StopReason::Interrupted`] and keeps its last converged
    /// solution (the CLI sets it on SIGINT / SIGTERM).
    fn interrupted(&self) -> bool {
        false
    }
}

struct StageObserver<'a, 'b> {
    inner: Option<&'a mut (dyn SolveObserver + 'b)>,
    stage: usize,
    parameter: String,
}

impl ContinuationObserver for StageObserver<'_, '_> {
    fn on_step(&mut self, c: f64, solution: &BvpSolution) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_step(self.stage, &self.parameter, c, solution);
        }
    }
    fn on_report(&mut self, report: &StepReport) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_report(self.stage, &self.parameter, report);
        }
    }
    fn interrupted(&self) -> bool {
        self.inner.as_deref().is_some_and(SolveObserver::interrupted)
    }
}

/// The schedule used when the file declares none but has homotopy parts (an auxiliary
/// problem or a multiplier scale): automatic steps in `c` from 0 to 1.
#[must_use]
pub fn default_schedule() -> ocp::Schedule {
    ocp::Schedule {
        name: "default".into(),
        stages: vec![Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Automatic {
                from: 0.0,
                to: 1.0,
                spacing: Spacing::Linear,
            },
        }],
    }
}

/// Solves `ocp` by the indirect method with `settings` (validated first). A problem that
/// declares no homotopy part and whose `H` is not strictly convex in `u`, solved with
/// [`ScheduleChoice::ProblemDefault`], gets the solver's own continuation instead
/// ([`super::regularize`]: a control regularization continued to a small weight, reported in
/// [`OcpRun::regularization`]). Otherwise: the schedule
/// `schedule` (see [`ScheduleChoice`]; the problem's default with none declared:
/// [`default_schedule`] when the problem has homotopy parts, else one solve at `c = 1`), each
/// stage continued from the previous one's last solution, the first from the zero guess on
/// [`ZERO_GUESS_NODES`] nodes. Before the first stage every continued scalar holds its first
/// stage's start value; `c` is 1 when no stage moves it. `Values` stages run exactly those
/// values ([`FixedSchedule`], warm starts as in the paper); `Automatic` stages use
/// [`StepControl`] tuned by `settings.steps`. [`crate::Solver`] is the same call as a builder.
///
/// # Errors
/// [`SolveOcpError`] when the settings, the problem or the inputs can never run.
pub fn solve_ocp(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    mut observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    settings.validate()?;
    let _stale = crate::expr::take_range_error();
    let mut run = solve_ocp_once(ocp, settings, schedule, observer.as_mut().map(|o| &mut **o as &mut dyn SolveObserver))?;
    if stopped_on_path(&run, settings) {
        let mut full = settings.clone();
        full.steps.path_tol = StepSettings::every_step_at_tol(&settings.bvp);
        let mut again = solve_ocp_once(ocp, &full, schedule, observer.as_mut().map(|o| &mut **o as &mut dyn SolveObserver))?;
        let first = match &run.status {
            RunStatus::Stopped { stage, parameter, failed_at, .. } => format!("stage {stage} in `{parameter}` at {failed_at}"),
            RunStatus::Solved => String::new(),
        };
        let tol = settings.bvp.tol;
        if again.status == RunStatus::Solved {
            again.retried.push(format!(
                "the continuation with its steps at the path tolerance {:e} stopped ({first}); solved again with every step at tol {tol:e}",
                settings.steps.path_tol
            ));
            again.attempts += run.attempts;
            run = again;
        } else {
            // Both stopped: the first run's last solution, with the second one's outcome.
            run.retried.push(format!(
                "solved again with every step at tol {tol:e} after stopping on the path ({first}): {}",
                if again.stop == Some(StopReason::Interrupted) { "interrupted".to_owned() } else { "stopped too".to_owned() }
            ));
            if again.stop == Some(StopReason::Interrupted) {
                run.stop = again.stop;
            }
            run.attempts += again.attempts;
        }
    }
    note_table_range(&mut run);
    // A free tf that ended on a bound the cost points away from (eq 29 makes either bound
    // a solution): once more from a guess inside the bounds.
    let refuted = run
        .solution
        .as_ref()
        .and_then(|s| s.certificate.as_ref())
        .is_some_and(|c| matches!(c.failure, Some(super::certificate::CertificateFailure::FinalTimeBound { .. })));
    if let (true, Some(inner)) = (refuted, ocp.with_final_time_guess_inside()) {
        let mut again = solve_ocp_once(&inner, settings, schedule, observer)?;
        if again.optimum().is_some() {
            let (from, to) = (ocp.horizon.tf.value_or_guess(), inner.horizon.tf.value_or_guess());
            let ended = run.solution.as_ref().map_or(f64::NAN, |s| s.final_time);
            again.retried.push(format!(
                "from the tf guess {from}, tf ended on its bound {ended}, which the certificate refuted; solved again from the guess {to}"
            ));
            return Ok(again);
        }
    }
    Ok(run)
}

/// Whether `run` stopped in a stage in `c` that ran at the path tolerance
/// ([`crate::homotopy::StepSettings::path_tol`] looser than `tol` or `bc_tol`), not on a
/// signal: [`solve_ocp`] then solves once more with every step at `tol`. Not a single solve
/// (no schedule), a constant's stage, or a rewritten problem (whose inner [`solve_ocp`]
/// has retried already).
fn stopped_on_path(run: &OcpRun, settings: &SolveSettings) -> bool {
    let on_path = settings.steps.loosens(&settings.bvp);
    let in_c = matches!(&run.status, RunStatus::Stopped { parameter, .. } if parameter == "c");
    on_path && in_c && run.schedule.is_some() && run.rewrites.is_empty() && run.stop != Some(StopReason::Interrupted)
}

/// A stopped run's diagnostic names a table evaluated outside its data range, if one was
/// (the evaluation gives NaN there and records it: `expr::take_range_error`). The record
/// is global to the process: a run clears it when it starts.
pub(crate) fn note_table_range(run: &mut OcpRun) {
    let Some(e) = crate::expr::take_range_error() else { return };
    if let RunStatus::Stopped { diagnostic, .. } = &mut run.status {
        *diagnostic = Some(match diagnostic.take() {
            Some(d) => format!("{d}; {e}"),
            None => e.to_string(),
        });
    }
}

/// [`solve_ocp`] without the retry of a refuted final-time bound.
fn solve_ocp_once(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    if let Some(p) = super::rewrites::prepare(ocp, schedule) {
        return super::rewrites::solve_prepared(ocp, &p, settings, schedule, observer);
    }
    if *schedule == ScheduleChoice::ProblemDefault
        && super::plan::designed_continuation(ocp).is_some_and(|p| p.is_active())
    {
        return super::regularize::solve_designed(ocp, settings, observer);
    }
    let mut ind = Indirect::from_ocp(ocp, settings)?;
    let fallback = default_schedule();
    let has_homotopy = !ocp.homotopy.aux.is_empty() || ocp.homotopy.multiplier_scale.is_some();
    // The stages of the solver's rewrites (`Ocp::prepare_plain`) when nothing else runs.
    let rewrite_stages = ocp::Schedule {
        name: "rewrites".into(),
        stages: ocp.homotopy.solver_stages.clone(),
    };
    let sched = match schedule {
        ScheduleChoice::SingleSolve => None,
        choice => find_schedule(ocp, choice)
            .map_err(SolveOcpError::UnknownSchedule)?
            .or(has_homotopy.then_some(&fallback))
            .or((!rewrite_stages.stages.is_empty()).then_some(&rewrite_stages)),
    };
    check_stages(&ind, sched)?;
    // Owned by a forwarder so that the drift start below can have it after this run.
    let mut forward = super::regularize::Shifted { inner: observer, offset: 0 };
    let mut steps = Vec::new();
    let out = run_stages(
        &mut ind,
        sched,
        None,
        Some(&mut forward),
        &mut |ind, stage, parameter, value, solution| {
            steps.push(HomotopyStep {
                stage,
                parameter: parameter.to_owned(),
                value,
                solution: ind.solution(solution),
            });
        },
    )?;
    // A plain problem that the single solve from the straight line did not solve: once
    // more from the drift path, continuing the final values (`regularize::solve_from_drift`).
    if let RunStatus::Stopped { status, .. } = &out.status {
        if sched.is_none() && *schedule == ScheduleChoice::ProblemDefault && !ocp.homotopy.is_declared() {
            let first = super::regularize::FirstSolveAttempt {
                start: "line guess".into(),
                failed: Some(*status),
            };
            if let Some(run) = super::regularize::solve_from_drift(ocp, settings, forward.inner, first)? {
                if run.status == RunStatus::Solved {
                    return Ok(run);
                }
            }
        }
    }
    let solved = out.status == RunStatus::Solved;
    Ok(OcpRun {
        solution: out.last.as_ref().map(|s| ind.certified_solution(s, solved)),
        status: out.status,
        steps,
        schedule: sched.map(|s| s.name.clone()),
        stop: out.stop,
        attempts: out.attempts,
        regularization: None,
        designed: None,
        rewrites: Vec::new(),
        retried: Vec::new(),
        warm_start: None,
    })
}

/// The declared schedule that `choice` names: the problem's default one (which may be
/// none), the named one, or none for a single solve. `Err` holds a name the problem does not
/// declare.
pub(crate) fn find_schedule<'a>(
    ocp: &'a Ocp,
    choice: &ScheduleChoice,
) -> Result<Option<&'a ocp::Schedule>, String> {
    match choice {
        ScheduleChoice::Named(name) => ocp
            .homotopy
            .schedule(name)
            .map(Some)
            .ok_or_else(|| name.to_owned()),
        ScheduleChoice::ProblemDefault => Ok(ocp.homotopy.default_schedule()),
        ScheduleChoice::SingleSolve => Ok(None),
    }
}

/// How [`run_stages`] ended.
#[derive(Debug, Clone)]
#[must_use]
pub(crate) struct StagesOutcome {
    /// Solved, or the stage that stopped.
    pub status: RunStatus,
    /// The last converged BVP solution (with no schedule: the single solve's solution,
    /// converged or not; `None` if no step converged).
    pub last: Option<BvpSolution>,
    /// Attempted continuation steps (converged or not), over all stages; 1 with no schedule.
    pub attempts: usize,
    /// Why the continuation stopped early (`None` when solved).
    pub stop: Option<StopReason>,
}

/// Runs the stages of `sched` on `ind` (`None`: one solve at `c = 1`): the first stage from
/// `start` (`None`: the zero guess on [`ZERO_GUESS_NODES`] nodes), each next one from the previous one's last
/// solution. Before the first stage every continued scalar holds its first stage's start
/// value; `c` is 1 when no stage moves it. `Values` stages run exactly those values
/// ([`FixedSchedule`]); `Automatic` stages use [`StepControl`] tuned by `ind.settings.steps`.
/// `on_step(ind, stage, parameter, value, solution)` sees every converged step with the
/// scalar set to `value`; afterwards `ind` holds the last converged value of each stage.
///
/// # Errors
/// [`BvpSetupError`] when the BVP solver refuses its inputs.
pub(crate) fn run_stages(
    ind: &mut Indirect,
    sched: Option<&ocp::Schedule>,
    start: Option<&BvpGuess>,
    mut observer: Option<&mut dyn SolveObserver>,
    on_step: &mut dyn FnMut(&Indirect, usize, &str, f64, &BvpSolution),
) -> Result<StagesOutcome, BvpSetupError> {
    let bvp_settings = ind.settings.bvp.clone();
    let step_settings = ind.settings.steps;
    let path_settings = step_settings.path_settings(&bvp_settings);
    let guess0 = start.cloned().unwrap_or_else(|| ind.zero_guess(ZERO_GUESS_NODES));
    let Some(sched) = sched else {
        ind.set_c(1.0);
        if let Some(o) = observer.as_deref_mut() {
            o.on_stage(0, "c", 1.0, 1.0);
        }
        let run = ind
            .solve(&guess0, None)
            .map_err(|super::SolveError::Bvp(e)| e)?;
        if let Some(o) = observer.as_deref_mut() {
            o.on_step(0, "c", 1.0, &run.bvp);
        }
        let ok = run.bvp.status.is_converged();
        let status = if ok {
            // The one solve is the run's one step (at c = 1), as a schedule's last would be.
            on_step(ind, 0, "c", 1.0, &run.bvp);
            RunStatus::Solved
        } else {
            RunStatus::Stopped {
                stage: 0,
                parameter: "c".into(),
                failed_at: 1.0,
                reached: None,
                status: run.bvp.status,
                diagnostic: run.diagnostic.map(|d| d.to_string()),
            }
        };
        return Ok(StagesOutcome {
            status,
            last: Some(run.bvp),
            attempts: 1,
            stop: (!ok).then_some(StopReason::ValueFailed),
        });
    };
    // Start values.
    ind.set_c(
        sched
            .start_value(&ContinuationParameter::Homotopy)
            .unwrap_or(1.0),
    );
    for st in &sched.stages {
        if let ContinuationParameter::Constant(name) = &st.parameter {
            if let Some(v) = sched.start_value(&st.parameter) {
                ind.set_constant(name, v);
            }
        }
    }
    let mut attempts = 0;
    let mut last: Option<BvpSolution> = None;
    for (k, st) in sched.stages.iter().enumerate() {
        let mut schedule: Box<dyn Schedule> = match &st.path {
            StagePath::Values(v) => Box::new(FixedSchedule::new(v)),
            StagePath::Automatic { from, to, spacing } => Box::new(StepControl::with_settings(
                *from,
                *to,
                *spacing,
                step_settings,
            )),
        };
        if let Some(o) = observer.as_deref_mut() {
            o.on_stage(k, st.parameter.name(), st.path.start(), st.path.end());
        }
        let guess = last
            .as_ref()
            .map_or_else(|| guess0.clone(), BvpGuess::from_solution);
        let pname = st.parameter.name().to_owned();
        let mut so = StageObserver {
            inner: observer.as_deref_mut(),
            stage: k,
            parameter: pname.clone(),
        };
        let cont = match &st.parameter {
            // The homotopy from the auxiliary problem: the steps before the last only
            // predict the next one, at the path tolerance.
            ContinuationParameter::Homotopy => homotopy::run_on_path(
                ind,
                schedule.as_mut(),
                &guess,
                &bvp_settings,
                &path_settings,
                Some(&mut so),
                None,
            )?,
            // A constant's stage drives a stiff limit (dt, a weight or a softness to 0),
            // where coarse meshes lose the layers and Newton from them thrashes (measured:
            // 189 iterations for the last dt step of van_der_pol at the path tolerance):
            // every step at the full tolerance.
            ContinuationParameter::Constant(name) => homotopy::run(
                &mut ConstantFamily::new(ind, name),
                schedule.as_mut(),
                &guess,
                &bvp_settings,
                Some(&mut so),
                None,
            )?,
        };
        // Every converged step, with the scalar at its value.
        for s in &cont.steps {
            set_scalar(ind, &st.parameter, s.c);
            on_step(ind, k, &pname, s.c, &s.solution);
        }
        if let Some(s) = cont.steps.last() {
            set_scalar(ind, &st.parameter, s.c);
            last = Some(s.solution.clone());
        }
        attempts += cont.attempts;
        let failed = match cont.status {
            homotopy::ContinuationStatus::Completed => None,
            homotopy::ContinuationStatus::Failed {
                c,
                status,
                diagnostic,
            } => Some((c, status, diagnostic, StopReason::ValueFailed)),
            homotopy::ContinuationStatus::GaveUp {
                c,
                status,
                diagnostic,
                reason,
            } => Some((c, status, diagnostic, reason)),
        };
        if let Some((c, status, diagnostic, reason)) = failed {
            return Ok(StagesOutcome {
                status: RunStatus::Stopped {
                    stage: k,
                    parameter: pname,
                    failed_at: c,
                    reached: cont.steps.last().map(|s| s.c),
                    status,
                    diagnostic,
                },
                last,
                attempts,
                stop: Some(reason),
            });
        }
    }
    Ok(StagesOutcome {
        status: RunStatus::Solved,
        last,
        attempts,
        stop: None,
    })
}

fn set_scalar(ind: &mut Indirect, p: &ContinuationParameter, v: f64) {
    match p {
        ContinuationParameter::Homotopy => ind.set_c(v),
        ContinuationParameter::Constant(name) => {
            ind.set_constant(name, v);
        }
    }
}
