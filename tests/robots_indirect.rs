//! The two-link time-optimal problems (paper sec. 5.2) solved by the INDIRECT method from
//! the zero guess with the files' own homotopy schedule (eq 56, c: 0 -> 1), as
//! `pontryagin solve FILE` does, against the direct method at the same eps
//! (examples/robots_direct.rs, Hermite–Simpson N = 800, numbers in docs/robots.md).
//! Run with `--release` (each solve takes 1-6 s there, the two constrained files by the FDA
//! 1-1.5 min each; they run in parallel).

#[path = "robots_common/mod.rs"]
mod common;

use pontryagin::ScheduleChoice;
use pontryagin::bvp::BvpStatus;
use pontryagin::indirect::{solve_ocp, SolveSettings, OcpRun, OcpSolution, RunStatus};
use pontryagin::ocp::{ContinuationParameter, Ocp, Stage, StagePath, Spacing};

/// Case A at eps = 1e-3: direct minimum time and cost, N = 800 (docs/robots.md sec. 1).
const TF_A: f64 = 1.254467869;
const J_A: f64 = 1.5756863211;
/// Case B at eps = 1e-3, N = 800.
const TF_B: f64 = 1.081870528;
const J_B: f64 = 1.1724395717;
/// Case A in the bang-bang limit: the direct time at N = 800 with the former files
/// (eps = 1e-6 on u^2 in N^2 m^2; with eps = 0 the same to 1e-7 s).
const TF_A_BANG_BANG: f64 = 1.254467323;
/// Tolerance on tf against the direct value: the direct times at N = 400 and 800 differ by
/// 4.2e-7 s (A) and 4.8e-7 s (B), because the switching times fall between the uniform
/// nodes; the indirect mesh places nodes in the switching bands. Measured indirect - direct:
/// 1.2e-7 s (A), -1.0e-7 s (B).
const TF_TOL: f64 = 1e-6;
/// The same for the cost (measured 2.0e-7, -1.0e-7).
const J_TOL: f64 = 1e-6;
/// The constrained cases (|q2'| <= 3) by the direct method at N = 800 (docs/robots.md sec. 1).
const TF_A_CONSTRAINED: f64 = 1.327283086;
const TF_B_CONSTRAINED: f64 = 1.095211635;
/// Tolerance on tf of the constrained files by the FDA against the direct times: the direct
/// N = 400 / 800 difference (4e-7 s) plus the soft rows' slack (rho mu, the rows met to
/// 2.4e-5 rad/s at rho = 1e-6, time gained O(1e-6) s).
const TF_TOL_CONSTRAINED: f64 = 5e-6;
/// Largest |q2'| - 3 allowed with the files' final softness rho = 1e-6 (measured 2.4e-5 (A),
/// 1.0e-5 (B); the FDA offset itself keeps q2' at 3 on the arc).
const SOFT_VIOLATION: f64 = 1e-4;
/// The penalty eps of `pontryagin solve --method penalty` (src/cli/compare.rs
/// DEFAULT_PENALTY_EPS).
const PENALTY_EPS: f64 = 1e-3;
/// Torque limits, N m (Table I).
const U_MAX: [f64; 2] = [25.0, 9.0];

fn solve(ocp: &Ocp, settings: &SolveSettings) -> (OcpRun, OcpSolution) {
    let run = solve_ocp(ocp, settings, &ScheduleChoice::ProblemDefault, None).expect("the problem is set up");
    assert_eq!(run.status, RunStatus::Solved, "{}: {:?}", ocp.name, run.status);
    let sol = run.solution.clone().expect("a solution");
    assert_eq!(sol.status, BvpStatus::Converged);
    assert_eq!(sol.c, 1.0);
    (run, sol)
}

/// Total length of the active arcs of the constraint called `name`.
fn active_time(sol: &OcpSolution, name: &str) -> f64 {
    let c = sol.constraint(name).unwrap_or_else(|| panic!("no constraint `{name}`"));
    c.active_arcs.iter().map(|(a, b)| b - a).sum()
}

/// Torques within their bounds at every node; bang-bang: each torque on a bound (either
/// one) for at least 99 % of the motion, with exactly `arcs` arcs on the bounds.
fn assert_bang_bang(sol: &OcpSolution, arcs: [usize; 2]) {
    assert!(sol.max_violation() <= 1e-9, "violation {}", sol.max_violation());
    for (j, (umax, name)) in U_MAX.iter().zip(["u1", "u2"]).enumerate() {
        let peak = sol.controls.iter().map(|u| u[j].abs()).fold(0.0, f64::max);
        assert!(peak <= umax + 1e-9, "|{name}| peaks at {peak}");
        let lower = format!("{name} >= -{umax}");
        let upper = format!("{name} <= {umax}");
        let on_bound = active_time(sol, &lower) + active_time(sol, &upper);
        assert!(on_bound > 0.99 * sol.final_time, "{name} on its bounds for {on_bound} s of {}", sol.final_time);
        let n = sol.constraint(&lower).unwrap().active_arcs.len() + sol.constraint(&upper).unwrap().active_arcs.len();
        assert_eq!(n, arcs[j], "{name}: {n} arcs on the bounds");
    }
}

/// Smallest value of state `name` over the nodes.
fn min_state(ocp: &Ocp, sol: &OcpSolution, name: &str) -> f64 {
    let i = common::state_index(ocp, name);
    sol.states.iter().map(|x| x[i]).fold(f64::INFINITY, f64::min)
}

#[test]
fn case_a_solves_to_minimum_time_and_matches_the_direct_method() {
    let ocp = common::load("two_link_tocp.toml");
    let (run, sol) = solve(&ocp, &SolveSettings::default());
    assert!((sol.final_time - TF_A).abs() < TF_TOL, "tf = {} vs direct {TF_A}", sol.final_time);
    assert!((sol.cost - J_A).abs() < J_TOL, "J = {} vs direct {J_A}", sol.cost);
    // u1: -, +, - ; u2: +, -, + (three arcs each, two switches)
    assert_bang_bang(&sol, [3, 3]);
    // the global optimum swings link 1 backwards first (direct: q1 down to -0.24 rad); the
    // extremal a one-stage schedule reaches (tf = 1.424 s) never has q1 < 0
    let q1min = min_state(&ocp, &sol, "q1");
    assert!((-0.25..-0.22).contains(&q1min), "min q1 = {q1min}");
    assert!(run.steps.len() >= 5, "{} homotopy steps", run.steps.len());
    // The box-only law is continuous: no jump intervals (the narrow intervals at the torque
    // switches are at their round-off level, not jumps; measured: 18 reported as jumps
    // before bvp::mesh::resolved_residuals).
    assert!(sol.jumps.is_empty(), "jumps at {:?}", sol.jumps);
}

#[test]
fn case_b_solves_to_minimum_time_and_matches_the_direct_method() {
    let ocp = common::load("two_link_tocp_b.toml");
    let (_, sol) = solve(&ocp, &SolveSettings::default());
    assert!((sol.final_time - TF_B).abs() < TF_TOL, "tf = {} vs direct {TF_B}", sol.final_time);
    assert!((sol.cost - J_B).abs() < J_TOL, "J = {} vs direct {J_B}", sol.cost);
    assert_bang_bang(&sol, [3, 3]);
    // D was chosen so that the (eps = 1e-6) minimum time is the paper's 1.08187 s
    assert!((sol.final_time - 1.08187).abs() < 2e-6, "tf = {}", sol.final_time);
    assert!(sol.jumps.is_empty(), "jumps at {:?}", sol.jumps);
}

/// After the file's c stages, a third stage lowers eps from 1e-3 to 1e-5 (log steps) at
/// c = 1; with the BVP tolerance 1e-5 (at 1e-6 Newton stops near eps = 4e-4) the time
/// reaches the bang-bang limit: the direct time at eps = 1e-6.
#[test]
fn case_a_eps_stage_reaches_the_bang_bang_time() {
    let mut ocp = common::load("two_link_tocp.toml");
    common::set_constant(&mut ocp, "eps", 1e-5);
    ocp.homotopy.schedules[0].stages.push(Stage {
        parameter: ContinuationParameter::Constant("eps".into()),
        path: StagePath::Automatic { from: 1e-3, to: 1e-5, spacing: Spacing::Logarithmic },
    });
    let mut settings = SolveSettings::default();
    settings.bvp = settings.bvp.with_tol(1e-5);
    let (_, sol) = solve(&ocp, &settings);
    // measured: 1.254467307 s, 1.6e-8 below the direct value
    assert!((sol.final_time - TF_A_BANG_BANG).abs() < TF_TOL, "tf = {} vs {TF_A_BANG_BANG}", sol.final_time);
    assert!(sol.final_time < TF_A, "tf = {} not below the eps = 1e-3 time {TF_A}", sol.final_time);
    assert_bang_bang(&sol, [3, 3]);
}

/// A constrained file (|q2'| <= 3 by FDA, kappa = kappa0 (1 - c), soft rows) solved as
/// `pontryagin solve FILE` does: c: 0 -> 0.2 -> 1 at softness rho = 1e-4, then rho -> 1e-6.
/// Checks: c = 1, tf against the direct time of the pure state constraint, the elbow on its
/// limit for at least `min_arc` s (to rho mu; max |q2'| - 3 is the violation), torques within
/// their bounds. With hard rows (rho = 0) the same run stops at c = 0.9575 (A) / 0.9978 (B).
fn assert_constrained_fda(file: &str, tf_direct: f64, min_arc: f64) {
    let ocp = common::load(file);
    let (_, sol) = solve(&ocp, &SolveSettings::default());
    let tf = sol.final_time;
    assert!((tf - tf_direct).abs() < TF_TOL_CONSTRAINED, "{file}: tf = {tf}, direct {tf_direct}");
    let w2 = common::state_index(&ocp, "w2");
    let peak = sol.states.iter().map(|x| x[w2].abs()).fold(0.0, f64::max);
    assert!(peak > 3.0 - 1e-4, "{file}: peak |w2| = {peak}, the limit is not reached");
    assert!(sol.max_violation() <= SOFT_VIOLATION, "{file}: violation {}", sol.max_violation());
    assert!((peak - 3.0).max(0.0) <= sol.max_violation() + 1e-12, "{file}: peak |w2| = {peak}");
    let arc = active_time(&sol, "elbow_speed_upper");
    assert!(arc > min_arc, "{file}: on the upper limit for {arc} s");
    for (j, umax) in U_MAX.iter().enumerate() {
        let top = sol.controls.iter().map(|u| u[j].abs()).fold(0.0, f64::max);
        assert!(top <= umax + 1e-9, "{file}: |u{}| peaks at {top}", j + 1);
    }
}

/// Measured: tf = 1.3272833564 s (+2.7e-7 s over the direct time), max |q2'| - 3 = 2.4e-5,
/// upper arc 0.42 s.
#[test]
fn case_a_constrained_by_the_fda_reaches_minimum_time() {
    assert_constrained_fda("two_link_tocp_constrained.toml", TF_A_CONSTRAINED, 0.3);
}

/// Measured: tf = 1.0952125244 s (+8.9e-7 s), violation 1.0e-5, upper arc 0.114 s.
#[test]
fn case_b_constrained_by_the_fda_reaches_minimum_time() {
    assert_constrained_fda("two_link_tocp_b_constrained.toml", TF_B_CONSTRAINED, 0.08);
}

/// The constrained files with every state constraint by the exponential penalty (eq 33,
/// eps = 1e-3, the default of `pontryagin solve --method penalty`), continued in c with the
/// files' schedule (whose last stage, the FDA softness, is dropped as unused): solved to
/// c = 1, the paper's baseline (docs/robots.md sec. 1). The penalty is an interior method: the
/// speed stays below the limit, and the time lies above the direct constrained time by the
/// penalty's offset. Measured: tf = 1.3279224 s (A, +0.64 ms over the direct 1.3272831 s),
/// 1.0953716 s (B, +0.16 ms over 1.0952116 s); peak |w2| = 3 - 0.0056 (A), w2 <= 3 (B).
#[test]
fn constrained_files_by_the_penalty_reach_minimum_time() {
    use pontryagin::ocp::StateConstraintMethod;
    for (file, tf_direct) in [("two_link_tocp_constrained.toml", TF_A_CONSTRAINED), ("two_link_tocp_b_constrained.toml", TF_B_CONSTRAINED)] {
        let ocp = common::load(file).map_state_constraint_methods(|_| StateConstraintMethod::penalty(PENALTY_EPS));
        let (run, sol) = solve(&ocp, &SolveSettings::default());
        assert_eq!(run.status, RunStatus::Solved, "{file}: {:?}", run.status);
        assert_eq!(sol.c, 1.0, "{file}");
        let tf = sol.final_time;
        assert!(tf > tf_direct && tf < tf_direct + 1e-3, "{file}: tf = {tf}, direct {tf_direct}");
        let w2 = common::state_index(&ocp, "w2");
        let peak = sol.states.iter().map(|x| x[w2].abs()).fold(0.0, f64::max);
        assert!(peak < 3.0 && peak > 2.95, "{file}: peak |w2| = {peak}");
        assert!(sol.max_violation() <= 1e-9, "{file}: violation {}", sol.max_violation());
    }
}
