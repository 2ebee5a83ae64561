//! The control law: the pointwise minimum condition `min_u H(u)` subject to the boxes
//! `lo <= u <= hi` and rows `h(u) <= 0` (hard, or soft with `h - rho mu = 0`), DESIGN.md 3.3,
//! eqs 10, 20-22, on its own: a small NLP/QP solver with no knowledge of the BVP around it.
//!
//! The solver is an active-set Newton method on the KKT system
//! ```text
//!   [Lag_uu  A^T] [du ]     [Lag_u]
//!   [A       0  ] [dmu] = - [c_A  ]       (A: gradients of the active constraints c_A)
//! ```
//! (exact in one step when H is quadratic and the constraints are linear in u), adding the
//! most violated constraint and dropping the most negative multiplier until the KKT
//! conditions hold; warm-started from a [`WarmStart`] (the previous point's active set and
//! control) that the caller passes in and gets back updated. The constraint rows are scaled
//! to unit gradient norm. A row with softness `rho > 0` has the equation `h - rho mu = 0`
//! when active, i.e. `-rho` on its diagonal of the `0` block (scaled: `-rho s^2`), the KKT
//! system of `min H + max(h, 0)^2 / (2 rho)`: its multiplier `max(h, 0) / rho` is
//! continuous where a hard row's jumps, and the matrix is nonsingular whenever the hard rows
//! of the active set are independent (boxes always are), since `Lag_uu` is positive
//! definite and `rho > 0`. Where the KKT matrix of the rows to be added is singular, the
//! independent active sets are enumerated ([`LawSettings::enumerate_dependent`]). With boxes
//! only and a diagonal `Lag_uu` free of `u`, the closed form (solve `H_u = 0`, saturate;
//! eqs 21-22) replaces the iteration.
//!
//! Where `Lag_uu` depends on `u` (a control inside sin/cos or another non-polynomial
//! term: several stationary points, `Lag_uu` indefinite away from the minimizer), each
//! solve first runs a globalized minimization of `Lag` over the box (projected modified
//! Newton with an Armijo line search from the warm start, and a grid check with further
//! descents so that the global minimizer is taken; `solver::global`), and the active-set
//! method starts from its minimizer, with `Lag_uu` reduced to the controls off their
//! bounds required positive definite there. A law with `Lag_uu` free of `u` never runs it.
//!
//! The problem is compiled once ([`ControlLaw::new`] from a [`LawProblem`]); everything
//! that changes per call lives in the caller's [`LawWorkspace`] (tape inputs, scratch,
//! multipliers) and [`WarmStart`], so a [`ControlLaw`] is immutable, `Send` and `Sync`.

mod solver;

pub use solver::{
    is_strictly_convex_in, ControlLaw, LawOutcome, LawProblem, LawWorkspace, MinimumGap, Row, WarmStart, MAX_CONTROLS,
    MAX_ENUMERATED_SETS,
};

/// What to do where the boxes and the mixed constraints cannot hold together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InfeasiblePolicy {
    /// The mixed constraints win: the conflicting box bounds are dropped at that point (as
    /// the paper's one-link code, where the FDA bound overrides `u >= -10`). The final
    /// solution reports any remaining box violation.
    #[default]
    MixedOverBoxes,
    /// The point fails: NaN goes to the BVP and a
    /// [`PointDiagnostic::Infeasible`](crate::indirect::PointDiagnostic::Infeasible) is kept.
    Fail,
}

/// Which Jacobian of `F` the BVP solver gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianMode {
    /// Analytic: symbolic partials plus the implicit function theorem on the active set.
    #[default]
    Analytic,
    /// Finite differences inside the BVP solver (fallback and test).
    FiniteDifference,
}

/// Settings of the control law and the BVP wrapper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawSettings {
    /// See [`InfeasiblePolicy`].
    pub infeasible: InfeasiblePolicy,
    /// See [`JacobianMode`].
    pub jacobian: JacobianMode,
    /// Maximal active-set changes per point. Default 50 (a point has at most a few
    /// constraints; more changes mean cycling).
    pub max_active_set_changes: usize,
    /// Maximal Newton iterations on one active set. Default 30.
    pub max_newton_iterations: usize,
    /// Newton stops when `||du||_inf <= newton_tol (1 + ||u||_inf)`. Default 1e-13.
    pub newton_tol: f64,
    /// A constraint counts as violated when `c_j / ||grad c_j|| > feasibility_tol (1 + ||u||_inf)`.
    /// Default 1e-11.
    pub feasibility_tol: f64,
    /// A multiplier counts as negative when `mu_j ||grad c_j|| < -multiplier_tol (1 + ||Lag_u||)`.
    /// Default 1e-11.
    pub multiplier_tol: f64,
    /// Use the closed form (solve `H_u = 0`, saturate; eqs 21-22) when it is exact: only box
    /// constraints and `Lag_uu` diagonal and independent of `u`. Default true; false forces
    /// the active-set method everywhere (a test of both).
    pub closed_form: bool,
    /// When a row to be added is linearly dependent on the active rows (singular KKT
    /// matrix), first look for a KKT point on an independent active set of at most `r`
    /// rows ([`ControlLaw`]'s enumeration) and apply [`InfeasiblePolicy`] only if
    /// there is none. Default true. False declares the point infeasible at once, which is
    /// wrong at a feasible degenerate point: under `MixedOverBoxes` a box then yields
    /// (measured on examples/two_link_tocp_constrained.toml: u2 = 10.02 > 9 at c = 0.875,
    /// and the continuation stops there; with the enumeration it passes c = 0.93 with every
    /// bound met to 2e-10). With it, examples/abb_irb6400_constrained.toml's c = 0 solve
    /// needs 25 Newton iterations from the zero guess (its `[solver]` allows 30).
    pub enumerate_dependent: bool,
}

impl Default for LawSettings {
    fn default() -> Self {
        LawSettings {
            infeasible: InfeasiblePolicy::default(),
            jacobian: JacobianMode::default(),
            max_active_set_changes: 50,
            max_newton_iterations: 30,
            newton_tol: 1e-13,
            feasibility_tol: 1e-11,
            multiplier_tol: 1e-11,
            closed_form: true,
            enumerate_dependent: true,
        }
    }
}

/// Whether the running cost `L = H(lambda = 0)` of `conditions` is strictly convex in the
/// controls with a constant Hessian at the constants' values and `c = 0`
/// ([`is_strictly_convex_in`]): the model carries a control regularization (the solver's
/// `eps sum ((u - m)/r)^2`, or a term such as `(1 - c + eps) |u|^2` written in the file).
pub(crate) fn running_cost_is_strictly_convex(conditions: &super::conditions::Conditions, constant_values: &[f64]) -> bool {
    let l = &conditions.layout;
    let zero: Vec<(crate::expr::Expr, crate::expr::Expr)> =
        l.lambda.iter().map(|s| (s.clone(), crate::expr::Expr::zero())).collect();
    let running = conditions.hamiltonian.substitute(&zero);
    let lookup = |name: &str| {
        if l.c.as_symbol() == Some(name) {
            return Some(0.0);
        }
        let i = l.constants.iter().position(|s| s.as_symbol() == Some(name))?;
        constant_values.get(i).copied()
    };
    is_strictly_convex_in(&running, &l.u, &lookup)
}
