//! Initial guesses and warm starts (issue #17 item 3): an earlier solution, a CSV table, a
//! `[guess]` of formulas; the real problem is solved from the guess first, and the
//! continuation runs only where that fails.

mod examples_common;

use examples_common::{example_path, load_ocp};
use pontryagin::indirect::{solve_ocp, solve_ocp_from, GuessError, OcpGuess, SolveOcpError, SolveSettings, WarmPath};
use pontryagin::ocp::GuessSpec;
use pontryagin::problem_file::{read_problem_file_with_solver, Problem};
use pontryagin::report::guess::read_guess_csv;
use pontryagin::ScheduleChoice;

fn default_run(ocp: &pontryagin::ocp::Ocp) -> pontryagin::indirect::OcpRun {
    solve_ocp(ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap()
}

fn from(ocp: &pontryagin::ocp::Ocp, guess: &OcpGuess) -> pontryagin::indirect::OcpRun {
    solve_ocp_from(ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, guess, None).unwrap()
}

fn newton_at_target(run: &pontryagin::indirect::OcpRun) -> usize {
    match run.warm_start.as_ref().map(|w| &w.path) {
        Some(WarmPath::SolvedAtTarget { newton_iterations, .. }) => *newton_iterations,
        other => panic!("not solved at c = 1 from the guess: {other:?}"),
    }
}

#[test]
fn an_earlier_solution_solves_the_same_problem_at_c_1_in_at_most_3_newton_iterations() {
    // Tuned continuation (one_link.toml), free final time (two_link_tocp.toml), a plain
    // problem with the designed continuation (van_der_pol_plain.toml).
    for file in ["one_link.toml", "two_link_tocp.toml", "zoo/van_der_pol_plain.toml"] {
        let ocp = load_ocp(file);
        let first = default_run(&ocp);
        let sol = first.optimum().unwrap_or_else(|| panic!("{file} solves"));
        let run = from(&ocp, &OcpGuess::from_solution(sol, "earlier run"));
        let again = run.optimum().unwrap_or_else(|| panic!("{file} from its solution"));
        let iters = newton_at_target(&run);
        assert!(iters <= 3, "{file}: {iters} Newton iterations");
        assert!(run.steps.len() == 1 && run.attempts == 1, "{file}: no continuation");
        assert!((again.cost - sol.cost).abs() <= 1e-9 * (1.0 + sol.cost.abs()), "{file}: {} vs {}", again.cost, sol.cost);
        assert!((again.final_time - sol.final_time).abs() <= 1e-9, "{file}");
    }
}

#[test]
fn a_neighbouring_solution_warm_starts_a_changed_problem() {
    // one_link with a speed limit 0.35 instead of 0.4, from the 0.4 solution: no
    // continuation, and the same value as the continuation from zero on the changed problem.
    let ocp = load_ocp("one_link.toml");
    let base = default_run(&ocp);
    let mut changed = ocp.clone();
    let g = &mut changed.state_constraints[0].g;
    *g = g.substitute(&[(pontryagin::expr::Expr::constant(0.4), pontryagin::expr::Expr::constant(0.35))]);
    let cold = default_run(&changed);
    let warm = from(&changed, &OcpGuess::from_solution(base.optimum().unwrap(), "the 0.4 solution"));
    let (jc, jw) = (cold.optimum().unwrap().cost, warm.optimum().unwrap().cost);
    assert!((jc - jw).abs() < 1e-7 * jc, "cold {jc} vs warm {jw}");
    assert!(jw > base.optimum().unwrap().cost, "a tighter limit costs more");
    newton_at_target(&warm);
    assert!(warm.attempts < cold.attempts, "warm {} vs cold {} steps", warm.attempts, cold.attempts);
}

#[test]
fn a_solution_csv_with_its_summary_is_a_guess_with_parameters_and_final_time() {
    // The CSV that `solve` writes: times, states, controls, costates; tf = the last time.
    let ocp = load_ocp("two_link_tocp.toml");
    let sol = default_run(&ocp).optimum().cloned().unwrap();
    let dir = std::env::temp_dir().join(format!("pontryagin_warm_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from("t");
    for n in sol.state_names.iter().chain(&sol.control_names) {
        text.push_str(&format!(",{n}"));
    }
    for n in &sol.state_names {
        text.push_str(&format!(",lambda_{n}"));
    }
    text.push('\n');
    for k in 0..sol.t.len() {
        let row: Vec<String> = std::iter::once(sol.t[k])
            .chain(sol.states[k].iter().copied())
            .chain(sol.controls[k].iter().copied())
            .chain(sol.costates[k].iter().copied())
            .map(|v| format!("{v:e}"))
            .collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    let path = dir.join("solution.csv");
    std::fs::write(&path, text).unwrap();
    let guess = read_guess_csv(&path).unwrap();
    assert_eq!(guess.final_time(), Some(sol.final_time));
    assert!(guess.has_costates(&ocp));
    let run = from(&ocp, &guess);
    assert!(newton_at_target(&run) <= 3);
    assert!((run.optimum().unwrap().final_time - sol.final_time).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_guess_without_costates_or_with_bad_rows_is_handled_with_located_errors() {
    let dir = std::env::temp_dir().join(format!("pontryagin_badguess_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let err = read_guess_csv(&write("a.csv", "t,x1,x2\n0,0,0\n1,0.2,nan\n2,0.4,0\n")).unwrap_err();
    assert!(matches!(err, GuessError::NonFinite { .. }), "{err}");
    assert!(err.to_string().contains("a.csv:3") && err.to_string().contains("`x2`"), "{err}");
    let err = read_guess_csv(&write("b.csv", "t,x1,x2\n0,0,0\n0,0.2,0\n")).unwrap_err();
    assert!(err.to_string().contains("b.csv:3: t = 0 does not increase"), "{err}");
    let err = read_guess_csv(&write("c.csv", "time,x1\n0,0\n1,1\n")).unwrap_err();
    assert!(err.to_string().contains("no `t` column"), "{err}");
    let err = read_guess_csv(&write("d.csv", "t,x1\n0,zero\n1,1\n")).unwrap_err();
    assert!(err.to_string().contains("d.csv:2: `x1` = `zero` is not a number"), "{err}");
    // States only: costates start at 0, and one_link still solves from it.
    let ok = read_guess_csv(&write("e.csv", "t,x1,x2\n0,0,0\n1,0.4,0.2\n2,0.4,0\n")).unwrap();
    let ocp = load_ocp("one_link.toml");
    assert!(!ok.has_costates(&ocp));
    let run = from(&ocp, &ok);
    let sol = run.optimum().expect("solves");
    assert!((sol.cost - 2.121_236_9).abs() < 1e-6, "J = {}", sol.cost);
    // A state missing from the guess: an error naming it.
    let err = solve_ocp_from(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, &read_guess_csv(&write("f.csv", "t,x1\n0,0\n2,0.4\n")).unwrap(), None)
        .unwrap_err();
    assert!(matches!(&err, SolveOcpError::Guess(GuessError::MissingState { state, .. }) if state == "x2"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_guess_of_formulas_in_the_file_starts_the_plain_one_link_at_c_1() {
    let f = read_problem_file_with_solver(example_path("guess_formulas.toml"), &SolveSettings::check_overlay).unwrap();
    let Problem::Ocp(ocp) = f.problem else { panic!("an OCP") };
    let Some(GuessSpec::Formulas { nodes, values }) = f.guess else { panic!("formulas: {:?}", f.guess) };
    assert_eq!(nodes, 101);
    let guess = OcpGuess::from_formulas(&ocp, nodes, &values).unwrap();
    // x1 = 0.4 min(t, 1) at t = 0.5 (the 26th of 101 times over [0, 2]).
    assert!((guess.column("x1").unwrap()[25] - 0.2).abs() < 1e-15);
    let run = from(&ocp, &guess);
    newton_at_target(&run);
    // The paper's one-link value (Table 2 of the paper; examples/one_link.toml).
    let j = run.optimum().unwrap().cost;
    assert!((j - 2.121_236_9).abs() < 1e-6, "J = {j}");
}

#[test]
fn guess_table_errors_name_the_key() {
    let base = std::fs::read_to_string(example_path("guess_formulas.toml")).unwrap();
    let parse = |text: &str| pontryagin::problem_file::parse_problem_with_solver("g.toml", text, &SolveSettings::check_overlay);
    let err = parse(&base.replace("x1 = \"0.4*min(t, 1)\"", "x3 = \"0\"")).unwrap_err().to_string();
    assert!(err.contains("`x3` is neither a state nor the costate"), "{err}");
    let err = parse(&base.replace("x1 = \"0.4*min(t, 1)\"", "x1 = \"u\"")).unwrap_err().to_string();
    assert!(err.contains("the guess of `x1` uses `u`"), "{err}");
    let err = parse(&base.replace("nodes = 101", "nodes = 1.5")).unwrap_err().to_string();
    assert!(err.contains("`nodes` must be an integer"), "{err}");
    let err = parse(&base.replace("nodes = 101", "file = \"x.csv\"")).unwrap_err().to_string();
    assert!(err.contains("give either a table file or formulas"), "{err}");
    // A table path is relative to the problem file.
    let dir = std::env::temp_dir().join(format!("pontryagin_guessfile_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = base[..base.find("\n[guess]").unwrap()].to_owned() + "\n" + "[guess]\nfile = \"start.csv\"\n";
    std::fs::write(dir.join("p.toml"), text).unwrap();
    let f = read_problem_file_with_solver(dir.join("p.toml"), &SolveSettings::check_overlay).unwrap();
    assert_eq!(f.guess, Some(GuessSpec::Table { path: dir.join("start.csv") }));
    std::fs::remove_dir_all(&dir).ok();
}
