//! A solver-independent nonlinear program and its solution by IPOPT.
//!
//! The NLP is
//! ```text
//!   minimize f(x)   over x in R^n
//!   subject to  g_L <= g(x) <= g_U   (m constraints; g_L = g_U for an equality)
//!               x_L <= x    <= x_U   (infinite bounds allowed)
//! ```
//! with the Lagrangian in IPOPT's convention (Wächter and Biegler 2006, eq. 2-4; IPOPT
//! documentation "The C interface")
//! ```text
//!   L(x, lambda, z_L, z_U) = f(x) + lambda^T g(x) - z_L^T (x - x_L) + z_U^T (x - x_U),
//! ```
//! so that at a KKT point `grad f + J^T lambda - z_L + z_U = 0`, with `z_L, z_U >= 0`.
//!
//! **Sign convention of `lambda`** (tested in `tests/ipopt_nlp.rs`): for an active upper
//! bound `g_i(x) <= g_U,i` the multiplier is `lambda_i >= 0`, for an active lower bound
//! `g_i(x) >= g_L,i` it is `lambda_i <= 0`; for an equality `g_i(x) = b_i`,
//! `lambda_i = -d f* / d b_i` (the sensitivity of the optimal value with a minus sign).
//!
//! Sparse matrices are triplet lists `(row, col)` in a fixed order; the evaluation routines
//! fill the values in the same order. Duplicate entries are summed by IPOPT. The Hessian of
//! the Lagrangian `sigma * hess f + sum_i lambda_i hess g_i` is given by its lower triangle
//! (`row >= col`).

use super::DirectError;

/// A nonlinear program in IPOPT's form (see the module documentation for the formulas).
///
/// Evaluation routines fill the output slices completely. A non-finite value (NaN or
/// infinity) in any output tells the solver the point cannot be evaluated: IPOPT then
/// shortens the step (backtracking). A panic inside an evaluation routine is caught and
/// treated the same way; it never unwinds into the C library.
pub trait Nlp {
    /// Number of variables `n` (at least 1).
    fn n_vars(&self) -> usize;
    /// Number of constraints `m`.
    fn n_cons(&self) -> usize;
    /// Variable bounds `x_L`, `x_U` (each of length `n`; `f64::INFINITY` for none).
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]);
    /// Constraint bounds `g_L`, `g_U` (each of length `m`; equal for an equality).
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]);
    /// The starting point `x0` (length `n`).
    fn initial_point(&self, x0: &mut [f64]);
    /// The objective `f(x)`.
    fn objective(&self, x: &[f64]) -> f64;
    /// The gradient `grad f(x)` (length `n`).
    fn gradient(&self, x: &[f64], grad: &mut [f64]);
    /// The constraints `g(x)` (length `m`).
    fn constraints(&self, x: &[f64], g: &mut [f64]);
    /// The Jacobian sparsity: triplets `(row < m, col < n)` of `d g / d x`.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// The Jacobian values, in the order of [`Nlp::jacobian_structure`].
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]);
    /// The sparsity of the lower triangle (`row >= col`) of the Hessian of the Lagrangian,
    /// or `None` if the NLP provides no second derivatives (then only
    /// [`HessianMode::LimitedMemory`] can be used).
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// Values of `obj_factor * hess f(x) + sum_i lambda_i hess g_i(x)` (lower triangle), in
    /// the order of [`Nlp::hessian_structure`].
    fn hessian_values(&self, x: &[f64], obj_factor: f64, lambda: &[f64], values: &mut [f64]) {
        let _ = (x, obj_factor, lambda);
        values.fill(f64::NAN);
    }
}

/// Barrier parameter update strategy (IPOPT option `mu_strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum MuStrategy {
    /// Fiacco–McCormick monotone decrease (IPOPT's default).
    #[default]
    Monotone,
    /// Adaptive update (Nocedal, Wächter, Waltz 2009); often fewer iterations.
    Adaptive,
}

impl MuStrategy {
    /// The IPOPT option value.
    #[cfg_attr(not(feature = "ipopt"), allow(dead_code))]
    pub(crate) fn ipopt_value(self) -> &'static str {
        match self {
            MuStrategy::Monotone => "monotone",
            MuStrategy::Adaptive => "adaptive",
        }
    }
}

/// How the Hessian of the Lagrangian is obtained (IPOPT option `hessian_approximation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum HessianMode {
    /// Exact second derivatives from [`Nlp::hessian_values`].
    #[default]
    Exact,
    /// Limited-memory quasi-Newton (L-BFGS) approximation; the NLP's Hessian is not used.
    LimitedMemory,
}

impl HessianMode {
    /// The IPOPT option value.
    #[cfg_attr(not(feature = "ipopt"), allow(dead_code))]
    pub(crate) fn ipopt_value(self) -> &'static str {
        match self {
            HessianMode::Exact => "exact",
            HessianMode::LimitedMemory => "limited-memory",
        }
    }
}

/// Starting multipliers for a warm start (IPOPT option `warm_start_init_point = yes`),
/// usually the multipliers of a previous solution of a nearby NLP.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WarmStart {
    /// Constraint multipliers (length `m`).
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers (length `n`).
    pub z_l: Vec<f64>,
    /// Upper-bound multipliers (length `n`).
    pub z_u: Vec<f64>,
    /// How far the start is pushed inside the bounds (`warm_start_bound_push`).
    pub bound_push: f64,
    /// How far the bound multipliers are pushed from zero (`warm_start_mult_bound_push`).
    pub mult_bound_push: f64,
    /// Initial barrier parameter (`mu_init`).
    pub mu_init: f64,
}

impl WarmStart {
    /// Push amounts for a warm start: IPOPT's defaults (1e-3 pushes, `mu_init` = 0.1) are
    /// meant for cold starts and move a good starting point far from the previous solution;
    /// the IPOPT documentation ("Warm start" options) advises lowering them. 1e-6 keeps the
    /// start near the previous solution while staying strictly interior.
    pub const DEFAULT_PUSH: f64 = 1e-6;

    /// A warm start from multipliers, with [`WarmStart::DEFAULT_PUSH`] for the push amounts
    /// and the initial barrier parameter.
    #[must_use]
    pub fn new(lambda: Vec<f64>, z_l: Vec<f64>, z_u: Vec<f64>) -> Self {
        WarmStart {
            lambda,
            z_l,
            z_u,
            bound_push: Self::DEFAULT_PUSH,
            mult_bound_push: Self::DEFAULT_PUSH,
            mu_init: Self::DEFAULT_PUSH,
        }
    }

    /// A warm start from a previous solution's multipliers.
    #[must_use]
    pub fn from_solution(sol: &NlpSolution) -> Self {
        Self::new(sol.lambda.clone(), sol.z_l.clone(), sol.z_u.clone())
    }
}

/// Settings of an NLP solve. Defaults are IPOPT's own, except `print_level` = 0 (the
/// library prints nothing).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NlpSettings {
    /// Convergence tolerance on the scaled KKT error (IPOPT `tol`, default 1e-8).
    pub tol: f64,
    /// Tolerance for "solved to acceptable level" (IPOPT `acceptable_tol`, default 1e-6).
    pub acceptable_tol: f64,
    /// Absolute tolerance on the constraint violation (IPOPT `constr_viol_tol`, default 1e-4).
    pub constr_viol_tol: f64,
    /// Relative relaxation of all bounds (IPOPT `bound_relax_factor`, default 1e-8); 0
    /// keeps bounds exact (moves a state-constrained cost at the 1e-8 level otherwise).
    pub bound_relax_factor: f64,
    /// Maximum number of iterations (IPOPT `max_iter`, default 3000).
    pub max_iter: usize,
    /// Maximum CPU time in seconds (IPOPT `max_cpu_time`, default 1e6).
    pub max_cpu_time_s: f64,
    /// IPOPT's output verbosity 0..=12 (IPOPT `print_level`); 0 = silent (our default).
    /// The banner is always suppressed (`sb = yes`).
    pub print_level: u8,
    /// Barrier parameter strategy.
    pub mu_strategy: MuStrategy,
    /// Exact or quasi-Newton Hessian.
    pub hessian: HessianMode,
    /// Starting multipliers; `None` = cold start. The linear solver is IPOPT's default
    /// (MUMPS in Debian's build).
    pub warm_start: Option<WarmStart>,
}

impl Default for NlpSettings {
    fn default() -> Self {
        NlpSettings {
            tol: 1e-8,
            acceptable_tol: 1e-6,
            constr_viol_tol: 1e-4,
            bound_relax_factor: 1e-8,
            max_iter: 3000,
            max_cpu_time_s: 1e6,
            print_level: 0,
            mu_strategy: MuStrategy::default(),
            hessian: HessianMode::default(),
            warm_start: None,
        }
    }
}

/// Largest `print_level` IPOPT accepts.
const MAX_PRINT_LEVEL: u8 = 12;

impl NlpSettings {
    /// Checks that every setting is in its valid range.
    pub fn validate(&self) -> Result<(), DirectError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DirectError::InvalidSetting {
                    name,
                    value: v.to_string(),
                    reason: "must be finite and > 0",
                })
            }
        };
        positive("tol", self.tol)?;
        positive("acceptable_tol", self.acceptable_tol)?;
        positive("constr_viol_tol", self.constr_viol_tol)?;
        positive("max_cpu_time_s", self.max_cpu_time_s)?;
        if !(self.bound_relax_factor.is_finite() && self.bound_relax_factor >= 0.0) {
            return Err(DirectError::InvalidSetting {
                name: "bound_relax_factor",
                value: self.bound_relax_factor.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        if self.max_iter > i32::MAX as usize {
            return Err(DirectError::InvalidSetting {
                name: "max_iter",
                value: self.max_iter.to_string(),
                reason: "must fit a C int",
            });
        }
        if self.print_level > MAX_PRINT_LEVEL {
            return Err(DirectError::InvalidSetting {
                name: "print_level",
                value: self.print_level.to_string(),
                reason: "must be in 0..=12",
            });
        }
        if let Some(ws) = &self.warm_start {
            positive("warm_start.bound_push", ws.bound_push)?;
            positive("warm_start.mult_bound_push", ws.mult_bound_push)?;
            positive("warm_start.mu_init", ws.mu_init)?;
        }
        Ok(())
    }
}

/// How an NLP run ended: IPOPT's `ApplicationReturnStatus` (IpReturnCodes_inc.h), with
/// the C integer value of each code given by [`NlpStatus::code`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum NlpStatus {
    /// `Solve_Succeeded` (0): converged to the requested tolerance.
    Solved,
    /// `Solved_To_Acceptable_Level` (1): converged to `acceptable_tol` only.
    SolvedAcceptable,
    /// `Infeasible_Problem_Detected` (2): converged to a point of locally minimal
    /// infeasibility.
    Infeasible,
    /// `Search_Direction_Becomes_Too_Small` (3).
    SearchDirectionTooSmall,
    /// `Diverging_Iterates` (4): the iterates grow without bound.
    DivergingIterates,
    /// `User_Requested_Stop` (5): the observer asked to stop.
    UserRequestedStop,
    /// `Feasible_Point_Found` (6) (only in square-problem mode).
    FeasiblePointFound,
    /// `Maximum_Iterations_Exceeded` (-1).
    MaxIterations,
    /// `Restoration_Failed` (-2).
    RestorationFailed,
    /// `Error_In_Step_Computation` (-3).
    ErrorInStepComputation,
    /// `Maximum_CpuTime_Exceeded` (-4).
    MaxCpuTime,
    /// `Not_Enough_Degrees_Of_Freedom` (-10): more equality constraints than variables.
    NotEnoughDegreesOfFreedom,
    /// `Invalid_Problem_Definition` (-11).
    InvalidProblemDefinition,
    /// `Invalid_Option` (-12).
    InvalidOption,
    /// `Invalid_Number_Detected` (-13): the model returned a non-finite value where IPOPT
    /// cannot backtrack (e.g. at the starting point).
    InvalidNumberDetected,
    /// `Unrecoverable_Exception` (-100).
    UnrecoverableException,
    /// `NonIpopt_Exception_Thrown` (-101).
    NonIpoptException,
    /// `Insufficient_Memory` (-102).
    InsufficientMemory,
    /// `Internal_Error` (-199).
    InternalError,
    /// A code not in IPOPT 3.11's header (kept so that a newer library is still reported).
    Unknown(i32),
}

impl NlpStatus {
    /// All statuses of IPOPT 3.11, in header order.
    pub const ALL: [NlpStatus; 19] = [
        NlpStatus::Solved,
        NlpStatus::SolvedAcceptable,
        NlpStatus::Infeasible,
        NlpStatus::SearchDirectionTooSmall,
        NlpStatus::DivergingIterates,
        NlpStatus::UserRequestedStop,
        NlpStatus::FeasiblePointFound,
        NlpStatus::MaxIterations,
        NlpStatus::RestorationFailed,
        NlpStatus::ErrorInStepComputation,
        NlpStatus::MaxCpuTime,
        NlpStatus::NotEnoughDegreesOfFreedom,
        NlpStatus::InvalidProblemDefinition,
        NlpStatus::InvalidOption,
        NlpStatus::InvalidNumberDetected,
        NlpStatus::UnrecoverableException,
        NlpStatus::NonIpoptException,
        NlpStatus::InsufficientMemory,
        NlpStatus::InternalError,
    ];

    /// The C value of IPOPT's `enum ApplicationReturnStatus`.
    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            NlpStatus::Solved => 0,
            NlpStatus::SolvedAcceptable => 1,
            NlpStatus::Infeasible => 2,
            NlpStatus::SearchDirectionTooSmall => 3,
            NlpStatus::DivergingIterates => 4,
            NlpStatus::UserRequestedStop => 5,
            NlpStatus::FeasiblePointFound => 6,
            NlpStatus::MaxIterations => -1,
            NlpStatus::RestorationFailed => -2,
            NlpStatus::ErrorInStepComputation => -3,
            NlpStatus::MaxCpuTime => -4,
            NlpStatus::NotEnoughDegreesOfFreedom => -10,
            NlpStatus::InvalidProblemDefinition => -11,
            NlpStatus::InvalidOption => -12,
            NlpStatus::InvalidNumberDetected => -13,
            NlpStatus::UnrecoverableException => -100,
            NlpStatus::NonIpoptException => -101,
            NlpStatus::InsufficientMemory => -102,
            NlpStatus::InternalError => -199,
            NlpStatus::Unknown(c) => c,
        }
    }

    /// The status for a C value of `ApplicationReturnStatus`.
    #[must_use]
    pub fn from_code(code: i32) -> Self {
        Self::ALL
            .iter()
            .copied()
            .find(|s| s.code() == code)
            .unwrap_or(NlpStatus::Unknown(code))
    }

    /// True for [`NlpStatus::Solved`] and [`NlpStatus::SolvedAcceptable`].
    #[must_use]
    pub fn is_success(self) -> bool {
        matches!(self, NlpStatus::Solved | NlpStatus::SolvedAcceptable)
    }
}

impl std::fmt::Display for NlpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = match self {
            NlpStatus::Solved => "solved",
            NlpStatus::SolvedAcceptable => "solved to acceptable level",
            NlpStatus::Infeasible => "infeasible problem detected",
            NlpStatus::SearchDirectionTooSmall => "search direction becomes too small",
            NlpStatus::DivergingIterates => "diverging iterates",
            NlpStatus::UserRequestedStop => "user requested stop",
            NlpStatus::FeasiblePointFound => "feasible point found",
            NlpStatus::MaxIterations => "maximum iterations exceeded",
            NlpStatus::RestorationFailed => "restoration failed",
            NlpStatus::ErrorInStepComputation => "error in step computation",
            NlpStatus::MaxCpuTime => "maximum CPU time exceeded",
            NlpStatus::NotEnoughDegreesOfFreedom => "not enough degrees of freedom",
            NlpStatus::InvalidProblemDefinition => "invalid problem definition",
            NlpStatus::InvalidOption => "invalid option",
            NlpStatus::InvalidNumberDetected => "invalid number (NaN/Inf) detected",
            NlpStatus::UnrecoverableException => "unrecoverable exception",
            NlpStatus::NonIpoptException => "non-IPOPT exception thrown",
            NlpStatus::InsufficientMemory => "insufficient memory",
            NlpStatus::InternalError => "internal error",
            NlpStatus::Unknown(c) => return write!(f, "unknown IPOPT status {c}"),
        };
        write!(f, "{text} (IPOPT status {})", self.code())
    }
}

/// Counters and timing of an NLP run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NlpStats {
    /// IPOPT iterations (from its intermediate callback: the last `iter_count` seen).
    pub iterations: usize,
    /// Wall-clock time of `IpoptSolve`, seconds.
    pub wall_time_s: f64,
    /// Objective evaluations.
    pub n_eval_f: usize,
    /// Gradient evaluations.
    pub n_eval_grad_f: usize,
    /// Constraint evaluations.
    pub n_eval_g: usize,
    /// Jacobian value evaluations.
    pub n_eval_jac_g: usize,
    /// Hessian value evaluations.
    pub n_eval_h: usize,
    /// Evaluations refused because the model returned a non-finite value or panicked.
    pub n_eval_failures: usize,
}

/// The result of an NLP run (also when it failed: the last iterate is kept).
#[must_use]
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NlpSolution {
    /// How the run ended.
    pub status: NlpStatus,
    /// The final point (length `n`).
    pub x: Vec<f64>,
    /// The constraints at `x` (length `m`).
    pub g: Vec<f64>,
    /// Constraint multipliers (length `m`; sign convention in the module documentation).
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers `z_L >= 0` (length `n`).
    pub z_l: Vec<f64>,
    /// Upper-bound multipliers `z_U >= 0` (length `n`).
    pub z_u: Vec<f64>,
    /// The objective `f(x)`.
    pub objective: f64,
    /// The largest violation of a constraint or variable bound at `x` (absolute).
    pub max_violation: f64,
    /// Counters and timing.
    pub stats: NlpStats,
}

/// IPOPT's algorithm phase in an intermediate callback (`enum AlgorithmMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgorithmMode {
    /// Regular iterations (0).
    Regular,
    /// Feasibility restoration phase (1).
    Restoration,
}

/// One IPOPT iteration, as reported by its intermediate callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// Regular or restoration phase.
    pub mode: AlgorithmMode,
    /// Iteration counter.
    pub iteration: usize,
    /// Objective (unscaled).
    pub objective: f64,
    /// Primal infeasibility (constraint violation).
    pub inf_pr: f64,
    /// Dual infeasibility.
    pub inf_du: f64,
    /// Barrier parameter.
    pub mu: f64,
    /// Infinity norm of the primal step.
    pub step_norm: f64,
    /// Hessian regularization.
    pub regularization: f64,
    /// Dual step size.
    pub alpha_du: f64,
    /// Primal step size.
    pub alpha_pr: f64,
    /// Line-search trials in this iteration.
    pub ls_trials: usize,
}

/// What the observer wants after an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverAction {
    /// Keep iterating.
    Continue,
    /// Stop; the run ends with [`NlpStatus::UserRequestedStop`].
    Stop,
}

/// Progress observer of an NLP run (the library prints nothing itself).
pub trait NlpObserver {
    /// Called once per IPOPT iteration.
    fn iteration(&mut self, info: &IterationInfo) -> ObserverAction;
}

/// Everything read from the NLP and checked before a solve.
#[cfg_attr(not(feature = "ipopt"), allow(dead_code))]
pub(crate) struct Prepared {
    pub n: usize,
    pub m: usize,
    pub x_l: Vec<f64>,
    pub x_u: Vec<f64>,
    pub g_l: Vec<f64>,
    pub g_u: Vec<f64>,
    pub x0: Vec<f64>,
    pub jac: Vec<(usize, usize)>,
    /// Empty in limited-memory mode.
    pub hess: Vec<(usize, usize)>,
}

/// Reads dimensions, bounds, starting point and structures from `nlp` and checks them
/// against each other and against `settings`.
pub(crate) fn prepare(nlp: &dyn Nlp, settings: &NlpSettings) -> Result<Prepared, DirectError> {
    settings.validate()?;
    let (n, m) = (nlp.n_vars(), nlp.n_cons());
    if n == 0 {
        return Err(DirectError::NoVariables);
    }
    for (what, value) in [("variable count", n), ("constraint count", m)] {
        if value > i32::MAX as usize {
            return Err(DirectError::TooLarge { what, value });
        }
    }
    let (mut x_l, mut x_u) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    nlp.var_bounds(&mut x_l, &mut x_u);
    check_bounds("variable", &x_l, &x_u)?;
    let (mut g_l, mut g_u) = (vec![f64::NEG_INFINITY; m], vec![f64::INFINITY; m]);
    nlp.con_bounds(&mut g_l, &mut g_u);
    check_bounds("constraint", &g_l, &g_u)?;
    let mut x0 = vec![0.0; n];
    nlp.initial_point(&mut x0);
    let jac = nlp.jacobian_structure();
    check_structure("Jacobian", &jac, m, n, false)?;
    if m > 0 && jac.is_empty() {
        return Err(DirectError::EmptyJacobian { m });
    }
    let hess = match settings.hessian {
        HessianMode::LimitedMemory => Vec::new(),
        HessianMode::Exact => nlp.hessian_structure().ok_or(DirectError::HessianNotProvided)?,
    };
    check_structure("Hessian", &hess, n, n, true)?;
    for (what, value) in [("Jacobian entries", jac.len()), ("Hessian entries", hess.len())] {
        if value > i32::MAX as usize {
            return Err(DirectError::TooLarge { what, value });
        }
    }
    if let Some(ws) = &settings.warm_start {
        for (what, len, expected) in [
            ("warm-start lambda", ws.lambda.len(), m),
            ("warm-start z_l", ws.z_l.len(), n),
            ("warm-start z_u", ws.z_u.len(), n),
        ] {
            if len != expected {
                return Err(DirectError::DimensionMismatch { what, expected, found: len });
            }
        }
    }
    Ok(Prepared { n, m, x_l, x_u, g_l, g_u, x0, jac, hess })
}

/// Checks `lo[i] <= hi[i]` and that neither is NaN.
fn check_bounds(what: &'static str, lo: &[f64], hi: &[f64]) -> Result<(), DirectError> {
    for (index, (&l, &h)) in lo.iter().zip(hi).enumerate() {
        if l.is_nan() || h.is_nan() || l > h || l == f64::INFINITY || h == f64::NEG_INFINITY {
            return Err(DirectError::InvalidBounds { what, index, lo: l, hi: h });
        }
    }
    Ok(())
}

/// Checks that triplets lie in a `rows x cols` matrix (and in its lower triangle).
fn check_structure(
    what: &'static str,
    entries: &[(usize, usize)],
    rows: usize,
    cols: usize,
    lower: bool,
) -> Result<(), DirectError> {
    for (entry, &(row, col)) in entries.iter().enumerate() {
        let reason = if row >= rows {
            Some("row out of range")
        } else if col >= cols {
            Some("column out of range")
        } else if lower && col > row {
            Some("is above the diagonal (give the lower triangle)")
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(DirectError::InvalidStructure { what, entry, row, col, reason });
        }
    }
    Ok(())
}

/// The largest violation `max(lo - v, v - hi, 0)` over all components.
#[cfg_attr(not(feature = "ipopt"), allow(dead_code))]
pub(crate) fn max_violation(v: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    v.iter()
        .zip(lo.iter().zip(hi))
        .map(|(&v, (&l, &h))| (l - v).max(v - h).max(0.0))
        .fold(0.0, f64::max)
}

/// Solves the NLP with IPOPT.
///
/// Returns `Err` when the run cannot start (invalid problem or settings, or the crate built
/// without the feature `ipopt`: [`DirectError::IpoptNotBuilt`]); otherwise the solution
/// with its [`NlpStatus`], also when IPOPT failed.
pub fn solve_nlp(nlp: &dyn Nlp, settings: &NlpSettings) -> Result<NlpSolution, DirectError> {
    solve_nlp_observed(nlp, settings, None)
}

/// [`solve_nlp`] with a progress observer called once per iteration.
pub fn solve_nlp_observed(
    nlp: &dyn Nlp,
    settings: &NlpSettings,
    observer: Option<&mut dyn NlpObserver>,
) -> Result<NlpSolution, DirectError> {
    let prepared = prepare(nlp, settings)?;
    #[cfg(feature = "ipopt")]
    {
        super::ipopt::solve(nlp, settings, &prepared, observer)
    }
    #[cfg(not(feature = "ipopt"))]
    {
        let _ = (prepared, observer);
        Err(DirectError::IpoptNotBuilt)
    }
}

/// Largest absolute errors of an NLP's derivatives against central differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivativeCheck {
    /// max_j |grad f_j - (f(x + h e_j) - f(x - h e_j)) / 2h|.
    pub gradient: f64,
    /// The same for every Jacobian entry of g (dense comparison, duplicates summed).
    pub jacobian: f64,
    /// The same for the lower triangle of the Hessian of the Lagrangian, differencing its
    /// gradient `obj_factor grad f + J^T lambda`; `None` if the NLP has no Hessian.
    pub hessian: Option<f64>,
}

/// Densifies triplet values into a row-major `rows x cols` matrix (duplicates summed).
fn densify(entries: &[(usize, usize)], values: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut dense = vec![0.0; rows * cols];
    for (&(i, j), &v) in entries.iter().zip(values) {
        dense[i * cols + j] += v;
    }
    dense
}

/// Gradient of the Lagrangian `obj_factor grad f + J^T lambda` at `x`.
fn lagrangian_gradient(nlp: &dyn Nlp, x: &[f64], obj_factor: f64, lambda: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad);
    grad.iter_mut().for_each(|g| *g *= obj_factor);
    let structure = nlp.jacobian_structure();
    let mut vals = vec![0.0; structure.len()];
    nlp.jacobian_values(x, &mut vals);
    for (&(i, j), &v) in structure.iter().zip(&vals) {
        grad[j] += lambda[i] * v;
    }
    grad
}

/// Compares the NLP's gradient, Jacobian and Hessian at `x` with central differences of
/// step `h` (a test and debugging aid; O(n) evaluations, dense storage).
#[must_use]
pub fn check_derivatives(
    nlp: &dyn Nlp,
    x: &[f64],
    obj_factor: f64,
    lambda: &[f64],
    h: f64,
) -> DerivativeCheck {
    let (n, m) = (nlp.n_vars(), nlp.n_cons());
    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad);
    let jac_s = nlp.jacobian_structure();
    let mut jac_v = vec![0.0; jac_s.len()];
    nlp.jacobian_values(x, &mut jac_v);
    let jac = densify(&jac_s, &jac_v, m, n);
    let hess = nlp.hessian_structure().map(|s| {
        let mut v = vec![0.0; s.len()];
        nlp.hessian_values(x, obj_factor, lambda, &mut v);
        densify(&s, &v, n, n)
    });
    let (mut e_grad, mut e_jac, mut e_hess) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    let mut xp = x.to_vec();
    for j in 0..n {
        let x_j = x[j];
        xp[j] = x_j + h;
        let (fp, lp) = (nlp.objective(&xp), hess.as_ref().map(|_| lagrangian_gradient(nlp, &xp, obj_factor, lambda)));
        nlp.constraints(&xp, &mut gp);
        xp[j] = x_j - h;
        let (fm, lm) = (nlp.objective(&xp), hess.as_ref().map(|_| lagrangian_gradient(nlp, &xp, obj_factor, lambda)));
        nlp.constraints(&xp, &mut gm);
        xp[j] = x_j;
        e_grad = e_grad.max((grad[j] - (fp - fm) / (2.0 * h)).abs());
        for i in 0..m {
            e_jac = e_jac.max((jac[i * n + j] - (gp[i] - gm[i]) / (2.0 * h)).abs());
        }
        if let (Some(hd), Some(lp), Some(lm)) = (&hess, lp, lm) {
            // Column j of the Hessian; compare the lower triangle (rows i >= j).
            for i in j..n {
                e_hess = e_hess.max((hd[i * n + j] - (lp[i] - lm[i]) / (2.0 * h)).abs());
            }
        }
    }
    DerivativeCheck { gradient: e_grad, jacobian: e_jac, hessian: hess.map(|_| e_hess) }
}
