//! Zoo problems whose control enters through sin/cos (issue #15, item 4: the globalized
//! control law), solved as `pontryagin solve FILE` does (default settings, no
//! `[homotopy]`), against bench/reference/zoo_reference.json to 1e-5 relative.

use std::path::PathBuf;

use pontryagin::indirect::{solve_ocp, RunStatus, SolveSettings};
use pontryagin::ocp::Ocp;
use pontryagin::problem_file::{read_problem_file, Problem};
use pontryagin::ScheduleChoice;

/// The acceptance tolerance (relative to `max(1, |J_ref|)`).
const TOL: f64 = 1e-5;

fn load(name: &str) -> Ocp {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("examples/zoo/{name}.toml"));
    match read_problem_file(&path) {
        Ok(Problem::Ocp(o)) => *o,
        Ok(Problem::Bvp(_)) => panic!("{name} is a plain BVP file"),
        Err(e) => panic!("{name} does not parse:\n{e}"),
    }
}

/// The direct value of `name` in bench/reference/zoo_reference.json.
fn zoo_reference(name: &str) -> f64 {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/reference/zoo_reference.json");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    json[name]["value"].as_f64().unwrap()
}

/// Solves the zoo file `name` with default settings: converged, cost within [`TOL`].
fn check(name: &str) {
    let ocp = load(name);
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None)
        .unwrap_or_else(|e| panic!("{name}: refused: {e}"));
    assert_eq!(run.status, RunStatus::Solved, "{name}: {:?} {:?}", run.status, run.stop);
    let j = run.solution.as_ref().unwrap().cost;
    let reference = zoo_reference(name);
    let err = (j - reference).abs() / reference.abs().max(1.0);
    assert!(err <= TOL, "{name}: J = {j} vs {reference}: relative error {err:e}");
}

/// Zermelo's navigation problem: an unbounded heading angle that turns through pi.
#[test]
fn zermelo_converges_to_its_reference() {
    check("zermelo");
}

/// Bryson-Ho orbit raising: an unbounded thrust angle, Mayer cost, fixed tf.
#[test]
fn orbit_raising_converges_to_its_reference() {
    check("orbit_raising");
}
