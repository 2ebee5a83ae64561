//! The `pontryagin` command line.
//!
//! ```text
//! pontryagin check FILE              validate an OCP or BVP problem file, print the model
//! pontryagin bvp FILE [--out DIR]    solve a plain BVP file (bvp4c replacement)
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use pontryagin::bvp;
use pontryagin::ocp::{read_problem_file, BvpFile, GuessSpec, Problem};
use pontryagin::report::{BvpSummary, Table};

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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { file } => check(&file),
        Command::Bvp { file, out, quiet } => solve_bvp(&file, out, quiet),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{err:#}");
            ExitCode::FAILURE
        }
    }
}

/// Reads a problem file; a bad file prints its diagnostics (no "Error:" prefix: they are
/// rendered already).
fn read(file: &Path) -> Result<Option<Problem>> {
    match read_problem_file(file) {
        Ok(p) => Ok(Some(p)),
        Err(e) => {
            eprintln!("{e}");
            Ok(None)
        }
    }
}

fn check(file: &Path) -> Result<ExitCode> {
    let Some(problem) = read(file)? else { return Ok(ExitCode::FAILURE) };
    match problem {
        Problem::Ocp(ocp) => println!("{ocp}"),
        Problem::Bvp(b) => {
            println!("{}", b.model);
            let guess = match &b.model.guess {
                GuessSpec::Formulas { nodes, .. } => format!("formulas on {nodes} nodes per region"),
                GuessSpec::Table { t, .. } => format!("table on {} nodes", t.len()),
            };
            println!(
                "solver: tolerance {}, max_nodes {}, initial guess: {guess}",
                b.settings.tol, b.settings.max_nodes
            );
        }
    }
    println!("ok: {} is valid", file.display());
    Ok(ExitCode::SUCCESS)
}

fn solve_bvp(file: &Path, out: Option<PathBuf>, quiet: bool) -> Result<ExitCode> {
    let Some(problem) = read(file)? else { return Ok(ExitCode::FAILURE) };
    let BvpFile { model, settings } = match problem {
        Problem::Bvp(b) => *b,
        Problem::Ocp(_) => {
            anyhow::bail!(
                "{} is an optimal control problem ([ocp]); `pontryagin bvp` solves plain BVP files ([bvp])",
                file.display()
            )
        }
    };
    let out = out.unwrap_or_else(|| default_out_dir(file));
    let guess = model.initial_guess();
    let sol = bvp::solve(&model, &guess, &settings, None)
        .map_err(|e| anyhow::anyhow!("{}: cannot start the solver: {e}", file.display()))?;

    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut columns = vec!["t".to_string()];
    columns.extend(model.variables.iter().cloned());
    columns.extend(model.variables.iter().map(|v| format!("d{v}/dt")));
    let mut table = Table::new(columns);
    let n = sol.n;
    for (k, &t) in sol.mesh.iter().enumerate() {
        let mut row = vec![t];
        row.extend_from_slice(&sol.y[k * n..(k + 1) * n]);
        row.extend_from_slice(&sol.yp[k * n..(k + 1) * n]);
        table.push(row);
    }
    let csv = out.join("solution.csv");
    table.write_file(&csv).with_context(|| format!("cannot write {}", csv.display()))?;
    let summary = BvpSummary::new(&model.name, &sol, &model.variables, &model.parameters);
    let json = out.join("summary.json");
    pontryagin::report::write_json(&json, &summary).with_context(|| format!("cannot write {}", json.display()))?;

    let converged = sol.status.is_converged();
    if !quiet || !converged {
        let params: Vec<String> = summary.parameters.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let line = format!(
            "{}: {} nodes, max residual {:.2e}, bc residual {:.2e}{}, {:.3} s",
            summary.status,
            summary.nodes,
            summary.max_residual,
            summary.bc_residual,
            if params.is_empty() { String::new() } else { format!(", {}", params.join(", ")) },
            summary.wall_time_s
        );
        if converged {
            println!("{line}");
            println!("wrote {} and {}", csv.display(), json.display());
        } else {
            eprintln!("{line}\n{}", summary.message);
            eprintln!("wrote the last iterate to {}", csv.display());
        }
    }
    Ok(if converged { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// `out/<file stem>`.
fn default_out_dir(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or_else(|| "problem".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem)
}
