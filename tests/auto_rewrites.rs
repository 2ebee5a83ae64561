//! The solver's exact rewrites of problems stated without `[homotopy]` (issue #15,
//! `Ocp::prepare_plain`): the `abs(u)` split and the relaxation of a degenerate end value,
//! solved as `pontryagin solve FILE` does (default settings, the problem's default
//! schedule) against closed forms, with the solution in the stated variables.

mod zoo_common;

use pontryagin::expr::abs;
use pontryagin::indirect::{OcpRun, OcpSolution, RunStatus};
use pontryagin::ocp::{Ocp, PlainRewrite, RelaxedOrigin};
use zoo_common::{load, solve};

/// Asserts a solved run whose cost is within `tol` (relative to `max(1, |J|)`) of
/// `reference` and returns its solution.
fn solved(run: &OcpRun, reference: f64, tol: f64) -> &OcpSolution {
    assert_eq!(run.status, RunStatus::Solved, "{:?}", run.status);
    let sol = run.solution.as_ref().unwrap();
    let err = (sol.cost - reference).abs() / reference.abs().max(1.0);
    assert!(err <= tol, "J = {} vs {reference}: relative error {err:e} > {tol:e}", sol.cost);
    sol
}

#[test]
fn min_fuel_double_integrator_is_bang_off_bang_in_the_stated_control() {
    // J = tf - sqrt(tf^2 - 4 x0) = 3 - sqrt(5), u = -1 on [0, w], 0, +1 on [3 - w, 3],
    // w = (3 - sqrt(5))/2; measured error 6.0e-10.
    let ocp = load("zoo/double_integrator_min_fuel.toml");
    let run = solve(&ocp);
    let sol = solved(&run, 3.0 - 5.0_f64.sqrt(), 1e-5);
    assert!(matches!(&run.rewrites[..], [PlainRewrite::AbsSplit { control, .. }] if control == "u"));
    // The stated control, its box rows and their multipliers; no row of the split parts.
    assert_eq!(sol.control_names, ["u"]);
    let names: Vec<&str> = sol.constraints.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["u <= 1", "u >= -1"]);
    assert_eq!(sol.multiplier_names, ["mu[u <= 1]", "mu[u >= -1]"]);
    assert!(sol.controls.iter().all(|u| u.len() == 1) && sol.multipliers.iter().all(|m| m.len() == 2));
    let w = (3.0 - 5.0_f64.sqrt()) / 2.0;
    // Away from the switches (the regularization smooths them over a band of O(eps)).
    for (t, u) in sol.t.iter().zip(&sol.controls) {
        let expected = if *t < w - 0.01 {
            -1.0
        } else if *t > 3.0 - w + 0.01 {
            1.0
        } else if (w + 0.01..3.0 - w - 0.01).contains(t) {
            0.0
        } else {
            continue;
        };
        assert!((u[0] - expected).abs() <= 1e-3, "u({t}) = {} vs {expected}", u[0]);
    }
    // The box rows are active on [0, w] and [3 - w, 3].
    let arc = |name: &str| sol.constraint(name).unwrap().active_arcs.clone();
    let (lo, hi) = (arc("u >= -1"), arc("u <= 1"));
    assert!(lo.len() == 1 && lo[0].0 == 0.0 && (lo[0].1 - w).abs() <= 1e-3, "{lo:?}");
    assert!(hi.len() == 1 && (hi[0].0 - (3.0 - w)).abs() <= 1e-3 && hi[0].1 == 3.0, "{hi:?}");
}

/// min int (|u| + u^2 / 2) dt, x' = u, x(0) = 0, x(1) = a, u unbounded: by Jensen's
/// inequality the constant u = a is optimal, J = |a| + a^2 / 2.
fn l1_l2(a: f64) -> Ocp {
    let mut b = Ocp::builder("l1_l2");
    let x = b.state("x");
    let u = b.control("u");
    b.dynamics(&x, u.clone());
    b.running_cost(abs(&u) + 0.5 * u.powi(2));
    b.horizon(0.0, 1.0).initial_state([0.0]).final_state([a]);
    b.build().unwrap()
}

#[test]
fn an_l1_cost_on_an_unbounded_control_splits_on_either_side() {
    for a in [1.0, -0.5] {
        let run = solve(&l1_l2(a));
        let sol = solved(&run, a.abs() + 0.5 * a * a, 1e-6);
        assert_eq!(sol.control_names, ["u"]);
        assert!(sol.constraints.is_empty(), "{:?}", sol.constraints);
        for u in &sol.controls {
            assert!((u[0] - a).abs() <= 1e-4, "a = {a}: u = {}", u[0]);
        }
    }
}

#[test]
fn dido_reaches_the_circular_arc_with_the_length_met() {
    // J = -(pi/8 - 1/4), the arc of half-angle pi/4, slope 1 at the ends.
    let ocp = load("zoo/isoperimetric_dido.toml");
    let run = solve(&ocp);
    let sol = solved(&run, -(std::f64::consts::PI / 8.0 - 0.25), 1e-5);
    assert!(matches!(
        &run.rewrites[..],
        [PlainRewrite::RelaxedEnd { origin: RelaxedOrigin::Integral { name, .. }, .. }] if name == "length"
    ));
    // In the stated variables: no relaxation state, no slack; the length met.
    assert_eq!(sol.state_names, ["y"]);
    assert!(sol.param_names.is_empty() && sol.parameters.is_empty());
    let length = sol.constraint("length").unwrap();
    assert!(length.max_violation <= 1e-8, "length violated by {:e}", length.max_violation);
    let (u0, u1) = (sol.controls[0][0], sol.controls[sol.t.len() - 1][0]);
    assert!((u0 - 1.0).abs() <= 1e-3 && (u1 + 1.0).abs() <= 1e-3, "slopes {u0}, {u1}");
}

#[test]
fn the_relaxed_end_condition_is_the_penalty_kkt_condition() {
    // At a fixed rho, the rewritten problem's solution satisfies
    // x(tf) - V = rho^2 lambda_x(tf) (the KKT condition of (x(tf) - V)^2 / (2 rho^2)).
    let stated = load("zoo/isoperimetric_dido.toml");
    let mut p = stated.prepare_plain().unwrap().ocp;
    let rho = 0.5;
    p.constants.iter_mut().find(|k| k.name == "length_relax").unwrap().value = rho;
    p.homotopy.solver_stages.clear();
    let p = p.with_control_regularization(0.1);
    let run = solve(&p);
    assert_eq!(run.status, RunStatus::Solved, "{:?}", run.status);
    let sol = run.solution.as_ref().unwrap();
    let k = sol.state_names.iter().position(|n| n == "int_length").unwrap();
    let (xf, lf) = (sol.states.last().unwrap()[k], sol.costates.last().unwrap()[k]);
    let v = stated.constant_value("L").unwrap();
    assert!(lf.abs() > 1e-3, "the multiplier acts: lambda = {lf}");
    assert!((xf - v - rho * rho * lf).abs() <= 1e-8, "x(tf) - V = {} vs rho^2 lambda = {}", xf - v, rho * rho * lf);
    // The slack is rho lambda.
    let s = sol.parameters[sol.param_names.iter().position(|n| n == "length_slack").unwrap()];
    assert!((s - rho * lf).abs() <= 1e-8, "s = {s}, rho lambda = {}", rho * lf);
}

#[test]
fn a_degenerate_fixed_state_value_is_relaxed_and_met() {
    // max x(1) with x' = u, e' = u^2, e(0) = 0, e(1) = 1: u = 1, J = -1. At u = 0 the
    // end condition e(1) = 1 has no sensitivity (d(u^2)/du = 0).
    let mut b = Ocp::builder("budget");
    let x = b.state("x");
    let e = b.state("e");
    let u = b.control("u");
    b.dynamics(&x, u.clone());
    b.dynamics(&e, u.powi(2));
    b.terminal_cost(-&x);
    b.horizon(0.0, 1.0).initial_state([0.0, 0.0]);
    b.terminal(&e, 1.0);
    let run = solve(&b.build().unwrap());
    let sol = solved(&run, -1.0, 1e-8);
    assert!(matches!(&run.rewrites[..], [PlainRewrite::RelaxedEnd { origin: RelaxedOrigin::FinalValue, state, .. }] if state == "e"));
    assert_eq!(sol.state_names, ["x", "e"]);
    assert!(sol.param_names.is_empty());
    assert!((sol.states.last().unwrap()[1] - 1.0).abs() <= 1e-8);
    for u in &sol.controls {
        assert!((u[0] - 1.0).abs() <= 1e-6, "u = {}", u[0]);
    }
}
