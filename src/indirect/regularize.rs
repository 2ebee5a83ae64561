//! The solver's own continuation for a problem stated without `[homotopy]` (DESIGN 7.1),
//! planned by [`super::plan::designed_continuation`] and run here in phases on one run
//! state (`solve_designed`, called by [`super::solve_ocp`]):
//! 1. **first solve**, from the straight-line guess, with the continued state constraints
//!    left out; where `H` is not strictly convex in `u`, with the control regularization
//!    `eps * sum_i ((u_i - m_i)/r_i)^2` (paper eq 56, [`Ocp::with_control_regularization`])
//!    at [`EPS_START`]; a free `tf` (regularized or not) first pinned at its guess by the
//!    paper's `(1 - c)(tf - tf_guess)^2` embedding and continued in `c` to 1
//!    ([`Ocp::with_final_time_anchor`]: from the zero guess every `dF/dT` vanishes);
//! 2. **state constraints** (FDA for order 1, Taylor of the constraint's order above): `max g`
//!    measured along that solution, the model rebuilt with `g - s M <= 0` (`M` above that
//!    maximum, [`super::constraint_phase`]) at the coarse look-ahead `dt_start`, `s` from 1 to
//!    0, then `dt` from `dt_start` to the stated value in log steps;
//! 3. **regularization decades**: `eps` decade by decade (automatic log steps) until the
//!    problem's own cost moves less than [`SETTLE_RELATIVE`] over a decade, or to
//!    [`EPS_FLOOR`].

use super::constraint_phase::{self, PhaseNames};
use super::pipeline::{run_stages, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError};
use super::plan::{designed_continuation, ContinuationPlan};
use super::settings::SolveSettings;
use super::Indirect;
use crate::bvp::{BvpGuess, BvpSolution};
use crate::homotopy::{Spacing, StepReport, StopReason};
use crate::ocp::{self, ContinuationParameter, ControlCurvature, Ocp, Stage, StagePath};

/// The first weight: large enough that `H` is dominated by the regularization at the zero
/// guess (costates 0), so the first solve is a minimum-effort problem (DESIGN 7.1: a `c`
/// stage at eps = 0.1, measured by hand on bang-singular-bang problems).
pub const EPS_START: f64 = 0.1;
/// The first weights tried, in order, for a regularized problem solved from a user's guess
/// (of the unregularized problem, e.g. the direct start); the decades below the one that
/// converges run as usual. 1e-3 converged on most of the zoo's regularized problems from
/// the direct start, 1e-2 on the free-time ones where 1e-3 was singular (bench/README.md,
/// "Warm starts").
pub const EPS_GUESS: [f64; 2] = [1e-3, 1e-2];
/// The smallest weight tried: below about 1e-7 the meshes and times grow fast at the
/// near-discontinuous controls (DESIGN 7.1), and 1e-6 leaves a bias of about 1e-6 relative
/// or less in the true objective on bang-bang problems.
pub const EPS_FLOOR: f64 = 1e-6;
/// Ratio between the ends of one `eps` stage (one decade, log spacing inside).
pub const DECADE: f64 = 10.0;
/// The continuation of `eps` stops once the problem's own cost changed by less than this,
/// relative to `max(1, |J|)`, over the last decade: the linear extrapolation then puts the
/// bias under a tenth of it (the target is 1e-5 relative).
pub const SETTLE_RELATIVE: f64 = 1e-7;
/// The schedule's name as reported by [`OcpRun::schedule`].
pub const SCHEDULE_NAME: &str = "designed continuation";

/// How the continuation in `eps` ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegularizationEnd {
    /// The cost moved less than [`SETTLE_RELATIVE`] over the last decade.
    Settled,
    /// `eps` reached [`EPS_FLOOR`].
    Floor,
    /// A step failed at the minimum step size (e.g. on a singular arc) or the first solves
    /// failed: the run's status says where; the values are those of the last converged eps.
    Stalled,
}

/// What the automatic regularization did, for the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct RegularizationReport {
    /// The name of the weight constant (e.g. `eps_reg`).
    pub weight: String,
    /// The term added to the running cost, `eps * sum_i ((u_i - m_i)/r_i)^2`.
    pub term: crate::expr::Expr,
    /// The first weight ([`EPS_START`]).
    pub start: f64,
    /// The last weight at which a solve converged (`None`: none converged).
    pub final_weight: Option<f64>,
    /// Whether a free `tf` was pinned at its guess at `c = 0` (`(1 - c)(tf - tf_guess)^2`).
    pub final_time_anchor: bool,
    /// How the `eps` continuation ended.
    pub end: RegularizationEnd,
    /// The regularized objective `J + int eps sum ((u - m)/r)^2 dt` at the final weight.
    pub regularized_cost: Option<f64>,
    /// The bias `J(eps) - J(0)` of the reported cost, extrapolated linearly from the last two
    /// converged weights: `(J(e1) - J(e2)) e2 / (e1 - e2)` with `e1 > e2 = final_weight`.
    pub bias_estimate: Option<f64>,
    /// The stages actually run (a `c` stage when anchored, then one per decade of `eps`).
    pub schedule: ocp::Schedule,
}

/// Whether `solve` designs the regularization for `ocp`: nothing of `[homotopy]` declared,
/// no regularization yet, and `H_uu` singular or varying ([`Ocp::control_curvature`]; a
/// constant indefinite `H_uu`, a concave cost, is left to the control law's diagnosis).
#[must_use]
pub fn needs_regularization(ocp: &Ocp) -> bool {
    !ocp.homotopy.is_declared()
        && ocp.homotopy.regularization.is_none()
        && matches!(ocp.control_curvature(), ControlCurvature::Singular | ControlCurvature::Varying)
}

/// Passes the observer's calls on with the stage index shifted by `offset` (each decade is
/// a separate [`run_stages`] call).
pub(super) struct Shifted<'a, 'b> {
    pub(super) inner: Option<&'a mut (dyn SolveObserver + 'b)>,
    pub(super) offset: usize,
}

impl SolveObserver for Shifted<'_, '_> {
    fn on_stage(&mut self, stage: usize, parameter: &str, from: f64, to: f64) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_stage(stage + self.offset, parameter, from, to);
        }
    }
    fn on_step(&mut self, stage: usize, parameter: &str, value: f64, bvp: &BvpSolution) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_step(stage + self.offset, parameter, value, bvp);
        }
    }
    fn on_report(&mut self, stage: usize, parameter: &str, report: &StepReport) {
        if let Some(o) = self.inner.as_deref_mut() {
            o.on_report(stage + self.offset, parameter, report);
        }
    }
    fn interrupted(&self) -> bool {
        self.inner.as_deref().is_some_and(SolveObserver::interrupted)
    }
}


/// What the state-constraint phase did for one constraint, for the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintContinuationReport {
    /// The constraint's name.
    pub name: String,
    /// Its order ([`Ocp::constraint_order`]).
    pub order: usize,
    /// The method solved with (FDA or Taylor, the look-ahead step at its stated value).
    pub method: ocp::StateConstraintMethod,
    /// Whether the solver chose the method (the file gave none).
    pub chosen: bool,
    /// `max g` along the first solve, without the constraint (`None`: no first solve, or
    /// `g` did not evaluate).
    pub max_unconstrained: Option<f64>,
    /// The relaxation `M` of `g - s M <= 0` at `s = 1`.
    pub relaxation: f64,
    /// The look-ahead step of the relaxation stage.
    pub dt_start: f64,
    /// The stated look-ahead step (the end of the `dt` stage).
    pub dt: f64,
    /// The last `dt` at which a solve converged (`None`: the phase did not reach its `dt`
    /// stage).
    pub dt_reached: Option<f64>,
}

/// What the designed continuation built and ran, for the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignedReport {
    /// The plan ([`designed_continuation`]).
    pub plan: ContinuationPlan,
    /// The stages run, in order.
    pub schedule: ocp::Schedule,
    /// The continued state constraints.
    pub constraints: Vec<ConstraintContinuationReport>,
    /// The starts of the first solve that were tried, in order.
    pub first_solve: Vec<FirstSolveAttempt>,
    /// The soft-row recovery, when a stage failed with hard rows.
    pub soft_rows: Option<SoftRowsReport>,
}

/// One start of the designed continuation's first solve and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstSolveAttempt {
    /// The start: `line guess` or `simulated path`, with the first weight where regularized.
    pub start: String,
    /// `None`: the first phase converged from it; else the BVP status that stopped it.
    pub failed: Option<crate::bvp::BvpStatus>,
}

/// The larger first weights tried when nothing converges at [`EPS_START`]: a cost linear in
/// a bounded control (fuel `int u dt` with `0 <= u`) puts the regularized minimizer on a
/// bound at the zero guess, where `u` does not move with the costates and the Newton matrix
/// is singular; the minimizer of `eps ((u - m)/r)^2 + g u` is inside the box for
/// `eps >= |g| r / 2`.
pub const EPS_RECOVERY: [f64; 2] = [1.0, 10.0];

/// The run state of the designed continuation: the compiled model, the last converged
/// solution, every converged step and the log of the stages run.
struct Run<'a, 'b> {
    ind: Indirect,
    settings: SolveSettings,
    last: Option<BvpSolution>,
    steps: Vec<HomotopyStep>,
    attempts: usize,
    observer: Shifted<'a, 'b>,
    log: Vec<Stage>,
}

/// How a batch of stages ended when it did not complete.
struct Stopped {
    status: RunStatus,
    stop: Option<StopReason>,
}

impl Stopped {
    /// The BVP status of the solve that stopped the stage.
    fn bvp_status(&self) -> Option<crate::bvp::BvpStatus> {
        match &self.status {
            RunStatus::Stopped { status, .. } => Some(*status),
            RunStatus::Solved => None,
        }
    }
}

impl Run<'_, '_> {
    /// Runs `stages` from the last converged solution (or `start`); `Err(Stopped)` when a
    /// stage stopped.
    fn run(&mut self, stages: Vec<Stage>, start: Option<BvpGuess>) -> Result<Result<(), Stopped>, SolveOcpError> {
        let batch = ocp::Schedule {
            name: SCHEDULE_NAME.into(),
            stages,
        };
        self.log.extend(batch.stages.iter().cloned());
        let start = start.or_else(|| self.last.as_ref().map(BvpGuess::from_solution));
        let offset = self.observer.offset;
        let steps = &mut self.steps;
        let out = run_stages(
            &mut self.ind,
            Some(&batch),
            start.as_ref(),
            Some(&mut self.observer),
            &mut |ind, stage, parameter, value, solution| {
                steps.push(HomotopyStep {
                    stage: stage + offset,
                    parameter: parameter.to_owned(),
                    value,
                    solution: ind.solution(solution),
                });
            },
        )?;
        self.attempts += out.attempts;
        self.observer.offset += batch.stages.len();
        if out.last.is_some() {
            self.last.clone_from(&out.last);
        }
        Ok(if out.status == RunStatus::Solved {
            Ok(())
        } else {
            Err(Stopped {
                status: out.status,
                stop: out.stop,
            })
        })
    }

    /// Replaces the compiled model by `model` (same BVP dimension: the last solution stays
    /// the guess), with the weight `weight` (if any) at `eps`.
    fn rebuild(&mut self, model: &Ocp, weight: Option<(&str, f64)>) -> Result<(), SolveOcpError> {
        self.ind = Indirect::from_ocp(model, &self.settings)?;
        if let Some((w, eps)) = weight {
            self.ind.set_constant(w, eps);
        }
        Ok(())
    }

    /// The cost of the last converged step.
    fn last_cost(&self) -> Option<f64> {
        self.steps.last().map(|s| s.solution.cost)
    }
}

fn constant_stage(name: &str, from: f64, to: f64, spacing: Spacing) -> Stage {
    Stage {
        parameter: ContinuationParameter::Constant(name.to_owned()),
        path: StagePath::Automatic { from, to, spacing },
    }
}

/// The first iterate of a first solve of the designed continuation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Start {
    /// The straight line ([`Indirect::line_guess`]).
    Line,
    /// The simulated path ([`Indirect::simulated_guess`]).
    Simulated,
    /// The user's guess ([`Indirect::guess_from`]).
    Given,
}

/// Solves `ocp` (no `[homotopy]`, and [`ContinuationPlan::is_active`]) with the designed
/// continuation of the module doc.
///
/// # Errors
/// As [`super::solve_ocp`].
pub(crate) fn solve_designed(
    ocp: &Ocp,
    settings: &SolveSettings,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    solve_designed_from(ocp, settings, None, observer)
}

/// [`solve_designed`] whose first solve may also start from `guess`: after the line and
/// the simulated path, before the line at larger first weights.
pub(crate) fn solve_designed_from(
    ocp: &Ocp,
    settings: &SolveSettings,
    guess: Option<&super::warm::OcpGuess>,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    let plan = designed_continuation(ocp).unwrap_or_default();
    // The model of every phase: regularized and anchored where planned.
    let base = {
        let reg = if plan.regularization.is_some() { ocp.with_control_regularization(EPS_START) } else { ocp.clone() };
        let anchored = if plan.final_time_anchor { reg.with_final_time_anchor() } else { None };
        anchored.unwrap_or(reg)
    };
    let (weight, term) = base
        .homotopy
        .regularization
        .as_ref()
        .map(|r| (r.weight.clone(), r.term.clone()))
        .unwrap_or_else(|| (String::new(), crate::expr::Expr::zero()));
    let regularized = plan.regularization.is_some();
    let final_time_anchor = base.homotopy.aux.terminal_cost.is_some() && plan.final_time_anchor;
    let first_model = constraint_phase::without_continued(&base, &plan);
    let ind = Indirect::from_ocp(&first_model, settings)?;
    let start = ind.line_guess(super::pipeline::ZERO_GUESS_NODES);
    let mut run = Run {
        ind,
        settings: settings.clone(),
        last: None,
        steps: Vec::new(),
        attempts: 0,
        observer: Shifted {
            inner: observer,
            offset: 0,
        },
        log: Vec::new(),
    };
    let mut constraint_reports: Vec<ConstraintContinuationReport> = Vec::new();
    // (eps, cost) of the regularized solutions that count for the settle test and the bias.
    let mut eps_costs: Vec<(f64, f64)> = Vec::new();
    let mut first_solve: Vec<FirstSolveAttempt> = Vec::new();
    let mut eps_start = EPS_START;
    let mut phase: Option<PhaseState> = None;
    let outcome = (|| -> Result<Result<RegularizationEnd, Stopped>, SolveOcpError> {
        // With a guess: the real problem (constraints as stated) at a small first weight,
        // from it; on success the first solve and the constraint phase are done.
        let mut at_target = false;
        if let Some(g) = guess.filter(|_| regularized) {
            // One compiled model and one first iterate for every weight tried (each stage
            // sets its weight).
            run.rebuild(&base, None)?;
            run.ind.set_c(1.0);
            if let Ok(start) = run.ind.guess_from(g) {
                for eps in EPS_GUESS {
                    let stage = Stage {
                        parameter: ContinuationParameter::Constant(weight.clone()),
                        path: StagePath::Values(vec![eps]),
                    };
                    let out = run.run(vec![stage], Some(start.clone()))?;
                    let start = format!("{} (the real problem{})", g.source, at_eps(true, eps));
                    first_solve.push(FirstSolveAttempt { start, failed: out.as_ref().err().and_then(Stopped::bvp_status) });
                    if out.is_ok() {
                        at_target = true;
                        eps_start = eps;
                        break;
                    }
                }
            }
            if !at_target {
                run.rebuild(&first_model, None)?;
                run.last = None;
            }
        }
        if !at_target {
            // Phase 1: the first solve.
            let mut first = vec![if regularized {
                Stage {
                    parameter: ContinuationParameter::Constant(weight.clone()),
                    path: StagePath::Values(vec![EPS_START]),
                }
            } else {
                // At c = 0 when anchored (c then runs to 1 below), else the problem itself.
                Stage {
                    parameter: ContinuationParameter::Homotopy,
                    path: StagePath::Values(vec![if final_time_anchor { 0.0 } else { 1.0 }]),
                }
            }];
            if final_time_anchor {
                first.push(Stage {
                    parameter: ContinuationParameter::Homotopy,
                    path: StagePath::Automatic {
                        from: 0.0,
                        to: 1.0,
                        spacing: Spacing::Linear,
                    },
                });
            }
            // The stages of the solver's exact rewrites (`Ocp::prepare_plain`), at the first
            // weight: e.g. the L1 weight 0 -> 1, a relaxed end value rho -> 0.
            first.extend(ocp.homotopy.solver_stages.iter().cloned());
            // The starts, in order: the straight line, the simulated path (where it exists),
            // then the line at larger first weights (regularized problems only).
            // Each guess is built only when its turn comes (the simulation costs RK4 runs).
            // A user's guess comes after the solver's own starts: it is of the unregularized
            // problem, and measured on the zoo it made the regularized path slower where the
            // line start works (bench/README.md).
            let mut starts: Vec<(String, f64, Start)> = vec![
                (format!("line guess{}", at_eps(regularized, EPS_START)), EPS_START, Start::Line),
                (format!("simulated path{}", at_eps(regularized, EPS_START)), EPS_START, Start::Simulated),
            ];
            if let Some(g) = guess {
                starts.push((format!("{}{}", g.source, at_eps(regularized, EPS_START)), EPS_START, Start::Given));
            }
            if regularized {
                starts.extend(EPS_RECOVERY.iter().map(|&e| (format!("line guess{}", at_eps(true, e)), e, Start::Line)));
            }
            let mut line = Some(start);
            let mut stopped = None;
            for (k, (what, e, kind)) in starts.into_iter().enumerate() {
                let nodes = super::pipeline::ZERO_GUESS_NODES;
                let first_iterate = match kind {
                    Start::Simulated => run.ind.simulated_guess(nodes),
                    Start::Given => guess.and_then(|g| run.ind.guess_from(g).ok()),
                    Start::Line => Some(line.take().unwrap_or_else(|| run.ind.line_guess(nodes))),
                };
                let Some(guess) = first_iterate else { continue };
                if k > 0 {
                    run.observer.offset -= first.len();
                }
                let mut stages = first.clone();
                if regularized {
                    stages[0].path = StagePath::Values(vec![e]);
                }
                match run.run(stages, Some(guess))? {
                    Ok(()) => {
                        first_solve.push(FirstSolveAttempt { start: what, failed: None });
                        eps_start = e;
                        stopped = None;
                        break;
                    }
                    Err(s) => {
                        first_solve.push(FirstSolveAttempt { start: what, failed: s.bvp_status() });
                        stopped = Some(s);
                        // A later stage of the first phase failed after a converged start: the
                        // start was not the problem.
                        if run.last.is_some() {
                            break;
                        }
                    }
                }
            }
            if let Some(s) = stopped {
                return Ok(Err(s));
            }
            // Phase 2: the state constraints.
            if plan.constraints.iter().any(|c| c.continued) {
                let (p, out) = constraint_phase_run(&mut run, &base, &plan, &weight, eps_start, &mut constraint_reports)?;
                phase = Some(p);
                if let Err(s) = out {
                    return Ok(Err(s));
                }
            }
        }
        if !regularized {
            return Ok(Ok(RegularizationEnd::Settled));
        }
        // Phase 3: the regularization decades.
        if let Some(j) = run.last_cost() {
            eps_costs.push((eps_start, j));
        }
        let mut decade_costs: Vec<f64> = eps_costs.iter().map(|p| p.1).collect();
        let mut eps = eps_start;
        loop {
            if let [.., a, b] = decade_costs[..] {
                if (a - b).abs() <= SETTLE_RELATIVE * b.abs().max(1.0) {
                    return Ok(Ok(RegularizationEnd::Settled));
                }
            }
            if eps <= EPS_FLOOR * (1.0 + 1e-12) {
                return Ok(Ok(RegularizationEnd::Floor));
            }
            let next = (eps / DECADE).max(EPS_FLOOR);
            let mut from = eps;
            let mut patient = false;
            loop {
                let before = run.steps.len();
                let decade = vec![constant_stage(&weight, from, next, Spacing::Logarithmic)];
                let raised = !patient && phase.as_ref().is_some_and(|p| p.soft.is_none());
                let out = if raised { run.run_with_min_step(decade, STALL_MIN_STEP)? } else { run.run(decade, None)? };
                eps_costs.extend(run.steps[before..].iter().map(|s| (s.value, s.solution.cost)));
                let Err(s) = out else { break };
                // Once more from the last converged weight: with soft rows if there are
                // rows to soften, else with the settings' own smallest step.
                let softened = match phase.as_mut() {
                    Some(p) => soften(&mut run, &base, &plan, p, &weight)?,
                    None => false,
                };
                if !softened && !raised {
                    return Ok(Err(s));
                }
                patient = !softened;
                from = eps_costs.last().map_or(eps, |e| e.0);
            }
            if let Some(j) = run.last_cost() {
                decade_costs.push(j);
            }
            eps = next;
        }
    })()?;
    // The soft rows' last stage, once everything else converged.
    let outcome = match (outcome, phase.as_mut()) {
        (Ok(end), Some(p)) => soft_end_stage(&mut run, p)?.map(|()| end),
        (outcome, _) => outcome,
    };
    let soft_rows = phase.as_ref().and_then(|p| p.soft_report(run.steps.len()));
    let (status, stop, end) = match outcome {
        Ok(end) => (RunStatus::Solved, None, end),
        Err(s) => (s.status, s.stop, RegularizationEnd::Stalled),
    };
    let final_weight = eps_costs.last().map(|p| p.0).or_else(|| (regularized && !run.steps.is_empty()).then_some(eps_start));
    let bias_estimate = match eps_costs[..] {
        [.., a, b] => linear_bias(a, b),
        _ => None,
    };
    // The last converged solution, evaluated at the weight it was solved with (a failed
    // step may have left the model at the weight that failed).
    if let Some(w) = final_weight {
        run.ind.set_constant(&weight, w);
    }
    let solution = run.last.as_ref().map(|s| run.ind.certified_solution(s, status == RunStatus::Solved));
    let schedule = ocp::Schedule {
        name: SCHEDULE_NAME.into(),
        stages: run.log.clone(),
    };
    let regularization = regularized.then(|| RegularizationReport {
        weight: weight.clone(),
        term: term.clone(),
        start: eps_start,
        final_weight,
        final_time_anchor,
        end,
        regularized_cost: solution.as_ref().and_then(super::OcpSolution::regularized_cost),
        bias_estimate,
        schedule: schedule.clone(),
    });
    Ok(OcpRun {
        status,
        solution,
        steps: run.steps,
        schedule: Some(SCHEDULE_NAME.into()),
        stop,
        attempts: run.attempts,
        regularization,
        designed: Some(DesignedReport {
            plan,
            schedule,
            constraints: constraint_reports,
            first_solve,
            soft_rows,
        }),
        rewrites: Vec::new(),
        retried: Vec::new(),
        warm_start: None,
    })
}

/// The last start of a plain problem that a single solve did not solve (no `[homotopy]`,
/// no designed phase): the fixed final values continued from where the drift path ends
/// ([`Indirect::drift_guess`]) to their stated values in `c` (paper eq 18), from that path;
/// with a free `tf` also pinned at its guess at `c = 0`. `None` when there is no drift path
/// or no fixed final value to move; else the run, its first solve recording `first`
/// (the single solve's failure) before the drift start.
pub(crate) fn solve_from_drift(
    ocp: &Ocp,
    settings: &SolveSettings,
    observer: Option<&mut dyn SolveObserver>,
    first: FirstSolveAttempt,
) -> Result<Option<OcpRun>, SolveOcpError> {
    let ind = Indirect::from_ocp(ocp, settings)?;
    let Some((guess, ends)) = ind.drift_guess(super::pipeline::ZERO_GUESS_NODES) else {
        return Ok(None);
    };
    let names: Vec<String> = ind.chain.transformed.states.iter().map(|s| super::normal::sym_name(&s.symbol)).collect();
    let mut model = ocp.with_final_time_anchor().unwrap_or_else(|| ocp.clone());
    let mut moved = false;
    model.homotopy.aux.terminal.resize(ocp.states.len(), None);
    for (j, st) in ocp.states.iter().enumerate() {
        let end = names.iter().position(|n| *n == st.name).map(|i| ends[i]);
        if let (ocp::EndCondition::Fixed(_), Some(e)) = (&st.terminal, end) {
            model.homotopy.aux.terminal[j] = Some(crate::expr::Expr::constant(e));
            moved = true;
        }
    }
    if !moved {
        return Ok(None);
    }
    let mut run = Run {
        ind: Indirect::from_ocp(&model, settings)?,
        settings: settings.clone(),
        last: None,
        steps: Vec::new(),
        attempts: 0,
        observer: Shifted { inner: observer, offset: 0 },
        log: Vec::new(),
    };
    let stages = vec![
        Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Values(vec![0.0]),
        },
        Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Automatic {
                from: 0.0,
                to: 1.0,
                spacing: Spacing::Linear,
            },
        },
    ];
    let out = run.run(stages, Some(guess))?;
    let drift = FirstSolveAttempt {
        start: "drift path, final values continued from its end".into(),
        failed: out.as_ref().err().and_then(Stopped::bvp_status),
    };
    let (status, stop) = match out {
        Ok(()) => (RunStatus::Solved, None),
        Err(s) => (s.status, s.stop),
    };
    let solution = run.last.as_ref().map(|s| run.ind.certified_solution(s, status == RunStatus::Solved));
    let schedule = ocp::Schedule {
        name: SCHEDULE_NAME.into(),
        stages: run.log.clone(),
    };
    let plan = designed_continuation(ocp).unwrap_or_default();
    Ok(Some(OcpRun {
        status,
        solution,
        steps: run.steps,
        schedule: Some(SCHEDULE_NAME.into()),
        stop,
        attempts: run.attempts + 1,
        regularization: None,
        designed: Some(DesignedReport {
            plan,
            schedule,
            constraints: Vec::new(),
            first_solve: vec![first, drift],
            soft_rows: None,
        }),
        rewrites: Vec::new(),
        retried: Vec::new(),
        warm_start: None,
    }))
}

/// ` at eps = E` for a regularized first solve, else nothing.
fn at_eps(regularized: bool, eps: f64) -> String {
    if regularized {
        format!(" at eps = {eps}")
    } else {
        String::new()
    }
}

/// Phase 2's model data, kept for the soft-row recovery ([`soften`]) and the last `rho`
/// stage.
struct PhaseState {
    /// `(max g, min g)` of each constraint along the first solution (`plan` order).
    ranges: Vec<Option<(f64, f64)>>,
    /// The relaxation `M` of each constraint.
    margins: Vec<f64>,
    /// The first look-ahead scale `q0 = dt_start / dt`.
    q0: f64,
    /// Whether the phase relaxes (`s: 1 -> 0`) or solves once at `s = 0`.
    relax: bool,
    /// The names of the continued constants.
    names: PhaseNames,
    /// Index in `Run::steps` where the phase began.
    first_step: usize,
    /// The soft-row recovery, when it ran.
    soft: Option<SoftRowsReport>,
    /// Index in `Run::steps` where the soft rows began.
    soft_step: usize,
}

impl PhaseState {
    /// The soft-row report, with `reached` at least `rho0` once a soft solve converged.
    fn soft_report(&self, steps: usize) -> Option<SoftRowsReport> {
        let mut r = self.soft.clone()?;
        if r.reached.is_none() && steps > self.soft_step {
            r.reached = Some(r.start);
        }
        Some(r)
    }
}

/// The soft-row recovery of the designed continuation: after a failed stage of the
/// constraint phase or of the regularization, the continued rows are made soft
/// (`h - rho mu <= 0`, sized by `constraint_phase::soft_start`) and the stage is run again; the
/// last stage takes `rho` down by [`constraint_phase::SOFT_END_RATIO`].
#[derive(Debug, Clone, PartialEq)]
pub struct SoftRowsReport {
    /// The stage whose failure started it: `parameter = value` at its last converged step.
    pub after: String,
    /// The first softness `rho0`.
    pub start: f64,
    /// The planned last softness.
    pub end: f64,
    /// The last softness with a converged solve (`None`: no soft solve converged).
    pub reached: Option<f64>,
    /// The cost's bias from the softness, by linear extrapolation in `rho` over the last
    /// stage: `(J(rho_a) - J(rho_b)) rho_b / (rho_a - rho_b)` at its two ends.
    pub bias_estimate: Option<f64>,
}

/// Smallest step (a fraction of the stage) of a stage that the soft-row recovery can still
/// follow: below it the stage counts as stalled and the recovery takes over. Measured on
/// the zoo: the two-link elbow limit's hard `dt` stage crawls at steps of 2e-4 to 1e-3
/// for a minute before it fails; the smallest step of a stage that completes is 6e-3 (the
/// Bryson-Denham touch point; bench/README.md).
pub const STALL_MIN_STEP: f64 = 2e-3;

impl Run<'_, '_> {
    /// [`Run::run`] with the stage's smallest step raised to `min_step` (at least the
    /// settings' own).
    fn run_with_min_step(&mut self, stages: Vec<Stage>, min_step: f64) -> Result<Result<(), Stopped>, SolveOcpError> {
        let own = self.ind.settings.steps.min_step;
        self.ind.settings.steps.min_step = own.max(min_step);
        let out = self.run(stages, None);
        self.ind.settings.steps.min_step = own;
        out
    }

    /// The value of the continued constant `name` at the last converged step from
    /// `steps[from..]`.
    fn last_value(&self, name: &str, from: usize) -> Option<f64> {
        self.steps.get(from..)?.iter().rev().find(|s| s.parameter == name).map(|s| s.value)
    }
}

/// Phase 2: measures each continued constraint along the last solution, rebuilds the
/// model with them relaxed at the coarse look-ahead, and runs `s: 1 -> 0`, then the
/// look-ahead scale to 1; a stage that fails is run again once with soft rows
/// ([`soften`]). Fills `reports`.
fn constraint_phase_run(
    run: &mut Run<'_, '_>,
    base: &Ocp,
    plan: &ContinuationPlan,
    weight: &str,
    eps_start: f64,
    reports: &mut Vec<ConstraintContinuationReport>,
) -> Result<(PhaseState, Result<(), Stopped>), SolveOcpError> {
    let first = run.last.as_ref().map(|s| run.ind.solution(s));
    let ranges: Vec<Option<(f64, f64)>> = base
        .state_constraints
        .iter()
        .zip(&plan.constraints)
        .map(|(sc, c)| {
            if c.continued {
                first.as_ref().and_then(|sol| constraint_phase::range_along(base, &sc.g, sol))
            } else {
                None
            }
        })
        .collect();
    let margins: Vec<f64> = ranges.iter().map(|r| constraint_phase::relaxation_for(*r)).collect();
    let q0 = plan
        .constraints
        .iter()
        .filter_map(|c| Some(c.dt_start? / c.dt?))
        .fold(1.0_f64, f64::max);
    let relax = margins.iter().any(|m| *m > 0.0);
    let s0 = if relax { 1.0 } else { 0.0 };
    let (model, names) = constraint_phase::relaxed(base, plan, &margins, s0, q0, None);
    let eps_now = (!weight.is_empty()).then_some((weight, eps_start));
    run.rebuild(&model, eps_now)?;
    for ((c, m), r) in plan.constraints.iter().zip(&margins).zip(&ranges) {
        if let (true, Some(order), Some(dt)) = (c.continued, c.order, c.dt) {
            reports.push(ConstraintContinuationReport {
                name: c.name.clone(),
                order,
                method: c.method.clone(),
                chosen: c.chosen,
                max_unconstrained: r.map(|r| r.0),
                relaxation: *m,
                dt_start: dt * q0,
                dt,
                dt_reached: None,
            });
        }
    }
    let mut phase = PhaseState {
        ranges,
        margins,
        q0,
        relax,
        names,
        first_step: run.steps.len(),
        soft: None,
        soft_step: 0,
    };
    // Whether the stall test is off (the recovery had nothing to soften).
    let mut patient = false;
    loop {
        let (relaxation, dt_scale) = (phase.names.relaxation.clone(), phase.names.dt_scale.clone());
        let s_now = run.last_value(&relaxation, phase.first_step);
        let q_now = run.last_value(&dt_scale, phase.first_step).unwrap_or(q0);
        let mut stages = Vec::new();
        match s_now {
            // Nothing to relax: one solve with the constraints in, at the coarse look-ahead.
            None if !relax => stages.push(Stage {
                parameter: ContinuationParameter::Constant(relaxation.clone()),
                path: StagePath::Values(vec![0.0]),
            }),
            None => stages.push(constant_stage(&relaxation, 1.0, 0.0, Spacing::Linear)),
            Some(s) if s > 0.0 => stages.push(constant_stage(&relaxation, s, 0.0, Spacing::Linear)),
            Some(_) => {}
        }
        if q_now > 1.0 {
            stages.push(constant_stage(&dt_scale, q_now, 1.0, Spacing::Logarithmic));
        }
        if stages.is_empty() {
            return Ok((phase, Ok(())));
        }
        let raised = phase.soft.is_none() && !patient;
        let out = if raised { run.run_with_min_step(stages, STALL_MIN_STEP)? } else { run.run(stages, None)? };
        if run.last_value(&relaxation, phase.first_step) == Some(0.0) {
            let q = run.last_value(&dt_scale, phase.first_step).unwrap_or(q0);
            for r in reports.iter_mut() {
                r.dt_reached = Some(r.dt * q);
            }
        }
        if let Err(stop) = out {
            if soften(run, base, plan, &mut phase, weight)? {
                continue;
            }
            // No soft rows to try: once more with the settings' own smallest step.
            if !raised {
                return Ok((phase, Err(stop)));
            }
            patient = true;
        }
    }
}

/// The soft-row recovery after a failed stage: at the last converged values of `s`, `q`
/// and the weight, rebuilds the relaxed model with soft rows at
/// `rho0` ([`constraint_phase::soft_start`], from that solution's multipliers). `false`
/// (nothing done) when the rows are soft already, nothing converged, or no continued row
/// is active.
fn soften(
    run: &mut Run<'_, '_>,
    base: &Ocp,
    plan: &ContinuationPlan,
    phase: &mut PhaseState,
    weight: &str,
) -> Result<bool, SolveOcpError> {
    if phase.soft.is_some() || run.last.is_none() {
        return Ok(false);
    }
    let names = &phase.names;
    let s_now = run
        .last_value(&names.relaxation, phase.first_step)
        .unwrap_or(if phase.relax { 1.0 } else { 0.0 });
    let q_now = run.last_value(&names.dt_scale, phase.first_step).unwrap_or(phase.q0);
    let eps_now = (!weight.is_empty()).then(|| run.last_value(weight, 0)).flatten();
    run.ind.set_constant(&names.relaxation, s_now);
    run.ind.set_constant(&names.dt_scale, q_now);
    if let Some(e) = eps_now {
        run.ind.set_constant(weight, e);
    }
    let Some(sol) = run.last.as_ref().map(|s| run.ind.solution(s)) else {
        return Ok(false);
    };
    let time_scale = run.last.as_ref().map_or(1.0, |b| sol.time_scale(b));
    let Some(rho0) = constraint_phase::soft_start(plan, &phase.ranges, &sol, q_now, time_scale) else {
        return Ok(false);
    };
    let after = match run.steps.last() {
        Some(s) => format!("{} = {}", s.parameter, s.value),
        None => String::new(),
    };
    let (model, names) = constraint_phase::relaxed(base, plan, &phase.margins, s_now, q_now, Some(rho0));
    run.rebuild(&model, eps_now.map(|e| (weight, e)))?;
    phase.names = names;
    phase.soft_step = run.steps.len();
    phase.soft = Some(SoftRowsReport {
        after,
        start: rho0,
        end: rho0 * constraint_phase::SOFT_END_RATIO,
        reached: None,
        bias_estimate: None,
    });
    Ok(true)
}

/// The last stage of a soft-row recovery: `rho` from its first value down to its planned
/// end (log steps); records the last `rho` reached.
fn soft_end_stage(run: &mut Run<'_, '_>, phase: &mut PhaseState) -> Result<Result<(), Stopped>, SolveOcpError> {
    let (Some(soft), Some(name)) = (phase.soft.as_mut(), phase.names.softness.as_deref()) else {
        return Ok(Ok(()));
    };
    let before = run.steps.len();
    let first_cost = run.last_cost();
    let out = run.run(vec![constant_stage(name, soft.start, soft.end, Spacing::Logarithmic)], None)?;
    soft.reached = run.last_value(name, before);
    if let (Some(ja), Some(jb), Some(rb)) = (first_cost, run.last_cost(), soft.reached) {
        soft.bias_estimate = linear_bias((soft.start, ja), (rb, jb));
    }
    Ok(out)
}

/// The bias `J(w_b) - J(0)` of the cost at a weight `w_b` (regularization or softness), by
/// linear extrapolation through two converged weights `w_a > w_b`:
/// `(J(w_a) - J(w_b)) w_b / (w_a - w_b)`; `None` unless `w_a > w_b`.
fn linear_bias((wa, ja): (f64, f64), (wb, jb): (f64, f64)) -> Option<f64> {
    (wa > wb).then(|| (ja - jb) * wb / (wa - wb))
}
