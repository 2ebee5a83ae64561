//! `pontryagin derive FILE [--latex] [--homotopy]`: print the necessary conditions derived
//! from an optimal control problem (Hamiltonian, costate equations, control law,
//! multipliers, boundary conditions), as text or as a LaTeX fragment; by default those of
//! the target problem (`c = 1`), with `--homotopy` the whole `c`-family.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;

use pontryagin::indirect::derive::{derive_report_ocp, DeriveOptions, Family};

/// Prints the derived conditions of the OCP in `file`.
pub fn run(file: &Path, latex: bool, homotopy: bool) -> Result<ExitCode> {
    let Some(ocp) = super::read_ocp(file, "derive", "")? else {
        return Ok(ExitCode::FAILURE);
    };
    let options = DeriveOptions {
        family: if homotopy { Family::Homotopy } else { Family::Target },
        ..DeriveOptions::default()
    };
    let report = derive_report_ocp(&ocp, options).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    if latex {
        super::stream::out(format_args!("{}", report.to_latex()))?;
    } else {
        super::stream::out(format_args!("{report}"))?;
        if let Some(plan) = pontryagin::indirect::designed_continuation(&ocp).filter(|p| p.is_active()) {
            super::stream::out(format_args!("\n{plan}"))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
