//! The subcommands of the `pontryagin` binary, one file each; `main.rs` only parses the
//! arguments and dispatches here.

pub mod bvp;
pub mod check;
pub mod compare;
pub mod derive;
pub mod solve;
pub mod verify;

use std::path::{Path, PathBuf};

use anyhow::Result;

use pontryagin::ocp::{read_problem_file, Problem};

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

/// `out/<file stem>`.
pub fn default_out_dir(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or_else(|| "problem".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem)
}
