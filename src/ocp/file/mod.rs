//! Problem files (TOML; format in docs/problem-format.md): an OCP file has a top-level
//! `[ocp]` table, a plain-BVP file a `[bvp]` table. Errors point at file:line:column.

mod bvp_file;
mod ocp_file;
mod raw;
mod reader;
mod solver;
mod strings;

use std::path::Path;

pub use bvp_file::{BvpFile, DEFAULT_GUESS_NODES};
pub use solver::{OverlayCheck, SettingProblem, SettingsError, SettingsOverlay};
pub use strings::StringMap;

use crate::ocp::diagnostic::{Diagnostic, FileError, SourceFile};
use crate::ocp::model::Ocp;
use reader::{toml_diagnostic, Reader};

/// What a problem file contains.
#[derive(Debug)]
pub enum Problem {
    /// An optimal control problem (`[ocp]` table).
    Ocp(Box<Ocp>),
    /// A plain boundary value problem (`[bvp]` table).
    Bvp(Box<BvpFile>),
}

/// A problem file: the problem, and the solver settings of its `[solver]` table (all
/// `None` without one; BVP files have none, their `[bvp]` table holds the tolerances).
#[derive(Debug)]
pub struct ProblemFile {
    /// The problem.
    pub problem: Problem,
    /// The `[solver]` table.
    pub solver: SettingsOverlay,
}

/// Reads and checks a problem file (the `[solver]` values are read, not range-checked: see
/// [`read_problem_file_with_solver`]). I/O errors are reported as a [`FileError`] too.
pub fn read_problem_file(path: impl AsRef<Path>) -> Result<Problem, FileError> {
    read_file(path.as_ref(), None).map(|f| f.problem)
}

/// [`read_problem_file`] with the `[solver]` table, whose values `check` validates (in the
/// library `indirect::SolveSettings::check_overlay`), each problem located at its key.
pub fn read_problem_file_with_solver(path: impl AsRef<Path>, check: OverlayCheck<'_>) -> Result<ProblemFile, FileError> {
    read_file(path.as_ref(), Some(check))
}

fn read_file(path: &Path, check: Option<OverlayCheck<'_>>) -> Result<ProblemFile, FileError> {
    let name = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => parse(&name, &text, check),
        Err(e) => Err(FileError {
            source_file: SourceFile::new(name, ""),
            diagnostics: vec![Diagnostic::new(format!("cannot read the file: {e}"))],
        }),
    }
}

/// Parses problem-file text; `name` is used in error locations (the `[solver]` values are
/// read, not range-checked: see [`parse_problem_with_solver`]).
pub fn parse_problem(name: &str, text: &str) -> Result<Problem, FileError> {
    parse(name, text, None).map(|f| f.problem)
}

/// [`parse_problem`] with the `[solver]` table, whose values `check` validates (see
/// [`read_problem_file_with_solver`]).
pub fn parse_problem_with_solver(name: &str, text: &str, check: OverlayCheck<'_>) -> Result<ProblemFile, FileError> {
    parse(name, text, Some(check))
}

fn parse(name: &str, text: &str, check: Option<OverlayCheck<'_>>) -> Result<ProblemFile, FileError> {
    let src = SourceFile::new(name, text);
    let fail = |src: &SourceFile, diagnostics: Vec<Diagnostic>| FileError {
        source_file: src.clone(),
        diagnostics,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| fail(&src, vec![toml_diagnostic(&e)]))?;
    let (is_ocp, is_bvp) = (table.contains_key("ocp"), table.contains_key("bvp"));
    let mut r = Reader::new(&src);
    let mut options = SettingsOverlay::default();
    let out = match (is_ocp, is_bvp) {
        (true, false) => {
            let raw: raw::RawOcpFile = toml::from_str(text).map_err(|e| fail(&src, vec![toml_diagnostic(&e)]))?;
            let ocp = ocp_file::convert(&mut r, &raw);
            // after the problem: the [solver] numbers may use its constants
            options = solver::convert(&mut r, &raw.solver, check);
            ocp.map(|o| Problem::Ocp(Box::new(o)))
        }
        (false, true) => {
            let raw: raw::RawBvpFile = toml::from_str(text).map_err(|e| {
                let mut d = toml_diagnostic(&e);
                if e.message().starts_with("unknown field `solver`") {
                    d = d.help("[solver] is for OCP files; a BVP file sets `tolerance` and `max_nodes` in its [bvp] table");
                }
                fail(&src, vec![d])
            })?;
            bvp_file::convert(&mut r, &raw).map(|b| Problem::Bvp(Box::new(b)))
        }
        (true, true) => {
            return Err(fail(&src, vec![Diagnostic::new("the file has both an [ocp] and a [bvp] table; a problem file is one or the other")]));
        }
        (false, false) => {
            return Err(fail(
                &src,
                vec![Diagnostic::new("not a problem file: expected a top-level [ocp] table (optimal control problem) or [bvp] table (boundary value problem)")
                    .help("see docs/problem-format.md")],
            ));
        }
    };
    match out {
        Some(problem) if r.diags.is_empty() => Ok(ProblemFile { problem, solver: options }),
        _ => {
            let mut diags = std::mem::take(&mut r.diags);
            diags.sort_by_key(|d| d.span.as_ref().map_or(usize::MAX, |s| s.start));
            Err(fail(&src, diags))
        }
    }
}

/// Reads an OCP file (an error if it is a BVP file).
pub fn read_ocp_file(path: impl AsRef<Path>) -> Result<Ocp, FileError> {
    let name = path.as_ref().display().to_string();
    match read_problem_file(path)? {
        Problem::Ocp(o) => Ok(*o),
        Problem::Bvp(_) => Err(FileError {
            source_file: SourceFile::new(name, ""),
            diagnostics: vec![Diagnostic::new("this is a BVP file ([bvp]); an optimal control problem ([ocp]) is needed here")],
        }),
    }
}
