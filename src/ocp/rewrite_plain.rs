//! The solver's exact rewrites of a problem stated without `[homotopy]` (issue #15):
//! structures the indirect method cannot start from, replaced by equivalent ones it can.
//!
//! - an L1 control cost `abs(u)` split into `u = u_pos - u_neg` ([`Ocp::split_abs_controls`],
//!   `rewrite_nonsmooth.rs`);
//! - a fixed end value with no first-order sensitivity at the straight-line guess (Dido's
//!   `int sqrt(1 + u^2) dt = L` at `u = 0`) relaxed to `x(tf) - V = rho^2 lambda_x(tf)` with
//!   `rho` continued to 0 ([`Ocp::relax_degenerate_ends`], `rewrite_relax.rs`).
//!
//! Each rewrite adds its continuation as a stage in [`HomotopySpec::solver_stages`] and is
//! recorded as a [`PlainRewrite`], so the solution can be mapped back to the stated
//! variables and the summary can say what was done.
//!
//! [`HomotopySpec::solver_stages`]: super::HomotopySpec::solver_stages

use super::model::{Control, Ocp};
use crate::expr::Expr;

/// One rewrite the solver applied ([`Ocp::prepare_plain`]).
#[derive(Debug, Clone, PartialEq)]
pub enum PlainRewrite {
    /// `abs(u)` in the running cost became `w (u_pos + u_neg)` and `u` became `u_pos - u_neg`
    /// everywhere, with `u_pos in [0, max(hi, 0)]`, `u_neg in [0, max(-lo, 0)]`; the weight
    /// `w` (a new constant, declared 1) is continued from 0 to 1.
    AbsSplit {
        /// The stated control `u`.
        control: String,
        /// Its index among the stated controls at the time of the split (the rewritten
        /// problem has `u_pos` there and `u_neg` next).
        index: usize,
        /// The name of `u_pos`.
        positive: String,
        /// The name of `u_neg`.
        negative: String,
        /// The name of the weight constant `w`.
        weight: String,
    },
    /// A fixed final value `x(tf) = V` (of a state, or of the state that carries an
    /// integral constraint) became the boundary equation `x(tf) - V - rho s = 0` with a new
    /// free parameter `s` and the terminal cost `s^2 / 2`, whose conditions give
    /// `x(tf) - V = rho^2 lambda_x(tf)`; `rho` (a new constant, declared 0) is continued from
    /// `start` to 0.
    RelaxedEnd {
        /// What was relaxed.
        origin: RelaxedOrigin,
        /// The state that carries the condition (for an integral, a new state with
        /// `x' = k`, `x(t0) = 0`).
        state: String,
        /// The boundary equation's name.
        equation: String,
        /// The slack parameter `s`.
        slack: String,
        /// The constant `rho`.
        softness: String,
        /// The first value of `rho`.
        start: f64,
        /// The target `V` (constants and `c`).
        value: Expr,
        /// `x(tf) = V`, or an integral inequality's `<= V` / `>= V`.
        relation: super::model::Relation,
    },
}

/// What a [`PlainRewrite::RelaxedEnd`] relaxed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RelaxedOrigin {
    /// The integral constraint of this name (removed from the rewritten problem; index in
    /// the stated problem's integral constraints).
    Integral {
        /// Its name.
        name: String,
        /// Its index among the stated integral constraints.
        index: usize,
    },
    /// The fixed final value of this stated state.
    FinalValue,
}

impl std::fmt::Display for PlainRewrite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlainRewrite::AbsSplit {
                control,
                positive,
                negative,
                weight,
                ..
            } => write!(
                f,
                "abs({control}) split: {control} = {positive} - {negative}, abs({control}) -> \
                 {weight} ({positive} + {negative}), {weight} continued 0 -> 1"
            ),
            PlainRewrite::RelaxedEnd {
                origin,
                state,
                softness,
                start,
                value,
                relation,
                ..
            } => {
                match origin {
                    RelaxedOrigin::Integral { name, .. } => write!(f, "integral constraint `{name}`")?,
                    RelaxedOrigin::FinalValue => write!(f, "final value of `{state}`")?,
                }
                let excess = match relation {
                    super::model::Relation::AtLeast => format!("{value} - {state}(tf)"),
                    _ => format!("{state}(tf) - {value}"),
                };
                let op = if *relation == super::model::Relation::Equal { "=" } else { "<=" };
                write!(
                    f,
                    " relaxed: {excess} {op} {softness}^2 nu, {softness} continued {start} -> 0"
                )
            }
        }
    }
}

/// A problem rewritten by [`Ocp::prepare_plain`], with what was done.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedOcp {
    /// The rewritten problem (its stages in `homotopy.solver_stages`).
    pub ocp: Ocp,
    /// The rewrites, in the order applied.
    pub rewrites: Vec<PlainRewrite>,
}

impl Ocp {
    /// The solver's exact rewrites of a problem stated without `[homotopy]` (module doc):
    /// first the `abs` splits, then the relaxation of degenerate end values. `None` when
    /// none applies, or the problem declares homotopy parts, or it already carries the
    /// solver's regularization or stages.
    #[must_use]
    pub fn prepare_plain(&self) -> Option<PreparedOcp> {
        let h = &self.homotopy;
        if h.is_declared() || h.regularization.is_some() || !h.solver_stages.is_empty() {
            return None;
        }
        let (split, mut rewrites) = self.split_abs_controls();
        let (ocp, relaxed) = split.relax_degenerate_ends();
        rewrites.extend(relaxed);
        if rewrites.is_empty() {
            return None;
        }
        Some(PreparedOcp { ocp, rewrites })
    }

    /// The value of `e` (constants and `c`) at `c = 0` and at `c = 1`, `None` if it does not
    /// evaluate to finite numbers.
    pub(super) fn values_at_ends(&self, e: &Expr) -> Option<[f64; 2]> {
        let a = self.eval_value(e, 0.0).ok().filter(|v| v.is_finite())?;
        let b = self.eval_value(e, 1.0).ok().filter(|v| v.is_finite())?;
        Some([a, b])
    }

    /// The reference control of `u`'s box at `c = 1`: the mid-point when both sides are
    /// bounded, else 0 clipped into the box (the centre of the solver's regularization,
    /// [`Ocp::with_control_regularization`], at which the first solve starts).
    pub(super) fn reference_control(&self, u: &Control) -> f64 {
        let at = |e: &Option<Expr>| e.as_ref().and_then(|e| self.eval_value(e, 1.0).ok());
        match (at(&u.lower), at(&u.upper)) {
            (Some(lo), Some(hi)) => 0.5 * (lo + hi),
            (Some(lo), None) => lo.max(0.0),
            (None, Some(hi)) => hi.min(0.0),
            (None, None) => 0.0,
        }
    }
}
