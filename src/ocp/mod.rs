//! The optimal-control model (DESIGN.md 3.1) and the problem-file readers.
//!
//! - [`Ocp`]: states, controls, parameters, horizon, dynamics, costs, constraints with
//!   their methods, boundary conditions, named constants and the homotopy declarations
//!   ([`HomotopySpec`]); built with [`OcpBuilder`] or read from a TOML file.
//! - [`BvpModel`]: a plain BVP from formulas, implementing [`crate::bvp::BvpProblem`].
//! - [`read_problem_file`]: both file kinds, with errors at file:line:column
//!   ([`FileError`]).

mod builder;
pub mod bvp_model;
mod describe;
pub mod diagnostic;
mod error;
pub mod file;
mod model;
pub mod models;
pub mod suggest;
mod validate;

pub use builder::OcpBuilder;
pub use bvp_model::{BvpModel, GuessSpec};
pub use diagnostic::{Diagnostic, FileError, SourceFile};
pub use error::{Item, ModelError, ModelErrorKind, ModelErrors, Place, SymbolKind};
pub use file::{
    parse_problem, parse_problem_with_solver, read_ocp_file, read_problem_file, read_problem_file_with_solver, BvpFile, Problem,
    OverlayCheck, ProblemFile, SettingProblem, SettingsError, SettingsOverlay,
};
pub use model::*;
pub use validate::{is_identifier, reserved_meaning, FUNCTION_NAMES};
