//! The Rust API and the problem file build the same `Ocp`, and every example parses,
//! validates and has the sizes of the paper's problem.

use pontryagin::expr::{sin, Expr};
use pontryagin::ocp::*;
use pontryagin::problem_file::{parse_problem, read_problem_file, Problem};

fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The one-link manipulator of examples/one_link.toml, written with the Rust API.
fn one_link_api() -> Ocp {
    let mut b = Ocp::builder("one_link");
    b.description("one-link manipulator, |u| <= 10, x2 <= 0.4 by FDA (paper sec. 4, eqs 30-32)");
    let g = b.constant("g", 9.8);
    let l = b.constant("l", 1.0);
    let m = b.constant("m", 2.0);
    let v = b.constant("v", 6.0);
    let dt = b.constant("dt", 0.001);
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    b.bounds(&u, -10.0, 10.0);
    b.horizon(0.0, 2.0).initial_state([0.0, 0.0]).final_state([0.4, 0.0]);
    let ml2 = &m * l.powi(2);
    b.dynamics(&x1, &x2);
    b.dynamics(&x2, -&g / &l * sin(&x1) - &v / &ml2 * &x2 + &u / &ml2);
    b.running_cost(0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2)));
    b.state_constraint("speed", x2.at_most(0.4), StateConstraintMethod::fda(&dt));
    b.multiplier_scale(homotopy_parameter());
    b.homotopy_powers(HomotopyPowers::default());
    b.aux_dynamics(&x2, -&g / &l * &x1 - &v / &ml2 * &x2 + &u / &ml2);
    b.schedule(Schedule {
        name: "auto".into(),
        stages: vec![Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Automatic { from: 0.0, to: 1.0, spacing: Spacing::Linear },
        }],
    });
    b.schedule(Schedule {
        name: "paper".into(),
        stages: vec![Stage {
            parameter: ContinuationParameter::Homotopy,
            path: StagePath::Values(vec![0.0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1.0]),
        }],
    });
    b.build().expect("the API model is valid")
}

#[test]
fn file_and_api_give_the_same_one_link() {
    let from_file = read_ocp_file(example("one_link.toml")).unwrap_or_else(|e| panic!("{e}"));
    let from_api = one_link_api();
    // field by field first, for a readable failure
    assert_eq!(from_file.constants, from_api.constants);
    assert_eq!(from_file.states, from_api.states);
    assert_eq!(from_file.controls, from_api.controls);
    assert_eq!(from_file.dynamics, from_api.dynamics);
    assert_eq!(from_file.running_cost, from_api.running_cost);
    assert_eq!(from_file.state_constraints, from_api.state_constraints);
    assert_eq!(from_file.homotopy, from_api.homotopy);
    assert_eq!(from_file, from_api);
}

#[test]
fn constants_stay_symbols() {
    let ocp = read_ocp_file(example("one_link.toml")).unwrap();
    // dt is a named symbol in the method, its value in the constants table
    match &ocp.state_constraints[0].method {
        StateConstraintMethod::Fda { dt, kappa, softness } => {
            assert_eq!(softness.as_constant(), Some(0.0));
            assert_eq!(dt, &Expr::symbol("dt"));
            assert_eq!(ocp.eval_value(dt, 1.0).unwrap(), 0.001);
            assert_eq!(kappa.as_constant(), Some(0.0));
        }
        other => panic!("expected FDA, got {other:?}"),
    }
    assert!(ocp.dynamics[1].depends_on(&Expr::symbol("g")));
    // the dynamics evaluate to the paper's numbers: -9.8 sin x1 - 3 x2 + 0.5 u
    let (x1, x2, u) = (0.3, -0.2, 4.0);
    let val = ocp.dynamics[1]
        .eval(&|n: &str| match n {
            "x1" => Some(x1),
            "x2" => Some(x2),
            "u" => Some(u),
            _ => ocp.constant_value(n),
        })
        .unwrap();
    let expect = -9.8 * f64::sin(x1) - 3.0 * x2 + 0.5 * u;
    assert!((val - expect).abs() < 1e-14, "{val} vs {expect}");
}

#[test]
fn every_example_parses_and_validates() {
    let dir = format!("{}/examples", env!("CARGO_MANIFEST_DIR"));
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let p = read_problem_file(&path).unwrap_or_else(|e| panic!("{}:\n{e}", path.display()));
            if let Problem::Ocp(o) = &p {
                o.validate().unwrap();
            }
            count += 1;
        }
    }
    assert!(count >= 7, "found only {count} examples");
}

#[test]
fn examples_have_the_papers_structure() {
    let vdp = read_ocp_file(example("van_der_pol.toml")).unwrap();
    assert_eq!((vdp.states.len(), vdp.controls.len()), (2, 1));
    assert_eq!(vdp.horizon.tf, FinalTime::Fixed(5.0));
    assert!(vdp.states.iter().all(|s| s.terminal == EndCondition::Free));
    // x1 >= -0.4 normalized to g = -0.4 - x1 <= 0
    let g = &vdp.state_constraints[0].g;
    let at = |x1: f64| g.eval(&|n: &str| (n == "x1").then_some(x1)).unwrap();
    assert_eq!(at(-0.4), 0.0);
    assert!(at(0.0) < 0.0 && at(-1.0) > 0.0);
    // the dt stage starts at 0.1 and ends at the declared 0.001
    let sched = vdp.homotopy.default_schedule().unwrap();
    let dt = ContinuationParameter::Constant("dt".into());
    assert_eq!(sched.start_value(&dt), Some(0.1));
    assert_eq!(sched.stages[1].path.end(), vdp.constant_value("dt").unwrap());
    assert_eq!(sched.start_value(&ContinuationParameter::Homotopy), Some(0.0));

    let free = read_ocp_file(example("one_link_unconstrained.toml")).unwrap();
    assert!(free.state_constraints.is_empty());
    let one = read_ocp_file(example("one_link.toml")).unwrap();
    assert_eq!(free.dynamics, one.dynamics);
    let paper = one.homotopy.schedule("paper").unwrap();
    assert_eq!(paper.stages[0].path, StagePath::Values(vec![0.0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1.0]));
}

#[test]
fn api_errors_are_collected() {
    let mut b = Ocp::builder("bad");
    let x = b.state("x");
    let y = b.state("y");
    let u = b.control("u");
    b.bounds(&u, 1.0, -1.0);
    b.dynamics(&x, &u + Expr::symbol("w"));
    b.initial_state([0.0]);
    let errs = b.build().unwrap_err().0;
    let kinds: Vec<&ModelErrorKind> = errs.iter().map(|e| &e.kind).collect();
    assert!(kinds.iter().any(|k| matches!(k, ModelErrorKind::MissingDynamics { state } if state == "y")), "{errs:?}");
    assert!(kinds.iter().any(|k| matches!(k, ModelErrorKind::SizeMismatch { expected: 2, found: 1, .. })));
    assert!(kinds.iter().any(|k| matches!(k, ModelErrorKind::BoundsReversed { .. })));
    assert!(kinds.iter().any(|k| matches!(k, ModelErrorKind::UnknownSymbol { name, .. } if name == "w")));
    let _ = y;
}

#[test]
fn two_sided_and_equation_forms() {
    let text = r#"
[ocp]
tf = 1.0
[states]
x = { initial = 0.0 }
v = { initial = 0.0 }
[controls]
u = {}
[dynamics]
x = "v"
v = "u"
[cost]
running = "u^2"
terminal = "(x - 1)^2"
[[state_constraint]]
name = "vel"
constraint = "-3 <= v <= 3"
method = "penalty"
eps = 1e-3
[[mixed_constraint]]
constraint = "u + v <= 2"
[[boundary_condition]]
equation = "x_f = 2*v_f"
"#;
    let Problem::Ocp(ocp) = parse_problem("t.toml", text).unwrap_or_else(|e| panic!("{e}")) else { panic!() };
    let names: Vec<&str> = ocp.state_constraints.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["vel_lower", "vel_upper"]);
    let v = Expr::symbol("v");
    assert_eq!(ocp.state_constraints[0].g, Expr::constant(-3.0) - &v);
    assert_eq!(ocp.state_constraints[1].g, &v - 3.0);
    assert_eq!(ocp.mixed_constraints[0].name, "mixed1");
    assert_eq!(ocp.boundary_equations[0].psi, Expr::symbol("x_f") - 2.0 * Expr::symbol("v_f"));
    assert_eq!(ocp.state_constraints[0].method, StateConstraintMethod::penalty(1e-3));
}

/// Every section of the format at once (the homotopy block of docs/problem-format.md).
#[test]
fn full_featured_file() {
    let text = r#"
[ocp]
name = "full"
t0 = 0.0
tf = { guess = 1.5, lower = 0.5, upper = 4.0 }

[constants]
g = 9.8
l = 1.0
m = 2.0
v = 6.0
dt = 0.001
w = 0.5

[states]
x1 = { initial = 0.0, final = 0.1 }
x2 = { initial = "w/2", final = "free" }

[controls]
u = { upper = "10*(2 - c)" }

[parameters]
b = { guess = 1.0, lower = 0.0, upper = 2.0 }

[dynamics]
x1 = "x2"
x2 = """
  -g/l*sin(x1) - v/(m*l^2)*x2
  + b*u/(m*l^2)"""

[cost]
running = "u^2"
terminal = "tf + (x2 - 1)^2"

[[state_constraint]]
constraint = "x2 <= 0.4"
method = "taylor"
dt = "dt"
order = 2
kappa = "0.05*(1 - c)"

[[state_constraint]]
constraint = "x1 >= -1"
method = "scop"

[[integral_constraint]]
name = "energy"
integrand = "u^2"
value = 10.0

[[boundary_condition]]
name = "periodic"
equation = "x1_f = x1_0 + b*0"

[homotopy]
multiplier_scale = "c"
powers = { system = 2, cost = 1, boundary = 3, parameters = 1 }

[homotopy.aux]
running_cost = "u^2 + x1^2"
terminal_cost = "0"

[homotopy.aux.dynamics]
x2 = "-g/l*x1 - v/(m*l^2)*x2 + u/(m*l^2)"

[homotopy.aux.initial]
x1 = 0.0
[homotopy.aux.final]
x1 = 0.2

[homotopy.aux.boundary_condition]
periodic = "x1_f = 0"

[homotopy.aux.parameters]
b = 1.0

[homotopy.schedules]
auto  = [ { parameter = "c", from = 0.0, to = 1.0 },
          { parameter = "dt", from = 0.1, to = 0.001, scale = "log" } ]
paper = [ { parameter = "c", values = [0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1] } ]
"#;
    let Problem::Ocp(ocp) = parse_problem("full.toml", text).unwrap_or_else(|e| panic!("{e}")) else { panic!() };
    assert_eq!(ocp.horizon.tf, FinalTime::Free { guess: 1.5, lower: Some(0.5), upper: Some(4.0) });
    assert_eq!(ocp.states[1].terminal, EndCondition::Free);
    assert_eq!(ocp.eval_value(ocp.states[1].initial.value().unwrap(), 1.0).unwrap(), 0.25);
    assert_eq!(ocp.controls[0].lower, None);
    assert_eq!(ocp.eval_value(ocp.controls[0].upper.as_ref().unwrap(), 0.0).unwrap(), 20.0);
    assert!(ocp.dynamics[1].depends_on(&Expr::symbol("b")));
    assert!(ocp.terminal_cost.depends_on(&final_time()));
    assert!(matches!(ocp.state_constraints[0].method, StateConstraintMethod::Taylor { order: 2, .. }));
    assert_eq!(ocp.state_constraints[1].method, StateConstraintMethod::Scop);
    assert_eq!(ocp.integral_constraints[0].name, "energy");
    let h = &ocp.homotopy;
    assert_eq!(h.powers, HomotopyPowers { system: 2.0, cost: 1.0, boundary: 3.0, parameters: 1.0 });
    assert_eq!(h.aux.dynamics[0], None);
    assert!(h.aux.dynamics[1].is_some());
    assert_eq!(h.aux.initial[0], Some(Expr::constant(0.0)));
    assert_eq!(h.aux.terminal[0], Some(Expr::constant(0.2)));
    assert_eq!(h.aux.boundary_equations[0], Some(Expr::symbol("x1_f") - 0.0));
    assert_eq!(h.aux.parameter_start, vec![Some(1.0)]);
    assert_eq!(h.schedules.len(), 2);
    assert_eq!(
        h.schedules[0].stages[1].path,
        StagePath::Automatic { from: 0.1, to: 0.001, spacing: Spacing::Logarithmic }
    );
}
