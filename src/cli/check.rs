//! `pontryagin check FILE`: validate a problem file and print the model.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use super::stream::outln;

use pontryagin::problem_file::{GuessSpec, Problem};

/// Prints the model of a valid file (and, for a BVP, its solver settings).
pub fn run(file: &Path) -> Result<ExitCode> {
    let Some(problem) = super::read(file)? else { return Ok(ExitCode::FAILURE) };
    match problem {
        Problem::Ocp(ocp) => {
            outln!("{ocp}")?;
            if let Some(plan) = pontryagin::indirect::designed_continuation(&ocp).filter(|p| p.is_active()) {
                outln!("{}", plan.to_string().trim_end())?;
            }
        }
        Problem::Bvp(b) => {
            outln!("{}", b.model)?;
            let guess = match &b.model.guess {
                GuessSpec::Formulas { nodes, .. } => format!("formulas on {nodes} nodes per region"),
                GuessSpec::Table { t, .. } => format!("table on {} nodes", t.len()),
            };
            outln!(
                "solver: tolerance {}, max_nodes {}, initial guess: {guess}",
                b.settings.tol, b.settings.max_nodes
            )?;
        }
    }
    outln!("ok: {} is valid", file.display())?;
    Ok(ExitCode::SUCCESS)
}
