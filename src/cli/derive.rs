//! `pontryagin derive FILE [--latex] [--homotopy]`: print the necessary conditions derived
//! from an optimal control problem (Hamiltonian, costate equations, control law,
//! multipliers, boundary conditions), as text or as a LaTeX fragment; by default those of
//! the target problem (`c = 1`), with `--homotopy` the whole `c`-family.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;

use pontryagin::indirect::derive::{derive_report_ocp, DeriveOptions, Family};
use pontryagin::ocp::Problem;

/// Prints the derived conditions of the OCP in `file`.
pub fn run(file: &Path, latex: bool, homotopy: bool) -> Result<ExitCode> {
    let Some(problem) = super::read(file)? else {
        return Ok(ExitCode::FAILURE);
    };
    let ocp = match problem {
        Problem::Ocp(ocp) => *ocp,
        Problem::Bvp(_) => anyhow::bail!(
            "{} is a plain BVP file ([bvp]); `pontryagin derive` needs an optimal control problem ([ocp])",
            file.display()
        ),
    };
    let options = DeriveOptions {
        family: if homotopy { Family::Homotopy } else { Family::Target },
        ..DeriveOptions::default()
    };
    let report = derive_report_ocp(&ocp, options).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    if latex {
        print!("{}", report.to_latex());
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}
