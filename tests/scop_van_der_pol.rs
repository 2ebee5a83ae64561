//! SCOP and the penalty on the Van der Pol problem (paper sec. 5.1, x1 >= -0.4), against
//! the direct optimum measured by `pontryagin compare` (Hermite-Simpson, N = 200):
//! J_direct = 2.9538777990 (docs/compare.md).

use pontryagin::ScheduleChoice;
use pontryagin::indirect::scop::{solve_scop, ScopStatus};
use pontryagin::indirect::{solve_ocp, SolveSettings, RunStatus};
use pontryagin::ocp::{Ocp, StateConstraintMethod};
use pontryagin::problem_file::{read_problem_file, Problem};

const J_DIRECT: f64 = 2.9538777990;

fn van_der_pol() -> Ocp {
    match read_problem_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/van_der_pol.toml"
    ))) {
        Ok(Problem::Ocp(o)) => *o,
        _ => panic!("examples/van_der_pol.toml"),
    }
}

/// Measured: 4 iterations, 12 points, violation 0.114 -> 0.0444 -> 0.0140 -> 0.00373 ->
/// 0.00095, J = 2.9534714 (4.1e-4 below the optimum: a relaxation, see scop_one_link.rs).
#[test]
fn scop_van_der_pol_reaches_tol() {
    let ocp = van_der_pol().with_state_constraint_method(&StateConstraintMethod::Scop);
    // The FDA dt stage is dropped: no expression uses dt any more.
    assert!(ocp.homotopy.default_schedule().unwrap().stages.len() == 1);
    let run = solve_scop(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault).unwrap();
    assert_eq!(run.status, ScopStatus::Feasible);
    assert_eq!(run.points.len(), 12);
    assert!(
        run.max_violation() <= 1e-3 && run.max_violation() > 5e-4,
        "{:?}",
        run.violation_history
    );
    let dj = run.solution.unwrap().cost - J_DIRECT;
    assert!(dj < 0.0 && dj > -1e-3, "J - J_direct = {dj}");
}

/// The penalty (eps = 1e-3) stays 5.8e-3 inside the floor; the problem's cost (the reported
/// cost, without the penalty integral) lies above the optimum by 0.01109 (measured; +-5 %
/// asserted), the penalty integral reported beside it is 1.884e-3 (+-10 %).
#[test]
fn penalty_van_der_pol_offset() {
    let ocp = van_der_pol().with_state_constraint_method(&StateConstraintMethod::penalty(1e-3));
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    let x1_min = sol.states.iter().map(|x| x[0]).fold(f64::INFINITY, f64::min);
    let offset = -0.4 - x1_min; // max g on the mesh
    assert!(offset < -5e-3 && offset > -7e-3, "max g = {offset}");
    let (dj, p) = (sol.cost - J_DIRECT, sol.penalty_integral.expect("a penalty constraint"));
    eprintln!("J - J_direct = {dj:.6e}, penalty integral {p:.6e}");
    assert!(dj > 0.0105 && dj < 0.0117, "J - J_direct = {dj}");
    assert!(p > 1.7e-3 && p < 2.1e-3, "penalty integral {p}");
}
