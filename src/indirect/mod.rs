//! The indirect method: from an optimal control problem to the BVP of Pontryagin's
//! necessary conditions, solved by [`crate::bvp`] and mapped back (DESIGN.md 3.2-3.3).
//!
//! [`Indirect::from_ocp`] takes an [`crate::ocp::Ocp`] through a chain of named steps on an
//! internal normal form (built from the `Ocp`, which also applies the declared homotopy
//! blends of eqs 15-19; `pontryagin derive` prints each step):
//! 1. `steps::integrals_to_states` (eq 26; optional cost state, eqs 27-28);
//! 2. `steps::scale_time` (free final time, eqs 51-52, 59), before the bounds so that a
//!    bound on `tf` becomes a bound on the parameter `T = tf - t0`;
//! 3. `steps::substitute_param_bounds` (eq 29);
//! 4. `steps::convert_state_constraints` (FDA eq 25, or the Taylor form), after the time
//!    scaling: it divides `f` by `T`, so its `dt` stays physical time;
//! 5. `conditions::derive_conditions` (H, costates eq 9, adjoints eq 13, transversality);
//! 6. [`problem::IndirectBvp`]: the control law (eqs 10, 20-22) by a pointwise active-set
//!    Newton method (closed form where exact), with the implicit-function-theorem
//!    Jacobian, as a `BvpProblem`.
//!
//! [`Indirect`] runs it all; [`Indirect::solution`] maps a `BvpSolution` back to an
//! [`OcpSolution`] in the user's variables; [`solve_ocp`] adds the problem's continuation
//! schedule ([`crate::homotopy`]).
//!
//! Choices worth knowing:
//! - Where the boxes and a mixed constraint conflict at a point (e.g. the FDA bound below
//!   `u >= -10` during Newton iterations), the mixed constraint wins by default, as in the
//!   paper's code ([`InfeasiblePolicy`]); the final solution reports box violations.
//! - `H` must be strictly convex in `u` (`Lag_uu` positive definite); otherwise the point
//!   fails with [`PointDiagnostic::NonConvex`], which suggests eq 56's regularization.
//! - The zero guess is `y = 0` (and `lambda_J = 1` for a cost state). With a free `tf` it is
//!   structurally singular (every `dF/dT` vanishes at `y = 0`); give some motion in the guess
//!   or use the paper's `(1 - c)(tf - tf0)^2` embedding.
//!
//! ```
//! use pontryagin::indirect::{Indirect, IndirectSettings};
//! use pontryagin::ocp::Ocp;
//! // Minimum energy double integrator, rest to rest in 1 s.
//! let mut b = Ocp::builder("double integrator");
//! let x = b.state("x");
//! let v = b.state("v");
//! let u = b.control("u");
//! b.dynamics(&x, v.clone()).dynamics(&v, u.clone());
//! b.running_cost(0.5 * u.powi(2));
//! b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([1.0, 0.0]);
//! let ind = Indirect::from_ocp(&b.build().unwrap(), &IndirectSettings::default()).unwrap();
//! let run = ind.solve(&ind.zero_guess(11), None).unwrap();
//! let sol = ind.solution(&run.bvp);
//! assert!((sol.cost - 6.0).abs() < 1e-6);
//! ```

pub mod conditions;
pub mod derive;
mod error;
mod from_ocp;
pub mod linalg;
pub(crate) mod normal;
pub mod pipeline;
pub mod problem;
pub mod scop;
pub mod solution;
pub mod steps;

pub use conditions::{Conditions, Layout, MultiplierHomotopy};
pub use derive::{derive_report, DerivedReport};
pub use error::{IndirectError, PointDiagnostic};
pub use pipeline::{
    solve_ocp, ConstantFamily, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError,
};
pub use problem::{IndirectBvp, InfeasiblePolicy, JacobianMode, LawSettings, PointSolution, Row};
pub use solution::{ConstraintKind, ConstraintReport, OcpSolution};
pub use steps::{Chain, ChainOptions, StepRecord};

use conditions::derive_conditions;
use normal::NormalOcp;
use steps::run_chain;

use crate::bvp::{
    solve as bvp_solve, BvpGuess, BvpObserver, BvpSettings, BvpSetupError, BvpSolution,
};

/// Newton iterations per mesh in the default BVP settings. The control law is only
/// piecewise smooth (active-set switches), so Newton is damped more than on smooth BVPs:
/// examples/one_link.toml at c = 0 from a zero guess needs 20 (10, the BVP default, fails).
pub const DEFAULT_MAX_NEWTON_ITERATIONS: usize = 20;

/// Meshes on which Newton may fail before a BVP solve gives up, in the default BVP settings
/// (the BVP default is 3). Where the control law's multipliers jump (a change of active set
/// at a degenerate point, e.g. a state constraint's FDA row entered with both torques at
/// their bounds) the collocation equations are discontinuous in the unknowns until the
/// interval holding the jump is narrower than the jump floor (`BvpSettings::jump_width`),
/// which takes several refinements from a failed iterate. Measured on
/// examples/two_link_tocp_b_constrained.toml at c = 0.97065 and 0.9708 (from c = 0.9706):
/// NotConverged with 3, Converged with 10.
pub const DEFAULT_MAX_NEWTON_FAILURES: usize = 10;

/// Settings of the whole pipeline (the problem is separate). Defaults: BVP `tol = 1e-6`,
/// `max_nodes = 100000`, `max_newton_iterations = DEFAULT_MAX_NEWTON_ITERATIONS`,
/// `max_newton_failures = DEFAULT_MAX_NEWTON_FAILURES`.
#[derive(Debug, Clone, PartialEq)]
pub struct IndirectSettings {
    /// Steps 1-4.
    pub chain: ChainOptions,
    /// The homotopy factor on the multiplier terms of the costate equations.
    pub multiplier_homotopy: MultiplierHomotopy,
    /// The control law.
    pub law: LawSettings,
    /// The BVP solver.
    pub bvp: BvpSettings,
    /// Sub-intervals per mesh interval of the fine grid on which the cost is integrated
    /// (composite Simpson) and the constraints are checked. Default 8 (even).
    pub fine_grid_per_interval: usize,
    /// A constraint counts as active on the fine grid where its row is in the control law's
    /// active set; a state constraint also where `g >= -active_tol`. Default 1e-6.
    pub active_tol: f64,
}

impl Default for IndirectSettings {
    fn default() -> Self {
        IndirectSettings {
            chain: ChainOptions::default(),
            multiplier_homotopy: MultiplierHomotopy::None,
            law: LawSettings::default(),
            bvp: BvpSettings::default()
                .with_tol(1e-6)
                .with_max_nodes(100_000)
                .with_max_newton_iterations(DEFAULT_MAX_NEWTON_ITERATIONS)
                .with_max_newton_failures(DEFAULT_MAX_NEWTON_FAILURES),
            fine_grid_per_interval: 8,
            active_tol: 1e-6,
        }
    }
}

/// One BVP run of the indirect problem, with the pointwise diagnostic if the control law
/// failed somewhere (the BVP then reports `NonFinite`).
#[derive(Debug, Clone)]
#[must_use]
pub struct IndirectRun {
    /// The BVP result (status, last iterate).
    pub bvp: BvpSolution,
    /// The last control-law failure seen during the run, if any.
    pub diagnostic: Option<PointDiagnostic>,
    /// Point evaluations at which a box bound yielded to a mixed constraint.
    pub yielded_points: usize,
}

/// Errors of [`Indirect::solve`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The BVP solver refused the inputs.
    #[error(transparent)]
    Bvp(#[from] BvpSetupError),
}

/// The compiled indirect problem: chain, conditions, BVP and the output tapes.
#[derive(Debug)]
pub struct Indirect {
    /// The chain of steps 1-4.
    pub chain: Chain,
    /// The BVP (steps 5-6).
    pub bvp: IndirectBvp,
    /// Settings.
    pub settings: IndirectSettings,
    outputs: solution::OutputTapes,
}

impl Indirect {
    /// Runs steps 1-6 on the normal form and compiles everything.
    ///
    /// # Errors
    /// Any [`IndirectError`] of the steps.
    pub(crate) fn new(ocp: &NormalOcp, settings: &IndirectSettings) -> Result<Self, IndirectError> {
        let chain = run_chain(ocp, settings.chain)?;
        let conditions = derive_conditions(&chain.transformed, settings.multiplier_homotopy);
        let values: Vec<f64> = chain
            .transformed
            .constants
            .iter()
            .map(|(_, v)| *v)
            .collect();
        let bvp = IndirectBvp::new(conditions, values, settings.law)?;
        let outputs = solution::OutputTapes::new(&chain, &bvp.conditions)?;
        Ok(Indirect {
            chain,
            bvp,
            settings: settings.clone(),
            outputs,
        })
    }

    /// The compiled indirect problem of `ocp`: its normal form (with the declared homotopy
    /// blends), steps 1-6, the BVP and the output tapes.
    ///
    /// # Errors
    /// Any [`IndirectError`] of the conversion or the steps.
    pub fn from_ocp(
        ocp: &crate::ocp::Ocp,
        settings: &IndirectSettings,
    ) -> Result<Self, IndirectError> {
        Self::new(&NormalOcp::from_ocp(ocp)?, settings)
    }

    /// Sets the value of the named constant `name` (e.g. the FDA `dt` in a continuation);
    /// returns false if there is no such constant.
    pub fn set_constant(&mut self, name: &str, value: f64) -> bool {
        match self
            .chain
            .transformed
            .constants
            .iter()
            .position(|(s, _)| s.as_symbol() == Some(name))
        {
            Some(i) => {
                self.bvp.set_constant(i, value);
                true
            }
            None => false,
        }
    }

    /// Clears the control law's diagnostic and warm start (before each solve).
    pub fn before_solve(&self) {
        self.bvp.clear_diagnostic();
        self.bvp.reset_warm_start();
    }

    /// Sets the homotopy parameter `c`.
    pub fn set_c(&mut self, c: f64) {
        self.bvp.set_c(c);
    }

    /// The BVP's independent-variable interval.
    #[must_use]
    pub fn interval(&self) -> (f64, f64) {
        (self.bvp.conditions.t0, self.bvp.conditions.tf)
    }

    /// Parameter guesses `p = (b, nu)`: the problem's guesses, `nu = 0`.
    #[must_use]
    pub fn param_guess(&self) -> Vec<f64> {
        let mut p: Vec<f64> = self
            .chain
            .transformed
            .params
            .iter()
            .map(|b| b.guess)
            .collect();
        p.resize(self.bvp.dims().1, 0.0);
        p
    }

    /// The zero guess `y = 0` on `nodes` equally spaced nodes, parameters from their guesses;
    /// only the costate of a cost state (eqs 27-28) is 1, its exact value (`lambda_J' = 0`,
    /// `lambda_J(tf) = 1`), since `H_uu` is proportional to it.
    #[must_use]
    pub fn zero_guess(&self, nodes: usize) -> BvpGuess {
        let (a, b) = self.interval();
        let ny = self.bvp.dims().0;
        let n = self.bvp.conditions.layout.n();
        let mut y0 = vec![0.0; ny];
        for r in &self.chain.records {
            if let StepRecord::CostState { index } = r {
                y0[n + index] = 1.0;
            }
        }
        BvpGuess::constant(&self.bvp, a, b, nodes, &y0, &self.param_guess())
    }

    /// Solves the BVP from `guess` at the current `c`.
    ///
    /// # Errors
    /// [`SolveError::Bvp`] if the BVP solver refuses the inputs.
    pub fn solve(
        &self,
        guess: &BvpGuess,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<IndirectRun, SolveError> {
        self.bvp.clear_diagnostic();
        self.bvp.reset_warm_start();
        let sol = bvp_solve(&self.bvp, guess, &self.settings.bvp, observer)?;
        Ok(IndirectRun {
            diagnostic: if sol.status.is_converged() {
                None
            } else {
                self.bvp.last_diagnostic()
            },
            yielded_points: self.bvp.yielded_points(),
            bvp: sol,
        })
    }

    /// Maps a BVP solution back to the user's variables (see [`OcpSolution`]).
    #[must_use]
    pub fn solution(&self, bvp: &BvpSolution) -> OcpSolution {
        solution::map_back(self, bvp)
    }
}

/// Tests of the chain's steps and the derivation that read the internal normal form.
#[cfg(test)]
mod tests {
    mod derivation;
    mod steps;
}
