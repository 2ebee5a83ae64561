//! Solving a problem through the solver's exact rewrites ([`Ocp::prepare_plain`]: the
//! `abs(u)` split, relaxed degenerate end values) and mapping every solution back to the
//! stated problem's variables: `u = u_pos - u_neg` in the controls, the box rows of `u`
//! instead of those of the split parts, the relaxation's state and slack left out (and the
//! slack's `s^2 / 2` out of the cost), the integral constraint's report restored.

use super::pipeline::{solve_ocp, OcpRun, SolveObserver, SolveOcpError};
use super::settings::{ScheduleChoice, SolveSettings};
use super::solution::{ConstraintKind, ConstraintReport, OcpSolution};
use crate::ocp::{Ocp, PlainRewrite, PreparedOcp, Relation, RelaxedOrigin};

/// The rewritten problem when `solve_ocp` should solve `ocp` through its rewrites: with the
/// problem's default schedule and [`Ocp::prepare_plain`] applicable (no `[homotopy]`).
#[must_use]
pub(crate) fn prepare(ocp: &Ocp, schedule: &ScheduleChoice) -> Option<PreparedOcp> {
    (*schedule == ScheduleChoice::ProblemDefault).then(|| ocp.prepare_plain()).flatten()
}

/// Solves `prepared` (from [`prepare`] on `stated`) and maps the run back to `stated`,
/// recording the rewrites in [`OcpRun::rewrites`].
///
/// # Errors
/// As [`solve_ocp`].
pub(crate) fn solve_prepared(
    stated: &Ocp,
    prepared: &PreparedOcp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    observer: Option<&mut dyn SolveObserver>,
) -> Result<OcpRun, SolveOcpError> {
    let mut run = solve_ocp(&prepared.ocp, settings, schedule, observer)?;
    if let Some(s) = run.solution.as_mut() {
        map_solution(stated, &prepared.rewrites, s);
    }
    for step in &mut run.steps {
        map_solution(stated, &prepared.rewrites, &mut step.solution);
    }
    run.rewrites.clone_from(&prepared.rewrites);
    Ok(run)
}

/// Maps `sol`, a solution of the rewritten problem, back to `stated` (the rewrites undone
/// in reverse order).
pub(crate) fn map_solution(stated: &Ocp, rewrites: &[PlainRewrite], sol: &mut OcpSolution) {
    for rw in rewrites.iter().rev() {
        match rw {
            PlainRewrite::AbsSplit {
                control,
                index,
                positive,
                negative,
                ..
            } => merge_split(sol, *index, control, positive, negative),
            PlainRewrite::RelaxedEnd {
                origin,
                state,
                slack,
                value,
                ..
            } => {
                drop_slack(sol, slack);
                if let RelaxedOrigin::Integral { name, index } = origin {
                    let target = stated.eval_value(value, sol.c).unwrap_or(f64::NAN);
                    let relation = stated.integral_constraints.get(*index).map_or(Relation::Equal, |k| k.relation);
                    restore_integral(sol, state, name, *index, relation, target);
                }
            }
        }
    }
}

/// `u = u_pos - u_neg` at `index`; the reports and multipliers of `u_pos <= hi` and
/// `u_neg <= -lo` become those of `u <= hi` and `u >= lo`; the rows `u_pos >= 0`,
/// `u_neg >= 0` (no row of the stated problem) are left out.
fn merge_split(sol: &mut OcpSolution, index: usize, control: &str, positive: &str, negative: &str) {
    if sol.control_names.get(index).map(String::as_str) != Some(positive)
        || sol.control_names.get(index + 1).map(String::as_str) != Some(negative)
    {
        return;
    }
    sol.control_names.splice(index..index + 2, [control.to_owned()]);
    for row in &mut sol.controls {
        let u = row[index] - row[index + 1];
        row.splice(index..index + 2, [u]);
    }
    // The stated row a split part's row stands for: `None` for the rows at 0.
    let stated_row = |name: &str| -> Option<Option<(String, ConstraintKind)>> {
        let bound = |prefix: &str| name.strip_prefix(prefix).map(str::to_owned);
        if bound(&format!("{positive} >= ")).is_some() || bound(&format!("{negative} >= ")).is_some() {
            return Some(None);
        }
        if let Some(b) = bound(&format!("{positive} <= ")) {
            return Some(Some((format!("{control} <= {b}"), ConstraintKind::ControlUpper)));
        }
        if let Some(b) = bound(&format!("{negative} <= ")) {
            let lo = b.parse::<f64>().map_or_else(|_| format!("-({b})"), |v| (-v).to_string());
            return Some(Some((format!("{control} >= {lo}"), ConstraintKind::ControlLower)));
        }
        None
    };
    let mut kept = Vec::new();
    for mut c in std::mem::take(&mut sol.constraints) {
        match stated_row(&c.name) {
            Some(None) => continue,
            Some(Some((name, kind))) => {
                c.name = name;
                c.kind = kind;
            }
            None => {}
        }
        kept.push(c);
    }
    sol.constraints = kept;
    let mut keep = Vec::with_capacity(sol.multiplier_names.len());
    for name in &mut sol.multiplier_names {
        let inner = name.strip_prefix("mu[").and_then(|n| n.strip_suffix(']'));
        match inner.map(stated_row) {
            Some(Some(None)) => keep.push(false),
            Some(Some(Some((row, _)))) => {
                *name = format!("mu[{row}]");
                keep.push(true);
            }
            _ => keep.push(true),
        }
    }
    let mut it = keep.iter();
    sol.multiplier_names.retain(|_| *it.next().unwrap_or(&true));
    for row in &mut sol.multipliers {
        let mut it = keep.iter();
        row.retain(|_| *it.next().unwrap_or(&true));
    }
}

/// Leaves the slack parameter out, and its `s^2 / 2` out of the cost.
fn drop_slack(sol: &mut OcpSolution, slack: &str) {
    if let Some(j) = sol.param_names.iter().position(|n| n == slack) {
        sol.param_names.remove(j);
        if j < sol.parameters.len() {
            let s = sol.parameters.remove(j);
            sol.cost -= 0.5 * s * s;
        }
    }
}

/// Leaves the integral's state out and reports the integral constraint `name` (the
/// `index`-th of the stated problem) with `|x(tf) - target|` (an inequality: its excess).
fn restore_integral(sol: &mut OcpSolution, state: &str, name: &str, index: usize, relation: Relation, target: f64) {
    let Some(j) = sol.state_names.iter().position(|n| n == state) else { return };
    let excess = sol.states.last().map_or(f64::NAN, |x| relation.excess(x[j], target));
    sol.state_names.remove(j);
    for row in sol.states.iter_mut().chain(sol.costates.iter_mut()) {
        if j < row.len() {
            row.remove(j);
        }
    }
    let first = sol
        .constraints
        .iter()
        .position(|c| c.kind == ConstraintKind::Integral)
        .unwrap_or(sol.constraints.len());
    let at = (first + index).min(sol.constraints.len());
    sol.constraints.insert(
        at,
        ConstraintReport {
            name: name.to_owned(),
            kind: ConstraintKind::Integral,
            max_violation: excess.max(0.0),
            max_value: excess,
            active_arcs: Vec::new(),
        },
    );
}
