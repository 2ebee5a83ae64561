//! `homotopy::run_on_path`: the steps before the schedule's last at the path tolerance, the
//! last at it and then at the full one; a failure on the path turns the rest of the stage
//! to the full tolerance; every step after the first has its mesh capped
//! (`step_mesh_cap`). On Bratu's problem `y'' + c e^y = 0`, `y(0) = y(1) = 0`, whose
//! lower branch `y = -2 ln(cosh((t - 1/2) th/2) / cosh(th/4))`, `th = sqrt(2c) cosh(th/4)`,
//! is known in closed form (Ascher, Mattheij and Russell, "Numerical Solution of Boundary
//! Value Problems for ODEs", 1995, sec. 1.2).

use std::cell::{Cell, RefCell};

use pontryagin::bvp::models::{self, ClosedForm};
use pontryagin::bvp::{BvpGuess, BvpObserver, BvpSettings, BvpSetupError};
use pontryagin::homotopy::{
    run_on_path, solve_problem, step_mesh_cap, ContinuationStatus, Family, FamilySolution, Spacing, StepControl,
    StepSettings, STEP_MESH_FLOOR, STEP_MESH_GROWTH,
};

/// One call of `Family::solve`: c, tol, max_nodes, nodes of the guess, converged.
#[derive(Debug, Clone, Copy)]
struct Call {
    c: f64,
    tol: f64,
    max_nodes: usize,
    guess_nodes: usize,
    converged: bool,
}

/// Bratu's family in `c` (the library's model, `lambda = c`); the first `fail_first` solves
/// with `c > fail_from` report a failure (a hard stretch of the path); every call is
/// recorded.
struct Bratu {
    model: models::Bratu,
    fail_from: f64,
    fail_first: Cell<usize>,
    calls: RefCell<Vec<Call>>,
}

impl Bratu {
    fn new(fail_from: f64, fail_first: usize) -> Self {
        let model = models::Bratu { lambda: 0.0, upper: false, analytic: true };
        Bratu { model, fail_from, fail_first: Cell::new(fail_first), calls: RefCell::new(Vec::new()) }
    }
}

impl Family for Bratu {
    fn set_c(&mut self, c: f64) {
        self.model.lambda = c;
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError> {
        let c = self.model.lambda;
        let mut out = solve_problem(&self.model, guess, settings, observer)?;
        if c > self.fail_from && self.fail_first.get() > 0 {
            self.fail_first.set(self.fail_first.get() - 1);
            out.solution.status = pontryagin::bvp::BvpStatus::NotConverged;
        }
        self.calls.borrow_mut().push(Call {
            c,
            tol: settings.tol,
            max_nodes: settings.max_nodes,
            guess_nodes: guess.mesh.len(),
            converged: out.solution.status.is_converged(),
        });
        Ok(out)
    }
}

/// The lower branch at `t` for `c` (`models::Bratu`'s closed form).
fn bratu_exact(c: f64, t: f64) -> f64 {
    let mut y = [0.0; 2];
    models::Bratu { lambda: c, upper: false, analytic: true }.exact(t, 0, &mut y);
    y[0]
}

const TOL: f64 = 1e-8;
const PATH_TOL: f64 = 1e-3;

fn settings() -> (BvpSettings, BvpSettings) {
    let full = BvpSettings::default().with_tol(TOL).with_max_nodes(100_000);
    let path = StepSettings { path_tol: PATH_TOL, ..StepSettings::default() }.path_settings(&full);
    (full, path)
}

fn zero_guess() -> BvpGuess {
    let mesh: Vec<f64> = (0..11).map(|k| f64::from(k) / 10.0).collect();
    BvpGuess::new(mesh.clone(), vec![0.0; 2 * mesh.len()], vec![])
}

#[test]
fn the_path_is_loose_and_the_last_value_is_solved_at_the_full_tolerance() {
    let (full, path) = settings();
    assert_eq!((path.tol, path.bc_tol), (PATH_TOL, PATH_TOL));
    let mut fam = Bratu::new(f64::INFINITY, 0);
    let mut sched = StepControl::new(0.0, 1.0, Spacing::Linear);
    let cont = run_on_path(&mut fam, &mut sched, &zero_guess(), &full, &path, None, None).unwrap();
    assert_eq!(cont.status, ContinuationStatus::Completed);
    let calls = fam.calls.borrow().clone();
    let (last, before) = calls.split_last().unwrap();
    // Every value before 1 at the path tolerance; 1 at it, then at the full one.
    assert_eq!((last.c, last.tol), (1.0, TOL), "{calls:?}");
    assert_eq!(before.last().map(|b| (b.c, b.tol)), Some((1.0, PATH_TOL)), "{calls:?}");
    assert!(before.iter().all(|b| b.tol == PATH_TOL), "{calls:?}");
    assert_eq!(cont.attempts, calls.len() - 1, "the polish is part of the last step");
    // The last step meets the full tolerance: the closed form to O(tol).
    let sol = &cont.steps.last().unwrap().solution;
    assert_eq!(cont.steps.last().unwrap().c, 1.0);
    assert!(sol.max_residual <= TOL, "max residual {}", sol.max_residual);
    let err = sol.mesh.iter().enumerate().map(|(k, &t)| (sol.y[2 * k] - bratu_exact(1.0, t)).abs()).fold(0.0, f64::max);
    assert!(err < 1e-9, "max |y - y_exact| = {err:e}");
    // The path's meshes are coarser than the last one.
    let path_nodes = cont.steps[..cont.steps.len() - 1].iter().map(|s| s.solution.n_nodes()).max().unwrap();
    assert!(path_nodes * 2 < sol.n_nodes(), "path {path_nodes} nodes, last {}", sol.n_nodes());
}

#[test]
fn a_failure_on_the_path_turns_the_rest_of_the_stage_to_the_full_tolerance() {
    let (full, path) = settings();
    // Both the secant prediction and the retry from the last solution fail at the first c > 0.3.
    let mut fam = Bratu::new(0.3, 2);
    let mut sched = StepControl::new(0.0, 1.0, Spacing::Linear);
    let cont = run_on_path(&mut fam, &mut sched, &zero_guess(), &full, &path, None, None).unwrap();
    assert_eq!(cont.status, ContinuationStatus::Completed);
    let calls = fam.calls.borrow().clone();
    let k = calls.iter().position(|c| !c.converged).expect("the scripted failure") + 1;
    assert!(!calls[k].converged && calls[k].c == calls[k - 1].c && calls[k].tol == PATH_TOL, "{calls:?}");
    // Next: the last converged value once more at the full tolerance, then only it.
    let last_ok = calls[..k].iter().rev().find(|c| c.converged).unwrap().c;
    assert_eq!((calls[k + 1].c, calls[k + 1].tol), (last_ok, TOL), "{calls:?}");
    assert!(calls[k + 1..].iter().all(|c| c.tol == TOL), "{calls:?}");
    // The converged step kept for last_ok is the full-tolerance one.
    let kept = cont.steps.iter().find(|s| s.c == last_ok).unwrap();
    assert!(kept.solution.max_residual <= TOL, "{}", kept.solution.max_residual);
}

#[test]
fn steps_after_the_first_have_their_mesh_capped() {
    assert_eq!(step_mesh_cap(10), STEP_MESH_FLOOR);
    assert_eq!(step_mesh_cap(500), STEP_MESH_GROWTH * 500);
    assert_eq!(STEP_MESH_GROWTH, 16);
    let (full, path) = settings();
    let mut fam = Bratu::new(f64::INFINITY, 0);
    let mut sched = StepControl::new(0.0, 1.0, Spacing::Linear);
    let _ = run_on_path(&mut fam, &mut sched, &zero_guess(), &full, &path, None, None).unwrap();
    let calls = fam.calls.borrow().clone();
    // The first solve (from the caller's guess) and the final polish have the settings'
    // own limit; every other step its cap.
    assert_eq!(calls[0].max_nodes, full.max_nodes);
    assert_eq!(calls.last().unwrap().max_nodes, full.max_nodes);
    for c in &calls[1..calls.len() - 1] {
        assert_eq!(c.max_nodes, step_mesh_cap(c.guess_nodes).min(full.max_nodes), "{c:?}");
    }
}

/// direct_reference.json "one_link_fda".best_cost (error estimate 4.5e-10).
const ONE_LINK_FDA_DIRECT: f64 = 2.1212368823307584;

fn example(name: &str) -> pontryagin::ocp::Ocp {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name);
    match pontryagin::problem_file::read_problem_file(&path) {
        Ok(pontryagin::problem_file::Problem::Ocp(o)) => *o,
        _ => panic!("{name}"),
    }
}

fn solve_file(name: &str, path_tol: Option<f64>) -> pontryagin::indirect::OcpRun {
    let mut s = pontryagin::indirect::SolveSettings::default();
    if let Some(p) = path_tol {
        s.steps.path_tol = p;
    }
    let run = pontryagin::indirect::solve_ocp(&example(name), &s, &pontryagin::ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(run.status, pontryagin::indirect::RunStatus::Solved, "{name}");
    run
}

#[test]
fn one_link_on_the_path_tolerance_reaches_the_direct_optimum() {
    let run = solve_file("one_link.toml", None);
    let (last, path) = run.steps.split_last().unwrap();
    let sol = run.solution.as_ref().unwrap();
    // The answer at tol 1e-6: 9.9e-9 from the FDA optimum measured, as the path at 1e-6 gives.
    assert!((sol.cost - ONE_LINK_FDA_DIRECT).abs() < 1.5e-8, "J = {}", sol.cost);
    assert!(sol.max_residual <= 1e-6, "{}", sol.max_residual);
    // The path on coarse meshes (measured: 35-58 nodes, the last 400).
    let most = path.iter().map(|s| s.solution.nodes).max().unwrap();
    assert!(most * 4 < last.solution.nodes, "path {most} nodes, last {}", last.solution.nodes);
    let tight = solve_file("one_link.toml", Some(1e-6));
    let j = tight.solution.as_ref().unwrap().cost;
    assert!((sol.cost - j).abs() < 1e-8, "{} vs every step at tol: {j}", sol.cost);
}

#[test]
fn a_constant_stage_keeps_the_full_tolerance() {
    // van_der_pol.toml: c 0 -> 1 at dt = 0.1, then dt 0.1 -> 0.001 in log steps.
    let run = solve_file("van_der_pol.toml", None);
    let dt_steps: Vec<_> = run.steps.iter().filter(|s| s.parameter == "dt").collect();
    assert!(dt_steps.len() >= 2);
    for s in &dt_steps {
        assert!(s.solution.max_residual <= 1e-6, "dt = {}: residual {}", s.value, s.solution.max_residual);
    }
    let c_steps: Vec<_> = run.steps.iter().filter(|s| s.parameter == "c").collect();
    let (c_last, c_path) = c_steps.split_last().unwrap();
    assert!(c_path.iter().all(|s| s.solution.nodes * 4 < c_last.solution.nodes), "{:?}",
        c_steps.iter().map(|s| s.solution.nodes).collect::<Vec<_>>());
}

#[test]
fn path_tol_outside_0_1_is_refused_by_name() {
    for bad in [0.0, 1.0, -1e-3, f64::NAN] {
        let mut s = pontryagin::indirect::SolveSettings::default();
        s.steps.path_tol = bad;
        let e = s.validate().expect_err("refused");
        assert!(e.problems.iter().any(|p| p.keys == ["path_tol"] && p.message.contains("`path_tol` must be in (0, 1)")), "{bad}: {e:?}");
    }
}

#[test]
fn a_fixed_list_polishes_its_last_value_only() {
    let (full, path) = settings();
    for values in [&[1.0][..], &[0.0, 0.5, 1.0][..]] {
        let mut fam = Bratu::new(f64::INFINITY, 0);
        let mut sched = pontryagin::homotopy::FixedSchedule::new(values);
        let cont = run_on_path(&mut fam, &mut sched, &zero_guess(), &full, &path, None, None).unwrap();
        assert_eq!(cont.status, ContinuationStatus::Completed);
        let got: Vec<(f64, f64)> = fam.calls.borrow().iter().map(|c| (c.c, c.tol)).collect();
        let mut want: Vec<(f64, f64)> = values.iter().map(|&v| (v, PATH_TOL)).collect();
        want.push((1.0, TOL));
        assert_eq!(got, want);
        assert!(cont.steps.last().unwrap().solution.max_residual <= TOL);
    }
}
