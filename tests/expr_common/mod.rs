//! Random expressions for the expr property tests (shared by tests/expr_*.rs).
#![allow(dead_code)]

use pontryagin::expr::{
    abs, atan, atan2, cos, cosh, exp, ln, max, min, select_nonneg, signum, sin, sinh, sqrt,
    tan, tanh, Expr,
};
use proptest::prelude::*;

/// The variables of the random expressions.
pub fn vars() -> Vec<Expr> {
    ["x", "y", "z"].map(Expr::symbol).to_vec()
}

fn leaf(constants: BoxedStrategy<f64>) -> BoxedStrategy<Expr> {
    prop_oneof![
        3 => prop::sample::select(vars()),
        1 => constants.prop_map(Expr::constant),
    ]
    .boxed()
}

/// Small "nice" constants.
pub fn nice_constant() -> BoxedStrategy<f64> {
    prop_oneof![
        prop::sample::select(vec![0.0, 1.0, -1.0, 2.0, 0.5, -3.0]),
        (-30i32..30).prop_map(|k| f64::from(k) / 8.0),
    ]
    .boxed()
}

/// Any finite f64 (all magnitudes), and also the non-finite ones when `non_finite`.
pub fn any_constant(non_finite: bool) -> BoxedStrategy<f64> {
    if non_finite {
        prop_oneof![
            8 => any::<f64>(),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(f64::NAN),
            2 => nice_constant(),
        ]
        .boxed()
    } else {
        prop_oneof![any::<f64>().prop_filter("finite", |v| v.is_finite()), nice_constant()].boxed()
    }
}

/// Random expressions over x, y, z using every operation. With `smooth_domain`, the
/// arguments of sqrt, ln and real powers are made positive (`a^2 + 1/2`) so that values are
/// finite almost everywhere (the finite-difference test); otherwise arguments are raw.
pub fn arb_expr(constants: BoxedStrategy<f64>, smooth_domain: bool) -> BoxedStrategy<Expr> {
    let pos = move |a: Expr| if smooth_domain { a.powi(2) + 0.5 } else { a };
    leaf(constants)
        .prop_recursive(5, 48, 3, move |inner| {
            let un = (inner.clone(), 0u8..17).prop_map(move |(a, k)| match k {
                0 => -a,
                1 => sqrt(pos(a)),
                2 => exp(a * 0.5),
                3 => ln(pos(a)),
                4 => sin(a),
                5 => cos(a),
                6 => tan(a * 0.3),
                7 => atan(a),
                8 => sinh(a * 0.5),
                9 => cosh(a * 0.5),
                10 => tanh(a),
                11 => abs(a),
                12 => pos(a).powf(1.5),
                13 => a.powi(2),
                14 => a.powi(3),
                15 => a.powi(-2),
                _ => signum(&a) * 0.5 + a,
            });
            let bin = (inner.clone(), inner.clone(), 0u8..9).prop_map(move |(a, b, k)| match k {
                0 => a + b,
                1 => a - b,
                2 => a * b,
                3 => a / b,
                4 => atan2(a, b),
                5 => min(a, b),
                6 => max(a, b),
                7 => pos(a).pow(&(b * 0.25)),
                _ => a * 2.0 - b,
            });
            let tern = (inner.clone(), inner.clone(), inner)
                .prop_map(|(c, t, f)| select_nonneg(c, t, f));
            prop_oneof![4 => un, 5 => bin, 1 => tern]
        })
        .boxed()
}

/// The reference value of `e` at `(x, y, z)`.
pub fn eval_at(e: &Expr, p: &[f64; 3]) -> f64 {
    e.eval(&|n: &str| match n {
        "x" => Some(p[0]),
        "y" => Some(p[1]),
        "z" => Some(p[2]),
        _ => None,
    })
    .expect("only x, y, z occur")
}
