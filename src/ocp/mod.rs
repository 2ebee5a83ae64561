//! The optimal-control model (DESIGN.md 3.1) and the reader of its problem files.
//!
//! - [`Ocp`]: states, controls, parameters, horizon, dynamics, costs, constraints with
//!   their methods, boundary conditions, named constants and the homotopy declarations
//!   ([`HomotopySpec`]); built with [`OcpBuilder`] or read from a TOML file.
//! - [`read_ocp_file`]: an OCP problem file, with errors at file:line:column
//!   ([`FileError`]). Plain-BVP files and the reader of either kind live a layer up, in
//!   `crate::problem_file`, since their model implements `bvp::BvpProblem`: `ocp` knows
//!   only `expr`.

mod builder;
mod constraint_order;
pub(crate) mod describe;
pub mod diagnostic;
mod error;
pub mod file;
mod model;
mod rewrite;
mod rewrite_nonsmooth;
mod rewrite_plain;
mod rewrite_relax;
pub mod suggest;
mod validate;
mod visit;

pub use builder::OcpBuilder;
pub use constraint_order::UncontrollableConstraint;
pub use diagnostic::{Diagnostic, FileError, SourceFile};
pub use error::{Item, ModelError, ModelErrorKind, ModelErrors, Place, SymbolKind};
pub use file::{
    parse_ocp, parse_ocp_with_solver, read_ocp_file, read_ocp_file_with_solver, GuessSpec, OcpFile, OverlayCheck, DEFAULT_GUESS_NODES, SettingProblem,
    SettingsError, SettingsOverlay,
};
pub use model::*;
pub use rewrite::{ControlCurvature, REGULARIZATION_WEIGHT};
pub use rewrite_nonsmooth::ABS_WEIGHT;
pub use rewrite_plain::{PlainRewrite, PreparedOcp, RelaxedOrigin};
pub use rewrite_relax::{relaxation_start, DEGENERACY_TOL, REFERENCE_SAMPLES};
pub use validate::{is_identifier, reserved_meaning, FUNCTION_NAMES};
pub use visit::{ExprRole, ExprSite};
