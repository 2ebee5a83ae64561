//! The output folder of a sweep (`pontryagin sweep`, [`crate::sweep::sweep`]):
//! `sweep.csv` and `sweep.json` with one row per point (its values, status, cost, final
//! time, parameters, the point it started from), `points/point_<index>.csv` with each
//! point's solution in the columns of `solution.csv`, and with the `plot` feature
//! `sweep.svg`: the cost (and a free final time) over the first axis, one curve per value
//! of the second.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::ocp::Ocp;
use crate::sweep::{PointOutcome, Sweep, SweepPoint};

use super::solve::{no_solution_reason, solution_table, SolveReportError, SolveSummary};
use super::write_json;

/// One point of `sweep.json` (and a row of `sweep.csv`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SweepRow {
    /// The point's grid index (row-major over the axes, the last fastest).
    pub index: usize,
    /// Its value on each axis, by axis name.
    pub values: BTreeMap<String, f64>,
    /// As `summary.json`'s `status` of a single solve (`converged`, `stopped`, ...), or
    /// `error` (the problem could not be set up at these values), or `skipped`
    /// (interrupted before it was solved).
    pub status: &'static str,
    /// Why it did not converge, if it did not.
    pub message: Option<String>,
    /// The cost `J` (NaN without a solution).
    pub cost: f64,
    /// The final time (NaN without a solution).
    pub final_time: f64,
    /// The homotopy parameter of the reported solution: 1 for the real problem; below 1,
    /// the cost and final time are those of the last converged step of a stopped run, not
    /// of the problem (NaN without a solution).
    pub c: f64,
    /// The free parameters, by name.
    pub parameters: BTreeMap<String, f64>,
    /// The largest constraint violation (NaN without a solution).
    pub max_violation: f64,
    /// Converged homotopy steps (1 for a point solved at once from its guess; 0 without a
    /// solution).
    pub homotopy_steps: usize,
    /// The point whose solution was the guess; `None`: the problem's own start.
    pub warm_from: Option<usize>,
    /// Which path the guess took (`solved_at_target`, `fell_back`, ...), with a guess.
    pub warm_path: Option<&'static str>,
    /// The worker that solved it.
    pub worker: usize,
    /// Wall time of its solve, seconds.
    pub wall_time_s: f64,
}

/// `sweep.json`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SweepSummary {
    /// The problem's name.
    pub problem: String,
    /// The axes: name and values, in grid order.
    pub axes: Vec<(String, Vec<f64>)>,
    /// Points in all.
    pub points: usize,
    /// Points that converged with a holding certificate.
    pub converged: usize,
    /// Worker threads.
    pub workers: usize,
    /// Wall time of the sweep, seconds.
    pub wall_time_s: f64,
    /// Converged points per second of wall time.
    pub solves_per_second: f64,
    /// Every point, by index.
    pub rows: Vec<SweepRow>,
}

impl SweepRow {
    /// The row of `point`, whose problem is `ocp` at the point's values.
    #[must_use]
    pub fn new(ocp: &Ocp, names: &[String], point: &SweepPoint) -> Self {
        let mut row = SweepRow {
            index: point.index,
            values: names.iter().cloned().zip(point.values.iter().copied()).collect(),
            status: "skipped",
            message: None,
            cost: f64::NAN,
            final_time: f64::NAN,
            c: f64::NAN,
            parameters: BTreeMap::new(),
            max_violation: f64::NAN,
            homotopy_steps: 0,
            warm_from: point.warm_from,
            warm_path: None,
            worker: point.worker,
            wall_time_s: point.wall_time_s,
        };
        match &point.outcome {
            PointOutcome::Skipped => {}
            PointOutcome::Error(e) => {
                row.status = "error";
                row.message = Some(e.clone());
            }
            PointOutcome::Ran(run) => {
                row.warm_path = run.warm_start.as_ref().map(|w| super::guess::WarmStartSummary::new(w).path);
                row.homotopy_steps = run.steps.len();
                match run.solution.as_ref() {
                    Some(sol) => {
                        let s = SolveSummary::new(ocp, run, sol, point.wall_time_s);
                        row.status = s.status;
                        row.message = s.message;
                        row.cost = s.cost;
                        row.final_time = s.final_time;
                        row.c = s.c;
                        row.parameters = s.parameters;
                        row.max_violation = s.max_violation;
                    }
                    None => {
                        row.status = "failed";
                        row.message = Some(no_solution_reason(&run.status, ocp));
                    }
                }
            }
        }
        row
    }
}

impl SweepSummary {
    /// The summary of `sweep` over `ocp` (the problem as read, before any point's values).
    #[must_use]
    pub fn new(ocp: &Ocp, sweep: &Sweep) -> Self {
        let names: Vec<String> = sweep.axes.iter().map(|a| a.name.clone()).collect();
        // Each row's status from the point's own problem (its bounds at its values), as
        // the Python rows have it.
        let targets: Option<Vec<_>> = names.iter().map(|n| crate::sweep::target(ocp, n).ok()).collect();
        let own = |p: &SweepPoint| targets.as_ref().and_then(|t| crate::sweep::apply(ocp, t, &p.values).ok());
        let rows: Vec<SweepRow> = sweep.points.iter().map(|p| SweepRow::new(&own(p).unwrap_or_else(|| ocp.clone()), &names, p)).collect();
        let converged = rows.iter().filter(|r| r.status == "converged").count();
        SweepSummary {
            problem: ocp.name.clone(),
            axes: sweep.axes.iter().map(|a| (a.name.clone(), a.values.clone())).collect(),
            points: rows.len(),
            converged,
            workers: sweep.workers,
            wall_time_s: sweep.wall_time_s,
            solves_per_second: converged as f64 / sweep.wall_time_s.max(f64::MIN_POSITIVE),
            rows,
        }
    }
}

/// Writes `sweep.csv`: `index`, one column per axis, `status`, `cost`, `final_time`, `c`, one
/// column per parameter, `max_violation`, `homotopy_steps`, `warm_from` (empty for none),
/// `warm_path` (empty without a guess),
/// `worker`, `wall_time_s`, `message`. Numbers as in every CSV of the crate (`{:?}`).
fn write_csv(path: &Path, summary: &SweepSummary) -> std::io::Result<()> {
    let params: Vec<String> = summary.rows.iter().flat_map(|r| r.parameters.keys().cloned()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    let mut w = csv::Writer::from_path(path)?;
    let mut header = vec!["index".to_owned()];
    header.extend(summary.axes.iter().map(|(n, _)| n.clone()));
    header.extend(["status", "cost", "final_time", "c"].map(String::from));
    header.extend(params.iter().cloned());
    header.extend(["max_violation", "homotopy_steps", "warm_from", "warm_path", "worker", "wall_time_s", "message"].map(String::from));
    w.write_record(&header)?;
    for r in &summary.rows {
        let mut rec = vec![r.index.to_string()];
        rec.extend(summary.axes.iter().map(|(n, _)| format!("{:?}", r.values[n])));
        rec.extend([r.status.to_owned(), format!("{:?}", r.cost), format!("{:?}", r.final_time), format!("{:?}", r.c)]);
        rec.extend(params.iter().map(|p| r.parameters.get(p).map_or_else(|| "NaN".to_owned(), |v| format!("{v:?}"))));
        rec.extend([
            format!("{:?}", r.max_violation),
            r.homotopy_steps.to_string(),
            r.warm_from.map_or_else(String::new, |i| i.to_string()),
            r.warm_path.unwrap_or_default().to_owned(),
            r.worker.to_string(),
            format!("{:?}", r.wall_time_s),
            r.message.clone().unwrap_or_default(),
        ]);
        w.write_record(&rec)?;
    }
    w.flush()
}

/// Writes the sweep's folder into `dir` (created if needed); returns the summary and the
/// written paths.
///
/// # Errors
/// [`SolveReportError`].
pub fn write_sweep_outputs(dir: &Path, ocp: &Ocp, sweep: &Sweep) -> Result<(SweepSummary, Vec<PathBuf>), SolveReportError> {
    let io = |p: &Path| {
        let shown = p.display().to_string();
        move |source| SolveReportError::Io { path: shown, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let summary = SweepSummary::new(ocp, sweep);
    let mut paths = Vec::new();
    let json = dir.join("sweep.json");
    write_json(&json, &summary).map_err(io(&json))?;
    paths.push(json);
    let csv = dir.join("sweep.csv");
    write_csv(&csv, &summary).map_err(io(&csv))?;
    paths.push(csv);
    let points = dir.join("points");
    std::fs::create_dir_all(&points).map_err(io(&points))?;
    for p in &sweep.points {
        if let Some(sol) = p.run().and_then(|r| r.solution.as_ref()) {
            let path = points.join(point_file_name(p.index));
            solution_table(sol).write_file(&path).map_err(io(&path))?;
        }
    }
    paths.push(points);
    #[cfg(feature = "plot")]
    if let Some(path) = write_sweep_figure(dir, ocp, &summary)? {
        paths.push(path);
    }
    Ok((summary, paths))
}

/// `point_<index>.csv`, the index zero-padded to 4 digits (so that a listing sorts).
#[must_use]
pub fn point_file_name(index: usize) -> String {
    format!("point_{index:04}.csv")
}

#[cfg(feature = "plot")]
/// `sweep.svg`: the cost over the first axis, and the final time when it varies; one curve
/// per value of the second axis (the points of further axes at their first value are
/// drawn, the others left out). Converged points only. `None` when nothing converged.
fn write_sweep_figure(dir: &Path, ocp: &Ocp, summary: &SweepSummary) -> Result<Option<PathBuf>, SolveReportError> {
    use super::plot::{write_figure, Curve, CurveRole, Figure, Panel};
    let Some((x_name, _)) = summary.axes.first() else { return Ok(None) };
    let (second, seconds) = summary.axes.get(1).map_or((None, vec![f64::NAN]), |(n, v)| (Some(n.clone()), v.clone()));
    let later: Vec<(&String, f64)> = summary.axes.iter().skip(2).map(|(n, v)| (n, v[0])).collect();
    let mut legend = Vec::new();
    let (mut cost, mut tf) = (Vec::new(), Vec::new());
    for (k, s) in seconds.iter().enumerate() {
        let rows: Vec<&SweepRow> = summary
            .rows
            .iter()
            .filter(|r| r.status == "converged")
            .filter(|r| second.as_ref().is_none_or(|n| r.values[n] == *s))
            .filter(|r| later.iter().all(|(n, v)| r.values[*n] == *v))
            .collect();
        let x: Vec<f64> = rows.iter().map(|r| r.values[x_name]).collect();
        let curve = |y: Vec<f64>| Curve { x: x.clone(), y, label: String::new(), role: CurveRole::Series(k) };
        cost.push(curve(rows.iter().map(|r| r.cost).collect()));
        tf.push(curve(rows.iter().map(|r| r.final_time).collect()));
        if let Some(n) = &second {
            legend.push(format!("{n} = {s}"));
        }
    }
    if cost.iter().all(|c| c.x.is_empty()) {
        return Ok(None);
    }
    let panel = |title: &str, y: &str, curves: Vec<Curve>| Panel {
        title: title.into(),
        x_label: x_name.clone(),
        y_label: y.into(),
        curves,
        bounds: Vec::new(),
    };
    let mut rows = vec![vec![panel("cost J", "J", cost)]];
    let varies = |c: &Curve| c.y.iter().any(|v| (v - c.y[0]).abs() > 1e-12 * (1.0 + v.abs()));
    if tf.iter().any(varies) {
        rows.push(vec![panel("final time", "tf", tf)]);
    }
    let path = dir.join("sweep.svg");
    let figure = Figure { title: format!("{}: sweep over {x_name}", ocp.name), rows, legend };
    write_figure(&path, &figure)?;
    Ok(Some(path))
}
