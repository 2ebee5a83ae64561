//! `pontryagin verify FILE [--out DIR] [--nodes N] [--scheme S]`: solve the problem by the
//! indirect method (its homotopy schedule) and by the direct method (collocation + IPOPT on
//! `N` uniform intervals), compare them (cost, integral of the squared state difference as
//! in the paper's Fig. 7, constraint violation) and write `verify.json`, both solutions as
//! `indirect.csv` (the columns of `solve`'s solution.csv) and `direct.csv` (t, states,
//! controls, costate estimates), and two SVG plots.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use super::stream::{errln, outln, StreamError};

use super::outdir::OutputFolder;
use clap::ValueEnum;

use pontryagin::compare::{verify, VerifySettings};
use pontryagin::direct::{DirectSettings, Scheme};
use pontryagin::ScheduleChoice;
use pontryagin::ocp::Ocp;
use pontryagin::report::solve::solution_table;
use pontryagin::report::verify::{direct_table, write_verify_plots, IndirectOutcome, Verdict, VerifySummary};
use pontryagin::report::write_json;

/// Default number of uniform mesh intervals of the direct solve: with Hermite–Simpson the
/// cost of examples/one_link_unconstrained.toml is then within 1e-10 of the optimum
/// (bench/reference/direct_reference.json: 6.6e-11 at N = 200). With a state constraint
/// the uniform mesh converges more slowly (one_link: 4.1e-7 at N = 250).
pub const DEFAULT_INTERVALS: usize = 200;

/// The collocation scheme on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    /// Hermite–Simpson (4th order on smooth problems).
    HermiteSimpson,
    /// Trapezoidal (2nd order).
    Trapezoidal,
}

impl From<SchemeArg> for Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::HermiteSimpson => Scheme::HermiteSimpson,
            SchemeArg::Trapezoidal => Scheme::Trapezoidal,
        }
    }
}

/// Options of `pontryagin verify`.
#[derive(Debug, Clone)]
pub struct VerifyOptions {
    pub file: PathBuf,
    pub out: Option<PathBuf>,
    pub intervals: usize,
    pub scheme: SchemeArg,
    pub schedule: Option<String>,
    pub quiet: bool,
    pub json: bool,
    /// The solver flags of the indirect solve (over the file's `[solver]`).
    pub solver: super::SolverArgs,
    /// Also a PNG of each figure (`--png`).
    pub png: bool,
}

/// Runs both methods, writes the output folder, prints the table (or the JSON).
pub fn run(opts: &VerifyOptions) -> Result<ExitCode> {
    let file = &opts.file;
    let Some((ocp, file_solver)) = super::read_ocp_with_solver(file, "verify", "")? else {
        return Ok(ExitCode::FAILURE);
    };
    let solver = super::run_settings(&opts.solver.overlay(), &file_solver)?;
    if opts.intervals < 2 {
        anyhow::bail!("--nodes must be at least 2 (got {})", opts.intervals);
    }
    let settings = VerifySettings {
        solve: solver,
        schedule: ScheduleChoice::from_flag(opts.schedule.as_deref()),
        direct: DirectSettings {
            scheme: opts.scheme.into(),
            intervals: opts.intervals,
            homotopy: 1.0,
            nlp: super::verification_nlp_settings(),
        },
    };
    let target = opts.out.clone().unwrap_or_else(|| super::default_out_dir(file));
    let folder = OutputFolder::prepare(&target)?;
    let report = verify(&ocp, &settings).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let (summary, indirect, direct) = (&report.summary, &report.indirect, &report.direct);
    let (curve_t, curve_e) = &report.error_curve;

    let out = folder.staging().to_path_buf();
    let json_path = out.join("verify.json");
    write_json(&json_path, summary).with_context(|| format!("cannot write {}", json_path.display()))?;
    let mut files = Vec::new();
    for (name, table) in [("indirect.csv", solution_table(indirect)), ("direct.csv", direct_table(&ocp, direct))] {
        let p = out.join(name);
        table.write_file(&p).with_context(|| format!("cannot write {}", p.display()))?;
        files.push(p);
    }
    files.extend(write_verify_plots(&out, &ocp, indirect, direct, (curve_t, curve_e))?);
    let json_path = folder.final_path(&json_path);
    if opts.png {
        files.extend(pontryagin::report::png::png_copies(&out)?);
    }
    let files: Vec<PathBuf> = files.iter().map(|p| folder.final_path(p)).collect();
    folder.commit()?;

    let ok = summary.verdict == Verdict::Agree;
    if opts.json {
        outln!("{}", serde_json::to_string_pretty(summary)?)?;
    } else if !opts.quiet || !ok {
        print_table(&ocp, summary, &json_path, &files, ok)?;
    }
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// The short human-readable comparison (stdout on success, stderr otherwise).
fn print_table(ocp: &Ocp, s: &VerifySummary, json: &Path, plots: &[PathBuf], ok: bool) -> Result<(), StreamError> {
    let scheme = match s.scheme {
        Scheme::HermiteSimpson => "Hermite-Simpson",
        Scheme::Trapezoidal => "trapezoidal",
    };
    let indirect_status = match s.indirect_status {
        IndirectOutcome::Solved => "solved".to_owned(),
        IndirectOutcome::Stopped => format!("STOPPED: {}", s.indirect_message),
    };
    let mut text = format!(
        "{}: indirect vs direct ({scheme}, N = {} intervals)\n\
         {:<24} {:>22} {:>22}\n\
         {:<24} {:>22} {:>22}\n\
         {:<24} {:>22.12} {:>22.12}\n\
         {:<24} {:>22.3e} {:>22.3e}\n\
         {:<24} {:>22.3} {:>22.3}\n\
         {:<24} {:>22} {:>22}\n",
        ocp.name,
        s.intervals,
        "",
        "indirect",
        "direct",
        "status",
        if s.indirect_status == IndirectOutcome::Solved { "solved" } else { "stopped" },
        format!("{}", s.direct_status).split(" (").next().unwrap_or(""),
        "cost J",
        s.indirect_cost,
        s.direct_cost,
        "max violation",
        s.indirect_max_violation,
        s.direct_max_violation,
        "wall time [s]",
        s.indirect_wall_time_s,
        s.direct_wall_time_s,
        "mesh",
        format!("{} nodes", s.indirect_nodes),
        format!("{} points", s.direct_points),
    );
    text.push_str(&format!(
        "cost difference (direct - indirect): {:.3e}\n\
         int |x_direct - x_indirect|^2 dt:    {:.3e}\n\
         max |x_direct - x_indirect|:         {:.3e}\n",
        s.cost_difference, s.trajectory_sq_error, s.max_state_difference
    ));
    if let (Some(jc), Some(e)) = (s.direct_coarse_cost, s.direct_mesh_error) {
        text.push_str(&format!("direct on N/2 intervals: J = {jc:.12} (mesh error {e:.3e})\n"));
    }
    let verdict = match s.verdict {
        Verdict::Agree => "AGREE",
        Verdict::Disagree => "DISAGREE",
        Verdict::Inconclusive => "INCONCLUSIVE",
    };
    text.push_str(&format!("verdict: {verdict}: {}\n", s.verdict_reason));
    if s.indirect_status != IndirectOutcome::Solved {
        text.push_str(&format!("indirect: {indirect_status}\n"));
    }
    if !s.direct_status.is_success() {
        text.push_str(&format!("direct: {}\n", s.direct_status));
    }
    let names: Vec<String> =
        std::iter::once(json).chain(plots.iter().map(PathBuf::as_path)).map(|p| p.display().to_string()).collect();
    text.push_str(&format!("wrote {}", names.join(", ")));
    if ok {
        outln!("{text}")
    } else {
        errln!("{text}")
    }
}
