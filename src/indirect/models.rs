//! Shared test models in the normal form (used by tests, examples and benchmarks).

use super::normal::{BoundaryValue, Horizon, NormalOcp, SvicMethod};
use crate::expr::{sin, Expr};

fn fixed(v: f64) -> BoundaryValue {
    BoundaryValue::Fixed(Expr::constant(v))
}

/// The one-link manipulator of the paper (eqs 30-32): `x1' = x2`,
/// `x2' = -(g/l) sin x1 - v/(m l^2) x2 + u/(m l^2)` with `m = 2, l = 1, v = 6, g = 9.8`,
/// `J = 1/2 int_0^2 (x1 - 0.4)^2 + (u - 7.63)^2 dt`, `|u| <= 10`, `x(0) = (0, 0)`,
/// `x(2) = (0.4, 0)`; with `state_constraint = Some(method)` also `x2 <= 0.4`.
/// The physical constants are named constants (symbols `g`, `l`, `m`, `v`).
#[must_use]
pub fn one_link(state_constraint: Option<SvicMethod>) -> NormalOcp {
    let mut p = NormalOcp::new("one-link");
    let g = p.constant("g", 9.8);
    let l = p.constant("l", 1.0);
    let m = p.constant("m", 2.0);
    let v = p.constant("v", 6.0);
    let x1 = p.state("x1", fixed(0.0), fixed(0.4));
    let x2 = p.state("x2", fixed(0.0), fixed(0.0));
    let u = p.control("u", -10.0, 10.0);
    p.set_dynamics(&x1, x2.clone());
    let ml2 = &m * l.powi(2);
    p.set_dynamics(&x2, -(&g / &l) * sin(&x1) - &v / &ml2 * &x2 + &u / &ml2);
    p.running_cost = 0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2));
    p.horizon = Horizon::Fixed { t0: 0.0, tf: 2.0 };
    if let Some(method) = state_constraint {
        p.state_constraint("x2 <= 0.4", &x2 - 0.4, method);
    }
    p
}

/// The Van der Pol problem of the paper (eq 42) without the cost state: `x1' = (1 - x2^2) x1
/// - x2 + u`, `x2' = x1`, `J = int_0^5 x1^2 + x2^2 + u^2 dt`, `-0.3 <= u <= 1`,
/// `x(0) = (0, 1)`, `x(5)` free; with `state_constraint` also `x1 >= -0.4`.
#[must_use]
pub fn van_der_pol(state_constraint: Option<SvicMethod>) -> NormalOcp {
    let mut p = NormalOcp::new("van der pol");
    let x1 = p.state("x1", fixed(0.0), BoundaryValue::Free);
    let x2 = p.state("x2", fixed(1.0), BoundaryValue::Free);
    let u = p.control("u", -0.3, 1.0);
    p.set_dynamics(&x1, (1.0 - x2.powi(2)) * &x1 - &x2 + &u);
    p.set_dynamics(&x2, x1.clone());
    p.running_cost = x1.powi(2) + x2.powi(2) + u.powi(2);
    p.horizon = Horizon::Fixed { t0: 0.0, tf: 5.0 };
    if let Some(method) = state_constraint {
        p.state_constraint("x1 >= -0.4", -0.4 - &x1, method);
    }
    p
}
