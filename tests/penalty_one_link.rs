//! The exponential penalty baseline (paper eqs 33-35) on the one-link manipulator: the state
//! constraint x2 <= 0.4 as exp((x2 - 0.4)/(1 - c + eps)) added to L, continued in c with
//! the problem's automatic schedule, eps = 1e-3.

use pontryagin::ScheduleChoice;
use pontryagin::indirect::{solve_ocp, ConstraintKind, SolveSettings, RunStatus};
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

/// The penalty keeps the solution off the bound: where the constraint would be active the
/// penalty's pull (1/eps) exp(g/eps) balances the constraint's multiplier, so
/// g ~ eps ln(eps mu) < 0 (measured max g = -2.845e-3 with eps = 1e-3). The price is a
/// cost above the optimum (measured J - J_opt = +0.0617, the penalty integral 0.01912
/// excluded): the offset error of the paper's Fig. 6.
#[test]
fn penalty_one_link_offset() {
    let eps = 1e-3;
    let ocp = one_link().with_state_constraint_method(&StateConstraintMethod::penalty(eps));
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    assert_eq!(sol.c, 1.0);
    // Trapezoid on the mesh: the problem's L and the penalty separately.
    let (mut j, mut p, mut gmax) = (0.0, 0.0, f64::NEG_INFINITY);
    for k in 0..sol.t.len() - 1 {
        let h = sol.t[k + 1] - sol.t[k];
        let l = |i: usize| 0.5 * ((sol.states[i][0] - 0.4f64).powi(2) + (sol.controls[i][0] - 7.63f64).powi(2));
        let pen = |i: usize| ((sol.states[i][1] - 0.4) / eps).exp();
        j += 0.5 * h * (l(k) + l(k + 1));
        p += 0.5 * h * (pen(k) + pen(k + 1));
        gmax = f64::max(gmax, sol.states[k + 1][1] - 0.4);
    }
    // The reported cost is the problem's own (the penalty is part of the BVP's L, not of
    // J), the penalty integral is reported beside it: the trapezoids agree with the
    // fine-grid Simpson values to their O(h^2) error.
    let j_true = sol.cost;
    let p_sol = sol.penalty_integral.expect("a penalty constraint");
    assert!((j_true - j).abs() < 1e-3, "J {j_true} vs trapezoid {j}");
    assert!((p_sol - p).abs() < 1e-4, "penalty integral {p_sol} vs trapezoid {p}");
    assert!((p - 0.01912).abs() < 1e-4, "penalty integral {p}");
    assert_eq!(sol.penalized_cost(), Some(j_true + p_sol));
    // Offset: strictly inside, by about 3 eps.
    assert!(gmax < -2e-3 && gmax > -4e-3, "max g = {gmax}");
    assert!(
        sol.constraints.iter().all(|c| c.max_violation < 1e-9),
        "box bounds hold"
    );
    // Cost above the optimum by 0.0617 (a feasible trajectory cannot beat J_opt).
    let dj = j_true - J_OPT;
    assert!(dj > 0.055 && dj < 0.07, "J - J_opt = {dj}");
}

/// `pontryagin solve examples/one_link_penalty.toml`'s J (tests/cli_solve.rs,
/// `ONE_LINK_PENALTY`): the problem's cost without the penalty integral.
const CLI_J: f64 = 2.1829676171;

/// The library's solution of examples/one_link_penalty.toml reports what the CLI prints:
/// the problem's own J as `cost` (not the penalized cost the continuation minimized),
/// `penalized_cost = cost + penalty_integral`, and the constraint `speed` with its max g
/// (measured -2.8446e-3, 2.84 eps inside the bound) like an FDA constraint.
#[test]
fn penalty_file_solution_reports_the_problem_cost() {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link_penalty.toml"));
    let Ok(Problem::Ocp(ocp)) = read_problem_file(path) else { panic!("examples/one_link_penalty.toml") };
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    assert!((sol.cost - CLI_J).abs() < 1e-9, "J = {}", sol.cost);
    let p = sol.penalty_integral.expect("a penalty constraint");
    assert!((p - 0.01912).abs() < 1e-4, "penalty integral {p}");
    let penalized = sol.penalized_cost().unwrap();
    assert!((penalized - sol.cost - p).abs() < 1e-12, "{penalized} - {} != {p}", sol.cost);
    let speed = sol.constraint("speed").expect("the penalty constraint is reported");
    assert_eq!(speed.kind, ConstraintKind::State);
    assert!((speed.max_value + 2.8446e-3).abs() < 1e-6, "max g = {}", speed.max_value);
    assert_eq!(speed.max_violation, 0.0);
    assert!(speed.active_arcs.is_empty(), "{:?}", speed.active_arcs);
    // Without a penalty constraint: no penalty integral.
    let fda = solve_ocp(&one_link(), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap().solution.unwrap();
    assert_eq!((fda.penalty_integral, fda.penalized_cost()), (None, None));
}
