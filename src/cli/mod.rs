//! The subcommands of the `pontryagin` binary, one file each; `main.rs` only parses the
//! arguments and dispatches here.

pub mod bvp;
pub mod check;
pub mod compare;
pub mod derive;
pub mod outdir;
pub mod plot;
pub mod solve;
pub mod stream;
pub mod sweep;
pub mod verify;

use std::path::{Path, PathBuf};

use anyhow::Result;

use pontryagin::direct::NlpSettings;
use pontryagin::ocp::{Ocp, SettingsOverlay};
use pontryagin::problem_file::{read_problem_file_with_solver, Problem, ProblemFile};
use pontryagin::SolveSettings;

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

/// Reads a problem file with its `[solver]` table (checked over the default settings); a
/// bad file prints its diagnostics (no "Error:" prefix: they are rendered already) and gives
/// `None`.
pub fn read_file(file: &Path) -> Option<ProblemFile> {
    match read_problem_file_with_solver(file, &SolveSettings::check_overlay) {
        Ok(f) => Some(f),
        Err(e) => {
            let _ = stream::errln!("{e}");
            None
        }
    }
}

/// [`read_file`] without the `[solver]` table.
pub fn read(file: &Path) -> Result<Option<Problem>> {
    Ok(read_file(file).map(|f| f.problem))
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

/// The help heading of the solver flags.
const SOLVER_HEADING: &str = "Solver (override the file's [solver])";

/// `{what} [default: [solver] {key}, else {default}]`: the help text of a solver flag, from
/// the knob's doc line and the library's default (so that `--help` cannot drift from it).
fn solver_help(doc: &str, key: &str, default: Option<impl DefaultText>) -> String {
    let default = default.map_or_else(|| "none".to_owned(), |v| v.text());
    format!("{} [default: [solver] {key}, else {default}]", doc.trim().trim_end_matches('.'))
}

/// How `--help` shows a knob's default.
trait DefaultText {
    /// The text.
    fn text(&self) -> String;
}

impl DefaultText for f64 {
    /// Small values in exponent form (`1e-6`, `1.220703125e-4`), others plainly.
    fn text(&self) -> String {
        if *self != 0.0 && self.abs() < 1e-2 {
            format!("{self:e}")
        } else {
            format!("{self}")
        }
    }
}

impl DefaultText for usize {
    fn text(&self) -> String {
        self.to_string()
    }
}

/// Generates [`SolverArgs`], one flag per knob of `pontryagin::solver_knobs!`.
macro_rules! solver_args_items {
    ($( $(#[doc = $doc:literal])* $key:ident : $ty:ty => $($t0:ident $(. $tn:ident)*),+ ; )*) => {
        /// The solver flags of `solve`, `verify` and `compare`, one per knob of the
        /// `[solver]` table (the key with `-` for `_`); each one given wins over the same key
        /// of the file (docs/problem-format.md). The help texts show the defaults of
        /// [`SolveSettings`]. Numeric flags accept values that start with `-`
        /// (`allow_hyphen_values`; clap's negative-number test refuses `-1e-3`), so that a
        /// negative value gets the setting's own message.
        #[derive(Debug, Clone, Default, clap::Args)]
        pub struct SolverArgs {
            $(
                #[arg(long, allow_hyphen_values = true, help_heading = SOLVER_HEADING,
                      help = solver_help(concat!($($doc),*), stringify!($key), SolveSettings::default().knob_values().$key))]
                pub $key: Option<$ty>,
            )*
        }

        impl SolverArgs {
            /// The flags as an overlay of the settings.
            pub fn overlay(&self) -> SettingsOverlay {
                SettingsOverlay { $( $key: self.$key, )* }
            }
        }
    };
}

pontryagin::solver_knobs!(solver_args_items);

/// The settings a run uses: the library defaults, the file's `[solver]`, the flags, in
/// increasing precedence (key by key); an invalid combination (e.g. a `--max-step` below
/// the file's `min_step`) is an error naming the keys.
pub fn run_settings(flags: &SettingsOverlay, file: &SettingsOverlay) -> Result<SolveSettings> {
    let settings = SolveSettings::default().overlaid(&flags.or(file));
    settings.validate().map_err(|e| anyhow::anyhow!("invalid solver options (command line over the file's [solver]): {e}"))?;
    Ok(settings)
}

/// Help of `solve --method`, with the FDA step of `compare::DEFAULT_FDA_DT`.
pub fn method_help() -> String {
    format!(
        "Solve every state constraint by this method instead of the file's (a constraint already in that \
         method keeps its settings; others get dt = {:e} for the FDA, --penalty-eps for the penalty)",
        compare::DEFAULT_FDA_DT
    )
}

/// [`read_ocp`] with the file's `[solver]` table.
pub fn read_ocp_with_solver(file: &Path, command: &str, hint: &str) -> Result<Option<(Ocp, SettingsOverlay)>> {
    Ok(read_ocp_with_guess(file, command, hint)?.map(|(o, s, _)| (o, s)))
}

/// [`read_ocp_with_solver`] with the file's `[guess]` table.
pub fn read_ocp_with_guess(file: &Path, command: &str, hint: &str) -> Result<Option<(Ocp, SettingsOverlay, Option<pontryagin::ocp::GuessSpec>)>> {
    let Some(f) = read_file(file) else { return Ok(None) };
    match f.problem {
        Problem::Ocp(ocp) => Ok(Some((*ocp, f.solver, f.guess))),
        Problem::Bvp(_) => anyhow::bail!(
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

#[cfg(test)]
mod tests {
    use clap::Parser;
    use pontryagin::ocp::SettingsOverlay;
    use pontryagin::problem_file::parse_problem_with_solver;

    use super::SolverArgs;

    /// The solver flags alone.
    #[derive(Debug, Parser)]
    struct Flags {
        #[command(flatten)]
        solver: SolverArgs,
    }

    /// The `[solver]` table of examples/van_der_pol_unconstrained.toml with `table`
    /// appended, read without range checks.
    fn file_overlay(table: &str) -> SettingsOverlay {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/van_der_pol_unconstrained.toml");
        let text = format!("{}\n[solver]\n{table}\n", std::fs::read_to_string(path).unwrap());
        match parse_problem_with_solver("vdp.toml", &text, &|_| Ok(())) {
            Ok(f) => f.solver,
            Err(e) => panic!("{table}: {e}"),
        }
    }

    /// Every key set in the file and the same value as its flag fill the same overlay,
    /// with that one key given; and the flags are exactly the keys.
    #[test]
    fn file_and_flags_fill_the_same_overlay() {
        for key in SettingsOverlay::KEYS {
            let flag = format!("--{}", key.replace('_', "-"));
            let by_flag = Flags::try_parse_from(["solve", flag.as_str(), "3"]).unwrap_or_else(|e| panic!("{flag}: {e}"));
            let by_flag = by_flag.solver.overlay();
            assert_eq!(by_flag, file_overlay(&format!("{key} = 3")), "{key}");
            assert_eq!(by_flag.given(), [*key]);
        }
        let command = <Flags as clap::CommandFactory>::command();
        let ids: Vec<&str> = command.get_arguments().map(|a| a.get_id().as_str()).filter(|id| *id != "help").collect();
        assert_eq!(ids, SettingsOverlay::KEYS);
    }
}
