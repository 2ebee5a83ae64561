//! What the solver's own continuation will build for a problem stated without
//! `[homotopy]` (DESIGN 7.1), without solving: the control regularization and its start
//! weight, the final-time anchor, and for each state constraint its order, method and the
//! path of its look-ahead `dt` ([`designed_continuation`]). [`super::regularize`] runs it.

use std::fmt;

use super::regularize::{needs_regularization, EPS_FLOOR, EPS_START};
use crate::expr::Expr;
use crate::ocp::{FinalTime, Ocp, StateConstraintMethod};

/// The coarse look-ahead step the `dt` continuation starts from, as a fraction of the
/// horizon `tf - t0` (DESIGN 7.1: "e.g. (tf - t0)/20").
pub const DT_START_FRACTION: f64 = 1.0 / 20.0;

/// The planned regularization term ([`crate::ocp::Ocp::with_control_regularization`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRegularization {
    /// The term added to the running cost, `eps * sum_i ((u_i - m_i)/r_i)^2`.
    pub term: Expr,
    /// The weight's constant.
    pub weight: String,
    /// The first weight ([`EPS_START`]); decades follow down to at most [`EPS_FLOOR`].
    pub start: f64,
}

/// The plan for one state constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintPlan {
    /// The constraint's name.
    pub name: String,
    /// Its order ([`Ocp::constraint_order`]; `None`: no control reaches it).
    pub order: Option<usize>,
    /// The method solved with ([`Ocp::resolved_method`]; the stated one when unresolvable).
    pub method: StateConstraintMethod,
    /// Whether the solver chose the method (the file gave none).
    pub chosen: bool,
    /// Whether the driver continues it (FDA or Taylor: left out of the first solve, then
    /// relaxed `g - s M <= 0` with `s: 1 -> 0`, then `dt` to its value); a penalty or SCOP
    /// constraint is solved as stated.
    pub continued: bool,
    /// The look-ahead step of the relaxation stage (physical time; `None` unless continued).
    pub dt_start: Option<f64>,
    /// The stated look-ahead step (`None` unless continued).
    pub dt: Option<f64>,
}

/// What the designed continuation builds ([`designed_continuation`]); the default builds
/// nothing.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContinuationPlan {
    /// The regularization, when `H` is not strictly convex in `u`.
    pub regularization: Option<PlannedRegularization>,
    /// Whether a free `tf` is pinned at its guess at `c = 0` by `(1 - c)(tf - tf_guess)^2`
    /// (with the regularization only).
    pub final_time_anchor: bool,
    /// Every state constraint, in order.
    pub constraints: Vec<ConstraintPlan>,
}

impl ContinuationPlan {
    /// Whether the solver runs this plan instead of a single solve: some regularization, a
    /// free final time to anchor, or some continued state constraint.
    #[must_use]
    pub fn is_active(&self) -> bool {
        self.regularization.is_some() || self.final_time_anchor || self.constraints.iter().any(|c| c.continued)
    }
}

/// The value of a look-ahead step expression at `c = 1` (`None` when it does not evaluate).
fn dt_value(ocp: &Ocp, method: &StateConstraintMethod) -> Option<f64> {
    match method {
        StateConstraintMethod::Fda { dt, .. }
        | StateConstraintMethod::Taylor { dt, .. }
        | StateConstraintMethod::Automatic { dt } => ocp.eval_value(dt, 1.0).ok().filter(|v| v.is_finite() && *v > 0.0),
        _ => None,
    }
}

/// The continuation the solver designs for `ocp` when the file declares no `[homotopy]`
/// (`None` when it declares one: its own schedules run). See [`super::regularize`].
#[must_use]
pub fn designed_continuation(ocp: &Ocp) -> Option<ContinuationPlan> {
    if ocp.homotopy.is_declared() {
        return None;
    }
    let regularization = needs_regularization(ocp).then(|| {
        let reg = ocp.with_control_regularization(EPS_START);
        let r = reg.homotopy.regularization.clone().unwrap_or_else(|| crate::ocp::ControlRegularization {
            weight: String::new(),
            term: Expr::zero(),
        });
        PlannedRegularization {
            term: r.term,
            weight: r.weight,
            start: EPS_START,
        }
    });
    let final_time_anchor = matches!(ocp.horizon.tf, FinalTime::Free { .. })
        && ocp.homotopy.aux.terminal_cost.is_none();
    let coarse = DT_START_FRACTION * ocp.horizon_length_guess();
    let constraints = ocp
        .state_constraints
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let order = ocp.constraint_order(&s.g);
            let method = ocp.resolved_method(i).unwrap_or_else(|_| s.method.clone());
            let dt = dt_value(ocp, &method);
            let continued = order.is_some() && dt.is_some();
            ConstraintPlan {
                name: s.name.clone(),
                order,
                chosen: matches!(s.method, StateConstraintMethod::Automatic { .. }),
                continued,
                dt_start: dt.filter(|_| continued).map(|d| d.max(coarse)),
                dt: dt.filter(|_| continued),
                method,
            }
        })
        .collect();
    Some(ContinuationPlan {
        regularization,
        final_time_anchor,
        constraints,
    })
}

impl fmt::Display for ContinuationPlan {
    /// One line per part: the regularization, the anchor, each state constraint.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "designed continuation (no [homotopy]):")?;
        if !self.is_active() {
            return writeln!(f, "  none: one solve from the straight-line guess");
        }
        if let Some(r) = &self.regularization {
            writeln!(
                f,
                "  regularization: + {} in L, {} = {} then down by decades until the cost settles (floor {:e})",
                r.term, r.weight, r.start, EPS_FLOOR
            )?;
        }
        if self.final_time_anchor {
            writeln!(f, "  final time: pinned at its guess at c = 0 by (1 - c)(tf - tf_guess)^2, then c: 0 -> 1")?;
        }
        for c in &self.constraints {
            let method = match &c.method {
                StateConstraintMethod::Fda { .. } => "FDA".to_owned(),
                StateConstraintMethod::Taylor { order, .. } => format!("Taylor order {order}"),
                m => m.keyword().to_owned(),
            };
            let order = c.order.map_or_else(|| "no control reaches it".to_owned(), |k| format!("order {k}"));
            let chosen = if c.chosen { " (chosen by the solver)" } else { "" };
            match (c.dt_start, c.dt) {
                (Some(d0), Some(d)) => writeln!(
                    f,
                    "  state constraint `{}`: {order}, {method}{chosen}; left out of the first solve, then \
                     g - s M <= 0 with M from max g of that solve, s: 1 -> 0 at dt = {d0}, then dt: {d0} -> {d} (log)",
                    c.name
                )?,
                _ => writeln!(f, "  state constraint `{}`: {order}, {method}{chosen}; as stated", c.name)?,
            }
        }
        if self.constraints.iter().any(|c| c.continued) {
            writeln!(
                f,
                "  recovery: a constraint stage or decade that stalls (step below {:e} of the stage) is run again \
                 with the continued rows soft, h - rho mu <= 0, then rho down by {}",
                super::regularize::STALL_MIN_STEP,
                1.0 / super::constraint_phase::SOFT_END_RATIO
            )?;
        }
        Ok(())
    }
}
