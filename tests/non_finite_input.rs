//! A formula part that depends on constants only and is not finite (`ln(0)`, `1/0`,
//! `exp(1000)`, `sqrt(k)` with `k < 0`) is a located error of `check`, not a solve that ends
//! `converged` with `J = -inf` or a constraint silently dropped (issue #16, items 2 and 3).

use pontryagin::problem_file::read_problem_file;

fn check(tag: &str, running: &str, constraint: Option<&str>) -> String {
    let mut text = format!(
        "[ocp]\nname = \"nf\"\ntf = 1.0\n\n[constants]\nk = -0.16\n\n[states]\nx = {{ initial = 0.0, final = 1.0 }}\n\n\
         [controls]\nu = {{}}\n\n[dynamics]\nx = \"u\"\n\n[cost]\nrunning = \"{running}\"\n"
    );
    if let Some(g) = constraint {
        text.push_str(&format!("\n[[state_constraint]]\nname = \"floor\"\nconstraint = \"{g}\"\nmethod = \"fda\"\ndt = 0.01\n"));
    }
    let dir = std::env::temp_dir().join(format!("pontryagin-nonfinite-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("nf.toml");
    std::fs::write(&path, text).unwrap();
    let out = read_problem_file(&path).map(|_| String::new()).unwrap_or_else(|e| e.to_string());
    let _ = std::fs::remove_dir_all(&dir);
    out
}

#[test]
fn a_non_finite_constant_in_the_cost_is_located() {
    for (tag, running, value) in [("ln", "u^2 + ln(0)", "-inf"), ("div", "u^2 + 1/0", "inf"), ("exp", "u^2 + exp(1000)", "inf")] {
        let e = check(tag, running, None);
        assert!(e.contains(&format!("is not a finite number ({value}) in the running cost")), "{running}: {e}");
        assert!(e.contains("nf.toml:18:11"), "{running}: {e}");
    }
}

#[test]
fn a_nan_from_a_constant_in_a_constraint_is_located() {
    let e = check("sqrt", "u^2", Some("x >= -sqrt(k)"));
    assert!(e.contains("`sqrt(k)`") && e.contains("is not a finite number (NaN)"), "{e}");
    assert!(e.contains("nf.toml:22:"), "{e}");
}

#[test]
fn finite_constant_parts_pass() {
    assert_eq!(check("ok", "u^2 + ln(2) + x*sqrt(-k)", Some("x <= 2 - sqrt(-k)")), "");
}

/// A constraint that is NaN along the solution (here `sqrt(v - 5)` with `v` near 0) is an
/// error of the control law naming it, not a row silently ignored (NaN never compares as
/// violated) and a `converged` run.
#[test]
fn a_constraint_nan_along_the_path_stops_the_solve_naming_it() {
    use pontryagin::indirect::{solve_ocp, RunStatus, SolveSettings};
    use pontryagin::problem_file::{parse_problem, Problem};
    use pontryagin::ScheduleChoice;
    let text = "[ocp]\nname = \"nanrow\"\ntf = 1.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\
                v = { initial = 0.0, final = 0.0 }\n\n[controls]\nu = {}\n\n[dynamics]\nx = \"v\"\nv = \"u\"\n\n\
                [cost]\nrunning = \"u^2\"\n\n[[state_constraint]]\nname = \"ceiling\"\nconstraint = \"x <= sqrt(v - 5)\"\n";
    let Ok(Problem::Ocp(ocp)) = parse_problem("nanrow.toml", text) else { panic!("parses") };
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let RunStatus::Stopped { diagnostic, .. } = &run.status else { panic!("converged: {:?}", run.status) };
    let d = diagnostic.as_deref().unwrap_or_default();
    assert!(d.contains("the constraint `ceiling`") && d.contains("is not finite (NaN)"), "{d}");
    assert!(run.optimum().is_none());
}
