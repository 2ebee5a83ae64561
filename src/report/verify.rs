//! `pontryagin verify`: the indirect solution against a direct (NLP) solution of the same
//! problem (DESIGN.md 3.4, the paper's Fig. 7): `verify.json`, the squared state error
//! over time and the plots of both trajectories.

#[cfg(feature = "plot")]
use std::path::Path;

use serde::Serialize;

use crate::direct::{DirectSolution, NlpStatus, Scheme};
use crate::expr::EvalError;
use crate::indirect::OcpSolution;
use crate::ocp::{Ocp, FINAL_TIME, HOMOTOPY, INITIAL_TIME, TIME};

use super::csv::Table;
use super::plot::PlotError;
#[cfg(feature = "plot")]
use super::plot::{write_panels, Curve, CurveRole, Panel};

/// Samples per direct mesh interval of the squared-error curve that is plotted (the
/// integral itself is [`DirectSolution::trajectory_sq_error`]).
pub const ERROR_CURVE_SAMPLES_PER_INTERVAL: usize = 8;

#[cfg(feature = "plot")]
/// The log10 panel of `sq_error.svg` shows this many decades below the peak: values
/// below `peak * LOG_PLOT_FLOOR` (e.g. the exact zeros at fixed end points) are drawn at
/// that floor so they do not squash the axis.
pub(crate) const LOG_PLOT_FLOOR: f64 = 1e-8;

/// How the indirect run ended, as written in `verify.json` (`"solved"` / `"stopped"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IndirectOutcome {
    /// Every continuation stage reached its end.
    Solved,
    /// A stage stopped; the numbers are those of the last converged step.
    Stopped,
}

/// The contents of `verify.json`. Differences are direct minus indirect.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifySummary {
    /// Problem name.
    pub problem: String,
    /// How the indirect continuation ended.
    pub indirect_status: IndirectOutcome,
    /// The indirect outcome in words (the stop reason when stopped).
    pub indirect_message: String,
    /// Indirect cost `J` (Simpson on the fine grid).
    pub indirect_cost: f64,
    /// Mesh nodes of the indirect BVP solution.
    pub indirect_nodes: usize,
    /// Largest constraint violation of the indirect solution.
    pub indirect_max_violation: f64,
    /// Wall time of the whole indirect continuation, in seconds.
    pub indirect_wall_time_s: f64,
    /// IPOPT's status of the direct run.
    pub direct_status: NlpStatus,
    /// The NLP objective at the direct solution.
    pub direct_cost: f64,
    /// Largest NLP constraint or bound violation of the direct solution.
    pub direct_max_violation: f64,
    /// IPOPT iterations.
    pub direct_iterations: usize,
    /// Wall time of transcription and NLP solve, in seconds.
    pub direct_wall_time_s: f64,
    /// Collocation scheme of the direct transcription.
    pub scheme: Scheme,
    /// Number `N` of uniform direct mesh intervals.
    pub intervals: usize,
    /// Collocation points of the direct solution (nodes and midpoints).
    pub direct_points: usize,
    /// `direct_cost - indirect_cost`.
    pub cost_difference: f64,
    /// `int |x_direct(t) - x_indirect(t)|^2 dt` (the paper's Fig. 7).
    pub trajectory_sq_error: f64,
    /// `max_k max_i |x_direct(t_k) - x_indirect(t_k)|` over the error-curve samples.
    pub max_state_difference: f64,
    /// The indirect parameters by name.
    pub indirect_parameters: std::collections::BTreeMap<String, f64>,
    /// The direct parameters by name.
    pub direct_parameters: std::collections::BTreeMap<String, f64>,
    /// The indirect and the direct final time.
    pub final_times: [f64; 2],
    /// The direct cost on half the intervals (`None`: that solve failed).
    pub direct_coarse_cost: Option<f64>,
    /// The direct method's own mesh error, `|J_N - J_{N/2}|`.
    pub direct_mesh_error: Option<f64>,
    /// The largest `|cost_difference|` that counts as agreement
    /// (`agreement_bound` of the compare module).
    pub agreement_bound: Option<f64>,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, in words.
    pub verdict_reason: String,
}

/// The verdict of `verify` (`verify.json`'s `verdict`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Both solved, and the costs agree within the direct method's mesh error.
    Agree,
    /// Both solved, and the costs differ by more.
    Disagree,
    /// A method did not solve (or the indirect certificate failed): nothing to compare.
    Inconclusive,
}

/// Errors of the comparison.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// A state equation does not evaluate at an indirect node.
    #[error("cannot evaluate the dynamics of `{state}` at t = {t}: {source}")]
    Dynamics {
        /// The state whose `f` failed.
        state: String,
        /// Time of the node.
        t: f64,
        /// Why it did not evaluate.
        #[source]
        source: EvalError,
    },
    /// The indirect solution has fewer than two nodes.
    #[error("the indirect solution has {0} nodes (at least 2 are needed to interpolate)")]
    TooFewNodes(usize),
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// The indirect states as a C^1 piecewise cubic: on each BVP mesh interval the cubic
/// Hermite interpolant of the node values `x_k` and slopes `x'_k = f(x_k, u_k, b, t_k)`,
/// which is the continuous extension of the collocation solution itself (Kierzenka &
/// Shampine 2001, bvp4c; the state components of `y' = F(y)` at the nodes are `f`).
#[derive(Debug, Clone)]
pub struct IndirectStates {
    t: Vec<f64>,
    x: Vec<Vec<f64>>,
    dx: Vec<Vec<f64>>,
}

impl IndirectStates {
    /// Builds the interpolant of `sol` (a solution of `ocp`, at `c = 1`).
    ///
    /// # Errors
    /// [`VerifyError::Dynamics`] if a state equation does not evaluate at a node;
    /// [`VerifyError::TooFewNodes`].
    pub fn new(ocp: &Ocp, sol: &OcpSolution) -> Result<Self, VerifyError> {
        if sol.t.len() < 2 {
            return Err(VerifyError::TooFewNodes(sol.t.len()));
        }
        let mut dx = Vec::with_capacity(sol.t.len());
        for (k, &t) in sol.t.iter().enumerate() {
            let lookup = |name: &str| -> Option<f64> {
                if let Some(i) = ocp.states.iter().position(|s| s.name == name) {
                    return sol.states[k].get(i).copied();
                }
                if let Some(j) = ocp.controls.iter().position(|s| s.name == name) {
                    return sol.controls[k].get(j).copied();
                }
                if let Some(j) = ocp.parameters.iter().position(|s| s.name == name) {
                    return sol.parameters.get(j).copied();
                }
                match name {
                    TIME => Some(t),
                    HOMOTOPY => Some(1.0),
                    INITIAL_TIME => Some(sol.initial_time),
                    FINAL_TIME => Some(sol.final_time),
                    _ => ocp.constant_value(name),
                }
            };
            let row = ocp
                .dynamics
                .iter()
                .zip(&ocp.states)
                .map(|(f, s)| {
                    f.eval(&lookup).map_err(|source| VerifyError::Dynamics { state: s.name.clone(), t, source })
                })
                .collect::<Result<Vec<f64>, _>>()?;
            dx.push(row);
        }
        Ok(IndirectStates { t: sol.t.clone(), x: sol.states.clone(), dx })
    }

    /// The states at `t` (clamped to the horizon): with `h = t_{k+1} - t_k`,
    /// `s = (t - t_k)/h`, `x = h00 x_k + h h10 x'_k + h01 x_{k+1} + h h11 x'_{k+1}` with the
    /// cubic Hermite basis `h00 = 2s^3 - 3s^2 + 1`, `h10 = s^3 - 2s^2 + s`,
    /// `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2`.
    #[must_use]
    pub fn at(&self, t: f64) -> Vec<f64> {
        let last = self.t.len() - 1;
        // First k with t_{k+1} >= t, clamped to [0, last - 1].
        let k = self.t[1..].partition_point(|&tk| tk < t).min(last - 1);
        let h = self.t[k + 1] - self.t[k];
        if h <= 0.0 {
            return self.x[k + 1].clone();
        }
        let s = ((t - self.t[k]) / h).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
        (0..self.x[k].len())
            .map(|i| {
                h00 * self.x[k][i] + h * h10 * self.dx[k][i] + h01 * self.x[k + 1][i] + h * h11 * self.dx[k + 1][i]
            })
            .collect()
    }
}

/// The squared state difference `e(t) = |x_direct(t) - x_indirect(t)|^2` sampled at
/// [`ERROR_CURVE_SAMPLES_PER_INTERVAL`] equal steps per direct mesh interval, and the largest
/// component difference seen: `(t, e, max_abs)`.
#[must_use]
pub fn sq_error_curve(direct: &DirectSolution, indirect: &IndirectStates) -> (Vec<f64>, Vec<f64>, f64) {
    let nodes: Vec<f64> = direct.t.iter().zip(&direct.is_node).filter(|(_, &n)| n).map(|(&t, _)| t).collect();
    let mut ts = Vec::new();
    for w in nodes.windows(2) {
        for j in 0..ERROR_CURVE_SAMPLES_PER_INTERVAL {
            ts.push(w[0] + (w[1] - w[0]) * j as f64 / ERROR_CURVE_SAMPLES_PER_INTERVAL as f64);
        }
    }
    if let Some(&t) = nodes.last() {
        ts.push(t);
    }
    let mut max_abs = 0.0_f64;
    let e = ts
        .iter()
        .map(|&t| {
            let (a, b) = (direct.state_at(t), indirect.at(t));
            a.iter()
                .zip(&b)
                .map(|(x, y)| {
                    max_abs = max_abs.max((x - y).abs());
                    (x - y) * (x - y)
                })
                .sum()
        })
        .collect();
    (ts, e, max_abs)
}

/// The table of the direct solution (`direct.csv` of `pontryagin verify`): `t`, the states
/// and controls of `ocp` by name, `lambda_<state>` (the costate estimates from the
/// collocation multipliers), one row per collocation point (nodes and midpoints).
#[must_use]
pub fn direct_table(ocp: &Ocp, direct: &DirectSolution) -> Table {
    let mut cols = vec![TIME.to_owned()];
    cols.extend(ocp.states.iter().map(|s| s.name.clone()));
    cols.extend(ocp.controls.iter().map(|u| u.name.clone()));
    cols.extend(ocp.states.iter().map(|s| format!("lambda_{}", s.name)));
    let mut table = Table::new(cols);
    for k in 0..direct.t.len() {
        let mut row = vec![direct.t[k]];
        row.extend(&direct.states[k]);
        row.extend(&direct.controls[k]);
        let costates = direct.costates.get(k).filter(|c| c.len() == ocp.states.len());
        row.extend(costates.map_or_else(|| vec![f64::NAN; ocp.states.len()], Clone::clone));
        table.push(row);
    }
    table
}

#[cfg(feature = "plot")]
/// Writes `sq_error.svg` (the squared state error over time) and `trajectories.svg` (each state and control, indirect
/// and direct) into `dir`; returns their paths.
///
/// # Errors
/// [`VerifyError::Plot`].
pub fn write_verify_plots(
    dir: &Path,
    ocp: &Ocp,
    indirect: &OcpSolution,
    direct: &DirectSolution,
    curve: (&[f64], &[f64]),
) -> Result<Vec<std::path::PathBuf>, VerifyError> {
    let err_path = dir.join("sq_error.svg");
    // The plot layer prints tick labels with a few decimals, so the squared error (often
    // 1e-15..1e-8) is drawn scaled by a power of ten, and as log10 below it.
    let peak = curve.1.iter().copied().filter(|v| v.is_finite()).fold(0.0_f64, f64::max);
    let exponent = if peak > 0.0 { peak.log10().floor() } else { 0.0 };
    let scale = 10f64.powf(exponent);
    let err_panels = [
        Panel {
            title: "squared state difference |x_direct(t) - x_indirect(t)|^2".into(),
            x_label: "t".into(),
            y_label: format!("|dx|^2 / 1e{exponent}"),
            curves: vec![Curve {
                x: curve.0.to_vec(),
                y: curve.1.iter().map(|e| e / scale).collect(),
                label: format!("|dx|^2 in units of 1e{exponent}"),
                role: CurveRole::Final,
            }],
            bounds: Vec::new(),
        },
        Panel {
            title: "log10 of the squared state difference".into(),
            x_label: "t".into(),
            y_label: "log10 |dx|^2".into(),
            curves: vec![Curve {
                x: curve.0.to_vec(),
                y: curve.1.iter().map(|e| e.max(peak * LOG_PLOT_FLOOR).log10()).collect(),
                label: "log10 |dx|^2".into(),
                role: CurveRole::Final,
            }],
            bounds: Vec::new(),
        },
    ];
    write_panels(&err_path, &format!("{}: direct vs indirect (paper Fig. 7)", ocp.name), &err_panels)?;

    let column =
        |rows: &[Vec<f64>], i: usize| rows.iter().map(|r| r.get(i).copied().unwrap_or(f64::NAN)).collect::<Vec<f64>>();
    let pair = |name: &str, ind: Vec<f64>, dir: Vec<f64>, bounds: Vec<(f64, String)>| Panel {
        title: name.to_owned(),
        x_label: "t".into(),
        y_label: name.to_owned(),
        curves: vec![
            Curve { x: indirect.t.clone(), y: ind, label: format!("{name} indirect"), role: CurveRole::Final },
            Curve { x: direct.t.clone(), y: dir, label: format!("{name} direct"), role: CurveRole::Final },
        ],
        bounds,
    };
    let mut panels = Vec::new();
    for (i, s) in ocp.states.iter().enumerate() {
        panels.push(pair(&s.name, column(&indirect.states, i), column(&direct.states, i), Vec::new()));
    }
    for (j, u) in ocp.controls.iter().enumerate() {
        let mut bounds = Vec::new();
        for (b, rel) in [(&u.lower, ">="), (&u.upper, "<=")] {
            if let Some(v) = b.as_ref().and_then(|e| ocp.eval_value(e, 1.0).ok()) {
                bounds.push((v, format!("{} {rel} {v}", u.name)));
            }
        }
        panels.push(pair(&u.name, column(&indirect.controls, j), column(&direct.controls, j), bounds));
    }
    let traj_path = dir.join("trajectories.svg");
    write_panels(&traj_path, &format!("{}: indirect and direct solutions", ocp.name), &panels)?;
    Ok(vec![err_path, traj_path])
}
