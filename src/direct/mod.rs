//! The direct method: transcription of an optimal control problem into a nonlinear
//! program (NLP) and its solution by IPOPT (DESIGN.md 3.4), used to verify the indirect
//! solutions and to estimate costates from the NLP multipliers.
//!
//! Layers inside this module:
//! - [`nlp`]: the solver-independent NLP interface ([`Nlp`], [`NlpSettings`],
//!   [`NlpSolution`], [`NlpStatus`]) and the entry point [`solve_nlp`];
//! - [`transcription`]: Hermite–Simpson and trapezoidal collocation of an [`crate::ocp::Ocp`]
//!   with exact sparse derivatives from compiled `expr` blocks, costate estimates;
//! - `ipopt` (private, only with the cargo feature `ipopt`): a small hand-written FFI to
//!   IPOPT's C interface `IpStdCInterface.h` (Debian package `coinor-libipopt-dev`, 3.11).
//!
//! Without the feature the crate builds and links without IPOPT, and [`solve_nlp`] returns
//! [`DirectError::IpoptNotBuilt`].

mod blocks;
pub mod nlp;
pub mod start;
pub mod transcription;

#[cfg(feature = "ipopt")]
mod ipopt;

pub use nlp::{
    check_derivatives, solve_nlp, solve_nlp_observed, DerivativeCheck, AlgorithmMode, HessianMode, IterationInfo, MuStrategy, Nlp, NlpObserver,
    NlpSettings, NlpSolution, NlpStats, NlpStatus, ObserverAction, WarmStart,
};
pub use transcription::{solve_direct, DirectSettings, DirectSolution, Scheme, Transcription};

/// Errors of the direct method that prevent a run from starting (setup errors). A run that
/// started and ended badly is reported through [`NlpStatus`] instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DirectError {
    /// The crate was built without the cargo feature `ipopt`.
    #[error(
        "the NLP solver IPOPT is not built into this binary: rebuild with --features ipopt \
         (needs the system library, e.g. Debian's coinor-libipopt-dev)"
    )]
    IpoptNotBuilt,
    /// The NLP has no variables (IPOPT needs n >= 1).
    #[error("the NLP has no variables")]
    NoVariables,
    /// A slice returned by the NLP has the wrong length.
    #[error("NLP {what}: expected length {expected}, found {found}")]
    DimensionMismatch {
        /// Which array (e.g. "initial point", "warm-start lambda").
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A lower bound exceeds its upper bound, or a bound is NaN.
    #[error("NLP {what} {index}: invalid bounds [{lo}, {hi}]")]
    InvalidBounds {
        /// "variable" or "constraint".
        what: &'static str,
        /// Index of the variable or constraint.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A sparsity entry lies outside the matrix, or a Hessian entry above the diagonal.
    #[error("NLP {what} structure entry {entry}: ({row}, {col}) {reason}")]
    InvalidStructure {
        /// "Jacobian" or "Hessian".
        what: &'static str,
        /// Position of the entry in the triplet list.
        entry: usize,
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// There are constraints but the Jacobian structure is empty (IPOPT refuses this).
    #[error("the NLP has {m} constraints but an empty Jacobian structure")]
    EmptyJacobian {
        /// Number of constraints.
        m: usize,
    },
    /// Exact Hessian requested but the NLP does not provide one.
    #[error(
        "exact Hessian requested but the NLP provides no Hessian structure; \
         use HessianMode::LimitedMemory"
    )]
    HessianNotProvided,
    /// A setting is out of its valid range.
    #[error("invalid NLP setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// The valid range.
        reason: &'static str,
    },
    /// IPOPT rejected an option (it names it).
    #[error("IPOPT rejected the option {name} = {value}")]
    OptionRejected {
        /// Option keyword.
        name: String,
        /// Value, printed.
        value: String,
    },
    /// IPOPT could not create the problem (CreateIpoptProblem returned NULL).
    #[error("IPOPT could not create the problem (n = {n}, m = {m})")]
    CreateFailed {
        /// Number of variables.
        n: usize,
        /// Number of constraints.
        m: usize,
    },
    /// The OCP cannot be transcribed (a value that does not evaluate, a bad mesh, an
    /// expression using an unknown symbol); the message names the place.
    #[error("direct transcription: {what}")]
    Transcription {
        /// What went wrong, and where.
        what: String,
    },
    /// A dimension does not fit IPOPT's `Index` (C int).
    #[error("NLP {what} = {value} exceeds IPOPT's index range (C int)")]
    TooLarge {
        /// Which count.
        what: &'static str,
        /// Its value.
        value: usize,
    },
}
