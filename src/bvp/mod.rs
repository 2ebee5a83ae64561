//! Boundary value problems `y' = F(t, y, p)`, `bc(y(a), y(b), p) = 0`, with unknown
//! parameters `p` and optional interior interfaces (multipoint problems).
//!
//! This layer knows nothing of optimal control. Method (DESIGN.md 3.5; Kierzenka and
//! Shampine, "A BVP solver based on residual control and the MATLAB PSE", ACM TOMS 27, 2001;
//! the documentation of scipy's `solve_bvp`):
//! - 3-stage Lobatto IIIA (Simpson) collocation, 4th order, with the C1 cubic interpolant;
//! - damped Newton with the affine-invariant natural-level test, Armijo backtracking and
//!   Jacobian reuse;
//! - an almost-block-diagonal linear solver, block elimination with partial pivoting,
//!   `O(N n^3)`;
//! - residual control of the continuous extension with node insertion and coarsening.
//!
//! The public entry point is [`solve`]: a [`BvpProblem`], a [`BvpGuess`] and
//! [`BvpSettings`] in, a [`BvpSolution`] out, an optional [`BvpObserver`] watching.
//!
//! ```no_run
//! use pontryagin::bvp::{solve, BvpGuess, BvpProblem, BvpSettings};
//! struct Harmonic; // y'' = -y, y(0) = 0, y(pi/2) = 1  ->  y = sin t
//! impl BvpProblem for Harmonic {
//!     fn n_states(&self) -> usize { 2 }
//!     fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
//!         dy[0] = y[1];
//!         dy[1] = -y[0];
//!     }
//!     fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
//!         res[0] = ya[0];
//!         res[1] = yb[0] - 1.0;
//!     }
//! }
//! let guess = BvpGuess::constant(&Harmonic, 0.0, std::f64::consts::FRAC_PI_2, 10, &[0.0, 0.0], &[]);
//! let sol = solve(&Harmonic, &guess, &BvpSettings::default().with_tol(1e-6), None).unwrap();
//! assert!(sol.status.is_converged());
//! ```

pub(crate) mod abd;
pub(crate) mod collocation;
mod error;
mod guess;
mod kernels;
pub(crate) mod mesh;
#[doc(hidden)]
pub mod models;
pub(crate) mod newton;
mod observer;
mod problem;
mod settings;
mod solution;
pub(crate) use solution::hermite_weights;
mod solver;

pub use error::BvpSetupError;
pub use guess::BvpGuess;
pub use observer::{BvpObserver, MeshInfo, NewtonInfo};
pub use problem::{n_bc, BvpProblem};
pub use settings::{BvpSettings, MeshControl};
pub use solution::{BvpSolution, BvpStats, BvpStatus, EvalSource};
pub use solver::solve;

/// The assembly and factorization internals, for the factor-only timing of
/// `examples/bvp_bench.rs` and the Jacobian and ABD checks of `tests/bvp_numerics.rs`;
/// not part of the API.
#[doc(hidden)]
pub mod bench {
    pub use super::abd::{AbdFactor, AbdMatrix};
    pub use super::collocation::{
        assemble_and_factor, assemble_jacobian, BcJacobian, Collocation, Counters, JacobianWork,
    };
    pub use super::mesh::Mesh;
}
