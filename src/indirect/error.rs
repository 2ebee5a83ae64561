//! Errors of the indirect pipeline: a problem that can never be turned into a BVP, and
//! pointwise diagnostics of the control law (attached to a run's result).

use crate::expr::CompileError;

/// Why a problem cannot be transformed / compiled (a setup error: the run never starts).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IndirectError {
    /// FDA of a state constraint whose first-order form does not contain a control.
    #[error(
        "state constraint `{name}` is of higher order: g(x + f dt) does not depend on any control \
         (the controls first appear in its time derivative of order {order_hint}); \
         use the Taylor method (method = \"taylor\"), which builds sum_j g^(j) dt^j / j! up to that order"
    )]
    HigherOrderConstraint {
        /// Constraint name.
        name: String,
        /// The order at which a control appears (0 if none up to the number of states).
        order_hint: usize,
    },
    /// A Taylor form in which no control appears up to order `n_states`.
    #[error("state constraint `{name}`: no control appears in its time derivatives up to order {max_order}; it cannot be enforced through the control")]
    UncontrollableConstraint {
        /// Constraint name.
        name: String,
        /// The highest order searched (the number of states).
        max_order: usize,
    },
    /// A method the indirect chain does not handle.
    #[error("state constraint `{name}`: method {method} is not handled by the indirect FDA chain")]
    UnsupportedMethod {
        /// Constraint name.
        name: String,
        /// The method's keyword (e.g. `scop`).
        method: String,
    },
    /// An invalid bound or setting.
    #[error("invalid {what} `{name}`: {reason}")]
    Invalid {
        /// What kind of item is invalid (e.g. `control bound`).
        what: &'static str,
        /// The item's name.
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// An expression uses a symbol that is not declared.
    #[error("{place} uses the undeclared symbol `{symbol}`")]
    UndeclaredSymbol {
        /// Where the expression is (e.g. `the dynamics of x2`).
        place: String,
        /// The undeclared symbol.
        symbol: String,
    },
    /// The number of dynamics does not match the states.
    #[error("{states} states but {dynamics} dynamics equations")]
    DynamicsCount {
        /// Number of states.
        states: usize,
        /// Number of dynamics equations.
        dynamics: usize,
    },
    /// Tape compilation failed (an internal inconsistency, reported with its place).
    #[error("compiling {what}: {source}")]
    Compile {
        /// Which tape (e.g. `the control law`).
        what: &'static str,
        /// The compiler's error.
        #[source]
        source: CompileError,
    },
    /// A constant or boundary value could not be evaluated.
    #[error("evaluating {what}: {reason}")]
    Eval {
        /// What was evaluated (e.g. `the initial value of x1`).
        what: String,
        /// Why it failed (e.g. an unknown symbol or a non-finite value).
        reason: String,
    },
}

/// A failure of the pointwise control law at one time (the BVP then sees NaN).
#[derive(Debug, Clone, PartialEq)]
pub enum PointDiagnostic {
    /// `Lag_uu` is not positive definite: H is not strictly convex in u.
    NonConvex {
        /// Time (of the BVP's independent variable).
        t: f64,
        /// The smallest pivot of the failed Cholesky factorization.
        pivot: f64,
        /// Whether the model's running cost is already strictly convex in `u` (a control
        /// regularization: the solver's, or one written in the file); then the message does
        /// not suggest adding one.
        regularized: bool,
        /// Starts of the globalized minimization of `Lag` over the control set (0: the law
        /// did not run it, `Lag_uu` being free of `u`).
        starts: usize,
    },
    /// The active constraints at `t` cannot hold together.
    Infeasible {
        /// Time.
        t: f64,
        /// Names of the conflicting constraints.
        constraints: Vec<String>,
    },
    /// A constraint row of the law is not finite at the minimizer (e.g. `sqrt` of a negative
    /// state expression).
    NonFiniteRow {
        /// Time.
        t: f64,
        /// The constraint's name.
        constraint: String,
        /// Its value (NaN or infinite).
        value: f64,
    },
    /// The active-set iteration did not settle.
    NoConvergence {
        /// Time.
        t: f64,
        /// Iterations done.
        iterations: usize,
    },
}

impl std::fmt::Display for PointDiagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PointDiagnostic::NonConvex {
                t,
                pivot,
                regularized,
                starts,
            } => {
                write!(f, "at t = {t}: the Hamiltonian is not strictly convex in the controls (Lag_uu not positive definite, pivot {pivot:e})")?;
                if *starts > 0 {
                    write!(
                        f,
                        "; the globalized minimization of H over the control set from {starts} starts ended at no \
                         point where Lag_uu (reduced to the controls off their bounds) is positive definite"
                    )?;
                }
                if *regularized {
                    write!(
                        f,
                        "; the running cost is already strictly convex in the controls (a quadratic control cost \
                         or a regularization), so the non-convexity comes from the costate terms at this iterate: a \
                         larger regularization weight or a better guess of the costates is needed"
                    )
                } else {
                    write!(
                        f,
                        "; the minimum condition has no unique solution (bang-bang or singular arc). Add the \
                         regularization (1 - c + eps) |u|^2 to the running cost (paper eq 56) and continue in c"
                    )
                }
            }
            PointDiagnostic::Infeasible { t, constraints } => write!(
                f,
                "at t = {t}: the constraints {} cannot all hold (empty feasible set of the control)",
                constraints.join(", ")
            ),
            PointDiagnostic::NonFiniteRow { t, constraint, value } => write!(
                f,
                "at t = {t}: the constraint {constraint} is not finite ({value}) at the control law's minimizer"
            ),
            PointDiagnostic::NoConvergence { t, iterations } => write!(
                f,
                "at t = {t}: the active-set iteration of the control law did not settle in {iterations} iterations"
            ),
        }
    }
}
