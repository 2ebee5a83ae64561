//! The solver's automatic regularization (issue #15, DESIGN 7.1): zoo problems stated
//! without `[homotopy]` whose Hamiltonian is not strictly convex in the controls, solved as
//! `pontryagin solve FILE` does (default settings, the problem's default schedule), against
//! their references (analytic, or bench/reference/zoo_reference.json's direct value, read
//! here). Tolerances are about 3x the error measured on 2 shared cores (in each test), plus
//! the reference's own error estimate. A file with `[homotopy]`, and a plain problem whose
//! H is strictly convex in u, get no regularization.

mod zoo_common;

use pontryagin::indirect::regularize::{needs_regularization, EPS_FLOOR, EPS_START};
use pontryagin::indirect::{OcpRun, RegularizationEnd, RunStatus};
use zoo_common::{load, solve, zoo_entry};

/// `(value, error estimate)` of `name` in bench/reference/zoo_reference.json.
fn zoo_reference(name: &str) -> (f64, f64) {
    let e = zoo_entry(name);
    (e["value"].as_f64().unwrap(), e["error_estimate"].as_f64().unwrap())
}

/// Solves the zoo file `name`, asserts a converged, regularized run whose cost is within
/// `tol` (relative to `max(1, |J_ref|)`) of `reference`, and returns the run.
fn check_zoo(name: &str, reference: f64, tol: f64) -> OcpRun {
    let ocp = load(&format!("zoo/{name}.toml"));
    assert!(needs_regularization(&ocp), "{name}: H should not count as strictly convex in u");
    let run = solve(&ocp);
    assert_eq!(run.status, RunStatus::Solved, "{name}: {:?}", run.status);
    let sol = run.solution.as_ref().unwrap();
    let err = (sol.cost - reference).abs() / reference.abs().max(1.0);
    assert!(err <= tol, "{name}: J = {} vs {reference}: relative error {err:e} > {tol:e}", sol.cost);
    let reg = run.regularization.as_ref().expect("a regularization report");
    assert_eq!(reg.start, EPS_START);
    let w = reg.final_weight.unwrap();
    assert!((EPS_FLOOR..EPS_START).contains(&w), "{name}: final weight {w}");
    assert!(matches!(reg.end, RegularizationEnd::Settled | RegularizationEnd::Floor));
    // The reported cost leaves the term out; the regularized one adds it back. Each
    // ((u - m)/r)^2 is at most 1 in the box, so R <= eps n_u (tf - t0).
    let r = sol.regularization_integral.unwrap();
    let r_max = w * ocp.controls.len() as f64 * (sol.final_time - sol.initial_time);
    assert!(r > 0.0 && r <= r_max * 1.000_001, "{name}: R = {r} > {r_max}");
    assert_eq!(reg.regularized_cost, Some(sol.cost + r));
    let bias = reg.bias_estimate.unwrap();
    assert!(bias.abs() <= 1e-6, "{name}: bias estimate {bias:e}");
    run
}

#[test]
fn min_time_double_integrator_reaches_the_analytic_time() {
    // tf = 2 sqrt(x0) = 2; measured error 6.7e-11.
    let run = check_zoo("double_integrator_min_time", 2.0, 3e-10);
    let sol = run.solution.as_ref().unwrap();
    assert!((sol.final_time - 2.0).abs() <= 3e-10, "tf = {}", sol.final_time);
    // tf free: pinned at its guess at c = 0, then c -> 1, then the eps decades.
    let reg = run.regularization.as_ref().unwrap();
    assert!(reg.final_time_anchor);
    assert_eq!(reg.schedule.stages[1].parameter.name(), "c");
    // Bang-bang: u = -1 then +1 (within the regularized band around the switch at tf/2).
    let n = sol.t.len();
    assert!(sol.controls[0][0] < -0.99 && sol.controls[n - 1][0] > 0.99);
}

#[test]
fn one_link_min_time_matches_the_direct_reference() {
    // measured error 6.3e-10
    let (j, e) = zoo_reference("one_link_min_time");
    let _ = check_zoo("one_link_min_time", j, 2e-9 + e);
}

#[test]
fn goddard_singular_arc_matches_the_direct_reference() {
    // measured 5.9e-7 from the direct value, whose own error estimate is 7.2e-7.
    let (j, e) = zoo_reference("goddard");
    let _ = check_zoo("goddard", j, 3e-7 + e);
}

#[test]
fn two_link_min_time_matches_the_bang_bang_limit() {
    // docs/robots.md: the eps -> 0 limit of the direct solutions, 1.254467323 (+-1e-6);
    // measured error 1.3e-8.
    let _ = check_zoo("two_link_tocp_plain", 1.254_467_323, 1e-6);
}

#[test]
fn a_file_with_homotopy_gets_no_regularization() {
    // two_link_tocp's H is not strictly convex in u by the symbolic test (its (1 - c + eps)
    // |u|^2 / tf has a curvature depending on tf), but the file designs its own continuation.
    let ocp = load("two_link_tocp.toml");
    assert!(!ocp.is_strictly_convex_in_controls());
    assert!(ocp.homotopy.is_declared());
    assert!(!needs_regularization(&ocp));
}

#[test]
fn a_plain_convex_problem_gets_no_regularization() {
    let ocp = load("zoo/one_link_plain.toml");
    assert!(ocp.is_strictly_convex_in_controls());
    let run = solve(&ocp);
    assert_eq!(run.status, RunStatus::Solved);
    assert!(run.regularization.is_none());
    assert!(run.solution.unwrap().regularization_integral.is_none());
}
