//! expr: hash-consing, simplification, derivatives (against finite differences),
//! substitution and the reference evaluator.

mod expr_common;

use expr_common::{arb_expr, eval_at, nice_constant, vars};
use pontryagin::expr::{
    abs, cos, exp, gradient, hessian, jacobian, ln, max, min, sat, sin, smooth_step, sqrt,
    EvalError, Expr, Node,
};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};

fn x() -> Expr {
    Expr::symbol("x")
}
fn y() -> Expr {
    Expr::symbol("y")
}

fn at(e: &Expr, xv: f64, yv: f64) -> f64 {
    eval_at(e, &[xv, yv, 0.0])
}

#[test]
fn equal_structure_is_the_same_node() {
    let a = sin(x() * y()) + 2.0;
    let b = sin(x() * y()) + 2.0;
    assert_eq!(a, b);
    assert_eq!(a.id(), b.id());
    assert_ne!(sin(x() * y()), sin(y() * x())); // no reordering
    assert_eq!(Expr::constant(-0.0), Expr::constant(0.0));
    assert_eq!(Expr::constant(f64::NAN), Expr::constant(-f64::NAN));
    assert_ne!(Expr::constant(1.0), Expr::constant(1.0 + f64::EPSILON));
    assert_eq!(Expr::symbol("q1"), Expr::symbol("q1"));
    assert_eq!(Expr::symbol("q1").as_symbol(), Some("q1"));
}

#[test]
fn dropped_nodes_leave_the_interner() {
    // A node rebuilt after all handles were dropped is a fresh allocation (new id), and an
    // equal node built while one is alive is the same one.
    let name = "dropped_nodes_leave_the_interner_sym";
    let e = exp(Expr::symbol(name)) * 3.25;
    let id = e.id();
    assert_eq!((exp(Expr::symbol(name)) * 3.25).id(), id);
    drop(e);
    assert_ne!((exp(Expr::symbol(name)) * 3.25).id(), id);
}

#[test]
fn trivial_simplifications() {
    let (x, y) = (x(), y());
    assert_eq!(&x + 0.0, x);
    assert_eq!(0.0 + &x, x);
    assert_eq!(&x - 0.0, x);
    assert_eq!(0.0 - &x, -&x);
    assert_eq!(&x - &x, Expr::zero());
    assert_eq!(&x * 0.0, Expr::zero());
    assert_eq!(0.0 * &x, Expr::zero());
    assert_eq!(&x * 1.0, x);
    assert_eq!(-1.0 * &x, -&x);
    assert_eq!(&x / 1.0, x);
    assert_eq!(0.0 / &x, Expr::zero());
    assert_eq!(-(-&x), x);
    assert_eq!(x.powi(0), Expr::one());
    assert_eq!(x.powi(1), x);
    assert_eq!(x.powi(2).powi(3), x.powi(6));
    assert_eq!(x.powf(2.0), x.powi(2));
    assert!(matches!(x.powf(0.5).node(), Node::Pow(..)));
    assert_eq!(min(&x, &x), x);
    // constant folding
    assert_eq!((Expr::constant(2.0) * 3.0 + 1.0).as_constant(), Some(7.0));
    assert_eq!(sin(Expr::constant(0.5)).as_constant(), Some(0.5f64.sin()));
    assert_eq!(Expr::constant(2.0).powf(0.5).as_constant(), Some(2f64.sqrt()));
    assert_eq!((&y * 0.0 + &x * 1.0 - 0.0) / 1.0, x);
}

#[test]
fn textbook_derivatives_are_the_expected_nodes() {
    let x = x();
    assert_eq!(sin(&x).diff(&x), cos(&x));
    assert_eq!(cos(&x).diff(&x), -sin(&x));
    assert_eq!(exp(&x).diff(&x), exp(&x));
    assert_eq!(ln(&x).diff(&x), 1.0 / &x);
    assert_eq!(x.powi(3).diff(&x), 3.0 * x.powi(2));
    assert_eq!((3.0 * &x + 2.0).diff(&x).as_constant(), Some(3.0));
    assert_eq!(y().diff(&x), Expr::zero());
    // d/dx (x y) = y  (1*y simplified, 0 term dropped)
    assert_eq!((&x * y()).diff(&x), y());
}

#[test]
fn kink_derivatives_are_the_documented_one_sided_choices() {
    let (x, y) = (x(), y());
    let dabs = abs(&x).diff(&x);
    assert_eq!([at(&dabs, -2.0, 0.0), at(&dabs, 0.0, 0.0), at(&dabs, 3.0, 0.0)], [-1.0, 0.0, 1.0]);
    // min: the derivative of a where a <= b (ties included), else of b
    let dmin = min(2.0 * &x, &y).diff(&x);
    assert_eq!(at(&dmin, 1.0, 2.0), 2.0); // tie: 2x = y -> branch a
    assert_eq!(at(&dmin, 1.0, 1.0), 0.0);
    assert_eq!(at(&dmin, 0.0, 1.0), 2.0);
    let dmax = max(2.0 * &x, &y).diff(&x);
    assert_eq!(at(&dmax, 1.0, 2.0), 2.0); // tie -> branch a
    assert_eq!(at(&dmax, 0.0, 1.0), 0.0);
    // sat(x, -1, 1)' = 1 inside, 0 outside
    let dsat = sat(&x, -1.0, 1.0).diff(&x);
    let vals: Vec<f64> = [-2.0, -0.5, 0.5, 2.0].iter().map(|&v| at(&dsat, v, 0.0)).collect();
    assert_eq!(vals, [0.0, 1.0, 1.0, 0.0]);
}

#[test]
fn smooth_step_values_and_c1_derivative() {
    let x = x();
    let w = 0.5;
    let s = smooth_step(&x, w);
    let ds = s.diff(&x);
    assert_eq!(at(&s, -1.0, 0.0), 0.0);
    assert_eq!(at(&s, 1.0, 0.0), 1.0);
    assert!((at(&s, 0.0, 0.0) - 0.5).abs() < 1e-15);
    // s(x) = t^2 (3 - 2t), t = x/w + 1/2: at x = w/4, t = 3/4: 27/32
    assert!((at(&s, w / 4.0, 0.0) - 27.0 / 32.0).abs() < 1e-15);
    // derivative 6 t (1 - t) / w: 1.5/w at the centre, 0 at both ends
    assert!((at(&ds, 0.0, 0.0) - 1.5 / w).abs() < 1e-14);
    assert!(at(&ds, w / 2.0, 0.0).abs() < 1e-14);
    assert!(at(&ds, -w / 2.0, 0.0).abs() < 1e-14);
}

#[test]
fn derivative_graphs_share_subexpressions() {
    // d/dx of exp(sin(x)^2) is exp(sin(x)^2) * (2 sin(x) cos(x)): the exp node is reused.
    let x = x();
    let e = exp(sin(&x).powi(2));
    let d = e.diff(&x);
    assert!(d.postorder().contains(&e));
    // A chain f_{k+1} = sin(f_k) * f_k has a DAG of size O(k), a tree of size O(2^k); its
    // derivative DAG stays O(k).
    let mut f = x.clone();
    for _ in 0..30 {
        f = sin(&f) * &f;
    }
    let df = f.diff(&x);
    assert!(f.tree_size() > 1 << 30);
    assert!(df.dag_size() < 400, "derivative DAG has {} nodes", df.dag_size());
}

#[test]
fn gradient_jacobian_hessian_shapes_and_values() {
    let (x, y) = (x(), y());
    let vars = [x.clone(), y.clone()];
    let f = x.powi(2) * &y + sin(&y);
    let g = gradient(&f, &vars);
    assert_eq!(g, vec![2.0 * &x * &y, x.powi(2) + cos(&y)]);
    let h = hessian(&f, &vars);
    assert_eq!(h[0][1], h[1][0]);
    let hv: Vec<Vec<f64>> = h.iter().map(|r| r.iter().map(|e| at(e, 1.5, 0.25)).collect()).collect();
    assert_eq!(hv[0][0], 2.0 * 0.25);
    assert_eq!(hv[0][1], 2.0 * 1.5);
    assert!((hv[1][1] + 0.25f64.sin()).abs() < 1e-15);
    let j = jacobian(&[f.clone(), &x * &y], &vars);
    assert_eq!(j.len(), 2);
    assert_eq!(j[0], g);
    assert_eq!(j[1], vec![y.clone(), x.clone()]);
}

#[test]
fn substitute_is_simultaneous() {
    let (x, y) = (x(), y());
    let e = &x + 2.0 * &y;
    let s = e.substitute(&[(x.clone(), y.clone()), (y.clone(), x.clone())]);
    assert_eq!(s, &y + 2.0 * &x);
    let c = e.substitute(&[(x.clone(), Expr::constant(1.0)), (y.clone(), Expr::constant(3.0))]);
    assert_eq!(c.as_constant(), Some(7.0));
    assert!(e.depends_on(&y));
    assert!(!sin(&x).depends_on(&y));
    assert_eq!((sin(Expr::symbol("b")) * Expr::symbol("a") + Expr::symbol("b")).free_symbols(), ["a", "b"]);
}

#[test]
fn eval_reports_unbound_symbols() {
    let e = x() + Expr::symbol("mystery");
    let r = e.eval(&|n: &str| (n == "x").then_some(1.0));
    assert_eq!(r, Err(EvalError::UnboundSymbol { name: "mystery".into() }));
    assert_eq!(r.unwrap_err().to_string(), "unbound symbol `mystery`");
}

#[test]
fn ieee_semantics() {
    let x = x();
    assert!(at(&ln(&x), -1.0, 0.0).is_nan());
    assert_eq!(at(&ln(&x), 0.0, 0.0), f64::NEG_INFINITY);
    assert!(at(&sqrt(&x), -1.0, 0.0).is_nan());
    assert_eq!(at(&(1.0 / &x), 0.0, 0.0), f64::INFINITY);
}

/// Central difference of `e` w.r.t. variable `k` at `p` with step `h`.
fn central_difference(e: &Expr, p: &[f64; 3], k: usize, h: f64) -> f64 {
    let (mut a, mut b) = (*p, *p);
    a[k] += h;
    b[k] -= h;
    (eval_at(e, &a) - eval_at(e, &b)) / (2.0 * h)
}

/// Deterministic proptest configuration (fixed seed, no regression files).
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        max_global_rejects: 100_000,
        rng_seed: RngSeed::Fixed(0x5eed_0003),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Every derivative of a random expression matches central differences (steps h and h/2
/// must agree to 1e-4 first: points near kinks or poles, or with non-finite values, are
/// skipped).
/// At least 80 % of the (expression, point, variable) triples must be compared.
#[test]
fn derivatives_match_central_differences() {
    let compared = AtomicUsize::new(0);
    let total = AtomicUsize::new(0);
    let strategy = (arb_expr(nice_constant(), true), prop::array::uniform3(-2.0f64..2.0));
    TestRunner::new(config(600))
        .run(&strategy, |(e, p)| {
            for (k, v) in vars().iter().enumerate() {
                total.fetch_add(1, Ordering::Relaxed);
                let f0 = eval_at(&e, &p);
                let h = 1e-4 * (1.0 + p[k].abs());
                let (fd1, fd2) = (central_difference(&e, &p, k, h), central_difference(&e, &p, k, h / 2.0));
                let scale = 1.0 + fd2.abs();
                if !(f0.is_finite() && f0.abs() < 1e6 && fd1.is_finite() && fd2.is_finite())
                    || (fd1 - fd2).abs() > 1e-4 * scale
                {
                    continue; // near a kink or a pole
                }
                compared.fetch_add(1, Ordering::Relaxed);
                let de = e.diff(v);
                let d = eval_at(&de, &p);
                // Richardson extrapolation (O(h^4)); its error is far below |fd1 - fd2|
                // (about 3x the truncation error of fd2), plus rounding ~ eps |f| / h.
                let fd = (4.0 * fd2 - fd1) / 3.0;
                let tol = (fd1 - fd2).abs() + 1e-6 * scale + 1e-14 * f0.abs() / h;
                prop_assert!(
                    (d - fd).abs() <= tol,
                    "d/d{} of {} at {:?}: symbolic {} vs FD {} (derivative {})", v, e, p, d, fd, de
                );
            }
            Ok(())
        })
        .unwrap();
    let (c, t) = (compared.into_inner(), total.into_inner());
    assert!(c * 10 >= t * 8, "only {c} of {t} derivatives compared");
}

/// The Hessian is symmetric, and `H[j][i]` (computed as d/dx_j of d/dx_i) equals d/dx_i of
/// d/dx_j in value.
#[test]
fn hessian_mixed_partials_agree() {
    let compared = AtomicUsize::new(0);
    let strategy = (arb_expr(nice_constant(), true), prop::array::uniform3(-2.0f64..2.0));
    TestRunner::new(config(300))
        .run(&strategy, |(e, p)| {
            let vs = vars();
            let h = hessian(&e, &vs);
            for i in 0..3 {
                for j in 0..3 {
                    prop_assert_eq!(&h[i][j], &h[j][i]);
                    let hij = eval_at(&h[i][j], &p);
                    let other = eval_at(&e.diff(&vs[j]).diff(&vs[i]), &p);
                    if !(hij.is_finite() && other.is_finite() && hij.abs() < 1e8) {
                        continue;
                    }
                    compared.fetch_add(1, Ordering::Relaxed);
                    prop_assert!((hij - other).abs() <= 1e-9 * (1.0 + hij.abs()),
                        "H[{}][{}] of {}: {} vs {}", i, j, e, hij, other);
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(compared.into_inner() > 2000);
}

/// `Iterator::sum` builds a balanced tree, so a 50 000-term sum has depth 16 and every
/// recursive pass (diff, print, drop) stays shallow; its derivative folds to the constant
/// sum of the coefficients, n (n - 1) / 2 + 1.5 n.
#[test]
fn long_sums_are_balanced() {
    let x = x();
    let n = 50_000usize;
    let e: Expr = (0..n).map(|k| &x * (k as f64 + 1.5)).sum();
    let nf = n as f64;
    assert_eq!(e.diff(&x).as_constant(), Some(nf * (nf - 1.0) / 2.0 + 1.5 * nf));
    assert_eq!(e.dag_size(), 3 * n); // n constants, n products, n - 1 sums, and x
    fn depth(e: &Expr) -> usize {
        1 + e.node().children().into_iter().map(depth).max().unwrap_or(0)
    }
    assert_eq!(depth(&e), 1 + 16 + 1); // sums (ceil(log2 50000) = 16 levels), product, leaf
    assert!(e.to_string().len() > n);
    let empty: Expr = std::iter::empty().sum();
    assert_eq!(empty, Expr::zero());
    let p: Expr = [x.clone(), Expr::constant(2.0), x.clone()].into_iter().product();
    assert_eq!(p, &x * 2.0 * &x);
}
