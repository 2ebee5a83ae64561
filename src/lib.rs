//! # pontryagin
//!
//! Constrained optimal control problems (OCPs) solved by the **indirect method**: state the
//! problem (dynamics, cost, control bounds, mixed, state and integral constraints, boundary
//! conditions, a fixed or free final time); the crate derives Pontryagin's necessary
//! conditions symbolically (Hamiltonian, costate equations, the pointwise control law with
//! its multipliers, transversality conditions), turns state constraints into mixed ones by
//! the finite difference approximation `g(x + f dt) <= 0`, and solves the resulting
//! boundary value problem by 4th-order collocation, reached from a zero guess by homotopy
//! continuation. The method is that of the paper in the project's `../shared/paper/` (HCM + FDA); the
//! architecture is in `ARCHITECTURE.md`.
//!
//! ## A first solve
//!
//! Minimize `int_0^1 (u^2/2 - x) dt` with `x' = u`, `x(0) = x(1) = 0` and the state
//! constraint `x <= a`: the free arcs are parabolas `x'' = -1` that reach the bound at
//! `t1 = sqrt(2a)`, where a boundary arc `x = a` runs to `1 - t1`; the optimum is
//! `J = 2 t1^3/3 - t1^2/2` (a = 0.08: `J = -0.0373333`).
//!
//! ```
//! use pontryagin::{Compare, OcpBuilder, ScheduleChoice, Solver, StateConstraintMethod};
//!
//! let a: f64 = 0.08;
//! let mut b = OcpBuilder::new("boundary arc");
//! let (x, u) = (b.state("x"), b.control("u"));
//! b.dynamics(&x, &u).running_cost(0.5 * u.powi(2) - &x);
//! b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.0]);
//! b.state_constraint("x <= a", x.at_most(a), StateConstraintMethod::fda(1e-3));
//! let ocp = b.build()?;
//!
//! let run = Solver::new(&ocp).schedule(ScheduleChoice::ProblemDefault).solve()?;
//! let sol = run.optimum().expect("every stage converged");
//! let t1 = (2.0 * a).sqrt();
//! assert!((sol.cost - (2.0 * t1.powi(3) / 3.0 - t1 * t1 / 2.0)).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The same problem as a TOML file (`docs/problem-format.md`) is solved by
//! `pontryagin solve FILE`; from Rust, [`problem_file::read_problem_file_with_solver`]
//! (with [`SolveSettings::check_overlay`]) reads it with its `[solver]` table, and
//! `SolveSettings::default().overlaid(&file.solver)` gives the settings the command line
//! uses ([`read_problem_file`] reads the problem alone).
//! [`OcpRun::optimum`] is the solution only when every stage converged. Progress goes
//! to a [`indirect::SolveObserver`] given to [`Solver::observer`]; the library prints nothing.
//! [`SolveSettings`] holds every setting in one tree, and [`SettingsOverlay`] is the partial
//! set that a file's `[solver]` table and the command-line flags fill.
//!
//! ## Layers
//!
//! Each module knows only the ones before it in this list (`tests/layering.rs` checks it):
//! - [`expr`]: symbolic expressions (hash-consed DAG, differentiation, simplification,
//!   printing, compilation to f64 tapes);
//! - [`ocp`]: the optimal control model [`ocp::Ocp`], its builder, its rewrites and the
//!   OCP file reader;
//! - [`bvp`]: a two-point (and multipoint) BVP solver that knows nothing of optimal control,
//!   in the class of bvp4c and scipy's `solve_bvp`;
//! - [`problem_file`]: plain-BVP files, and the reader of either kind of problem file;
//! - [`homotopy`]: continuation of a family of BVPs with step control;
//! - [`indirect`]: OCP to BVP (the derivation as named steps, the control law), the
//!   continuation schedules, SCOP, [`Solver`];
//! - [`direct`]: direct transcription of the same model, solved by IPOPT (feature `ipopt`),
//!   to verify indirect solutions;
//! - [`report`]: CSV and JSON output, SVG plots (feature `plot`);
//! - [`compare`]: the analyses that run several solvers on one problem (`verify`, `compare`).
//!
//! ## Features
//! - `cli` (default): the `pontryagin` binary (clap, indicatif, anyhow) and `plot`;
//! - `plot`: the SVG figures of [`report`] (plotters);
//! - `ipopt`: the direct method through IPOPT's C interface (Debian's `coinor-libipopt-dev`).
//!
//! `pontryagin = { version = "0.1", default-features = false }` builds the solver with
//! neither the command line nor the plots.

#![warn(missing_docs)]

pub mod bvp;
pub mod compare;
pub mod direct;
pub mod expr;
pub mod homotopy;
pub mod indirect;
pub mod ocp;
pub mod problem_file;
pub mod report;
pub mod sweep;
#[doc(hidden)]
pub mod test_models;

pub use bvp::BvpSolution;
pub use homotopy::StepReport;
pub use indirect::{OcpRun, OcpSolution, RunStatus, ScheduleChoice, SolveObserver, SolveSettings, Solver};
pub use ocp::{Compare, Ocp, OcpBuilder, SettingsError, SettingsOverlay, StateConstraintMethod};
pub use problem_file::read_problem_file;
