//! The indirect method: from an optimal control problem to the BVP of Pontryagin's
//! necessary conditions, solved by [`crate::bvp`] and mapped back (DESIGN.md 3.2-3.3).
//!
//! [`Indirect::from_ocp`] takes an [`crate::ocp::Ocp`] through a chain of named steps on an
//! internal normal form (built from the `Ocp`, which also applies the declared homotopy
//! blends of eqs 15-19; `pontryagin derive` prints each step):
//! 1. `steps::integrals_to_states` (eq 26; optional cost state, eqs 27-28);
//! 2. `steps::scale_time` (free final time, eqs 51-52, 59), before the bounds so that a
//!    bound on `tf` becomes a bound on the parameter `T = tf - t0`;
//! 3. `steps::substitute_param_bounds` (eq 29, for a bounded free final time) and
//!    `steps::clamp_param_guesses` (other bounded parameters stay parameters; their
//!    stationarity becomes the projected row `b = sat(b - dJ/db, lo, hi)` in step 5);
//! 4. `steps::convert_state_constraints` (FDA eq 25, or the Taylor form), after the time
//!    scaling: it divides `f` by `T`, so its `dt` stays physical time;
//! 5. `conditions::derive_conditions` (H, costates eq 9, adjoints eq 13, transversality);
//! 6. [`problem::IndirectBvp`]: the control law ([`law`], eqs 10, 20-22: a pointwise
//!    active-set Newton method, closed form where exact) and the implicit-function-theorem
//!    Jacobian; each BVP solve runs on a fresh [`problem::SolveView`], the `BvpProblem`.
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
//!   [`solve_ocp`] adds that regularization itself, and continues its weight towards 0, for
//!   a problem without `[homotopy]` ([`regularize`]).
//! - The zero guess is `y = 0` (and `lambda_J = 1` for a cost state). With a free `tf` it is
//!   structurally singular (every `dF/dT` vanishes at `y = 0`); give some motion in the guess
//!   or use the paper's `(1 - c)(tf - tf0)^2` embedding.
//!
//! ```
//! use pontryagin::indirect::{Indirect, SolveSettings};
//! use pontryagin::ocp::Ocp;
//! // Minimum energy double integrator, rest to rest in 1 s.
//! let mut b = Ocp::builder("double integrator");
//! let x = b.state("x");
//! let v = b.state("v");
//! let u = b.control("u");
//! b.dynamics(&x, v.clone()).dynamics(&v, u.clone());
//! b.running_cost(0.5 * u.powi(2));
//! b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([1.0, 0.0]);
//! let ind = Indirect::from_ocp(&b.build().unwrap(), &SolveSettings::default()).unwrap();
//! let run = ind.solve(&ind.zero_guess(11), None).unwrap();
//! let sol = ind.solution(&run.bvp);
//! assert!((sol.cost - 6.0).abs() < 1e-6);
//! ```

pub mod certificate;
pub mod conditions;
pub mod constraint_phase;
pub mod derive;
mod guess;
mod error;
mod from_ocp;
pub mod law;
pub(crate) mod linalg;
pub(crate) mod normal;
pub mod pipeline;
pub mod plan;
pub mod problem;
pub mod regularize;
mod rewrites;
pub mod scop;
pub mod settings;
pub mod solution;
mod solver;
pub mod steps;
pub mod warm;

pub use conditions::{Conditions, Layout, MultiplierHomotopy};
pub use derive::{derive_report, DerivedReport};
pub use error::{IndirectError, PointDiagnostic};
pub use pipeline::{
    solve_ocp, ConstantFamily, HomotopyStep, OcpRun, RunStatus, SolveObserver, SolveOcpError,
};
pub use law::{ControlLaw, InfeasiblePolicy, JacobianMode, LawProblem, LawSettings, Row};
pub use plan::{designed_continuation, ConstraintPlan, ContinuationPlan, PlannedRegularization};
pub use regularize::{ConstraintContinuationReport, DesignedReport, FirstSolveAttempt, RegularizationEnd, RegularizationReport, SoftRowsReport};
pub use problem::{SolveView, IndirectBvp, PointSolution};
pub use scop::solve_scop;
pub use settings::{
    ScheduleChoice, SolveSettings, DEFAULT_MAX_NEWTON_FAILURES, DEFAULT_MAX_NEWTON_ITERATIONS,
};
pub use solver::Solver;
pub use solution::{BoundaryMultiplier, ConstraintKind, ConstraintReport, OcpSolution};
pub use steps::{Chain, ChainOptions, StepRecord};
pub use warm::{guess_is_used, solve_ocp_from, GuessError, GuessStage, OcpGuess, WarmPath, WarmStartReport};

use conditions::derive_conditions;
use normal::NormalOcp;
use steps::run_chain;

use crate::bvp::{
    solve as bvp_solve, BvpGuess, BvpObserver, BvpSettings, BvpSetupError, BvpSolution,
};
use crate::expr::Expr;
use crate::homotopy::{Family, FamilySolution};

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
    /// Runs steps 1-6 on the normal form and compiles everything.
    ///
    /// # Errors
    /// Any [`IndirectError`] of the steps.
    pub(crate) fn new(ocp: &NormalOcp, settings: &SolveSettings) -> Result<Self, IndirectError> {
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
        settings: &SolveSettings,
    ) -> Result<Self, IndirectError> {
        Self::new(&NormalOcp::from_ocp(ocp)?, settings)
    }

    /// Whether the named constant `name` appears in the compiled problem (the BVP's
    /// right-hand side, boundary conditions, control law or control bounds): only then can
    /// a continuation stage on it change the solution.
    #[must_use]
    pub fn uses_constant(&self, name: &str) -> bool {
        let c = &self.bvp.conditions;
        let uses = |e: &Expr| e.free_symbols().iter().any(|s| s == name);
        let bounds = c.boxes.iter().flat_map(|(lo, hi)| lo.iter().chain(hi));
        c.rhs
            .iter()
            .chain(&c.lag_u)
            .chain(c.lag_uu.iter().flatten())
            .chain(&c.h)
            .chain(&c.softness)
            .chain(c.bcs.iter().map(|b| &b.residual))
            .chain(bounds)
            .any(uses)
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
        BvpGuess::constant(&self.bvp.solve_view(), a, b, nodes, &y0, &self.param_guess())
    }

    /// The zero guess with each state of the transformed problem on the straight line
    /// between its fixed end values (a free end takes the other end's value; both free: 0),
    /// evaluated with the declared constants at `c = 1`; costates 0 (`lambda_J = 1` for a
    /// cost state) and the parameters at their guesses, on `nodes` nodes.
    #[must_use]
    pub fn line_guess(&self, nodes: usize) -> BvpGuess {
        let (a, b) = self.interval();
        let zero = self.zero_guess(nodes);
        let tr = &self.chain.transformed;
        let value = |e: &crate::ocp::EndCondition| -> Option<f64> {
            let v = e.value()?;
            v.eval(&|name: &str| {
                if tr.homotopy.as_symbol() == Some(name) {
                    Some(1.0)
                } else {
                    tr.constants.iter().find(|(s, _)| s.as_symbol() == Some(name)).map(|(_, v)| *v)
                }
            })
            .ok()
            .filter(|v| v.is_finite())
        };
        let ends: Vec<(f64, f64)> = tr
            .states
            .iter()
            .map(|s| match (value(&s.initial), value(&s.terminal)) {
                (Some(x0), Some(x1)) => (x0, x1),
                (Some(x), None) | (None, Some(x)) => (x, x),
                (None, None) => (0.0, 0.0),
            })
            .collect();
        let ny = zero.y.len() / zero.mesh.len().max(1);
        let mut y = zero.y.clone();
        for (k, &t) in zero.mesh.iter().enumerate() {
            let s = if b > a { (t - a) / (b - a) } else { 0.0 };
            for (i, &(x0, x1)) in ends.iter().enumerate().take(ny) {
                y[k * ny + i] = x0 + s * (x1 - x0);
            }
        }
        BvpGuess::new(zero.mesh, y, zero.p)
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
        Ok(self.solve_with(guess, &self.settings.bvp, observer)?)
    }

    /// [`Indirect::solve`] with the BVP settings `settings`, on a fresh [`SolveView`].
    fn solve_with(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<IndirectRun, BvpSetupError> {
        let view = self.bvp.solve_view();
        let sol = bvp_solve(&view, guess, settings, observer)?;
        Ok(IndirectRun {
            diagnostic: if sol.status.is_converged() {
                None
            } else {
                view.last_diagnostic()
            },
            yielded_points: view.yielded_points(),
            bvp: sol,
        })
    }

    /// [`Indirect::solution`] with its [`certificate`] when `certify` (a run's final
    /// solution).
    #[must_use]
    pub fn certified_solution(&self, bvp: &BvpSolution, certify: bool) -> OcpSolution {
        let mut sol = self.solution(bvp);
        if certify {
            sol.certificate = Some(self.certificate(bvp, &sol));
        }
        sol
    }

    /// Maps a BVP solution back to the user's variables (see [`OcpSolution`]).
    #[must_use]
    pub fn solution(&self, bvp: &BvpSolution) -> OcpSolution {
        solution::map_back(self, bvp)
    }
}

impl From<IndirectRun> for FamilySolution {
    fn from(run: IndirectRun) -> Self {
        FamilySolution {
            solution: run.bvp,
            diagnostic: run.diagnostic.map(|d| d.to_string()),
        }
    }
}

/// The family in the homotopy parameter `c`.
impl Family for Indirect {
    fn set_c(&mut self, c: f64) {
        Indirect::set_c(self, c);
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError> {
        Ok(self.solve_with(guess, settings, observer)?.into())
    }
}

// The compiled problems can be shared between threads (one solve view per solve each): a
// compile-time check.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Indirect>();
    send_sync::<IndirectBvp>();
    send_sync::<ControlLaw>();
};

/// Tests of the chain's steps and the derivation that read the internal normal form.
#[cfg(test)]
mod tests {
    mod derivation;
    mod steps;

    use super::Indirect;
    use crate::homotopy::{run, Continuation, FixedSchedule};

    /// The paper's fixed c schedule (eqs 14-19) from the zero guess on 15 nodes, with the
    /// problem's own BVP settings.
    fn paper_schedule(ind: &mut Indirect) -> Continuation {
        let guess = ind.zero_guess(15);
        let bs = ind.settings.bvp.clone();
        run(ind, &mut FixedSchedule::paper_one_link(), &guess, &bs, None, None).expect("valid inputs")
    }
}
