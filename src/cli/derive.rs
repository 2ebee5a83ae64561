//! `pontryagin derive FILE [--latex]`: print the necessary conditions derived from an
//! optimal control problem (Hamiltonian, costate equations, control law, multipliers,
//! boundary conditions), as text or as a LaTeX fragment.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;

use pontryagin::indirect::derive_report;
use pontryagin::ocp::Problem;

/// Prints the derived conditions of the OCP in `file`.
pub fn run(file: &Path, latex: bool) -> Result<ExitCode> {
    let Some(problem) = super::read(file)? else { return Ok(ExitCode::FAILURE) };
    let ocp = match problem {
        Problem::Ocp(ocp) => *ocp,
        Problem::Bvp(_) => anyhow::bail!(
            "{} is a plain BVP file ([bvp]); `pontryagin derive` needs an optimal control problem ([ocp])",
            file.display()
        ),
    };
    let report = derive_report(&ocp).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    if latex {
        print!("{}", report.to_latex());
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}
