//! The pointwise control law where a row to be added is linearly dependent on the active
//! rows (two controls, two box rows and one mixed row near or at a vertex).
//!
//! Problem: x1' = u1, x2' = u2, L = (u1^2 + u2^2)/2, so H = |u|^2/2 + lambda . u and the
//! unconstrained minimum is u = -lambda. With lambda = (-3, -3): u_unc = (3, 3), the
//! pointwise QP is `min |u - (3, 3)|^2 / 2` s.t. `u1 <= 1`, `u2 <= 1`, `h(u) <= 0`.

mod alloc_common;

use alloc_common::count_allocations;

use pontryagin::bvp::BvpProblem;
use pontryagin::expr::Expr;
use pontryagin::indirect::{Indirect, SolveSettings, InfeasiblePolicy, LawSettings};
use pontryagin::ocp::{Inequality, Ocp};

fn law(
    h: impl Fn(&Expr, &Expr) -> Expr,
    lo: f64,
    policy: InfeasiblePolicy,
    enumerate_dependent: bool,
) -> Indirect {
    let mut p = Ocp::builder("degenerate vertex");
    let x1 = p.state("x1");
    let x2 = p.state("x2");
    let u1 = p.control("u1");
    let u2 = p.control("u2");
    for u in [&u1, &u2] {
        p.upper_bound(u, 1.0);
        if lo.is_finite() {
            p.lower_bound(u, lo);
        }
    }
    p.initial(&x1, 0.0).initial(&x2, 0.0);
    p.dynamics(&x1, u1.clone());
    p.dynamics(&x2, u2.clone());
    p.running_cost(0.5 * (u1.powi(2) + u2.powi(2)));
    p.mixed_constraint("h", Inequality { g: h(&u1, &u2) });
    let p = p.build().unwrap();
    let s = SolveSettings {
        law: LawSettings {
            infeasible: policy,
            enumerate_dependent,
            ..Default::default()
        },
        ..Default::default()
    };
    Indirect::from_ocp(&p, &s).unwrap()
}

/// Costates giving the unconstrained minimum u = (3, 3).
const Y: [f64; 4] = [0.0, 0.0, -3.0, -3.0];

/// `||u - (3, 3) + sum_j mu_j grad c_j||_inf` for the rows `u1 <= 1`, `u2 <= 1` and
/// `h = u1 + 2 u2 - b` (index 2), gradients (1, 0), (0, 1), (1, 2).
fn stationarity(u: &[f64], mu: &[f64]) -> f64 {
    let g1 = u[0] - 3.0 + mu[0] + mu[2];
    let g2 = u[1] - 3.0 + mu[1] + 2.0 * mu[2];
    g1.abs().max(g2.abs())
}

/// The feasible set `u1 <= 1, u2 <= 1, u1 + 2 u2 <= b` with `b >= 3`: the minimum of
/// `|u - (3, 3)|^2 / 2` is the box vertex (1, 1) with `mu_u1 = mu_u2 = 2` (h inactive for
/// b > 3, through the vertex for b = 3). For b > 3 the active-set path adds h, then
/// `u1 <= 1` (giving u = (1, (b - 1)/2), beyond `u2 <= 1`), then `u2 <= 1`, which is
/// dependent on the two. With `enumerate_dependent` (the default) the law finds the vertex;
/// without it treats the point as infeasible: u2 = 1.1 for b = 3.2 under the default
/// policy (the box yields), an `Infeasible` diagnostic under `Fail`.
#[test]
fn dependent_row_at_a_feasible_vertex_is_not_infeasible() {
    for b in [3.2, 3.0 + 1e-8, 3.0] {
        for policy in [InfeasiblePolicy::MixedOverBoxes, InfeasiblePolicy::Fail] {
            let ind = law(
                move |u1, u2| u1.clone() + 2.0 * u2.clone() - b,
                f64::NEG_INFINITY,
                policy,
                true,
            );
            let view = ind.bvp.solve_view();
            let pt = view.point(0.5, &Y, &[]).unwrap();
            assert_eq!(pt.u, vec![1.0, 1.0], "b = {b}, {policy:?}");
            assert!(pt.mu_rows.iter().all(|&m| m >= 0.0), "{:?}", pt.mu_rows);
            let res = stationarity(&pt.u, &pt.mu_rows);
            assert!(res < 1e-12, "b = {b}: stationarity {res:e}");
            // Complementarity: the inactive h has no multiplier.
            let h = pt.u[0] + 2.0 * pt.u[1] - b;
            assert!(h <= 0.0 && (pt.mu_rows[2] * h).abs() < 1e-12, "h = {h}");
            // The final active set is independent (two rows for two controls).
            assert!(pt.active.len() <= 2, "{:?}", pt.active);
            if b > 3.0 {
                assert_eq!(pt.mu_rows, vec![2.0, 2.0, 0.0], "b = {b}");
            }
            assert_eq!(view.yielded_points(), 0);
        }
    }
    // Without the enumeration at b = 3.2.
    let h = |u1: &Expr, u2: &Expr| u1.clone() + 2.0 * u2.clone() - 3.2;
    let ind = law(
        h,
        f64::NEG_INFINITY,
        InfeasiblePolicy::MixedOverBoxes,
        false,
    );
    let pt = ind.bvp.solve_view().point(0.5, &Y, &[]).unwrap();
    assert!(
        (pt.u[0] - 1.0).abs() < 1e-12 && (pt.u[1] - 1.1).abs() < 1e-12,
        "{:?}",
        pt.u
    );
    let ind = law(h, f64::NEG_INFINITY, InfeasiblePolicy::Fail, false);
    assert!(matches!(
        ind.bvp.solve_view().point(0.5, &Y, &[]),
        Err(pontryagin::indirect::PointDiagnostic::Infeasible { .. })
    ));
}

/// Truly infeasible: `u1, u2 >= -1` and `h = u1 + u2 + 3 <= 0`. No active set satisfies
/// the KKT conditions, so the policy applies: `Fail` names the rows; `MixedOverBoxes` keeps
/// h (u1 + u2 = -3) and drops the box just added (`u2 >= -1`): u = (-1, -2).
#[test]
fn infeasible_point_still_goes_to_the_policy() {
    let h = |u1: &Expr, u2: &Expr| u1.clone() + u2.clone() + 3.0;
    for enumerate in [true, false] {
        let ind = law(h, -1.0, InfeasiblePolicy::Fail, enumerate);
        match ind.bvp.solve_view().point(0.5, &Y, &[]) {
            Err(pontryagin::indirect::PointDiagnostic::Infeasible { t, constraints }) => {
                assert_eq!(t, 0.5);
                assert!(
                    constraints.iter().any(|c| c.contains("`h`")),
                    "{constraints:?}"
                );
                assert!(
                    constraints.iter().any(|c| c.contains("u2 >= -1")),
                    "{constraints:?}"
                );
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
        let ind = law(h, -1.0, InfeasiblePolicy::MixedOverBoxes, enumerate);
        let view = ind.bvp.solve_view();
        let pt = view.point(0.5, &Y, &[]).unwrap();
        assert!(
            (pt.u[0] + 1.0).abs() < 1e-12 && (pt.u[1] + 2.0).abs() < 1e-12,
            "{:?}",
            pt.u
        );
        assert!(view.yielded_points() >= 1);
        // Rows: u1 >= -1, u1 <= 1, u2 >= -1, u2 <= 1, h. Stationarity with the kept rows:
        // u - (3, 3) - mu_lo1 e1 + mu_h (1, 1) = 0 -> mu_h = 5, mu_lo1 = 1.
        assert!((pt.mu_rows[4] - 5.0).abs() < 1e-12, "{:?}", pt.mu_rows);
        assert!((pt.mu_rows[0] - 1.0).abs() < 1e-12, "{:?}", pt.mu_rows);
    }
}

/// The enumeration (found: the vertex case from the empty warm start; not found: the
/// infeasible case, then the policy) does not allocate in the BVP callbacks.
#[test]
fn enumeration_does_not_allocate() {
    let vertex = law(
        |u1, u2| u1.clone() + 2.0 * u2.clone() - 3.2,
        f64::NEG_INFINITY,
        InfeasiblePolicy::MixedOverBoxes,
        true,
    );
    let infeasible = law(
        |u1, u2| u1.clone() + u2.clone() + 3.0,
        -1.0,
        InfeasiblePolicy::MixedOverBoxes,
        true,
    );
    let (mut dy, mut jy, mut jp) = ([0.0; 4], [0.0; 16], [0.0; 0]);
    let (vertex, infeasible) = (vertex.bvp.solve_view(), infeasible.bvp.solve_view());
    vertex.rhs(0.0, 0, &Y, &[], &mut dy); // warm up
    infeasible.rhs(0.0, 0, &Y, &[], &mut dy);
    let count = count_allocations(|| {
        for k in 0..100 {
            let t = f64::from(k) * 0.01;
            for prob in [&vertex, &infeasible] {
                prob.reset_warm_start();
                prob.rhs(t, 0, &Y, &[], &mut dy);
                assert!(prob.rhs_jac(t, 0, &Y, &[], &mut jy, &mut jp));
            }
            // x1' = u1, x2' = u2 at the vertex (1, 1).
            vertex.reset_warm_start();
            vertex.rhs(t, 0, &Y, &[], &mut dy);
            assert_eq!(&dy[..2], &[1.0, 1.0]);
        }
    });
    assert_eq!(count, 0, "{count} allocations in the callbacks");
}

/// The default law settings enumerate (examples/two_link_tocp_constrained.toml needs it:
/// with a yielding box the torque passed its bound, u2 = 10.02 > 9).
#[test]
fn the_enumeration_is_the_default() {
    assert!(LawSettings::default().enumerate_dependent);
}
