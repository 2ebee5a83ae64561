//! The `Solver` entry point as a library user meets it: a single solve reports to the
//! observer, `OcpRun::optimum` is `None` unless every stage converged, and a model the
//! control law cannot hold is a setup error, not a panic.

use pontryagin::indirect::{IndirectError, SolveOcpError};
use pontryagin::{BvpSolution, OcpBuilder, RunStatus, ScheduleChoice, SolveObserver, Solver};

/// Counts the observer calls.
#[derive(Default)]
struct Count {
    stages: Vec<(usize, String, f64, f64)>,
    steps: usize,
}

impl SolveObserver for Count {
    fn on_stage(&mut self, stage: usize, parameter: &str, from: f64, to: f64) {
        self.stages.push((stage, parameter.to_owned(), from, to));
    }
    fn on_step(&mut self, _: usize, _: &str, _: f64, _: &BvpSolution) {
        self.steps += 1;
    }
}

/// Minimum energy, rest to rest over a unit distance in 1 s: `u = 6 - 12 t`, `J = 6`.
#[test]
fn a_single_solve_reports_to_the_observer_and_is_the_optimum() {
    let mut b = OcpBuilder::new("double integrator");
    let (x, v, u) = (b.state("x"), b.state("v"), b.control("u"));
    b.dynamics(&x, &v).dynamics(&v, &u).running_cost(0.5 * u.powi(2));
    b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([1.0, 0.0]);
    let ocp = b.build().unwrap();
    let mut count = Count::default();
    let run = Solver::new(&ocp).schedule(ScheduleChoice::SingleSolve).observer(&mut count).solve().unwrap();
    assert_eq!(run.status, RunStatus::Solved);
    assert!((run.optimum().expect("solved").cost - 6.0).abs() < 1e-6);
    assert_eq!(count.stages, vec![(0, "c".to_owned(), 1.0, 1.0)]);
    assert_eq!(count.steps, 1);
}

/// `H = x^2 - u^2 + lambda u` is concave in the unbounded control (no minimum, and no
/// regularization is designed for it): the one solve fails, the run keeps its last iterate
/// in `solution`, and `optimum` is `None`.
#[test]
fn a_failed_solve_has_no_optimum() {
    let mut b = OcpBuilder::new("concave in u");
    let (x, u) = (b.state("x"), b.control("u"));
    b.dynamics(&x, &u).running_cost(x.powi(2) - u.powi(2));
    b.horizon(0.0, 1.0).initial_state([1.0]).final_state([0.0]);
    let ocp = b.build().unwrap();
    let run = Solver::new(&ocp).solve().unwrap();
    assert!(matches!(run.status, RunStatus::Stopped { reached: None, .. }), "{:?}", run.status);
    assert!(run.solution.is_some(), "the last iterate is kept");
    assert!(run.optimum().is_none());
}

/// More controls than the pointwise law's workspace holds: an error naming the limit.
#[test]
fn too_many_controls_is_a_setup_error() {
    let mut b = OcpBuilder::new("wide");
    let x = b.state("x");
    let us: Vec<_> = (0..33).map(|i| b.control(&format!("u{i}"))).collect();
    let sum = us.iter().skip(1).fold(us[0].clone(), |a, u| a + u);
    let energy = us.iter().skip(1).fold(us[0].powi(2), |a, u| a + u.powi(2));
    b.dynamics(&x, sum).running_cost(energy);
    b.horizon(0.0, 1.0).initial_state([0.0]).final_state([1.0]);
    let ocp = b.build().unwrap();
    let err = Solver::new(&ocp).solve().unwrap_err();
    assert!(matches!(err, SolveOcpError::Setup(IndirectError::Invalid { .. })), "{err:?}");
    assert!(err.to_string().contains("at most 32"), "{err}");
}
