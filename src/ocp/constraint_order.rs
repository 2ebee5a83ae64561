//! The order of a state constraint `g(x, b, t) <= 0`: the number of time derivatives along
//! the dynamics until a control appears (Bryson & Ho, Applied Optimal Control, sec. 3.11;
//! Hartl, Sethi & Vickson, SIAM Review 37 (1995), sec. 2), with the exact derivatives of the
//! expression layer; and the method the solver picks from it.

use super::model::{time, Ocp, StateConstraintMethod};
use crate::expr::Expr;

/// A state constraint that no control reaches: no control appears in its first `n` time
/// derivatives (`n` = the number of states), so no row in `(x, u)` can enforce it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "state constraint `{name}`: no control appears in its first {max_order} time derivatives \
     along the dynamics, so neither the FDA nor a Taylor row can enforce it"
)]
pub struct UncontrollableConstraint {
    /// The constraint's name.
    pub name: String,
    /// The highest order searched (the number of states).
    pub max_order: usize,
}

impl Ocp {
    /// The time derivative of `e(x, b, t)` along the dynamics: `sum_i de/dx_i f_i + de/dt`
    /// (physical time; parameters and a free `tf` are constant along a path).
    #[must_use]
    pub fn lie_derivative(&self, e: &Expr) -> Expr {
        let mut d = e.diff(&time());
        for (s, f) in self.states.iter().zip(&self.dynamics) {
            d = d + e.diff(&Expr::symbol(&s.name)) * f;
        }
        d
    }

    /// The order of the state constraint `g <= 0`: the smallest `k` in `1..=n_states` such
    /// that a control appears in `g^(k)`, the `k`-th Lie derivative of `g` along the
    /// dynamics; `None` when none does (or `g` itself holds a control).
    #[must_use]
    pub fn constraint_order(&self, g: &Expr) -> Option<usize> {
        let controls = self.control_symbols();
        let has_control = |e: &Expr| controls.iter().any(|u| e.depends_on(u));
        if has_control(g) {
            return None;
        }
        let mut d = g.clone();
        for k in 1..=self.states.len() {
            d = self.lie_derivative(&d);
            if has_control(&d) {
                return Some(k);
            }
        }
        None
    }

    /// The order of every state constraint, in order ([`Ocp::constraint_order`]).
    ///
    /// # Errors
    /// The first constraint that no control reaches.
    pub fn state_constraint_orders(&self) -> Result<Vec<usize>, UncontrollableConstraint> {
        self.state_constraints
            .iter()
            .map(|s| {
                self.constraint_order(&s.g).ok_or_else(|| UncontrollableConstraint {
                    name: s.name.clone(),
                    max_order: self.states.len(),
                })
            })
            .collect()
    }

    /// The method the solver uses for state constraint `index`: the stated one, or for
    /// [`StateConstraintMethod::Automatic`] the FDA (order 1) or the Taylor form of the
    /// constraint's order (above 1) with the stated `dt`.
    ///
    /// # Errors
    /// An automatic constraint that no control reaches.
    ///
    /// # Panics
    /// If `index` is not a state constraint of the problem.
    pub fn resolved_method(&self, index: usize) -> Result<StateConstraintMethod, UncontrollableConstraint> {
        let s = &self.state_constraints[index];
        let StateConstraintMethod::Automatic { dt } = &s.method else {
            return Ok(s.method.clone());
        };
        match self.constraint_order(&s.g) {
            Some(1) => Ok(StateConstraintMethod::fda(dt.clone())),
            Some(k) => Ok(StateConstraintMethod::taylor(dt.clone(), k as u32)),
            None => Err(UncontrollableConstraint {
                name: s.name.clone(),
                max_order: self.states.len(),
            }),
        }
    }

    /// The problem with every [`StateConstraintMethod::Automatic`] method replaced by its
    /// [`Ocp::resolved_method`].
    ///
    /// # Errors
    /// The first automatic constraint that no control reaches.
    pub fn with_resolved_methods(&self) -> Result<Ocp, UncontrollableConstraint> {
        let mut o = self.clone();
        for i in 0..o.state_constraints.len() {
            o.state_constraints[i].method = self.resolved_method(i)?;
        }
        Ok(o)
    }

    /// The horizon length `tf - t0`, with a free `tf` at its guess.
    #[must_use]
    pub fn horizon_length_guess(&self) -> f64 {
        self.horizon.tf.value_or_guess() - self.horizon.t0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::sin;
    use crate::ocp::Compare;

    /// `x1' = x2, x2' = x3, x3' = u` (a triple integrator) with the constraints `x3 <= 1`,
    /// `x2 <= 1`, `x1 <= 1` (orders 1, 2, 3), by the automatic method.
    fn triple_integrator() -> Ocp {
        let mut b = Ocp::builder("triple");
        let x1 = b.state("x1");
        let x2 = b.state("x2");
        let x3 = b.state("x3");
        let u = b.control("u");
        b.dynamics(&x1, x2.clone()).dynamics(&x2, x3.clone()).dynamics(&x3, u.clone());
        b.running_cost(u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0, 0.0, 0.0]).final_state([0.1, 0.0, 0.0]);
        for (name, x) in [("a", &x3), ("b", &x2), ("c", &x1)] {
            b.state_constraint(name, x.at_most(1.0), StateConstraintMethod::automatic(1e-3));
        }
        b.build().unwrap()
    }

    #[test]
    fn orders_one_two_and_three_on_a_chain_of_integrators() {
        let o = triple_integrator();
        assert_eq!(o.state_constraint_orders().unwrap(), vec![1, 2, 3]);
        assert_eq!(o.resolved_method(0).unwrap(), StateConstraintMethod::fda(1e-3));
        assert_eq!(o.resolved_method(2).unwrap(), StateConstraintMethod::taylor(1e-3, 3));
    }

    #[test]
    fn nonlinear_dynamics_and_time_count() {
        // One-link-like: x1' = x2, x2' = -sin(x1) + u; g = x1 + t - 2 is of order 2 (dg/dt
        // = x2 + 1 has no control, its derivative has u).
        let mut b = Ocp::builder("pendulum");
        let x1 = b.state("x1");
        let x2 = b.state("x2");
        let u = b.control("u");
        b.dynamics(&x1, x2.clone()).dynamics(&x2, -sin(&x1) + &u);
        b.running_cost(u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([0.1, 0.0]);
        b.state_constraint("g", (&x1 + time()).at_most(2.0), StateConstraintMethod::automatic(1e-3));
        let o = b.build().unwrap();
        assert_eq!(o.constraint_order(&o.state_constraints[0].g), Some(2));
        let d = o.lie_derivative(&o.state_constraints[0].g);
        assert_eq!(d, 1.0 + &x2);
    }

    #[test]
    fn a_constraint_no_control_reaches_is_named() {
        // y' = -y is not driven by u: no derivative of y - 1 holds u.
        let mut b = Ocp::builder("uncontrolled");
        let x = b.state("x");
        let y = b.state("y");
        let u = b.control("u");
        b.dynamics(&x, u.clone()).dynamics(&y, -&y);
        b.running_cost(u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0, 1.0]);
        b.state_constraint("x_cap", x.at_most(1.0), StateConstraintMethod::automatic(1e-3));
        b.state_constraint("y_cap", y.at_most(2.0), StateConstraintMethod::automatic(1e-3));
        let o = b.build().unwrap();
        assert_eq!(o.constraint_order(&o.state_constraints[1].g), None);
        let e = o.state_constraint_orders().unwrap_err();
        assert_eq!(e, UncontrollableConstraint { name: "y_cap".into(), max_order: 2 });
        assert!(e.to_string().contains("`y_cap`"), "{e}");
        assert!(o.resolved_method(1).is_err());
        assert_eq!(o.resolved_method(0).unwrap(), StateConstraintMethod::fda(1e-3));
    }
}
