//! pontryagin: constrained optimal control problems solved by the indirect method.
//!
//! Layers (each knows only the ones listed before it; see `ARCHITECTURE.md`):
//! - [`expr`]: symbolic expressions (hash-consed DAG, differentiation, printing, f64 tapes);
//! - [`ocp`]: the optimal-control model and the problem-file reader;
//! - [`bvp`]: a two-point boundary value solver that knows nothing of optimal control;
//! - [`problem_file`]: plain-BVP files and the reader of either kind of problem file;
//! - [`direct`]: direct transcription and NLP solution (verification);
//! - [`compare`]: the analyses that run several solvers on one problem.

pub mod bvp;
pub mod compare;
pub mod direct;
pub mod expr;
pub mod homotopy;
pub mod indirect;
pub mod ocp;
pub mod problem_file;
pub mod report;
#[doc(hidden)]
pub mod test_models;

pub use indirect::{ScheduleChoice, SolveSettings, Solver};
pub use ocp::{SettingsError, SettingsOverlay};
