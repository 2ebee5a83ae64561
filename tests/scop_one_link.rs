//! SCOP (sequential constraint-free OCP, paper sec. 4.2) on the one-link manipulator,
//! x2 <= 0.4: interior point conditions at the farthest violation points, re-solved until
//! max g <= tol.

use pontryagin::indirect::scop::{solve_scop, PointRule, ScopSettings, ScopStatus};
use pontryagin::indirect::{ConstraintKind, SolveSettings};
use pontryagin::ScheduleChoice;
use pontryagin::ocp::{Ocp, StateConstraintMethod};
use pontryagin::problem_file::{read_problem_file, Problem};

/// The true optimum (bench/reference/direct_reference.json, "one_link").
const J_OPT: f64 = 2.1212365605905;

fn one_link() -> Ocp {
    match read_problem_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/one_link.toml"
    ))) {
        Ok(Problem::Ocp(o)) => *o,
        _ => panic!("examples/one_link.toml"),
    }
}

/// Measured (tol 1e-3): 5 iterations, 1 + 2 + 4 + 7 + 10 = 24 points, violation
/// 0.281 -> 0.110 -> 0.0362 -> 0.00982 -> 0.00251 -> 0.000739, J = 2.1179548.
/// Why the cost lies BELOW the optimum: all points fall on the true optimum's constrained
/// arc (g = 0 there), so the true optimum satisfies every point condition g(t_k) = 0 and is
/// admissible for the point-constrained problem, whose minimum can only be lower; the gap
/// is the bulges over the bound between the points: measured J - J_opt = -3.28e-3.
#[test]
fn scop_one_link_reaches_tol() {
    let ocp = one_link().with_state_constraint_method(&StateConstraintMethod::Scop);
    let settings = SolveSettings::default();
    assert_eq!(settings.scop.tol, 1e-3);
    let run = solve_scop(&ocp, &settings, &ScheduleChoice::ProblemDefault).unwrap();
    assert_eq!(run.status, ScopStatus::Feasible);
    let h = &run.violation_history;
    assert!((h[0] - 0.2811).abs() < 1e-3, "unconstrained max g = {}", h[0]);
    assert!(
        h.windows(2).all(|w| w[1] < 0.5 * w[0]),
        "violation at least halves: {h:?}"
    );
    assert!(
        run.max_violation() <= settings.scop.tol && run.max_violation() > 1e-4,
        "{}",
        run.max_violation()
    );
    assert_eq!(run.iterations.len(), 5);
    assert_eq!(run.points.len(), 24);
    // The points lie on the constrained arc (FDA: active on [0.21, 0.74]).
    assert!(run.points.iter().all(|&t| t > 0.2 && t < 0.75), "{:?}", run.points);
    // Bryson-Ho sign: nu_k >= 0 at the touch points of an inequality.
    assert!(run.nu.iter().all(|&nu| nu > 0.0), "{:?}", run.nu);
    let bvp = run.bvp.as_ref().unwrap();
    assert_eq!(bvp.n_regions(), run.points.len() + 1);
    // g(x(t_k)) = 0 at every point, and x continuous there (bvp tolerance 1e-6).
    for (r, &t) in run.points.iter().enumerate() {
        let (mut left, mut right) = (vec![0.0; bvp.n], vec![0.0; bvp.n]);
        bvp.eval_in_region(t, r, &mut left, false);
        bvp.eval_in_region(t, r + 1, &mut right, false);
        assert!((left[1] - 0.4).abs() < 1e-6, "g at t = {t}: {}", left[1] - 0.4);
        assert!((left[0] - right[0]).abs() < 1e-6 && (left[1] - right[1]).abs() < 1e-6);
        // The costate jumps by nu g_x = (0, nu).
        assert!((left[3] - right[3] - run.nu[r]).abs() < 1e-6 && (left[2] - right[2]).abs() < 1e-6);
    }
    let sol = run.solution.as_ref().unwrap();
    let report = sol
        .constraints
        .iter()
        .find(|c| c.kind == ConstraintKind::State)
        .unwrap();
    assert_eq!(report.name, "speed");
    assert!((report.max_violation - run.max_violation()).abs() < 1e-12);
    let dj = sol.cost - J_OPT;
    assert!(dj < 0.0 && dj > -4e-3, "J - J_opt = {dj}");
}

/// One point per iteration (the single farthest violation) needs more iterations and
/// stops at the limit.
#[test]
fn scop_farthest_rule_hits_iteration_limit() {
    let ocp = one_link().with_state_constraint_method(&StateConstraintMethod::Scop);
    let settings = SolveSettings {
        scop: ScopSettings {
            rule: PointRule::Farthest,
            max_iterations: 4,
            ..ScopSettings::default()
        },
        ..SolveSettings::default()
    };
    let run = solve_scop(&ocp, &settings, &ScheduleChoice::ProblemDefault).unwrap();
    assert_eq!(run.status, ScopStatus::MaxIterations);
    assert_eq!(run.points.len(), 4);
    assert_eq!(run.violation_history.len(), 5);
    assert!(run.max_violation() > settings.scop.tol);
    assert!(
        run.violation_history.windows(2).all(|w| w[1] < w[0]),
        "{:?}",
        run.violation_history
    );
}

/// A problem without a SCOP constraint is refused.
#[test]
fn scop_needs_a_scop_constraint() {
    let err = solve_scop(
        &one_link(),
        &SolveSettings::default(),
        &ScheduleChoice::ProblemDefault,
    )
    .unwrap_err();
    assert!(err.to_string().contains("scop"), "{err}");
}
