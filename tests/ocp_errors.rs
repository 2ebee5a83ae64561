//! Every kind of bad input gets an error naming file:line:column and the offending text.
//! The rendered messages are insta snapshots (tests/snapshots/); they are a public
//! interface, review changes to them like changes to an API.

use pontryagin::problem_file::parse_problem;

/// A valid one-state OCP to which each test applies one defect.
const BASE: &str = r#"[ocp]
name = "base"
tf = 1.0

[constants]
k = 2.0

[states]
x = { initial = 0.0, final = 1.0 }
v = { initial = 0.0, final = 0.0 }

[controls]
u = { lower = -1.0, upper = 1.0 }

[dynamics]
x = "v"
v = "-k*x + u"

[cost]
running = "u^2"
"#;

fn error_of(text: &str) -> String {
    match parse_problem("problem.toml", text) {
        Ok(p) => panic!("expected an error, got {p:?}"),
        Err(e) => e.to_string(),
    }
}

fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "`{from}` not in BASE");
    BASE.replacen(from, to, 1)
}

#[test]
fn base_is_valid() {
    parse_problem("problem.toml", BASE).unwrap();
}

#[test]
fn toml_syntax_error() {
    insta::assert_snapshot!(error_of(&with("running = \"u^2\"", "running = \"u^2")));
}

#[test]
fn formula_syntax_error() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*x + * u\"")));
}

#[test]
fn formula_error_after_escape() {
    // `\u0078` is `x`: the caret must still land on the `)` in the file
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*\\u0078 + u)\"")));
}

#[test]
fn formula_error_in_multiline_string() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"\"\"\n  -k*x\n  + u +\"\"\"")));
}

#[test]
fn unknown_symbol_with_suggestion() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-kk*x + u\"")));
}

#[test]
fn unknown_symbol_without_suggestion() {
    insta::assert_snapshot!(error_of(&with("running = \"u^2\"", "running = \"u^2 + weight*x^2\"")));
}

#[test]
fn unknown_function() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*sinn(x) + u\"")));
}

#[test]
fn wrong_arity() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*atan2(x) + u\"")));
}

#[test]
fn duplicate_name() {
    insta::assert_snapshot!(error_of(&with("u = { lower", "x = { lower")));
}

#[test]
fn duplicate_key_in_table() {
    insta::assert_snapshot!(error_of(&with("x = \"v\"", "x = \"v\"\nx = \"u\"")));
}

#[test]
fn state_without_dynamics() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"\n", "")));
}

#[test]
fn dynamics_for_undeclared_state() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*x + u\"\nw = \"x\"")));
}

#[test]
fn dynamics_for_a_control() {
    insta::assert_snapshot!(error_of(&with("v = \"-k*x + u\"", "v = \"-k*x + u\"\nu = \"x\"")));
}

#[test]
fn bounds_reversed() {
    insta::assert_snapshot!(error_of(&with("u = { lower = -1.0, upper = 1.0 }", "u = { lower = 1.0, upper = -1.0 }")));
}

#[test]
fn non_numeric_constant() {
    insta::assert_snapshot!(error_of(&with("k = 2.0", "k = \"2*pi\"")));
}

#[test]
fn control_in_state_constraint() {
    let text = format!("{BASE}\n[[state_constraint]]\nname = \"limit\"\nconstraint = \"v + u <= 1\"\nmethod = \"fda\"\ndt = 0.01\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn state_in_a_bound() {
    insta::assert_snapshot!(error_of(&with("upper = 1.0 }", "upper = \"1 + x\" }")));
}

#[test]
fn state_in_boundary_equation() {
    let text = format!("{BASE}\n[[boundary_condition]]\nname = \"link\"\nequation = \"x = v_f\"\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn unknown_method() {
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v <= 1\"\nmethod = \"fdx\"\ndt = 0.01\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn method_field_that_does_not_apply() {
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v <= 1\"\nmethod = \"penalty\"\neps = 0.01\ndt = 0.01\n");
    insta::assert_snapshot!(error_of(&text));
}

/// The FDA softness must be a value >= 0; the error names the constraint and the place.
#[test]
fn negative_fda_softness_is_an_error() {
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v <= 1\"\nmethod = \"fda\"\ndt = 0.01\nsoftness = \"-1e-3*(1 - c)\"\n");
    let err = error_of(&text);
    assert!(err.contains("softness") && err.contains("must be >= 0") && err.contains("-0.001"), "{err}");
    // The place is the softness value: the last line of the text, after `softness = `.
    let line = text.lines().count();
    assert!(err.contains(&format!("problem.toml:{line}:12")), "{err}");
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v <= 1\"\nmethod = \"penalty\"\neps = 0.01\nsoftness = 0.1\n");
    let err = error_of(&text);
    assert!(err.contains("`softness` does not apply to method \"penalty\""), "{err}");
}

#[test]
fn constraint_not_an_inequality() {
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v = 1\"\nmethod = \"fda\"\ndt = 0.01\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn nonpositive_fda_step() {
    let text = format!("{BASE}\n[[state_constraint]]\nconstraint = \"v <= 1\"\nmethod = \"fda\"\ndt = -0.01\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn unknown_field_with_suggestion() {
    insta::assert_snapshot!(error_of(&with("u = { lower = -1.0, upper", "u = { lowr = -1.0, upper")));
}

#[test]
fn unknown_table() {
    insta::assert_snapshot!(error_of(&with("[cost]", "[costs]")));
}

#[test]
fn missing_final_time() {
    insta::assert_snapshot!(error_of(&with("tf = 1.0\n", "")));
}

#[test]
fn wrong_type() {
    insta::assert_snapshot!(error_of(&with("tf = 1.0", "tf = true")));
}

#[test]
fn reserved_name() {
    insta::assert_snapshot!(error_of(&with("k = 2.0", "c = 2.0")));
}

#[test]
fn boundary_symbol_clash() {
    insta::assert_snapshot!(error_of(&with("k = 2.0", "k = 2.0\nx_0 = 1.0")));
}

#[test]
fn mixed_constraint_without_control() {
    let text = format!("{BASE}\n[[mixed_constraint]]\nname = \"m\"\nconstraint = \"x <= 2\"\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn stage_ends_off_the_declared_value() {
    let text = format!(
        "{}\n[homotopy.schedules]\nauto = [ {{ parameter = \"k\", from = 1.0, to = 3.0 }} ]\n",
        BASE
    );
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn stage_for_unknown_parameter() {
    let text = format!("{BASE}\n[homotopy.schedules]\nauto = [ {{ parameter = \"dtt\", from = 1.0, to = 2.0 }} ]\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn aux_value_for_free_end() {
    let text = with("v = { initial = 0.0, final = 0.0 }", "v = { initial = 0.0 }") + "\n[homotopy.aux.final]\nv = 0.5\n";
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn several_errors_at_once() {
    let text = with("v = \"-k*x + u\"", "v = \"-k*y + w\"");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn not_a_problem_file() {
    insta::assert_snapshot!(error_of("[package]\nname = \"x\"\n"));
}

// ---- [definitions] ----

/// BASE with a `[definitions]` table after the constants.
fn with_definitions(definitions: &str) -> String {
    with("k = 2.0\n", &format!("k = 2.0\n\n[definitions]\n{definitions}"))
}

#[test]
fn definitions_are_valid_in_base() {
    parse_problem("problem.toml", &with_definitions("spring = \"-k*x\"\n").replacen("v = \"-k*x + u\"", "v = \"spring + u\"", 1)).unwrap();
}

#[test]
fn definition_unknown_symbol() {
    insta::assert_snapshot!(error_of(&with_definitions("spring = \"-k*xx\"\n")));
}

#[test]
fn definition_shadows_a_constant() {
    insta::assert_snapshot!(error_of(&with_definitions("k = \"2*x\"\n")));
}

#[test]
fn definition_with_reserved_name() {
    insta::assert_snapshot!(error_of(&with_definitions("t0 = \"2*k\"\n")));
}

#[test]
fn definition_used_before_it_is_defined() {
    insta::assert_snapshot!(error_of(&with_definitions("force = \"spring + u\"\nspring = \"-k*x\"\n")));
}

#[test]
fn definitions_in_a_cycle() {
    insta::assert_snapshot!(error_of(&with_definitions("a = \"2*b\"\nb = \"a + x\"\n")));
}

#[test]
fn definition_uses_itself() {
    insta::assert_snapshot!(error_of(&with_definitions("a = \"a + x\"\n")));
}

#[test]
fn definition_defined_twice() {
    insta::assert_snapshot!(error_of(&with_definitions("a = \"x\"\na = \"v\"\n")));
}

#[test]
fn definition_syntax_error() {
    insta::assert_snapshot!(error_of(&with_definitions("a = \"2*(x + v\"\n")));
}

#[test]
fn definition_with_a_state_in_a_bound() {
    let text = with_definitions("limit = \"1 + x\"\n").replacen("upper = 1.0 }", "upper = \"limit\" }", 1);
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn definition_with_a_control_in_a_state_constraint_two_levels_down() {
    let text = with_definitions("power = \"u*v\"\nload = \"x + 2*power\"\n")
        + "\n[[state_constraint]]\nname = \"limit\"\nconstraint = \"load <= 1\"\nmethod = \"fda\"\ndt = 0.01\n";
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn definition_with_a_state_in_the_final_time() {
    let text = with_definitions("T = \"1 + x\"\n").replacen("tf = 1.0", "tf = \"T\"", 1);
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn unknown_symbol_suggests_a_definition() {
    let text = with_definitions("spring = \"-k*x\"\n").replacen("v = \"-k*x + u\"", "v = \"sprng + u\"", 1);
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn stage_moving_a_definition() {
    let text = with_definitions("k2 = \"2*k\"\n") + "\n[homotopy.schedules]\nauto = [ { parameter = \"k2\", from = 1.0, to = 4.0 } ]\n";
    insta::assert_snapshot!(error_of(&text));
}

// ---- plain BVP files ----

const BVP: &str = r#"[bvp]
interval = [0.0, 1.0]

[variables]
y = { guess = 0.0 }
yp = { guess = 0.0 }

[ode]
y = "yp"
yp = "-exp(y)"

[[boundary_condition]]
equation = "y_a = 0"

[[boundary_condition]]
equation = "y_b = 0"
"#;

fn bvp_with(from: &str, to: &str) -> String {
    assert!(BVP.contains(from), "`{from}` not in BVP");
    BVP.replacen(from, to, 1)
}

#[test]
fn bvp_base_is_valid() {
    parse_problem("problem.toml", BVP).unwrap();
}

#[test]
fn bvp_wrong_number_of_conditions() {
    insta::assert_snapshot!(error_of(&bvp_with("[[boundary_condition]]\nequation = \"y_b = 0\"\n", "")));
}

#[test]
fn bvp_interval_size() {
    insta::assert_snapshot!(error_of(&bvp_with("interval = [0.0, 1.0]", "interval = [0.0, 0.5, 1.0]")));
}

#[test]
fn bvp_guess_table_size_mismatch() {
    let text = format!("{BVP}\n[guess_table]\nt = [0.0, 0.5, 1.0]\ny = [0.0, 0.1]\n");
    insta::assert_snapshot!(error_of(&text));
}

/// The guess table's mesh must span the interval and not decrease, else the solve would
/// run on another interval or refuse the mesh without a place: each is an error at `t`.
#[test]
fn bvp_guess_table_mesh_must_span_the_interval_in_order() {
    for (t, expected) in [
        ("[0.0, 0.5, 2.0]", "the guess mesh `t` runs from 0 to 2, but the interval is [0, 1]"),
        ("[0.2, 0.5, 1.0]", "the guess mesh `t` runs from 0.2 to 1, but the interval is [0, 1]"),
        ("[0.0, 0.7, 0.5, 1.0]", "the guess mesh `t` must increase: t[2] = 0.5 follows t[1] = 0.7"),
        ("[1.0]", "the guess mesh `t` needs at least 2 values, found 1"),
        ("[0.0, nan, 1.0]", "the guess mesh `t` has a value that is not a finite number: t[1] = NaN"),
    ] {
        let n = t.matches(',').count() + 1;
        let y = vec!["0.0"; n].join(", ");
        let text = format!("{BVP}\n[guess_table]\nt = {t}\ny = [{y}]\n");
        let err = error_of(&text);
        assert!(err.contains(expected), "{t}: {err}");
        let line = text.lines().position(|l| l.starts_with("t = ")).unwrap() + 1;
        assert!(err.contains(&format!("problem.toml:{line}:5")), "{t}: {err}");
    }
    // With an interior point, which appears twice.
    let text = format!("{}\n[guess_table]\nt = [0.0, 0.5, 0.5, 1.0]\ny = [0.0, 0.1, 0.1, 0.0]\n", bvp_with("interval = [0.0, 1.0]", "interval = [0.0, 1.0]\ninterior = [0.5]"));
    assert!(parse_problem("problem.toml", &text).is_ok(), "{}", error_of(&text));
}

#[test]
fn bvp_ode_for_undeclared_variable() {
    insta::assert_snapshot!(error_of(&bvp_with("yp = \"-exp(y)\"", "yp = \"-exp(y)\"\nz = \"y\"")));
}

#[test]
fn bvp_variable_in_boundary_condition() {
    insta::assert_snapshot!(error_of(&bvp_with("equation = \"y_b = 0\"", "equation = \"y = 0\"")));
}

#[test]
fn bvp_unknown_symbol() {
    insta::assert_snapshot!(error_of(&bvp_with("yp = \"-exp(y)\"", "yp = \"-lamda*exp(y)\"")));
}

#[test]
fn duplicate_constraint_name() {
    let text = format!("{BASE}\n[[mixed_constraint]]\nname = \"lim\"\nconstraint = \"u + x <= 2\"\n[[state_constraint]]\nname = \"lim\"\nconstraint = \"v <= 1\"\nmethod = \"scop\"\n");
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn no_states() {
    insta::assert_snapshot!(error_of("[ocp]\ntf = 1.0\n[states]\n[dynamics]\n"));
}

#[test]
fn unreadable_file() {
    let err = pontryagin::problem_file::read_problem_file("/nonexistent/problem.toml").unwrap_err().to_string();
    assert!(err.starts_with("error: cannot read the file:"), "{err}");
    assert!(err.contains("--> /nonexistent/problem.toml"), "{err}");
}

/// The OCP-only reader of `ocp` gives the dispatcher's errors for an OCP file, the same
/// `Ocp` for a valid one, and refuses a BVP file without reading its model.
#[test]
fn ocp_reader_agrees_with_the_dispatcher() {
    use pontryagin::ocp::{parse_ocp, read_ocp_file};
    use pontryagin::problem_file::Problem;
    let Ok(Problem::Ocp(o)) = parse_problem("problem.toml", BASE) else { panic!("BASE is an OCP") };
    assert_eq!(parse_ocp("problem.toml", BASE).unwrap(), *o);
    for bad in [with("x = \"v\"", "x = \"v + w\""), "[ocp]\n[bvp]\n".to_owned(), "x = 1\n".to_owned(), "[ocp\n".to_owned()] {
        assert_eq!(parse_ocp("problem.toml", &bad).unwrap_err().to_string(), error_of(&bad));
    }
    // a broken BVP file: the kind is refused first
    let err = parse_ocp("problem.toml", &bvp_with("[ode]", "[odes]")).unwrap_err().to_string();
    assert_eq!(err, "error: this is a BVP file ([bvp]); an optimal control problem ([ocp]) is needed here\n--> problem.toml\n");
    let err = read_ocp_file("/nonexistent/problem.toml").unwrap_err().to_string();
    assert!(err.starts_with("error: cannot read the file:"), "{err}");
}

#[test]
fn bvp_definition_with_a_variable_in_a_boundary_condition() {
    let text = bvp_with("[variables]", "[definitions]\nslope = \"2*yp\"\n\n[variables]").replacen("equation = \"y_b = 0\"", "equation = \"y_b = slope\"", 1);
    insta::assert_snapshot!(error_of(&text));
}

#[test]
fn bvp_definition_unknown_symbol() {
    let text = bvp_with("[variables]", "[definitions]\nsource = \"exp(yy)\"\n\n[variables]").replacen("yp = \"-exp(y)\"", "yp = \"-source\"", 1);
    insta::assert_snapshot!(error_of(&text));
}

/// A problem in the formulas of a two-sided constraint `lo <= h <= hi` (its two sides share
/// them) is reported once, under the constraint's own name, not once per side.
#[test]
fn two_sided_constraint_reports_a_problem_once() {
    let soft = format!("{BASE}\n[[mixed_constraint]]\nname = \"box\"\nconstraint = \"-1 <= u + x <= 2\"\nsoftness = \"-0.5\"\n");
    let unknown = format!("{BASE}\n[[mixed_constraint]]\nname = \"box\"\nconstraint = \"-1 <= u + y <= 2\"\n");
    let state = format!("{BASE}\n[[state_constraint]]\nname = \"speed\"\nconstraint = \"-1 <= v + w <= 1\"\nmethod = \"fda\"\ndt = 0.01\n");
    for (text, what, name) in [
        (&soft, "the softness = -0.5 must be >= 0", "mixed constraint `box`"),
        (&unknown, "unknown symbol `y`", "mixed constraint `box`"),
        (&state, "unknown symbol `w`", "state constraint `speed`"),
    ] {
        let err = error_of(text);
        assert_eq!(err.matches(what).count(), 1, "{err}");
        assert!(err.contains(name) && !err.contains("_lower") && !err.contains("_upper"), "{err}");
        // One error, so no "N problems found" summary line.
        assert!(!err.contains("problems found"), "{err}");
    }
    // Two different problems on the two sides are both reported, each under its side.
    let both = format!("{BASE}\n[[mixed_constraint]]\nname = \"box\"\nconstraint = \"-1 + y <= u + x <= 2 + z\"\n");
    let err = error_of(&both);
    assert!(err.contains("unknown symbol `y` in the mixed constraint `box_lower`"), "{err}");
    assert!(err.contains("unknown symbol `z` in the mixed constraint `box_upper`"), "{err}");
}

/// A control that appears in no dynamics, cost or mixed/integral constraint: the minimum
/// condition cannot determine it, so the file is refused at the control's declaration.
#[test]
fn unused_control_is_an_error_at_its_declaration() {
    let text = with("u = { lower = -1.0, upper = 1.0 }", "u = { lower = -1.0, upper = 1.0 }\nw = {}");
    let err = error_of(&text);
    assert!(err.contains("the control `w` is used nowhere"), "{err}");
    let line = text.lines().position(|l| l.starts_with("w = {}")).unwrap() + 1;
    assert!(err.contains(&format!("problem.toml:{line}:1")), "{err}");
    assert!(!err.contains("`u` is used nowhere"), "{err}");
    // A control in a mixed constraint only passes this check (the constraint is part of the
    // Lagrangian); whether Lag_uu is then definite is the control law's test at run time.
    let text = format!("{}\n[[mixed_constraint]]\nconstraint = \"u + w <= 1\"\n", text);
    let parsed = parse_problem("problem.toml", &text);
    assert!(parsed.is_ok(), "{:?}", parsed.err().map(|e| e.to_string()));
}

#[test]
fn unused_control() {
    insta::assert_snapshot!(error_of(&with("u = { lower = -1.0, upper = 1.0 }", "u = { lower = -1.0, upper = 1.0 }\nw = {}")));
}

/// A hard state constraint that the fixed end values violate is refused, naming the end,
/// the constraint and g, at the constraint: SCOP at both ends, hard FDA rows at the final
/// end (a start outside can be left by the control). Accepted: equality (at rounding level,
/// also on a large scale), the penalty and soft rows (they allow violation), an FDA start
/// outside, and a g that cannot be evaluated at an end (`t` at a free final time).
#[test]
fn state_constraint_violated_at_a_fixed_end_is_an_error() {
    let sc = |g: &str, method: &str| format!("{BASE}\n[[state_constraint]]\nname = \"s\"\nconstraint = \"{g}\"\n{method}\n");
    let (fda, scop) = ("method = \"fda\"\ndt = 0.01", "method = \"scop\"");
    // BASE: x from 0 to 1, v from 0 to 0, tf = 1.
    let err = error_of(&sc("x <= 0.5", fda));
    assert!(err.contains("the final values violate the state constraint `s`: g = 0.5 > 0"), "{err}");
    assert!(!err.contains("initial values"), "{err}");
    let line = sc("x <= 0.5", fda).lines().position(|l| l.starts_with("constraint =")).unwrap() + 1;
    assert!(err.contains(&format!("problem.toml:{line}:14")), "{err}");
    let err = error_of(&sc("x - t <= -0.5", scop));
    assert!(err.contains("the initial values violate the state constraint `s`: g = 0.5 > 0"), "{err}");
    assert!(err.contains("the final values violate"), "{err}");
    // On a circle of radius 1e4 at both ends: g is 1.5e-8 from rounding, not a violation.
    let circle = format!(
        "[ocp]\nname = \"circle\"\ntf = 1.0\n[constants]\nR = 10000.0\nth = 0.5\n[states]\n\
         x = {{ initial = \"R*cos(th)\", final = \"R*cos(th)\" }}\ny = {{ initial = \"R*sin(th)\", final = \"R*sin(th)\" }}\n\
         [controls]\nu = {{}}\n[dynamics]\nx = \"-y*u\"\ny = \"x*u\"\n[cost]\nrunning = \"u^2\"\n\
         [[state_constraint]]\nconstraint = \"x^2 + y^2 <= R^2\"\n{scop}\n"
    );
    for ok in [
        sc("x <= 1", fda),
        sc("x^2 + v^2 <= 1", scop),
        sc("(x - 0.1)^2 + (v - 0.3)^2 <= 0.9^2 + 0.3^2", fda),
        sc("x <= 0.5", "method = \"penalty\"\neps = 0.01"),
        sc("x <= 0.5", "method = \"fda\"\ndt = 0.01\nsoftness = \"1e-4\""),
        sc("x >= 0.5", fda),
        sc("x + t <= 1.5", fda).replace("tf = 1.0", "tf = { guess = 1.0 }"),
        circle,
    ] {
        assert!(parse_problem("problem.toml", &ok).is_ok(), "{ok}: {}", error_of(&ok));
    }
}

/// A constraint on no state and no control (`1 <= 2`) holds everywhere or nowhere: refused
/// where it is written, with its value.
#[test]
fn constant_state_constraint() {
    let text = format!("{BASE}\n[[state_constraint]]\nname = \"k\"\nconstraint = \"1 <= 2\"\nmethod = \"fda\"\ndt = 0.01\n");
    let e = error_of(&text);
    assert!(e.contains("the constraint uses no state and no control (g = -1 everywhere: always satisfied)"), "{e}");
    assert!(e.contains("problem.toml:24:14"), "{e}");
    let e = error_of(&format!("{BASE}\n[[mixed_constraint]]\nname = \"m\"\nconstraint = \"k <= 1\"\n"));
    assert!(e.contains("g = 1 everywhere: never satisfied"), "{e}");
}

/// Equal bounds on a parameter or a free tf fix the value: refused by `check` (the solver's
/// bound substitution has no interior), with the place.
#[test]
fn equal_bounds_on_a_parameter_or_tf() {
    let text = with("[states]", "[parameters]\np = { guess = 1.0, lower = 1.0, upper = 1.0 }\n\n[states]");
    let e = error_of(&text);
    assert!(e.contains("lower = upper = 1: the value is fixed, not free in the bounds of parameter `p`"), "{e}");
    assert!(e.contains("problem.toml:9:5"), "{e}");
    let e = error_of(&with("tf = 1.0", "tf = { guess = 2.0, lower = 2.0, upper = 2.0 }"));
    assert!(e.contains("lower = upper = 2: the value is fixed, not free in the final time"), "{e}");
}
