//! The state-constraint phase of the designed continuation ([`super::regularize`]): the
//! model without the continued constraints (the first solve), the measure of each
//! constraint along that solution, and the model with them relaxed, `g - s M <= 0`, and
//! their look-ahead steps scaled, `dt -> dt q`, where `s` (from 1 to 0) and `q` (from
//! `dt_start / dt` to 1) are fresh constants continued by the driver.

use super::plan::ContinuationPlan;
use super::OcpSolution;
use crate::expr::Expr;
use crate::ocp::{Constant, Ocp, StateConstraintMethod};

/// Base name of the relaxation weight `s` (a fresh name when taken).
pub const RELAXATION_WEIGHT: &str = "s_relax";
/// Base name of the look-ahead scale `q` (a fresh name when taken).
pub const DT_SCALE: &str = "dt_scale";
/// Relative margin of the relaxation over the measured `max g`: `M = (1 + RELAX_MARGIN)
/// max(g) + RELAX_FLOOR (max g - min g)`, so the relaxed row starts inactive at the first
/// solution even where the look-ahead row `g(x + f dt)` exceeds `g(x)`.
pub const RELAX_MARGIN: f64 = 0.1;
/// Floor of the relaxation as a fraction of the range of `g` along the first solution (a
/// constraint just inactive still starts with some room).
pub const RELAX_FLOOR: f64 = 0.01;

/// The names of the two continued constants in the relaxed model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct PhaseNames {
    /// The relaxation weight `s`.
    pub relaxation: String,
    /// The look-ahead scale `q`.
    pub dt_scale: String,
}

/// `ocp` without the state constraints that `plan` continues.
#[must_use]
pub(crate) fn without_continued(ocp: &Ocp, plan: &ContinuationPlan) -> Ocp {
    let mut o = ocp.clone();
    let mut keep = plan.constraints.iter().map(|c| !c.continued);
    o.state_constraints.retain(|_| keep.next().unwrap_or(true));
    o
}

/// `max g` and `min g` over the nodes of `sol` (`None` when `g` does not evaluate there).
#[must_use]
pub(crate) fn range_along(ocp: &Ocp, g: &Expr, sol: &OcpSolution) -> Option<(f64, f64)> {
    let mut hi = f64::NEG_INFINITY;
    let mut lo = f64::INFINITY;
    for (k, &t) in sol.t.iter().enumerate() {
        let lookup = |name: &str| -> Option<f64> {
            if let Some(i) = sol.state_names.iter().position(|n| n == name) {
                return sol.states.get(k).and_then(|x| x.get(i)).copied();
            }
            if let Some(i) = sol.param_names.iter().position(|n| n == name) {
                return sol.parameters.get(i).copied();
            }
            match name {
                "t" => Some(t),
                "tf" => Some(sol.final_time),
                "t0" => Some(sol.initial_time),
                "c" => Some(1.0),
                _ => ocp.constant_value(name),
            }
        };
        let v = g.eval(&lookup).ok().filter(|v| v.is_finite())?;
        hi = hi.max(v);
        lo = lo.min(v);
    }
    (hi >= lo).then_some((hi, lo))
}

/// The relaxation `M` of a constraint whose values along the first solution span
/// `[lo, hi]` (0 when unknown): see [`RELAX_MARGIN`].
#[must_use]
pub(crate) fn relaxation_for(range: Option<(f64, f64)>) -> f64 {
    match range {
        Some((hi, lo)) => (1.0 + RELAX_MARGIN) * hi.max(0.0) + RELAX_FLOOR * (hi - lo),
        None => 0.0,
    }
}

/// `ocp` with each continued constraint `k` (in `plan`'s order) relaxed to
/// `g_k - s M_k <= 0` (`margins[k]`, ignored for the others), its method resolved and its
/// `dt` multiplied by `q`; `s` and `q` are new constants of values `s0` and `q0`.
#[must_use]
pub(crate) fn relaxed(ocp: &Ocp, plan: &ContinuationPlan, margins: &[f64], s0: f64, q0: f64) -> (Ocp, PhaseNames) {
    let mut o = ocp.clone();
    let relaxation = ocp.fresh_symbol_name(RELAXATION_WEIGHT);
    o.constants.push(Constant {
        name: relaxation.clone(),
        value: s0,
    });
    let dt_scale = o.fresh_symbol_name(DT_SCALE);
    o.constants.push(Constant {
        name: dt_scale.clone(),
        value: q0,
    });
    let s = Expr::symbol(&relaxation);
    let q = Expr::symbol(&dt_scale);
    for (k, (sc, c)) in o.state_constraints.iter_mut().zip(&plan.constraints).enumerate() {
        if !c.continued {
            continue;
        }
        let m = margins.get(k).copied().unwrap_or(0.0);
        if m > 0.0 {
            sc.g = &sc.g - &s * m;
        }
        sc.method = match c.method.clone() {
            StateConstraintMethod::Fda { dt, kappa, softness } => StateConstraintMethod::Fda {
                dt: dt * &q,
                kappa,
                softness,
            },
            StateConstraintMethod::Taylor { dt, order, kappa, softness } => StateConstraintMethod::Taylor {
                dt: dt * &q,
                order,
                kappa,
                softness,
            },
            other => other,
        };
    }
    (o, PhaseNames { relaxation, dt_scale })
}
