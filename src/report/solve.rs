//! The output folder of `pontryagin solve`: `summary.json`, `solution.csv`, `homotopy/`
//! (every converged continuation step as CSV, and `homotopy/steps.csv` as an index), and
//! SVG plots in the style of the paper's figures 4-5 and 8-10 (the final solution coloured,
//! the intermediate homotopy solutions light grey behind it, constraint bounds dashed):
//! `states.svg`, `controls.svg`, `costates.svg` and `phase.svg` (first two states).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[cfg(feature = "plot")]
use plotters::prelude::*;
use serde::Serialize;

use super::csv::Table;
use super::json::{bvp_status_message, bvp_status_name, write_json};
use crate::indirect::certificate::{Certificate, CertificateFailure};
use super::plot::PlotError;
#[cfg(feature = "plot")]
use super::plot::{declare_pixel_size, draw_legend_column, legend_column_width, px, write_panels, Curve, CurveRole, LegendEntry, Panel, Sample};
use crate::homotopy::StopReason;
use crate::indirect::scop::{ScopRun, ScopStatus};
use crate::indirect::{ConstraintKind, OcpRun, OcpSolution, RunStatus};
#[cfg(feature = "plot")]
use crate::ocp::HOMOTOPY;
use crate::ocp::{Ocp, TIME};

#[cfg(feature = "plot")]
/// Size of the phase portrait in pixels.
const PHASE_SIZE: (u32, u32) = (900, 640);
#[cfg(feature = "plot")]
/// Light grey of intermediate homotopy solutions (as in [`super::plot`]).
const GREY: RGBColor = RGBColor(200, 200, 200);
#[cfg(feature = "plot")]
/// Colour of the final phase trajectory.
const FINAL_COLOUR: RGBColor = RGBColor(31, 119, 180);
#[cfg(feature = "plot")]
/// Colour of constraint bounds (as in [`super::plot`]).
const BOUND_COLOUR: RGBColor = RGBColor(120, 0, 0);
#[cfg(feature = "plot")]
/// Fraction of the data range added around the phase portrait.
const PHASE_PADDING: f64 = 0.06;

/// Errors while writing the output folder.
#[derive(Debug, thiserror::Error)]
pub enum SolveReportError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file, as shown.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The run produced no solution at all (not even the first step converged).
    #[error("no continuation step converged: {0}")]
    NoSolution(String),
}

/// The SCOP part of `summary.json` (state constraints with `method = "scop"`, solved by
/// `indirect::scop`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ScopSummary {
    /// `feasible` (max g <= tol), `max_iterations`, `stalled`, `failed`,
    /// `unconstrained_stopped`.
    pub status: &'static str,
    /// Feasibility tolerance on `max g`.
    pub tol: f64,
    /// Re-solves with new interior points.
    pub iterations: usize,
    /// Interior points `t_k`, increasing.
    pub points: Vec<f64>,
    /// Name of the state constraint touched at each point (`points.len()` entries).
    pub point_constraints: Vec<String>,
    /// Multiplier `nu_k` of each point's interior point condition.
    pub nu: Vec<f64>,
    /// `max(0, max g)` of the unconstrained solution, then after every iteration.
    pub violation_history: Vec<f64>,
    /// Converged continuation steps of the unconstrained solve (SCOP step 1).
    pub unconstrained_steps: usize,
}

/// One constraint in `summary.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ConstraintSummary {
    /// The constraint's name in the problem.
    pub name: String,
    /// `control_lower`, `control_upper`, `mixed`, `state`, `integral`.
    pub kind: &'static str,
    /// `max(0, max g)` on the fine grid (integral: absolute error).
    pub max_violation: f64,
    /// `max g` on the fine grid (negative: never active).
    pub max_value: f64,
    /// `[start, end]` of each arc where the constraint is active.
    pub active_arcs: Vec<[f64; 2]>,
}

/// Where the continuation stopped (for a failure).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Reached {
    /// Stage index (0-based).
    pub stage: usize,
    /// The continued scalar (`c` or a constant's name).
    pub parameter: String,
    /// Last converged value of that stage (`null`: none).
    pub value: Option<f64>,
    /// The value whose solve failed last.
    pub failed_at: f64,
    /// The BVP status of that solve (see `report::bvp_status_name`).
    pub bvp_status: &'static str,
}

/// `summary.json` of `pontryagin solve`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SolveSummary {
    /// The problem's name (`Ocp::name`).
    pub problem: String,
    /// `converged`, or the failure: `step_below_minimum`, `max_steps`, `value_failed`, or
    /// `interrupted` (SIGINT/SIGTERM; see [`StopReason::Interrupted`]).
    pub status: &'static str,
    /// Why it failed (absent when converged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The problem's cost `J` of the reported solution (the last converged step on a
    /// failure); with penalty constraints without the penalty integral.
    pub cost: f64,
    /// Penalty constraints (eq 33): the cost the continuation minimized, `cost` plus
    /// `penalty_integral` (absent without penalty constraints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalized_cost: Option<f64>,
    /// `int sum_j exp(g_j / (1 - c + eps_j)) dt` on the solution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalty_integral: Option<f64>,
    /// `t0` of the solution.
    pub initial_time: f64,
    /// `tf` of the solution (an unknown of a free-final-time problem).
    pub final_time: f64,
    /// The user's parameters by name.
    pub parameters: BTreeMap<String, f64>,
    /// The multiplier `nu` of each boundary condition and integral inequality by name
    /// (`>= 0` for an inequality, 0 where inactive); absent when there are none.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub boundary_multipliers: BTreeMap<String, f64>,
    /// Largest violation of any constraint on the fine grid.
    pub max_violation: f64,
    /// Each constraint's kind, violation and active arcs.
    pub constraints: Vec<ConstraintSummary>,
    /// The homotopy parameter `c` of the reported solution.
    pub c: f64,
    /// The schedule used (`null`: a single solve).
    pub schedule: Option<String>,
    /// Converged continuation steps (files in `homotopy/`).
    pub homotopy_steps: usize,
    /// Attempted continuation steps (converged or not).
    pub homotopy_attempts: usize,
    /// Where a failed continuation stopped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reached: Option<Reached>,
    /// Mesh nodes of the final BVP solution (interfaces counted twice).
    pub mesh_nodes: usize,
    /// Max-abs boundary-condition residual.
    pub bc_residual: f64,
    /// Largest relative rms residual of the collocation interpolant over the intervals.
    pub max_residual: f64,
    /// Physical times where the right-hand side jumps ([`OcpSolution::jumps`]); the
    /// narrow intervals holding them are excluded from `tol` but not from `max_residual`.
    pub jumps: Vec<f64>,
    /// Wall time of the solve (all stages), seconds.
    pub wall_time_s: f64,
    /// SCOP details (absent unless a state constraint has `method = "scop"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scop: Option<ScopSummary>,
    /// The solver's automatic control regularization (absent unless `solve` added it to a
    /// problem without `[homotopy]` whose `H` is not strictly convex in `u`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regularization: Option<RegularizationSummary>,
    /// The solver's designed continuation (absent unless `solve` designed one: a problem
    /// without `[homotopy]` with a regularization or continued state constraints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub designed_continuation: Option<DesignedSummary>,
    /// The solver's exact rewrites of the stated problem (`Ocp::prepare_plain`: an `abs(u)`
    /// split, a relaxed degenerate end value), one sentence each (absent when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rewrites: Vec<String>,
    /// What the solver ran once more after its certificate refuted a first result (absent
    /// when nothing).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub retried: Vec<String>,
    /// The first-order certificate of the final solution (absent for a run that did not
    /// reach its end).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<CertificateSummary>,
    /// How the run used its initial guess (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<super::guess::WarmStartSummary>,
}

/// `summary.json`'s `designed_continuation`: the stages the solver built and, per continued
/// state constraint, its order, method and look-ahead path.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct DesignedSummary {
    /// The stages run, as `parameter: from -> to`.
    pub stages: Vec<String>,
    /// The continued state constraints.
    pub state_constraints: Vec<ConstraintContinuationSummary>,
    /// The starts of the first solve tried, in order, as `start: status` (`converged` for the
    /// one that worked).
    pub first_solve: Vec<String>,
    /// The soft-row recovery (absent unless a stage failed with hard rows).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soft_rows: Option<SoftRowsSummary>,
}

/// The soft-row recovery in [`DesignedSummary`]: the continued rows met as `h - rho mu <= 0`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SoftRowsSummary {
    /// The failed stage that started it, as `parameter = value` at its last converged step.
    pub after: String,
    /// The first softness.
    pub start: f64,
    /// The planned last softness.
    pub end: f64,
    /// The last softness with a converged solve.
    pub reached: Option<f64>,
    /// The cost's bias from the softness (linear extrapolation over the last stage).
    pub bias_estimate: Option<f64>,
}

/// One continued state constraint in [`DesignedSummary`].
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ConstraintContinuationSummary {
    /// The constraint's name.
    pub name: String,
    /// Its order (Lie derivatives until a control appears).
    pub order: usize,
    /// `fda` or `taylor`.
    pub method: &'static str,
    /// Whether the solver chose the method (the file gave none).
    pub chosen: bool,
    /// `max g` along the first solve, without the constraint.
    pub max_unconstrained: Option<f64>,
    /// The relaxation `M` of `g - s M <= 0` at `s = 1`.
    pub relaxation: f64,
    /// The look-ahead step of the relaxation stage.
    pub dt_start: f64,
    /// The stated look-ahead step.
    pub dt: f64,
    /// The last look-ahead step with a converged solve.
    pub dt_reached: Option<f64>,
}

impl DesignedSummary {
    fn new(d: &crate::indirect::DesignedReport) -> Self {
        DesignedSummary {
            stages: stage_texts(&d.schedule),
            state_constraints: d
                .constraints
                .iter()
                .map(|c| ConstraintContinuationSummary {
                    name: c.name.clone(),
                    order: c.order,
                    method: c.method.keyword(),
                    chosen: c.chosen,
                    max_unconstrained: c.max_unconstrained,
                    relaxation: c.relaxation,
                    dt_start: c.dt_start,
                    dt: c.dt,
                    dt_reached: c.dt_reached,
                })
                .collect(),
            first_solve: d
                .first_solve
                .iter()
                .map(|a| format!("{}: {}", a.start, a.failed.as_ref().map_or("converged", super::json::bvp_status_name)))
                .collect(),
            soft_rows: d.soft_rows.as_ref().map(|r| SoftRowsSummary {
                after: r.after.clone(),
                start: r.start,
                end: r.end,
                reached: r.reached,
                bias_estimate: r.bias_estimate,
            }),
        }
    }
}

/// Each stage of `s` as `parameter: from -> to`.
fn stage_texts(s: &crate::ocp::Schedule) -> Vec<String> {
    s.stages
        .iter()
        .map(|s| format!("{}: {} -> {}", s.parameter.name(), s.path.start(), s.path.end()))
        .collect()
}

/// `summary.json`'s `regularization`: what the automatic regularization of
/// `indirect::regularize` did. `cost` stays the problem's own objective.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RegularizationSummary {
    /// The weight constant's name (`eps_reg`).
    pub weight: String,
    /// The term added to `L`, `eps * sum_i ((u_i - m_i)/r_i)^2`, as text.
    pub term: String,
    /// The first weight.
    pub start: f64,
    /// The last weight with a converged solve (`null`: none).
    pub final_weight: Option<f64>,
    /// `settled` (the cost moved less than the threshold over a decade), `floor` (the
    /// smallest weight reached) or `stalled` (a step failed; see `status`).
    pub end: &'static str,
    /// Whether a free `tf` was pinned at its guess at `c = 0` by `(1 - c)(tf - tf_guess)^2`.
    pub final_time_anchor: bool,
    /// `cost` plus the regularization integral: what the BVP minimized.
    pub regularized_cost: Option<f64>,
    /// `J(final_weight) - J(0)` extrapolated linearly from the last two weights.
    pub bias_estimate: Option<f64>,
    /// The stages run, as `parameter: from -> to`.
    pub stages: Vec<String>,
}

impl RegularizationSummary {
    fn new(r: &crate::indirect::RegularizationReport) -> Self {
        use crate::indirect::RegularizationEnd as E;
        RegularizationSummary {
            weight: r.weight.clone(),
            term: r.term.to_string(),
            start: r.start,
            final_weight: r.final_weight,
            end: match r.end {
                E::Settled => "settled",
                E::Floor => "floor",
                E::Stalled => "stalled",
            },
            final_time_anchor: r.final_time_anchor,
            regularized_cost: r.regularized_cost,
            bias_estimate: r.bias_estimate,
            stages: stage_texts(&r.schedule),
        }
    }
}

/// Stable name of a stop reason, as written in `summary.json`'s `status`.
#[must_use]
pub(crate) fn stop_reason_name(reason: &StopReason) -> &'static str {
    match reason {
        StopReason::ValueFailed => "value_failed",
        StopReason::StepBelowMinimum { .. } => "step_below_minimum",
        StopReason::MaxSteps { .. } => "max_steps",
        StopReason::Interrupted => "interrupted",
    }
}

fn kind_name(kind: ConstraintKind) -> &'static str {
    match kind {
        ConstraintKind::ControlLower => "control_lower",
        ConstraintKind::ControlUpper => "control_upper",
        ConstraintKind::Mixed => "mixed",
        ConstraintKind::State => "state",
        ConstraintKind::Integral => "integral",
    }
}

/// The failure sentence of a stopped run.
fn failure_message(run: &OcpRun, sol: &OcpSolution) -> Option<(String, Reached)> {
    let RunStatus::Stopped { stage, parameter, failed_at, reached, status, diagnostic } = &run.status else {
        return None;
    };
    let mut names = sol.state_names.clone();
    names.extend(sol.state_names.iter().map(|s| format!("lambda_{s}")));
    let why = match run.stop {
        Some(StopReason::StepBelowMinimum { step, min_step }) => {
            format!("the step was halved to {step:.3e} < minimum {min_step:.3e}")
        }
        Some(StopReason::MaxSteps { attempts }) => format!("{attempts} attempted steps (the maximum)"),
        Some(StopReason::Interrupted) => "interrupted (SIGINT or SIGTERM)".to_owned(),
        _ => "the schedule has no alternative value".to_owned(),
    };
    // A stage stopped by its step budget may have converged its last attempt.
    let outcome = if status.is_converged() {
        "converged".to_owned()
    } else {
        format!("ended with {}: {}", bvp_status_name(status), bvp_status_message(status, &names))
    };
    let text = format!(
        "continuation stage {stage} in `{parameter}` stopped: {why}; the last attempt at {parameter} = {failed_at} \
         {outcome}{}. Reported: the last converged solution, {}",
        diagnostic.as_ref().map_or_else(String::new, |d| format!(" ({d})")),
        reached.map_or_else(|| format!("none in this stage (c = {})", sol.c), |v| format!("{parameter} = {v}")),
    );
    let r = Reached {
        stage: *stage,
        parameter: parameter.clone(),
        value: *reached,
        failed_at: *failed_at,
        bvp_status: bvp_status_name(status),
    };
    Some((text, r))
}

impl SolveSummary {
    /// The summary of `run` (whose solution is `sol`) of problem `ocp`, taking `wall_time_s`.
    #[must_use]
    pub fn new(ocp: &Ocp, run: &OcpRun, sol: &OcpSolution, wall_time_s: f64) -> Self {
        let failure = failure_message(run, sol);
        let refuted = sol.certificate.as_ref().and_then(|c| c.failure.as_ref());
        let status = match (&run.status, &run.stop) {
            (RunStatus::Solved, _) if refuted.is_some() => refuted.map_or("converged", CertificateFailure::status_name),
            (RunStatus::Solved, _) => "converged",
            (_, Some(r)) => stop_reason_name(r),
            (_, None) => "value_failed",
        };
        SolveSummary {
            problem: ocp.name.clone(),
            status,
            message: failure.as_ref().map(|f| f.0.clone()).or_else(|| refuted.map(|f| format!("the certificate fails: {f}"))),
            cost: sol.cost,
            penalized_cost: sol.penalized_cost(),
            penalty_integral: sol.penalty_integral,
            initial_time: sol.initial_time,
            final_time: sol.final_time,
            parameters: sol.param_names.iter().cloned().zip(sol.parameters.iter().copied()).collect(),
            boundary_multipliers: sol.boundary_multipliers.iter().map(|m| (m.name.clone(), m.value)).collect(),
            max_violation: sol.max_violation(),
            constraints: sol
                .constraints
                .iter()
                .map(|c| ConstraintSummary {
                    name: c.name.clone(),
                    kind: kind_name(c.kind),
                    max_violation: c.max_violation,
                    max_value: c.max_value,
                    active_arcs: c.active_arcs.iter().map(|&(a, b)| [a, b]).collect(),
                })
                .collect(),
            c: sol.c,
            schedule: run.schedule.clone(),
            homotopy_steps: run.steps.len(),
            homotopy_attempts: run.attempts,
            reached: failure.map(|f| f.1),
            mesh_nodes: sol.nodes,
            bc_residual: sol.bc_residual,
            max_residual: sol.max_residual,
            jumps: sol.jumps.clone(),
            wall_time_s,
            scop: None,
            regularization: run.regularization.as_ref().map(RegularizationSummary::new),
            designed_continuation: run.designed.as_ref().map(DesignedSummary::new),
            rewrites: run.rewrites.iter().map(ToString::to_string).collect(),
            retried: run.retried.clone(),
            certificate: sol.certificate.as_ref().map(CertificateSummary::new),
            warm_start: run.warm_start.as_ref().map(super::guess::WarmStartSummary::new),
        }
    }
}

/// `summary.json`'s `certificate`: the first-order checks of the final solution
/// (`indirect::certificate`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CertificateSummary {
    /// Whether every check holds.
    pub holds: bool,
    /// `max (H(u*) - min_grid H) / (1 + |H|)` over the nodes.
    pub minimum_gap: f64,
    /// Where it is largest (physical `t`).
    pub minimum_gap_t: Option<f64>,
    /// The most negative multiplier relative to `1 + max |mu|`.
    pub min_multiplier: f64,
    /// `max |H - mean H| / (1 + |mean H|)` (autonomous problems only).
    pub hamiltonian_variation: Option<f64>,
    /// The failed check, in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

impl CertificateSummary {
    fn new(c: &Certificate) -> Self {
        CertificateSummary {
            holds: c.failure.is_none(),
            minimum_gap: c.minimum_gap,
            minimum_gap_t: c.minimum_gap_at.as_ref().map(|a| a.0),
            min_multiplier: c.min_multiplier,
            hamiltonian_variation: c.hamiltonian_variation,
            failure: c.failure.as_ref().map(ToString::to_string),
        }
    }
}

/// The table of `solution.csv`: `t`, states, controls, `lambda_<state>`, the multipliers
/// (`mu[<constraint>]`, named as in [`OcpSolution::multiplier_names`]), `H`, one row per
/// mesh node.
#[must_use]
pub fn solution_table(sol: &OcpSolution) -> Table {
    let mut cols = vec![TIME.to_owned()];
    cols.extend(sol.state_names.iter().cloned());
    cols.extend(sol.control_names.iter().cloned());
    cols.extend(sol.state_names.iter().map(|s| format!("lambda_{s}")));
    cols.extend(sol.multiplier_names.iter().cloned());
    cols.push("H".into());
    let mut table = Table::new(cols);
    for k in 0..sol.t.len() {
        let mut row = vec![sol.t[k]];
        row.extend(&sol.states[k]);
        row.extend(&sol.controls[k]);
        row.extend(&sol.costates[k]);
        row.extend(&sol.multipliers[k]);
        row.push(sol.hamiltonian[k]);
        table.push(row);
    }
    table
}

#[cfg(feature = "plot")]
/// Which side of a bound a state lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Below,
    Above,
}

#[cfg(feature = "plot")]
/// Bounds `x_i <= v` / `x_i >= v` read from the state constraints `g <= 0` that are affine
/// in exactly one state (`g = a (x_i - v)`, tested by evaluating `g` at `0`, `e_i`, `2 e_i`
/// with the constants, `c = 1`, `t = t0`): `(state index, v, side)`.
fn state_bounds(ocp: &Ocp) -> Vec<(usize, f64, Side)> {
    let n = ocp.states.len();
    let t0 = ocp.horizon.t0;
    let eval_at = |g: &crate::expr::Expr, x: &[f64]| {
        g.eval(&|name: &str| {
            if let Some(i) = ocp.states.iter().position(|s| s.name == name) {
                return Some(x[i]);
            }
            match name {
                HOMOTOPY => Some(1.0),
                TIME => Some(t0),
                _ => ocp.constants.iter().find(|c| c.name == name).map(|c| c.value),
            }
        })
        .ok()
    };
    let mut out = Vec::new();
    for sc in &ocp.state_constraints {
        let Some(g0) = eval_at(&sc.g, &vec![0.0; n]) else { continue };
        let slopes: Vec<Option<f64>> = (0..n)
            .map(|i| {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                eval_at(&sc.g, &e).map(|v| v - g0)
            })
            .collect();
        let moving: Vec<usize> = (0..n).filter(|&i| slopes[i].is_none_or(|a| a != 0.0)).collect();
        let [i] = moving[..] else { continue };
        let Some(a) = slopes[i] else { continue };
        let mut e2 = vec![0.0; n];
        e2[i] = 2.0;
        let affine = eval_at(&sc.g, &e2).is_some_and(|v| ((v - g0) - 2.0 * a).abs() <= 1e-12 * a.abs().max(1.0));
        if affine {
            out.push((i, -g0 / a, if a > 0.0 { Side::Below } else { Side::Above }));
        }
    }
    out
}

#[cfg(feature = "plot")]
fn bound_label(name: &str, v: f64, side: Side) -> String {
    let rel = if side == Side::Below { "<=" } else { ">=" };
    format!("{name} {rel} {v}")
}

#[cfg(feature = "plot")]
fn column(rows: &[Vec<f64>], i: usize) -> Vec<f64> {
    rows.iter().map(|r| r.get(i).copied().unwrap_or(f64::NAN)).collect()
}

#[cfg(feature = "plot")]
/// One panel per column `i < count` of `pick(solution)`: the intermediate solutions grey,
/// the final one coloured, bounds from `bounds(i)`.
fn panels(
    fin: &OcpSolution,
    inter: &[&OcpSolution],
    names: &[String],
    pick: &dyn Fn(&OcpSolution) -> &[Vec<f64>],
    bounds: &dyn Fn(usize) -> Vec<(f64, String)>,
    y_prefix: &str,
) -> Vec<Panel> {
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut curves: Vec<Curve> = inter
                .iter()
                .map(|s| Curve {
                    x: s.t.clone(),
                    y: column(pick(s), i),
                    label: String::new(),
                    role: CurveRole::Intermediate,
                })
                .collect();
            curves.push(Curve {
                x: fin.t.clone(),
                y: column(pick(fin), i),
                label: format!("{y_prefix}{name}"),
                role: CurveRole::Final,
            });
            Panel {
                title: format!("{y_prefix}{name}(t)"),
                x_label: "t".into(),
                y_label: format!("{y_prefix}{name}"),
                curves,
                bounds: bounds(i),
            }
        })
        .collect()
}

#[cfg(feature = "plot")]
/// Writes states.svg, controls.svg, costates.svg and phase.svg into `dir`; returns the paths
/// of those written. A plot with no finite value to draw (a run that failed before any step
/// converged reports a solution of NaN) is left out, so that the run's own message is what
/// the user sees.
///
/// # Errors
/// [`SolveReportError::Plot`] when a plot cannot be drawn.
pub(crate) fn write_solve_plots(
    dir: &Path,
    ocp: &Ocp,
    fin: &OcpSolution,
    inter: &[&OcpSolution],
) -> Result<Vec<PathBuf>, SolveReportError> {
    let sb = state_bounds(ocp);
    let grey_note = if inter.is_empty() {
        String::new()
    } else {
        format!(" (grey: {} intermediate homotopy solutions)", inter.len())
    };
    let mut paths = Vec::new();
    let state_panels = panels(
        fin,
        inter,
        &fin.state_names,
        &|s| &s.states,
        &|i| {
            sb.iter().filter(|b| b.0 == i).map(|&(_, v, side)| (v, bound_label(&fin.state_names[i], v, side))).collect()
        },
        "",
    );
    let p = dir.join("states.svg");
    keep_drawn(write_panels(&p, &format!("{}: states{grey_note}", ocp.name), &state_panels), p, &mut paths)?;
    if !fin.control_names.is_empty() {
        let control_panels = panels(
            fin,
            inter,
            &fin.control_names,
            &|s| &s.controls,
            &|j| {
                let Some(u) = ocp.controls.get(j) else { return Vec::new() };
                [(&u.lower, Side::Above), (&u.upper, Side::Below)]
                    .into_iter()
                    .filter_map(|(b, side)| {
                        let v = b.as_ref().and_then(|e| ocp.eval_value(e, 1.0).ok())?;
                        Some((v, bound_label(&u.name, v, side)))
                    })
                    .collect()
            },
            "",
        );
        let p = dir.join("controls.svg");
        keep_drawn(write_panels(&p, &format!("{}: controls{grey_note}", ocp.name), &control_panels), p, &mut paths)?;
    }
    let costate_panels = panels(fin, inter, &fin.state_names, &|s| &s.costates, &|_| Vec::new(), "lambda_");
    let p = dir.join("costates.svg");
    keep_drawn(write_panels(&p, &format!("{}: costates{grey_note}", ocp.name), &costate_panels), p, &mut paths)?;
    if fin.state_names.len() >= 2 {
        let p = dir.join("phase.svg");
        keep_drawn(write_phase(&p, ocp, fin, inter, &sb), p, &mut paths)?;
    }
    Ok(paths)
}

#[cfg(feature = "plot")]
/// Adds `path` to `paths` if its plot was drawn; a plot without finite data is skipped (and
/// a file of that name from an earlier run removed).
fn keep_drawn<E: Into<SolveReportError>>(
    drawn: Result<(), E>,
    path: PathBuf,
    paths: &mut Vec<PathBuf>,
) -> Result<(), SolveReportError> {
    match drawn.map_err(Into::into) {
        Ok(()) => {
            paths.push(path);
            Ok(())
        }
        Err(SolveReportError::Plot(PlotError::Empty { .. })) => {
            // No stale plot of an earlier run in its place.
            let _ = std::fs::remove_file(&path);
            Ok(())
        }
        Err(e) => Err(e),
    }
}

#[cfg(feature = "plot")]
/// The phase portrait `x2` against `x1` (the first two states), with the bounds on either
/// as dashed lines (vertical for `x1`, horizontal for `x2`) and the start and end points.
fn write_phase(
    path: &Path,
    ocp: &Ocp,
    fin: &OcpSolution,
    inter: &[&OcpSolution],
    bounds: &[(usize, f64, Side)],
) -> Result<(), SolveReportError> {
    let shown = path.display().to_string();
    let err = |e: &dyn std::fmt::Display| PlotError::Draw { path: shown.clone(), message: e.to_string() };
    let pts = |s: &OcpSolution| -> Vec<(f64, f64)> {
        s.states.iter().map(|r| (r[0], r[1])).filter(|(a, b)| a.is_finite() && b.is_finite()).collect()
    };
    let fin_pts = pts(fin);
    if fin_pts.is_empty() {
        return Err(PlotError::Empty { path: shown }.into());
    }
    let mut all: Vec<(f64, f64)> = fin_pts.clone();
    for s in inter {
        all.extend(pts(s));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (a, b) in &all {
        x0 = x0.min(*a);
        x1 = x1.max(*a);
        y0 = y0.min(*b);
        y1 = y1.max(*b);
    }
    for &(i, v, _) in bounds {
        if i == 0 {
            x0 = x0.min(v);
            x1 = x1.max(v);
        } else if i == 1 {
            y0 = y0.min(v);
            y1 = y1.max(v);
        }
    }
    let pad = |lo: f64, hi: f64| {
        let w = (hi - lo).max(1e-9);
        (lo - PHASE_PADDING * w, hi + PHASE_PADDING * w)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let (n1, n2) = (&fin.state_names[0], &fin.state_names[1]);
    // In quarter pixels with the legend in a column beside the plot, as report::plot draws.
    let mut entries: Vec<LegendEntry> = bounds
        .iter()
        .filter(|(i, _, _)| *i < 2)
        .map(|&(i, v, side)| LegendEntry { sample: Sample::Dashed(BOUND_COLOUR), label: bound_label(&fin.state_names[i], v, side) })
        .collect();
    entries.push(LegendEntry { sample: Sample::Line(FINAL_COLOUR, 2), label: format!("optimal ({n1}, {n2})") });
    let size = (px(PHASE_SIZE.0), px(PHASE_SIZE.1));
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (plot_area, legend_area) = root.split_horizontally(size.0 - legend_column_width(&entries, size.0));
        let title = format!("{}: phase portrait {n2} vs {n1}", ocp.name);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(px(16))
            .caption(title, ("sans-serif", px(20)))
            .x_label_area_size(px(44))
            .y_label_area_size(px(64))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        let mut mesh = chart.configure_mesh();
        super::plot::mesh_style(&mut mesh).x_desc(n1.as_str()).y_desc(n2.as_str());
        mesh.x_label_formatter(&|v| super::plot::tick_label(*v)).y_label_formatter(&|v| super::plot::tick_label(*v)).draw().map_err(|e| err(&e))?;
        for s in inter {
            chart.draw_series(LineSeries::new(pts(s), GREY.stroke_width(px(1)))).map_err(|e| err(&e))?;
        }
        let bstyle = BOUND_COLOUR.stroke_width(px(1));
        for &(i, v, _) in bounds {
            let line = match i {
                0 => vec![(v, y0), (v, y1)],
                1 => vec![(x0, v), (x1, v)],
                _ => continue,
            };
            chart.draw_series(DashedLineSeries::new(line, super::plot::pxi(6), super::plot::pxi(4), bstyle)).map_err(|e| err(&e))?;
        }
        chart.draw_series(LineSeries::new(fin_pts.clone(), FINAL_COLOUR.stroke_width(px(2)))).map_err(|e| err(&e))?;
        let ends = [(fin_pts[0], "start"), (fin_pts[fin_pts.len() - 1], "end")];
        for (p, name) in ends {
            chart.draw_series(std::iter::once(Circle::new(p, px(4), FINAL_COLOUR.filled()))).map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(Text::new(format!(" {name}"), p, ("sans-serif", px(13)))))
                .map_err(|e| err(&e))?;
        }
        draw_legend_column(&legend_area, &entries).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(declare_pixel_size(path, size).map_err(|e| err(&e))?)
}

/// File name of converged step `k` in `homotopy/`: `step_<k>_<parameter>_<value>.csv`.
#[must_use]
pub(crate) fn step_file_name(k: usize, parameter: &str, value: f64) -> String {
    format!("step_{k:03}_{parameter}_{value:.6e}.csv")
}

/// Writes the whole output folder of a run into `dir` (created if needed): summary.json,
/// solution.csv, homotopy/ (one CSV per converged step and the index steps.csv) and the
/// plots. On a failed run the reported solution is the last converged one. Returns the
/// summary and the written paths.
///
/// # Errors
/// [`SolveReportError`].
pub fn write_solve_outputs(
    dir: &Path,
    ocp: &Ocp,
    run: &OcpRun,
    wall_time_s: f64,
) -> Result<(SolveSummary, Vec<PathBuf>), SolveReportError> {
    let Some(sol) = run.solution.as_ref() else {
        return Err(SolveReportError::NoSolution(no_solution_reason(&run.status, ocp)));
    };
    let summary = SolveSummary::new(ocp, run, sol, wall_time_s);
    let paths = write_folder(dir, ocp, run, sol, &summary)?;
    Ok((summary, paths))
}

/// `summary.json` of a run that produced no solution at all (refused, or no step
/// converged): it replaces the earlier run's results, so nothing stale is left.
#[derive(Debug, Clone, Serialize)]
pub struct FailureSummary {
    /// The problem's name.
    pub problem: String,
    /// Always `failed`.
    pub status: &'static str,
    /// Why (the error message).
    pub message: String,
    /// Wall time until the failure, seconds.
    pub wall_time_s: f64,
}

impl FailureSummary {
    /// The summary of a failed run of `problem`.
    #[must_use]
    pub fn new(problem: &str, message: &str, wall_time_s: f64) -> Self {
        FailureSummary {
            problem: problem.to_owned(),
            status: "failed",
            message: message.to_owned(),
            wall_time_s,
        }
    }
}

/// Writes `dir/summary.json` of a failed run; returns its path.
///
/// # Errors
/// [`SolveReportError::Io`].
pub fn write_failure_summary(dir: &Path, summary: &FailureSummary) -> Result<PathBuf, SolveReportError> {
    let p = dir.join("summary.json");
    write_json(&p, summary).map_err(|source| SolveReportError::Io { path: p.display().to_string(), source })?;
    Ok(p)
}

/// Why a run has no solution at all: the stage, value and BVP status of the failed step,
/// with where (t and the variable) for a non-finite value.
pub fn no_solution_reason(status: &RunStatus, ocp: &Ocp) -> String {
    match status {
        RunStatus::Stopped { stage, parameter, failed_at, status, diagnostic, .. } => {
            let mut names: Vec<String> = ocp.states.iter().map(|s| s.name.clone()).collect();
            names.extend(ocp.states.iter().map(|s| format!("lambda_{}", s.name)));
            let detail = match status {
                crate::bvp::BvpStatus::NonFinite { .. } => format!(": {}", bvp_status_message(status, &names)),
                _ => String::new(),
            };
            format!(
                "stage {stage} in `{parameter}` failed at {parameter} = {failed_at} with {}{detail}{}",
                bvp_status_name(status),
                diagnostic.as_ref().map_or_else(String::new, |d| format!(" ({d})"))
            )
        }
        RunStatus::Solved => "the run kept no solution".to_owned(),
    }
}

/// Stable name of a SCOP status in `summary.json`.
fn scop_status_name(status: &ScopStatus) -> &'static str {
    match status {
        ScopStatus::Feasible => "feasible",
        ScopStatus::MaxIterations => "max_iterations",
        ScopStatus::Stalled => "stalled",
        ScopStatus::UnconstrainedStopped(_) => "unconstrained_stopped",
        ScopStatus::Failed { .. } => "failed",
    }
}

/// The run and summary.json of a SCOP solve (status `converged` when feasible, else its
/// `scop_*` status with the reason), with its `scop` section.
///
/// # Errors
/// [`SolveReportError::NoSolution`] when even the unconstrained first solve found none.
pub fn scop_summary(ocp: &Ocp, scop: &ScopRun, tol: f64, wall_time_s: f64) -> Result<(OcpRun, SolveSummary), SolveReportError> {
    let run = OcpRun {
        status: match &scop.status {
            ScopStatus::UnconstrainedStopped(s) => s.clone(),
            _ => RunStatus::Solved,
        },
        solution: scop.solution.clone(),
        steps: Vec::new(),
        schedule: None,
        stop: None,
        attempts: 0,
        regularization: None,
        designed: None,
        rewrites: Vec::new(),
        retried: Vec::new(),
        warm_start: None,
    };
    let Some(sol) = run.solution.as_ref() else {
        let why = match &scop.status {
            ScopStatus::UnconstrainedStopped(s) => no_solution_reason(s, ocp),
            other => scop_status_name(other).to_owned(),
        };
        return Err(SolveReportError::NoSolution(format!("SCOP step 1 (the problem without its SCOP constraints): {why}")));
    };
    let mut summary = SolveSummary::new(ocp, &run, sol, wall_time_s);
    let history: Vec<String> = scop.violation_history.iter().map(|v| format!("{v:.3e}")).collect();
    let (status, message) = match &scop.status {
        ScopStatus::Feasible => ("converged", None),
        ScopStatus::MaxIterations => (
            "scop_max_iterations",
            Some(format!("SCOP reached its iteration limit still violated (max g history {})", history.join(", "))),
        ),
        ScopStatus::Stalled => (
            "scop_stalled",
            Some(format!(
                "SCOP stalled: every violation lies next to an existing point (max g history {})",
                history.join(", ")
            )),
        ),
        ScopStatus::Failed { iteration, status, diagnostic } => (
            "scop_failed",
            Some(format!(
                "the SCOP re-solve of iteration {iteration} failed with {}{}; reported: the last good solution",
                bvp_status_name(status),
                diagnostic.as_ref().map_or_else(String::new, |d| format!(" ({d})"))
            )),
        ),
        ScopStatus::UnconstrainedStopped(_) => (
            "scop_unconstrained_stopped",
            Some(format!(
                "SCOP step 1 (the problem without its SCOP constraints) did not reach c = 1: {:?}",
                run.status
            )),
        ),
    };
    summary.status = status;
    summary.message = message;
    let solves: usize = scop.iterations.iter().map(|i| i.solves).sum();
    summary.homotopy_steps = scop.unconstrained_steps + solves;
    summary.homotopy_attempts = summary.homotopy_steps;
    summary.scop = Some(ScopSummary {
        status: scop_status_name(&scop.status),
        tol,
        iterations: scop.iterations.len(),
        points: scop.points.clone(),
        point_constraints: scop
            .point_constraint
            .iter()
            .map(|&j| scop.constraint_names.get(j).cloned().unwrap_or_default())
            .collect(),
        nu: scop.nu.clone(),
        violation_history: scop.violation_history.clone(),
        unconstrained_steps: scop.unconstrained_steps,
    });
    Ok((run, summary))
}

/// The output folder of a SCOP run (state constraints with `method = "scop"`), the same
/// files as [`write_solve_outputs`]: `status` is `converged` when SCOP ended feasible
/// (`max g <= tol` on every SCOP constraint), else `scop_<status>` with a `message`;
/// `homotopy_steps` counts the unconstrained continuation steps and the BVP solves of every
/// iteration (as `compare`), `homotopy/` is empty (SCOP keeps no intermediate solutions),
/// and `scop` holds the points, multipliers and violation history.
///
/// # Errors
/// [`SolveReportError`].
pub fn write_scop_outputs(
    dir: &Path,
    ocp: &Ocp,
    scop: &ScopRun,
    tol: f64,
    wall_time_s: f64,
) -> Result<(SolveSummary, Vec<PathBuf>), SolveReportError> {
    let (run, summary) = scop_summary(ocp, scop, tol, wall_time_s)?;
    let Some(sol) = run.solution.as_ref() else {
        return Err(SolveReportError::NoSolution("SCOP returned no solution".into()));
    };
    let paths = write_folder(dir, ocp, &run, sol, &summary)?;
    Ok((summary, paths))
}

/// Writes summary.json, solution.csv, homotopy/ and the plots of `run` (reported solution
/// `sol`) into `dir`; returns the paths.
#[cfg_attr(not(feature = "plot"), allow(unused_variables))]
fn write_folder(
    dir: &Path,
    ocp: &Ocp,
    run: &OcpRun,
    sol: &OcpSolution,
    summary: &SolveSummary,
) -> Result<Vec<PathBuf>, SolveReportError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| SolveReportError::Io { path, source }
    };
    let hdir = dir.join("homotopy");
    std::fs::create_dir_all(&hdir).map_err(io(&hdir))?;
    let mut paths = Vec::new();
    let p = dir.join("summary.json");
    write_json(&p, summary).map_err(io(&p))?;
    paths.push(p);
    let p = dir.join("solution.csv");
    solution_table(sol).write_file(&p).map_err(io(&p))?;
    paths.push(p);
    // Old step files of an earlier run would mislead: replace the folder's CSVs.
    if let Ok(entries) = std::fs::read_dir(&hdir) {
        for e in entries.flatten() {
            if e.path().extension().is_some_and(|x| x == "csv") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let mut index = Table::new(
        ["step", "stage", "value", "cost", "nodes", "newton_iterations"].iter().map(|s| (*s).to_owned()).collect(),
    );
    for (k, s) in run.steps.iter().enumerate() {
        let p = hdir.join(step_file_name(k, &s.parameter, s.value));
        solution_table(&s.solution).write_file(&p).map_err(io(&p))?;
        index.push(vec![
            k as f64,
            s.stage as f64,
            s.value,
            s.solution.cost,
            s.solution.nodes as f64,
            s.solution.stats.newton_iterations as f64,
        ]);
    }
    let p = hdir.join("steps.csv");
    index.write_file(&p).map_err(io(&p))?;
    paths.push(hdir);
    #[cfg(feature = "plot")]
    {
        // Grey curves: every converged step but the reported one.
        let n_inter = run.steps.len().saturating_sub(1);
        let inter: Vec<&OcpSolution> = run.steps[..n_inter].iter().map(|s| &s.solution).collect();
        paths.extend(write_solve_plots(dir, ocp, sol, &inter)?);
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_file_names_sort_and_name_the_value() {
        assert_eq!(step_file_name(3, "c", 0.25), "step_003_c_2.500000e-1.csv");
        assert_eq!(step_file_name(12, "dt", 0.001), "step_012_dt_1.000000e-3.csv");
    }
}
