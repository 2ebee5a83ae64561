//! `pontryagin bvp FILE [--out DIR]`: solve a plain BVP file, write solution.csv and
//! summary.json.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use super::stream::{errln, outln};

use super::outdir::OutputFolder;

use pontryagin::bvp;
use pontryagin::problem_file::{BvpFile, Problem};
use pontryagin::report::{BvpSummary, Table};

/// Solves the BVP of `file` and writes the output folder.
pub fn run(file: &Path, out: Option<PathBuf>, quiet: bool) -> Result<ExitCode> {
    let Some(problem) = super::read(file)? else { return Ok(ExitCode::FAILURE) };
    let BvpFile { model, settings } = match problem {
        Problem::Bvp(b) => *b,
        Problem::Ocp(_) => {
            anyhow::bail!(
                "{} is an optimal control problem ([ocp]); `pontryagin bvp` solves plain BVP files ([bvp])",
                file.display()
            )
        }
    };
    let target = out.unwrap_or_else(|| super::default_out_dir(file));
    let folder = OutputFolder::prepare(&target)?;
    let out = folder.staging().to_path_buf();
    let guess = model.initial_guess();
    let sol = bvp::solve(&model, &guess, &settings, None)
        .map_err(|e| anyhow::anyhow!("{}: cannot start the solver: {e}", file.display()))?;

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
    let (csv, json) = (folder.final_path(&csv), folder.final_path(&json));
    folder.commit()?;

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
            outln!("{line}")?;
            outln!("wrote {} and {}", csv.display(), json.display())?;
        } else {
            errln!("{line}\n{}", summary.message)?;
            errln!("wrote the last iterate to {}", csv.display())?;
        }
    }
    Ok(if converged { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
