//! `[tables]` (issue #17 item 5): tabulated data in formulas, natural cubic splines (C2),
//! differentiated exactly by the expression layer; the same problem with the closed form
//! the table samples gives the same optimum to the interpolation error.

mod examples_common;

use examples_common::{example_path, load_ocp};
use pontryagin::expr::Expr;
use pontryagin::indirect::{solve_ocp, RunStatus, SolveSettings};
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::ScheduleChoice;

/// `f2(x1, x2 = 0, u = 0)` of a problem's second state equation.
fn f2_at(ocp: &pontryagin::ocp::Ocp, x1: f64, x2: f64) -> f64 {
    ocp.dynamics[1]
        .eval(&|n: &str| match n {
            "x1" => Some(x1),
            "x2" => Some(x2),
            "u" => Some(0.0),
            _ => ocp.constant_value(n),
        })
        .unwrap()
}

#[test]
fn a_tabulated_sine_gives_the_closed_form_optimum_to_the_interpolation_error() {
    let tab = load_ocp("tables.toml");
    let closed = load_ocp("zoo/one_link_plain.toml"); // the same problem with sin(x1)
    let run = |o| solve_ocp(o, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let (rt, rc) = (run(&tab), run(&closed));
    let (st, sc) = (rt.optimum().expect("table problem certified"), rc.optimum().expect("closed form certified"));
    // The interpolation error of sin over the trajectory's range (x2 = 0: the friction
    // table is exact), and the first-order bound on the cost it moves:
    // |dJ| <= tf max|lambda_x2| (g/l) max|gsin - sin| (times 2 for the second-order rest).
    let (lo, hi) = sc.states.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x[0]), b.max(x[0])));
    let err = (0..=2000)
        .map(|k| lo + (hi - lo) * f64::from(k) / 2000.0)
        .map(|x1| (f2_at(&tab, x1, 0.0) - f2_at(&closed, x1, 0.0)).abs() / 9.8)
        .fold(0.0_f64, f64::max);
    assert!(err > 0.0 && err < 1e-6, "interpolation error {err:e}");
    let lam2 = sc.costates.iter().fold(0.0_f64, |m, l| m.max(l[1].abs()));
    let bound = 2.0 * 2.0 * lam2 * 9.8 * err;
    let dj = (st.cost - sc.cost).abs();
    assert!(dj <= bound, "|J_table - J_closed| = {dj:e} > bound {bound:e}");
    // The friction table reproduces 3 x2 exactly (the spline reproduces linear data).
    for (x1, x2) in [(0.1, 0.37), (0.7, -0.4)] {
        let d = f2_at(&tab, x1, x2) - f2_at(&tab, x1, 0.0);
        assert!((d + 3.0 * x2).abs() < 1e-13, "friction at ({x1}, {x2}): {d}");
    }
}

#[test]
fn derivatives_of_a_table_are_the_splines_derivatives() {
    let tab = load_ocp("tables.toml");
    let x1 = Expr::symbol("x1");
    let x2 = Expr::symbol("x2");
    let f = &tab.dynamics[1];
    let at = |e: &Expr, a: f64, b: f64| {
        e.eval(&|n: &str| match n {
            "x1" => Some(a),
            "x2" => Some(b),
            "u" => Some(0.0),
            _ => tab.constant_value(n),
        })
        .unwrap()
    };
    // d f2 / dx1 = -(g/l) gsin'(x1) ~ -(g/l) cos(x1); d f2 / dx2 = -3 exactly.
    let d1 = f.diff(&x1);
    let d2 = f.diff(&x2);
    for a in [0.0, 0.13, 0.31] {
        assert!((at(&d1, a, 0.2) + 9.8 * a.cos()).abs() < 1e-4 * 9.8, "at {a}: {}", at(&d1, a, 0.2));
        assert!((at(&d2, a, 0.2) + 3.0).abs() < 1e-12);
        // Against central differences of the spline itself (consistent to rounding).
        let h = 1e-5;
        let fd = (at(f, a + h, 0.2) - at(f, a - h, 0.2)) / (2.0 * h);
        assert!((fd - at(&d1, a, 0.2)).abs() < 1e-7, "fd {fd} vs {}", at(&d1, a, 0.2));
    }
    // The printed derivative names the table's derivative.
    assert!(d1.to_string().contains("gsin_x(x1)"), "{d1}");
    // The compiled tape gives the same values as the expression.
    let tape = pontryagin::expr::Tape::compile(std::slice::from_ref(&d1), &[x1.clone(), x2.clone(), Expr::symbol("u"), Expr::symbol("g"), Expr::symbol("l"), Expr::symbol("m"), Expr::symbol("dt")]).unwrap();
    let mut out = [0.0];
    tape.eval(&[0.13, 0.2, 0.0, 9.8, 1.0, 2.0, 0.001], &mut out, &mut tape.scratch());
    assert!((out[0] - at(&d1, 0.13, 0.2)).abs() < 1e-14);
}

#[test]
fn a_point_outside_a_table_is_an_error_naming_the_table_and_the_time() {
    // gsin known only on [-0.5, 0.2] while x1 must reach 0.4.
    let text = std::fs::read_to_string(example_path("tables.toml")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let k = lines.iter().position(|l| l.starts_with("x = [-0.5, -0.45")).unwrap();
    for (j, prefix) in [(k, "x = ["), (k + 1, "y = [")] {
        let cells: Vec<&str> = lines[j][5..lines[j].len() - 1].split(", ").take(15).collect();
        lines[j] = format!("{prefix}{}]", cells.join(", "));
    }
    let Ok(Problem::Ocp(ocp)) = parse_problem("short.toml", &lines.join("\n")) else { panic!("parses") };
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let RunStatus::Stopped { diagnostic: Some(d), .. } = &run.status else { panic!("{:?}", run.status) };
    assert!(d.contains("the table `gsin` was evaluated at argument 1 = "), "{d}");
    assert!(d.contains("outside its data range [-0.5, 0.2]"), "{d}");
}

#[test]
fn table_errors_in_the_file_are_located() {
    let base = std::fs::read_to_string(example_path("tables.toml")).unwrap();
    let err = |text: &str| parse_problem("t.toml", text).unwrap_err().to_string();
    let e = err(&base.replace("x = [-0.5, 0.0, 0.5, 1.0]", "x = [-0.5, 0.5, 0.0, 1.0]"));
    assert!(e.contains("table `friction`: `x` must increase strictly") && e.contains("t.toml:"), "{e}");
    assert!(!e.contains("unknown function"), "a bad table's calls are not reported again: {e}");
    let e = err(&base.replace("friction(x1, x2)", "friction(x1)"));
    assert!(e.contains("table `friction` takes 2 arguments, found 1"), "{e}");
    let e = err(&base.replace("[tables.friction]", "[tables.sin]").replace("friction(x1, x2)", "3*x2"));
    assert!(e.contains("table name `sin` is a built-in function"), "{e}");
    let e = err(&base.replace("[tables.friction]", "[tables.g]").replace("friction(x1, x2)", "3*x2"));
    assert!(e.contains("table name `g` is declared already"), "{e}");
    let e = err(&base.replace("z = [[-3.0, 0.0, 3.0], ", "z = ["));
    assert!(e.contains("`z` has 3 rows for 4 points of `x`"), "{e}");
}
