//! `pontryagin compare FILE [--methods fda,penalty,scop,direct] [--out DIR] [--json]`: the
//! problem solved with each state-constraint method (the constraints' method overridden),
//! `compare.json`, the phase plot of all methods (the paper's Fig. 6) and the squared
//! difference of each to the direct solution (Fig. 7), and the same table on stdout.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::ValueEnum;

use pontryagin::direct::{solve_direct, DirectSettings, Scheme};
use pontryagin::indirect::scop::{map_state_constraint_methods, solve_scop, ScopStatus};
use pontryagin::indirect::solve_ocp;
use pontryagin::{ScheduleChoice, SolveSettings};
use pontryagin::indirect::{OcpSolution, RunStatus};

use pontryagin::ocp::{Ocp, StateConstraintMethod};
use pontryagin::report::compare::{
    state_max_g, write_compare_plots, CompareMethod, CompareSummary, MethodRow, RowStatus, Trajectory,
};
use pontryagin::report::verify::IndirectStates;
use pontryagin::report::write_json;

/// FDA step for a constraint the file declares with another method: the paper's
/// `dt = 0.001` (sec. 4, eq 36).
pub const DEFAULT_FDA_DT: f64 = 1e-3;

/// Penalty `eps` for a constraint the file declares with another method (eq 33): 1e-3,
/// small enough that the penalty is negligible 1% of the bound away (`exp(-10) = 4.5e-5`
/// at `g = -0.01`).
pub const DEFAULT_PENALTY_EPS: f64 = 1e-3;

/// A method on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    Fda,
    Penalty,
    Scop,
    Direct,
}

impl From<MethodArg> for CompareMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Fda => CompareMethod::Fda,
            MethodArg::Penalty => CompareMethod::Penalty,
            MethodArg::Scop => CompareMethod::Scop,
            MethodArg::Direct => CompareMethod::Direct,
        }
    }
}

/// A state-constraint method for `pontryagin solve --method` (the direct method is
/// `pontryagin verify`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StateMethodArg {
    Fda,
    Penalty,
    Scop,
}

impl From<StateMethodArg> for CompareMethod {
    fn from(m: StateMethodArg) -> Self {
        match m {
            StateMethodArg::Fda => CompareMethod::Fda,
            StateMethodArg::Penalty => CompareMethod::Penalty,
            StateMethodArg::Scop => CompareMethod::Scop,
        }
    }
}

/// Options of `pontryagin compare`.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    pub file: PathBuf,
    pub methods: Vec<MethodArg>,
    pub out: Option<PathBuf>,
    pub json: bool,
    pub quiet: bool,
    pub schedule: Option<String>,
    pub eps: f64,
    pub intervals: usize,
    /// The solver flags of the indirect solves (over the file's `[solver]`).
    pub solver: super::SolverArgs,
}

/// One finished method: its row and, if it has one, its solution as states over time.
struct Outcome {
    row: MethodRow,
    states: Option<Box<dyn Fn(f64) -> Vec<f64>>>,
    parameters: Vec<f64>,
    tf: f64,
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

fn stop_message(s: &RunStatus) -> String {
    match s {
        RunStatus::Solved => "solved".into(),
        RunStatus::Stopped {
            stage,
            parameter,
            failed_at,
            reached,
            status,
            diagnostic,
        } => format!(
            "stage {stage} stopped at {parameter} = {failed_at} ({status:?}); last converged: {}{}",
            reached.map_or_else(|| "none".to_owned(), |v| format!("{parameter} = {v}")),
            diagnostic.as_ref().map_or_else(String::new, |d| format!("; {d}"))
        ),
    }
}

/// The indirect solution as an interpolated state trajectory.
fn indirect_states(ocp: &Ocp, sol: &OcpSolution) -> Result<Box<dyn Fn(f64) -> Vec<f64>>> {
    let interp = IndirectStates::new(ocp, sol)?;
    Ok(Box::new(move |t| interp.at(t)))
}

/// FDA or penalty: the problem's continuation with the overridden methods.
fn run_continued(ocp: &Ocp, settings: &SolveSettings, method: CompareMethod, schedule: &ScheduleChoice, eps: &[Option<f64>]) -> Result<Outcome> {
    let start = Instant::now();
    let run = solve_ocp(ocp, settings, schedule, None)?;
    let wall = start.elapsed().as_secs_f64();
    let Some(sol) = run.solution else {
        return Ok(Outcome {
            row: row(method, RowStatus::Failed, stop_message(&run.status), wall),
            states: None,
            parameters: Vec::new(),
            tf: f64::NAN,
        });
    };
    let status = if run.status == RunStatus::Solved {
        RowStatus::Solved
    } else {
        RowStatus::Stopped
    };
    let states = indirect_states(ocp, &sol)?;
    let mut r = row(method, status, stop_message(&run.status), wall);
    if let Some(p) = sol.penalty_integral {
        let e: Vec<String> = eps.iter().flatten().map(|e| format!("{e:e}")).collect();
        r.message = format!(
            "{}; eps = {}; penalty integral {p:.6e} excluded from the cost",
            r.message,
            e.join(", ")
        );
    }
    r.cost = Some(sol.cost);
    r.homotopy_steps = Some(run.steps.len());
    r.nodes = Some(sol.nodes);
    Ok(Outcome {
        row: r,
        states: Some(states),
        parameters: sol.parameters.clone(),
        tf: sol.final_time,
    })
}

fn run_scop(ocp: &Ocp, settings: &SolveSettings, schedule: &ScheduleChoice) -> Result<Outcome> {
    let tol = settings.scop.tol;
    let start = Instant::now();
    let run = solve_scop(ocp, settings, schedule)?;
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
        run.violation_history
            .iter()
            .map(|v| format!("{v:.2e}"))
            .collect::<Vec<_>>()
    );
    let mut r = row(CompareMethod::Scop, status, message, wall);
    let Some(sol) = &run.solution else {
        return Ok(Outcome {
            row: r,
            states: None,
            parameters: Vec::new(),
            tf: f64::NAN,
        });
    };
    let states = indirect_states(ocp, sol)?;
    r.cost = Some(sol.cost);
    r.homotopy_steps = Some(run.unconstrained_steps + run.iterations.iter().map(|i| i.solves).sum::<usize>());
    r.scop_iterations = Some(run.iterations.len());
    r.nodes = Some(sol.nodes);
    Ok(Outcome {
        row: r,
        states: Some(states),
        parameters: sol.parameters.clone(),
        tf: sol.final_time,
    })
}

fn run_direct(ocp: &Ocp, intervals: usize) -> Outcome {
    let settings = DirectSettings {
        scheme: Scheme::HermiteSimpson,
        intervals,
        homotopy: 1.0,
        nlp: super::verification_nlp_settings(),
    };
    let start = Instant::now();
    let result = solve_direct(ocp, &settings);
    let wall = start.elapsed().as_secs_f64();
    match result {
        Err(e) => {
            let msg = e.to_string();
            let status = if msg.contains("not built") {
                RowStatus::Unavailable
            } else {
                RowStatus::Failed
            };
            Outcome {
                row: row(CompareMethod::Direct, status, msg, wall),
                states: None,
                parameters: Vec::new(),
                tf: f64::NAN,
            }
        }
        Ok(d) => {
            let status = if d.status.is_success() {
                RowStatus::Solved
            } else {
                RowStatus::Stopped
            };
            let mut r = row(
                CompareMethod::Direct,
                status,
                format!("{} (Hermite-Simpson, N = {intervals})", d.status),
                wall,
            );
            r.cost = Some(d.cost);
            r.nodes = Some(d.t.len());
            let (parameters, tf) = (d.parameters.clone(), d.final_time);
            Outcome {
                row: r,
                states: Some(Box::new(move |t| d.state_at(t))),
                parameters,
                tf,
            }
        }
    }
}

/// The problem with every state constraint by `method`, keeping the file's own settings
/// where the file already uses that method.
pub(super) fn variant(ocp: &Ocp, method: CompareMethod, eps: f64) -> Ocp {
    map_state_constraint_methods(ocp, |m| match (method, m) {
        (CompareMethod::Fda, StateConstraintMethod::Fda { .. } | StateConstraintMethod::Taylor { .. }) => m.clone(),
        (CompareMethod::Fda, _) => StateConstraintMethod::fda(DEFAULT_FDA_DT),
        (CompareMethod::Penalty, StateConstraintMethod::Penalty { .. }) => m.clone(),
        (CompareMethod::Penalty, _) => StateConstraintMethod::penalty(eps),
        (CompareMethod::Scop, _) => StateConstraintMethod::Scop,
        (CompareMethod::Direct, _) => m.clone(),
    })
}

/// Runs every method, writes the output folder, prints the table (or the JSON).
pub fn run(opts: &CompareOptions) -> Result<ExitCode> {
    let file = &opts.file;
    let Some((ocp, file_solver)) = super::read_ocp_with_solver(file, "compare", "")? else {
        return Ok(ExitCode::FAILURE);
    };
    if ocp.state_constraints.is_empty() {
        anyhow::bail!(
            "{}: the problem has no state constraint, so there are no methods to compare",
            file.display()
        );
    }
    if opts.intervals < 2 {
        anyhow::bail!("--nodes must be at least 2 (got {})", opts.intervals);
    }
    if opts.eps.is_nan() || opts.eps <= 0.0 {
        anyhow::bail!("--eps must be positive (got {})", opts.eps);
    }
    let settings = super::run_settings(&opts.solver.overlay(), &file_solver)?;
    let mut methods: Vec<CompareMethod> = Vec::new();
    for m in &opts.methods {
        let m = CompareMethod::from(*m);
        if !methods.contains(&m) {
            methods.push(m);
        }
    }
    let schedule = ScheduleChoice::from_flag(opts.schedule.as_deref());
    let mut outcomes = Vec::new();
    for &m in &methods {
        let o = variant(&ocp, m, opts.eps);
        let what = || format!("{}: {} method", file.display(), m.name());
        let outcome = match m {
            CompareMethod::Fda => run_continued(&o, &settings, m, &schedule, &[]).with_context(what)?,
            // The penalty and SCOP use the problem's default schedule: a fixed path written
            // for the FDA (e.g. one_link's `paper`) jumps where 1/(1 - c + eps) grows 1000-fold.
            CompareMethod::Penalty => {
                let eps: Vec<Option<f64>> = o
                    .state_constraints
                    .iter()
                    .map(|s| match &s.method {
                        StateConstraintMethod::Penalty { eps } => o.eval_value(eps, 1.0).ok(),
                        _ => None,
                    })
                    .collect();
                run_continued(&o, &settings, m, &ScheduleChoice::ProblemDefault, &eps).with_context(what)?
            }
            CompareMethod::Scop => run_scop(&o, &settings, &ScheduleChoice::ProblemDefault).with_context(what)?,
            CompareMethod::Direct => run_direct(&o, opts.intervals),
        };
        outcomes.push(outcome);
    }
    // Violations, and differences to the direct solution.
    for o in &mut outcomes {
        if let Some(states) = &o.states {
            let traj = Trajectory {
                method: o.row.method,
                label: String::new(),
                states: &**states,
                parameters: o.parameters.clone(),
            };
            let g = state_max_g(&ocp, &traj, o.tf)?;
            o.row.max_g = Some(g);
            o.row.max_violation = Some(g.max(0.0));
        }
    }
    let direct = outcomes
        .iter()
        .position(|o| o.row.method == CompareMethod::Direct && o.states.is_some());
    if let Some(d) = direct {
        let (dcost, dtf) = (outcomes[d].row.cost, outcomes[d].tf);
        for k in 0..outcomes.len() {
            let (Some(a), Some(b)) = (&outcomes[k].states, &outcomes[d].states) else {
                continue;
            };
            let t0 = ocp.horizon.t0;
            let sq = simpson_sq_diff(&**a, &**b, t0, dtf);
            let row = &mut outcomes[k].row;
            row.sq_error_to_direct = Some(sq);
            row.cost_minus_direct = row.cost.zip(dcost).map(|(c, d)| c - d);
        }
    }
    let summary = CompareSummary {
        problem: ocp.name.clone(),
        direct_intervals: opts.intervals,
        rows: outcomes.iter().map(|o| o.row.clone()).collect(),
    };
    let out = opts.out.clone().unwrap_or_else(|| super::default_out_dir(file));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let json_path = out.join("compare.json");
    write_json(&json_path, &summary).with_context(|| format!("cannot write {}", json_path.display()))?;
    let trajs: Vec<Trajectory<'_>> = outcomes
        .iter()
        .filter_map(|o| {
            o.states.as_ref().map(|s| Trajectory {
                method: o.row.method,
                label: o.row.method.name().to_owned(),
                states: &**s,
                parameters: o.parameters.clone(),
            })
        })
        .collect();
    let tf = outcomes
        .iter()
        .map(|o| o.tf)
        .find(|t| t.is_finite())
        .unwrap_or(f64::NAN);
    let plots = write_compare_plots(&out, &ocp, &trajs, tf)?;
    let ok = summary
        .rows
        .iter()
        .all(|r| matches!(r.status, RowStatus::Solved | RowStatus::Unavailable));
    if opts.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !opts.quiet || !ok {
        let mut text = table(&summary);
        let names: Vec<String> = std::iter::once(&json_path)
            .chain(plots.iter())
            .map(|p| p.display().to_string())
            .collect();
        text.push_str(&format!("wrote {}", names.join(", ")));
        if ok {
            println!("{text}");
        } else {
            eprintln!("{text}");
        }
    }
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// Sub-intervals of the composite Simpson rule for `int |a - b|^2 dt` (even).
const SQ_DIFF_PANELS: usize = 8_192;

/// `int_{t0}^{tf} |a(t) - b(t)|^2 dt` by composite Simpson on [`SQ_DIFF_PANELS`] panels.
fn simpson_sq_diff(a: &dyn Fn(f64) -> Vec<f64>, b: &dyn Fn(f64) -> Vec<f64>, t0: f64, tf: f64) -> f64 {
    let h = (tf - t0) / SQ_DIFF_PANELS as f64;
    (0..=SQ_DIFF_PANELS)
        .map(|k| {
            let t = t0 + h * k as f64;
            let w = if k == 0 || k == SQ_DIFF_PANELS {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let d: f64 = a(t).iter().zip(b(t)).map(|(x, y)| (x - y) * (x - y)).sum();
            w * d
        })
        .sum::<f64>()
        * h
        / 3.0
}

fn opt(v: Option<f64>, prec: usize, sci: bool) -> String {
    match v {
        Some(x) if sci => format!("{x:.prec$e}"),
        Some(x) => format!("{x:.prec$}"),
        None => "-".into(),
    }
}

/// The table printed by `pontryagin compare`.
fn table(s: &CompareSummary) -> String {
    let mut t = format!(
        "{}: state-constraint methods (direct: Hermite-Simpson, N = {})\n{:<8} {:<11} {:>16} {:>11} {:>11} {:>6} {:>6} {:>7} {:>11} {:>11}\n",
        s.problem,
        s.direct_intervals,
        "method",
        "status",
        "cost J",
        "violation",
        "max g",
        "steps",
        "nodes",
        "wall s",
        "J - J_dir",
        "int|dx|^2"
    );
    for r in &s.rows {
        let status = match r.status {
            RowStatus::Solved => "solved",
            RowStatus::Stopped => "stopped",
            RowStatus::Failed => "failed",
            RowStatus::Unavailable => "unavailable",
        };
        t.push_str(&format!(
            "{:<8} {:<11} {:>16} {:>11} {:>11} {:>6} {:>6} {:>7.3} {:>11} {:>11}\n",
            r.method.name(),
            status,
            opt(r.cost, 10, false),
            opt(r.max_violation, 2, true),
            opt(r.max_g, 2, true),
            r.homotopy_steps.map_or_else(|| "-".into(), |v| v.to_string()),
            r.nodes.map_or_else(|| "-".into(), |v| v.to_string()),
            r.wall_time_s,
            opt(r.cost_minus_direct, 2, true),
            opt(r.sq_error_to_direct, 2, true),
        ));
    }
    for r in &s.rows {
        if r.status != RowStatus::Solved || r.method == CompareMethod::Scop || r.method == CompareMethod::Penalty {
            t.push_str(&format!("{}: {}\n", r.method.name(), r.message));
        }
    }
    t
}
