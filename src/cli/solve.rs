//! `pontryagin solve FILE [--out DIR] [--quiet] [--json] [--schedule NAME]`: solve an OCP
//! from a zero guess by the indirect method and the problem's homotopy schedule
//! (automatic step control by default), with a progress bar over the continuation
//! parameter; write the output folder (see `pontryagin::report::solve`). Exit status 0
//! only when the continuation reached the real problem and converged. A problem with
//! `method = "scop"` state constraints is solved by SCOP (`indirect::scop`, as in
//! `pontryagin compare`), into the same folder.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Result;
use super::stream::{errln, outln};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use pontryagin::bvp::BvpSolution;
use pontryagin::homotopy::StepReport;
use pontryagin::direct::start::{solve_from_direct, DIRECT_START_INTERVALS};
use pontryagin::homotopy::StopReason;
use pontryagin::indirect::{solve_ocp, solve_ocp_from, solve_scop, OcpGuess, SolveObserver};
use pontryagin::report::guess::read_guess_csv;
use pontryagin::{ScheduleChoice, SolveSettings};
use pontryagin::ocp::{GuessSpec, Ocp, StateConstraintMethod};
use pontryagin::report::bvp_status_name;
use pontryagin::report::solve::{
    write_failure_summary, write_scop_outputs, write_solve_outputs, FailureSummary, SolveSummary,
};

use super::outdir::OutputFolder;

/// Options of `pontryagin solve`.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    pub file: PathBuf,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    pub json: bool,
    pub schedule: Option<String>,
    /// Every state constraint by this method instead of the file's (`--method`).
    pub method: Option<super::compare::StateMethodArg>,
    /// Penalty eps for constraints switched to the penalty by `method`.
    pub penalty_eps: f64,
    /// Softness of every FDA / Taylor row and mixed constraint instead of the file's
    /// (`--softness`).
    pub softness: Option<f64>,
    /// A guess table (`--guess`).
    pub guess: Option<PathBuf>,
    /// How to start (`--init`).
    pub init: Option<InitArg>,
    /// The solver flags (over the file's `[solver]`).
    pub solver: super::SolverArgs,
    /// Also a PNG of each figure (`--png`).
    pub png: bool,
}

/// `--init`: how the indirect solve starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitArg {
    /// The solver's continuation from its own start only.
    Zero,
    /// A coarse direct solve (IPOPT) first; its solution is the guess.
    Direct,
}

/// Set by the SIGINT / SIGTERM handler: the continuation stops before its next step and
/// the last converged solution is written with status `interrupted`.
pub(crate) static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Exit status of an interrupted run (128 + SIGINT, the shell's convention).
pub(crate) const EXIT_INTERRUPTED: u8 = 130;

/// Installs the handler once: the first signal asks the continuation to stop, a second one
/// ends the process at once.
pub(crate) fn install_interrupt_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // If a handler cannot be installed (one exists already), signals keep their default.
        let _ = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
    });
}

/// Ticks of the progress bar over a stage (the bar shows the fraction of the stage done in
/// its coordinate: linear, or log for a logarithmic stage).
const BAR_TICKS: u64 = 1000;

/// The progress bar: one bar per stage, position = fraction of the stage covered by the
/// last converged step; the message shows value, step, Newton iterations and nodes.
struct Progress {
    enabled: bool,
    bar: Option<ProgressBar>,
    stage: (f64, f64, bool),
}

impl Progress {
    fn new(enabled: bool) -> Self {
        Progress { enabled, bar: None, stage: (0.0, 1.0, false) }
    }

    fn fraction(&self, v: f64) -> f64 {
        let (a, b, log) = self.stage;
        let f = if log { (v.ln() - a.ln()) / (b.ln() - a.ln()) } else { (v - a) / (b - a) };
        if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

impl SolveObserver for Progress {
    fn on_stage(&mut self, stage: usize, parameter: &str, from: f64, to: f64) {
        if !self.enabled {
            return;
        }
        if let Some(old) = self.bar.take() {
            old.finish();
        }
        // A stage over decades (dt: 0.1 -> 0.001) is shown in log scale.
        let log = from > 0.0 && to > 0.0 && (from / to).abs().max((to / from).abs()) >= 10.0;
        self.stage = (from, to, log);
        let bar = ProgressBar::with_draw_target(Some(BAR_TICKS), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{prefix:>14} [{bar:30}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(format!("stage {stage} {parameter}"));
        bar.set_message(format!("{parameter}: {from} -> {to}"));
        bar.enable_steady_tick(Duration::from_millis(200));
        self.bar = Some(bar);
    }

    fn on_step(&mut self, _: usize, _: &str, _: f64, _: &BvpSolution) {}

    fn interrupted(&self) -> bool {
        INTERRUPTED.load(Ordering::SeqCst)
    }

    fn on_report(&mut self, _stage: usize, parameter: &str, r: &StepReport) {
        let Some(bar) = &self.bar else { return };
        let step = r.step.map_or_else(|| "-".to_owned(), |h| format!("{h:.2e}"));
        let mark = if r.converged() { "ok" } else { bvp_status_name(&r.status) };
        bar.set_message(format!(
            "{parameter} = {:<10.4e} step {step:>9}  Newton {:>2}  nodes {:>5}  {mark}",
            r.value, r.newton_iterations, r.nodes
        ));
        if r.converged() {
            bar.set_position((self.fraction(r.value) * BAR_TICKS as f64).round() as u64);
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish();
        }
    }
}

/// The problem's homotopy (FDA, Taylor or penalty constraints), with the progress bar;
/// writes the folder `out`.
fn solve_continued(
    opts: &SolveOptions,
    ocp: &Ocp,
    settings: &SolveSettings,
    guess: Option<&OcpGuess>,
    out: &std::path::Path,
) -> Result<(SolveSummary, Vec<PathBuf>)> {
    let file = &opts.file;
    let mut progress = Progress::new(!opts.quiet && !opts.json);
    let start = Instant::now();
    let schedule = ScheduleChoice::from_flag(opts.schedule.as_deref());
    let context = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", file.display());
    let run = if let Some(guess) = guess {
        solve_ocp_from(ocp, settings, &schedule, guess, Some(&mut progress)).map_err(|e| context(&e))?
    } else if opts.init == Some(InitArg::Direct) {
        solve_from_direct(ocp, settings, &schedule, DIRECT_START_INTERVALS, Some(&mut progress)).map_err(|e| context(&e))?
    } else {
        let run = solve_ocp(ocp, settings, &schedule, Some(&mut progress)).map_err(|e| context(&e))?;
        let failed = run.optimum().is_none() && run.stop != Some(StopReason::Interrupted);
        if failed && cfg!(feature = "ipopt") && opts.init != Some(InitArg::Zero) {
            // After a failed continuation, where IPOPT is built in: the direct start.
            match solve_from_direct(ocp, settings, &schedule, DIRECT_START_INTERVALS, Some(&mut progress)) {
                Ok(mut again) if again.optimum().is_some() => {
                    again.retried.push("the continuation failed; solved from a direct start".into());
                    again
                }
                Ok(_) => retried(run, "the continuation failed; the direct start did not solve it either".into()),
                Err(e) => retried(run, format!("the continuation failed; the direct start could not run: {e}")),
            }
        } else {
            run
        }
    };
    let wall = start.elapsed().as_secs_f64();
    drop(progress);
    write_solve_outputs(out, ocp, &run, wall).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))
}

/// `run` with `what` added to what was retried.
fn retried(mut run: pontryagin::indirect::OcpRun, what: String) -> pontryagin::indirect::OcpRun {
    run.retried.push(what);
    run
}

/// SCOP for the `method = "scop"` state constraints (the others keep their methods), with
/// the schedule `--schedule` for its unconstrained first solve; writes the folder `out`.
fn solve_by_scop(opts: &SolveOptions, ocp: &Ocp, settings: &SolveSettings, out: &std::path::Path) -> Result<(SolveSummary, Vec<PathBuf>)> {
    let file = &opts.file;
    let start = Instant::now();
    let run = solve_scop(ocp, settings, &ScheduleChoice::from_flag(opts.schedule.as_deref()))
        .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let wall = start.elapsed().as_secs_f64();
    write_scop_outputs(out, ocp, &run, settings.scop.tol, wall).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))
}

/// Solves, writes the folder, prints a short report (or summary.json with `--json`).
pub fn run(opts: &SolveOptions) -> Result<ExitCode> {
    let file = &opts.file;
    let Some((ocp, file_solver, file_guess)) = super::read_ocp_with_guess(file, "solve", "solve it with `pontryagin bvp`, ")? else {
        return Ok(ExitCode::FAILURE);
    };
    // `--guess` over the file's `[guess]`; `--init` sets the start and ignores `[guess]`.
    let file_guess = file_guess.filter(|_| opts.init.is_none());
    let guess = match (&opts.guess, file_guess) {
        (Some(path), _) => Some(read_guess_csv(path).map_err(|e| anyhow::anyhow!("--guess {e}"))?),
        (None, Some(GuessSpec::Table { path })) => {
            Some(read_guess_csv(&path).map_err(|e| anyhow::anyhow!("{}: [guess] {e}", file.display()))?)
        }
        (None, Some(GuessSpec::Formulas { nodes, values })) => {
            Some(OcpGuess::from_formulas(&ocp, nodes, &values).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?)
        }
        (None, None) => None,
    };
    if !(opts.penalty_eps > 0.0 && opts.penalty_eps.is_finite()) {
        anyhow::bail!("--penalty-eps must be positive (got {})", opts.penalty_eps);
    }
    let ocp = match opts.method {
        Some(m) => super::compare::variant(&ocp, m.into(), opts.penalty_eps),
        None => ocp,
    };
    let ocp = match opts.softness {
        Some(rho) if !(rho >= 0.0 && rho.is_finite()) => anyhow::bail!("--softness must be finite and >= 0 (got {rho})"),
        Some(rho) => ocp.with_softness(rho),
        None => ocp,
    };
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
    let out = opts.out.clone().unwrap_or_else(|| super::default_out_dir(file));
    let scop = ocp.state_constraints.iter().any(|s| s.method == StateConstraintMethod::Scop);
    // The folder is checked and locked before the solve; the results replace it at the end.
    let folder = OutputFolder::prepare(&out)?;
    install_interrupt_handler();
    let start = Instant::now();
    let result = if scop {
        solve_by_scop(opts, &ocp, &settings, folder.staging())
    } else {
        solve_continued(opts, &ocp, &settings, guess.as_ref(), folder.staging())
    };
    let (summary, paths) = match result {
        Ok(r) => r,
        Err(e) => {
            // A run without any solution still replaces the earlier run's results.
            let failure = FailureSummary::new(&ocp.name, &format!("{e:#}"), start.elapsed().as_secs_f64());
            if write_failure_summary(folder.staging(), &failure).is_ok() {
                folder.commit()?;
                return Err(e.context(format!("wrote {}", out.join("summary.json").display())));
            }
            return Err(e);
        }
    };
    let pngs = if opts.png { pontryagin::report::png::png_copies(folder.staging())?.len() } else { 0 };
    folder.commit()?;
    let ok = summary.status == "converged";
    if opts.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else if !opts.quiet || !ok {
        let mut text = format!(
            "{}: {}\n  cost J = {:.12}   final time = {}   max violation = {:.3e}\n  \
             {} homotopy steps ({} attempted), {} mesh nodes, {:.3} s\n",
            ocp.name,
            summary.status,
            summary.cost,
            summary.final_time,
            summary.max_violation,
            summary.homotopy_steps,
            summary.homotopy_attempts,
            summary.mesh_nodes,
            summary.wall_time_s
        );
        if !ok && summary.homotopy_steps == 0 {
            text.push_str("  (no step converged: the values above are those of the last iterate)\n");
        }
        if let Some(c) = &summary.certificate {
            text.push_str(&format!(
                "  certificate {}: minimum condition gap {:.1e}, min multiplier {:.1e}{}\n",
                if c.holds { "holds" } else { "FAILS" },
                c.minimum_gap,
                c.min_multiplier,
                c.hamiltonian_variation.map_or_else(String::new, |v| format!(", H variation {v:.1e} (autonomous)")),
            ));
        }
        for c in summary.constraints.iter().filter(|c| !c.active_arcs.is_empty()) {
            if c.active_arcs.iter().all(|[a, b]| a == b) {
                // Touch points (SCOP's interior points), not arcs.
                let (first, last) = (c.active_arcs[0][0], c.active_arcs[c.active_arcs.len() - 1][0]);
                let n = c.active_arcs.len();
                text.push_str(&format!("  active: {:<16} at {n} points in [{first:.4}, {last:.4}]\n", c.name));
                continue;
            }
            let arcs: Vec<String> = c.active_arcs.iter().map(|[a, b]| format!("[{a:.4}, {b:.4}]")).collect();
            text.push_str(&format!("  active: {:<16} on {}\n", c.name, arcs.join(", ")));
        }
        if !summary.jumps.is_empty() {
            let at: Vec<String> = summary.jumps.iter().map(|t| format!("{t:.4}")).collect();
            text.push_str(&format!(
                "  the control law's multipliers jump at t = {} (degenerate active-set changes; those \
                 intervals are below the jump floor and kept out of the residual test)\n",
                at.join(", ")
            ));
            let soft_tried = summary.designed_continuation.as_ref().is_some_and(|d| d.soft_rows.is_some());
            if !ok && !soft_tried {
                text.push_str(
                    "  hint: where a mixed (or FDA) row meets active control bounds its multiplier jumps, and \
                     Newton may stall there; a `softness` on that constraint makes it continuous \
                     (docs/problem-format.md; try `--softness 1e-4`)\n",
                );
            }
        }
        if let (Some(p), Some(j)) = (summary.penalty_integral, summary.penalized_cost) {
            text.push_str(&format!("  penalty (eq 33): cost with the penalty integral {j:.12}, integral {p:.6e}\n"));
        }
        for r in &summary.retried {
            text.push_str(&format!("  retried: {r}\n"));
        }
        if let Some(w) = &summary.warm_start {
            if let Some(st) = &w.stage {
                text.push_str(&format!(
                    "  {} on {} intervals: {}, J = {:.9}, {} iterations, {:.3} s\n",
                    st.method, st.intervals, st.status, st.cost, st.iterations, st.wall_time_s
                ));
            }
            text.push_str(&format!("  guess ({}): {}\n", w.source, w.message));
        }
        for r in &summary.rewrites {
            text.push_str(&format!("  rewritten (no [homotopy]): {r}\n"));
        }
        if let Some(r) = &summary.regularization {
            let fmt = |v: Option<f64>, p: usize| v.map_or_else(|| "-".to_owned(), |v| format!("{v:.p$e}"));
            text.push_str(&format!(
                "  regularization (no [homotopy], H not strictly convex in u): + {} in L; {} = {} -> {} ({}), \
                 bias estimate {}, regularized cost {}{}\n",
                r.term,
                r.weight,
                r.start,
                fmt(r.final_weight, 1),
                r.end,
                fmt(r.bias_estimate, 2),
                r.regularized_cost.map_or_else(|| "-".to_owned(), |v| format!("{v:.12}")),
                if r.final_time_anchor { "; tf pinned at its guess at c = 0 by (1 - c)(tf - tf_guess)^2" } else { "" },
            ));
        }
        if let Some(d) = &summary.designed_continuation {
            if d.first_solve.len() > 1 {
                text.push_str(&format!("  first solve (no [homotopy]) tried: {}\n", d.first_solve.join("; ")));
            }
            if let Some(r) = &d.soft_rows {
                text.push_str(&format!(
                    "  soft rows (the stage at {} failed with hard rows): the continued state constraints met as \
                     h - rho mu <= 0, rho = {:.3e} -> {:.3e}, reached {}, bias estimate {}\n",
                    r.after,
                    r.start,
                    r.end,
                    r.reached.map_or_else(|| "-".to_owned(), |v| format!("{v:.3e}")),
                    r.bias_estimate.map_or_else(|| "-".to_owned(), |v| format!("{v:.2e}")),
                ));
            }
            for c in &d.state_constraints {
                text.push_str(&format!(
                    "  state constraint `{}` (no [homotopy]): order {}, {}{}; relaxed by M = {:.3e} (max g without it {}), \
                     s: 1 -> 0 at dt = {}, dt reached {} of {}\n",
                    c.name,
                    c.order,
                    c.method,
                    if c.chosen { " (chosen by the solver)" } else { "" },
                    c.relaxation,
                    c.max_unconstrained.map_or_else(|| "-".to_owned(), |v| format!("{v:.3e}")),
                    c.dt_start,
                    c.dt_reached.map_or_else(|| "-".to_owned(), |v| format!("{v:.3e}")),
                    c.dt,
                ));
            }
        }
        if let Some(sc) = &summary.scop {
            let history: Vec<String> = sc.violation_history.iter().map(|v| format!("{v:.2e}")).collect();
            text.push_str(&format!(
                "  SCOP: {}, {} iterations, {} interior points, max g history {} (tol {:e})\n",
                sc.status,
                sc.iterations,
                sc.points.len(),
                history.join(" -> "),
                sc.tol
            ));
        }
        if let Some(m) = &summary.message {
            text.push_str(&format!("  {m}\n"));
        }
        text.push_str(&format!("  wrote {} ({} files and homotopy/)", out.display(), paths.len() - 1 + pngs));
        if ok {
            outln!("{text}")?;
        } else {
            errln!("{text}")?;
        }
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else if summary.status == "interrupted" {
        ExitCode::from(EXIT_INTERRUPTED)
    } else {
        ExitCode::FAILURE
    })
}
