//! The `pontryagin` command line: argument parsing and dispatch only; each subcommand
//! lives in its own file under `src/cli/`.
//!
//! ```text
//! pontryagin check FILE                    validate an OCP or BVP problem file, print the model
//! pontryagin bvp FILE [--out DIR]          solve a plain BVP file (bvp4c replacement)
//! pontryagin solve FILE [--out DIR] [--quiet] [--json] [--schedule NAME]
//!                                          zero guess -> homotopy -> optimal solution
//! pontryagin derive FILE [--latex]         print the derived necessary conditions
//! pontryagin verify FILE [--out DIR] [--nodes N] [--scheme S]
//!                                          indirect vs direct (NLP) solution
//! pontryagin compare FILE [--methods fda,penalty,scop,direct] [--out DIR] [--json]
//!                                          every state-constraint method, table + plots
//! ```

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Constrained optimal control by the indirect method (Pontryagin's conditions, homotopy
/// continuation, FDA for state constraints), and a boundary value problem solver.
#[derive(Debug, Parser)]
#[command(name = "pontryagin", version, about, max_term_width = 100)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a problem file (OCP or BVP) and print the model.
    Check {
        /// The problem file (TOML, see docs/problem-format.md).
        file: PathBuf,
    },
    /// Solve a plain BVP file; write solution.csv and summary.json.
    Bvp {
        /// The BVP file (TOML with a [bvp] table).
        file: PathBuf,
        /// Output directory [default: out/<file stem>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
    },
    /// Solve an OCP from a zero guess (indirect method, homotopy with automatic steps);
    /// write summary.json, solution.csv, homotopy/ and SVG plots.
    Solve {
        /// The OCP file (TOML with an [ocp] table).
        file: PathBuf,
        /// Output directory [default: out/<file stem>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar; print nothing on success.
        #[arg(long)]
        quiet: bool,
        /// Print summary.json to stdout.
        #[arg(long)]
        json: bool,
        /// Homotopy schedule [default: the problem's first].
        #[arg(long)]
        schedule: Option<String>,
    },
    /// Print the necessary conditions derived from an OCP file: Hamiltonian, costate
    /// equations, control law, multiplier formulas, boundary conditions.
    Derive {
        /// The OCP file (TOML with an [ocp] table).
        file: PathBuf,
        /// Print a LaTeX fragment instead of plain text.
        #[arg(long)]
        latex: bool,
        /// Print the whole homotopy family in c instead of the target problem (c = 1).
        #[arg(long)]
        homotopy: bool,
    },
    /// Solve an OCP by the indirect and by the direct method (collocation + IPOPT; needs
    /// the `ipopt` feature) and compare them; write verify.json and SVG plots.
    Verify {
        /// The OCP file (TOML with an [ocp] table).
        file: PathBuf,
        /// Output directory [default: out/<file stem>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Uniform mesh intervals of the direct solve.
        #[arg(long, default_value_t = cli::verify::DEFAULT_INTERVALS)]
        nodes: usize,
        /// Collocation scheme of the direct solve.
        #[arg(long, value_enum, default_value_t = cli::verify::SchemeArg::HermiteSimpson)]
        scheme: cli::verify::SchemeArg,
        /// Homotopy schedule of the indirect solve [default: the problem's first].
        #[arg(long)]
        schedule: Option<String>,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
        /// Print verify.json to stdout instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Solve an OCP with each state-constraint method (FDA, penalty, SCOP, direct); write
    /// compare.json and the phase / difference plots (the paper's Figs 6-7).
    Compare {
        /// The OCP file (TOML with an [ocp] table).
        file: PathBuf,
        /// Methods, comma separated.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "fda,penalty,scop,direct")]
        methods: Vec<cli::compare::MethodArg>,
        /// Output directory [default: out/<file stem>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print compare.json to stdout instead of the table.
        #[arg(long)]
        json: bool,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
        /// Homotopy schedule of the FDA solve [default: the problem's first]; the penalty and
        /// SCOP use the default schedule.
        #[arg(long)]
        schedule: Option<String>,
        /// Penalty eps (eq 33) for constraints the file declares with another method.
        #[arg(long, default_value_t = cli::compare::DEFAULT_PENALTY_EPS)]
        eps: f64,
        /// SCOP feasibility tolerance on max g.
        #[arg(long, default_value_t = 1e-3)]
        scop_tol: f64,
        /// Uniform mesh intervals of the direct solve.
        #[arg(long, default_value_t = cli::verify::DEFAULT_INTERVALS)]
        nodes: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { file } => cli::check::run(&file),
        Command::Bvp { file, out, quiet } => cli::bvp::run(&file, out, quiet),
        Command::Solve { file, out, quiet, json, schedule } => {
            cli::solve::run(&cli::solve::SolveOptions { file, out, quiet, json, schedule })
        }
        Command::Derive { file, latex, homotopy } => cli::derive::run(&file, latex, homotopy),
        Command::Verify { file, out, nodes, scheme, schedule, quiet, json } => {
            cli::verify::run(&cli::verify::VerifyOptions { file, out, intervals: nodes, scheme, schedule, quiet, json })
        }
        Command::Compare { file, methods, out, json, quiet, schedule, eps, scop_tol, nodes } => {
            cli::compare::run(&cli::compare::CompareOptions { file, methods, out, json, quiet, schedule, eps, scop_tol, intervals: nodes })
        }
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{err:#}");
            ExitCode::FAILURE
        }
    }
}
