//! The direct start (issue #17 item 4, `direct::start`): a coarse Hermite-Simpson NLP by
//! IPOPT, its states and defect-multiplier costates as the guess of the indirect solve.
//! Reference values: cartpole_swing_up 66.75425426 (bench/reference/zoo_reference.json,
//! CasADi + IPOPT, +-5.6e-8), one_link 2.1212368823 (FDA, direct_reference.json).
#![cfg(feature = "ipopt")]

mod cli_common;
mod examples_common;

use examples_common::load_ocp;
use pontryagin::direct::start::{solve_from_direct, DIRECT_START_INTERVALS};
use pontryagin::indirect::{solve_ocp, SolveSettings, WarmPath};
use pontryagin::ScheduleChoice;

#[test]
fn the_direct_start_solves_the_cart_pole_at_c_1_without_the_continuation() {
    // The zoo's cart-pole needs the designed continuation's longest path from the line
    // (examples/zoo/README.md: 16.9 s); from the direct solution the real problem converges.
    let ocp = load_ocp("zoo/cartpole_swing_up.toml");
    let run = solve_from_direct(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, DIRECT_START_INTERVALS, None).unwrap();
    let w = run.warm_start.as_ref().expect("a warm start");
    assert!(matches!(w.path, WarmPath::SolvedAtTarget { .. }), "{:?}", w.path);
    assert!(w.with_costates, "the direct costates are part of the guess");
    let stage = w.stage.as_ref().expect("the direct stage is reported");
    assert_eq!(stage.intervals, DIRECT_START_INTERVALS);
    assert_eq!(run.attempts, 1);
    let j = run.optimum().expect("certified").cost;
    assert!((j - 66.754_254_26).abs() < 1e-6 * 66.75, "J = {j}");
    // The direct value on 50 intervals is off by its mesh error, the indirect one is not.
    assert!((stage.cost - j).abs() > (j - 66.754_254_26).abs());
}

#[test]
fn a_tuned_example_from_the_direct_start_gives_the_continuations_value() {
    let ocp = load_ocp("one_link.toml");
    let cold = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let run = solve_from_direct(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, DIRECT_START_INTERVALS, None).unwrap();
    assert!(matches!(run.warm_start.as_ref().unwrap().path, WarmPath::SolvedAtTarget { .. }));
    let (jc, jd) = (cold.optimum().unwrap().cost, run.optimum().unwrap().cost);
    assert!((jc - jd).abs() < 1e-8, "{jc} vs {jd}");
    assert!((jd - 2.121_236_882_3).abs() < 1e-7, "J = {jd}");
}

#[test]
fn solve_starts_from_the_direct_solution_after_a_failed_continuation() {
    // --max-steps 1 stops one_link's continuation at its first stage; with IPOPT built in,
    // `solve` then starts from the direct solution and converges.
    let out = cli_common::out_dir("direct-start", "fallback");
    let o = cli_common::subcommand("solve", "one_link.toml", &out, &["--max-steps", "1", "--quiet"]);
    assert!(o.status.success(), "{}", cli_common::stderr(&o));
    let s = cli_common::read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "converged");
    assert_eq!(s["warm_start"]["path"], "solved_at_target");
    assert!(s["warm_start"]["stage"]["method"].as_str().unwrap().contains("direct"));
    assert!(s["retried"][0].as_str().unwrap().contains("direct start"), "{}", s["retried"]);
    assert!((cli_common::num(&s, "cost") - 2.121_236_882_3).abs() < 1e-7);
    // --init zero: the continuation alone, which stops.
    let out0 = cli_common::out_dir("direct-start", "zero");
    let o = cli_common::subcommand("solve", "one_link.toml", &out0, &["--max-steps", "1", "--quiet", "--init", "zero"]);
    assert!(!o.status.success());
    assert!(cli_common::read_json(&out0.join("summary.json")).get("warm_start").is_none());
    // A verify's direct.csv is a guess table too.
    let v = cli_common::out_dir("direct-start", "verify");
    let o = cli_common::subcommand("verify", "one_link.toml", &v, &["--quiet"]);
    assert!(o.status.success(), "{}", cli_common::stderr(&o));
    let g = cli_common::out_dir("direct-start", "from-direct-csv");
    let csv = v.join("direct.csv");
    let o = cli_common::subcommand("solve", "one_link.toml", &g, &["--guess", csv.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", cli_common::stderr(&o));
    let s = cli_common::read_json(&g.join("summary.json"));
    assert_eq!(s["warm_start"]["path"], "solved_at_target");
    assert_eq!(s["warm_start"]["with_costates"], true);
    for d in [out, out0, v, g] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_regularized_problem_starts_at_a_small_weight_from_the_direct_solution() {
    // Orbit raising (examples/zoo: H not strictly convex in the heading, regularized):
    // from the direct solution the real problem converges at eps = 1e-3 with no first
    // solve at eps = 0.1 and no decades above 1e-3. Reference: -1.525277701
    // (bench/reference/zoo_reference.json, +-1.5e-10).
    let ocp = load_ocp("zoo/orbit_raising.toml");
    let cold = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    let run = solve_from_direct(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, DIRECT_START_INTERVALS, None).unwrap();
    assert!(matches!(run.warm_start.as_ref().unwrap().path, WarmPath::FirstIterate));
    let d = run.designed.as_ref().expect("the designed continuation ran");
    assert!(d.first_solve[0].start.contains("the real problem at eps = 0.001"), "{:?}", d.first_solve);
    assert_eq!(d.first_solve[0].failed, None);
    let reg = run.regularization.as_ref().unwrap();
    assert_eq!(reg.start, 1e-3);
    let j = run.optimum().expect("certified").cost;
    assert!((j + 1.525_277_701).abs() < 1e-7, "J = {j}");
    assert!(run.steps.len() < cold.steps.len(), "{} vs {} steps", run.steps.len(), cold.steps.len());
}
