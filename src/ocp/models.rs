//! Small OCPs built with the Rust API, shared by tests and benchmarks.

use super::{Compare, Ocp, StateConstraintMethod};
use crate::expr::sin;

/// The paper's one-link manipulator (section 4, eq 31): `x1' = x2`,
/// `x2' = -9.8 sin x1 - 3 x2 + 0.5 u`, `J = 1/2 int_0^2 (x1 - 0.4)^2 + (u - 7.63)^2 dt`,
/// `|u| <= 10`, `x(0) = 0`, `x(2) = (0.4, 0)`; with `state_constraint` also
/// `x2 <= 0.4` (named `x2_max`) by the FDA with `dt = 0.001` (eq 36).
///
/// # Panics
/// Never: the model is valid by construction.
#[must_use]
pub fn one_link(state_constraint: bool) -> Ocp {
    let mut b = Ocp::builder("one-link");
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    b.bounds(&u, -10.0, 10.0);
    b.dynamics(&x1, x2.clone());
    b.dynamics(&x2, -9.8 * sin(&x1) - 3.0 * &x2 + 0.5 * &u);
    b.running_cost(0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2)));
    b.horizon(0.0, 2.0).initial_state([0.0, 0.0]).final_state([0.4, 0.0]);
    if state_constraint {
        b.state_constraint("x2_max", x2.at_most(0.4), StateConstraintMethod::fda(1e-3));
    }
    b.build().expect("the one-link model is valid")
}
