//! Problem files of either kind, and the plain BVP that a `[bvp]` file states.
//!
//! A problem file holds an optimal control problem (`[ocp]`, read by `ocp::file` into an
//! `Ocp`) or a plain boundary value problem (`[bvp]`, read here into a [`BvpModel`], which
//! implements `bvp::BvpProblem` through compiled tapes). This module sits above both `ocp`
//! and `bvp`: the BVP model needs the solver's interface, the reader of either kind needs
//! both models, and `ocp` (the model layer) must know nothing of the BVP solver. The
//! shared pieces of every file (TOML shapes with spans, formula reader, diagnostics,
//! `[definitions]`) are those of `ocp::file`.
//!
//! - [`read_problem_file`] / [`parse_problem`]: either kind, as a [`Problem`];
//! - [`BvpFile`]: a BVP file's model and the solver settings it asks for;
//! - [`bvp_model`]: the model and the names of its boundary symbols.

mod bvp_file;
pub mod bvp_model;

use std::path::Path;

pub use bvp_file::{BvpFile, DEFAULT_GUESS_NODES};
pub use bvp_model::{BvpModel, GuessSpec};

use crate::ocp::file::reader::{toml_diagnostic, Reader};
use crate::ocp::file::{convert_ocp_file, file_error, file_kind, finish, read_text, FileKind};
use crate::ocp::{FileError, Ocp, OverlayCheck, SettingsOverlay, SourceFile};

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
    /// The problem the file states.
    pub problem: Problem,
    /// The `[solver]` table's settings.
    pub solver: SettingsOverlay,
    /// An OCP file's `[guess]` table (a table's path resolved against the file's folder).
    pub guess: Option<crate::ocp::GuessSpec>,
}

/// Reads and checks a problem file of either kind (the `[solver]` values are read, not
/// range-checked: see [`read_problem_file_with_solver`]). I/O errors are reported as a
/// [`FileError`] too.
pub fn read_problem_file(path: impl AsRef<Path>) -> Result<Problem, FileError> {
    let (name, text) = read_text(path.as_ref())?;
    parse(&name, &text, None).map(|f| f.problem)
}

/// [`read_problem_file`] with the `[solver]` table, whose values `check` validates (in the
/// library `indirect::SolveSettings::check_overlay`), each problem located at its key.
pub fn read_problem_file_with_solver(path: impl AsRef<Path>, check: OverlayCheck<'_>) -> Result<ProblemFile, FileError> {
    let (name, text) = read_text(path.as_ref())?;
    let mut f = parse(&name, &text, Some(check))?;
    f.guess = f.guess.map(|g| g.relative_to(path.as_ref()));
    Ok(f)
}

/// Parses problem-file text of either kind; `name` is used in error locations (the
/// `[solver]` values are read, not range-checked).
pub fn parse_problem(name: &str, text: &str) -> Result<Problem, FileError> {
    parse(name, text, None).map(|f| f.problem)
}

/// [`parse_problem`] with the `[solver]` table, whose values `check` validates.
pub fn parse_problem_with_solver(name: &str, text: &str, check: OverlayCheck<'_>) -> Result<ProblemFile, FileError> {
    parse(name, text, Some(check))
}

/// Either kind of file, with an optional check of the `[solver]` values.
fn parse(name: &str, text: &str, check: Option<OverlayCheck<'_>>) -> Result<ProblemFile, FileError> {
    let src = SourceFile::new(name, text);
    match file_kind(&src, text)? {
        FileKind::Ocp => {
            let f = convert_ocp_file(&src, text, check)?;
            Ok(ProblemFile { problem: Problem::Ocp(Box::new(f.ocp)), solver: f.solver, guess: f.guess })
        }
        FileKind::Bvp => {
            let raw: bvp_file::RawBvpFile = toml::from_str(text).map_err(|e| {
                let mut d = toml_diagnostic(&e);
                if e.message().starts_with("unknown field `solver`") {
                    d = d.help("[solver] is for OCP files; a BVP file sets `tolerance` and `max_nodes` in its [bvp] table");
                }
                file_error(&src, vec![d])
            })?;
            let mut r = Reader::new(&src);
            let bvp = bvp_file::convert(&mut r, &raw);
            let bvp = finish(&src, &mut r, bvp)?;
            Ok(ProblemFile { problem: Problem::Bvp(Box::new(bvp)), solver: SettingsOverlay::default(), guess: None })
        }
    }
}
