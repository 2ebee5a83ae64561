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
use pontryagin::ocp::{read_problem_file, Ocp, Problem};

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

/// `out/<file stem>`.
pub fn default_out_dir(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or_else(|| "problem".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem)
}
