//! The first-order certificate of a result (issue #16, `indirect::certificate`): a solution
//! that satisfies the BVP is reported `converged` only when its control minimizes `H` over
//! a grid of the control set, its multipliers are nonnegative, every value is finite and,
//! for an autonomous problem, `H` is constant.

use pontryagin::indirect::certificate::CertificateFailure;
use pontryagin::indirect::{solve_ocp, Indirect, RunStatus, SolveSettings};
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::ScheduleChoice;

/// `min int_0^1 u^2 - 2 exp(-((u - 0.93)/0.01)^2) dt`, `x' = u`, `x(0) = 0`, `x(1)` free,
/// `|u| <= 1`: the costate is 0, so `u(t)` minimizes `L` pointwise. `L` has a local
/// minimum at `u = 0` (`L = 0`) and a narrow well at `u ~ 0.93` (`L ~ -1.135`), between
/// the points of the control law's own grid (16 over the box): the BVP converges at
/// `u = 0`, a stationary point that is no minimum of `H`.
const NARROW_WELL: &str = r#"
[ocp]
name = "narrow_well"
t0 = 0.0
tf = 1.0
[states]
x = { initial = 0.0 }
[controls]
u = { lower = -1.0, upper = 1.0 }
[dynamics]
x = "u"
[cost]
running = "u^2 - 2*exp(-((u - 0.93)/0.01)^2)"
"#;

fn ocp(text: &str) -> pontryagin::ocp::Ocp {
    match parse_problem("test.toml", text) {
        Ok(Problem::Ocp(o)) => *o,
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_control_that_misses_a_deeper_well_of_h_is_not_converged() {
    let run = solve_ocp(&ocp(NARROW_WELL), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let sol = run.solution.as_ref().unwrap();
    // The minimum of L near 0.93 (by a fine scan): the true optimum's cost.
    let l = |u: f64| u * u - 2.0 * (-((u - 0.93) / 0.01_f64).powi(2)).exp();
    let best = (0..=200_000).map(|k| l(-1.0 + 2.0 * f64::from(k) / 200_000.0)).fold(f64::INFINITY, f64::min);
    // Were the law to find the well itself, the run would be `converged` at `best`; this
    // test pins that it does not, so that the certificate's path is the one tested.
    assert!(run.optimum().is_none(), "converged with J = {} (optimum {best})", sol.cost);
    assert!(best < -1.0);
    assert_eq!(run.status, RunStatus::Solved, "the BVP itself converged");
    assert!(sol.cost.abs() < 1e-9, "the extremal u = 0: J = {}", sol.cost);
    let cert = sol.certificate.as_ref().expect("the final solution is certified");
    match cert.failure.as_ref() {
        Some(CertificateFailure::NotMinimum { t, gap, u }) => {
            assert!((0.0..=1.0).contains(t));
            assert!((u[0] - 0.93).abs() < 0.0625, "the lower control {u:?}");
            // H(0) = 0 against H = L + eps u^2 at the grid point (the solver's
            // regularization at its final weight is part of the H it minimized).
            let eps = run.regularization.as_ref().and_then(|r| r.final_weight).unwrap_or(0.0);
            let h = l(u[0]) + eps * u[0] * u[0];
            assert!((gap + h).abs() < 1e-12, "gap {gap} vs {}", -h);
        }
        other => panic!("expected NotMinimum, got {other:?}"),
    }
}

/// The one-link problem without a state constraint (its `u <= 10` is active near t = 0).
fn one_link() -> (Indirect, pontryagin::bvp::BvpSolution) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link_unconstrained.toml")).unwrap();
    let run = solve_ocp(&ocp(&text), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert!(run.optimum().is_some());
    let ind = Indirect::from_ocp(&ocp(&text), &SolveSettings::default()).unwrap();
    let guess = ind.line_guess(60);
    let sol = ind.solve(&guess, None).unwrap();
    assert!(sol.bvp.status.is_converged(), "{:?}", sol.bvp.status);
    (ind, sol.bvp)
}

#[test]
fn each_check_of_the_certificate_fails_on_its_own_defect() {
    let (ind, bvp) = one_link();
    let sol = ind.solution(&bvp);
    let holds = ind.certificate(&bvp, &sol);
    assert_eq!(holds.failure, None, "{holds:?}");
    assert!(holds.minimum_gap <= 1e-12 && holds.min_multiplier == 0.0, "{holds:?}");
    let variation = holds.hamiltonian_variation.expect("one-link is autonomous");
    assert!(variation < 1e-6, "{variation}");

    let mut bad = sol.clone();
    bad.cost = f64::NAN;
    assert!(matches!(ind.certificate(&bvp, &bad).failure, Some(CertificateFailure::NonFinite { t: None, .. })));

    let mut bad = sol.clone();
    bad.costates[3][1] = f64::INFINITY;
    match ind.certificate(&bvp, &bad).failure {
        Some(CertificateFailure::NonFinite { what, t: Some(t) }) => {
            assert_eq!(what, "costate of x2");
            assert_eq!(t, sol.t[3]);
        }
        other => panic!("{other:?}"),
    }

    let mut bad = sol.clone();
    bad.multipliers[5][0] = -1.0;
    match ind.certificate(&bvp, &bad).failure {
        Some(CertificateFailure::NegativeMultiplier { name, t, value }) => {
            assert_eq!(name, sol.multiplier_names[0]);
            assert_eq!((t, value), (sol.t[5], -1.0));
        }
        other => panic!("{other:?}"),
    }

    // A costate moved at one node: H there is no longer the constant of the extremal
    // (by x2 ~ 0.3 at that node).
    let mut moved = bvp.clone();
    let k = moved.n_nodes() / 2;
    moved.y[k * moved.n + 2] += 1.0;
    let bad = ind.solution(&moved);
    assert!(matches!(
        ind.certificate(&moved, &bad).failure,
        Some(CertificateFailure::HamiltonianNotConstant { variation, .. }) if variation > 1e-2
    ), "{:?}", ind.certificate(&moved, &bad));
}
