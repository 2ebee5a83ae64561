//! The first-order certificate of a solved problem, checked after the solve on the
//! collocation nodes (where the BVP holds to its tolerance):
//! - every value finite (states, costates, controls, multipliers, `H`, cost, `tf`,
//!   parameters);
//! - the minimum condition against a grid over the control set at every node
//!   ([`crate::indirect::law::ControlLaw::minimum_gap`]): a feasible control with lower `H`
//!   shows a stationary point of the BVP that is no minimum of `H` (a wrong local
//!   minimizer of the pointwise law);
//! - the signs of the constraint multipliers (`mu >= 0`);
//! - `H` constant in time where the problem is autonomous (no explicit `t` in `H`, the
//!   bounds and the mixed rows), as Pontryagin's principle gives along an optimum;
//! - there, at an active bound of a free `tf`, the sign of `dJ/dtf = phi_tf + H`.
//!
//! The sign at a parameter's bound and the BVP residuals are carried by the conditions
//! themselves (`conditions::param_stationarity`, the residual test of the BVP core).

use super::solution::BoundaryMultiplier;
use super::{Indirect, OcpSolution};
use crate::ocp::BoundaryKind;
use crate::bvp::BvpSolution;

/// A node fails the minimum condition when a feasible grid control lowers `H` by more than
/// this, relative to `1 + |H|` (rounding of `H` at a minimizer is about `1e-15` of its
/// terms; the law's own minimizer is converged to `1e-12`).
pub const MINIMUM_GAP_TOL: f64 = 1e-8;
/// A multiplier below `-MULTIPLIER_TOL (1 + max |mu|)` has the wrong sign (the law accepts
/// `mu >= -1e-11` times a per-row scale, which is larger for a row of small gradient; a
/// wrong sign of a real active set is of the order of the multipliers).
pub const MULTIPLIER_TOL: f64 = 1e-6;
/// An autonomous problem's `H` may vary by `HAMILTONIAN_TOL_PER_TOL` times the BVP's
/// `tol` (relative, `max |H - mean H| / (1 + |mean H|)` over the nodes): `H` is an
/// invariant of the exact extremal, and the collocation's varies by less than `0.3 tol` on
/// the zoo and the paper's examples (bench/README.md).
pub const HAMILTONIAN_TOL_PER_TOL: f64 = 100.0;

/// What the certificate found.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// `max` over the nodes of `(H(u*) - min_grid H) / (1 + |H(u*)|)` (0: no grid point
    /// lower).
    pub minimum_gap: f64,
    /// Where [`Certificate::minimum_gap`] is largest: physical `t` and the grid control.
    pub minimum_gap_at: Option<(f64, Vec<f64>)>,
    /// The most negative multiplier relative to `1 + max |mu|` (0 when none is negative).
    pub min_multiplier: f64,
    /// Its name and physical `t`.
    pub min_multiplier_at: Option<(String, f64)>,
    /// `max |H - mean H| / (1 + |mean H| + max sum |lambda_i x_i'|)` over the nodes, for an
    /// autonomous problem, with `H` the law's minimized value (BVP time; with soft rows
    /// their penalty included).
    pub hamiltonian_variation: Option<f64>,
    /// The first check that failed (`None`: the certificate holds).
    pub failure: Option<CertificateFailure>,
}

/// The first failed check of a [`Certificate`].
#[derive(Debug, Clone, PartialEq)]
pub enum CertificateFailure {
    /// A value of the solution is not finite: what, and the physical `t` (if any).
    NonFinite {
        /// The quantity (`state x1`, `cost`, ...).
        what: String,
        /// Physical time, for a trajectory value.
        t: Option<f64>,
    },
    /// At `t` a feasible control `u` lowers `H` by `gap` (relative): the solution is a
    /// stationary point of the BVP but not a minimum of `H`.
    NotMinimum {
        /// Physical time.
        t: f64,
        /// `(H(u*) - H(u)) / (1 + |H(u*)|)`.
        gap: f64,
        /// The lower control.
        u: Vec<f64>,
    },
    /// A multiplier has the wrong sign.
    NegativeMultiplier {
        /// The multiplier's name (`mu[...]`).
        name: String,
        /// Physical time.
        t: f64,
        /// Its value.
        value: f64,
    },
    /// A free `tf` ends on a bound that the cost points away from: `dJ/dtf = phi_tf + H`
    /// is positive at the upper bound (a shorter horizon is cheaper) or negative at the
    /// lower one.
    FinalTimeBound {
        /// The bound `tf` sits on.
        bound: f64,
        /// `dJ/dtf` there.
        derivative: f64,
    },
    /// An autonomous problem's `H` is not constant.
    HamiltonianNotConstant {
        /// `max |H - mean H| / (1 + |mean H|)`.
        variation: f64,
        /// The bound it exceeds (`HAMILTONIAN_TOL_PER_TOL tol`).
        bound: f64,
    },
}

impl CertificateFailure {
    /// The status name of a result that fails this check (`summary.json`, the CLI).
    #[must_use]
    pub fn status_name(&self) -> &'static str {
        match self {
            CertificateFailure::NonFinite { .. } => "not_finite",
            CertificateFailure::NotMinimum { .. } => "stationary_not_minimum",
            CertificateFailure::NegativeMultiplier { .. } => "negative_multiplier",
            CertificateFailure::FinalTimeBound { .. } => "final_time_bound_not_optimal",
            CertificateFailure::HamiltonianNotConstant { .. } => "hamiltonian_not_constant",
        }
    }
}

impl std::fmt::Display for CertificateFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CertificateFailure::NonFinite { what, t: Some(t) } => write!(f, "{what} is not finite at t = {t}"),
            CertificateFailure::NonFinite { what, t: None } => write!(f, "{what} is not finite"),
            CertificateFailure::NotMinimum { t, gap, u } => write!(
                f,
                "at t = {t} the control u = {u:?} lowers H by {gap:.3e} (relative): the solution satisfies the \
                 necessary conditions with a control that is not the minimizer of H (another extremal; try another \
                 guess or continuation)"
            ),
            CertificateFailure::NegativeMultiplier { name, t, value } => {
                write!(f, "the multiplier {name} is {value:e} < 0 at t = {t}")
            }
            CertificateFailure::FinalTimeBound { bound, derivative } => write!(
                f,
                "tf ends on its bound {bound}, where dJ/dtf = phi_tf + H = {derivative:.6e} points into the \
                 interval: a stationary point of the bound's substitution (paper eq 29), not the optimum; try a \
                 tf guess away from the bound"
            ),
            CertificateFailure::HamiltonianNotConstant { variation, bound } => write!(
                f,
                "H varies by {variation:.3e} (relative) along the solution of an autonomous problem (more than \
                 {bound:e}): the solution is no extremal to the tolerance"
            ),
        }
    }
}

impl std::fmt::Display for Certificate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "minimum condition gap {:.1e}, min multiplier {:.1e}", self.minimum_gap, self.min_multiplier)?;
        if let Some(v) = self.hamiltonian_variation {
            write!(f, ", H variation {v:.1e}")?;
        }
        Ok(())
    }
}

/// The first non-finite value of `sol` (the trajectories at their physical `t`).
fn non_finite(sol: &OcpSolution) -> Option<CertificateFailure> {
    let bad = |what: String, t: Option<f64>| Some(CertificateFailure::NonFinite { what, t });
    if !sol.cost.is_finite() {
        return bad("the cost".into(), None);
    }
    if !sol.final_time.is_finite() || !sol.initial_time.is_finite() {
        return bad("the time horizon".into(), None);
    }
    if let Some(i) = sol.parameters.iter().position(|v| !v.is_finite()) {
        return bad(format!("parameter {}", sol.param_names.get(i).map_or("?", String::as_str)), None);
    }
    for (k, &t) in sol.t.iter().enumerate() {
        let rows = [
            ("state", &sol.state_names, sol.states.get(k)),
            ("costate of", &sol.state_names, sol.costates.get(k)),
            ("control", &sol.control_names, sol.controls.get(k)),
            ("multiplier", &sol.multiplier_names, sol.multipliers.get(k)),
        ];
        for (kind, names, values) in rows {
            if let Some(i) = values.and_then(|v| v.iter().position(|x| !x.is_finite())) {
                return bad(format!("{kind} {}", names.get(i).map_or("?", String::as_str)), Some(t));
            }
        }
        if sol.hamiltonian.get(k).is_some_and(|h| !h.is_finite()) {
            return bad("H".into(), Some(t));
        }
    }
    None
}

/// `max_k sum_i |lambda_i x_i'|` over the nodes of `bvp` (BVP time, `n` states then their
/// costates): the size of the terms whose sum is `H`, so that `H = 0` (a free `tf` with
/// no terminal time cost) is measured against them, not against 1.
fn costate_scale(bvp: &BvpSolution, n: usize) -> f64 {
    (0..bvp.n_nodes())
        .map(|k| {
            let (y, yp) = (bvp.y_at(k), &bvp.yp[k * bvp.n..(k + 1) * bvp.n]);
            (0..n.min(bvp.n / 2)).map(|i| (y[n + i] * yp[i]).abs()).sum::<f64>()
        })
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
}

/// `tf` within this of a bound (relative to `1 + |bound|`) sits on it.
const ON_BOUND_REL: f64 = 1e-8;
/// `dJ/dtf` counts as pointing into the interval beyond `FINAL_TIME_SIGN_TOL (1 + |phi_tf|
/// + |H|)` (the BVP's tolerance on both terms).
const FINAL_TIME_SIGN_TOL: f64 = 1e-6;

/// The sign condition at an active bound of a free `tf` (an autonomous problem whose final
/// values do not depend on `tf`): `dJ/dtf = phi_tf + H` (physical `H`, the constant
/// `h_mean` of the extremal) must be `<= 0` at the upper bound and `>= 0` at the lower one.
/// Eq 29's substitution `T(s)` makes either bound a solution of `dJ/ds = T'(s) dJ/dT = 0`.
fn final_time_bound(ind: &Indirect, sol: &OcpSolution, h_mean: f64) -> Option<CertificateFailure> {
    use super::normal::{Horizon, ParamBound};
    let orig = &ind.chain.original;
    if !matches!(orig.horizon, Horizon::FreeFinal { .. }) {
        return None;
    }
    let (lo, hi) = match orig.final_time_bound {
        ParamBound::Interval { lo, hi } => (Some(lo), Some(hi)),
        ParamBound::Lower(lo) => (Some(lo), None),
        ParamBound::Upper(hi) => (None, Some(hi)),
        ParamBound::None => return None,
    };
    let tf = sol.final_time;
    let on = |b: Option<f64>| b.filter(|b| (tf - b).abs() <= ON_BOUND_REL * (1.0 + b.abs()));
    let (at_lo, at_hi) = (on(lo), on(hi));
    if at_lo.is_none() && at_hi.is_none() {
        return None;
    }
    let time = &orig.time;
    let depends = orig.boundary_equations.iter().any(|b| b.psi.depends_on(time))
        || orig.states.iter().any(|s| s.terminal.value().is_some_and(|v| v.depends_on(time)));
    if depends {
        return None;
    }
    let last = sol.states.last()?;
    let lookup = |name: &str| -> Option<f64> {
        if name == crate::indirect::normal::sym_name(time) {
            return Some(tf);
        }
        if let Some(i) = orig.states.iter().position(|s| crate::indirect::normal::sym_name(&s.symbol) == name) {
            return last.get(i).copied();
        }
        if let Some(i) = orig.params.iter().position(|p| crate::indirect::normal::sym_name(&p.symbol) == name) {
            return sol.parameters.get(i).copied();
        }
        if name == crate::indirect::normal::sym_name(&orig.homotopy) {
            return Some(sol.c);
        }
        orig.constants.iter().find(|(k, _)| crate::indirect::normal::sym_name(k) == name).map(|(_, v)| *v)
    };
    let phi_tf = orig.terminal_cost.diff(time).eval(&lookup).ok().filter(|v| v.is_finite())?;
    let derivative = phi_tf + h_mean;
    let tol = FINAL_TIME_SIGN_TOL * (1.0 + phi_tf.abs() + h_mean.abs());
    match (at_lo, at_hi) {
        (_, Some(b)) if derivative > tol => Some(CertificateFailure::FinalTimeBound { bound: b, derivative }),
        (Some(b), _) if derivative < -tol => Some(CertificateFailure::FinalTimeBound { bound: b, derivative }),
        _ => None,
    }
}

/// Whether the solved conditions are autonomous: no explicit time in `H`, the bounds or the
/// mixed rows.
fn is_autonomous(ind: &Indirect) -> bool {
    let cond = &ind.bvp.conditions;
    let t = &cond.layout.t;
    !cond.hamiltonian.depends_on(t)
        && !cond.h.iter().any(|h| h.depends_on(t))
        && !cond
            .boxes
            .iter()
            .any(|(lo, hi)| lo.as_ref().is_some_and(|e| e.depends_on(t)) || hi.as_ref().is_some_and(|e| e.depends_on(t)))
}

impl Indirect {
    /// The certificate of `sol`, the solution of `bvp` (see the module documentation).
    #[must_use]
    pub fn certificate(&self, bvp: &BvpSolution, sol: &OcpSolution) -> Certificate {
        let mut cert = Certificate {
            minimum_gap: 0.0,
            minimum_gap_at: None,
            min_multiplier: 0.0,
            min_multiplier_at: None,
            hamiltonian_variation: None,
            failure: non_finite(sol),
        };
        if cert.failure.is_some() {
            return cert;
        }
        // The minimum condition at every node.
        let view = self.bvp.solve_view();
        // The minimized function at each node (H with the soft rows' penalty), for the test
        // of H constant.
        let mut minimized: Vec<Option<f64>> = Vec::with_capacity(bvp.n_nodes());
        for k in 0..bvp.n_nodes().min(sol.t.len()) {
            let gap = view.minimum_gap(bvp.mesh[k], bvp.y_at(k), &bvp.p);
            minimized.push(gap.as_ref().ok().and_then(|g| g.map(|g| g.at_minimizer)));
            let Ok(Some(g)) = gap else { continue };
            let gap = (g.at_minimizer - g.sampled) / (1.0 + g.at_minimizer.abs());
            if gap > cert.minimum_gap {
                cert.minimum_gap = gap;
                cert.minimum_gap_at = Some((sol.t[k], g.u[..sol.control_names.len().min(g.u.len())].to_vec()));
            }
        }
        // Multiplier signs.
        let scale = 1.0
            + sol
                .multipliers
                .iter()
                .flatten()
                .fold(0.0_f64, |m, v| m.max(v.abs()));
        for (k, mus) in sol.multipliers.iter().enumerate() {
            for (j, &mu) in mus.iter().enumerate() {
                if mu / scale < cert.min_multiplier {
                    cert.min_multiplier = mu / scale;
                    cert.min_multiplier_at = Some((sol.multiplier_names.get(j).cloned().unwrap_or_default(), sol.t[k]));
                }
            }
        }
        // The multipliers of boundary inequalities (their own scale).
        let ineq: Vec<&BoundaryMultiplier> =
            sol.boundary_multipliers.iter().filter(|m| m.kind == BoundaryKind::Inequality).collect();
        let nu_scale = 1.0 + ineq.iter().fold(0.0_f64, |m, b| m.max(b.value.abs()));
        let mut min_value = cert.min_multiplier * scale;
        for b in ineq {
            if b.value / nu_scale < cert.min_multiplier {
                min_value = b.value;
                cert.min_multiplier = b.value / nu_scale;
                cert.min_multiplier_at = Some((format!("nu[{}]", b.name), sol.final_time));
            }
        }
        // H constant for an autonomous problem. With soft rows the invariant is
        // `H + sum max(h, 0)^2 / (2 rho)` (the penalized problem's Hamiltonian), the law's
        // minimized value; nodes where the law gave none are left out; without controls, `H`.
        let mut values: Vec<f64> = minimized.iter().flatten().copied().collect();
        let from_law = !values.is_empty();
        if !from_law {
            values.clone_from(&sol.hamiltonian);
        }
        let mut bound_failure = None;
        if is_autonomous(self) && !values.is_empty() {
            let mean = values.iter().sum::<f64>() / values.len() as f64;
            let dev = values.iter().fold(0.0_f64, |m, h| m.max((h - mean).abs()));
            let scale = 1.0 + mean.abs() + costate_scale(bvp, self.bvp.conditions.layout.x.len());
            cert.hamiltonian_variation = Some(dev / scale);
            // The law's values are in BVP time (`T H` under time scaling).
            let h_mean = if from_law { mean / sol.time_scale(bvp) } else { mean };
            bound_failure = final_time_bound(self, sol, h_mean);
        }
        cert.failure = if let (true, Some((t, u))) = (cert.minimum_gap > MINIMUM_GAP_TOL, &cert.minimum_gap_at) {
            Some(CertificateFailure::NotMinimum {
                t: *t,
                gap: cert.minimum_gap,
                u: u.clone(),
            })
        } else if let (true, Some((name, t))) = (cert.min_multiplier < -MULTIPLIER_TOL, &cert.min_multiplier_at) {
            Some(CertificateFailure::NegativeMultiplier {
                name: name.clone(),
                t: *t,
                value: min_value,
            })
        } else if bound_failure.is_some() {
            bound_failure
        } else {
            match cert.hamiltonian_variation {
                Some(v) if v > HAMILTONIAN_TOL_PER_TOL * self.settings.bvp.tol => Some(CertificateFailure::HamiltonianNotConstant {
                    variation: v,
                    bound: HAMILTONIAN_TOL_PER_TOL * self.settings.bvp.tol,
                }),
                _ => None,
            }
        };
        cert
    }
}
