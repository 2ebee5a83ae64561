//! The automatic step control on the examples, from a zero guess: one_link (c: 0 -> 1) and
//! van_der_pol (c: 0 -> 1 at dt = 0.1, then dt: 0.1 -> 0.001 logarithmic). References:
//! bench/reference/direct_reference.json (CasADi + IPOPT optima of the same FDA problems).

use pontryagin::ScheduleChoice;
use pontryagin::bvp::BvpSolution;
use pontryagin::homotopy::StepReport;
use pontryagin::indirect::{solve_ocp, SolveSettings, RunStatus, SolveObserver};
use pontryagin::problem_file::{read_problem_file, Problem};

/// direct_reference.json "one_link_fda".best_cost.
const ONE_LINK_FDA: f64 = 2.1212368823308;
/// direct_reference.json "one_link".best_cost (the true constrained optimum, x2 <= 0.4 exactly).
const ONE_LINK_TRUE: f64 = 2.1212365605905;
/// direct_reference.json "van_der_pol_fda".best_cost.
const VDP_FDA: f64 = 2.9538783579200;

fn example(name: &str) -> pontryagin::ocp::Ocp {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name);
    match read_problem_file(&path).unwrap() {
        Problem::Ocp(o) => *o,
        Problem::Bvp(_) => panic!("not an OCP"),
    }
}

#[derive(Default)]
struct Log(Vec<(usize, String, StepReport)>);
impl SolveObserver for Log {
    fn on_step(&mut self, _: usize, _: &str, _: f64, _: &BvpSolution) {}
    fn on_report(&mut self, stage: usize, p: &str, r: &StepReport) {
        self.0.push((stage, p.to_owned(), *r));
    }
}

#[test]
fn one_link_automatic_from_zero_guess() {
    let mut log = Log::default();
    let run = solve_ocp(&example("one_link.toml"), &SolveSettings::default(), &ScheduleChoice::named("auto"), Some(&mut log)).unwrap();
    for l in &log.0 {
        eprintln!("{l:?}");
    }
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    eprintln!(
        "J = {:.13} err {:.2e} gap to true {:.2e} nodes {}",
        sol.cost,
        sol.cost - ONE_LINK_FDA,
        sol.cost - ONE_LINK_TRUE,
        sol.nodes
    );
    assert!((sol.cost - ONE_LINK_FDA).abs() <= 1e-5, "J = {}", sol.cost);
    let speed = sol.constraint("speed").unwrap();
    assert!(speed.max_value <= 1e-6, "max(x2) - 0.4 = {}", speed.max_value);
}

#[test]
fn van_der_pol_automatic_from_zero_guess() {
    let mut log = Log::default();
    let run = solve_ocp(&example("van_der_pol.toml"), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, Some(&mut log)).unwrap();
    for l in &log.0 {
        eprintln!("{l:?}");
    }
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    eprintln!("J = {:.13} err {:.2e} nodes {}", sol.cost, sol.cost - VDP_FDA, sol.nodes);
    assert!((sol.cost - VDP_FDA).abs() <= 1e-5, "J = {}", sol.cost);
}
