//! The indirect method: from an optimal control problem to the BVP of Pontryagin's
//! necessary conditions, solved by [`crate::bvp`] and mapped back (DESIGN.md 3.2-3.3).
//!
//! The pipeline is a chain of named steps on the normal form [`NormalOcp`] (built by hand,
//! or from an [`crate::ocp::Ocp`] by [`NormalOcp::from_ocp`], which also applies the
//! declared homotopy blends of eqs 15-19):
//! 1. [`steps::integrals_to_states`] (eq 26; optional cost state, eqs 27-28);
//! 2. [`steps::scale_time`] (free final time, eqs 51-52, 59), before the bounds so that a
//!    bound on `tf` becomes a bound on the parameter `T = tf - t0`;
//! 3. [`steps::substitute_param_bounds`] (eq 29);
//! 4. [`steps::convert_state_constraints`] (FDA eq 25, or the Taylor form), after the time
//!    scaling: it divides `f` by `T`, so its `dt` stays physical time;
//! 5. [`conditions::derive_conditions`] (H, costates eq 9, adjoints eq 13, transversality);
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
//! use pontryagin::indirect::{normal::{BoundaryValue::*, NormalOcp}, Indirect, SolveSettings};
//! use pontryagin::expr::Expr;
//! // Minimum energy double integrator, rest to rest in 1 s.
//! let mut p = NormalOcp::new("double integrator");
//! let x = p.state("x", Fixed(0.0.into()), Fixed(1.0.into()));
//! let v = p.state("v", Fixed(0.0.into()), Fixed(0.0.into()));
//! let u = p.control("u", f64::NEG_INFINITY, f64::INFINITY);
//! p.set_dynamics(&x, v.clone());
//! p.set_dynamics(&v, u.clone());
//! p.running_cost = 0.5 * u.powi(2);
//! let ind = Indirect::new(&p, &SolveSettings::default()).unwrap();
//! let run = ind.solve(&ind.zero_guess(11), None).unwrap();
//! let sol = ind.solution(&run.bvp);
//! assert!((sol.cost - 6.0).abs() < 1e-6);
//! ```

pub mod conditions;
pub mod derive;
mod error;
mod from_ocp;
pub mod linalg;
#[doc(hidden)]
pub mod models;
pub mod normal;
pub mod pipeline;
pub mod problem;
pub mod scop;
pub mod settings;
pub mod solution;
mod solver;
pub mod steps;

pub use conditions::{derive_conditions, Conditions, Layout, MultiplierHomotopy};
pub use derive::{derive_report, derive_report_normal, DerivedReport};
pub use error::{IndirectError, PointDiagnostic};
pub use normal::NormalOcp;
pub use pipeline::{
    solve_ocp, ConstantFamily, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError,
};
pub use scop::solve_scop;
pub use settings::{
    ScheduleChoice, SolveSettings, DEFAULT_MAX_NEWTON_FAILURES, DEFAULT_MAX_NEWTON_ITERATIONS,
};
pub use solver::Solver;
pub use problem::{IndirectBvp, InfeasiblePolicy, JacobianMode, LawSettings, PointSolution, Row};
pub use solution::{ConstraintKind, ConstraintReport, OcpSolution};
pub use steps::{run_chain, Chain, ChainOptions, StepRecord};

use crate::bvp::{
    solve as bvp_solve, BvpGuess, BvpObserver, BvpSetupError, BvpSolution,
};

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
    pub settings: SolveSettings,
    outputs: solution::OutputTapes,
}

impl Indirect {
    /// Runs steps 1-6 and compiles everything.
    ///
    /// # Errors
    /// Any [`IndirectError`] of the steps.
    pub fn new(ocp: &NormalOcp, settings: &SolveSettings) -> Result<Self, IndirectError> {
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

    /// [`Indirect::new`] for an [`crate::ocp::Ocp`] (through [`NormalOcp::from_ocp`]).
    ///
    /// # Errors
    /// Any [`IndirectError`] of the conversion or the steps.
    pub fn from_ocp(
        ocp: &crate::ocp::Ocp,
        settings: &SolveSettings,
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
