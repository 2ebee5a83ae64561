//! `compare.json` and the comparison plots of `pontryagin compare`: every state-constraint
//! method on the same problem (the paper's sec. 4.3, Figs 6 and 7).
//!
//! All methods are measured the same way, on their states as functions of time
//! (`x(t)`: the indirect collocation interpolant, or the direct solution's interpolant):
//! the state-constraint violation is `max(0, max_t g(x(t), b, t))` on
//! [`VIOLATION_SAMPLES`] equally spaced times, and the squared difference to the direct
//! solution is `int |x(t) - x_direct(t)|^2 dt` (the paper's Fig. 7).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::plot::{write_panels, Curve, CurveRole, Panel, PlotError};
use crate::expr::Expr;
use crate::ocp::{Ocp, FINAL_TIME, HOMOTOPY, INITIAL_TIME, TIME};

/// Equally spaced times on which the state-constraint violation is measured (`2^14`
/// intervals: on one_link's 2 s a step of 1.2e-4 s, below the smallest mesh step the
/// indirect solutions use near the constraint).
pub const VIOLATION_SAMPLES: usize = 16_385;

/// Samples of the plotted curves.
pub const PLOT_SAMPLES: usize = 2_001;

/// Floor of the log10 squared-difference plot, relative to the largest value plotted (8
/// decades, as the `verify` plot).
const LOG_PLOT_FLOOR: f64 = 1e-8;

/// The `g(t)` panel shows `g > -window`, `window = G_WINDOW_FACTOR * max_m |max g_m|`
/// clamped to `[G_WINDOW_MIN, G_WINDOW_MAX]`: wide enough to show every method's
/// violation or offset, narrow enough to resolve them (one_link: 0.01).
const G_WINDOW_FACTOR: f64 = 3.0;
const G_WINDOW_MIN: f64 = 2e-3;
const G_WINDOW_MAX: f64 = 0.05;

/// A method of `pontryagin compare`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CompareMethod {
    /// The state constraints by FDA (eq 25) with the problem's continuation.
    Fda,
    /// Exponential penalty `exp(g / (1 - c + eps))` in `L` (eq 33), continued in `c`.
    Penalty,
    /// Sequential constraint-free OCPs with interior point conditions.
    Scop,
    /// Direct collocation + IPOPT.
    Direct,
}

impl CompareMethod {
    /// Lowercase name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            CompareMethod::Fda => "fda",
            CompareMethod::Penalty => "penalty",
            CompareMethod::Scop => "scop",
            CompareMethod::Direct => "direct",
        }
    }
}

/// How one method's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RowStatus {
    /// Converged to its answer (SCOP: feasible within its tolerance).
    Solved,
    /// Stopped early; the row reports the last good solution.
    Stopped,
    /// No solution at all.
    Failed,
    /// The method is not available in this build (direct without the `ipopt` feature).
    Unavailable,
}

/// One row of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodRow {
    /// The state-constraint method of this row.
    pub method: CompareMethod,
    /// How its run ended; the measures below are of its last good solution.
    pub status: RowStatus,
    /// Details (the stop reason, the penalty eps, SCOP points, ...).
    pub message: String,
    /// The problem's cost `J` at this solution (the penalty term excluded).
    pub cost: Option<f64>,
    /// `max(0, max g)` over all state constraints, measured as in the module doc.
    pub max_violation: Option<f64>,
    /// `max g` itself: negative when the solution stays off the bound (the penalty's
    /// offset), positive when it violates it.
    pub max_g: Option<f64>,
    /// Converged continuation steps (SCOP: of the unconstrained solve, plus its BVP solves).
    pub homotopy_steps: Option<usize>,
    /// SCOP iterations (interior point sets tried).
    pub scop_iterations: Option<usize>,
    /// Mesh nodes of the final solution (direct: collocation points).
    pub nodes: Option<usize>,
    /// Wall time of the method's whole run, in seconds.
    pub wall_time_s: f64,
    /// `cost - cost_direct`.
    pub cost_minus_direct: Option<f64>,
    /// `int |x - x_direct|^2 dt`.
    pub sq_error_to_direct: Option<f64>,
}

/// `compare.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareSummary {
    /// The problem's name (`Ocp::name`).
    pub problem: String,
    /// Intervals of the direct solve.
    pub direct_intervals: usize,
    /// One row per method, in the order requested.
    pub rows: Vec<MethodRow>,
}

/// A solution as states over time, for measuring and plotting.
pub struct Trajectory<'a> {
    /// The method that produced it (`Direct` is the reference of the difference plot).
    pub method: CompareMethod,
    /// Legend label.
    pub label: String,
    /// `x(t)` (the user's states).
    pub states: &'a dyn Fn(f64) -> Vec<f64>,
    /// The user's parameters.
    pub parameters: Vec<f64>,
}

/// Errors of the comparison measures and plots.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A state constraint's `g` does not evaluate on a trajectory (e.g. a NaN state).
    #[error("state constraint `{name}` does not evaluate at t = {t}: {reason}")]
    Eval {
        /// The constraint's name.
        name: String,
        /// The sample time.
        t: f64,
        /// Why it did not evaluate.
        reason: String,
    },
    /// A comparison plot could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Value of `e` at time `t` with states `x` (the symbols of `ocp`; `c = 1`).
fn eval_at(ocp: &Ocp, e: &Expr, t: f64, x: &[f64], params: &[f64], tf: f64) -> Result<f64, String> {
    let lookup = |name: &str| -> Option<f64> {
        if let Some(i) = ocp.states.iter().position(|s| s.name == name) {
            return x.get(i).copied();
        }
        if let Some(j) = ocp.parameters.iter().position(|s| s.name == name) {
            return params.get(j).copied();
        }
        match name {
            TIME => Some(t),
            HOMOTOPY => Some(1.0),
            INITIAL_TIME => Some(ocp.horizon.t0),
            FINAL_TIME => Some(tf),
            _ => ocp.constant_value(name),
        }
    };
    e.eval(&lookup).map_err(|err| err.to_string())
}

/// `max g` over the state constraints of `ocp`, on [`VIOLATION_SAMPLES`] times in
/// `[t0, tf]` (the violation is `max(0, this)`); `-inf` without state constraints.
///
/// # Errors
/// [`CompareError::Eval`].
pub fn state_max_g(ocp: &Ocp, traj: &Trajectory<'_>, tf: f64) -> Result<f64, CompareError> {
    Ok(state_max_g_each(ocp, traj, tf)?.into_iter().fold(f64::NEG_INFINITY, f64::max))
}

/// `max_t g_j` of each state constraint `j` of `ocp` (in file order), on
/// [`VIOLATION_SAMPLES`] times in `[t0, tf]`.
///
/// # Errors
/// [`CompareError::Eval`].
pub fn state_max_g_each(ocp: &Ocp, traj: &Trajectory<'_>, tf: f64) -> Result<Vec<f64>, CompareError> {
    let t0 = ocp.horizon.t0;
    let mut worst = vec![f64::NEG_INFINITY; ocp.state_constraints.len()];
    for k in 0..VIOLATION_SAMPLES {
        let t = t0 + (tf - t0) * k as f64 / (VIOLATION_SAMPLES - 1) as f64;
        let x = (traj.states)(t);
        for (w, sc) in worst.iter_mut().zip(&ocp.state_constraints) {
            let g = eval_at(ocp, &sc.g, t, &x, &traj.parameters, tf).map_err(|reason| CompareError::Eval {
                name: sc.name.clone(),
                t,
                reason,
            })?;
            *w = w.max(g);
        }
    }
    Ok(worst)
}

/// The phase-plane axes `(x index, y index)` and the bound line: a state constraint on a
/// single state goes on the y axis, with its bound `g = 0` (for `g` linear in that state).
fn phase_axes(ocp: &Ocp) -> (usize, usize, Option<(f64, String)>) {
    let n = ocp.states.len();
    let default = (0, 1.min(n - 1), None);
    let Some(sc) = ocp.state_constraints.first() else {
        return default;
    };
    let used: Vec<usize> = (0..n)
        .filter(|&i| sc.g.depends_on(&Expr::symbol(&ocp.states[i].name)))
        .collect();
    let [i] = used[..] else { return default };
    let other = if i == 0 { 1.min(n - 1) } else { 0 };
    let g_of = |v: f64| {
        let mut x = vec![0.0; n];
        x[i] = v;
        eval_at(ocp, &sc.g, ocp.horizon.t0, &x, &[], ocp.horizon.t0)
    };
    let bound = match (g_of(0.0), g_of(1.0), g_of(2.0)) {
        (Ok(g0), Ok(g1), Ok(g2)) if (g2 - 2.0 * g1 + g0).abs() < 1e-12 && g1 != g0 => {
            // Rounded to 12 digits for the label (-0.4, not -0.4000000000000001).
            let b = -g0 / (g1 - g0);
            let shown = (b * 1e12).round() / 1e12;
            Some((b, format!("{} bound {shown}", sc.name)))
        }
        _ => None,
    };
    (other, i, bound)
}

/// Writes `compare_phase.svg` (the phase trajectories of all methods, the paper's Fig. 6,
/// and the state constraint `g(t)` of each near the bound) and, if a direct trajectory is
/// given, `compare_sq_error.svg` (`log10 |x - x_direct|^2` of each over time, Fig. 7).
///
/// # Errors
/// [`CompareError`].
pub fn write_compare_plots(
    dir: &Path,
    ocp: &Ocp,
    trajs: &[Trajectory<'_>],
    tf: f64,
) -> Result<Vec<PathBuf>, CompareError> {
    if trajs.is_empty() {
        return Ok(Vec::new());
    }
    let t0 = ocp.horizon.t0;
    let ts: Vec<f64> = (0..PLOT_SAMPLES)
        .map(|k| t0 + (tf - t0) * k as f64 / (PLOT_SAMPLES - 1) as f64)
        .collect();
    let (ix, iy, bound) = phase_axes(ocp);
    // The direct solution (the reference) last, so that each indirect method has the same
    // colour in both figures (the difference figure has no direct curve).
    let mut order: Vec<&Trajectory<'_>> = trajs.iter().filter(|t| t.method != CompareMethod::Direct).collect();
    order.extend(trajs.iter().filter(|t| t.method == CompareMethod::Direct));
    let trajs = order;
    let xs: Vec<Vec<Vec<f64>>> = trajs
        .iter()
        .map(|tr| ts.iter().map(|&t| (tr.states)(t)).collect())
        .collect();
    let phase = Panel {
        title: format!(
            "phase trajectories ({} vs {})",
            ocp.states[iy].name, ocp.states[ix].name
        ),
        x_label: ocp.states[ix].name.clone(),
        y_label: ocp.states[iy].name.clone(),
        curves: trajs
            .iter()
            .zip(&xs)
            .map(|(tr, x)| Curve {
                x: x.iter().map(|v| v[ix]).collect(),
                y: x.iter().map(|v| v[iy]).collect(),
                label: tr.label.clone(),
                role: CurveRole::Final,
            })
            .collect(),
        bounds: bound.clone().into_iter().collect(),
    };
    let mut panels = vec![phase];
    // g(t) of each method where it is within `window` of the bound.
    if let Some(sc) = ocp.state_constraints.first() {
        let gs: Vec<Vec<f64>> = trajs
            .iter()
            .zip(&xs)
            .map(|(tr, x)| {
                ts.iter()
                    .zip(x)
                    .map(|(&t, v)| eval_at(ocp, &sc.g, t, v, &tr.parameters, tf).unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        // The window: a few times the largest |max g| of any method (violation or offset).
        let scale = gs
            .iter()
            .map(|g| {
                g.iter()
                    .copied()
                    .filter(|v| v.is_finite())
                    .fold(f64::NEG_INFINITY, f64::max)
                    .abs()
            })
            .filter(|v| v.is_finite())
            .fold(0.0_f64, f64::max);
        let window = (G_WINDOW_FACTOR * scale).clamp(G_WINDOW_MIN, G_WINDOW_MAX);
        let mut g_panel = Panel {
            title: format!(
                "state constraint g(t) of `{}` near the bound (g <= 0 feasible; shown where g > -{window:.3})",
                sc.name
            ),
            x_label: "t".into(),
            y_label: "g".into(),
            curves: Vec::new(),
            bounds: vec![(0.0, "g = 0".into())],
        };
        for (tr, g) in trajs.iter().zip(gs) {
            g_panel.curves.push(Curve {
                x: ts.clone(),
                y: g.into_iter().map(|v| if v > -window { v } else { f64::NAN }).collect(),
                label: tr.label.clone(),
                role: CurveRole::Final,
            });
        }
        panels.push(g_panel);
    }
    let phase_path = dir.join("compare_phase.svg");
    write_panels(
        &phase_path,
        &format!("{}: state-constraint methods (paper Fig. 6)", ocp.name),
        &panels,
    )?;
    let mut out = vec![phase_path];

    let Some(d) = trajs.iter().position(|t| t.method == CompareMethod::Direct) else {
        return Ok(out);
    };
    let errs: Vec<(usize, Vec<f64>)> = (0..trajs.len())
        .filter(|&k| k != d)
        .map(|k| {
            let e = xs[k]
                .iter()
                .zip(&xs[d])
                .map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum())
                .collect();
            (k, e)
        })
        .collect();
    let peak = errs
        .iter()
        .flat_map(|(_, e)| e.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max);
    if peak > 0.0 {
        let panel = Panel {
            title: "log10 of the squared state difference to the direct solution, |x(t) - x_direct(t)|^2".into(),
            x_label: "t".into(),
            y_label: "log10 |dx|^2".into(),
            curves: errs
                .iter()
                .map(|(k, e)| Curve {
                    x: ts.clone(),
                    y: e.iter().map(|v| v.max(peak * LOG_PLOT_FLOOR).log10()).collect(),
                    label: trajs[*k].label.clone(),
                    role: CurveRole::Final,
                })
                .collect(),
            bounds: Vec::new(),
        };
        let err_path = dir.join("compare_sq_error.svg");
        write_panels(
            &err_path,
            &format!("{}: difference to the direct solution (paper Fig. 7)", ocp.name),
            &[panel],
        )?;
        out.push(err_path);
    }
    Ok(out)
}
