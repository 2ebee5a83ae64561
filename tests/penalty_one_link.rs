//! The exponential penalty baseline (paper eqs 33-35) on the one-link manipulator: the state
//! constraint x2 <= 0.4 as exp((x2 - 0.4)/(1 - c + eps)) added to L, continued in c with
//! the problem's automatic schedule, eps = 1e-3.

use pontryagin::indirect::scop::with_state_constraint_method;
use pontryagin::indirect::{solve_ocp, IndirectSettings, RunStatus};
use pontryagin::ocp::{read_problem_file, Ocp, Problem, StateConstraintMethod};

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
    let ocp = with_state_constraint_method(&one_link(), &StateConstraintMethod::penalty(eps));
    let run = solve_ocp(&ocp, &IndirectSettings::default(), None, None).unwrap();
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
    // The reported cost includes the penalty (it is part of L); the trapezoid of the
    // problem's L agrees with the Simpson cost minus the penalty to its O(h^2) error.
    let j_true = sol.cost - p;
    assert!((j_true - j).abs() < 1e-3, "J {j_true} vs trapezoid {j}");
    assert!((p - 0.01912).abs() < 1e-4, "penalty integral {p}");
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
