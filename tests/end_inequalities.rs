//! Integral inequalities and inequality boundary conditions (issue #17, items 1-2), against
//! closed forms: the indirect method's own constant multiplier `nu >= 0` with the
//! complementarity row `min(nu, -psi) = 0`, active and inactive.

mod examples_common;

use examples_common::load_ocp;
use pontryagin::indirect::{solve_ocp, OcpRun, SolveSettings};
use pontryagin::ocp::{BoundaryKind, Ocp, Relation};
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::ScheduleChoice;

fn with_constant(mut ocp: Ocp, name: &str, value: f64) -> Ocp {
    ocp.constants.iter_mut().find(|c| c.name == name).expect("declared").value = value;
    ocp
}

fn solve(ocp: &Ocp) -> OcpRun {
    solve_ocp(ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).expect("runs")
}

/// The certified solution and the multiplier `nu` of the boundary row `name`.
fn optimum_and_nu(run: &OcpRun, name: &str) -> (f64, f64) {
    let sol = run.optimum().unwrap_or_else(|| panic!("not certified: {:?}", run.status));
    let nu = sol.boundary_multipliers.iter().find(|m| m.name == name).expect("the row's multiplier");
    assert_eq!(nu.kind, BoundaryKind::Inequality);
    (sol.cost, nu.value)
}

#[test]
fn an_active_integral_inequality_has_the_closed_form_cost_and_multiplier() {
    // int x dt >= 2/3: nu = 24 (b - 1/2) = 4, J = 4/3 (examples/integral_inequality.toml).
    let ocp = load_ocp("integral_inequality.toml");
    assert_eq!(ocp.integral_constraints[0].relation, Relation::AtLeast);
    let run = solve(&ocp);
    let (j, nu) = optimum_and_nu(&run, "area");
    assert!((j - 4.0 / 3.0).abs() < 1e-8, "J = {j}");
    assert!((nu - 4.0).abs() < 1e-6, "nu = {nu}");
    let sol = run.optimum().unwrap();
    // x = 2t - t^2 at t = 1/2: 0.75.
    let k = sol.t.iter().position(|&t| t >= 0.5).unwrap();
    let t = sol.t[k];
    assert!((sol.states[k][0] - (2.0 * t - t * t)).abs() < 1e-6);
    let area = sol.constraint("area").expect("reported");
    assert!(area.max_violation <= 1e-8 && area.max_value.abs() <= 1e-8, "{area:?}");
    // The integral's state is not one of the user's.
    assert_eq!(sol.state_names, ["x"]);
}

#[test]
fn an_inactive_integral_inequality_leaves_the_free_optimum_and_a_zero_multiplier() {
    // b = 0.4 < 1/2: x = t, J = 1, nu = 0, the area exceeds b by 0.1.
    let run = solve(&with_constant(load_ocp("integral_inequality.toml"), "b", 0.4));
    let (j, nu) = optimum_and_nu(&run, "area");
    assert!((j - 1.0).abs() < 1e-8, "J = {j}");
    assert!(nu.abs() < 1e-9, "nu = {nu}");
    let area = run.optimum().unwrap().constraint("area").unwrap();
    assert!((area.max_value + 0.1).abs() < 1e-8, "b - int x dt = {}", area.max_value);
    assert_eq!(area.max_violation, 0.0);
}

#[test]
fn an_upper_integral_bound_on_dido_is_active_with_the_arc_of_the_equation() {
    // Dido with length <= L: more length always adds area, so the bound is active and the
    // optimum is the circular arc of the equality version, J = -(pi/8 - 1/4).
    let text = std::fs::read_to_string(examples_common::example_path("zoo/isoperimetric_dido.toml")).unwrap();
    let text = text.replace("value = \"L\"", "upper = \"L\"");
    let Ok(Problem::Ocp(ocp)) = parse_problem("dido_le.toml", &text) else { panic!("parses") };
    assert_eq!(ocp.integral_constraints[0].relation, Relation::AtMost);
    let run = solve(&ocp);
    let (j, nu) = optimum_and_nu(&run, "length");
    let exact = -(std::f64::consts::PI / 8.0 - 0.25);
    assert!((j - exact).abs() < 1e-7, "J = {j}, exact {exact}");
    // The length's multiplier is the arc's radius R = 1/sqrt(2) (dA/dL = R), up to the
    // solver's control regularization (final weight 1e-4 here), which moves the multiplier
    // at first order (by 2.5e-4) while the cost moves at second order only.
    let eps = run.regularization.as_ref().and_then(|r| r.final_weight).expect("regularized: H is linear in y");
    assert!((nu - std::f64::consts::FRAC_1_SQRT_2).abs() < 10.0 * eps, "nu = {nu}, eps = {eps}");
}

#[test]
fn an_active_terminal_inequality_has_the_closed_form_cost_and_multiplier() {
    // x(1) <= 0.2: nu = 1 - 3a = 0.4, J = -0.14 (examples/terminal_inequality.toml).
    let run = solve(&load_ocp("terminal_inequality.toml"));
    let (j, nu) = optimum_and_nu(&run, "reach");
    assert!((j + 0.14).abs() < 1e-8, "J = {j}");
    assert!((nu - 0.4).abs() < 1e-8, "nu = {nu}");
    let sol = run.optimum().unwrap();
    let last = sol.states.last().unwrap();
    assert!((last[0] - 0.2).abs() < 1e-8, "x(1) = {}", last[0]);
    // lambda_x(1) = -1 + nu.
    assert!((sol.costates.last().unwrap()[0] + 0.6).abs() < 1e-8);
}

#[test]
fn an_inactive_terminal_inequality_leaves_the_free_optimum() {
    // a = 0.5 > 1/3: x(1) = 1/3, J = -1/6, nu = 0.
    let run = solve(&with_constant(load_ocp("terminal_inequality.toml"), "a", 0.5));
    let (j, nu) = optimum_and_nu(&run, "reach");
    assert!((j + 1.0 / 6.0).abs() < 1e-8, "J = {j}");
    assert!(nu.abs() < 1e-9, "nu = {nu}");
    let x1 = run.optimum().unwrap().states.last().unwrap()[0];
    assert!((x1 - 1.0 / 3.0).abs() < 1e-8, "x(1) = {x1}");
}

#[test]
fn an_initial_inequality_frees_the_start_within_its_bound() {
    // min int (x - 1)^2 + u^2 dt with x' = u, x(1) = 1 and x(0) <= 0.5: the start wants
    // x(0) = 1 (the target) but may be at most 0.5: active, x(0) = 0.5.
    let text = r#"
[ocp]
name = "start_bound"
t0 = 0.0
tf = 1.0
[states]
x = { final = 1.0 }
[controls]
u = {}
[dynamics]
x = "u"
[cost]
running = "(x - 1)^2 + u^2"
[[boundary_condition]]
name = "start"
equation = "x_0 <= 0.5"
"#;
    let Ok(Problem::Ocp(ocp)) = parse_problem("start.toml", text) else { panic!("parses") };
    let run = solve(&ocp);
    let (j, nu) = optimum_and_nu(&run, "start");
    // e = x - 1 obeys e'' = e with e(0) = -1/2, e(1) = 0: e = -sinh(1 - t)/(2 sinh 1),
    // J = int e^2 + e'^2 dt = [e e']_0^1 = -e(0) e'(0) = (1/4) cosh 1 / sinh 1.
    let exact = 0.25 / 1.0_f64.tanh();
    assert!((j - exact).abs() < 1e-8, "J = {j}, exact {exact}");
    // lambda(t0) = -nu dpsi/dx_0 = -nu and u = -lambda/2 = e', so nu = 2 e'(0) = coth 1.
    let coth1 = 1.0 / 1.0_f64.tanh();
    assert!((nu - coth1).abs() < 1e-6, "nu = {nu}, coth 1 = {coth1}");
    assert!((run.optimum().unwrap().states[0][0] - 0.5).abs() < 1e-9);
}

#[test]
fn a_two_sided_boundary_condition_gives_two_rows_and_the_relations_are_printed() {
    let text = std::fs::read_to_string(examples_common::example_path("terminal_inequality.toml")).unwrap();
    let text = text.replace("constraint = \"x_f <= a\"", "constraint = \"0.1 <= x_f <= a\"");
    let Ok(Problem::Ocp(ocp)) = parse_problem("two.toml", &text) else { panic!("parses") };
    let names: Vec<&str> = ocp.boundary_equations.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["reach_lower", "reach_upper"]);
    assert!(ocp.boundary_equations.iter().all(|b| b.kind == BoundaryKind::Inequality));
    let shown = ocp.to_string();
    assert!(shown.contains("reach_upper: x_f - a <= 0"), "{shown}");
    let run = solve(&ocp);
    let sol = run.optimum().unwrap();
    assert!((sol.cost + 0.14).abs() < 1e-8);
    let nu: Vec<f64> = sol.boundary_multipliers.iter().map(|m| m.value).collect();
    assert!(nu[0].abs() < 1e-9 && (nu[1] - 0.4).abs() < 1e-8, "{nu:?}");
}

#[test]
fn an_integral_needs_one_kind_of_bound_and_a_condition_one_formula() {
    let base = std::fs::read_to_string(examples_common::example_path("integral_inequality.toml")).unwrap();
    let both = base.replace("lower = \"b\"", "lower = \"b\"\nvalue = 1.0");
    let err = parse_problem("both.toml", &both).unwrap_err().to_string();
    assert!(err.contains("integral constraint `area` has `value` and a bound") && err.contains("not both"), "{err}");
    assert!(err.contains("both.toml:"), "located: {err}");
    let crossed = base.replace("lower = \"b\"", "lower = 5.0\nupper = \"b\"");
    let err = parse_problem("crossed.toml", &crossed).unwrap_err().to_string();
    assert!(err.contains("has `lower` = 5 above `upper` = 0.666") && err.contains("crossed.toml:"), "{err}");
    let none = base.replace("lower = \"b\"", "");
    let err = parse_problem("none.toml", &none).unwrap_err().to_string();
    assert!(err.contains("needs either `value`"), "{err}");
    let t = std::fs::read_to_string(examples_common::example_path("terminal_inequality.toml")).unwrap();
    let two = t.replace("constraint = \"x_f <= a\"", "constraint = \"x_f <= a\"\nequation = \"x_f = a\"");
    let err = parse_problem("two.toml", &two).unwrap_err().to_string();
    assert!(err.contains("exactly one of `equation` and `constraint`"), "{err}");
    let strict = t.replace("x_f <= a", "x_f < a");
    let err = parse_problem("strict.toml", &strict).unwrap_err().to_string();
    assert!(err.contains("`reach` must be an inequality with `<=` or `>=`"), "{err}");
}

/// `min int_0^1 (x - sin 2 pi t)^2 + u^2 dt`, `x' = u`, both ends free, with `BC`.
fn tracking(bc: &str) -> Ocp {
    let text = format!(
        "[ocp]\nname = \"tracking\"\nt0 = 0.0\ntf = 1.0\n[states]\nx = {{}}\n[controls]\nu = {{}}\n[dynamics]\nx = \"u\"\n\
         [cost]\nrunning = \"(x - sin(2*pi*t))^2 + u^2\"\n[[boundary_condition]]\nname = \"link\"\n{bc}\n"
    );
    match parse_problem("tracking.toml", &text) {
        Ok(Problem::Ocp(o)) => *o,
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_periodic_condition_links_both_ends_with_one_multiplier() {
    // x'' = x - sin(2 pi t) with x(0) = x(1) and lambda(0) = lambda(1) (both = nu): the
    // periodic solution x = A sin(2 pi t), A = 1/(1 + 4 pi^2), J = 2 pi^2 A.
    let run = solve(&tracking("equation = \"x_f = x_0\""));
    let sol = run.optimum().expect("certified");
    let a = 1.0 / (1.0 + 4.0 * std::f64::consts::PI.powi(2));
    let exact = 2.0 * std::f64::consts::PI.powi(2) * a;
    assert!((sol.cost - exact).abs() < 1e-8, "J = {}, exact {exact}", sol.cost);
    let (x0, x1) = (sol.states[0][0], sol.states.last().unwrap()[0]);
    assert!(x0.abs() < 1e-8 && x1.abs() < 1e-8, "x(0) = {x0}, x(1) = {x1}");
    let (l0, l1) = (sol.costates[0][0], sol.costates.last().unwrap()[0]);
    assert!((l0 - l1).abs() < 1e-8, "lambda(0) = {l0}, lambda(1) = {l1}");
}

#[test]
fn an_inequality_linking_both_ends_is_active_or_inactive() {
    // min int_0^1 u^2 dt, x' = u, x(0) = 0, x(1) free, x(1) - x(0) >= d: u = max(d, 0),
    // J = max(d, 0)^2; lambda(1) = nu dpsi/dx_f = -nu and u = -lambda/2, so nu = 2 max(d, 0).
    let problem = |d: f64| {
        let text = format!(
            "[ocp]\nname = \"rise\"\nt0 = 0.0\ntf = 1.0\n[states]\nx = {{ initial = 0.0 }}\n[controls]\nu = {{}}\n\
             [dynamics]\nx = \"u\"\n[cost]\nrunning = \"u^2\"\n[[boundary_condition]]\nname = \"link\"\n\
             constraint = \"x_f - x_0 >= {d}\"\n"
        );
        match parse_problem("rise.toml", &text) {
            Ok(Problem::Ocp(o)) => *o,
            other => panic!("{other:?}"),
        }
    };
    for d in [0.5, -0.5] {
        let run = solve(&problem(d));
        let (j, nu) = optimum_and_nu(&run, "link");
        let active = d.max(0.0);
        assert!((j - active * active).abs() < 1e-9, "d = {d}: J = {j}");
        assert!((nu - 2.0 * active).abs() < 1e-8, "d = {d}: nu = {nu}");
    }
}
