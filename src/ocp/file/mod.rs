//! OCP problem files (TOML; format in docs/problem-format.md): a top-level `[ocp]` table
//! into an [`Ocp`], and the optional `[solver]` table into a [`SettingsOverlay`]. Errors point
//! at file:line:column.
//!
//! The pieces every problem file shares (the TOML shapes with spans, the formula reader
//! with its diagnostics, `[definitions]`) are `pub(crate)` here, so that the reader of
//! plain-BVP files (`crate::problem_file`, a layer above `bvp`) uses them; `ocp` itself
//! knows nothing of the BVP file model.

mod ocp_file;
pub(crate) mod raw;
pub(crate) mod reader;
mod solver;
pub(crate) mod strings;

use std::path::Path;

pub use solver::{OverlayCheck, SettingProblem, SettingsError, SettingsOverlay};
pub use strings::StringMap;

use crate::ocp::diagnostic::{Diagnostic, FileError, SourceFile};
use crate::ocp::model::Ocp;
use reader::{toml_diagnostic, Reader};

/// An OCP file: the problem, and the solver settings of its `[solver]` table (all `None`
/// without one).
#[derive(Debug)]
pub struct OcpFile {
    /// The optimal control problem of the `[ocp]` file.
    pub ocp: Ocp,
    /// The `[solver]` table's settings.
    pub solver: SettingsOverlay,
    /// The `[guess]` table, if any.
    pub guess: Option<GuessSpec>,
}

/// An OCP file's `[guess]` table: a starting trajectory for the solve (the problem stays
/// separate from it, as from the `[solver]` table).
#[derive(Debug, Clone, PartialEq)]
pub enum GuessSpec {
    /// `file = "path.csv"`: a table with `t` and the states (as `solve` writes
    /// `solution.csv`); a relative path is relative to the problem file's folder.
    Table {
        /// The path (resolved against the file's folder when read from a file).
        path: std::path::PathBuf,
    },
    /// Formulas of `t` (and constants, `t0`, `tf`) for states and costates (`lambda_x`),
    /// sampled at `nodes` equally spaced times over `[t0, tf]` (`tf`: its guess if free).
    Formulas {
        /// Equally spaced sample times (default [`DEFAULT_GUESS_NODES`]).
        nodes: usize,
        /// `(name, formula)`: a state or `lambda_<state>`.
        values: Vec<(String, crate::expr::Expr)>,
    },
}

/// Sample times of a `[guess]` given by formulas when `nodes` is not set.
pub const DEFAULT_GUESS_NODES: usize = 101;

/// Which kind of problem a file declares by its top-level table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FileKind {
    /// `[ocp]`: an optimal control problem.
    Ocp,
    /// `[bvp]`: a plain boundary value problem.
    Bvp,
}

/// A [`FileError`] in `src` with these diagnostics.
pub(crate) fn file_error(src: &SourceFile, diagnostics: Vec<Diagnostic>) -> FileError {
    FileError { source_file: src.clone(), diagnostics }
}

/// The text of the file at `path`, and the name used in error locations; an I/O error is a
/// [`FileError`] too.
pub(crate) fn read_text(path: &Path) -> Result<(String, String), FileError> {
    use std::io::Read;
    let name = path.display().to_string();
    let fail = |message: String| FileError {
        source_file: SourceFile::new(name.clone(), ""),
        diagnostics: vec![Diagnostic::new(message)],
    };
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    let mut bytes = Vec::new();
    // One byte past the limit tells a too-large file (or an endless one, /dev/zero) apart.
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read the file: {e}")))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(fail(format!("the file is larger than {} MiB, the limit for a problem file", MAX_FILE_BYTES >> 20)));
    }
    let text = String::from_utf8(bytes).map_err(|e| fail(format!("cannot read the file: not UTF-8 text ({e})")))?;
    Ok((name, text))
}

/// The largest problem file read: far above any hand-written or generated model (the
/// shipped examples are under 10 KB, a `[guess_table]` of 10^4 rows about 1 MB), and a bound on
/// the memory a wrong path (`/dev/zero`) can take.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The kind of problem file `text` is: TOML syntax errors, both tables or neither are
/// errors.
pub(crate) fn file_kind(src: &SourceFile, text: &str) -> Result<FileKind, FileError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| file_error(src, vec![toml_diagnostic(&e)]))?;
    match (table.contains_key("ocp"), table.contains_key("bvp")) {
        (true, false) => Ok(FileKind::Ocp),
        (false, true) => Ok(FileKind::Bvp),
        (true, true) => Err(file_error(
            src,
            vec![Diagnostic::new("the file has both an [ocp] and a [bvp] table; a problem file is one or the other")],
        )),
        (false, false) => Err(file_error(
            src,
            vec![Diagnostic::new("not a problem file: expected a top-level [ocp] table (optimal control problem) or [bvp] table (boundary value problem)")
                .help("see docs/problem-format.md")],
        )),
    }
}

/// The result of a reader: `out` if it gave one and reported nothing, else the reader's
/// diagnostics in file order.
pub(crate) fn finish<T>(src: &SourceFile, r: &mut Reader<'_>, out: Option<T>) -> Result<T, FileError> {
    match out {
        Some(v) if r.diags.is_empty() => Ok(v),
        _ => {
            let mut diags = std::mem::take(&mut r.diags);
            diags.sort_by_key(|d| d.span.as_ref().map_or(usize::MAX, |s| s.start));
            Err(file_error(src, diags))
        }
    }
}

/// Reads the `[ocp]` file `text` (its kind already checked by [`file_kind`]); `check`, if
/// given, validates the `[solver]` values, each problem located at its key.
pub(crate) fn convert_ocp_file(src: &SourceFile, text: &str, check: Option<OverlayCheck<'_>>) -> Result<OcpFile, FileError> {
    let raw: raw::RawOcpFile = toml::from_str(text).map_err(|e| file_error(src, vec![toml_diagnostic(&e)]))?;
    let mut r = Reader::new(src);
    let ocp = ocp_file::convert(&mut r, &raw);
    // after the problem: the [solver] numbers may use its constants
    let solver = solver::convert(&mut r, &raw.solver, check);
    let guess = ocp.as_ref().and_then(|o| ocp_file::guess(&mut r, &raw.guess, o));
    finish(src, &mut r, ocp.map(|ocp| OcpFile { ocp, solver, guess }))
}

/// Parses OCP-file text with its `[solver]` table, whose values `check` validates (in the
/// library `indirect::SolveSettings::check_overlay`); `name` is used in error locations. A
/// plain-BVP file is an error here (`crate::problem_file` reads either kind).
pub fn parse_ocp_with_solver(name: &str, text: &str, check: OverlayCheck<'_>) -> Result<OcpFile, FileError> {
    parse_ocp_file(name, text, Some(check))
}

/// [`parse_ocp_with_solver`] with an optional check of the `[solver]` values.
fn parse_ocp_file(name: &str, text: &str, check: Option<OverlayCheck<'_>>) -> Result<OcpFile, FileError> {
    let src = SourceFile::new(name, text);
    match file_kind(&src, text)? {
        FileKind::Ocp => convert_ocp_file(&src, text, check),
        FileKind::Bvp => Err(FileError {
            source_file: SourceFile::new(name, ""),
            diagnostics: vec![Diagnostic::new("this is a BVP file ([bvp]); an optimal control problem ([ocp]) is needed here")],
        }),
    }
}

/// Parses OCP-file text without its `[solver]` table's values range-checked (they are read;
/// a solve validates its settings).
pub fn parse_ocp(name: &str, text: &str) -> Result<Ocp, FileError> {
    parse_ocp_file(name, text, None).map(|f| f.ocp)
}

/// Reads and checks an OCP file with its `[solver]` table, whose values `check` validates
/// (an error if it is a BVP file). I/O errors are reported as a [`FileError`] too.
pub fn read_ocp_file_with_solver(path: impl AsRef<Path>, check: OverlayCheck<'_>) -> Result<OcpFile, FileError> {
    let (name, text) = read_text(path.as_ref())?;
    let mut f = parse_ocp_with_solver(&name, &text, check)?;
    f.guess = f.guess.map(|g| g.relative_to(path.as_ref()));
    Ok(f)
}

impl GuessSpec {
    /// A table's relative path resolved against the folder of the problem file `file`.
    #[must_use]
    pub fn relative_to(self, file: &Path) -> Self {
        match self {
            GuessSpec::Table { path } if path.is_relative() => GuessSpec::Table {
                path: file.parent().map_or_else(|| path.clone(), |d| d.join(&path)),
            },
            other => other,
        }
    }
}

/// Reads and checks an OCP file (an error if it is a BVP file; the `[solver]` values are
/// read, not range-checked).
pub fn read_ocp_file(path: impl AsRef<Path>) -> Result<Ocp, FileError> {
    let (name, text) = read_text(path.as_ref())?;
    parse_ocp(&name, &text)
}
