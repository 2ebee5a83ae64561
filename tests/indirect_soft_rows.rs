//! Soft mixed rows (`MixedConstraint::softness`, `StateConstraintMethod::with_softness`):
//! the control law enforces `h - rho mu <= 0`, `mu >= 0`, `mu (h - rho mu) = 0`, the KKT
//! conditions of `min H + max(h, 0)^2 / (2 rho)`.
//!
//! Problem (as tests/indirect_degenerate.rs): x1' = u1, x2' = u2, L = |u|^2 / 2, so with the
//! costates lambda = (-3, -3) the pointwise problem is `min |u - (3, 3)|^2 / 2` subject to
//! `u1 <= 1`, `u2 <= 1` and the row `h = u1 + 2 u2 - b`, which passes through the box
//! vertex (1, 1) at b = 3: three active rows for two controls, as where the FDA row of the
//! two-link arm meets its torque corner.
//!
//! Closed form (by hand from the KKT conditions):
//! - hard row: for b > 3 the vertex with mu_h = 0; for b < 3 (near 3) u = (1, (b - 1)/2)
//!   with mu_h = (3 - u2)/2 -> 1 as b -> 3-. The multiplier jumps by 1 at b = 3.
//! - soft row, rho > 0: for b >= 3 - rho the vertex with mu_h = max(3 - b, 0)/rho
//!   (mu_u2 = 2 - 2 mu_h >= 0); for b < 3 - rho, u1 = 1 and
//!   u2 = (3 rho - 2 + 2 b)/(rho + 4), mu_h = (3 - u2)/2. Continuous in b (Lipschitz 1/rho).

use pontryagin::bvp::BvpProblem;
use pontryagin::expr::Expr;
use pontryagin::indirect::{Indirect, SolveSettings};
use pontryagin::ocp::{Inequality, Ocp};

/// The law with row `u1 + 2 u2 - b` of softness `rho`.
fn law(b: f64, rho: Expr) -> Indirect {
    law_with_x(b, rho, 0.0)
}

/// The law with row `u1 + 2 u2 + a x1 - b` (at x1 = 0 the same pointwise problem; with
/// `a != 0` the row depends on the state, so the costate lambda1' = -a mu does too).
fn law_with_x(b: f64, rho: Expr, a: f64) -> Indirect {
    let mut p = Ocp::builder("soft row at a vertex");
    let x1 = p.state("x1");
    let x2 = p.state("x2");
    let u1 = p.control("u1");
    let u2 = p.control("u2");
    p.upper_bound(&u1, 1.0).upper_bound(&u2, 1.0);
    p.initial(&x1, 0.0).initial(&x2, 0.0);
    p.dynamics(&x1, u1.clone());
    p.dynamics(&x2, u2.clone());
    p.running_cost(0.5 * (u1.powi(2) + u2.powi(2)));
    p.soft_mixed_constraint("h", Inequality { g: u1 + 2.0 * u2 + a * x1.clone() - b }, rho);
    Indirect::from_ocp(&p.build().unwrap(), &SolveSettings::default()).unwrap()
}

/// Costates giving the unconstrained minimum u = (3, 3).
const Y: [f64; 4] = [0.0, 0.0, -3.0, -3.0];

/// Row order of the law: u1 <= 1, u2 <= 1, h.
const H: usize = 2;

/// The closed form of the soft law: `(u, mu_h)`.
fn soft_closed_form(b: f64, rho: f64) -> ([f64; 2], f64) {
    if b >= 3.0 - rho {
        ([1.0, 1.0], (3.0 - b).max(0.0) / rho)
    } else {
        let u2 = (3.0 * rho - 2.0 + 2.0 * b) / (rho + 4.0);
        ([1.0, u2], (3.0 - u2) / 2.0)
    }
}

#[test]
fn soft_row_matches_the_penalty_closed_form() {
    let rho = 0.01;
    for b in [3.5, 3.001, 3.0, 2.9995, 2.995, 2.99, 2.98, 2.5] {
        let ind = law(b, Expr::constant(rho));
        let pt = ind.bvp.solve_view().point(0.5, &Y, &[]).unwrap();
        let (u, mu) = soft_closed_form(b, rho);
        for k in 0..2 {
            assert!((pt.u[k] - u[k]).abs() < 1e-12, "b = {b}: u = {:?}, expected {u:?}", pt.u);
        }
        assert!((pt.mu_rows[H] - mu).abs() < 1e-10, "b = {b}: mu_h = {}, expected {mu}", pt.mu_rows[H]);
        // The row exceeds 0 by exactly rho mu where it is active.
        let h = pt.u[0] + 2.0 * pt.u[1] - b;
        assert!((h.max(0.0) - rho * pt.mu_rows[H]).abs() < 1e-12, "b = {b}: h = {h}, rho mu = {}", rho * pt.mu_rows[H]);
        assert!(pt.mu_rows.iter().all(|&m| m >= 0.0), "b = {b}: {:?}", pt.mu_rows);
    }
}

/// Across the vertex (b through 3) the hard row's multiplier jumps by 1; the soft row's
/// changes by at most `delta_b / rho` between neighbouring b.
#[test]
fn soft_multiplier_is_continuous_where_the_hard_one_jumps() {
    let mu_at = |b: f64, rho: f64| law(b, Expr::constant(rho)).bvp.solve_view().point(0.5, &Y, &[]).unwrap().mu_rows[H];
    let jump = mu_at(3.0 - 1e-9, 0.0) - mu_at(3.0 + 1e-9, 0.0);
    assert!((jump - 1.0).abs() < 1e-6, "hard jump {jump}");
    let rho = 0.01;
    let db = 1e-4;
    let mut prev = mu_at(3.0 + 5.0 * db, rho);
    for i in -4..=200 {
        let b = 3.0 - f64::from(i) * db;
        let mu = mu_at(b, rho);
        assert!((mu - prev).abs() <= db / rho * (1.0 + 1e-9), "b = {b}: mu {prev} -> {mu}");
        prev = mu;
    }
    // ... and reaches the hard branch's value once b < 3 - rho.
    assert!((prev - soft_closed_form(3.0 - 200.0 * db, rho).1).abs() < 1e-10);
}

/// The analytic BVP Jacobian (implicit function theorem on the KKT system with the
/// `-rho` block) against central differences of the right-hand side, at points with the
/// soft row active beside one box (b = 2.9) and at the vertex (b = 2.998), with the row
/// `u1 + 2 u2 + x1 - b`: F = (u1, u2, -mu, 0), so dmu/dz enters through F_mu and h_x.
#[test]
fn soft_row_jacobian_matches_finite_differences() {
    for b in [2.9, 2.998] {
        let ind = law_with_x(b, Expr::constant(0.01), 1.0);
        let bvp = &ind.bvp.solve_view();
        let (mut jy, mut jp) = ([0.0; 16], [0.0; 0]);
        assert!(bvp.rhs_jac(0.5, 0, &Y, &[], &mut jy, &mut jp));
        let d = 1e-6;
        for k in 0..4 {
            let (mut yp, mut ym) = (Y, Y);
            yp[k] += d;
            ym[k] -= d;
            let (mut fp, mut fm) = ([0.0; 4], [0.0; 4]);
            bvp.rhs(0.5, 0, &yp, &[], &mut fp);
            bvp.rhs(0.5, 0, &ym, &[], &mut fm);
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * d);
                assert!((jy[i * 4 + k] - fd).abs() < 1e-7, "b = {b}: dF{i}/dy{k} = {} vs {fd}", jy[i * 4 + k]);
            }
        }
        // Not a trivial Jacobian: mu = max(h, 0)/rho moves with x1 (dF_2/dx1 = -dmu/dx1:
        // -1/rho at the vertex, -1/(rho + 4) on the arc u1 = 1, by the closed form), and on
        // the arc u2 with lambda2 (dF_1/dlambda2 = -rho/(rho + 4)).
        let dmu_dx1 = if b > 2.99 { 1.0 / 0.01 } else { 1.0 / 4.01 };
        assert!((jy[2 * 4] + dmu_dx1).abs() < 1e-6 * dmu_dx1, "b = {b}: dF2/dx1 = {}", jy[2 * 4]);
        if b < 2.99 {
            assert!((jy[4 + 3] + 0.01 / 4.01).abs() < 1e-9, "b = {b}: du2/dlambda2 = {}", jy[4 + 3]);
        }
    }
}

/// A softness that depends on the state is refused with the row's name.
#[test]
fn softness_depending_on_the_state_is_an_error() {
    let mut p = Ocp::builder("bad softness");
    let x1 = p.state("x1");
    let u1 = p.control("u1");
    p.bounds(&u1, -1.0, 1.0).initial(&x1, 0.0);
    p.dynamics(&x1, u1.clone());
    p.running_cost(0.5 * u1.powi(2));
    p.soft_mixed_constraint("speed", Inequality { g: u1 - 0.5 }, 1e-3 * x1.clone());
    let err = p.build().unwrap_err().to_string();
    assert!(err.contains("speed") && err.contains("x1"), "{err}");
}

/// `softness` of a `[[mixed_constraint]]` in a problem file reaches both rows of a two-sided
/// constraint and the derived conditions; a negative one is an error at its place.
#[test]
fn mixed_constraint_softness_from_a_problem_file() {
    use pontryagin::problem_file::{parse_problem, Problem};
    let file = |soft: &str| {
        format!(
            "[ocp]\nname = \"soft\"\ntf = 1.0\n[constants]\nrho = 1e-3\n[states]\nx = {{ initial = 0.0, final = 1.0 }}\n\
             [controls]\nu = {{ lower = -2.0, upper = 2.0 }}\n[dynamics]\nx = \"u\"\n[cost]\nrunning = \"u^2\"\n\
             [[mixed_constraint]]\nname = \"power\"\nconstraint = \"-1 <= u*(1 + x^2) <= 1\"\nsoftness = \"{soft}\"\n"
        )
    };
    let Ok(Problem::Ocp(ocp)) = parse_problem("soft.toml", &file("rho*(2 - c)")) else {
        panic!("the file parses");
    };
    assert_eq!(ocp.mixed_constraints.len(), 2);
    for m in &ocp.mixed_constraints {
        assert_eq!(ocp.eval_value(&m.softness, 1.0).unwrap(), 1e-3, "{}", m.name);
        assert_eq!(ocp.eval_value(&m.softness, 0.0).unwrap(), 2e-3, "{}", m.name);
    }
    let ind = Indirect::from_ocp(&ocp, &SolveSettings::default()).unwrap();
    let soft: Vec<String> = ind.bvp.conditions.softness.iter().map(ToString::to_string).collect();
    assert_eq!(soft.len(), 2);
    assert!(soft.iter().all(|s| s.contains("rho")), "{soft:?}");
    let err = parse_problem("soft.toml", &file("-rho")).unwrap_err().to_string();
    assert!(err.contains("softness") && err.contains("must be >= 0") && err.contains("soft.toml:17:"), "{err}");
}
