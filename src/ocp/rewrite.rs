//! Rewrites of a model that keep it a model: a constraint's method switched, every row made
//! soft, a control regularization added. Used by the command line (`--method`,
//! `--softness`, `compare`), by SCOP and by the solver's automatic regularization.

use super::model::{ContinuationParameter, ControlRegularization, Constant, Ocp, StateConstraintMethod};
use super::validate::reserved_meaning;
use crate::expr::{hessian, Expr};

/// The name the regularization weight gets when no symbol of the problem has it (else a
/// number is appended: `eps_reg2`, `eps_reg3`, ...).
pub const REGULARIZATION_WEIGHT: &str = "eps_reg";

/// Relative diagonal shift that tells a positive semidefinite Hessian (definite after it)
/// from an indefinite one in [`Ocp::control_curvature`] (rounding level of the entries).
const SEMIDEFINITE_SHIFT: f64 = 1e-12;

/// The curvature of the Hamiltonian in the controls ([`Ocp::control_curvature`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlCurvature {
    /// `H_uu` is a constant positive-definite matrix: the control law is well posed.
    Strict,
    /// `H_uu` is a constant positive semidefinite, singular matrix (e.g. 0: `u` enters
    /// linearly): a regularization `eps |u|^2` makes it definite.
    Singular,
    /// `H_uu` is a constant matrix with a negative eigenvalue (a concave cost in `u`): no
    /// small regularization helps; the problem as stated has no minimum condition.
    Indefinite,
    /// `H_uu` depends on the states, costates, controls or parameters.
    Varying,
}

/// Prefix of the costate symbols in [`Ocp::is_strictly_convex_in_controls`] (never a
/// legal identifier of a problem file, so it collides with nothing).
const COSTATE_PREFIX: &str = "__lambda_";

impl Ocp {
    /// The problem with every state constraint's method replaced by `method` (see
    /// [`Ocp::map_state_constraint_methods`]).
    #[must_use]
    pub fn with_state_constraint_method(&self, method: &StateConstraintMethod) -> Ocp {
        self.map_state_constraint_methods(|_| method.clone())
    }

    /// The problem with each state constraint's method `m` replaced by `f(m)`, and the
    /// continuation stages in a constant that no expression uses any more dropped (e.g.
    /// van_der_pol's FDA `dt` stage when the constraint becomes a penalty).
    #[must_use]
    pub fn map_state_constraint_methods(&self, f: impl Fn(&StateConstraintMethod) -> StateConstraintMethod) -> Ocp {
        let mut o = self.clone();
        for s in &mut o.state_constraints {
            s.method = f(&s.method);
        }
        o.drop_unused_stages();
        o
    }

    /// The problem with every mixed constraint and every FDA / Taylor row at softness
    /// `rho` ([`StateConstraintMethod::with_softness`]); a constraint without a method
    /// gets the method the solver would choose ([`Ocp::resolved_method`]) with that
    /// softness. Stages in a constant no expression uses any more are dropped, as in
    /// [`Ocp::map_state_constraint_methods`].
    #[must_use]
    pub fn with_softness(&self, rho: f64) -> Ocp {
        let mut o = self.clone();
        for m in &mut o.mixed_constraints {
            m.softness = Expr::constant(rho);
        }
        for i in 0..o.state_constraints.len() {
            if let Ok(m) = self.resolved_method(i) {
                o.state_constraints[i].method = m;
            }
        }
        o.map_state_constraint_methods(|m| m.clone().with_softness(rho))
    }

    /// Whether `H = L + lambda^T f + nu^T k` is strictly convex in the controls for every
    /// value of the states, costates and parameters ([`Ocp::control_curvature`] is
    /// [`ControlCurvature::Strict`]).
    #[must_use]
    pub fn is_strictly_convex_in_controls(&self) -> bool {
        self.control_curvature() == ControlCurvature::Strict
    }

    /// The curvature of `H = L + lambda^T f + nu^T k` in the controls (costates `lambda` and
    /// integral multipliers `nu` as free symbols, `k` the integral constraints' integrands):
    /// its Hessian in `u` evaluated with the named constants at `c = 1` where it is a matrix
    /// of constants ([`ControlCurvature`]). A sufficient test: `u` entering linearly
    /// (bang-bang, minimum time), not at all or through `|u|` gives `Singular`; sin/cos of
    /// `u` or Dido's `sqrt(1 + u^2)` give `Varying`. No controls: `Strict`.
    #[must_use]
    pub fn control_curvature(&self) -> ControlCurvature {
        let u = self.control_symbols();
        if u.is_empty() {
            return ControlCurvature::Strict;
        }
        let mut h = self.running_cost.clone();
        for (i, f) in self.dynamics.iter().enumerate() {
            h = h + Expr::symbol(&format!("{COSTATE_PREFIX}{i}")) * f;
        }
        for (k, c) in self.integral_constraints.iter().enumerate() {
            h = h + Expr::symbol(&format!("{COSTATE_PREFIX}int_{k}")) * &c.integrand;
        }
        let n = u.len();
        let mut a = Vec::with_capacity(n * n);
        for row in hessian(&h, &u) {
            for e in row {
                match self.eval_value(&e, 1.0) {
                    Ok(v) if v.is_finite() => a.push(v),
                    _ => return ControlCurvature::Varying,
                }
            }
        }
        if cholesky_succeeds(&mut a.clone(), n) {
            return ControlCurvature::Strict;
        }
        // Positive semidefinite: definite after a shift at rounding level.
        let shift = SEMIDEFINITE_SHIFT * (1.0 + a.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
        for i in 0..n {
            a[i * n + i] += shift;
        }
        if cholesky_succeeds(&mut a, n) {
            ControlCurvature::Singular
        } else {
            ControlCurvature::Indefinite
        }
    }

    /// A name for a new constant that no symbol of the problem uses: `base`, else `base2`,
    /// `base3`, ...
    #[must_use]
    pub fn fresh_symbol_name(&self, base: &str) -> String {
        let taken = |n: &str| {
            reserved_meaning(n).is_some()
                || self.constants.iter().any(|k| k.name == n)
                || self.states.iter().any(|k| k.name == n)
                || self.controls.iter().any(|k| k.name == n)
                || self.parameters.iter().any(|k| k.name == n)
                || self.uses_symbol(n)
        };
        first_free_name(base, taken)
    }

    /// Whether the control `name` occurs in the problem, and only as the argument of sine
    /// and cosine (`sin(u)`, `cos(u)`): the Hamiltonian is then `2 pi` periodic in it.
    #[must_use]
    pub fn enters_periodically(&self, name: &str) -> bool {
        fn only_in_sin_cos(e: &Expr, u: &Expr) -> bool {
            if e == u {
                return false;
            }
            if let crate::expr::Node::Call1(crate::expr::Func1::Sin | crate::expr::Func1::Cos, a) = e.node() {
                if a == u {
                    return true;
                }
            }
            e.node().children().into_iter().all(|c| only_in_sin_cos(c, u))
        }
        let u = Expr::symbol(name);
        let mut periodic = true;
        self.for_each_expr(|_, e| periodic = periodic && only_in_sin_cos(e, &u));
        periodic && self.uses_symbol(name)
    }

    /// The problem with the control regularization of DESIGN 7.1 (the paper's eq 56): the
    /// term `eps * sum_i ((u_i - m_i) / r_i)^2` added to the running cost, `m_i = (lo + hi)/2`
    /// and `r_i = (hi - lo)/2` from `u_i`'s box (`m_i = 0`, `r_i = 1` where a side is
    /// unbounded), and `eps` a new constant of value `weight` under a fresh name
    /// ([`REGULARIZATION_WEIGHT`]). An unbounded control that enters only through its sine
    /// and cosine ([`Ocp::enters_periodically`], an angle) gets `2 (1 - cos u_i)` instead:
    /// the same curvature at 0, and `H` stays one sinusoid in `u_i` with a single minimizer
    /// per period, where `u_i^2` would make the regularized control jump where the optimal
    /// direction crosses `u_i = pi`. The term is recorded in
    /// [`crate::ocp::HomotopySpec::regularization`], so the solution's reported cost leaves it
    /// out.
    #[must_use]
    pub fn with_control_regularization(&self, weight: f64) -> Ocp {
        let mut o = self.clone();
        let name = self.fresh_symbol_name(REGULARIZATION_WEIGHT);
        let mut sum = Expr::zero();
        for u in &self.controls {
            let (m, r) = match (&u.lower, &u.upper) {
                (Some(lo), Some(hi)) => (0.5 * (lo + hi), 0.5 * (hi - lo)),
                _ => (Expr::zero(), Expr::one()),
            };
            let unbounded = u.lower.is_none() && u.upper.is_none();
            if unbounded && self.enters_periodically(&u.name) {
                // 2 (1 - cos u): the curvature of u^2 at 0, and H stays 2 pi periodic in u.
                let cos = Expr::call1(crate::expr::Func1::Cos, &Expr::symbol(&u.name));
                sum = sum + 2.0 * (1.0 - cos);
                continue;
            }
            sum = sum + ((Expr::symbol(&u.name) - m) / r).powi(2);
        }
        let term = Expr::symbol(&name) * sum;
        o.constants.push(Constant {
            name: name.clone(),
            value: weight,
        });
        o.homotopy.regularization = Some(ControlRegularization { weight: name, term });
        o
    }

    /// The problem with the paper's embedding of a free final time (sec. 5.2): the
    /// auxiliary terminal cost `phi_hat = (tf - tf_guess)^2` (eq 17: `phi` becomes
    /// `c phi + (1 - c) phi_hat`), which pins `tf` at its guess at `c = 0` where the zero
    /// guess makes every `dF/dT` vanish. `None` when `tf` is fixed or the problem already has
    /// an auxiliary terminal cost.
    #[must_use]
    pub fn with_final_time_anchor(&self) -> Option<Ocp> {
        let super::model::FinalTime::Free { guess, .. } = self.horizon.tf else {
            return None;
        };
        if self.homotopy.aux.terminal_cost.is_some() {
            return None;
        }
        let mut o = self.clone();
        o.homotopy.aux.terminal_cost = Some((super::model::final_time() - guess).powi(2));
        Some(o)
    }

    /// Removes the continuation stages in a named constant that no expression uses (a stage
    /// there would move nothing).
    pub fn drop_unused_stages(&mut self) {
        let keep: Vec<Vec<bool>> = self
            .homotopy
            .schedules
            .iter()
            .map(|sch| {
                sch.stages
                    .iter()
                    .map(|st| match &st.parameter {
                        ContinuationParameter::Homotopy => true,
                        ContinuationParameter::Constant(n) => self.uses_symbol(n),
                    })
                    .collect()
            })
            .collect();
        for (sch, k) in self.homotopy.schedules.iter_mut().zip(keep) {
            let mut it = k.into_iter();
            sch.stages.retain(|_| it.next().unwrap_or(true));
        }
    }
}

/// Whether the symmetric `n x n` matrix `a` (row-major, overwritten) has a Cholesky
/// factor with positive pivots (is positive definite).
fn cholesky_succeeds(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// `base`, else `base2`, `base3`, ...: the first that `taken` refuses.
pub(crate) fn first_free_name(base: &str, taken: impl Fn(&str) -> bool) -> String {
    let mut name = base.to_owned();
    let mut k = 2;
    while taken(&name) {
        name = format!("{base}{k}");
        k += 1;
    }
    name
}

#[cfg(test)]
mod tests {
    use super::ControlCurvature;
    use crate::expr::Expr;
    use crate::ocp::{Compare, ContinuationParameter, Ocp, Schedule, Stage, StagePath, StateConstraintMethod};

    fn fda_model() -> Ocp {
        let mut b = Ocp::builder("fda");
        let dt = b.constant("dt", 0.01);
        let x = b.state("x");
        let u = b.control("u");
        b.dynamics(&x, u.clone());
        b.running_cost(u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.5]);
        b.mixed_constraint("u_max", u.at_most(2.0));
        b.state_constraint("x_max", x.at_most(1.0), StateConstraintMethod::fda(dt));
        let stage = |p: ContinuationParameter, from: f64, to: f64| Stage {
            parameter: p,
            path: StagePath::Values(vec![from, to]),
        };
        b.schedule(Schedule {
            name: "s".into(),
            stages: vec![
                stage(ContinuationParameter::Homotopy, 0.0, 1.0),
                stage(ContinuationParameter::Constant("dt".into()), 0.1, 0.01),
            ],
        });
        b.build().unwrap()
    }

    #[test]
    fn switching_the_method_drops_the_dt_stage() {
        let o = fda_model();
        let p = o.with_state_constraint_method(&StateConstraintMethod::penalty(1e-3));
        assert_eq!(p.state_constraints[0].method, StateConstraintMethod::penalty(1e-3));
        assert_eq!(p.homotopy.schedules[0].stages.len(), 1);
        assert_eq!(p.homotopy.schedules[0].stages[0].parameter, ContinuationParameter::Homotopy);
        assert_eq!(o.map_state_constraint_methods(Clone::clone), o);
    }

    #[test]
    fn softness_reaches_every_row() {
        let o = fda_model().with_softness(0.25);
        assert_eq!(o.mixed_constraints[0].softness, 0.25.into());
        let StateConstraintMethod::Fda { softness, .. } = &o.state_constraints[0].method else {
            panic!("still FDA")
        };
        assert_eq!(*softness, 0.25.into());
        assert_eq!(o.homotopy.schedules[0].stages.len(), 2);
    }

    fn min_time(box_lo: Option<f64>) -> Ocp {
        let mut b = Ocp::builder("mt");
        b.constant("eps_reg", 2.0);
        let x = b.state("x");
        let u = b.control("u");
        let w = b.control("w");
        if let Some(lo) = box_lo {
            b.bounds(&u, lo, 3.0);
        }
        b.dynamics(&x, &u + &w.powi(2));
        b.running_cost(1.0);
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([1.0]);
        b.build().unwrap()
    }

    #[test]
    fn linear_controls_are_not_strictly_convex_and_squares_are() {
        assert_eq!(min_time(Some(-1.0)).control_curvature(), ControlCurvature::Varying);
        let mut linear = min_time(None);
        linear.dynamics[0] = Expr::symbol("u") + Expr::symbol("w");
        assert_eq!(linear.control_curvature(), ControlCurvature::Singular);
        linear.running_cost = -Expr::symbol("u").powi(2);
        assert_eq!(linear.control_curvature(), ControlCurvature::Indefinite);
        // u^2 in L, nothing else: Hessian 2.
        assert!(fda_model().is_strictly_convex_in_controls());
    }

    #[test]
    fn regularization_is_scaled_by_the_box_under_a_fresh_name() {
        let o = min_time(Some(-1.0)).with_control_regularization(0.1);
        let reg = o.homotopy.regularization.as_ref().unwrap();
        // `eps_reg` is taken by a constant of the problem.
        assert_eq!(reg.weight, "eps_reg2");
        assert_eq!(o.constant_value("eps_reg2"), Some(0.1));
        // u in [-1, 3]: m = 1, r = 2; w unbounded: m = 0, r = 1.
        let at = |u: f64, w: f64| {
            reg.term
                .eval(&|n| match n {
                    "u" => Some(u),
                    "w" => Some(w),
                    _ => o.constant_value(n),
                })
                .unwrap()
        };
        assert!((at(3.0, 0.0) - 0.1).abs() < 1e-15);
        assert!((at(1.0, 2.0) - 0.4).abs() < 1e-15);
        // With the term the running cost is strictly convex in u (the w^2 through f still
        // depends on the costate, so the whole H is not).
        assert!(!o.is_strictly_convex_in_controls());
        let mut l = o.clone();
        l.running_cost = &l.running_cost + &reg.term;
        l.dynamics[0] = Expr::symbol("u");
        assert!(l.is_strictly_convex_in_controls());
    }
}
