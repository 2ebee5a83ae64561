//! Warm starts: a guess of the solution in the user's variables becomes the BVP's first
//! iterate. The guess can be an earlier [`OcpSolution`], a `solution.csv` of `solve`, the
//! `direct.csv` of `verify`, a `[guess]` table or the direct method's solution. With a
//! guess, [`solve_ocp_from`] first solves the real problem (`c = 1`, every continued
//! constant at its final value) from it, and runs the continuation only if that fails.

use super::pipeline::{solve_ocp, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError};
use super::settings::{ScheduleChoice, SolveSettings};
use super::steps::{free_value, StepRecord};
use super::{Indirect, OcpSolution};
use crate::bvp::{BvpGuess, BvpStatus};
use crate::ocp::{ContinuationParameter, Ocp, StagePath};

/// A guess of an OCP's solution in the user's variables, on a grid of physical times.
///
/// Columns are named as in `solution.csv`: a state `x`, its costate `lambda_x`, the
/// controls (not used: the control law computes them). Only the states are required;
/// missing costates start at 0.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OcpGuess {
    /// Physical times, strictly increasing; the last one is the final time.
    pub t: Vec<f64>,
    /// Named columns, each with one value per time.
    pub columns: Vec<(String, Vec<f64>)>,
    /// Parameters by name (others keep the file's guesses).
    pub parameters: Vec<(String, f64)>,
    /// Boundary multipliers `nu` by name (others start at 0).
    pub boundary_multipliers: Vec<(String, f64)>,
    /// Where the guess came from, for the summary (`solution.csv at ...`).
    pub source: String,
}

/// Errors of reading or using a guess; each names the source (file and line where known).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GuessError {
    /// The table cannot be read.
    #[error("{0}")]
    Read(String),
    /// No `t` column.
    #[error("{origin}: the guess has no `t` column (its columns: {columns})")]
    NoTime {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// The header, comma separated.
        columns: String,
    },
    /// Fewer than two times.
    #[error("{origin}: a guess needs at least 2 times, found {found}")]
    TooShort {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// Rows found.
        found: usize,
    },
    /// A cell that is not a number.
    #[error("{origin}: `{column}` = `{text}` is not a number")]
    NotANumber {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// The column.
        column: String,
        /// The cell.
        text: String,
    },
    /// A value that is not finite (in a column that is not entirely NaN).
    #[error("{origin}: `{column}` = {value} at t = {t} is not finite")]
    NonFinite {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// The column.
        column: String,
        /// The value.
        value: f64,
        /// Its time.
        t: f64,
    },
    /// Times that do not increase.
    #[error("{origin}: t = {t} does not increase (the time before is {previous})")]
    NotIncreasing {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// The time.
        t: f64,
        /// The previous time.
        previous: f64,
    },
    /// A state of the problem without a column.
    #[error("{origin}: the guess gives no values for the state `{state}` (every state needs a column or formula; the guess has: {columns})")]
    MissingState {
        /// The source (with `:line` for a file's row).
        origin: String,
        /// The state.
        state: String,
        /// The guess's columns, comma separated.
        columns: String,
    },
}

impl OcpGuess {
    /// The values of `column`, if present.
    #[must_use]
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// The final time of the guess (its last time).
    #[must_use]
    pub fn final_time(&self) -> Option<f64> {
        self.t.last().copied()
    }

    /// An earlier solution as a guess: its times, states, costates, controls, parameters
    /// and boundary multipliers.
    #[must_use]
    pub fn from_solution(sol: &OcpSolution, source: &str) -> Self {
        let mut guess = OcpGuess {
            t: sol.t.clone(),
            columns: Vec::new(),
            parameters: sol.param_names.iter().cloned().zip(sol.parameters.iter().copied()).collect(),
            boundary_multipliers: sol.boundary_multipliers.iter().map(|m| (m.name.clone(), m.value)).collect(),
            source: source.to_owned(),
        };
        guess.add_columns(sol.state_names.iter().cloned(), &sol.states);
        guess.add_columns(sol.state_names.iter().map(|n| format!("lambda_{n}")), &sol.costates);
        guess.add_columns(sol.control_names.iter().cloned(), &sol.controls);
        guess
    }

    /// Adds one column per name from point-major rows: `rows[k][i]` is the `i`-th named
    /// column at the `k`-th time.
    pub fn add_columns(&mut self, names: impl IntoIterator<Item = String>, rows: &[Vec<f64>]) {
        for (i, name) in names.into_iter().enumerate() {
            self.columns.push((name, rows.iter().map(|r| r[i]).collect()));
        }
    }

    /// A table (`t` and named columns, e.g. `solution.csv` or `direct.csv`: the header and
    /// the rows with their lines) as a guess. A column that is NaN everywhere (the costates
    /// of a direct solution without multipliers) is left out; any other non-finite value is
    /// an error at its line.
    ///
    /// # Errors
    /// [`GuessError`] naming the line.
    pub fn from_rows(header: &[String], rows: &[(usize, Vec<String>)], source: &str) -> Result<Self, GuessError> {
        let Some(it) = header.iter().position(|c| c == "t") else {
            return Err(GuessError::NoTime { origin: source.into(), columns: header.join(", ") });
        };
        if rows.len() < 2 {
            return Err(GuessError::TooShort { origin: source.into(), found: rows.len() });
        }
        let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); header.len()];
        for (line, cells) in rows {
            for (j, cell) in cells.iter().enumerate().take(header.len()) {
                let v: f64 = cell.parse().map_err(|_| GuessError::NotANumber {
                    origin: format!("{source}:{line}"),
                    column: header[j].clone(),
                    text: cell.clone(),
                })?;
                values[j].push(v);
            }
        }
        let lines: Vec<usize> = rows.iter().map(|(l, _)| *l).collect();
        let t = values[it].clone();
        let mut columns = Vec::new();
        for (j, name) in header.iter().enumerate() {
            if j == it || values[j].iter().all(|v| v.is_nan()) {
                continue;
            }
            columns.push((name.clone(), std::mem::take(&mut values[j])));
        }
        let guess = OcpGuess {
            t,
            columns,
            source: source.to_owned(),
            ..OcpGuess::default()
        };
        guess.validate(&lines)?;
        Ok(guess)
    }

    /// Checks times (at least 2, strictly increasing, finite) and values (finite); `lines`
    /// gives each row's line in the source (empty: not from a file).
    ///
    /// # Errors
    /// The first problem found.
    pub fn validate(&self, lines: &[usize]) -> Result<(), GuessError> {
        let at = |k: usize| lines.get(k).map_or_else(|| self.source.clone(), |l| format!("{}:{l}", self.source));
        if self.t.len() < 2 {
            return Err(GuessError::TooShort { origin: self.source.clone(), found: self.t.len() });
        }
        for (k, &t) in self.t.iter().enumerate() {
            if !t.is_finite() {
                return Err(GuessError::NonFinite { origin: at(k), column: "t".into(), value: t, t });
            }
            if k > 0 && t <= self.t[k - 1] {
                return Err(GuessError::NotIncreasing { origin: at(k), t, previous: self.t[k - 1] });
            }
        }
        for (name, v) in &self.columns {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(GuessError::NonFinite {
                    origin: at(k),
                    column: name.clone(),
                    value: v[k],
                    t: self.t[k],
                });
            }
        }
        Ok(())
    }

    /// A `[guess]` table's formulas sampled at `nodes` equally spaced times over `[t0, tf]`
    /// (`tf` at its guess when free), with the constants' values.
    ///
    /// # Errors
    /// [`GuessError::NonFinite`] at the first sample that is not finite.
    pub fn from_formulas(ocp: &Ocp, nodes: usize, values: &[(String, crate::expr::Expr)]) -> Result<Self, GuessError> {
        let (t0, tf) = (ocp.horizon.t0, ocp.horizon.tf.value_or_guess());
        let nodes = nodes.max(2);
        let t: Vec<f64> = (0..nodes).map(|k| t0 + (tf - t0) * k as f64 / (nodes - 1) as f64).collect();
        let source = "[guess]".to_owned();
        let mut columns = Vec::new();
        for (name, e) in values {
            let mut col = Vec::with_capacity(nodes);
            for &tk in &t {
                let v = e
                    .eval(&|n: &str| match n {
                        crate::ocp::TIME => Some(tk),
                        crate::ocp::INITIAL_TIME => Some(t0),
                        crate::ocp::FINAL_TIME => Some(tf),
                        _ => ocp.constant_value(n),
                    })
                    .unwrap_or(f64::NAN);
                if !v.is_finite() {
                    return Err(GuessError::NonFinite { origin: source, column: name.clone(), value: v, t: tk });
                }
                col.push(v);
            }
            columns.push((name.clone(), col));
        }
        Ok(OcpGuess { t, columns, source, ..OcpGuess::default() })
    }

    /// Whether the guess has a costate column for every state of `ocp`.
    #[must_use]
    pub fn has_costates(&self, ocp: &Ocp) -> bool {
        ocp.states.iter().all(|s| self.column(&format!("lambda_{}", s.name)).is_some())
    }
}

impl Indirect {
    /// The BVP's first iterate from `guess`: its times mapped linearly onto the BVP interval
    /// (`tau = (t - t0)/(tf - t0)` under time scaling, with the duration from the guess's last
    /// time), the user's states and costates by name, the states the chain added on their
    /// straight line (costates 0, `lambda_J = 1`), parameters and multipliers by name.
    ///
    /// # Errors
    /// [`GuessError::MissingState`], or a guess that does not validate.
    pub fn guess_from(&self, guess: &OcpGuess) -> Result<BvpGuess, GuessError> {
        guess.validate(&[])?;
        let source = || guess.source.clone();
        let orig = &self.chain.original;
        let names: Vec<String> = orig.states.iter().map(|s| super::normal::sym_name(&s.symbol)).collect();
        let mut state_cols = Vec::with_capacity(names.len());
        for name in &names {
            let Some(col) = guess.column(name) else {
                return Err(GuessError::MissingState {
                    origin: source(),
                    state: name.clone(),
                    columns: guess.columns.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", "),
                });
            };
            state_cols.push(col);
        }
        let costate_cols: Vec<Option<&[f64]>> = names.iter().map(|n| guess.column(&format!("lambda_{n}"))).collect();
        let (a, b) = self.interval();
        let (t_first, t_last) = (guess.t[0], guess.t[guess.t.len() - 1]);
        let mesh: Vec<f64> = guess
            .t
            .iter()
            .enumerate()
            .map(|(k, &t)| match k {
                0 => a,
                _ if k + 1 == guess.t.len() => b,
                _ => a + (t - t_first) / (t_last - t_first) * (b - a),
            })
            .collect();
        let line = self.line_guess(mesh.len());
        let (ny, _) = self.bvp.dims();
        let n = self.bvp.conditions.layout.n();
        let mut y = vec![0.0; mesh.len() * ny];
        for (k, &tau) in mesh.iter().enumerate() {
            // The line guess (added states, lambda_J) at this node, by its own uniform mesh.
            let s = if b > a { (tau - a) / (b - a) } else { 0.0 };
            let j = ((s * (line.mesh.len() - 1) as f64).round() as usize).min(line.mesh.len() - 1);
            y[k * ny..(k + 1) * ny].copy_from_slice(&line.y[j * ny..(j + 1) * ny]);
            for (i, col) in state_cols.iter().enumerate() {
                y[k * ny + i] = col[k];
            }
            for (i, col) in costate_cols.iter().enumerate() {
                if let Some(col) = col {
                    y[k * ny + n + i] = col[k];
                }
            }
        }
        let mut p = self.param_guess();
        for (k, b) in orig.params.iter().enumerate() {
            let name = super::normal::sym_name(&b.symbol);
            if let Some((_, v)) = guess.parameters.iter().find(|(n, _)| *n == name) {
                if let Some(slot) = p.get_mut(k) {
                    *slot = *v;
                }
            }
        }
        for rec in &self.chain.records {
            if let StepRecord::TimeScaling { t0, param, .. } = rec {
                let duration = t_last - t0.min(t_first);
                let bound = self.chain.records.iter().find_map(|r| match r {
                    StepRecord::ParamSubstitution { index, bound, .. } if index == param => Some(*bound),
                    _ => None,
                });
                if let Some(slot) = p.get_mut(*param) {
                    *slot = bound.map_or(duration, |bd| free_value(bd, duration));
                }
            }
        }
        let nu0 = p.len().saturating_sub(self.bvp.conditions.layout.nu.len());
        for (k, e) in self.chain.transformed.boundary_equations.iter().enumerate() {
            if let Some((_, v)) = guess.boundary_multipliers.iter().find(|(n, _)| *n == e.name) {
                if let Some(slot) = p.get_mut(nu0 + k) {
                    *slot = *v;
                }
            }
        }
        Ok(BvpGuess::new(mesh, y, p))
    }
}

/// How a run used its guess (summary.json `warm_start`).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStartReport {
    /// Where the guess came from.
    pub source: String,
    /// Whether the guess had costates (else they started at 0).
    pub with_costates: bool,
    /// What happened.
    pub path: WarmPath,
    /// The stage that computed the guess, when the solver ran one (the direct start).
    pub stage: Option<GuessStage>,
}

/// The stage that computed a guess (`solve --init direct`; summary.json
/// `warm_start.stage`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GuessStage {
    /// The method, e.g. `direct Hermite-Simpson + IPOPT`.
    pub method: String,
    /// Mesh intervals.
    pub intervals: usize,
    /// How its solver ended.
    pub status: String,
    /// Its cost.
    pub cost: f64,
    /// Its solver's iterations.
    pub iterations: usize,
    /// Its wall time, seconds.
    pub wall_time_s: f64,
}

/// What a run did with its guess.
#[derive(Debug, Clone, PartialEq)]
pub enum WarmPath {
    /// The real problem converged from the guess at `c = 1` and its certificate holds.
    SolvedAtTarget {
        /// Newton iterations of that solve.
        newton_iterations: usize,
        /// Mesh nodes of the solution.
        nodes: usize,
    },
    /// The solve from the guess failed; the continuation ran (from its own start).
    FellBack {
        /// How the BVP solve from the guess ended.
        status: BvpStatus,
        /// The certificate's failure, when the BVP converged to a refuted extremal.
        refuted: Option<String>,
    },
    /// The guess was not used: the solver splits `abs(u)` into two controls (or rewrites a
    /// regularized problem), so the problem it solves is not the one the guess is of.
    NotUsed,
    /// The solver's regularized continuation ran (H not strictly convex in u; the run
    /// chooses the final weight): from the guess it first solves the real problem at the
    /// weights [`super::regularize::EPS_GUESS`] and continues the decades below; where that
    /// fails, its own starts run, with the guess as a later rung
    /// (`DesignedReport::first_solve` lists what was tried).
    FirstIterate,
}

/// [`solve_ocp`] from a guess: the real problem first (`c = 1`, each constant that a stage
/// of the chosen schedule continues at the stage's last value), then, if that fails or its
/// certificate does not hold, [`solve_ocp`] as without a guess (unless `schedule` is
/// [`ScheduleChoice::SingleSolve`]). A problem the solver rewrites or regularizes runs its
/// continuation with the guess as the first iterate where it can ([`WarmPath::FirstIterate`]).
///
/// # Errors
/// [`SolveOcpError`] as [`solve_ocp`]; a guess that does not fit the problem is
/// [`SolveOcpError::Guess`].
pub fn solve_ocp_from(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    guess: &OcpGuess,
    mut observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    settings.validate()?;
    let _stale = crate::expr::take_range_error();
    let with_costates = guess.has_costates(ocp);
    let report = |path: WarmPath| WarmStartReport { source: guess.source.clone(), with_costates, path, stage: None };
    if !guess_is_used(ocp, schedule) {
        let mut run = solve_ocp(ocp, settings, schedule, observer)?;
        run.warm_start = Some(report(WarmPath::NotUsed));
        return Ok(run);
    }
    if regularized_plan(ocp, schedule) {
        let mut run = super::regularize::solve_designed_from(ocp, settings, Some(guess), observer)?;
        run.warm_start = Some(report(WarmPath::FirstIterate));
        return Ok(run);
    }
    let mut ind = Indirect::from_ocp(ocp, settings)?;
    ind.set_c(1.0);
    for (name, value) in final_constants(ocp, schedule) {
        ind.set_constant(&name, value);
    }
    let start = ind.guess_from(guess)?;
    if let Some(o) = observer.as_deref_mut() {
        o.on_stage(0, "c", 1.0, 1.0);
    }
    let solved = ind.solve(&start, None).map(|r| r.bvp).map_err(|super::SolveError::Bvp(e)| SolveOcpError::Bvp(e))?;
    if let Some(o) = observer.as_deref_mut() {
        o.on_step(0, "c", 1.0, &solved);
    }
    let sol = ind.certified_solution(&solved, solved.status == BvpStatus::Converged);
    let refuted = sol.certificate.as_ref().and_then(|c| c.failure.as_ref()).map(ToString::to_string);
    let converged = solved.status == BvpStatus::Converged;
    if converged && refuted.is_none() {
        let path = WarmPath::SolvedAtTarget {
            newton_iterations: solved.stats.newton_iterations,
            nodes: solved.n_nodes(),
        };
        let steps = vec![HomotopyStep { stage: 0, parameter: "c".into(), value: 1.0, solution: sol.clone() }];
        return Ok(one_solve_run(RunStatus::Solved, steps, sol, report(path)));
    }
    let fell_back = WarmPath::FellBack { status: solved.status, refuted };
    if *schedule == ScheduleChoice::SingleSolve {
        let status = RunStatus::Stopped {
            stage: 0,
            parameter: "c".into(),
            failed_at: 1.0,
            reached: None,
            status: solved.status,
            diagnostic: None,
        };
        return Ok(one_solve_run(status, Vec::new(), sol, report(fell_back)));
    }
    let mut run = solve_ocp(ocp, settings, schedule, observer)?;
    run.warm_start = Some(report(fell_back));
    Ok(run)
}

/// The run of the one solve from a guess.
fn one_solve_run(status: RunStatus, steps: Vec<HomotopyStep>, sol: OcpSolution, warm: WarmStartReport) -> OcpRun {
    OcpRun {
        steps,
        solution: Some(sol),
        status,
        schedule: None,
        stop: None,
        attempts: 1,
        regularization: None,
        designed: None,
        rewrites: Vec::new(),
        retried: Vec::new(),
        warm_start: Some(warm),
    }
}

/// Whether [`solve_ocp_from`] uses a guess for `ocp`: not where the solver splits `abs(u)`
/// (the law then solves for other controls) or both rewrites and regularizes the problem.
/// A relaxed end alone only helps the straight-line start, so the stated problem stays the
/// target there.
#[must_use]
pub fn guess_is_used(ocp: &Ocp, schedule: &ScheduleChoice) -> bool {
    let Some(rewritten) = super::rewrites::prepare(ocp, schedule) else { return true };
    let split = rewritten.rewrites.iter().any(|r| matches!(r, crate::ocp::PlainRewrite::AbsSplit { .. }));
    !split && !regularized_plan(ocp, schedule)
}

/// Whether the solver's designed continuation regularizes the problem (its final weight is
/// chosen by the run, so the real problem alone is not a target a guess can start).
fn regularized_plan(ocp: &Ocp, schedule: &ScheduleChoice) -> bool {
    *schedule == ScheduleChoice::ProblemDefault
        && super::plan::designed_continuation(ocp).is_some_and(|p| p.is_active() && p.regularization.is_some())
}

/// The constants that a stage of the schedule `schedule` chooses moves, with the value of
/// their last stage (the real problem's value).
fn final_constants(ocp: &Ocp, schedule: &ScheduleChoice) -> Vec<(String, f64)> {
    let Ok(Some(sched)) = super::pipeline::find_schedule(ocp, schedule) else { return Vec::new() };
    let mut out: Vec<(String, f64)> = Vec::new();
    for stage in &sched.stages {
        let ContinuationParameter::Constant(name) = &stage.parameter else { continue };
        let last = match &stage.path {
            StagePath::Automatic { to, .. } => Some(*to),
            StagePath::Values(v) => v.last().copied(),
        };
        if let Some(v) = last {
            out.retain(|(n, _)| n != name);
            out.push((name.clone(), v));
        }
    }
    out
}

