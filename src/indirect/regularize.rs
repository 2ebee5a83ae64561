//! The solver's own continuation for a problem stated without `[homotopy]` whose
//! Hamiltonian is not strictly convex in the controls (DESIGN 7.1, second bullet): the
//! control regularization `eps * sum_i ((u_i - m_i)/r_i)^2` (paper eq 56,
//! [`Ocp::with_control_regularization`]) at [`EPS_START`], with a free `tf` first pinned at
//! its guess by the paper's `(1 - c)(tf - tf_guess)^2` embedding and continued in `c` to 1
//! ([`Ocp::with_final_time_anchor`]); then `eps` decade by decade (automatic log steps)
//! until the problem's own cost moves less than [`SETTLE_RELATIVE`] over a decade, or to
//! [`EPS_FLOOR`].

use super::pipeline::{run_stages, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError};
use super::settings::SolveSettings;
use super::Indirect;
use crate::bvp::{BvpGuess, BvpSolution};
use crate::homotopy::{Spacing, StepReport};
use crate::ocp::{self, ContinuationParameter, ControlCurvature, Ocp, Stage, StagePath};

/// The first weight: large enough that `H` is dominated by the regularization at the zero
/// guess (costates 0), so the first solve is a minimum-effort problem (DESIGN 7.1: a `c`
/// stage at eps = 0.1, measured by hand on bang-singular-bang problems).
pub const EPS_START: f64 = 0.1;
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
pub const SCHEDULE_NAME: &str = "automatic regularization";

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
struct Shifted<'a, 'b> {
    inner: Option<&'a mut (dyn SolveObserver + 'b)>,
    offset: usize,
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

fn eps_stage(name: &str, from: f64, to: f64) -> Stage {
    Stage {
        parameter: ContinuationParameter::Constant(name.to_owned()),
        path: StagePath::Automatic {
            from,
            to,
            spacing: Spacing::Logarithmic,
        },
    }
}

/// Solves `ocp` (for which [`needs_regularization`] holds) with the designed continuation
/// of the module doc.
///
/// # Errors
/// As [`super::solve_ocp`].
pub(crate) fn solve_regularized(
    ocp: &Ocp,
    settings: &SolveSettings,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    let reg = ocp.with_control_regularization(EPS_START);
    let anchored = reg.with_final_time_anchor();
    let final_time_anchor = anchored.is_some();
    let model = anchored.unwrap_or(reg);
    let (weight, term) = model
        .homotopy
        .regularization
        .as_ref()
        .map(|r| (r.weight.clone(), r.term.clone()))
        .unwrap_or_else(|| (String::new(), crate::expr::Expr::zero()));
    let mut ind = Indirect::from_ocp(&model, settings)?;
    let mut observer = Shifted {
        inner: observer,
        offset: 0,
    };
    let mut stages = Vec::new();
    if final_time_anchor {
        stages.push(Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Automatic {
                from: 0.0,
                to: 1.0,
                spacing: Spacing::Linear,
            },
        });
    }
    // The first solve at EPS_START: a one-value stage (before the c stage, which then
    // runs at that weight).
    let first = Stage {
        parameter: ContinuationParameter::Constant(weight.clone()),
        path: StagePath::Values(vec![EPS_START]),
    };
    let mut batch = ocp::Schedule {
        name: SCHEDULE_NAME.into(),
        stages: std::iter::once(first).chain(stages.iter().cloned()).collect(),
    };
    let mut run_log: Vec<Stage> = batch.stages.clone();
    let mut steps: Vec<HomotopyStep> = Vec::new();
    let mut attempts = 0;
    let mut start: Option<BvpGuess> = Some(ind.line_guess(super::pipeline::ZERO_GUESS_NODES));
    let mut simulated = false;
    let mut last: Option<BvpSolution> = None;
    // (eps, true cost) at the end of each completed decade, and at EPS_START.
    let mut decade_costs: Vec<f64> = Vec::new();
    let mut eps = EPS_START;
    let (status, stop, end) = loop {
        let offset = observer.offset;
        let out = run_stages(
            &mut ind,
            Some(&batch),
            start.as_ref(),
            Some(&mut observer),
            &mut |ind, stage, parameter, value, solution| {
                steps.push(HomotopyStep {
                    stage: stage + offset,
                    parameter: parameter.to_owned(),
                    value,
                    solution: ind.solution(solution),
                });
            },
        )?;
        attempts += out.attempts;
        observer.offset += batch.stages.len();
        if out.last.is_some() {
            last.clone_from(&out.last);
        }
        if out.status != RunStatus::Solved {
            // Nothing converged from the line guess: once more from the simulated path.
            if last.is_none() && !simulated {
                simulated = true;
                if let Some(g) = ind.simulated_guess(super::pipeline::ZERO_GUESS_NODES) {
                    observer.offset -= batch.stages.len();
                    start = Some(g);
                    continue;
                }
            }
            break (out.status, out.stop, RegularizationEnd::Stalled);
        }
        if let Some(j) = steps.last().map(|s| s.solution.cost) {
            decade_costs.push(j);
        }
        if let [.., a, b] = decade_costs[..] {
            if (a - b).abs() <= SETTLE_RELATIVE * b.abs().max(1.0) {
                break (RunStatus::Solved, None, RegularizationEnd::Settled);
            }
        }
        if eps <= EPS_FLOOR * (1.0 + 1e-12) {
            break (RunStatus::Solved, None, RegularizationEnd::Floor);
        }
        let next = (eps / DECADE).max(EPS_FLOOR);
        batch = ocp::Schedule {
            name: SCHEDULE_NAME.into(),
            stages: vec![eps_stage(&weight, eps, next)],
        };
        run_log.extend(batch.stages.iter().cloned());
        start = last.as_ref().map(BvpGuess::from_solution);
        eps = next;
    };
    let eps_steps: Vec<&HomotopyStep> = steps.iter().filter(|s| s.parameter == weight).collect();
    let final_weight = eps_steps.last().map(|s| s.value);
    let bias_estimate = match eps_steps[..] {
        [.., a, b] if a.value > b.value => {
            Some((a.solution.cost - b.solution.cost) * b.value / (a.value - b.value))
        }
        _ => None,
    };
    let final_weight = final_weight.or_else(|| {
        // Only the c stage converged (at EPS_START).
        steps.last().map(|_| EPS_START)
    });
    // The last converged solution, evaluated at the weight it was solved with (a failed
    // step may have left `ind` at the weight that failed).
    if let Some(w) = final_weight {
        ind.set_constant(&weight, w);
    }
    let solution = last.as_ref().map(|s| ind.solution(s));
    let report = RegularizationReport {
        weight,
        term,
        start: EPS_START,
        final_weight,
        final_time_anchor,
        end,
        regularized_cost: solution.as_ref().and_then(super::OcpSolution::regularized_cost),
        bias_estimate,
        schedule: ocp::Schedule {
            name: SCHEDULE_NAME.into(),
            stages: run_log,
        },
    };
    Ok(OcpRun {
        status,
        solution,
        steps,
        schedule: Some(SCHEDULE_NAME.into()),
        stop,
        attempts,
        regularization: Some(report),
    })
}
