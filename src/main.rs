//! The `pontryagin` command line: argument parsing and dispatch only; each subcommand
//! lives in its own file under `src/cli/`.
//!
//! ```text
//! pontryagin check FILE                    validate an OCP or BVP problem file, print the model
//! pontryagin bvp FILE [--out DIR]          solve a plain BVP file (bvp4c replacement)
//! pontryagin solve FILE [--out DIR] [--quiet] [--json] [--schedule NAME]
//!                                          zero guess -> homotopy -> optimal solution
//! pontryagin sweep FILE --vary NAME=start:stop:count... [--workers N] [--out DIR]
//!                                          a family of problems, in parallel, warm-started
//! pontryagin derive FILE [--latex]         print the derived necessary conditions
//! pontryagin verify FILE [--out DIR] [--nodes N] [--scheme S]
//!                                          indirect vs direct (NLP) solution
//! pontryagin compare FILE [--methods fda,penalty,scop,direct] [--out DIR] [--json]
//!                                          every state-constraint method, table + plots
//! pontryagin plot FILE... [--labels A,B] [--panels COLS]... [--scale N=F[:UNIT]]...
//!                 [--bounds N=LO:HI]... [--split COL] [--out FILE.svg]
//!                                          overlay solutions (CSV) in one grid of SVG panels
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
    /// Solve an OCP by the indirect method (the problem's homotopy, or the solver's designed
    /// continuation, or from a guess); write summary.json, solution.csv, homotopy/ and SVG plots.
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
        #[arg(long, value_enum, help = cli::method_help())]
        method: Option<cli::compare::StateMethodArg>,
        /// Penalty eps (eq 33) for constraints switched to the penalty by --method.
        #[arg(long, allow_hyphen_values = true, default_value_t = cli::compare::DEFAULT_PENALTY_EPS)]
        penalty_eps: f64,
        /// Every FDA / Taylor row and mixed constraint with this softness rho >= 0 instead of
        /// the file's (rows enforced as h - rho mu = 0 where active; 0: hard; stages moving
        /// a constant used only by the replaced softness are dropped).
        #[arg(long, allow_hyphen_values = true)]
        softness: Option<f64>,
        /// Start from this table (a solution.csv of `solve`, the direct.csv of `verify`, or
        /// any CSV with `t` and the states by name; costates `lambda_x` where present):
        /// the real problem is solved from it first, the continuation runs only if that fails.
        #[arg(long)]
        guess: Option<PathBuf>,
        /// How to start: `zero` (the continuation from the solver's own start, nothing
        /// else), `direct` (a coarse direct solve by IPOPT first, its solution as the guess).
        /// Either ignores the file's [guess]. Default: the file's [guess] if any, else the
        /// continuation, then, where IPOPT is built in and it failed, the direct start.
        #[arg(long, value_enum, conflicts_with = "guess")]
        init: Option<cli::solve::InitArg>,
        /// Also write a PNG of each figure, at twice its SVG pixel size.
        #[arg(long)]
        png: bool,
        #[command(flatten)]
        solver: cli::SolverArgs,
    },
    /// Solve a family of OCPs that differ in constants, fixed boundary values or a fixed tf,
    /// in parallel, each point from its solved neighbour; write sweep.csv, sweep.json,
    /// points/ and sweep.svg. Exit status 0 when every point converged, 1 when some did
    /// not, 130 when interrupted (Ctrl-C: the points under way finish, the others are
    /// skipped).
    Sweep {
        /// The OCP file (TOML with an [ocp] table).
        file: PathBuf,
        /// An axis: `NAME=start:stop:count` (evenly spaced, both ends included) or
        /// `NAME=v1,v2,...`; NAME is a constant of the file, `x_0` / `x_f` of a state with a
        /// fixed end, or a fixed `tf`. Several --vary make a grid of every combination.
        #[arg(long, required = true, allow_hyphen_values = true)]
        vary: Vec<String>,
        /// Worker threads; 0: one per core.
        #[arg(long, default_value_t = 0)]
        workers: usize,
        /// Solve every point from the problem's own start instead of its solved neighbour.
        #[arg(long)]
        cold: bool,
        /// Output directory [default: out/<file stem>_sweep].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar; print nothing when every point converged.
        #[arg(long)]
        quiet: bool,
        /// Print sweep.json to stdout.
        #[arg(long)]
        json: bool,
        /// Homotopy schedule of each point's own start [default: the problem's first].
        #[arg(long)]
        schedule: Option<String>,
        /// Also write a PNG of each figure, at twice its SVG pixel size.
        #[arg(long)]
        png: bool,
        #[command(flatten)]
        solver: cli::SolverArgs,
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
        /// Also write a PNG of each figure, at twice its SVG pixel size.
        #[arg(long)]
        png: bool,
        #[command(flatten)]
        solver: cli::SolverArgs,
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
        #[arg(long, allow_hyphen_values = true, default_value_t = cli::compare::DEFAULT_PENALTY_EPS)]
        eps: f64,
        /// Uniform mesh intervals of the direct solve.
        #[arg(long, default_value_t = cli::verify::DEFAULT_INTERVALS)]
        nodes: usize,
        /// Also write a PNG of each figure, at twice its SVG pixel size.
        #[arg(long)]
        png: bool,
        #[command(flatten)]
        solver: cli::SolverArgs,
    },
    /// Overlay several solutions (CSV tables with a time column: solution.csv of `solve`,
    /// the tables of examples/robots_direct.rs) in one grid of SVG panels, one colour per
    /// solution, bounds dashed.
    #[command(after_help = "Example (the paper's Fig. 16):\n  pontryagin plot out/abb/solution.csv out/abb_c/solution.csv \\\n    --labels unconstrained,constrained --panels q1,q2,q3 --panels w1,w2,w3 --panels u1,u2,u3 \\\n    --scale q1,q2,q3=deg:deg --scale w1,w2,w3=deg:deg/s --bounds w1,w2,w3=-100:100 --out out/fig16.svg")]
    Plot {
        /// The CSV files (header row, then numbers; one solution each, or several with --split).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Legend names, comma separated, one per file [default: the file stems, or their
        /// folders' names when the stems are equal].
        #[arg(long, value_delimiter = ',')]
        labels: Vec<String>,
        /// One row of panels, one panel per column (comma separated); repeat for more rows
        /// [default: one row per column common to all files].
        #[arg(long, value_name = "COLS")]
        panels: Vec<String>,
        /// Scale columns: NAMES=FACTOR[:UNIT], FACTOR a number or `deg` (180/pi), e.g.
        /// w1,w2=deg:deg/s or u1=8000:N m; repeatable.
        #[arg(long, value_name = "NAMES=FACTOR[:UNIT]")]
        scale: Vec<String>,
        /// Dashed bounds, in the scaled units: NAMES=LO:HI, either side may be empty (w2=:3);
        /// repeatable.
        #[arg(long, value_name = "NAMES=LO:HI", allow_hyphen_values = true)]
        bounds: Vec<String>,
        /// A text column naming the solution of each row: one series per distinct value.
        #[arg(long, value_name = "COLUMN")]
        split: Option<String>,
        /// The abscissa column.
        #[arg(long, default_value = "t")]
        x: String,
        /// Figure title [default: the labels].
        #[arg(long)]
        title: Option<String>,
        /// Output SVG file (`.svg` is appended if missing).
        #[arg(long, default_value = cli::plot::DEFAULT_OUT)]
        out: PathBuf,
        /// Also write the figure as PNG beside it (FILE.png), at twice its SVG pixel size.
        #[arg(long)]
        png: bool,
        /// Print nothing on success.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { file } => cli::check::run(&file),
        Command::Bvp { file, out, quiet } => cli::bvp::run(&file, out, quiet),
        Command::Solve { file, out, quiet, json, schedule, method, penalty_eps, softness, guess, init, png, solver } => {
            cli::solve::run(&cli::solve::SolveOptions { file, out, quiet, json, schedule, method, penalty_eps, softness, guess, init, png, solver })
        }
        Command::Sweep { file, vary, workers, cold, out, quiet, json, schedule, png, solver } => {
            cli::sweep::run(&cli::sweep::SweepOptions { file, vary, workers, cold, out, quiet, json, schedule, png, solver })
        }
        Command::Derive { file, latex, homotopy } => cli::derive::run(&file, latex, homotopy),
        Command::Verify { file, out, nodes, scheme, schedule, quiet, json, png, solver } => {
            cli::verify::run(&cli::verify::VerifyOptions { file, out, intervals: nodes, scheme, schedule, quiet, json, png, solver })
        }
        Command::Compare { file, methods, out, json, quiet, schedule, eps, nodes, png, solver } => {
            cli::compare::run(&cli::compare::CompareOptions { file, methods, out, json, quiet, schedule, eps, intervals: nodes, png, solver })
        }
        Command::Plot { files, labels, panels, scale, bounds, split, x, title, out, png, quiet } => {
            cli::plot::run(&cli::plot::PlotOptions {
                files,
                labels,
                panels,
                x,
                split,
                scales: scale,
                bounds,
                title,
                out: Some(out),
                png,
                quiet,
            })
        }
    };
    match result {
        Ok(code) => code,
        Err(err) => cli::stream::exit_code(&err),
    }
}
