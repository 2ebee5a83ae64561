//! SCOP (sequential constraint-free OCP, paper sec. 4.2) on the one-link manipulator.

use pontryagin::indirect::scop::{solve_scop, with_state_constraint_method, ScopSettings, ScopStatus};
use pontryagin::indirect::IndirectSettings;
use pontryagin::ocp::{read_problem_file, Ocp, Problem, StateConstraintMethod};

fn one_link() -> Ocp {
    match read_problem_file(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml"))) {
        Ok(Problem::Ocp(o)) => *o,
        _ => panic!("examples/one_link.toml"),
    }
}

#[test]
fn scop_one_link_reaches_tol() {
    let ocp = with_state_constraint_method(&one_link(), &StateConstraintMethod::Scop);
    let run = solve_scop(&ocp, &IndirectSettings::default(), &ScopSettings::default(), None).unwrap();
    let sol = run.solution.as_ref().unwrap();
    eprintln!("{:?} hist {:?} points {:?} nu {:?} cost {} nodes {}", run.status, run.violation_history, run.points, run.nu, sol.cost, sol.nodes);
    for it in &run.iterations { eprintln!("{it:?}"); }
    assert_eq!(run.status, ScopStatus::Feasible);
}
