//! The transformation steps with known answers, the errors and diagnostics, the Ocp route
//! (problem file) and the derive report.

use crate::bvp::BvpStatus;
use crate::expr::Expr;
use crate::homotopy::ContinuationStatus;
use crate::indirect::normal::NormalOcp;
use crate::indirect::steps::{self, run_chain};
use crate::indirect::{
    derive_report, ChainOptions, Indirect, IndirectError, SolveSettings, InfeasiblePolicy, LawSettings,
    PointDiagnostic,
};
use crate::ocp::{FinalTime, Ocp, StateConstraint, StateConstraintMethod};
use crate::test_models::one_link;

/// The one-link problem with the state constraint `x1 <= 0.5` (of order 2) by `method`,
/// through its normal form and the chain.
fn one_link_x1_chain(method: StateConstraintMethod) -> Result<steps::Chain, IndirectError> {
    let mut o = one_link(None);
    o.state_constraints.push(StateConstraint {
        name: "x1 <= 0.5".into(),
        g: Expr::symbol("x1") - 0.5,
        method,
    });
    run_chain(&NormalOcp::from_ocp(&o)?, ChainOptions::default())
}

/// min 1/2 int u^2, x' = u, x(0) = x(1) = 0, int_0^1 x dt = 1 (eq 26): x = 6 t (1 - t),
/// u = 6 (1 - 2 t), J = 6. Also with the cost state (eqs 27-28): the same answer.
#[test]
fn integral_constraint_becomes_a_state() {
    for cost_state in [false, true] {
        let mut p = Ocp::builder("isoperimetric");
        let x = p.state("x");
        let u = p.control("u");
        p.initial_state([0.0]).final_state([0.0]);
        p.dynamics(&x, u.clone());
        p.running_cost(0.5 * u.powi(2));
        p.integral_constraint("area", x.clone(), Expr::constant(1.0));
        let s = SolveSettings {
            chain: ChainOptions { cost_state },
            ..Default::default()
        };
        let ind = Indirect::from_ocp(&p.build().unwrap(), &s).unwrap();
        assert_eq!(
            ind.chain.transformed.states.len(),
            if cost_state { 3 } else { 2 }
        );
        let run = ind.solve(&ind.zero_guess(11), None).unwrap();
        assert!(run.bvp.status.is_converged(), "{:?}", run.bvp.status);
        let sol = ind.solution(&run.bvp);
        assert!((sol.cost - 6.0).abs() < 1e-8, "J = {}", sol.cost);
        for k in 0..sol.t.len() {
            let t = sol.t[k];
            assert!((sol.states[k][0] - 6.0 * t * (1.0 - t)).abs() < 1e-7);
            assert!((sol.controls[k][0] - 6.0 * (1.0 - 2.0 * t)).abs() < 1e-7);
        }
        assert!(sol.constraint("area").unwrap().max_violation < 1e-8);
        if cost_state {
            // The cost state's final value agrees with the quadrature.
            let j_state = run.bvp.y_at(run.bvp.n_nodes() - 1)[2];
            assert!((j_state - sol.cost).abs() < 1e-8);
        }
    }
}

/// x' = b + u, x(0) = 0, x(1) = 1, J = 1/2 int u^2 + 1/2 b^2: for a fixed b, u = 1 - b and
/// J(b) = (1 - b)^2/2 + b^2/2, minimal at b = u = 1/2, J = 1/4. Bounds that contain 1/2
/// leave that optimum; [0, 0.3] and b >= 0.7 make the nearer bound active (b = 0.3 or 0.7,
/// J = 0.29). Each from several guesses, inside and outside the bounds (issue #16: the sine
/// substitution of eq 29 returned the bound the guess was nearest as `converged`).
#[test]
fn parameter_bounds_interior_and_active_from_several_guesses() {
    type Case = (Option<f64>, Option<f64>, f64, f64);
    let cases: [Case; 6] = [
        (None, None, 0.5, 0.25),
        (Some(0.0), Some(1.0), 0.5, 0.25),
        (Some(-1.0), None, 0.5, 0.25),
        (None, Some(2.0), 0.5, 0.25),
        (Some(0.0), Some(0.3), 0.3, 0.29),
        (Some(0.7), None, 0.7, 0.29),
    ];
    for (lo, hi, b_opt, j_opt) in cases {
        for guess in [0.05, 0.2, 0.9, 1.5] {
            let mut p = Ocp::builder("parameter");
            let x = p.state("x");
            let u = p.control("u");
            let b = p.parameter("b", guess);
            if let Some(lo) = lo {
                p.lower_bound(&b, lo);
            }
            if let Some(hi) = hi {
                p.upper_bound(&b, hi);
            }
            p.initial_state([0.0]).final_state([1.0]);
            p.dynamics(&x, &b + &u);
            p.running_cost(0.5 * u.powi(2));
            p.terminal_cost(0.5 * b.powi(2));
            let ind = Indirect::from_ocp(&p.build().unwrap(), &SolveSettings::default()).unwrap();
            let run = ind.solve(&ind.zero_guess(11), None).unwrap();
            let at = format!("bounds {lo:?}..{hi:?}, guess {guess}");
            assert!(run.bvp.status.is_converged(), "{at}: {:?}", run.bvp.status);
            let sol = ind.solution(&run.bvp);
            assert!((sol.parameters[0] - b_opt).abs() < 1e-6, "{at}: b = {}", sol.parameters[0]);
            assert!((sol.cost - j_opt).abs() < 1e-7, "{at}: J = {}", sol.cost);
        }
    }
}

/// FDA of x1 <= 0.5 in the one-link problem has no control (x1 is of order 2): a clear
/// error; the Taylor form of order 2 is x1 + x2 dt + f2 dt^2 / 2 - 0.5.
#[test]
fn higher_order_constraint_error_and_taylor_form() {
    let err = one_link_x1_chain(StateConstraintMethod::fda(0.01)).unwrap_err();
    assert_eq!(
        err,
        IndirectError::HigherOrderConstraint {
            name: "x1 <= 0.5".into(),
            order_hint: 2
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("higher order") && msg.contains("Taylor"),
        "{msg}"
    );
    let ch = one_link_x1_chain(StateConstraintMethod::taylor(0.01, 2)).unwrap();
    let h = &ch.transformed.mixed[0].h;
    let (x1, x2, u, dt) = (0.3, -0.2, 4.0, 0.01);
    let f2 = -9.8 * f64::sin(x1) - 3.0 * x2 + 0.5 * u;
    let expected = x1 + x2 * dt + f2 * dt * dt / 2.0 - 0.5;
    let vals = |n: &str| match n {
        "x1" => Some(x1),
        "x2" => Some(x2),
        "u" => Some(u),
        "g" => Some(9.8),
        "l" => Some(1.0),
        "m" => Some(2.0),
        "v" => Some(6.0),
        _ => None,
    };
    assert!((h.eval(&vals).unwrap() - expected).abs() < 1e-14);
}

/// The FDA under time scaling uses physical time: with tf free, the mixed constraint is
/// x2 + (f2_scaled / T) dt - 0.4 with f2_scaled = T f2.
#[test]
fn fda_under_time_scaling_uses_physical_time() {
    let mut p = one_link(Some(StateConstraintMethod::fda(0.001)));
    p.horizon.tf = FinalTime::Free { guess: 2.0, lower: None, upper: None };
    let ch = run_chain(&NormalOcp::from_ocp(&p).unwrap(), ChainOptions::default()).unwrap();
    let h = &ch.transformed.mixed[0].h;
    let (x1, x2, u) = (0.3, 0.1, 4.0);
    let f2 = -9.8 * f64::sin(x1) - 3.0 * x2 + 0.5 * u;
    for big_t in [0.5, 2.0, 3.0] {
        let vals = |n: &str| match n {
            "x1" => Some(x1),
            "x2" => Some(x2),
            "u" => Some(u),
            "T" => Some(big_t),
            "g" => Some(9.8),
            "l" => Some(1.0),
            "m" => Some(2.0),
            "v" => Some(6.0),
            _ => None,
        };
        assert!((h.eval(&vals).unwrap() - (x2 + f2 * 0.001 - 0.4)).abs() < 1e-14);
    }
    assert!(steps::validate(&ch.transformed).is_ok());
}

/// H linear in u (a bang-bang problem): the control law reports non-convexity with t and
/// the epsilon regularization of eq 56; the BVP ends with NonFinite.
#[test]
fn non_convex_hamiltonian_is_diagnosed() {
    let mut p = Ocp::builder("bang-bang");
    let x = p.state("x");
    let u = p.control("u");
    p.bounds(&u, -1.0, 1.0).initial_state([1.0]);
    p.dynamics(&x, u.clone());
    p.running_cost(x.powi(2));
    let ind = Indirect::from_ocp(&p.build().unwrap(), &SolveSettings::default()).unwrap();
    let run = ind.solve(&ind.zero_guess(11), None).unwrap();
    assert!(
        matches!(run.bvp.status, BvpStatus::NonFinite { .. }),
        "{:?}",
        run.bvp.status
    );
    let d = run.diagnostic.expect("a diagnostic");
    assert!(matches!(d, PointDiagnostic::NonConvex { .. }));
    let msg = d.to_string();
    assert!(
        msg.contains("at t = ") && msg.contains("eq 56") && msg.contains("eps"),
        "{msg}"
    );
}

/// One-link FDA at x2 = 0.5 > 0.4: the FDA bound u <= 2((0.4 - x2)/dt + 9.8 sin x1 + 3 x2)
/// = -197 conflicts with u >= -10. Policy Fail: a diagnostic naming both; default policy:
/// the FDA bound wins (as in the paper's code).
#[test]
fn infeasible_point_is_diagnosed_or_resolved_by_policy() {
    let p = one_link(Some(StateConstraintMethod::fda(1e-3)));
    let y = [0.0, 0.5, 0.0, 0.0];
    let s = SolveSettings {
        law: LawSettings {
            infeasible: InfeasiblePolicy::Fail,
            ..Default::default()
        },
        ..Default::default()
    };
    let ind = Indirect::from_ocp(&p, &s).unwrap();
    match ind.bvp.solve_view().point(0.25, &y, &[]) {
        Err(PointDiagnostic::Infeasible { t, constraints }) => {
            assert_eq!(t, 0.25);
            assert!(
                constraints.iter().any(|c| c.contains("u >= -10")),
                "{constraints:?}"
            );
            assert!(
                constraints.iter().any(|c| c.contains("x2 <= 0.4")),
                "{constraints:?}"
            );
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
    let ind = Indirect::from_ocp(&p, &SolveSettings::default()).unwrap();
    let pt = ind.bvp.solve_view().point(0.25, &y, &[]).unwrap();
    let bound = 2.0 * ((0.4 - 0.5) / 1e-3 + 3.0 * 0.5);
    assert!((pt.u[0] - bound).abs() < 1e-9, "u = {}", pt.u[0]);
    // Unconstrained minimum 7.63 - 0.5 lambda2 = 7.63 > bound: mu = 2 (7.63 - u) / dt > 0.
    let mu = pt.mu_rows[2];
    assert!(
        (mu - 2.0 * (7.63 - bound) / 1e-3).abs() < 1e-6 * mu,
        "mu = {mu}"
    );
}

/// The Ocp route: examples/one_link.toml (FDA by the named constant dt, the linearized
/// system as the c = 0 problem, multiplier scale c), the paper schedule from zero.
#[test]
fn one_link_problem_file_with_paper_schedule() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml");
    let ocp = crate::ocp::read_ocp_file(path).unwrap();
    let mut ind = Indirect::from_ocp(&ocp, &SolveSettings::default()).unwrap();
    let cont = super::paper_schedule(&mut ind);
    assert_eq!(
        cont.status,
        ContinuationStatus::Completed,
        "{:?}",
        cont.status
    );
    let sol = ind.solution(cont.last().unwrap());
    // direct_reference.json "one_link_fda".best_cost.
    assert!(
        (sol.cost - 2.1212368823307584).abs() < 1e-5,
        "J = {}",
        sol.cost
    );
    assert!(sol.constraint("speed").unwrap().max_value <= 1e-6);
}

/// The derive report: the Hamiltonian, costates, control law, multipliers and BCs of the
/// one-link problem file, as text and LaTeX.
#[test]
fn derive_report_of_the_one_link_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml");
    let ocp = crate::ocp::read_ocp_file(path).unwrap();
    let r = derive_report(&ocp).unwrap();
    let text = r.to_string();
    for needle in [
        "Hamiltonian",
        "lambda_x1'",
        "lambda_x2'",
        "dLag/du",
        "mu_1",
        "x1(t0) = 0",
        "x2(tf) = 0",
        "FDA",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in\n{text}");
    }
    let tex = r.to_latex();
    assert!(
        tex.contains("\\begin{align*}") && tex.contains("\\lambda_{x_{1}}"),
        "{tex}"
    );
    // The multiplier formula evaluates to 2 (7.63 - 0.5 lambda_x2 - u)/dt at c = 1 (eq 41).
    let sec = r
        .sections
        .iter()
        .find(|s| s.title.starts_with("Multipliers"))
        .unwrap();
    // Line 0 is the arc's control (from h = 0, eq 37), substituted in mu (line 1).
    let mu = &sec.lines[1].rhs;
    let vals = |n: &str| match n {
        "x1" => Some(0.1),
        "x2" => Some(0.2),
        "u" => Some(3.0),
        "lambda_x1" => Some(0.7),
        "lambda_x2" => Some(-1.5),
        "c" => Some(1.0),
        "g" => Some(9.8),
        "l" => Some(1.0),
        "m" => Some(2.0),
        "v" => Some(6.0),
        "dt" => Some(0.001),
        _ => None,
    };
    let u_arc = sec.lines[0].rhs.eval(&vals).unwrap();
    let expected = 2.0 * (7.63 - 0.5 * -1.5 - u_arc) / 0.001;
    assert!(
        (mu.eval(&vals).unwrap() - expected).abs() < 1e-8 * expected.abs(),
        "{}",
        mu
    );
}
