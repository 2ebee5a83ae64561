//! The first solve of a plain problem (issue #15, item 5: recovery before giving up): when
//! nothing converges from the straight line, the solver tries other starts by itself and
//! records them (`DesignedReport::first_solve`, `first_solve` in summary.json). Zoo files
//! solved as `pontryagin solve FILE` does, against their references.

mod zoo_common;

use pontryagin::indirect::RunStatus;
use zoo_common::{load, solve, zoo_entry};

#[test]
fn a_cost_linear_in_a_bounded_control_gets_a_larger_first_weight() {
    // Moon landing, min int u dt with 0 <= u <= 3: at the zero guess eps ((u - m)/r)^2 + u
    // is minimal on the bound u = 0 for eps = 0.1 (singular Newton matrix from both starts);
    // the first solve converges at eps = 1, the decades go on from there, and the optimum
    // is the bang-bang one (bench/reference/moon_landing.py: J = 1.8431862824).
    let run = solve(&load("zoo/moon_landing.toml"));
    assert_eq!(run.status, RunStatus::Solved);
    let tried = &run.designed.as_ref().unwrap().first_solve;
    let failed: Vec<bool> = tried.iter().map(|a| a.failed.is_some()).collect();
    assert_eq!(failed, [true, true, false], "{tried:?}");
    assert!(tried[2].start.contains("eps = 1"), "{tried:?}");
    assert_eq!(run.regularization.as_ref().unwrap().start, 1.0);
    let j = run.optimum().unwrap().cost;
    let exact = zoo_entry("moon_landing")["analytic"].as_f64().unwrap();
    assert!((j - exact).abs() < 1e-7, "J = {j} vs {exact}");
}

#[test]
fn a_swing_up_continues_its_final_values_from_the_drift_path() {
    // Cart-pole swing-up (min int u^2): from the straight line (theta 0 -> pi, costates 0)
    // Newton fails; at rest the pole hangs, so with the final values moved to where that
    // drift path ends (theta(2) = 0) the zero control solves the problem, and continuing
    // them in c to the stated ones reaches the swing-up (the direct reference of
    // bench/reference/zoo_reference.py to 1e-9).
    let run = solve(&load("zoo/cartpole_swing_up.toml"));
    assert_eq!(run.status, RunStatus::Solved);
    let tried = &run.designed.as_ref().unwrap().first_solve;
    assert_eq!(tried.len(), 2, "{tried:?}");
    assert!(tried[0].failed.is_some() && tried[0].start == "line guess", "{tried:?}");
    assert!(tried[1].failed.is_none() && tried[1].start.starts_with("drift path"), "{tried:?}");
    let reference = zoo_entry("cartpole_swing_up")["value"].as_f64().unwrap();
    let j = run.optimum().unwrap().cost;
    assert!((j - reference).abs() < 1e-7 * reference, "J = {j} vs {reference}");
}
