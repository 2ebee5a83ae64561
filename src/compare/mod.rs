//! Analyses that solve one problem several ways and measure the solutions against each
//! other: [`compare()`] runs every state-constraint method (the paper's sec. 4.3, Figs 6
//! and 7), [`verify()`] the indirect method against the direct one (Fig. 7).
//!
//! Layer: above `indirect` and `direct`, which it runs, and above `report`, whose records
//! ([`CompareSummary`], [`VerifySummary`]) and measures it fills; below the CLI, which only
//! reads the file, calls these functions and writes what they return. Nothing here
//! prints or writes a file.
//!
//! Both analyses measure the distance of a trajectory to the direct solution with one
//! function, [`DirectSolution::trajectory_sq_error`] (`int |x(t) - x_direct(t)|^2 dt`).

mod verify;

use std::fmt;
use std::time::Instant;

pub use verify::{verify, VerifyError, VerifyReport, VerifySettings};

use crate::direct::{solve_direct, DirectError, DirectSettings, DirectSolution};
use crate::indirect::pipeline::{solve_ocp, SolveOcpError};
use crate::indirect::scop::{solve_scop, ScopError, ScopStatus};
use crate::indirect::{OcpSolution, RunStatus, ScheduleChoice, SolveSettings};
use crate::ocp::{Ocp, StateConstraintMethod};
pub use crate::report::compare::{CompareMethod, CompareSummary, MethodRow, RowStatus};
use crate::report::compare::{state_max_g, CompareError as MeasureError, Trajectory};
use crate::report::verify::{IndirectStates, VerifyError as StatesError};
pub use crate::report::verify::VerifySummary;

/// FDA step for a constraint the file declares with another method: the paper's
/// `dt = 0.001` (sec. 4, eq 36).
pub const DEFAULT_FDA_DT: f64 = 1e-3;

/// Penalty `eps` for a constraint the file declares with another method (eq 33): 1e-3,
/// small enough that the penalty is negligible 1% of the bound away (`exp(-10) = 4.5e-5`
/// at `g = -0.01`).
pub const DEFAULT_PENALTY_EPS: f64 = 1e-3;

/// What [`compare()`] runs, and with which settings.
#[derive(Debug, Clone)]
pub struct CompareSettings {
    /// The methods, in the order of the rows (a repeated method runs once).
    pub methods: Vec<CompareMethod>,
    /// Settings of every indirect solve (FDA, penalty, SCOP: BVP, continuation, SCOP loop).
    pub solve: SolveSettings,
    /// The FDA's homotopy schedule. The penalty and SCOP always use the problem's default:
    /// a fixed path written for the FDA (e.g. one_link's `paper`) jumps where
    /// `1/(1 - c + eps)` grows 1000-fold.
    pub schedule: ScheduleChoice,
    /// Penalty `eps` for constraints the problem declares with another method.
    pub penalty_eps: f64,
    /// The direct solve (the reference of the differences).
    pub direct: DirectSettings,
}

/// A method's solution as states over time.
pub enum StateCurve {
    /// The indirect collocation interpolant.
    Indirect(IndirectStates),
    /// The direct solution (its own interpolant).
    Direct(Box<DirectSolution>),
}

impl StateCurve {
    /// The states at `t` (clamped to the solution's horizon).
    #[must_use]
    pub fn at(&self, t: f64) -> Vec<f64> {
        match self {
            StateCurve::Indirect(s) => s.at(t),
            StateCurve::Direct(d) => d.state_at(t),
        }
    }
}

impl fmt::Debug for StateCurve {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StateCurve::Indirect(_) => "StateCurve::Indirect",
            StateCurve::Direct(_) => "StateCurve::Direct",
        })
    }
}

/// The solution of one method of a [`CompareReport`], for plots.
#[derive(Debug)]
pub struct MethodSolution {
    /// The method.
    pub method: CompareMethod,
    /// Its states over time.
    pub states: StateCurve,
    /// Its values of the problem's parameters.
    pub parameters: Vec<f64>,
    /// Its final time.
    pub final_time: f64,
}

/// What [`compare()`] returns: the table (`compare.json`) and the solutions behind it.
#[derive(Debug)]
pub struct CompareReport {
    /// One row per method.
    pub summary: CompareSummary,
    /// The solutions of the methods that have one, in row order.
    pub solutions: Vec<MethodSolution>,
}

impl CompareReport {
    /// The final time of the first solution (the horizon of the plots); NaN without one.
    #[must_use]
    pub fn final_time(&self) -> f64 {
        self.solutions.iter().map(|s| s.final_time).find(|t| t.is_finite()).unwrap_or(f64::NAN)
    }
}

/// Why one method could not run at all (a method that ran and failed is a row).
#[derive(Debug, thiserror::Error)]
pub enum MethodError {
    /// The indirect problem could not be set up.
    #[error(transparent)]
    Indirect(#[from] SolveOcpError),
    /// The SCOP problem could not be set up.
    #[error(transparent)]
    Scop(#[from] ScopError),
    /// The solution's states could not be interpolated.
    #[error(transparent)]
    States(#[from] StatesError),
}

/// Errors of [`compare()`].
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The problem has no state constraint.
    #[error("the problem has no state constraint, so there are no methods to compare")]
    NoStateConstraint,
    /// A method could not run (see its source).
    #[error("{} method", method.name())]
    Method {
        /// The method.
        method: CompareMethod,
        /// Why.
        #[source]
        source: MethodError,
    },
    /// A state constraint does not evaluate on a solution.
    #[error(transparent)]
    Measure(#[from] MeasureError),
}

/// The problem with every state constraint by `method`, keeping the problem's own
/// settings where it already uses that method (the FDA also keeps a Taylor form); a
/// constraint switched to the FDA gets [`DEFAULT_FDA_DT`], to the penalty `eps`.
#[must_use]
pub fn variant(ocp: &Ocp, method: CompareMethod, eps: f64) -> Ocp {
    ocp.map_state_constraint_methods(|m| match (method, m) {
        (CompareMethod::Fda, StateConstraintMethod::Fda { .. } | StateConstraintMethod::Taylor { .. }) => m.clone(),
        (CompareMethod::Fda, _) => StateConstraintMethod::fda(DEFAULT_FDA_DT),
        (CompareMethod::Penalty, StateConstraintMethod::Penalty { .. }) => m.clone(),
        (CompareMethod::Penalty, _) => StateConstraintMethod::penalty(eps),
        (CompareMethod::Scop, _) => StateConstraintMethod::Scop,
        (CompareMethod::Direct, _) => m.clone(),
    })
}

/// The one-line account of how an indirect continuation ended (`solved`, or the stage,
/// the value it failed at and the last converged one).
#[must_use]
pub fn run_message(s: &RunStatus) -> String {
    match s {
        RunStatus::Solved => "solved".into(),
        RunStatus::Stopped { stage, parameter, failed_at, reached, status, diagnostic } => format!(
            "stage {stage} stopped at {parameter} = {failed_at} ({}: {}); last converged: {}{}",
            crate::report::bvp_status_name(status),
            crate::report::bvp_status_message(status, &[]),
            reached.map_or_else(|| "none".to_owned(), |v| format!("{parameter} = {v}")),
            diagnostic.as_ref().map_or_else(String::new, |d| format!("; {d}"))
        ),
    }
}

/// Solves `ocp` with each method of `settings` (every state constraint re-declared by
/// [`variant`]) and measures every solution the same way: `max g` on
/// [`crate::report::compare::VIOLATION_SAMPLES`] times, and, when the direct method ran,
/// `J - J_direct` and [`DirectSolution::trajectory_sq_error`].
///
/// # Errors
/// [`CompareError`]: no state constraint, a method that cannot be set up, a constraint
/// that does not evaluate.
pub fn compare(ocp: &Ocp, settings: &CompareSettings) -> Result<CompareReport, CompareError> {
    if ocp.state_constraints.is_empty() {
        return Err(CompareError::NoStateConstraint);
    }
    let mut methods: Vec<CompareMethod> = Vec::new();
    for &m in &settings.methods {
        if !methods.contains(&m) {
            methods.push(m);
        }
    }
    let mut outcomes = Vec::new();
    for m in methods {
        let o = variant(ocp, m, settings.penalty_eps);
        let outcome = match m {
            CompareMethod::Fda => run_continued(&o, settings, m, &settings.schedule, &[]),
            CompareMethod::Penalty => {
                let eps: Vec<Option<f64>> = o
                    .state_constraints
                    .iter()
                    .map(|s| match &s.method {
                        StateConstraintMethod::Penalty { eps } => o.eval_value(eps, 1.0).ok(),
                        _ => None,
                    })
                    .collect();
                run_continued(&o, settings, m, &ScheduleChoice::ProblemDefault, &eps)
            }
            CompareMethod::Scop => run_scop(&o, settings),
            CompareMethod::Direct => Ok(run_direct(&o, &settings.direct)),
        };
        outcomes.push(outcome.map_err(|source| CompareError::Method { method: m, source })?);
    }
    measure(ocp, &mut outcomes)?;
    let summary = CompareSummary {
        problem: ocp.name.clone(),
        direct_intervals: settings.direct.intervals,
        rows: outcomes.iter().map(|o| o.row.clone()).collect(),
    };
    let solutions = outcomes
        .into_iter()
        .filter_map(|o| {
            o.states.map(|states| MethodSolution { method: o.row.method, states, parameters: o.parameters, final_time: o.tf })
        })
        .collect();
    Ok(CompareReport { summary, solutions })
}

/// One finished method: its row and, if it has one, its solution.
struct Outcome {
    row: MethodRow,
    states: Option<StateCurve>,
    parameters: Vec<f64>,
    tf: f64,
}

impl Outcome {
    fn without_solution(row: MethodRow) -> Self {
        Outcome { row, states: None, parameters: Vec::new(), tf: f64::NAN }
    }
}

/// The violations of every solution, and its differences to the direct one.
fn measure(ocp: &Ocp, outcomes: &mut [Outcome]) -> Result<(), MeasureError> {
    for o in outcomes.iter_mut() {
        if let Some(states) = &o.states {
            let curve = |t: f64| states.at(t);
            let traj = Trajectory { method: o.row.method, label: String::new(), states: &curve, parameters: o.parameters.clone() };
            let g = state_max_g(ocp, &traj, o.tf)?;
            o.row.max_g = Some(g);
            o.row.max_violation = Some(g.max(0.0));
        }
    }
    let direct = outcomes.iter().position(|o| matches!(o.states, Some(StateCurve::Direct(_))));
    let Some(d) = direct else { return Ok(()) };
    let dcost = outcomes[d].row.cost;
    let sq: Vec<Option<f64>> = {
        let Some(StateCurve::Direct(reference)) = &outcomes[d].states else { return Ok(()) };
        outcomes.iter().map(|o| o.states.as_ref().map(|s| reference.trajectory_sq_error(&|t| s.at(t)))).collect()
    };
    for (o, sq) in outcomes.iter_mut().zip(sq) {
        if let Some(sq) = sq {
            o.row.sq_error_to_direct = Some(sq);
            o.row.cost_minus_direct = o.row.cost.zip(dcost).map(|(c, d)| c - d);
        }
    }
    Ok(())
}

fn row(method: CompareMethod, status: RowStatus, message: String, wall: f64) -> MethodRow {
    MethodRow {
        method,
        status,
        message,
        cost: None,
        max_violation: None,
        max_g: None,
        homotopy_steps: None,
        scop_iterations: None,
        nodes: None,
        wall_time_s: wall,
        cost_minus_direct: None,
        sq_error_to_direct: None,
    }
}

/// FDA or penalty: the problem's continuation with the overridden methods.
fn run_continued(
    ocp: &Ocp,
    settings: &CompareSettings,
    method: CompareMethod,
    schedule: &ScheduleChoice,
    eps: &[Option<f64>],
) -> Result<Outcome, MethodError> {
    let start = Instant::now();
    let run = solve_ocp(ocp, &settings.solve, schedule, None)?;
    let wall = start.elapsed().as_secs_f64();
    // A run whose certificate fails is no solved row.
    let solved = run.optimum().is_some();
    let Some(sol) = run.solution else {
        return Ok(Outcome::without_solution(row(method, RowStatus::Failed, run_message(&run.status), wall)));
    };
    let status = if solved { RowStatus::Solved } else { RowStatus::Stopped };
    let states = IndirectStates::new(ocp, &sol)?;
    let mut r = row(method, status, run_message(&run.status), wall);
    if let Some(p) = sol.penalty_integral {
        let e: Vec<String> = eps.iter().flatten().map(|e| format!("{e:e}")).collect();
        r.message = format!("{}; eps = {}; penalty integral {p:.6e} excluded from the cost", r.message, e.join(", "));
    }
    r.cost = Some(sol.cost);
    r.homotopy_steps = Some(run.steps.len());
    r.nodes = Some(sol.nodes);
    Ok(indirect_outcome(r, states, &sol))
}

fn indirect_outcome(row: MethodRow, states: IndirectStates, sol: &OcpSolution) -> Outcome {
    Outcome { row, states: Some(StateCurve::Indirect(states)), parameters: sol.parameters.clone(), tf: sol.final_time }
}

fn run_scop(ocp: &Ocp, settings: &CompareSettings) -> Result<Outcome, MethodError> {
    let tol = settings.solve.scop.tol;
    let start = Instant::now();
    let run = solve_scop(ocp, &settings.solve, &ScheduleChoice::ProblemDefault)?;
    let wall = start.elapsed().as_secs_f64();
    let status = match (&run.status, &run.solution) {
        (ScopStatus::Feasible, Some(_)) => RowStatus::Solved,
        (_, Some(_)) => RowStatus::Stopped,
        (_, None) => RowStatus::Failed,
    };
    let message = format!(
        "{:?}; tol {tol:e}; {} interior points; violation history {:?}",
        run.status,
        run.points.len(),
        run.violation_history.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>()
    );
    let mut r = row(CompareMethod::Scop, status, message, wall);
    let Some(sol) = &run.solution else {
        return Ok(Outcome::without_solution(r));
    };
    let states = IndirectStates::new(ocp, sol)?;
    r.cost = Some(sol.cost);
    r.homotopy_steps = Some(run.unconstrained_steps + run.iterations.iter().map(|i| i.solves).sum::<usize>());
    r.scop_iterations = Some(run.iterations.len());
    r.nodes = Some(sol.nodes);
    Ok(indirect_outcome(r, states, sol))
}

fn run_direct(ocp: &Ocp, settings: &DirectSettings) -> Outcome {
    let start = Instant::now();
    let result = solve_direct(ocp, settings);
    let wall = start.elapsed().as_secs_f64();
    match result {
        Err(e) => {
            let status = if e == DirectError::IpoptNotBuilt { RowStatus::Unavailable } else { RowStatus::Failed };
            Outcome::without_solution(row(CompareMethod::Direct, status, e.to_string(), wall))
        }
        Ok(d) => {
            let status = if d.status.is_success() { RowStatus::Solved } else { RowStatus::Stopped };
            let scheme = match d.scheme {
                crate::direct::Scheme::HermiteSimpson => "Hermite-Simpson",
                crate::direct::Scheme::Trapezoidal => "trapezoidal",
            };
            let mut r = row(CompareMethod::Direct, status, format!("{} ({scheme}, N = {})", d.status, settings.intervals), wall);
            r.cost = Some(d.cost);
            r.nodes = Some(d.t.len());
            let (parameters, tf) = (d.parameters.clone(), d.final_time);
            Outcome { row: r, states: Some(StateCurve::Direct(Box::new(d))), parameters, tf }
        }
    }
}
