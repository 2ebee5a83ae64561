//! `[definitions]`: a file with named subexpressions gives the same model as the file with
//! every definition written out in parentheses (the same `Ocp`, node for node, so the same
//! `pontryagin derive` text and the same solve), wherever a formula stands.

use proptest::prelude::*;

use pontryagin::ScheduleChoice;
use pontryagin::indirect::derive::{derive_report_ocp, DeriveOptions, Family};
use pontryagin::indirect::{solve_ocp, SolveSettings, RunStatus};
use pontryagin::ocp::Ocp;
use pontryagin::problem_file::{parse_problem, BvpFile, Problem};

fn example(name: &str) -> String {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Replaces every identifier of `text` that `env` defines by `(its formula)`.
fn substitute(text: &str, env: &[(String, String)]) -> String {
    let b = text.as_bytes();
    let mut out = String::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_alphabetic() || b[i] == b'_')
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            out.push(b[i] as char);
            i += 1;
            continue;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
            j += 1;
        }
        let word = &text[i..j];
        match env.iter().find(|(n, _)| n == word) {
            Some((_, f)) => out += &format!("({f})"),
            None => out += word,
        }
        i = j;
    }
    out
}

/// The file with its definitions written out: the `[definitions]` table (one
/// `name = "formula"` per line) removed and every use inside a `"..."` string replaced by
/// the (expanded) formula in parentheses. Enough for the files of these tests (formulas in
/// single-line basic strings, no `"` in comments, no other string equal to a definition).
fn written_out(text: &str) -> String {
    // the lines of the [definitions] table, and the others
    let (mut definitions, mut rest) = (Vec::new(), Vec::new());
    let mut in_definitions = false;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            in_definitions = trimmed.starts_with("[definitions]");
            if in_definitions {
                continue;
            }
        }
        if in_definitions {
            definitions.push(line);
        } else {
            rest.push(line);
        }
    }
    let mut env: Vec<(String, String)> = Vec::new();
    for line in definitions {
        let trimmed = line.trim_start();
        if trimmed.starts_with('#') || trimmed.is_empty() {
            continue;
        }
        let (name, formula) = line.split_once('=').expect("name = \"formula\"");
        let formula = formula.trim().trim_start_matches('"').split('"').next().unwrap();
        let expanded = substitute(formula, &env);
        env.push((name.trim().to_string(), expanded));
    }
    assert!(!env.is_empty(), "no [definitions] in the file");
    let mut out = Vec::new();
    for line in rest {
        if line.trim_start().starts_with('#') {
            out.push(line.to_string());
            continue;
        }
        // substitute inside the "..." strings of the line only
        let mut parts: Vec<String> = line.split('"').map(str::to_string).collect();
        for p in parts.iter_mut().skip(1).step_by(2) {
            *p = substitute(p, &env);
        }
        out.push(parts.join("\""));
    }
    out.join("\n") + "\n"
}

fn ocp(name: &str, text: &str) -> Ocp {
    match parse_problem(name, text) {
        Ok(Problem::Ocp(o)) => *o,
        Ok(Problem::Bvp(_)) => panic!("{name}: a BVP"),
        Err(e) => panic!("{name}:\n{e}\n{text}"),
    }
}

fn bvp(name: &str, text: &str) -> BvpFile {
    match parse_problem(name, text) {
        Ok(Problem::Bvp(b)) => *b,
        Ok(Problem::Ocp(_)) => panic!("{name}: an OCP"),
        Err(e) => panic!("{name}:\n{e}"),
    }
}

/// The derivation text of `pontryagin derive` (target problem and, with `homotopy`, the
/// c-family).
fn derive_text(o: &Ocp, family: Family) -> String {
    derive_report_ocp(o, DeriveOptions { family, ..DeriveOptions::default() })
        .unwrap_or_else(|e| panic!("{e}"))
        .to_string()
}

#[test]
fn abb_files_equal_their_written_out_form() {
    for file in ["abb_irb6400.toml", "abb_irb6400_constrained.toml"] {
        let text = example(file);
        assert!(text.contains("[definitions]"), "{file}");
        let with = ocp(file, &text);
        let without = ocp(file, &written_out(&text));
        assert_eq!(with.dynamics, without.dynamics, "{file}");
        assert_eq!(with, without, "{file}");
        for family in [Family::Target, Family::Homotopy] {
            assert_eq!(derive_text(&with, family), derive_text(&without, family), "{file}");
        }
    }
}

/// examples/one_link_unconstrained.toml with definitions in the dynamics, the cost and the
/// auxiliary dynamics.
fn one_link_with_definitions() -> String {
    let text = example("one_link_unconstrained.toml");
    let edits = [
        ("[states]", "[definitions]\nml2 = \"m*l^2\"\ngravity = \"-g/l*sin(x1)\"\nfriction = \"v/ml2*x2\"\nerror1 = \"x1 - 0.4\"\nerror2 = \"u - 7.63\"\n\n[states]"),
        ("x2 = \"-g/l*sin(x1) - v/(m*l^2)*x2 + u/(m*l^2)\"", "x2 = \"gravity - friction + u/ml2\""),
        ("running = \"0.5*((x1 - 0.4)^2 + (u - 7.63)^2)\"", "running = \"0.5*(error1^2 + error2^2)\""),
        ("x2 = \"-g/l*x1 - v/(m*l^2)*x2 + u/(m*l^2)\"", "x2 = \"-g/l*x1 - friction + u/ml2\""),
    ];
    let mut out = text.clone();
    for (from, to) in edits {
        assert!(out.contains(from), "`{from}` not in one_link_unconstrained.toml");
        out = out.replacen(from, to, 1);
    }
    out
}

#[test]
fn one_link_with_definitions_is_the_example_and_solves_to_the_same_numbers() {
    let text = one_link_with_definitions();
    let with = ocp("one_link_definitions.toml", &text);
    let example_ocp = ocp("one_link_unconstrained.toml", &example("one_link_unconstrained.toml"));
    assert_eq!(with, example_ocp);
    assert_eq!(with, ocp("written_out.toml", &written_out(&text)));
    assert_eq!(derive_text(&with, Family::Homotopy), derive_text(&example_ocp, Family::Homotopy));
    let settings = SolveSettings::default();
    let a = solve_ocp(&with, &settings, &ScheduleChoice::ProblemDefault, None).unwrap();
    let b = solve_ocp(&example_ocp, &settings, &ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(a.status, RunStatus::Solved);
    let (a, b) = (a.solution.unwrap(), b.solution.unwrap());
    // bit for bit: the same model gives the same floating-point operations
    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
    assert!((a.cost - 0.06878271129987919).abs() < 1e-7, "J = {}", a.cost);
    assert_eq!(a.t, b.t);
    assert_eq!(a.states, b.states);
}

/// Definitions in every kind of place: values (t0, tf, bounds, fixed ends, FDA dt and
/// kappa, integral value, parameter guess), path formulas, the terminal cost, boundary
/// equations (boundary symbols), the homotopy parts.
const EVERYWHERE: &str = r#"[ocp]
name = "everywhere"
t0 = "start"
tf = "2*start + span"

[constants]
k = 2.0
start = 0.5
span = 1.5

[definitions]
span2 = "span/2"
umax = "k + span2"
spring = "-k*x"
power = "u*v"
gap = "x_f - p"
kinetic = "v^2/2"
ramp = "c*spring + (1 - c)*u"

[states]
x = { initial = "span2", final = "free" }
v = { initial = 0.0, final = "umax - k" }
e = { initial = 0.0 }

[controls]
u = { lower = "-umax", upper = "umax" }

[parameters]
p = { guess = "span2", lower = "-umax", upper = "umax" }

[dynamics]
x = "v"
v = "spring + u + p*sin(t)"
e = "power"

[cost]
running = "u^2 + kinetic"
terminal = "kinetic + p^2 + tf*span2"

[[mixed_constraint]]
name = "power_limit"
constraint = "power <= umax"

[[state_constraint]]
name = "speed"
constraint = "-umax <= v + spring/10 <= umax"
method = "fda"
dt = "span2/100"
kappa = "span2*(1 - c)/10"

[[integral_constraint]]
name = "effort"
integrand = "power^2"
value = "umax"

[[boundary_condition]]
name = "ends"
equation = "gap = span2"

[homotopy]
multiplier_scale = "c*span2"
[homotopy.aux]
running_cost = "kinetic"
[homotopy.aux.dynamics]
v = "ramp"
[homotopy.aux.initial]
x = "2*span2"
[homotopy.aux.boundary_condition]
ends = "gap"
"#;

#[test]
fn definitions_work_in_every_place_and_equal_the_written_out_file() {
    let with = ocp("everywhere.toml", EVERYWHERE);
    let without = ocp("written_out.toml", &written_out(EVERYWHERE));
    assert_eq!(with, without);
    // the values are numbers of constants: span2 = 0.75, umax = 2.75
    assert_eq!(with.horizon.t0, 0.5);
    assert_eq!(with.horizon.tf, pontryagin::ocp::FinalTime::Fixed(2.5));
    assert_eq!(with.parameters[0].guess, 0.75);
    assert_eq!(with.eval_value(with.controls[0].upper.as_ref().unwrap(), 1.0).unwrap(), 2.75);
    assert_eq!(derive_text(&with, Family::Homotopy), derive_text(&without, Family::Homotopy));
}

#[test]
fn derived_constants_stay_symbolic_so_a_stage_on_a_constant_moves_them() {
    // `umax` uses the constant `k`; a stage moving `k` changes the bound through it
    let text = EVERYWHERE.to_string() + "[homotopy.schedules]\nauto = [ { parameter = \"k\", from = 1.0, to = 2.0 } ]\n";
    let o = ocp("stage.toml", &text);
    let upper = o.controls[0].upper.clone().unwrap();
    assert!(upper.free_symbols().contains(&"k".to_string()), "{upper}");
    assert!(!upper.free_symbols().contains(&"umax".to_string()), "{upper}");
}

#[test]
fn bvp_definitions_equal_the_written_out_file() {
    let text = r#"[bvp]
name = "bratu"
interval = [0.0, "2*half"]

[constants]
lambda = 1.0

[definitions]
half = "lambda/2"
source = "q*exp(y)"
mid = "4*t*(1 - t)"

[variables]
y = { guess = "0.1*mid" }
yp = { guess = 0.0 }

[parameters]
q = { guess = "half^2" }

[ode]
y = "yp"
yp = "-source"

[[boundary_condition]]
equation = "y_a = 0"

[[boundary_condition]]
equation = "y_b = 0"

[[boundary_condition]]
equation = "yp_a = half"
"#;
    let (with, without) = (bvp("a.toml", text), bvp("b.toml", &written_out(text)));
    assert_eq!(with.model.interval, [0.0, 1.0]);
    assert_eq!(with.model.parameter_guess, [0.25]);
    assert_eq!(with.model.rhs, without.model.rhs);
    assert_eq!(with.model.bc, without.model.bc);
    assert_eq!(format!("{:?}", with.model.guess), format!("{:?}", without.model.guess));
}

// ---- random definitions against their written-out form ----

/// A random formula over the symbols of BASE below and the definitions `d0..d{n-1}`.
fn formula(defs: usize) -> impl Strategy<Value = String> {
    let mut atoms = vec!["x".to_string(), "v".into(), "u".into(), "k".into(), "t".into(), "c".into(), "2".into(), "0.5".into(), "pi".into()];
    atoms.extend((0..defs).map(|i| format!("d{i}")));
    let leaf = proptest::sample::select(atoms);
    leaf.prop_recursive(3, 12, 2, |inner| {
        prop_oneof![
            (inner.clone(), proptest::sample::select(vec!["+", "-", "*", "/", "^"]), inner.clone()).prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            inner.clone().prop_map(|a| format!("-{a}")),
            inner.clone().prop_map(|a| format!("({a})")),
            inner.prop_map(|a| format!("sin({a})")),
        ]
    })
}

/// Up to 5 definitions, definition `i` over the earlier ones, and a dynamics formula over all.
fn definitions() -> impl Strategy<Value = (Vec<String>, String)> {
    (1usize..=5).prop_flat_map(|n| {
        let defs: Vec<_> = (0..n).map(formula).collect();
        (defs, formula(n))
    })
}

const BASE: &str = "[ocp]\ntf = 1.0\n\n[constants]\nk = 2.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\nv = { initial = 0.0 }\n\n[controls]\nu = {}\n\n[dynamics]\nx = \"v\"\n";

fn file(defs: &[String], use_site: &str) -> String {
    let mut text = BASE.replacen("[states]", &format!("[definitions]\n{}\n[states]", defs.iter().enumerate().map(|(i, d)| format!("d{i} = \"{d}\"\n")).collect::<String>()), 1);
    text += &format!("v = \"{use_site}\"\n\n[cost]\nrunning = \"u^2 + d0\"\n");
    text
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_definitions_equal_their_written_out_form((defs, use_site) in definitions()) {
        let text = file(&defs, &use_site);
        let with = parse_problem("random.toml", &text);
        let without = parse_problem("written_out.toml", &written_out(&text));
        // every generated file is valid (only path formulas, which allow every symbol),
        // except where a part on constants only is not finite (e.g. `(-sin(k))^0.5`): then
        // both forms are refused for it
        match (with, without) {
            (Ok(Problem::Ocp(a)), Ok(Problem::Ocp(b))) => prop_assert_eq!(a, b),
            (Err(a), Err(b)) if a.to_string().contains("is not a finite number")
                && b.to_string().contains("is not a finite number") => {}
            (a, b) => prop_assert!(false, "{text}\nwith definitions: {a:?}\nwritten out: {b:?}"),
        }
    }

    #[test]
    fn a_definition_using_a_later_one_is_an_error_naming_both((defs, use_site) in definitions(), later in 1usize..5) {
        prop_assume!(later < defs.len());
        // d0 uses d{later}, defined after it
        let mut defs = defs;
        defs[0] = format!("{} + d{later}", defs[0]);
        let text = file(&defs, &use_site);
        let msg = parse_problem("random.toml", &text).unwrap_err().to_string();
        let needle = format!("error: definition `d0` uses `d{later}`, which is defined after it");
        prop_assert!(msg.contains(&needle), "{}", msg);
    }
}
