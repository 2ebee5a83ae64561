//! The subcommands of the `pontryagin` binary, one file each; `main.rs` only parses the
//! arguments and dispatches here.

pub mod bvp;
pub mod check;
pub mod compare;
pub mod derive;
pub mod plot;
pub mod solve;
pub mod verify;

use std::path::{Path, PathBuf};

use anyhow::Result;

use pontryagin::direct::NlpSettings;
use pontryagin::homotopy::StepSettings;
use pontryagin::indirect::scop::ScopSettings;
use pontryagin::indirect::IndirectSettings;
use pontryagin::ocp::{Ocp, SolverLimits, SolverOptions};
use pontryagin::problem_file::{read_problem_file, read_problem_file_with_solver, Problem};

/// IPOPT tolerances of every direct solve the CLI runs (`verify`, `compare`): those of
/// bench/reference/direct_reference.py (tol = acceptable_tol = constr_viol_tol = 1e-12
/// there; 1e-10 here, which already puts the NLP error far below the discretization error
/// at N <= 1000), with exact bounds (`bound_relax_factor = 0`) so that the reported
/// violation is the true one.
pub fn verification_nlp_settings() -> NlpSettings {
    NlpSettings {
        tol: 1e-10,
        acceptable_tol: 1e-10,
        constr_viol_tol: 1e-10,
        bound_relax_factor: 0.0,
        ..NlpSettings::default()
    }
}

/// Reads a problem file; a bad file prints its diagnostics (no "Error:" prefix: they are
/// rendered already) and gives `None`.
pub fn read(file: &Path) -> Result<Option<Problem>> {
    match read_problem_file(file) {
        Ok(p) => Ok(Some(p)),
        Err(e) => {
            eprintln!("{e}");
            Ok(None)
        }
    }
}

/// Reads the optimal control problem of `file` for the subcommand `command`: `Ok(None)`
/// after printing the file's diagnostics, an error for a plain BVP file (`hint` is
/// inserted before the reason, e.g. where to send such a file instead).
pub fn read_ocp(file: &Path, command: &str, hint: &str) -> Result<Option<Ocp>> {
    match read(file)? {
        None => Ok(None),
        Some(Problem::Ocp(ocp)) => Ok(Some(*ocp)),
        Some(Problem::Bvp(_)) => anyhow::bail!(
            "{} is a plain BVP file ([bvp]); {hint}`pontryagin {command}` needs an optimal control problem ([ocp])",
            file.display()
        ),
    }
}

/// The help heading of the solver flags.
const SOLVER_HEADING: &str = "Solver (override the file's [solver])";

/// `{what} [default: [solver] {key}, else {default}]`: the help text of a solver flag, with
/// the library's default (so that `--help` cannot drift from it).
fn solver_help(what: &str, key: &str, default: impl std::fmt::Display) -> String {
    format!("{what} [default: [solver] {key}, else {default}]")
}

/// Help of `--scop-tol` (`solve`, `compare`), with the default of `DEFAULT_SCOP_TOL`.
pub fn scop_tol_help() -> String {
    solver_help(
        "SCOP feasibility tolerance on max g (state constraints with method = \"scop\")",
        "scop_tol",
        format!("{:e}", pontryagin::ocp::DEFAULT_SCOP_TOL),
    )
}

/// Help of `solve --method`, with the FDA step of `compare::DEFAULT_FDA_DT`.
pub fn method_help() -> String {
    format!(
        "Solve every state constraint by this method instead of the file's (a constraint already in that \
         method keeps its settings; others get dt = {:e} for the FDA, --penalty-eps for the penalty)",
        compare::DEFAULT_FDA_DT
    )
}

/// The BVP settings of an indirect solve without options ([`IndirectSettings::default`]).
fn bvp_defaults() -> pontryagin::bvp::BvpSettings {
    IndirectSettings::default().bvp
}

/// The solver options on the command line of `solve`, `verify` and `compare`; each one
/// given wins over the same key of the file's `[solver]` table (docs/problem-format.md).
/// The help texts show the defaults of [`IndirectSettings`] and [`StepSettings`]. Numeric
/// flags accept values that start with `-` (`allow_hyphen_values`; clap's negative-number
/// test refuses `-1e-3`), so that a negative value gets the flag's own message.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SolverArgs {
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("BVP residual tolerance", "tol of the file", format!("{:e}", bvp_defaults().tol)))]
    pub tol: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("BVP boundary-condition tolerance", "bc_tol", "the tolerance"))]
    pub bc_tol: Option<f64>,
    #[arg(long, help_heading = SOLVER_HEADING,
          help = solver_help("Maximal BVP mesh nodes", "max_nodes", bvp_defaults().max_nodes))]
    pub max_nodes: Option<usize>,
    #[arg(long, help_heading = SOLVER_HEADING,
          help = solver_help("Maximal Newton iterations per BVP mesh", "max_newton_iterations", bvp_defaults().max_newton_iterations))]
    pub max_newton_iterations: Option<usize>,
    #[arg(long, help_heading = SOLVER_HEADING,
          help = solver_help("Meshes on which Newton may fail before a BVP solve gives up", "max_newton_failures", bvp_defaults().max_newton_failures))]
    pub max_newton_failures: Option<usize>,
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("Intervals narrower than this times tol (b - a) count as resolved (jumps of the right-hand side)", "jump_width", bvp_defaults().jump_width))]
    pub jump_width: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("First homotopy step, fraction of a stage", "initial_step", StepSettings::default().initial_step))]
    pub initial_step: Option<f64>,
    // Shown as 1/8192 (1/DEFAULT_MIN_STEP).
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("Smallest homotopy step", "min_step", format!("1/{}", 1.0 / StepSettings::default().min_step)))]
    pub min_step: Option<f64>,
    #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
          help = solver_help("Largest homotopy step", "max_step", StepSettings::default().max_step))]
    pub max_step: Option<f64>,
    #[arg(long, help_heading = SOLVER_HEADING,
          help = solver_help("Attempted homotopy steps per stage before giving up", "max_steps", StepSettings::default().max_steps))]
    pub max_steps: Option<usize>,
}

impl SolverArgs {
    /// The flags as solver options; `scop_tol` is a flag of its own (`solve`, `compare`).
    pub fn options(&self, scop_tol: Option<f64>) -> SolverOptions {
        SolverOptions {
            tol: self.tol,
            bc_tol: self.bc_tol,
            max_nodes: self.max_nodes,
            max_newton_iterations: self.max_newton_iterations,
            max_newton_failures: self.max_newton_failures,
            jump_width: self.jump_width,
            initial_step: self.initial_step,
            min_step: self.min_step,
            max_step: self.max_step,
            max_steps: self.max_steps,
            scop_tol,
        }
    }
}

/// The settings a run uses: the library defaults, the file's `[solver]`, the flags, in
/// increasing precedence (key by key).
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub indirect: IndirectSettings,
    pub steps: StepSettings,
    /// The SCOP loop's settings: the defaults with `tol` from `scop_tol`.
    pub scop: ScopSettings,
}

/// Merges `flags` over `file` (see [`RunSettings`]); an invalid combination (e.g. a
/// `--max-step` below the file's `min_step`) is an error naming the keys.
pub fn run_settings(flags: &SolverOptions, file: &SolverOptions) -> Result<RunSettings> {
    let merged = flags.or(file);
    let problems = merged.problems(&SolverLimits::SETTINGS);
    if !problems.is_empty() {
        let reasons: Vec<String> = problems.into_iter().map(|(_, m)| m).collect();
        anyhow::bail!("invalid solver options (command line over the file's [solver]): {}", reasons.join("; "));
    }
    let (indirect, steps) = merged.settings();
    let scop = ScopSettings { tol: merged.scop_tol_or_default(), ..ScopSettings::default() };
    Ok(RunSettings { indirect, steps, scop })
}

/// [`read_ocp`] with the file's `[solver]` options.
pub fn read_ocp_with_solver(file: &Path, command: &str, hint: &str) -> Result<Option<(Ocp, SolverOptions)>> {
    let f = match read_problem_file_with_solver(file) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{e}");
            return Ok(None);
        }
    };
    match f.problem {
        Problem::Ocp(ocp) => Ok(Some((*ocp, f.solver))),
        Problem::Bvp(_) => anyhow::bail!(
            "{} is a plain BVP file ([bvp]); {hint}`pontryagin {command}` needs an optimal control problem ([ocp])",
            file.display()
        ),
    }
}

/// `out/<file stem>`.
pub fn default_out_dir(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or_else(|| "problem".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem)
}
