//! Every example file except the two-link ones (tests/robots_indirect.rs) solved by the
//! indirect method as `pontryagin solve FILE` (or `pontryagin bvp FILE`) does, without
//! IPOPT: status, cost against the CasADi + IPOPT optimum of
//! bench/reference/direct_reference.json or abb_reference.json (read here, not copied), the arcs where the
//! constraints are active against the reference's, every control bound and state
//! constraint on a fine grid (the library's report and an independent check on the cubic
//! Hermite interpolant), the boundary values, and the constancy of the Hamiltonian
//! (all these problems are autonomous with fixed tf). Plain BVP files: against their closed
//! forms on a dense grid. The direct method's side is tests/examples_direct.rs.
//!
//! Tolerances on the cost: the BVP tolerance is 1e-6 on the collocation residual, which
//! leaves the cost 4e-10 (one-link unconstrained) to 1.4e-8 (one-link FDA) above the
//! reference optimum (measured below); each test allows about 3-4x its measured error
//! (`indirect_cost_tol` in examples_common), plus the reference's own error estimate (at
//! most 4.5e-10).

#[path = "examples_common/mod.rs"]
mod common;

use std::collections::HashSet;

use common::*;
use pontryagin::ScheduleChoice;
use pontryagin::bvp;
use pontryagin::indirect::scop::{solve_scop, ScopStatus};
use pontryagin::indirect::{solve_ocp, ConstraintKind, SolveSettings, OcpSolution, RunStatus};
use pontryagin::ocp::{Ocp, StateConstraintMethod};

/// Every constraint of the file appears in the library's report, each violated by at most
/// `tol` there and on the independent fine grid, the controls within their bounds at the
/// nodes, the fixed ends met, no failed control-law point. Returns the fine-grid max g.
fn check_feasible(ocp: &Ocp, sol: &OcpSolution, tol: f64) -> Vec<f64> {
    let reported: HashSet<&str> = sol.constraints.iter().map(|c| c.name.as_str()).collect();
    for name in expected_constraint_names(ocp) {
        assert!(reported.contains(name.as_str()), "{}: `{name}` missing from the report {reported:?}", ocp.name);
    }
    for c in &sol.constraints {
        assert!(c.max_violation <= tol, "{}: `{}` violated by {:e} (library fine grid)", ocp.name, c.name, c.max_violation);
    }
    let g = fine_grid_max_g(ocp, sol);
    for (sc, g) in ocp.state_constraints.iter().zip(&g) {
        assert!(*g <= tol, "{}: max g of `{}` = {g:e} on the Hermite fine grid", ocp.name, sc.name);
    }
    let du = node_control_violation(ocp, sol);
    assert!(du <= tol, "{}: control bound violated by {du:e} at a node", ocp.name);
    let dx = boundary_error(ocp, sol);
    assert!(dx <= 1e-9, "{}: fixed end missed by {dx:e}", ocp.name);
    assert_eq!(sol.failed_points, 0, "{}: control law failed at fine-grid points", ocp.name);
    g
}

/// The reference's arcs of `problem` (direct_reference.json `arcs_from_finest_uniform`,
/// labels `ulo`/`uhi` for the control bounds and `g0` for the state constraint) against
/// the active arcs of the library's report for the constraints called `names[label]`.
/// `tol` covers the reference's grid (T/4000) and the arc detection on both sides.
fn check_arcs(sol: &OcpSolution, problem: &str, names: &[(&str, &str)], tol: f64) {
    let json = reference_json();
    let arcs = json[problem]["arcs_from_finest_uniform"].as_array().unwrap();
    for &(label, name) in names {
        let expected: Vec<(f64, f64)> = arcs
            .iter()
            .filter(|a| a[0] == label)
            .map(|a| (a[1].as_f64().unwrap(), a[2].as_f64().unwrap()))
            .collect();
        let got = &sol.constraint(name).unwrap_or_else(|| panic!("no constraint `{name}`")).active_arcs;
        eprintln!("{problem} {label} ({name}): reference {expected:?}, indirect {got:?}");
        assert_eq!(got.len(), expected.len(), "{problem}: `{name}` active on {got:?}, reference {expected:?}");
        for (g, e) in got.iter().zip(&expected) {
            assert!(
                (g.0 - e.0).abs() <= tol && (g.1 - e.1).abs() <= tol,
                "{problem}: `{name}` active on {g:?}, reference {e:?}"
            );
        }
    }
}

fn solved(file: &str) -> (Ocp, OcpSolution) {
    let ocp = load_ocp(file);
    let run = solve_like_cli(&ocp);
    assert_eq!(run.status, RunStatus::Solved, "{file}: {:?}", run.status);
    let sol = run.solution.unwrap();
    assert_eq!(sol.c, 1.0, "{file}: the solution must be the real problem's");
    eprintln!(
        "{file}: J = {:.13}, {} nodes, {} steps, H spread {:.2e}, max violation {:.2e}",
        sol.cost,
        sol.nodes,
        run.steps.len(),
        hamiltonian_spread(&sol),
        sol.max_violation()
    );
    (ocp, sol)
}

fn check_cost(file: &str, cost: f64, problem: &str, tol: f64) {
    let (best, err) = reference_best(problem);
    eprintln!("{file}: J - J*({problem}) = {:.3e} (reference error {err:.1e})", cost - best);
    assert!((cost - best).abs() <= tol + err, "{file}: J = {cost}, reference {problem} {best} (tol {tol:e})");
}

/// H is constant along the extremal: `max H - min H` relative to `1 + |H|`. Measured
/// (absolute): one_link 2.0e-9, one_link_unconstrained 2.9e-10, van_der_pol 2.5e-9,
/// van_der_pol_unconstrained 1.3e-8 (at the BVP tolerance); the tests allow 1e-7.
fn check_hamiltonian(file: &str, sol: &OcpSolution, tol: f64) {
    let spread = hamiltonian_spread(sol) / (1.0 + sol.hamiltonian[0].abs());
    assert!(spread <= tol, "{file}: H varies by {spread:e} (relative)");
}

/// examples/one_link.toml (x2 <= 0.4 by FDA, dt = 0.001): measured J - J*(one_link_fda) =
/// 1.4e-8, max(x2) - 0.4 = 4.9e-12, H spread 1e-7 relative.
#[test]
fn one_link() {
    let (ocp, sol) = solved("one_link.toml");
    check_cost("one_link.toml", sol.cost, "one_link_fda", indirect_cost_tol("one_link.toml"));
    // The FDA solution is feasible for the true state constraint, so it cannot beat the
    // true optimum (by more than its tiny violation).
    let (truth, _) = reference_best("one_link");
    assert!(sol.cost > truth, "J = {} below the true optimum {truth}", sol.cost);
    let g = check_feasible(&ocp, &sol, 1e-9);
    assert!(g[0] > -1e-9, "the speed limit must be reached: max g = {}", g[0]);
    check_arcs(&sol, "one_link_fda", &[("g0", "speed"), ("ulo", "u >= -10"), ("uhi", "u <= 10")], 3e-3);
    check_hamiltonian("one_link.toml", &sol, 1e-7);
}

/// examples/one_link_unconstrained.toml: measured J - J* = 4.4e-10; |u| < 10 throughout.
#[test]
fn one_link_unconstrained() {
    let (ocp, sol) = solved("one_link_unconstrained.toml");
    check_cost("one_link_unconstrained.toml", sol.cost, "one_link_unconstrained", indirect_cost_tol("one_link_unconstrained.toml"));
    check_feasible(&ocp, &sol, 1e-12);
    check_arcs(&sol, "one_link_unconstrained", &[("ulo", "u >= -10"), ("uhi", "u <= 10")], 3e-3);
    check_hamiltonian("one_link_unconstrained.toml", &sol, 1e-7);
}

/// examples/van_der_pol.toml (x1 >= -0.4 by FDA; c, then dt 0.1 -> 0.001): measured
/// J - J*(van_der_pol_fda) = 4.7e-9.
#[test]
fn van_der_pol() {
    let (ocp, sol) = solved("van_der_pol.toml");
    check_cost("van_der_pol.toml", sol.cost, "van_der_pol_fda", indirect_cost_tol("van_der_pol.toml"));
    let (truth, _) = reference_best("van_der_pol");
    assert!(sol.cost > truth, "J = {} below the true optimum {truth}", sol.cost);
    let g = check_feasible(&ocp, &sol, 1e-9);
    assert!(g[0] > -1e-9, "the floor must be reached: max g = {}", g[0]);
    check_arcs(&sol, "van_der_pol_fda", &[("g0", "floor"), ("ulo", "u >= -0.3"), ("uhi", "u <= 1")], 3e-3);
    check_hamiltonian("van_der_pol.toml", &sol, 1e-7);
    // Free x(5): transversality lambda(5) = 0.
    let last = sol.costates.last().unwrap();
    assert!(last.iter().all(|l| l.abs() < 1e-9), "lambda(5) = {last:?}");
}

/// examples/van_der_pol_unconstrained.toml: measured J - J* = 5.6e-9; u on both bounds.
#[test]
fn van_der_pol_unconstrained() {
    let (ocp, sol) = solved("van_der_pol_unconstrained.toml");
    check_cost("van_der_pol_unconstrained.toml", sol.cost, "van_der_pol_unconstrained", indirect_cost_tol("van_der_pol_unconstrained.toml"));
    check_feasible(&ocp, &sol, 1e-12);
    check_arcs(&sol, "van_der_pol_unconstrained", &[("ulo", "u >= -0.3"), ("uhi", "u <= 1")], 3e-3);
    check_hamiltonian("van_der_pol_unconstrained.toml", &sol, 1e-7);
    let last = sol.costates.last().unwrap();
    assert!(last.iter().all(|l| l.abs() < 1e-9), "lambda(5) = {last:?}");
}

/// examples/one_link_penalty.toml (x2 <= 0.4 by exp((x2 - 0.4)/(1 - c + eps)) in L,
/// eps = 1e-3, paper eq 33). The expected behaviour of the penalty (the paper's Fig. 6):
/// the solution stays strictly inside the bound, where the penalty's pull
/// (1/eps) exp(g/eps) balances the would-be multiplier, so g ~ eps ln(eps mu), a few eps
/// below 0 (measured max g = -2.85e-3 = -2.85 eps); its price is an offset of the
/// problem's own cost above the true optimum (measured +0.0617 after removing the penalty
/// integral, itself 0.0191). A feasible trajectory cannot beat the optimum: the offset is
/// positive whatever eps.
#[test]
fn one_link_penalty() {
    let (ocp, sol) = solved("one_link_penalty.toml");
    let StateConstraintMethod::Penalty { eps } = &ocp.state_constraints[0].method else {
        panic!("one_link_penalty.toml: the speed limit must use method = \"penalty\"");
    };
    let eps = ocp.eval_value(eps, 1.0).unwrap();
    let g = check_feasible(&ocp, &sol, 0.0);
    eprintln!("penalty: max g = {:.4e} = {:.3} eps", g[0], g[0] / eps);
    assert!(g[0] < -2.0 * eps && g[0] > -4.0 * eps, "max g = {} (eps = {eps})", g[0]);
    // The reported cost is the problem's own, without the penalty exp(g/(1 - c + eps)) at
    // c = 1 that the BVP's L includes; the penalty integral (computed here on the Hermite
    // interpolant) is reported beside it.
    let speed = &ocp.state_constraints[0].g;
    let penalty = fine_grid_integral(&ocp, &sol, &|t, x| (eval(&ocp, speed, t, x, &[], &[]) / eps).exp());
    let reported = sol.penalty_integral.expect("a penalty constraint");
    assert!((reported - penalty).abs() < 1e-6, "penalty integral {reported} vs {penalty} here");
    let own_cost = sol.cost;
    let (truth, _) = reference_best("one_link");
    eprintln!("penalty integral {penalty:.5e}; J - P - J*(one_link) = {:.5e}", own_cost - truth);
    assert!((penalty - 0.0191).abs() < 5e-4, "penalty integral {penalty}");
    let offset = own_cost - truth;
    assert!(offset > 0.055 && offset < 0.07, "J - P - J* = {offset}");
    check_hamiltonian("one_link_penalty.toml", &sol, 1e-7);
}

/// examples/one_link_scop.toml (x2 <= 0.4 by SCOP): `pontryagin solve` sends a file with
/// `method = "scop"` to `solve_scop` (src/cli/solve.rs, default tolerance 1e-3, as here);
/// `solve_ocp` itself refuses it and names the SCOP solver. Expected behaviour: feasible to tol after a few iterations,
/// the violation falling each time; between its interior points the solution bulges over
/// the bound (so max g > 0); and its cost lies below the true optimum, by less than the
/// bulges allow: every point lies on the optimum's constrained arc, so the optimum is
/// admissible for the point-constrained problem (measured 5 iterations, 24 points,
/// max g = 7.4e-4, J - J* = -3.28e-3; the window below is +-10 % of that, so a change of
/// SCOP's points or tolerance shows).
#[test]
fn one_link_scop() {
    let ocp = load_ocp("one_link_scop.toml");
    let err = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap_err();
    assert!(err.to_string().contains("solve_scop"), "{err}");
    let settings = SolveSettings::default();
    let run = solve_scop(&ocp, &settings, &ScheduleChoice::ProblemDefault).unwrap();
    eprintln!(
        "scop: {:?}, {} iterations, {} points, violation {:?}",
        run.status,
        run.iterations.len(),
        run.points.len(),
        run.violation_history
    );
    assert_eq!(run.status, ScopStatus::Feasible);
    let h = &run.violation_history;
    assert!(h.windows(2).all(|w| w[1] < w[0]), "violation must fall: {h:?}");
    assert!(run.iterations.len() >= 2 && run.iterations.len() <= 10, "{} iterations", run.iterations.len());
    let sol = run.solution.as_ref().unwrap();
    assert_eq!(sol.c, 1.0);
    // The independent fine-grid check of the final solution.
    let g = fine_grid_max_g(&ocp, sol);
    eprintln!("scop: max g on the Hermite fine grid {:.3e}, library {:.3e}", g[0], run.max_violation());
    assert!(g[0] <= settings.scop.tol && g[0] > 0.1 * settings.scop.tol, "max g = {}", g[0]);
    assert!((g[0] - run.max_violation()).abs() < 1e-4, "fine grids disagree: {} vs {}", g[0], run.max_violation());
    assert!(node_control_violation(&ocp, sol) <= 0.0 && boundary_error(&ocp, sol) < 1e-9);
    let (truth, _) = reference_best("one_link");
    let dj = sol.cost - truth;
    eprintln!("scop: J - J*(one_link) = {dj:.4e}");
    assert!(dj < -3.0e-3 && dj > -3.6e-3, "J - J* = {dj}");
}

/// examples/abb_irb6400.toml (effort-optimal, torque bounds only), the cost against
/// bench/reference/abb_reference.json; the unconstrained yaw exceeds the 100 deg/s the
/// constrained file imposes.
#[test]
fn abb_irb6400() {
    let (ocp, sol) = solved("abb_irb6400.toml");
    check_cost("abb_irb6400.toml", sol.cost, "abb_irb6400", indirect_cost_tol("abb_irb6400.toml"));
    check_feasible(&ocp, &sol, 1e-12);
    check_hamiltonian("abb_irb6400.toml", &sol, 1e-7);
    let w1 = ocp.states.iter().position(|s| s.name == "w1").unwrap();
    let peak = sol.states.iter().map(|x| x[w1].abs()).fold(0.0, f64::max);
    eprintln!("abb: peak |w1| = {:.3} deg/s", peak.to_degrees());
    assert!(peak > 1.2 * ocp.constant_value("wmax").unwrap_or(100f64.to_radians()), "peak |w1| = {peak}");
}

/// examples/abb_irb6400_constrained.toml (|w_i| <= 100 deg/s by FDA): the cost against the
/// FDA problem of abb_reference.json; the yaw runs on the limit on one arc, and the limit
/// costs (measured +5.4 %).
#[test]
fn abb_irb6400_constrained() {
    let (ocp, sol) = solved("abb_irb6400_constrained.toml");
    let file = "abb_irb6400_constrained.toml";
    check_cost(file, sol.cost, "abb_irb6400_fda", indirect_cost_tol(file));
    let g = check_feasible(&ocp, &sol, 1e-9);
    check_hamiltonian("abb_irb6400_constrained.toml", &sol, 1e-7);
    let active: Vec<(&str, usize)> = sol
        .constraints
        .iter()
        .filter(|c| c.kind == ConstraintKind::State && !c.active_arcs.is_empty())
        .map(|c| (c.name.as_str(), c.active_arcs.len()))
        .collect();
    eprintln!("abb constrained: max g {g:?}, active {active:?}");
    assert_eq!(active.len(), 1, "exactly one speed limit is active: {active:?}");
    let unconstrained = solve_like_cli(&load_ocp("abb_irb6400.toml")).solution.unwrap();
    let ratio = sol.cost / unconstrained.cost;
    eprintln!("abb: cost ratio constrained / unconstrained {ratio:.5}");
    assert!(ratio > 1.04 && ratio < 1.07, "ratio {ratio}");
}

/// erf by its Maclaurin series in the all-positive form of Abramowitz and Stegun 7.1.6,
/// erf x = 2/sqrt(pi) exp(-x^2) sum_n 2^n x^(2n+1) / (1 3 ... (2n+1)); 1 beyond x = 6
/// (1 - erf 6 < 2.2e-17).
fn erf(x: f64) -> f64 {
    if x < 0.0 {
        return -erf(-x);
    }
    if x > 6.0 {
        return 1.0;
    }
    let (mut term, mut sum, mut n) = (x, x, 0.0);
    while term > 1e-17 * sum {
        n += 1.0;
        term *= 2.0 * x * x / (2.0 * n + 1.0);
        sum += term;
    }
    2.0 / std::f64::consts::PI.sqrt() * (-x * x).exp() * sum
}

/// Solves a plain BVP file as `pontryagin bvp` does and returns the largest error of the
/// first variable against `exact` on a dense grid (20 points per mesh interval of the
/// solver's cubic interpolant), and the solution.
fn bvp_dense_error(file: &str, exact: &dyn Fn(f64) -> f64) -> (f64, bvp::BvpSolution) {
    let f = load_bvp(file);
    let sol = bvp::solve(&f.model, &f.model.initial_guess(), &f.settings, None).unwrap();
    assert!(sol.status.is_converged(), "{file}: {:?}", sol.status);
    let mut worst: f64 = 0.0;
    for w in sol.mesh.windows(2) {
        for j in 0..20 {
            let t = w[0] + (w[1] - w[0]) * j as f64 / 20.0;
            worst = worst.max((sol.eval(t)[0] - exact(t)).abs());
        }
    }
    eprintln!("{file}: {} nodes, dense max error {worst:.2e}", sol.n_nodes());
    (worst, sol)
}

/// examples/bvp_shock.toml: y = erf(t / sqrt(2 eps)) / erf(1 / sqrt(2 eps)), eps from the file.
#[test]
fn bvp_shock_dense_output_matches_erf() {
    let eps = load_bvp("bvp_shock.toml").model.constants.iter().find(|c| c.name == "eps").unwrap().value;
    let s = (2.0 * eps).sqrt();
    let (err, _) = bvp_dense_error("bvp_shock.toml", &|t| erf(t / s) / erf(1.0 / s));
    assert!(err < 1e-6, "max error {err:e}");
}

/// examples/bvp_bratu.toml: the lower solution y = -2 ln(cosh((t - 1/2) theta/2) /
/// cosh(theta/4)), theta the smaller root of theta = sqrt(2 lambda) cosh(theta/4).
#[test]
fn bvp_bratu_dense_output_matches_closed_form() {
    let lambda = load_bvp("bvp_bratu.toml").model.constants.iter().find(|c| c.name == "lambda").unwrap().value;
    let mut th: f64 = 1.0; // Newton from below converges to the smaller root
    for _ in 0..60 {
        let f = th - (2.0 * lambda).sqrt() * (th / 4.0).cosh();
        th -= f / (1.0 - (2.0 * lambda).sqrt() * (th / 4.0).sinh() / 4.0);
    }
    let (err, _) = bvp_dense_error("bvp_bratu.toml", &|t| -2.0 * (((t - 0.5) * th / 2.0).cosh() / (th / 4.0).cosh()).ln());
    assert!(err < 1e-8, "max error {err:e}");
}

/// examples/bvp_eigenvalue.toml: the first eigenvalue k = pi and its eigenfunction, scaled
/// by y'(0) = k: y = sin(pi t).
#[test]
fn bvp_eigenvalue_and_eigenfunction() {
    let pi = std::f64::consts::PI;
    let (err, sol) = bvp_dense_error("bvp_eigenvalue.toml", &|t| (pi * t).sin());
    eprintln!("k - pi = {:.2e}", sol.p[0] - pi);
    assert!((sol.p[0] - pi).abs() < 1e-8, "k = {}", sol.p[0]);
    assert!(err < 1e-8, "max |y - sin(pi t)| = {err:e}");
}

/// The two-link files are tested by the indirect method in tests/robots_indirect.rs.
const COVERED_BY_ROBOTS_INDIRECT: [&str; 4] = [
    "two_link_tocp.toml",
    "two_link_tocp_constrained.toml",
    "two_link_tocp_b.toml",
    "two_link_tocp_b_constrained.toml",
];

/// Every examples/*.toml is named, as a string literal `"file.toml"`, in some test file
/// (tests/*.rs and the helper folders), so a new example without a test fails; the
/// two-link files must be named in tests/robots_indirect.rs. Only the top level of
/// examples/ is scanned: the problem zoo in examples/zoo/ (plain statements without a
/// `[homotopy]` table, most of which do not solve today) gets its own test with the
/// automatic continuation strategy of issue #15.
#[test]
fn every_example_file_has_a_test() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut sources: Vec<(String, String)> = Vec::new();
    let mut dirs = vec![root.join("tests")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                sources.push((rel, std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
    let mut missing = Vec::new();
    let mut examples = 0;
    for entry in std::fs::read_dir(root.join("examples")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if !name.ends_with(".toml") {
            continue;
        }
        examples += 1;
        let quoted = format!("\"{name}\"");
        let covered = if COVERED_BY_ROBOTS_INDIRECT.contains(&name.as_str()) {
            sources.iter().any(|(path, text)| path == "tests/robots_indirect.rs" && text.contains(&quoted))
        } else {
            sources.iter().any(|(path, text)| path != "tests/examples_indirect.rs" && text.contains(&quoted))
                || this_file_tests(&sources, &name)
        };
        if !covered {
            missing.push(name);
        }
    }
    assert!(examples >= 15, "examples/ holds only {examples} .toml files");
    assert!(missing.is_empty(), "examples without a test naming them: {missing:?}");
}

/// Whether this file has a test that loads `name` (a `solved("name")`,
/// `load_ocp("name")`, `load_bvp("name")` or `bvp_dense_error("name", ...)` call).
fn this_file_tests(sources: &[(String, String)], name: &str) -> bool {
    let text = &sources.iter().find(|(p, _)| p == "tests/examples_indirect.rs").unwrap().1;
    ["solved", "load_ocp", "load_bvp", "bvp_dense_error"].iter().any(|f| text.contains(&format!("{f}(\"{name}\"")))
}
