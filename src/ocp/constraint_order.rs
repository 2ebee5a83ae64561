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
