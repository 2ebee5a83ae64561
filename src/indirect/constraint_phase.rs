//! The state-constraint phase of the designed continuation ([`super::regularize`]): the
//! model without the continued constraints (the first solve), the measure of each
//! constraint along that solution, and the model with them relaxed, `g - s M <= 0`, and
//! their look-ahead steps scaled, `dt -> dt q`, where `s` (from 1 to 0) and `q` (from
//! `dt_start / dt` to 1) are fresh constants continued by the driver. When a stage of the
//! phase fails, the driver makes the converted rows soft, `h - rho mu <= 0`
//! ([`StateConstraintMethod::with_softness`]), with `rho` a third fresh constant.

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
/// Base name of the softness `rho` of the recovery (a fresh name when taken).
pub const SOFTNESS: &str = "rho_soft";
/// Violation `rho max(mu)` of a soft row at the recovery's first `rho`, as a fraction of
/// the range of `g` along the first solution: where a hard FDA row meets active control
/// bounds its multiplier jumps and Newton stalls (docs/problem-format.md); the soft row's
/// multiplier `max(h, 0)/rho` is continuous. 1e-4: the two-link elbow limit solves at
/// `rho = 1e-4`, a violation of 5e-5 of its range (bench/README.md).
pub const SOFT_START_VIOLATION: f64 = 1e-4;
/// Ratio between the last and the first `rho` of the recovery (one log stage at the end of
/// the designed continuation); the two ends give the bias estimate. The cost is about
/// linear in `rho` there, and each smaller `rho` sharpens the rows' transitions (the
/// two-link elbow limit: a decade of `rho` takes 45 steps and 500 more mesh nodes;
/// bench/README.md).
pub const SOFT_END_RATIO: f64 = 0.25;

/// The names of the two continued constants in the relaxed model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct PhaseNames {
    /// The relaxation weight `s`.
    pub relaxation: String,
    /// The look-ahead scale `q`.
    pub dt_scale: String,
    /// The softness `rho` of the continued rows (`None`: hard rows).
    pub softness: Option<String>,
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

/// The first softness of the recovery, `rho0 = SOFT_START_VIOLATION min_k (hi_k - lo_k) /
/// (max_t mu_k(t) q^p_k)`, over the continued constraints `k` whose rows are active in
/// `sol` (`ranges[k]` along the first solution, `p_k` the order). `sol` was solved at the
/// look-ahead `q dt`; the row `g + dt g' + .. + dt^p g^(p) / p!` has `h_u ~ dt^p`, so its
/// multiplier `mu = H_u / h_u` grows by `q^p` on the way to `dt`, and `rho0` is sized for
/// the multiplier there. `time_scale` turns the solution's multipliers (physical time) into
/// the law's (`mu T` when the chain scaled time by `T`, else 1). `None` when no such row is
/// active.
#[must_use]
pub(crate) fn soft_start(plan: &ContinuationPlan, ranges: &[Option<(f64, f64)>], sol: &OcpSolution, q: f64, time_scale: f64) -> Option<f64> {
    let mut rho0 = f64::INFINITY;
    for (c, r) in plan.constraints.iter().zip(ranges) {
        let (Some((hi, lo)), true) = (*r, c.continued) else { continue };
        let label = format!("mu[{}]", c.name);
        let Some(j) = sol.multiplier_names.iter().position(|n| *n == label) else { continue };
        let mu = sol
            .multipliers
            .iter()
            .filter_map(|m| m.get(j).copied())
            .filter(|v| v.is_finite())
            .fold(0.0_f64, f64::max)
            * time_scale;
        let growth = q.max(1.0).powi(i32::try_from(c.order.unwrap_or(1)).unwrap_or(1));
        if mu > 0.0 && hi > lo {
            rho0 = rho0.min(SOFT_START_VIOLATION * (hi - lo) / (mu * growth));
        }
    }
    rho0.is_finite().then_some(rho0)
}

/// `ocp` with each continued constraint `k` (in `plan`'s order) relaxed to
/// `g_k - s M_k <= 0` (`margins[k]`, ignored for the others), its method resolved and its
/// `dt` multiplied by `q`; `s` and `q` are new constants of values `s0` and `q0`. With
/// `soft = Some(rho0)` each continued row also gets the softness `rho` (added to its own),
/// a third constant of value `rho0`.
#[must_use]
pub(crate) fn relaxed(ocp: &Ocp, plan: &ContinuationPlan, margins: &[f64], s0: f64, q0: f64, soft: Option<f64>) -> (Ocp, PhaseNames) {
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
    let softness = soft.map(|rho0| {
        let name = o.fresh_symbol_name(SOFTNESS);
        o.constants.push(Constant {
            name: name.clone(),
            value: rho0,
        });
        name
    });
    let s = Expr::symbol(&relaxation);
    let q = Expr::symbol(&dt_scale);
    let rho = softness.as_deref().map(Expr::symbol);
    for (k, (sc, c)) in o.state_constraints.iter_mut().zip(&plan.constraints).enumerate() {
        if !c.continued {
            continue;
        }
        let m = margins.get(k).copied().unwrap_or(0.0);
        if m > 0.0 {
            sc.g = &sc.g - &s * m;
        }
        let soften = |own: Expr| match &rho {
            Some(r) if own.is_const(0.0) => r.clone(),
            Some(r) => own + r.clone(),
            None => own,
        };
        sc.method = match c.method.clone() {
            StateConstraintMethod::Fda { dt, kappa, softness } => StateConstraintMethod::Fda {
                dt: dt * &q,
                kappa,
                softness: soften(softness),
            },
            StateConstraintMethod::Taylor { dt, order, kappa, softness } => StateConstraintMethod::Taylor {
                dt: dt * &q,
                order,
                kappa,
                softness: soften(softness),
            },
            other => other,
        };
    }
    (
        o,
        PhaseNames {
            relaxation,
            dt_scale,
            softness,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::indirect::{designed_continuation, solve_ocp, ScheduleChoice, SolveSettings};
    use crate::test_models::van_der_pol;

    /// Van der Pol with `x1 >= -0.4`, method left to the solver (FDA, order 1).
    fn vdp() -> (Ocp, ContinuationPlan) {
        let ocp = van_der_pol(Some(StateConstraintMethod::automatic(1e-3)));
        let plan = designed_continuation(&ocp).expect("a plain problem gets a plan");
        assert!(plan.constraints[0].continued);
        (ocp, plan)
    }

    fn softness_of(ocp: &Ocp) -> Expr {
        match &ocp.state_constraints[0].method {
            StateConstraintMethod::Fda { softness, .. } => softness.clone(),
            other => panic!("not FDA: {other:?}"),
        }
    }

    #[test]
    fn relaxed_rows_get_the_recovery_softness_only_when_asked() {
        let (ocp, plan) = vdp();
        let (hard, names) = relaxed(&ocp, &plan, &[0.1], 1.0, 10.0, None);
        assert_eq!(names.softness, None);
        assert!(softness_of(&hard).is_const(0.0));
        let (soft, names) = relaxed(&ocp, &plan, &[0.1], 0.5, 10.0, Some(2e-3));
        let rho = names.softness.expect("a softness constant");
        assert_eq!(rho, SOFTNESS);
        assert_eq!(soft.constant_value(&rho), Some(2e-3));
        assert_eq!(soft.constant_value(&names.relaxation), Some(0.5));
        assert_eq!(soft.constant_value(&names.dt_scale), Some(10.0));
        assert_eq!(softness_of(&soft), Expr::symbol(&rho));
    }

    /// `rho0 = 1e-4 (hi - lo) / (max mu q)` for the FDA row (order 1) of the solved problem.
    #[test]
    fn soft_start_sizes_rho_from_the_multiplier_at_the_stated_dt() {
        let (ocp, plan) = vdp();
        let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
        let sol = run.solution.expect("a solution");
        let j = sol.multiplier_names.iter().position(|n| n == "mu[x1 >= -0.4]").expect("the row's multiplier");
        let mu = sol.multipliers.iter().map(|m| m[j]).fold(0.0_f64, f64::max);
        assert!(mu > 0.0, "the constraint is active");
        let (hi, lo) = (0.3, -0.5);
        let rho0 = soft_start(&plan, &[Some((hi, lo))], &sol, 4.0, 1.0).unwrap();
        let want = SOFT_START_VIOLATION * (hi - lo) / (mu * 4.0);
        assert!((rho0 - want).abs() <= 1e-12 * want, "{rho0} vs {want}");
        // Below q = 1 the multiplier does not grow; no range, no start.
        let at_dt = soft_start(&plan, &[Some((hi, lo))], &sol, 0.5, 1.0).unwrap();
        assert!((at_dt - 4.0 * want).abs() <= 1e-12 * want);
        assert_eq!(soft_start(&plan, &[None], &sol, 4.0, 1.0), None);
    }
}
