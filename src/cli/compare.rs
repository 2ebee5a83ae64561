//! `pontryagin compare FILE [--methods fda,penalty,scop,direct] [--out DIR] [--json]`: the
//! problem solved with each state-constraint method (the constraints' method overridden),
//! `compare.json`, the phase plot of all methods (the paper's Fig. 6) and the squared
//! difference of each to the direct solution (Fig. 7), and the same table on stdout.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use super::stream::{errln, outln};

use super::outdir::OutputFolder;
use clap::ValueEnum;

use pontryagin::compare::{compare, CompareError, CompareSettings};
use pontryagin::direct::{DirectSettings, Scheme};
use pontryagin::report::compare::{write_compare_plots, CompareMethod, CompareSummary, RowStatus, Trajectory};
use pontryagin::ScheduleChoice;
use pontryagin::report::write_json;

pub use pontryagin::compare::{variant, DEFAULT_FDA_DT, DEFAULT_PENALTY_EPS};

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
    /// Also a PNG of each figure (`--png`).
    pub png: bool,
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
    let solve = super::run_settings(&opts.solver.overlay(), &file_solver)?;
    let settings = CompareSettings {
        methods: opts.methods.iter().map(|&m| CompareMethod::from(m)).collect(),
        solve,
        schedule: ScheduleChoice::from_flag(opts.schedule.as_deref()),
        penalty_eps: opts.eps,
        direct: DirectSettings {
            scheme: Scheme::HermiteSimpson,
            intervals: opts.intervals,
            homotopy: 1.0,
            nlp: super::verification_nlp_settings(),
        },
    };
    let target = opts.out.clone().unwrap_or_else(|| super::default_out_dir(file));
    let folder = OutputFolder::prepare(&target)?;
    let report = compare(&ocp, &settings).map_err(|e| match e {
        CompareError::Method { method, source } => {
            anyhow::Error::new(source).context(format!("{}: {} method", file.display(), method.name()))
        }
        e => anyhow::Error::new(e),
    })?;
    let summary = &report.summary;
    let out = folder.staging().to_path_buf();
    let json_path = out.join("compare.json");
    write_json(&json_path, summary).with_context(|| format!("cannot write {}", json_path.display()))?;
    let curves: Vec<_> = report.solutions.iter().map(|s| move |t: f64| s.states.at(t)).collect();
    let trajs: Vec<Trajectory<'_>> = report
        .solutions
        .iter()
        .zip(&curves)
        .map(|(s, curve)| Trajectory {
            method: s.method,
            label: s.method.name().to_owned(),
            states: curve,
            parameters: s.parameters.clone(),
        })
        .collect();
    let mut plots = write_compare_plots(&out, &ocp, &trajs, report.final_time())?;
    if opts.png {
        plots.extend(pontryagin::report::png::png_copies(&out)?);
    }
    let json_path = folder.final_path(&json_path);
    let plots: Vec<_> = plots.iter().map(|p| folder.final_path(p)).collect();
    folder.commit()?;
    let ok = summary
        .rows
        .iter()
        .all(|r| matches!(r.status, RowStatus::Solved | RowStatus::Unavailable));
    if opts.json {
        outln!("{}", serde_json::to_string_pretty(summary)?)?;
    } else if !opts.quiet || !ok {
        let mut text = table(summary);
        let names: Vec<String> = std::iter::once(&json_path)
            .chain(plots.iter())
            .map(|p| p.display().to_string())
            .collect();
        text.push_str(&format!("wrote {}", names.join(", ")));
        if ok {
            outln!("{text}")?;
        } else {
            errln!("{text}")?;
        }
    }
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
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
