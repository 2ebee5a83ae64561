//! `OcpSolution::eval`: the collocation's cubic between the nodes, checked against the
//! closed form of `x' = u`, `min int (x^2 + u^2)/2`, `x(0) = 1`, `x(1) = 0`:
//! `x = sinh(1 - t)/sinh 1`, `lambda = -u = cosh(1 - t)/sinh 1`.

use pontryagin::indirect::{solve_ocp, SolveSettings};
use pontryagin::{OcpBuilder, ScheduleChoice};

#[test]
fn the_dense_output_meets_the_closed_form_between_the_nodes() {
    let mut b = OcpBuilder::new("exp");
    let (x, u) = (b.state("x"), b.control("u"));
    b.dynamics(&x, &u).running_cost(0.5 * (x.powi(2) + u.powi(2)));
    b.horizon(0.0, 1.0).initial_state([1.0]).final_state([0.0]);
    let ocp = b.build().unwrap();
    let mut settings = SolveSettings::default();
    settings.bvp.tol = 1e-8;
    settings.bvp.bc_tol = 1e-8;
    let run = solve_ocp(&ocp, &settings, &ScheduleChoice::ProblemDefault, None).unwrap();
    let sol = run.optimum().unwrap();
    let s1 = 1f64.sinh();
    let mut worst = (0.0f64, 0.0f64);
    for w in sol.t.windows(2) {
        let t = 0.5 * (w[0] + w[1]);
        let v = sol.eval(t).unwrap();
        worst.0 = worst.0.max((v[0] - (1.0 - t).sinh() / s1).abs());
        worst.1 = worst.1.max((v[1] - (1.0 - t).cosh() / s1).abs());
        let u = sol.eval_controls(t).unwrap()[0];
        // linear between nodes: O(h^2) from -cosh(1 - t)/sinh 1
        assert!((u + (1.0 - t).cosh() / s1).abs() < 1e-3, "u({t}) = {u}");
    }
    // The cubic of a 4th-order collocation at tol 1e-8: measured 5.2e-11 and 4.8e-11.
    assert!(worst.0 < 1e-8 && worst.1 < 1e-8, "{worst:?}");
    for (k, &t) in sol.t.iter().enumerate() {
        let v = sol.eval(t).unwrap();
        assert!((v[0] - sol.states[k][0]).abs() < 1e-14 && (v[1] - sol.costates[k][0]).abs() < 1e-14);
    }
    assert!(sol.eval(f64::NAN).is_none());
}
