//! `pontryagin sweep FILE --vary NAME=start:stop:count [--vary ...] [--workers N]`: solve a
//! family of problems that differ in constants, fixed boundary values or a fixed `tf`, in
//! parallel, each
//! point from its solved neighbour (`pontryagin::sweep`); write sweep.csv, sweep.json,
//! points/ and sweep.svg (`pontryagin::report::sweep`). Exit status 0 only when every point
//! converged.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use pontryagin::report::sweep::write_sweep_outputs;
use pontryagin::sweep::{sweep, SweepAxis, SweepObserver, SweepOptions as LibOptions, SweepPoint};
use pontryagin::ScheduleChoice;

use super::outdir::OutputFolder;
use super::solve::{install_interrupt_handler, EXIT_INTERRUPTED, INTERRUPTED};
use super::stream::{errln, outln};

/// Options of `pontryagin sweep`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub file: PathBuf,
    /// `NAME=start:stop:count` or `NAME=v1,v2,...`, one per axis.
    pub vary: Vec<String>,
    /// Worker threads (0: one per core).
    pub workers: usize,
    /// Every point from the problem's own start (`--cold`).
    pub cold: bool,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    pub json: bool,
    pub schedule: Option<String>,
    pub solver: super::SolverArgs,
    /// Also a PNG of each figure (`--png`).
    pub png: bool,
}

/// The progress bar over the points; stops the sweep on SIGINT / SIGTERM.
struct Progress {
    bar: Option<ProgressBar>,
}

impl SweepObserver for Progress {
    fn on_point(&self, p: &SweepPoint) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
            if !p.solved() {
                bar.set_message(format!("point {} did not converge", p.index));
            }
        }
    }
    fn interrupted(&self) -> bool {
        INTERRUPTED.load(Ordering::SeqCst)
    }
}

/// Solves the sweep, writes the folder, prints a short report (or sweep.json with `--json`).
pub fn run(opts: &SweepOptions) -> Result<ExitCode> {
    let file = &opts.file;
    let Some((ocp, file_solver)) = super::read_ocp_with_solver(file, "sweep", "")? else {
        return Ok(ExitCode::FAILURE);
    };
    if opts.vary.is_empty() {
        anyhow::bail!("give at least one --vary NAME=start:stop:count (or NAME=v1,v2,...)");
    }
    let axes = opts.vary.iter().map(|v| SweepAxis::parse(v).map_err(|e| anyhow::anyhow!("--vary {e}"))).collect::<Result<Vec<_>>>()?;
    let settings = super::run_settings(&opts.solver.overlay(), &file_solver)?;
    if let Some(name) = &opts.schedule {
        if ocp.homotopy.schedule(name).is_none() {
            let known: Vec<&str> = ocp.homotopy.schedules.iter().map(|s| s.name.as_str()).collect();
            anyhow::bail!(
                "{}: no homotopy schedule named `{name}` (the file has: {})",
                file.display(),
                if known.is_empty() { "none".to_owned() } else { known.join(", ") }
            );
        }
    }
    let out = opts.out.clone().unwrap_or_else(|| {
        let mut d = super::default_out_dir(file);
        d.as_mut_os_string().push("_sweep");
        d
    });
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    let bar = (!opts.quiet && !opts.json).then(|| {
        let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{prefix:>8} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix("sweep");
        bar.enable_steady_tick(Duration::from_millis(200));
        bar
    });
    let progress = Progress { bar };
    let folder = OutputFolder::prepare(&out)?;
    install_interrupt_handler();
    let options = LibOptions { workers: opts.workers, warm_start: !opts.cold };
    let schedule = ScheduleChoice::from_flag(opts.schedule.as_deref());
    let result = sweep(&ocp, &settings, &schedule, &axes, &options, Some(&progress)).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    if let Some(bar) = &progress.bar {
        bar.finish_and_clear();
    }
    let (summary, mut paths) = write_sweep_outputs(folder.staging(), &ocp, &result).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    if opts.png {
        paths.extend(pontryagin::report::png::png_copies(folder.staging())?);
    }
    folder.commit()?;
    let interrupted = summary.rows.iter().any(|r| r.status == "skipped");
    let ok = summary.converged == summary.points;
    if opts.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else if !opts.quiet || !ok {
        let mut text = format!(
            "{}: {} of {} points converged, {} worker{}, {:.3} s ({:.2} solves/s)\n",
            ocp.name,
            summary.converged,
            summary.points,
            summary.workers,
            if summary.workers == 1 { "" } else { "s" },
            summary.wall_time_s,
            summary.solves_per_second
        );
        let skipped: Vec<usize> = summary.rows.iter().filter(|r| r.status == "skipped").map(|r| r.index).collect();
        if !skipped.is_empty() {
            text.push_str(&format!("  interrupted: {} points skipped (not solved)\n", skipped.len()));
        }
        for r in summary.rows.iter().filter(|r| r.status != "converged" && r.status != "skipped") {
            let at: Vec<String> = r.values.iter().map(|(n, v)| format!("{n} = {v}")).collect();
            text.push_str(&format!("  point {} ({}): {}{}\n", r.index, at.join(", "), r.status, r.message.as_ref().map_or_else(String::new, |m| format!(": {m}"))));
        }
        let names: Vec<String> = paths.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).map(|n| if n == "points" { "points/".into() } else { n }).collect();
        text.push_str(&format!("  wrote {} ({})", out.display(), names.join(", ")));
        if summary.converged == 0 {
            text.push_str("; no figure: no point converged");
        }
        if ok {
            outln!("{text}")?;
        } else {
            errln!("{text}")?;
        }
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else if interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else {
        ExitCode::FAILURE
    })
}
