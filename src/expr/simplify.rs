//! Simplification for display: [`tidy`] rewrites an expression into an equal one that
//! reads better (terms collected, minus signs distributed, common factors of quotients
//! cancelled), beyond the trivial rules of the constructors in [`super::node`]. It is
//! expression algebra with no knowledge of what the expression means, so it lives here;
//! `indirect::derive` passes every printed condition through it. The solver never sees
//! its output.

use std::collections::HashMap;

use super::node::{Expr, Node};

/// A display-only cleanup of `e` (bottom up, memoized), beyond the constructors' rules:
/// - sums: terms that differ by a numeric factor are merged (`c + (1 - c) = 1`), and two
///   terms with a common factor are collected, `a X + b X = (a + b) X` (then tidied, so
///   `c X + (1 - c) X = X`);
/// - a minus is distributed over a sum, `-(a - b) = b - a`, `-((a - b)/d) = (b - a)/d`;
/// - `a (1/d) = a/d`;
/// - quotients: integer powers of common factors cancel, `(a dt B) / (a dt)^2 = B / (a dt)`,
///   with numeric factors folded.
///
/// The value is unchanged (up to rounding); tests check it at random points.
#[must_use]
pub fn tidy(e: &Expr) -> Expr {
    let mut memo = HashMap::new();
    tidy_rec(e, &mut memo)
}

fn tidy_rec(e: &Expr, memo: &mut HashMap<Expr, Expr>) -> Expr {
    if let Some(r) = memo.get(e) {
        return r.clone();
    }
    let mut t = |x: &Expr| tidy_rec(x, memo);
    let out = match e.node() {
        Node::Const(_) | Node::Sym(_) => e.clone(),
        Node::Neg(a) => match t(a).node() {
            Node::Div(n, d) if is_sum(n) => neg_sum(n) / d,
            _ => neg_sum(&t(a)),
        },
        Node::Add(a, b) => collect_sum(&(t(a) + t(b))),
        Node::Sub(a, b) => collect_sum(&(t(a) - t(b))),
        Node::Mul(a, b) => reciprocal_product(&t(a), &t(b)),
        Node::Div(a, b) => cancel_quotient(&t(a), &t(b)),
        Node::Powi(a, n) => t(a).powi(*n),
        Node::Pow(a, b) => t(a).pow(&t(b)),
        Node::Call1(f, a) => Expr::call1(*f, &t(a)),
        Node::Call2(f, a, b) => {
            let (a, b) = (t(a), t(b));
            Expr::call2(*f, &a, &b)
        }
        Node::Select(c, x, y) => {
            let (c, x, y) = (t(c), t(x), t(y));
            Expr::select(&c, &x, &y)
        }
        Node::Table(f, args) => {
            let args: Vec<Expr> = args.iter().map(t).collect();
            Expr::table_call((**f).clone(), &args)
        }
    };
    memo.insert(e.clone(), out.clone());
    out
}

/// `e = sum_i k_i T_i` with numeric `k_i`, through `+`, `-`, unary minus and numeric
/// factors `k * T`; constants are the term `1`.
fn flatten_sum(e: &Expr, k: f64, out: &mut Vec<(f64, Expr)>) {
    match e.node() {
        Node::Add(a, b) => {
            flatten_sum(a, k, out);
            flatten_sum(b, k, out);
        }
        Node::Sub(a, b) => {
            flatten_sum(a, k, out);
            flatten_sum(b, -k, out);
        }
        Node::Neg(a) => flatten_sum(a, -k, out),
        Node::Const(v) => out.push((k * v, Expr::one())),
        Node::Mul(a, b) if a.as_constant().is_some() => out.push((k * a.as_constant().unwrap_or(1.0), b.clone())),
        Node::Mul(a, b) if b.as_constant().is_some() => out.push((k * b.as_constant().unwrap_or(1.0), a.clone())),
        _ => out.push((k, e.clone())),
    }
}

/// Merge the terms of a sum (see [`tidy`]).
fn collect_sum(e: &Expr) -> Expr {
    if !matches!(e.node(), Node::Add(..) | Node::Sub(..)) {
        return e.clone();
    }
    collect_terms(e, 1.0)
}

fn is_sum(e: &Expr) -> bool {
    matches!(e.node(), Node::Add(..) | Node::Sub(..))
}

/// `-e` with the minus distributed over the terms of a sum (`-(a - b) = b - a`), its
/// terms merged as in [`tidy`]; any other `e` is simply negated.
#[must_use]
pub fn neg_sum(e: &Expr) -> Expr {
    if is_sum(e) {
        collect_terms(e, -1.0)
    } else {
        -e
    }
}

/// `k e` as a sum of merged terms (see [`tidy`]).
fn collect_terms(e: &Expr, k: f64) -> Expr {
    let mut raw = Vec::new();
    flatten_sum(e, k, &mut raw);
    // Equal terms: add the coefficients (order of first appearance).
    let mut terms: Vec<(f64, Expr)> = Vec::new();
    for (k, t) in raw {
        match terms.iter_mut().find(|(_, u)| *u == t) {
            Some(entry) => entry.0 += k,
            None => terms.push((k, t)),
        }
    }
    terms.retain(|(k, _)| *k != 0.0);
    // a X + b X = (a + b) X for a common (left or right) factor X.
    let mut changed = true;
    while changed {
        changed = false;
        'pairs: for i in 0..terms.len() {
            for j in i + 1..terms.len() {
                if let Some(merged) = common_factor(&terms[i], &terms[j]) {
                    terms[i] = (1.0, merged);
                    terms.remove(j);
                    changed = true;
                    break 'pairs;
                }
            }
        }
        terms.retain(|(_, t)| !t.is_const(0.0));
    }
    let mut acc: Option<Expr> = None;
    for (k, t) in terms {
        let mag = Expr::constant(k.abs()) * &t;
        acc = Some(match acc {
            None if k < 0.0 => -mag,
            None => mag,
            Some(a) if k < 0.0 => a - mag,
            Some(a) => a + mag,
        });
    }
    acc.unwrap_or_else(Expr::zero)
}

/// `k1 a X + k2 b X = (k1 a + k2 b) X` (or with `X` on the left, or `X` a common
/// denominator), the new coefficient tidied;
/// `None` without a common non-numeric factor.
fn common_factor((k1, t1): &(f64, Expr), (k2, t2): &(f64, Expr)) -> Option<Expr> {
    let k = |v: f64| Expr::constant(v);
    if let (Node::Div(a1, d1), Node::Div(a2, d2)) = (t1.node(), t2.node()) {
        // a/d + b/d = (a + b)/d
        return (d1 == d2).then(|| cancel_quotient(&tidy(&(k(*k1) * a1 + k(*k2) * a2)), d1));
    }
    let (Node::Mul(a1, b1), Node::Mul(a2, b2)) = (t1.node(), t2.node()) else {
        return None;
    };
    if b1 == b2 {
        Some(tidy(&(k(*k1) * a1 + k(*k2) * a2)) * b1)
    } else if a1 == a2 {
        Some(a1 * tidy(&(k(*k1) * b1 + k(*k2) * b2)))
    } else {
        None
    }
}

/// `a (1/d) = a/d`, `(1/d) b = b/d`; other products as they are.
fn reciprocal_product(a: &Expr, b: &Expr) -> Expr {
    match (a.node(), b.node()) {
        (_, Node::Div(n, d)) if n.is_const(1.0) => a / d,
        (Node::Div(n, d), _) if n.is_const(1.0) => b / d,
        _ => a * b,
    }
}

/// `e = k * prod_i B_i^(p_i)` through `*`, `/`, unary minus, integer powers and numbers.
fn flatten_product(e: &Expr, p: i32, coef: &mut f64, out: &mut Vec<(Expr, i32)>) {
    match e.node() {
        Node::Mul(a, b) => {
            flatten_product(a, p, coef, out);
            flatten_product(b, p, coef, out);
        }
        Node::Div(a, b) => {
            flatten_product(a, p, coef, out);
            flatten_product(b, -p, coef, out);
        }
        Node::Neg(a) => {
            *coef = -*coef;
            flatten_product(a, p, coef, out);
        }
        Node::Const(v) => *coef *= v.powi(p),
        Node::Powi(a, n) => match n.checked_mul(p) {
            Some(np) => flatten_product(a, np, coef, out),
            None => out.push((e.clone(), p)),
        },
        _ => match out.iter_mut().find(|(b, _)| b == e) {
            Some(entry) => entry.1 += p,
            None => out.push((e.clone(), p)),
        },
    }
}

/// `a / b` with the integer powers of common factors cancelled (see [`tidy`]); atoms
/// (symbols and their powers) are written before compound factors.
fn cancel_quotient(a: &Expr, b: &Expr) -> Expr {
    let mut coef = 1.0;
    let mut factors = Vec::new();
    flatten_product(a, 1, &mut coef, &mut factors);
    flatten_product(b, -1, &mut coef, &mut factors);
    factors.retain(|(_, p)| *p != 0);
    let is_atom = |e: &Expr| matches!(e.node(), Node::Sym(_));
    factors.sort_by_key(|(e, _)| !is_atom(e)); // stable: atoms first
    let part = |positive: bool| -> Expr {
        factors
            .iter()
            .filter(|(_, p)| (*p > 0) == positive)
            .map(|(e, p)| e.powi(p.abs()))
            .product()
    };
    let (mut num, den) = (part(true), part(false));
    let mut sign = if coef < 0.0 { -1.0 } else { 1.0 };
    if sign < 0.0 && is_sum(&num) {
        num = neg_sum(&num); // -(a - b)/d = (b - a)/d
        sign = 1.0;
    }
    let mag = coef.abs();
    // A numeric factor goes to the numerator, or (if it is the reciprocal of an integer,
    // `1/2`) to the denominator as that integer.
    let inv = 1.0 / mag;
    let out = if mag != 1.0 && inv.fract() == 0.0 && inv.abs() < 1e15 {
        num / (Expr::constant(inv) * den)
    } else {
        Expr::constant(mag) * num / den
    };
    Expr::constant(sign) * out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::parse;

    fn p(s: &str) -> Expr {
        parse(s).unwrap()
    }

    #[test]
    fn sums_collect_numeric_multiples_and_common_factors() {
        assert_eq!(tidy(&p("c + (1 - c)")), Expr::one());
        assert_eq!(
            tidy(&p("c * (1 / (m * l^2)) + (1 - c) * (1 / (m * l^2))")),
            p("1 / (m * l^2)")
        );
        assert_eq!(tidy(&p("x + 2 * y - x")), p("2 * y"));
        assert_eq!(tidy(&p("a * x + b * x")), p("(a + b) * x"));
        assert_eq!(tidy(&p("a / d - b / d")), p("(a - b) / d"));
        assert_eq!(tidy(&p("x - 0.4 + y")), p("x - 0.4 + y"), "order kept");
    }

    #[test]
    fn quotients_cancel_common_factors() {
        assert_eq!(tidy(&p("(a * dt * B) / (a * dt)^2")), p("B / (a * dt)"));
        assert_eq!(tidy(&p("-(0.5 * dt * B) / (0.5 * dt)^2")), p("-(2 * B / dt)"));
        assert_eq!(tidy(&p("(x + 1) / (0.5 * dt)")), p("2 * (x + 1) / dt"));
        assert_eq!(
            tidy(&p("x / (m * l^2) * (m * l^2)")),
            p("x / (m * l^2) * (m * l^2)"),
            "products untouched"
        );
        assert_eq!(tidy(&p("(B * m) / m")), p("B"));
    }

    #[test]
    fn tidy_keeps_the_value() {
        let exprs = [
            "c * (1 / (m * l^2)) + (1 - c) * (1 / (m * l^2)) - 3 * (1 - c) * x",
            "-((c * (1 / (m * l^2)) * dt) * (u - 7.63) / ((c / (m * l^2)) * dt)^2)",
            "(x + y) / (2 * x) - (x + y)^2 / ((x + y) * 4 * x^3) + sin(x) * c - c * sin(x)",
        ];
        let vals = [
            ("c", 0.3),
            ("m", 2.0),
            ("l", 1.5),
            ("dt", 0.01),
            ("u", 1.7),
            ("x", 0.9),
            ("y", -0.4),
        ];
        let look = |s: &str| vals.iter().find(|(n, _)| *n == s).map(|(_, v)| *v);
        for s in exprs {
            let (a, b) = (p(s), tidy(&p(s)));
            let (va, vb) = (a.eval(&look).unwrap(), b.eval(&look).unwrap());
            assert!((va - vb).abs() <= 1e-12 * va.abs().max(1.0), "{s}: {va} vs {b} = {vb}");
        }
    }
}
