//! Direct collocation of OCPs through IPOPT: analytic references (LQ with its Riccati
//! costate, a minimum-time problem, a parameter with a boundary equation, an integral
//! constraint), derivative checks, and the paper's one-link problem (section 4) with
//! mesh-convergence orders.
#![cfg(feature = "ipopt")]

use approx::assert_relative_eq;
use pontryagin::direct::{
    check_derivatives, DirectSolution, NlpSettings, NlpStatus, Scheme, Transcription,
};
use pontryagin::expr::{sin, Expr};
use pontryagin::test_models::one_link;

/// The one-link problem, with the speed limit `x2 <= 0.4` (FDA, dt = 0.001) or without.
fn one_link_model(constrained: bool) -> pontryagin::ocp::Ocp {
    one_link(constrained.then(|| pontryagin::ocp::StateConstraintMethod::fda(1e-3)))
}
use pontryagin::ocp::{Compare, Ocp};

fn tight() -> NlpSettings {
    NlpSettings { tol: 1e-12, ..NlpSettings::default() }
}

fn solve(ocp: &Ocp, intervals: usize, scheme: Scheme) -> DirectSolution {
    let tr = Transcription::uniform(ocp, intervals, scheme, 1.0).unwrap();
    let sol = tr.solve(&tight()).unwrap();
    assert!(sol.status.is_success(), "{} intervals: {}", intervals, sol.status);
    sol
}

/// Observed order log2((J_N - J_2N) / (J_2N - J_4N)) from three costs on halved meshes.
fn observed_order(j: &[f64]) -> f64 {
    ((j[0] - j[1]) / (j[1] - j[2])).abs().log2()
}

/// LQ: x' = u, J = 1/2 int_0^1 (x^2 + u^2) dt, x(0) = 1, x(1) free. Riccati P' = P^2 - 1,
/// P(1) = 0 gives P = tanh(1 - t), so x = cosh(1 - t)/cosh 1, lambda = P x =
/// sinh(1 - t)/cosh 1, u = -lambda and J* = tanh(1)/2.
fn lq() -> Ocp {
    let mut b = Ocp::builder("lq");
    let x = b.state("x");
    let u = b.control("u");
    b.dynamics(&x, u.clone());
    b.running_cost(0.5 * (x.powi(2) + u.powi(2)));
    b.horizon(0.0, 1.0).initial(&x, 1.0);
    b.build().unwrap()
}

fn lq_costate(t: f64) -> f64 {
    (1.0 - t).sinh() / 1f64.cosh()
}

#[test]
fn transcription_derivatives_match_finite_differences() {
    for scheme in [Scheme::HermiteSimpson, Scheme::Trapezoidal] {
        let ocp = one_link_model(true);
        let tr = Transcription::uniform(&ocp, 4, scheme, 1.0).unwrap();
        let nlp = tr.nlp();
        let (n, m) = (nlp.n_vars(), nlp.n_cons());
        // A deterministic, non-special point and multipliers.
        let x: Vec<f64> = (0..n).map(|k| 0.3 * ((k as f64) * 0.7).sin() + 0.1).collect();
        let lambda: Vec<f64> = (0..m).map(|k| ((k as f64) * 1.3).cos()).collect();
        let c = check_derivatives(nlp, &x, 0.8, &lambda, 1e-6);
        assert!(c.gradient < 1e-7, "{scheme:?} {c:?}");
        assert!(c.jacobian < 1e-7, "{scheme:?} {c:?}");
        assert!(c.hessian.unwrap() < 1e-6, "{scheme:?} {c:?}");
    }
}

/// Every derivative path at once: free tf (time scaling), a parameter, explicit time in
/// the running cost, a mixed constraint, an integral constraint, a terminal cost and a
/// boundary equation.
#[test]
fn transcription_derivatives_with_free_time_parameter_and_integrals() {
    let mut b = Ocp::builder("all-parts");
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    let p = b.parameter("p", 0.5);
    b.bounds(&u, -2.0, 2.0);
    b.dynamics(&x1, &x2 * &p);
    b.dynamics(&x2, &u - sin(&x1) * Expr::symbol("t"));
    b.running_cost(u.powi(2) * (1.0 + Expr::symbol("t")) + &p * x1.powi(2));
    b.terminal_cost(Expr::symbol("tf") * x2.powi(2) + x1.powi(3));
    b.free_final_time(0.0, 1.5, Some(0.5), Some(3.0));
    b.initial_state([0.0, 0.0]);
    b.mixed_constraint("mix", (&u * &x1 + x2.powi(2)).at_most(1.0));
    b.integral_constraint("energy", u.powi(2) * &x2, 0.3);
    let (x1f, x2f) = (b.at_end(&x1), b.at_end(&x2));
    b.boundary_equation("end", x1f * x2f - &p);
    let ocp = b.build().unwrap();
    for scheme in [Scheme::HermiteSimpson, Scheme::Trapezoidal] {
        let tr = Transcription::uniform(&ocp, 3, scheme, 1.0).unwrap();
        let nlp = tr.nlp();
        let (n, m) = (nlp.n_vars(), nlp.n_cons());
        let x: Vec<f64> = (0..n).map(|k| 0.4 * ((k as f64) * 0.9).cos() + 0.2).collect();
        let lambda: Vec<f64> = (0..m).map(|k| ((k as f64) * 0.6).sin()).collect();
        let c = check_derivatives(nlp, &x, 1.3, &lambda, 1e-6);
        assert!(c.gradient < 1e-7 && c.jacobian < 1e-7, "{scheme:?} {c:?}");
        assert!(c.hessian.unwrap() < 1e-6, "{scheme:?} {c:?}");
    }
}

#[test]
fn lq_cost_order_and_riccati_costate_hermite_simpson() {
    let ocp = lq();
    let j_star = 0.5 * 1f64.tanh();
    let sols: Vec<DirectSolution> = [4, 8, 16].iter().map(|&n| solve(&ocp, n, Scheme::HermiteSimpson)).collect();
    let errs: Vec<f64> = sols.iter().map(|s| (s.cost - j_star).abs()).collect();
    eprintln!("LQ HS cost errors {errs:?}");
    let order = (errs[1] / errs[2]).log2();
    assert!(order > 3.7 && order < 4.5, "order {order}, errors {errs:?}");
    let mut lam_errs = Vec::new();
    for s in &sols {
        let e = s.t.iter().zip(&s.costates).map(|(&t, l)| (l[0] - lq_costate(t)).abs()).fold(0.0, f64::max);
        let eu = s.t.iter().zip(&s.controls).map(|(&t, u)| (u[0] + lq_costate(t)).abs()).fold(0.0, f64::max);
        lam_errs.push((e, eu));
    }
    eprintln!("LQ HS costate / control max errors {lam_errs:?}");
    // The costate (and the control, u = -lambda here) estimates are second order: measured
    // max errors 3.6e-3, 9.5e-4, 2.4e-4 for N = 4, 8, 16, largest at t = 0 (the
    // Taylor-step end estimate); the cost itself is fourth order.
    assert!(lam_errs[2].0 < 3e-4, "{lam_errs:?}");
    let lam_order = (lam_errs[1].0 / lam_errs[2].0).log2();
    assert!(lam_order > 1.8 && lam_order < 2.5, "costate order {lam_order}, {lam_errs:?}");
}

/// The interpolant reproduces the point values and the squared trajectory error against
/// the analytic x(t) = cosh(1 - t)/cosh 1 shrinks with the mesh (O(h^6) for an O(h^3)
/// interpolant; measured 1.5e-9, 2.2e-11 for N = 4, 8: ratio 67 ~ 2^6).
#[test]
fn interpolation_and_trajectory_error() {
    let exact = |t: f64| vec![(1.0 - t).cosh() / 1f64.cosh()];
    let errs: Vec<f64> = [4, 8]
        .iter()
        .map(|&n| {
            let s = solve(&lq(), n, Scheme::HermiteSimpson);
            for (t, x) in s.t.iter().zip(&s.states) {
                assert_relative_eq!(s.state_at(*t)[0], x[0], epsilon = 1e-14);
            }
            assert_relative_eq!(s.control_at(0.3)[0], -lq_costate(0.3), epsilon = 1e-3);
            assert_relative_eq!(s.costate_at(0.3)[0], lq_costate(0.3), epsilon = 1e-3);
            s.trajectory_sq_error(&exact)
        })
        .collect();
    eprintln!("squared trajectory errors {errs:?}");
    assert!(errs[0] < 3e-9 && errs[1] < errs[0] / 32.0, "{errs:?}");
    // A known offset: int_0^1 (0.1)^2 dt = 0.01.
    let s = solve(&lq(), 4, Scheme::HermiteSimpson);
    let shifted = s.trajectory_sq_error(&|t| vec![exact(t)[0] + 0.1]);
    assert_relative_eq!(shifted, 0.01, epsilon = 1e-5);
}

#[test]
fn lq_trapezoidal_is_second_order() {
    let ocp = lq();
    let j_star = 0.5 * 1f64.tanh();
    let sols: Vec<DirectSolution> = [8, 16, 32].iter().map(|&n| solve(&ocp, n, Scheme::Trapezoidal)).collect();
    let errs: Vec<f64> = sols.iter().map(|s| (s.cost - j_star).abs()).collect();
    let order = (errs[1] / errs[2]).log2();
    assert!(order > 1.8 && order < 2.3, "order {order}, errors {errs:?}");
    let s = &sols[2];
    let e = s.t.iter().zip(&s.costates).map(|(&t, l)| (l[0] - lq_costate(t)).abs()).fold(0.0, f64::max);
    eprintln!("LQ trapezoidal errors {errs:?}, costate max error {e}");
    assert!(e < 2e-3, "costate error {e}");
}

#[test]
fn one_link_unconstrained_converges_with_order_four() {
    let ocp = one_link_model(false);
    let costs: Vec<f64> = [10, 20, 40, 80].iter().map(|&n| solve(&ocp, n, Scheme::HermiteSimpson).cost).collect();
    eprintln!("one-link unconstrained HS costs {costs:?}");
    let order = observed_order(&costs[1..]);
    eprintln!("observed order {order}");
    assert!(order > 3.5 && order < 4.6, "order {order}, costs {costs:?}");
}

#[test]
fn one_link_with_state_constraint() {
    let free = solve(&one_link_model(false), 40, Scheme::HermiteSimpson);
    let max_free = free.states.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    let sols: Vec<DirectSolution> =
        [20, 40, 80].iter().map(|&n| solve(&one_link_model(true), n, Scheme::HermiteSimpson)).collect();
    let costs: Vec<f64> = sols.iter().map(|s| s.cost).collect();
    eprintln!("unconstrained max x2 {max_free}, cost {}; constrained costs {costs:?}", free.cost);
    // The constraint is active: without it x2 exceeds 0.4, with it the cost is higher.
    assert!(max_free > 0.45, "{max_free}");
    for s in &sols {
        let max_x2 = s.states.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
        assert!(max_x2 <= 0.4 + 1e-8, "{max_x2}");
        assert!(s.cost > free.cost);
        // Multipliers of x2 <= 0.4 are >= 0 and positive somewhere (an active arc).
        assert!(s.path_multipliers.iter().all(|m| m[0] > -1e-6));
        assert!(s.path_multipliers.iter().any(|m| m[0] > 1e-3));
    }
    // Converging: successive differences shrink.
    assert!((costs[1] - costs[2]).abs() < 0.5 * (costs[0] - costs[1]).abs(), "{costs:?}");
}

/// Minimum time to move a double integrator x1'' = u, |u| <= 1, from rest at 0 to rest at
/// 1: bang-bang with one switch at t = 1, tf* = 2.
#[test]
fn free_final_time_minimum_time() {
    let mut b = Ocp::builder("min-time");
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    b.bounds(&u, -1.0, 1.0);
    b.dynamics(&x1, x2.clone());
    b.dynamics(&x2, u.clone());
    b.terminal_cost(Expr::symbol("tf"));
    b.free_final_time(0.0, 1.0, Some(0.1), Some(10.0));
    b.initial_state([0.0, 0.0]).final_state([1.0, 0.0]);
    let ocp = b.build().unwrap();
    let s = solve(&ocp, 20, Scheme::HermiteSimpson);
    assert_relative_eq!(s.final_time, 2.0, epsilon = 1e-5);
    assert_relative_eq!(s.cost, 2.0, epsilon = 1e-5);
    assert_relative_eq!(*s.t.last().unwrap(), s.final_time);
}

/// A parameter in the dynamics and a general boundary equation: x' = u + p, x(0) = 0,
/// psi = x(1) - 1 = 0, J = int_0^1 (u^2 + p^2) dt. By symmetry u = p, so 2 p = 1:
/// p* = 1/2, J* = 1/2.
#[test]
fn parameter_and_boundary_equation() {
    let mut b = Ocp::builder("param");
    let x = b.state("x");
    let u = b.control("u");
    let p = b.parameter("p", 0.0);
    b.dynamics(&x, &u + &p);
    b.running_cost(u.powi(2) + p.powi(2));
    b.horizon(0.0, 1.0).initial(&x, 0.0);
    let xf = b.at_end(&x);
    b.boundary_equation("reach", xf - 1.0);
    let ocp = b.build().unwrap();
    let s = solve(&ocp, 5, Scheme::HermiteSimpson);
    assert_relative_eq!(s.parameters[0], 0.5, epsilon = 1e-8);
    assert_relative_eq!(s.cost, 0.5, epsilon = 1e-8);
    assert_relative_eq!(s.states.last().unwrap()[0], 1.0, epsilon = 1e-8);
}

/// An integral constraint: x' = u, x(0) = 0, x(1) = 1, int x dt = 0.6, J = int u^2 dt.
/// The Euler-Lagrange equations with a constant multiplier give u linear: x = a t + b t^2
/// with a + b = 1, a/2 + b/3 = 0.6, so a = 1.6, b = -0.6, u = 1.6 - 1.2 t and
/// J* = int (1.6 - 1.2 t)^2 dt = 1.12. Simpson integrates these polynomials exactly.
#[test]
fn integral_constraint_polynomial_solution_is_exact() {
    let mut b = Ocp::builder("integral");
    let x = b.state("x");
    let u = b.control("u");
    b.dynamics(&x, u.clone());
    b.running_cost(u.powi(2));
    b.horizon(0.0, 1.0).initial(&x, 0.0).terminal(&x, 1.0);
    b.integral_constraint("area", x.clone(), 0.6);
    let ocp = b.build().unwrap();
    let s = solve(&ocp, 4, Scheme::HermiteSimpson);
    assert_relative_eq!(s.cost, 1.12, epsilon = 1e-9);
    for (t, u) in s.t.iter().zip(&s.controls) {
        assert_relative_eq!(u[0], 1.6 - 1.2 * t, epsilon = 1e-7);
    }
}

#[test]
fn bad_mesh_is_a_setup_error() {
    let err = Transcription::new(&lq(), &[0.0, 0.6, 0.5, 1.0], Scheme::HermiteSimpson, 1.0).err().unwrap();
    assert!(err.to_string().contains("mesh"), "{err}");
}

#[test]
fn nlp_status_is_passed_through() {
    let tr = Transcription::uniform(&one_link_model(false), 10, Scheme::HermiteSimpson, 1.0).unwrap();
    let s = tr.solve(&NlpSettings { max_iter: 2, ..NlpSettings::default() }).unwrap();
    assert_eq!(s.status, NlpStatus::MaxIterations);
    assert_eq!(s.states.len(), 21);
}
