//! Helpers shared by the tests that solve problem files as `pontryagin solve FILE` does
//! (tests/zoo.rs, tests/auto_*.rs): load an example, solve it with the defaults.
#![allow(dead_code)] // each test file uses a subset

use std::path::PathBuf;

use pontryagin::indirect::{solve_ocp, OcpRun, SolveSettings};
use pontryagin::ocp::Ocp;
use pontryagin::problem_file::{read_problem_file, Problem};
use pontryagin::ScheduleChoice;

/// The OCP of `examples/<rel>`.
pub fn load(rel: &str) -> Ocp {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples").join(rel);
    match read_problem_file(&path) {
        Ok(Problem::Ocp(o)) => *o,
        Ok(Problem::Bvp(_)) => panic!("{rel} is a plain BVP file"),
        Err(e) => panic!("{rel} does not parse:\n{e}"),
    }
}

/// `ocp` solved with the default settings and the problem's default schedule.
pub fn solve(ocp: &Ocp) -> OcpRun {
    solve_ocp(ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None)
        .unwrap_or_else(|e| panic!("{}: refused: {e}", ocp.name))
}

/// The entry `name` of bench/reference/zoo_reference.json.
pub fn zoo_entry(name: &str) -> serde_json::Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/reference/zoo_reference.json");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    json[name].clone()
}
