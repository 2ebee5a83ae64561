//! The paper's problems built with [`OcpBuilder`](crate::ocp::OcpBuilder), without the
//! homotopy declarations of their example files.

use crate::expr::sin;
use crate::ocp::{Compare, Ocp, StateConstraintMethod};

/// The one-link manipulator of the paper (eqs 30-32): `x1' = x2`,
/// `x2' = -(g/l) sin x1 - v/(m l^2) x2 + u/(m l^2)` with `m = 2, l = 1, v = 6, g = 9.8`
/// (`= -9.8 sin x1 - 3 x2 + 0.5 u`), `J = 1/2 int_0^2 (x1 - 0.4)^2 + (u - 7.63)^2 dt`,
/// `|u| <= 10`, `x(0) = (0, 0)`, `x(2) = (0.4, 0)`; with `state_constraint = Some(method)`
/// also `x2 <= 0.4` (named `x2 <= 0.4`; the paper's FDA with `dt = 0.001` is eq 36). The
/// physical constants are named constants (symbols `g`, `l`, `m`, `v`), as in
/// examples/one_link.toml.
///
/// # Panics
/// Never: the model is valid by construction.
#[must_use]
pub fn one_link(state_constraint: Option<StateConstraintMethod>) -> Ocp {
    let mut p = Ocp::builder("one-link");
    let g = p.constant("g", 9.8);
    let l = p.constant("l", 1.0);
    let m = p.constant("m", 2.0);
    let v = p.constant("v", 6.0);
    let x1 = p.state("x1");
    let x2 = p.state("x2");
    let u = p.control("u");
    p.bounds(&u, -10.0, 10.0);
    p.dynamics(&x1, x2.clone());
    let ml2 = &m * l.powi(2);
    p.dynamics(&x2, -(&g / &l) * sin(&x1) - &v / &ml2 * &x2 + &u / &ml2);
    p.running_cost(0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2)));
    p.horizon(0.0, 2.0).initial_state([0.0, 0.0]).final_state([0.4, 0.0]);
    if let Some(method) = state_constraint {
        p.state_constraint("x2 <= 0.4", x2.at_most(0.4), method);
    }
    p.build().expect("the one-link model is valid")
}

/// The Van der Pol problem of the paper (eq 42) without the cost state: `x1' = (1 - x2^2) x1
/// - x2 + u`, `x2' = x1`, `J = int_0^5 x1^2 + x2^2 + u^2 dt`, `-0.3 <= u <= 1`,
/// `x(0) = (0, 1)`, `x(5)` free; with `state_constraint` also `x1 >= -0.4` (named so).
///
/// # Panics
/// Never: the model is valid by construction.
#[must_use]
pub fn van_der_pol(state_constraint: Option<StateConstraintMethod>) -> Ocp {
    let mut p = Ocp::builder("van der pol");
    let x1 = p.state("x1");
    let x2 = p.state("x2");
    let u = p.control("u");
    p.bounds(&u, -0.3, 1.0);
    p.initial(&x1, 0.0).initial(&x2, 1.0);
    p.dynamics(&x1, (1.0 - x2.powi(2)) * &x1 - &x2 + &u);
    p.dynamics(&x2, x1.clone());
    p.running_cost(x1.powi(2) + x2.powi(2) + u.powi(2));
    p.horizon(0.0, 5.0);
    if let Some(method) = state_constraint {
        p.state_constraint("x1 >= -0.4", x1.at_least(-0.4), method);
    }
    p.build().expect("the Van der Pol model is valid")
}
