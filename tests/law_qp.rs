//! The control law on its own (no BVP): small QPs with known solutions, through
//! `indirect::law` (closed form and active-set method, linear rows, soft rows, bounds that
//! are expressions of parameters, the explicit warm start).

use pontryagin::expr::Expr;
use pontryagin::indirect::law::{ControlLaw, LawProblem, LawSettings, Row, WarmStart};
use pontryagin::indirect::PointDiagnostic;

fn sym(s: &str) -> Expr {
    Expr::symbol(s)
}

fn settings(closed_form: bool) -> LawSettings {
    LawSettings {
        closed_form,
        ..LawSettings::default()
    }
}

/// `(u, mu, active)` of a solve.
type Point = (Vec<f64>, Vec<f64>, Vec<usize>);

/// Solves at the parameter values `params` from a cold start.
fn solve(law: &ControlLaw, params: &[f64]) -> Result<Point, PointDiagnostic> {
    let mut ws = law.workspace();
    let mut warm = WarmStart::new(law);
    ws.inputs_mut()[..params.len()].copy_from_slice(params);
    law.solve(&mut ws, &mut warm, 0.0)?;
    let u: Vec<f64> = law.controls(&ws).collect();
    assert_eq!(warm.u, u, "the warm start is the solution");
    assert_eq!(warm.active, ws.active());
    Ok((u, ws.multipliers().to_vec(), ws.active().to_vec()))
}

/// `min u1^2 + u2^2/2 - 3 u1 + 4 u2` on `-1 <= u1 <= a`, `-2 <= u2 <= 2`: the free minimum
/// (1.5, -4) saturates to (min(a, 1.5), -2); with `a = 1` the multipliers are
/// `mu_hi1 = -H_u1(1) = 1`, `mu_lo2 = H_u2(-2) = 2`.
fn box_qp(closed_form: bool) -> ControlLaw {
    let (u1, u2) = (sym("u1"), sym("u2"));
    let h = u1.powi(2) + 0.5 * u2.powi(2) - 3.0 * u1.clone() + 4.0 * u2.clone();
    let controls = [
        ("u1", Some(Expr::constant(-1.0)), Some(sym("a"))),
        ("u2", Some(Expr::constant(-2.0)), Some(Expr::constant(2.0))),
    ];
    let p = LawProblem::from_hamiltonian(&h, &controls, &[], &[sym("a")]);
    ControlLaw::new(&p, settings(closed_form)).unwrap()
}

#[test]
fn box_qp_saturates_in_closed_form_and_by_active_sets() {
    for closed_form in [true, false] {
        let law = box_qp(closed_form);
        assert_eq!(law.uses_closed_form(), closed_form);
        assert_eq!(
            law.rows,
            vec![
                Row::Lower { control: 0 },
                Row::Upper { control: 0 },
                Row::Lower { control: 1 },
                Row::Upper { control: 1 }
            ]
        );
        let (u, mu, mut active) = solve(&law, &[1.0]).unwrap();
        assert_eq!(u, vec![1.0, -2.0], "closed form {closed_form}");
        for (m, e) in mu.iter().zip([0.0, 1.0, 2.0, 0.0]) {
            assert!((m - e).abs() < 1e-14, "closed form {closed_form}: mu = {mu:?}");
        }
        active.sort_unstable();
        assert_eq!(active, vec![1, 2]);
        // The bound is an expression of the parameter a, evaluated at every solve.
        let (u, mu, _) = solve(&law, &[2.0]).unwrap();
        assert!((u[0] - 1.5).abs() < 1e-14 && u[1] == -2.0, "a = 2: u = {u:?}");
        assert_eq!(mu[1], 0.0);
        let (u, _, _) = solve(&law, &[0.25]).unwrap();
        assert_eq!(u[0], 0.25);
    }
}

/// `min (u1^2 + u2^2)/2 - 2 u1 - 2 u2` s.t. `h = u1 + u2 - 1 <= 0` with softness `rho`:
/// KKT `u_i = 2 - mu`, `h = rho mu` give `mu = 3 / (2 + rho)`, `u_i = 2 - mu` (hard row:
/// the projection (0.5, 0.5) of the free minimum (2, 2), `mu = 1.5`).
fn row_qp(rho: f64) -> ControlLaw {
    let (u1, u2) = (sym("u1"), sym("u2"));
    let h = 0.5 * (u1.powi(2) + u2.powi(2)) - 2.0 * u1.clone() - 2.0 * u2.clone();
    let controls = [("u1", None, None), ("u2", None, None)];
    let rows = [("h", u1 + u2 - 1.0, Expr::constant(rho))];
    let p = LawProblem::from_hamiltonian(&h, &controls, &rows, &[]);
    ControlLaw::new(&p, LawSettings::default()).unwrap()
}

#[test]
fn qp_with_an_active_linear_row() {
    let law = row_qp(0.0);
    assert!(!law.uses_closed_form());
    let (u, mu, active) = solve(&law, &[]).unwrap();
    for v in &u {
        assert!((v - 0.5).abs() < 1e-14, "u = {u:?}");
    }
    assert!((mu[0] - 1.5).abs() < 1e-14, "mu = {mu:?}");
    assert_eq!(active, vec![0]);
}

#[test]
fn soft_row_has_h_equal_rho_mu() {
    for rho in [0.5, 0.1, 2.0] {
        let law = row_qp(rho);
        let (u, mu, active) = solve(&law, &[]).unwrap();
        let expected_mu = 3.0 / (2.0 + rho);
        assert!((mu[0] - expected_mu).abs() < 1e-14, "rho = {rho}: mu = {mu:?}");
        let h = u[0] + u[1] - 1.0;
        assert!((h - rho * mu[0]).abs() < 1e-14, "rho = {rho}: h = {h}, rho mu = {}", rho * mu[0]);
        assert!((u[0] - (2.0 - expected_mu)).abs() < 1e-14);
        assert_eq!(active, vec![0]);
    }
}

#[test]
fn warm_start_is_explicit_and_results_do_not_depend_on_it() {
    let law = row_qp(0.0);
    let mut ws = law.workspace();
    let mut warm = WarmStart::new(&law);
    law.solve(&mut ws, &mut warm, 0.0).unwrap();
    assert_eq!(warm.active, vec![0]);
    let first: Vec<f64> = law.controls(&ws).collect();
    // From the warm start (the active set is already right) and after a reset: the same point.
    law.solve(&mut ws, &mut warm, 0.0).unwrap();
    assert_eq!(law.controls(&ws).collect::<Vec<_>>(), first);
    warm.reset();
    assert!(warm.active.is_empty() && warm.u.iter().all(|&v| v == 0.0));
    law.solve(&mut ws, &mut warm, 0.0).unwrap();
    assert_eq!(law.controls(&ws).collect::<Vec<_>>(), first);
}

#[test]
fn nonconvex_objective_is_diagnosed() {
    let u = sym("u");
    let h = -(u.powi(2)) + u.clone();
    for closed_form in [true, false] {
        let p = LawProblem::from_hamiltonian(&h, &[("u", Some(Expr::constant(-1.0)), Some(Expr::constant(1.0)))], &[], &[]);
        let law = ControlLaw::new(&p, settings(closed_form)).unwrap();
        assert!(matches!(solve(&law, &[]), Err(PointDiagnostic::NonConvex { .. })), "closed form {closed_form}");
    }
}
