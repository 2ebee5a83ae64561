//! The optimal-control model (DESIGN.md section 3.1, the paper's eqs 1-7):
//!
//! ```text
//! minimize   J = phi(x(tf), b, tf) + int_{t0}^{tf} L(x, u, b, t) dt
//! subject to x' = f(x, u, b, t)                    (dynamics)
//!            u_lo <= u <= u_hi                      (control bounds, CVIC)
//!            h(x, u, b, t) <= 0                     (mixed constraints, SCIC)
//!            g(x, b, t) <= 0                        (state constraints, SVIC, with a method)
//!            int k(x, u, b, t) dt = k_f             (integral constraints, IVEC)
//!            b_lo <= b <= b_hi                      (parameter bounds, PIC)
//!            x_i(t0), x_i(tf) fixed or free; psi(x(t0), x(tf), b, tf) = 0
//! ```
//!
//! Every expression may use the homotopy parameter `c` (DESIGN 3.6). Named constants stay
//! symbols in the expressions (their values are in [`Ocp::constants`]) so that a
//! continuation can vary any of them (e.g. the FDA `dt`).
//!
//! Which numbers are expressions and which are plain `f64`: everything that is part of the
//! problem's equations is an [`Expr`] that may use constants and `c` (bounds, fixed boundary
//! values, integral targets, method parameters such as `dt`); numbers that only start a
//! solve or set the time grid are `f64` (guesses, `t0`, `tf`, stage values).

use crate::expr::Expr;

/// Name of the independent variable (time).
pub const TIME: &str = "t";
/// Name of the homotopy parameter, `c` in [0, 1]: 0 the auxiliary problem, 1 the real one.
pub const HOMOTOPY: &str = "c";
/// Name of the initial time `t0` as a symbol in expressions.
pub const INITIAL_TIME: &str = "t0";
/// Name of the final time `tf` as a symbol in expressions (a parameter when it is free).
pub const FINAL_TIME: &str = "tf";
/// Suffix naming a state's value at `t0` in boundary equations: `x1_0` is `x1(t0)`.
pub const INITIAL_SUFFIX: &str = "_0";
/// Suffix naming a state's value at `tf` in boundary equations: `x1_f` is `x1(tf)`.
pub const FINAL_SUFFIX: &str = "_f";

/// The symbol `t`.
#[must_use]
pub fn time() -> Expr {
    Expr::symbol(TIME)
}
/// The symbol `c` (homotopy parameter).
#[must_use]
pub fn homotopy_parameter() -> Expr {
    Expr::symbol(HOMOTOPY)
}
/// The symbol `tf`.
#[must_use]
pub fn final_time() -> Expr {
    Expr::symbol(FINAL_TIME)
}
/// The symbol `t0`.
#[must_use]
pub fn initial_time() -> Expr {
    Expr::symbol(INITIAL_TIME)
}
/// Name of the symbol for `state(t0)`: `"{state}_0"`.
#[must_use]
pub fn initial_symbol_name(state: &str) -> String {
    format!("{state}{INITIAL_SUFFIX}")
}
/// Name of the symbol for `state(tf)`: `"{state}_f"`.
#[must_use]
pub fn final_symbol_name(state: &str) -> String {
    format!("{state}{FINAL_SUFFIX}")
}

/// A named constant: a symbol with a value. It stays a symbol in every expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    /// The symbol's name as used in expressions, unique among the problem's symbols.
    pub name: String,
    /// Its declared value (the value a continuation stage must end at).
    pub value: f64,
}

/// The condition on one state at one end of the horizon.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum EndCondition {
    /// No condition (transversality gives the costate there).
    #[default]
    Free,
    /// `x_i = value`; the value may use constants and `c`.
    Fixed(Expr),
}

impl EndCondition {
    /// The fixed value, if any.
    #[must_use]
    pub fn value(&self) -> Option<&Expr> {
        match self {
            EndCondition::Free => None,
            EndCondition::Fixed(v) => Some(v),
        }
    }
}

/// A state variable `x_i` with its boundary conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// The state's symbol name as declared, unique among the problem's symbols.
    pub name: String,
    /// Condition on `x_i(t0)`.
    pub initial: EndCondition,
    /// Condition on `x_i(tf)`.
    pub terminal: EndCondition,
}

/// A control `u_j` with optional bounds `lower <= u_j <= upper` (expressions of constants
/// and `c`; `None` = unbounded on that side).
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// The control's symbol name as declared, unique among the problem's symbols.
    pub name: String,
    /// Lower bound `u_lo` (constants and `c`); `None`: unbounded below.
    pub lower: Option<Expr>,
    /// Upper bound `u_hi` (constants and `c`); `None`: unbounded above.
    pub upper: Option<Expr>,
}

/// An unknown constant parameter `b_k` with a guess and optional bounds (PIC, eq 6).
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The parameter's symbol name as declared, unique among the problem's symbols.
    pub name: String,
    /// The starting value of `b_k` for the first solve.
    pub guess: f64,
    /// Lower bound `b_lo` (constants and `c`); `None`: unbounded below.
    pub lower: Option<Expr>,
    /// Upper bound `b_hi` (constants and `c`); `None`: unbounded above.
    pub upper: Option<Expr>,
}

/// The final time.
#[derive(Debug, Clone, PartialEq)]
pub enum FinalTime {
    /// `tf` is given.
    Fixed(f64),
    /// `tf` is an unknown (the indirect chain scales time, eqs 51-52), with a guess and
    /// optional bounds.
    Free {
        /// The starting value of `tf`, greater than `t0` and within the bounds.
        guess: f64,
        /// Lower bound on `tf`; `None`: none.
        lower: Option<f64>,
        /// Upper bound on `tf`; `None`: none.
        upper: Option<f64>,
    },
}

impl FinalTime {
    /// The fixed value or the guess.
    #[must_use]
    pub fn value_or_guess(&self) -> f64 {
        match self {
            FinalTime::Fixed(v) | FinalTime::Free { guess: v, .. } => *v,
        }
    }
    /// Whether `tf` is free.
    #[must_use]
    pub fn is_free(&self) -> bool {
        matches!(self, FinalTime::Free { .. })
    }
}

/// The time interval `[t0, tf]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Horizon {
    /// The initial time `t0` (always fixed).
    pub t0: f64,
    /// The final time `tf`, fixed or free.
    pub tf: FinalTime,
}

/// An inequality normalized to `g <= 0`. Build it with [`Compare::at_most`] /
/// [`Compare::at_least`] or directly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Inequality {
    /// The constraint function; the constraint is `g <= 0`.
    pub g: Expr,
}

/// Comparisons that build an [`Inequality`] from expressions:
/// `a.at_most(b)` is `a - b <= 0`, `a.at_least(b)` is `b - a <= 0`.
pub trait Compare {
    /// `self <= rhs`, normalized to `self - rhs <= 0`.
    fn at_most(&self, rhs: impl Into<Expr>) -> Inequality;
    /// `self >= rhs`, normalized to `rhs - self <= 0`.
    fn at_least(&self, rhs: impl Into<Expr>) -> Inequality;
}

impl Compare for Expr {
    fn at_most(&self, rhs: impl Into<Expr>) -> Inequality {
        Inequality {
            g: self - rhs.into(),
        }
    }
    fn at_least(&self, rhs: impl Into<Expr>) -> Inequality {
        Inequality {
            g: rhs.into() - self,
        }
    }
}

/// How a state constraint `g(x, b, t) <= 0` is handled by the indirect method. Only the
/// model stores this; the transformation chain implements each method.
#[derive(Debug, Clone, PartialEq)]
pub enum StateConstraintMethod {
    /// Finite difference approximation (the paper's eq 25): the state constraint becomes the
    /// mixed constraint `g(x + f(x, u) dt, t + dt) + kappa <= 0`. `dt` is physical time;
    /// `kappa >= 0` is a homotopic offset that should reach 0 at the end (eq 67).
    /// `softness` (see [`StateConstraintMethod::with_softness`]) is 0 for the hard row.
    Fda {
        /// The look-ahead step `dt > 0` in physical time (constants and `c`).
        dt: Expr,
        /// The offset `kappa >= 0` (constants and `c`); 0 for the real problem.
        kappa: Expr,
        /// The softness `rho >= 0` of the converted mixed row (constants and `c`); 0: hard.
        softness: Expr,
    },
    /// k-th order Taylor form `sum_{j=0..order} g^(j) dt^j / j! + kappa <= 0` with `g^(j)`
    /// the Lie derivatives along `f` (beyond the paper, for higher-order constraints).
    Taylor {
        /// The step `dt > 0` in physical time (constants and `c`).
        dt: Expr,
        /// The highest Lie derivative `k >= 1` in the sum.
        order: u32,
        /// The offset `kappa >= 0` (constants and `c`); 0 for the real problem.
        kappa: Expr,
        /// The softness `rho >= 0` of the converted mixed row (constants and `c`); 0: hard.
        softness: Expr,
    },
    /// Exponential penalty `exp(g / (1 - c + eps))` added to the running cost (eq 33).
    Penalty {
        /// The floor `eps > 0` of the penalty's width `1 - c + eps` (constants and `c`).
        eps: Expr,
    },
    /// Sequential constraint-free OCPs: interior boundary conditions at the farthest
    /// violation points, re-solved until feasible (the paper's SCOP baseline).
    Scop,
    /// Chosen by the solver from the constraint's order `k` ([`Ocp::constraint_order`]):
    /// [`StateConstraintMethod::Fda`] for `k = 1`, [`StateConstraintMethod::Taylor`] of order
    /// `k` above, with no offset and a hard row ([`Ocp::resolved_method`]).
    Automatic {
        /// The look-ahead step `dt > 0` in physical time (constants; default
        /// [`DEFAULT_LOOKAHEAD_DT`]).
        dt: Expr,
    },
}

/// The look-ahead step of a state constraint stated without `dt` (the docs' and the
/// paper's FDA step, sec. 5: `dt = 1e-3`).
pub const DEFAULT_LOOKAHEAD_DT: f64 = 1e-3;

impl StateConstraintMethod {
    /// FDA with step `dt` (a number, or a constant's symbol) and no offset.
    #[must_use]
    pub fn fda(dt: impl Into<Expr>) -> Self {
        StateConstraintMethod::Fda {
            dt: dt.into(),
            kappa: Expr::constant(0.0),
            softness: Expr::constant(0.0),
        }
    }
    /// Taylor form of the given order with step `dt` and no offset.
    #[must_use]
    pub fn taylor(dt: impl Into<Expr>, order: u32) -> Self {
        StateConstraintMethod::Taylor {
            dt: dt.into(),
            order,
            kappa: Expr::constant(0.0),
            softness: Expr::constant(0.0),
        }
    }
    /// The method chosen by the solver from the constraint's order, with look-ahead `dt`.
    #[must_use]
    pub fn automatic(dt: impl Into<Expr>) -> Self {
        StateConstraintMethod::Automatic { dt: dt.into() }
    }
    /// Exponential penalty with `eps`.
    #[must_use]
    pub fn penalty(eps: impl Into<Expr>) -> Self {
        StateConstraintMethod::Penalty { eps: eps.into() }
    }
    /// The same method with offset `kappa` (FDA and Taylor only; others are returned as is).
    #[must_use]
    pub fn with_kappa(self, kappa: impl Into<Expr>) -> Self {
        match self {
            StateConstraintMethod::Fda { dt, softness, .. } => StateConstraintMethod::Fda {
                dt,
                kappa: kappa.into(),
                softness,
            },
            StateConstraintMethod::Taylor { dt, order, softness, .. } => StateConstraintMethod::Taylor {
                dt,
                order,
                kappa: kappa.into(),
                softness,
            },
            other => other,
        }
    }
    /// The same method with its mixed row made soft (FDA and Taylor only; others are
    /// returned as is). With `softness = rho > 0` the control law enforces the converted row
    /// `h(x, u) <= 0` as `h - rho mu <= 0`, `mu >= 0`, `mu (h - rho mu) = 0`: the KKT
    /// conditions of the quadratic penalty `max(h, 0)^2 / (2 rho)` added to `H`, so the
    /// row may exceed 0 by `rho mu` where it is active (`mu` in the units of the derived
    /// conditions, see `pontryagin derive`). Where the row meets active control bounds
    /// (three active rows for two controls, as at a torque corner) the hard row's
    /// multiplier jumps from one side to the other, and the costate equations with it;
    /// the soft row's multiplier `max(h, 0) / rho` is continuous there, and its KKT matrix
    /// `[Lag_uu A^T; A -rho I]` is nonsingular whenever the active hard rows are independent
    /// (boxes always are). A continuation stage can then move `rho` towards 0 (it may use
    /// constants and `c`; a value that turns negative on the way counts as 0).
    #[must_use]
    pub fn with_softness(self, softness: impl Into<Expr>) -> Self {
        match self {
            StateConstraintMethod::Fda { dt, kappa, .. } => StateConstraintMethod::Fda {
                dt,
                kappa,
                softness: softness.into(),
            },
            StateConstraintMethod::Taylor { dt, order, kappa, .. } => StateConstraintMethod::Taylor {
                dt,
                order,
                kappa,
                softness: softness.into(),
            },
            other => other,
        }
    }
    /// Short lowercase name as used in problem files (`fda`, `taylor`, `penalty`, `scop`;
    /// `automatic` when the file gives no method).
    #[must_use]
    pub fn keyword(&self) -> &'static str {
        match self {
            StateConstraintMethod::Fda { .. } => "fda",
            StateConstraintMethod::Taylor { .. } => "taylor",
            StateConstraintMethod::Penalty { .. } => "penalty",
            StateConstraintMethod::Scop => "scop",
            StateConstraintMethod::Automatic { .. } => "automatic",
        }
    }
}

/// A mixed state-control constraint `h(x, u, b, t) <= 0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MixedConstraint {
    /// The constraint's name, unique among all constraints (it labels report columns).
    pub name: String,
    /// The constraint function `h(x, u, b, t)`; the constraint is `h <= 0`.
    pub h: Expr,
    /// Softness `rho >= 0` in the control law (constants and `c`; 0: hard), as for a state
    /// constraint's FDA row ([`StateConstraintMethod::with_softness`]).
    pub softness: Expr,
}

/// A pure state constraint `g(x, b, t) <= 0` with its handling method.
#[derive(Debug, Clone, PartialEq)]
pub struct StateConstraint {
    /// The constraint's name, unique among all constraints (it labels report columns).
    pub name: String,
    /// The constraint function `g(x, b, t)` (no controls); the constraint is `g <= 0`.
    pub g: Expr,
    /// How the indirect method enforces it.
    pub method: StateConstraintMethod,
}

/// How an integral compares with its value: `int k dt = value`, `<= value` or `>= value`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Relation {
    /// `=`.
    Equal,
    /// `<=`.
    AtMost,
    /// `>=`.
    AtLeast,
}

impl Relation {
    /// The signed violation of `q REL target`: `q - target` for `<=`, `target - q` for `>=`
    /// (feasible where `<= 0`), `|q - target|` for `=`.
    #[must_use]
    pub fn excess(self, q: f64, target: f64) -> f64 {
        match self {
            Relation::Equal => (q - target).abs(),
            Relation::AtMost => q - target,
            Relation::AtLeast => target - q,
        }
    }

    /// The operator as written in a formula (`=`, `<=`, `>=`).
    #[must_use]
    pub fn symbol(self) -> &'static str {
        match self {
            Relation::Equal => "=",
            Relation::AtMost => "<=",
            Relation::AtLeast => ">=",
        }
    }
}

/// An integral constraint `int_{t0}^{tf} k(x, u, b, t) dt` `=`, `<=` or `>=` `value`
/// (eq 5; an inequality carries a constant multiplier `nu >= 0` with complementarity).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IntegralConstraint {
    /// The constraint's name, unique among all constraints (it labels report columns).
    pub name: String,
    /// The integrand `k(x, u, b, t)`.
    pub integrand: Expr,
    /// How the integral compares with `value`.
    pub relation: Relation,
    /// `k_f`, an expression of constants and `c`.
    pub value: Expr,
}

/// Whether a boundary condition is an equation `psi = 0` or an inequality `psi <= 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BoundaryKind {
    /// `psi = 0`, with a free multiplier `nu`.
    Equation,
    /// `psi <= 0`, with a multiplier `nu >= 0` and `nu psi = 0`.
    Inequality,
}

/// A general boundary condition `psi = 0` or `psi <= 0`, where `psi` uses `x_0`/`x_f`
/// symbols (see [`initial_symbol_name`]), parameters, constants, `c`, `t0` and `tf`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoundaryEquation {
    /// The equation's name, unique among all constraints (it labels report columns).
    pub name: String,
    /// The residual `psi(x(t0), x(tf), b, tf)`, in `x_0` / `x_f` symbols.
    pub psi: Expr,
    /// `psi = 0` or `psi <= 0`.
    pub kind: BoundaryKind,
}

/// The powers of the convex homotopy `X = c^n X1 + (1 - c^n) X0` (eq 15) for each part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomotopyPowers {
    /// `n_s`, the system (eq 16).
    pub system: f64,
    /// `n_p`, the performance index (eq 17).
    pub cost: f64,
    /// `n_B`, the boundary conditions (eq 18).
    pub boundary: f64,
    /// `n_b`, the parameters (eq 19).
    pub parameters: f64,
}

impl Default for HomotopyPowers {
    /// All powers 1 (a linear blend).
    fn default() -> Self {
        HomotopyPowers {
            system: 1.0,
            cost: 1.0,
            boundary: 1.0,
            parameters: 1.0,
        }
    }
}

/// The auxiliary (c = 0) parts of the homotopy, eqs 16-19. `None` means "the same as the
/// real problem" for that part. Vectors are indexed like the model's states, boundary
/// equations and parameters, and are empty when nothing of that part is declared.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AuxProblem {
    /// `f_hat_i` per state (eq 16).
    pub dynamics: Vec<Option<Expr>>,
    /// `L_hat` (eq 17).
    pub running_cost: Option<Expr>,
    /// `phi_hat` (eq 17).
    pub terminal_cost: Option<Expr>,
    /// Auxiliary fixed initial values per state (eq 18); only for states fixed at `t0`.
    pub initial: Vec<Option<Expr>>,
    /// Auxiliary fixed final values per state (eq 18); only for states fixed at `tf`.
    pub terminal: Vec<Option<Expr>>,
    /// `B_hat` per general boundary equation (eq 18).
    pub boundary_equations: Vec<Option<Expr>>,
    /// `b0` per parameter (eq 19): the term `(1 - c^n_b) int |b - b0|^2 dt` pulls the
    /// parameters from `b0` at c = 0.
    pub parameter_start: Vec<Option<f64>>,
}

impl AuxProblem {
    /// Whether no auxiliary part is declared at all.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.dynamics.iter().all(Option::is_none)
            && self.running_cost.is_none()
            && self.terminal_cost.is_none()
            && self.initial.iter().all(Option::is_none)
            && self.terminal.iter().all(Option::is_none)
            && self.boundary_equations.iter().all(Option::is_none)
            && self.parameter_start.iter().all(Option::is_none)
    }
}

/// The scalar a continuation stage moves.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum ContinuationParameter {
    /// The homotopy parameter `c`.
    Homotopy,
    /// A named constant of the model (e.g. the FDA `dt`).
    Constant(String),
}

impl ContinuationParameter {
    /// The symbol name (`c` or the constant's name).
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            ContinuationParameter::Homotopy => HOMOTOPY,
            ContinuationParameter::Constant(n) => n,
        }
    }
}

/// How the steps of an automatic continuation stage are spaced: the coordinate in which
/// [`crate::homotopy::StepControl`] measures its steps (the homotopy layer uses this type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Spacing {
    /// Steps in the value itself.
    #[default]
    Linear,
    /// Steps in `ln(value)` (for scalars such as `dt` over decades; both ends > 0).
    Logarithmic,
}

/// The path of one stage.
#[derive(Debug, Clone, PartialEq)]
pub enum StagePath {
    /// From `from` to `to` with automatic step control.
    Automatic {
        /// The value at the start of the stage.
        from: f64,
        /// The value at the end of the stage.
        to: f64,
        /// The coordinate the step control measures steps in.
        spacing: Spacing,
    },
    /// Exactly these values in order (reproduces a hand-picked "zero path").
    Values(Vec<f64>),
}

impl StagePath {
    /// First value of the stage.
    #[must_use]
    pub fn start(&self) -> f64 {
        match self {
            StagePath::Automatic { from, .. } => *from,
            StagePath::Values(v) => v.first().copied().unwrap_or(f64::NAN),
        }
    }
    /// Last value of the stage.
    #[must_use]
    pub fn end(&self) -> f64 {
        match self {
            StagePath::Automatic { to, .. } => *to,
            StagePath::Values(v) => v.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// One continuation stage: one scalar moved along a path while everything else is held.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// The scalar this stage moves (`c` or a named constant).
    pub parameter: ContinuationParameter,
    /// The values it takes on the way.
    pub path: StagePath,
}

/// A named sequence of stages. Semantics: before the first stage, every continued scalar
/// holds the start value of its first stage; after its last stage it holds that stage's end
/// value, which must equal its declared value (1 for `c`), so the last problem solved is the
/// real one. Scalars no stage moves keep their declared values (c = 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The schedule's name, unique among the problem's schedules (chosen by name when
    /// solving).
    pub name: String,
    /// The stages, run in order.
    pub stages: Vec<Stage>,
}

impl Schedule {
    /// The value scalar `param` holds before any stage runs (`None` if no stage moves it).
    #[must_use]
    pub fn start_value(&self, param: &ContinuationParameter) -> Option<f64> {
        self.stages
            .iter()
            .find(|s| &s.parameter == param)
            .map(|s| s.path.start())
    }
}

/// A control regularization added by the solver (DESIGN 7.1, the paper's eq 56):
/// `term = eps * sum_i ((u_i - m_i) / r_i)^2` with `m_i`, `r_i` the mid-point and half-range
/// of `u_i`'s box (`m = 0`, `r = 1` where a side is unbounded) and `eps` the named constant
/// `weight`. The term is part of the running cost the BVP minimizes but not of the problem's
/// objective: the solution reports `int term dt` apart from the cost (built by
/// [`Ocp::with_control_regularization`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlRegularization {
    /// The name of the constant `eps` (a fresh name, continued towards 0 by a stage).
    pub weight: String,
    /// `eps * sum_i ((u_i - m_i) / r_i)^2`.
    pub term: Expr,
}

/// Everything the continuation engine reads from the problem (issue 5).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HomotopySpec {
    /// Auxiliary parts for c = 0 (eqs 16-19).
    pub aux: AuxProblem,
    /// Powers n_s, n_p, n_B, n_b.
    pub powers: HomotopyPowers,
    /// Factor on the constraint multipliers in the Lagrangian, `Lag = H + s mu^T h` (the
    /// paper's `c mu` in eq 38); `None` means 1.
    pub multiplier_scale: Option<Expr>,
    /// Schedules; the first is the default. Empty: the engine chooses.
    pub schedules: Vec<Schedule>,
    /// A regularization term added to the running cost but excluded from the reported
    /// objective (`None` in a problem as written; see [`ControlRegularization`]).
    pub regularization: Option<ControlRegularization>,
    /// Stages added by the solver's own rewrites of a problem stated without `[homotopy]`
    /// ([`Ocp::prepare_plain`]): each moves a constant the rewrite introduced from its start
    /// value to its declared value, at which the rewritten problem is the stated one. The
    /// solver runs them after its first solve (before the regularization weight decreases).
    /// Empty in a problem as written; not part of [`HomotopySpec::is_declared`].
    pub solver_stages: Vec<Stage>,
}

impl HomotopySpec {
    /// Whether the problem declares any homotopy part: auxiliary parts, a multiplier scale
    /// or a schedule (a file with a `[homotopy]` table that does anything).
    #[must_use]
    pub fn is_declared(&self) -> bool {
        !self.aux.is_empty() || self.multiplier_scale.is_some() || !self.schedules.is_empty()
    }
    /// The default (first) schedule.
    #[must_use]
    pub fn default_schedule(&self) -> Option<&Schedule> {
        self.schedules.first()
    }
    /// The schedule with this name.
    #[must_use]
    pub fn schedule(&self, name: &str) -> Option<&Schedule> {
        self.schedules.iter().find(|s| s.name == name)
    }
}

/// An optimal control problem. Build it with [`Ocp::builder`] (validated) or read it from
/// a problem file ([`crate::problem_file::read_problem_file`]); fields are public for the
/// transformation chain, and [`Ocp::validate`] rechecks a hand-made value.
#[derive(Debug, Clone, PartialEq)]
pub struct Ocp {
    /// The problem's name, as titled in reports and plots.
    pub name: String,
    /// A free-text description of the problem (may be empty).
    pub description: String,
    /// Named constants, in declaration order.
    pub constants: Vec<Constant>,
    /// States `x`, in declaration order (the order of `x` in every vector).
    pub states: Vec<State>,
    /// Controls `u`, in declaration order.
    pub controls: Vec<Control>,
    /// Unknown constant parameters `b`, in declaration order.
    pub parameters: Vec<Parameter>,
    /// The time interval `[t0, tf]`.
    pub horizon: Horizon,
    /// `f_i`, indexed like `states`.
    pub dynamics: Vec<Expr>,
    /// `L` (0 if none).
    pub running_cost: Expr,
    /// `phi`, in terms of the state symbols (meaning their values at `tf`), parameters,
    /// constants, `c` and `tf` (0 if none).
    pub terminal_cost: Expr,
    /// Mixed constraints `h(x, u, b, t) <= 0`.
    pub mixed_constraints: Vec<MixedConstraint>,
    /// Pure state constraints `g(x, b, t) <= 0`, each with its method.
    pub state_constraints: Vec<StateConstraint>,
    /// Integral constraints `int k dt = k_f`.
    pub integral_constraints: Vec<IntegralConstraint>,
    /// General boundary equations `psi = 0`.
    pub boundary_equations: Vec<BoundaryEquation>,
    /// The homotopy declarations: auxiliary parts, powers, multiplier scale, schedules.
    pub homotopy: HomotopySpec,
}

impl Ocp {
    /// Starts building a problem called `name`.
    #[must_use]
    pub fn builder(name: &str) -> crate::ocp::OcpBuilder {
        crate::ocp::OcpBuilder::new(name)
    }
    /// The same problem with a free `tf`'s guess moved inside its bounds, away from both:
    /// the middle of `[lower, upper]`, twice as far from a lone lower bound (at least
    /// `1 + |lower|` beyond it), half way from `t0` to a lone upper bound. `None` for a
    /// fixed or unbounded `tf`, or when the guess is there already.
    #[must_use]
    pub fn with_final_time_guess_inside(&self) -> Option<Ocp> {
        let FinalTime::Free { guess, lower, upper } = self.horizon.tf else { return None };
        let inside = match (lower, upper) {
            (Some(lo), Some(hi)) => 0.5 * (lo + hi),
            (Some(lo), None) => lo + (2.0 * (guess - lo)).max(1.0 + lo.abs()),
            (None, Some(hi)) => self.horizon.t0 + 0.5 * (hi - self.horizon.t0),
            (None, None) => return None,
        };
        if !inside.is_finite() || inside <= self.horizon.t0 || (inside - guess).abs() <= 1e-12 * (1.0 + guess.abs()) {
            return None;
        }
        let mut o = self.clone();
        o.horizon.tf = FinalTime::Free { guess: inside, lower, upper };
        Some(o)
    }


    /// State symbols in order.
    #[must_use]
    pub fn state_symbols(&self) -> Vec<Expr> {
        self.states.iter().map(|s| Expr::symbol(&s.name)).collect()
    }
    /// Control symbols in order.
    #[must_use]
    pub fn control_symbols(&self) -> Vec<Expr> {
        self.controls.iter().map(|s| Expr::symbol(&s.name)).collect()
    }
    /// Parameter symbols in order.
    #[must_use]
    pub fn parameter_symbols(&self) -> Vec<Expr> {
        self.parameters.iter().map(|s| Expr::symbol(&s.name)).collect()
    }
    /// The value of a named constant.
    #[must_use]
    pub fn constant_value(&self, name: &str) -> Option<f64> {
        self.constants.iter().find(|k| k.name == name).map(|k| k.value)
    }

    /// Evaluates an expression of constants and `c` (a bound, a fixed boundary value, a
    /// method parameter) with the declared constant values and the given `c`.
    pub fn eval_value(&self, e: &Expr, c: f64) -> Result<f64, crate::expr::EvalError> {
        e.eval(&|name: &str| {
            if name == HOMOTOPY {
                Some(c)
            } else {
                self.constant_value(name)
            }
        })
    }
}
