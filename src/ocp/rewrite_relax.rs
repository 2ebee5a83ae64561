//! The relaxation of a fixed final value that has no first-order sensitivity at the
//! solver's starting point (Dido's `int sqrt(1 + u^2) dt = L` at `u = 0`, where
//! `d/du sqrt(1 + u^2) = 0`): the condition `x(tf) = V` then has a zero row in the Newton
//! matrix and its multiplier `lambda_x(tf)` a zero column, so the first solve is singular.
//!
//! The rewrite: `x(tf)` becomes free, a new free parameter `s` (the slack) and the boundary
//! equation `x(tf) - V - rho s = 0` are added, and `s^2 / 2` is added to the terminal cost,
//! with `rho` a new constant declared 0. Its conditions (transversality in `x`, the
//! parameter adjoint of `s`) give `lambda_x(tf) = nu` and `s = rho nu`, so
//! `x(tf) - V - rho^2 lambda_x(tf) = 0`: the KKT condition of the quadratic penalty
//! `(x(tf) - V)^2 / (2 rho^2)` (the elastic or soft form of an equality, e.g. Nocedal &
//! Wright, Numerical Optimization, 2nd ed. 2006, sec. 17.1), written so that it stays
//! regular at `rho = 0`, where it is the stated condition exactly (`s = 0`). For `rho > 0`
//! the row has the entry `-rho^2` in the multiplier's column, so the Newton matrix is regular
//! whatever the sensitivity. A stage continues `rho` from [`relaxation_start`] to 0.
//!
//! Which end values: a fixed `x_i(tf)` with `x_i(t0)` fixed whose right-hand side `f_i` has
//! zero derivatives in the controls, the parameters and the other states at the reference
//! point (states on the straight line between their fixed end values, controls at the centre
//! of their box, parameters at their guesses, at [`REFERENCE_SAMPLES`] times), and no
//! dependence on a free `tf` (`f_i = 0` there): then `delta x_i(tf) = 0` to first order for
//! every perturbation. An integral constraint `int k dt = V` is the state `x' = k`,
//! `x(t0) = 0`, `x(tf) = V` (eq 26) and is tested and relaxed as such.

use super::model::{
    final_symbol_name, BoundaryEquation, BoundaryKind, Relation, Constant, ContinuationParameter, EndCondition, Ocp,
    Parameter, Spacing, Stage, StagePath, State, FINAL_TIME, HOMOTOPY, INITIAL_TIME, TIME,
};
use super::rewrite_plain::{PlainRewrite, RelaxedOrigin};
use super::validate::is_identifier;
use crate::expr::Expr;

/// Times at which the sensitivity is tested, evenly spaced over `[t0, tf]` (ends included).
pub const REFERENCE_SAMPLES: usize = 9;
/// A derivative counts as zero below this, relative to `1 + |f|` (rounding level of the
/// symbolic derivative's evaluation).
pub const DEGENERACY_TOL: f64 = 1e-12;

/// The first `rho` of the relaxation of a target `V`: `max(1, |V|)`, so that at the first
/// solve `lambda_x(tf) = (x(tf) - V) / rho^2` is at most the relative mismatch (the
/// multiplier acts in `H` as `lambda_x k`; a large one would dominate the regularized
/// control law there).
#[must_use]
pub fn relaxation_start(target: f64) -> f64 {
    target.abs().max(1.0)
}

impl Ocp {
    /// The value of every symbol at the reference point at time `t` (module doc), or `None`
    /// for a symbol it does not know.
    fn reference_value(&self, name: &str, t: f64) -> Option<f64> {
        let (t0, tf) = (self.horizon.t0, self.horizon.tf.value_or_guess());
        let s = if tf > t0 { (t - t0) / (tf - t0) } else { 0.0 };
        let end = |e: &EndCondition| e.value().and_then(|v| self.eval_value(v, 1.0).ok());
        if let Some(x) = self.states.iter().find(|x| x.name == name) {
            return Some(match (end(&x.initial), end(&x.terminal)) {
                (Some(a), Some(b)) => a + s * (b - a),
                (Some(v), None) | (None, Some(v)) => v,
                (None, None) => 0.0,
            });
        }
        if let Some(u) = self.controls.iter().find(|u| u.name == name) {
            return Some(self.reference_control(u));
        }
        if let Some(b) = self.parameters.iter().find(|b| b.name == name) {
            return Some(b.guess);
        }
        match name {
            TIME => Some(t),
            INITIAL_TIME => Some(t0),
            FINAL_TIME => Some(tf),
            HOMOTOPY => Some(1.0),
            _ => self.constant_value(name),
        }
    }

    /// Whether `f` (a right-hand side of the path) has no first-order sensitivity at the
    /// reference point to the controls, the parameters, the states other than `own`, and a
    /// free `tf` (module doc). `false` where it does not evaluate to finite numbers.
    #[must_use]
    pub fn is_insensitive_at_reference(&self, f: &Expr, own: Option<&str>) -> bool {
        let vars: Vec<Expr> = self
            .controls
            .iter()
            .map(|u| &u.name)
            .chain(self.parameters.iter().map(|b| &b.name))
            .chain(self.states.iter().map(|x| &x.name).filter(|n| Some(n.as_str()) != own))
            .map(|n| Expr::symbol(n))
            .collect();
        let grads: Vec<Expr> = vars.iter().map(|v| f.diff(v)).collect();
        let (t0, tf) = (self.horizon.t0, self.horizon.tf.value_or_guess());
        let free_tf = self.horizon.tf.is_free();
        (0..REFERENCE_SAMPLES).all(|k| {
            let t = t0 + (tf - t0) * k as f64 / (REFERENCE_SAMPLES - 1) as f64;
            let lookup = |n: &str| self.reference_value(n, t);
            let Some(fv) = f.eval(&lookup).ok().filter(|v| v.is_finite()) else {
                return false;
            };
            let tol = DEGENERACY_TOL * (1.0 + fv.abs());
            (!free_tf || fv.abs() <= tol)
                && grads.iter().all(|g| g.eval(&lookup).is_ok_and(|v| v.abs() <= tol))
        })
    }

    /// The problem with every degenerate fixed final value and integral constraint relaxed
    /// (module doc), each with its `rho` stage in [`super::HomotopySpec::solver_stages`],
    /// and the rewrites done. Unchanged (and no rewrite) when none is degenerate.
    #[must_use]
    pub fn relax_degenerate_ends(&self) -> (Ocp, Vec<PlainRewrite>) {
        let mut o = self.clone();
        let mut rewrites = Vec::new();
        for i in 0..self.states.len() {
            let x = &self.states[i];
            let (EndCondition::Fixed(_), EndCondition::Fixed(v)) = (&x.initial, &x.terminal) else {
                continue;
            };
            if self.is_insensitive_at_reference(&self.dynamics[i], Some(&x.name)) {
                o.states[i].terminal = EndCondition::Free;
                let equation = o.fresh_constraint_name(&format!("{}_final", x.name));
                rewrites.push(o.relax_end(RelaxedOrigin::FinalValue, &x.name, &x.name, equation, Relation::Equal, v.clone()));
            }
        }
        let mut kept = Vec::new();
        for (index, k) in self.integral_constraints.iter().enumerate() {
            if !self.is_insensitive_at_reference(&k.integrand, None) {
                kept.push(k.clone());
                continue;
            }
            let base = if is_identifier(&k.name) { k.name.clone() } else { "integral".to_owned() };
            let state = o.fresh_symbol_name(&format!("int_{base}"));
            o.states.push(State {
                name: state.clone(),
                initial: EndCondition::Fixed(Expr::zero()),
                terminal: EndCondition::Free,
            });
            o.dynamics.push(k.integrand.clone());
            let origin = RelaxedOrigin::Integral {
                name: k.name.clone(),
                index,
            };
            rewrites.push(o.relax_end(origin, &state, &base, k.name.clone(), k.relation, k.value.clone()));
        }
        o.integral_constraints = kept;
        (o, rewrites)
    }

    /// Adds the slack, the constant `rho`, the boundary condition `e - rho s = 0` (`<= 0` for
    /// an inequality) with `e = state(tf) - value` (`value - state(tf)` for `>=`), the terminal
    /// cost `s^2 / 2` and the `rho` stage; `state`'s final value is already free.
    fn relax_end(
        &mut self,
        origin: RelaxedOrigin,
        state: &str,
        base: &str,
        equation: String,
        relation: Relation,
        value: Expr,
    ) -> PlainRewrite {
        let slack = self.fresh_symbol_name(&format!("{base}_slack"));
        self.parameters.push(Parameter {
            name: slack.clone(),
            guess: 0.0,
            lower: None,
            upper: None,
        });
        let softness = self.fresh_symbol_name(&format!("{base}_relax"));
        self.constants.push(Constant {
            name: softness.clone(),
            value: 0.0,
        });
        let (s, rho) = (Expr::symbol(&slack), Expr::symbol(&softness));
        let x_f = Expr::symbol(&final_symbol_name(state));
        let (excess, kind) = match relation {
            Relation::Equal => (&x_f - &value, BoundaryKind::Equation),
            Relation::AtMost => (&x_f - &value, BoundaryKind::Inequality),
            Relation::AtLeast => (&value - &x_f, BoundaryKind::Inequality),
        };
        self.boundary_equations.push(BoundaryEquation {
            name: equation.clone(),
            psi: excess - &rho * &s,
            kind,
        });
        self.terminal_cost = &self.terminal_cost + 0.5 * s.powi(2);
        let start = relaxation_start(self.eval_value(&value, 1.0).unwrap_or(1.0));
        self.homotopy.solver_stages.push(Stage {
            parameter: ContinuationParameter::Constant(softness.clone()),
            path: StagePath::Automatic {
                from: start,
                to: 0.0,
                spacing: Spacing::Linear,
            },
        });
        PlainRewrite::RelaxedEnd {
            origin,
            state: state.to_owned(),
            equation,
            slack,
            softness,
            start,
            value,
            relation,
        }
    }

    /// `base`, else `base2`, `base3`, ...: a name no constraint or boundary equation has.
    fn fresh_constraint_name(&self, base: &str) -> String {
        let taken = |n: &str| {
            self.mixed_constraints.iter().any(|c| c.name == n)
                || self.state_constraints.iter().any(|c| c.name == n)
                || self.integral_constraints.iter().any(|c| c.name == n)
                || self.boundary_equations.iter().any(|c| c.name == n)
        };
        super::rewrite::first_free_name(base, taken)
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::{sqrt, Expr};
    use crate::ocp::{ContinuationParameter, EndCondition, Ocp, PlainRewrite, RelaxedOrigin};

    fn dido() -> Ocp {
        let mut b = Ocp::builder("dido");
        let l = b.constant("L", 1.1);
        let y = b.state("y");
        let u = b.control("u");
        b.dynamics(&y, u.clone());
        b.running_cost(-&y);
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.0]);
        b.integral_constraint("length", sqrt(1.0 + u.powi(2)), l);
        b.build().unwrap()
    }

    #[test]
    fn a_degenerate_integral_becomes_a_relaxed_end_condition() {
        let o = dido();
        let (r, rw) = o.relax_degenerate_ends();
        assert!(r.integral_constraints.is_empty());
        assert_eq!(r.states.len(), 2);
        assert_eq!(r.states[1].name, "int_length");
        assert_eq!(r.states[1].initial, EndCondition::Fixed(Expr::zero()));
        assert_eq!(r.states[1].terminal, EndCondition::Free);
        assert_eq!(r.dynamics[1], sqrt(1.0 + Expr::symbol("u").powi(2)));
        let (s, rho) = (Expr::symbol("length_slack"), Expr::symbol("length_relax"));
        assert_eq!(r.parameters[0].name, "length_slack");
        assert_eq!(r.constant_value("length_relax"), Some(0.0));
        assert_eq!(r.boundary_equations[0].name, "length");
        assert_eq!(
            r.boundary_equations[0].psi,
            Expr::symbol("int_length_f") - Expr::symbol("L") - &rho * &s
        );
        assert_eq!(r.terminal_cost, 0.5 * s.powi(2));
        let st = &r.homotopy.solver_stages;
        assert_eq!(st[0].parameter, ContinuationParameter::Constant("length_relax".into()));
        assert_eq!((st[0].path.start(), st[0].path.end()), (1.1, 0.0));
        assert!(matches!(
            &rw[..],
            [PlainRewrite::RelaxedEnd { origin: RelaxedOrigin::Integral { index: 0, .. }, start, .. }] if *start == 1.1
        ));
        r.validate().unwrap();
    }

    #[test]
    fn a_sensitive_integral_or_end_value_is_kept() {
        // int u dt has d/du = 1: nothing to relax.
        let mut o = dido();
        o.integral_constraints[0].integrand = Expr::symbol("u") + 1.0;
        assert_eq!(o.relax_degenerate_ends(), (o.clone(), vec![]));
        // u in [0, 2]: the reference control is 1, where d/du sqrt(1 + u^2) != 0.
        let mut b = dido();
        b.controls[0].lower = Some(0.0.into());
        b.controls[0].upper = Some(2.0.into());
        assert!(b.relax_degenerate_ends().1.is_empty());
    }

    #[test]
    fn a_degenerate_state_end_value_is_relaxed_in_place() {
        // e' = u^2, e(0) = 0, e(1) = 1 (an energy budget as a state).
        let mut b = Ocp::builder("budget");
        let x = b.state("x");
        let e = b.state("e");
        let u = b.control("u");
        b.dynamics(&x, u.clone());
        b.dynamics(&e, u.powi(2));
        b.running_cost(-&x);
        b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([0.0, 1.0]);
        let o = b.build().unwrap();
        let (r, rw) = o.relax_degenerate_ends();
        assert_eq!(r.states.len(), 2);
        assert_eq!(r.states[0].terminal, EndCondition::Fixed(Expr::zero()));
        assert_eq!(r.states[1].terminal, EndCondition::Free);
        assert_eq!(r.boundary_equations[0].name, "e_final");
        assert!(matches!(&rw[..], [PlainRewrite::RelaxedEnd { origin: RelaxedOrigin::FinalValue, .. }]));
        r.validate().unwrap();
    }
}
