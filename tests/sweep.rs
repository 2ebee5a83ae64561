//! Sweeps (issue #19 item 2): a family of problems that differ in a constant or a fixed
//! boundary value, solved in parallel, each point from its solved neighbour; checked
//! against closed forms and against single solves of the same points.

mod cli_common;
mod examples_common;

use examples_common::load_ocp;
use pontryagin::indirect::{solve_ocp, SolveSettings};
use pontryagin::ocp::Ocp;
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::sweep::{sweep, PointOutcome, Sweep, SweepAxis, SweepError, SweepOptions};
use pontryagin::{Compare, OcpBuilder, ScheduleChoice, StateConstraintMethod};

/// The one-link FDA problem's cost from the direct reference
/// (bench/reference/direct_reference.json, as in tests/cli_solve.rs); the indirect solution
/// on its own mesh is within 2e-8 of it.
const ONE_LINK_FDA: f64 = 2.1212368823308;

fn run(ocp: &Ocp, axes: &[SweepAxis], workers: usize, warm_start: bool) -> Sweep {
    let options = SweepOptions { workers, warm_start };
    sweep(ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, axes, &options, None).unwrap()
}

fn cost(s: &Sweep, k: usize) -> f64 {
    s.points[k].run().and_then(|r| r.optimum()).unwrap_or_else(|| panic!("point {k}: {:?}", s.points[k].outcome)).cost
}

/// The README's boundary-arc problem with the bound `a` as a constant: `x' = u`,
/// `min int u^2/2 - x`, `x(0) = x(1) = 0`, `x <= a` by FDA.
fn boundary_arc() -> Ocp {
    let mut b = OcpBuilder::new("boundary arc");
    let a = b.constant("a", 0.08);
    let (x, u) = (b.state("x"), b.control("u"));
    b.dynamics(&x, &u).running_cost(0.5 * u.powi(2) - &x);
    b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.0]);
    b.state_constraint("x <= a", x.at_most(a), StateConstraintMethod::fda(1e-3));
    b.build().unwrap()
}

/// Its closed form: `J = 2 t1^3/3 - t1^2/2` with `t1 = sqrt(2a)` while the arc exists
/// (`a < 1/8`, the unconstrained maximum of `x = t(1-t)/2`), else `-1/24`.
fn boundary_arc_cost(a: f64) -> f64 {
    if a >= 0.125 {
        return -1.0 / 24.0;
    }
    let t1 = (2.0 * a).sqrt();
    2.0 * t1.powi(3) / 3.0 - t1 * t1 / 2.0
}

#[test]
fn a_sweep_of_the_bound_meets_the_closed_form_at_every_point_on_one_and_two_workers() {
    let axes = [SweepAxis::parse("a=0.02,0.04,0.06,0.08,0.1,0.12,0.15").unwrap()];
    let ocp = boundary_arc();
    for workers in [1, 2] {
        let s = run(&ocp, &axes, workers, true);
        assert_eq!(s.workers, workers);
        assert_eq!(s.solved(), 7);
        for (k, a) in axes[0].values.iter().enumerate() {
            // The FDA with dt = 1e-3 moves the optimum by O(dt): measured at most 4e-5 here.
            let (j, exact) = (cost(&s, k), boundary_arc_cost(*a));
            assert!((j - exact).abs() < 1e-4, "workers {workers}, a = {a}: J = {j}, closed form {exact}");
        }
        // Every point after a chunk's first one started from its neighbour.
        let warm = s.points.iter().filter(|p| p.warm_from.is_some()).count();
        assert_eq!(warm, 7 - workers, "workers {workers}");
        for p in s.points.iter().filter_map(|p| p.warm_from.map(|w| (p.index, w))) {
            assert_eq!(p.0.abs_diff(p.1), 1, "point {} started from {}", p.0, p.1);
        }
    }
}

/// examples/one_link.toml with its speed limit as the constant `x2max`.
fn one_link_with_speed_limit() -> Ocp {
    let text = std::fs::read_to_string(examples_common::example_path("one_link.toml")).unwrap();
    assert!(text.contains("constraint = \"x2 <= 0.4\""));
    let text = text
        .replace("constraint = \"x2 <= 0.4\"", "constraint = \"x2 <= x2max\"")
        .replace("[constants]\n", "[constants]\nx2max = 0.4\n");
    match parse_problem("one_link_x2max.toml", &text).unwrap() {
        Problem::Ocp(o) => *o,
        Problem::Bvp(_) => unreachable!(),
    }
}

#[test]
fn twenty_speed_limits_give_monotone_costs_equal_to_single_solves() {
    let ocp = one_link_with_speed_limit();
    let axes = [SweepAxis::linspace("x2max", 0.3, 0.6, 20)];
    let s = run(&ocp, &axes, 2, true);
    assert_eq!(s.solved(), 20, "{:?}", s.points.iter().map(|p| (p.index, p.solved())).collect::<Vec<_>>());
    // A looser limit cannot cost more.
    for k in 1..20 {
        assert!(cost(&s, k) < cost(&s, k - 1), "J({}) = {} after {}", axes[0].values[k], cost(&s, k), cost(&s, k - 1));
    }
    // Single cold solves of a few points agree to the BVP tolerance.
    for k in [0, 7, 13, 19] {
        let single = pontryagin::sweep::apply(&ocp, &[pontryagin::sweep::target(&ocp, "x2max").unwrap()], &[axes[0].values[k]]).unwrap();
        let cold = solve_ocp(&single, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
        let j = cold.optimum().unwrap().cost;
        assert!((j - cost(&s, k)).abs() < 1e-7 * (1.0 + j.abs()), "x2max = {}: sweep {} single {j}", axes[0].values[k], cost(&s, k));
    }
}

#[test]
fn a_point_that_cannot_be_solved_is_recorded_and_the_next_starts_from_the_last_solved() {
    // tf = 0 is not after t0: that point's problem is invalid; the others solve, and the
    // third starts from the first.
    let ocp = load_ocp("one_link.toml");
    let s = run(&ocp, &[SweepAxis::parse("tf=2,0,2.2").unwrap()], 1, true);
    assert!(s.points[0].solved() && s.points[2].solved());
    match &s.points[1].outcome {
        PointOutcome::Error(e) => assert!(e.contains("tf"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(s.points[2].warm_from, Some(0));
    assert!((cost(&s, 0) - ONE_LINK_FDA).abs() < 5e-8, "{}", cost(&s, 0));
}

#[test]
fn a_fixed_final_value_can_be_swept_and_bad_names_are_refused_with_a_suggestion() {
    let ocp = load_ocp("one_link.toml");
    let s = run(&ocp, &[SweepAxis::parse("x1_f=0.35,0.4").unwrap()], 2, true);
    assert!((cost(&s, 1) - ONE_LINK_FDA).abs() < 5e-8, "{}", cost(&s, 1));
    let sol = s.points[0].run().and_then(|r| r.optimum()).unwrap();
    let x1_end = sol.states.last().unwrap()[0];
    assert!((x1_end - 0.35).abs() < 1e-9, "x1(tf) = {x1_end}");
    let err = |name: &str| {
        let axes = [SweepAxis { name: name.into(), values: vec![1.0] }];
        sweep(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, &axes, &SweepOptions::default(), None).unwrap_err().to_string()
    };
    let e = err("gg");
    assert!(e.contains("`gg` is not a constant") && e.contains("did you mean `g`"), "{e}");
    let free = load_ocp("zoo/van_der_pol_plain.toml");
    let e = sweep(&free, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, &[SweepAxis { name: "x1_f".into(), values: vec![0.0] }], &SweepOptions::default(), None)
        .unwrap_err();
    assert!(matches!(e, SweepError::Name { .. }) && e.to_string().contains("free"), "{e}");
    let scop = load_ocp("one_link_scop.toml");
    let e = sweep(&scop, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, &[SweepAxis { name: "v".into(), values: vec![6.0] }], &SweepOptions::default(), None).unwrap_err();
    assert!(e.to_string().contains("method = \"scop\""), "{e}");
    let twice = [SweepAxis::parse("g=9,10").unwrap(), SweepAxis::parse("g=1,2").unwrap()];
    let e = sweep(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, &twice, &SweepOptions::default(), None).unwrap_err();
    assert!(e.to_string().contains("varied twice"), "{e}");
}

#[test]
fn a_grid_of_two_axes_is_solved_in_neighbour_order() {
    let ocp = boundary_arc();
    let mut ocp2 = ocp.clone();
    ocp2.constants.push(pontryagin::ocp::Constant { name: "unused".into(), value: 0.0 });
    let axes = [SweepAxis::parse("a=0.04,0.08").unwrap(), SweepAxis::parse("unused=0,1,2").unwrap()];
    let s = run(&ocp2, &axes, 1, true);
    assert_eq!(s.points.len(), 6);
    for p in &s.points {
        assert_eq!(p.values.len(), 2);
        let j = cost(&s, p.index);
        assert!((j - boundary_arc_cost(p.values[0])).abs() < 1e-4, "{:?}: {j}", p.values);
    }
    // Row-major indices (the last axis fastest); the snake visits 0 1 2 5 4 3.
    assert_eq!(s.points[3].warm_from, Some(4));
    assert_eq!(s.points[5].warm_from, Some(2));
}

#[test]
fn the_cli_writes_the_table_and_the_points_and_exits_0() {
    let out = cli_common::out_dir("sweep", "cli");
    let o = cli_common::subcommand("sweep", "one_link.toml", &out, &["--vary", "v=5,6,7", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "index,v,status,cost,final_time,c,max_violation,homotopy_steps,warm_from,warm_path,worker,wall_time_s,message");
    let row: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
    assert_eq!(&row[..3], ["1", "6.0", "converged"]);
    let j: f64 = row[3].parse().unwrap();
    assert!((j - ONE_LINK_FDA).abs() < 5e-8, "{j}");
    for k in 0..3 {
        assert!(out.join("points").join(format!("point_{k:04}.csv")).is_file());
    }
    let json = cli_common::read_json(&out.join("sweep.json"));
    assert_eq!(json["converged"], 3);
    let bad = cli_common::subcommand("sweep", "one_link.toml", &out, &["--vary", "vv=1:2:3"]);
    assert_eq!(bad.status.code(), Some(1));
    let text = String::from_utf8_lossy(&bad.stderr);
    assert!(text.contains("`vv` is not a constant") && text.contains("did you mean `v`"), "{text}");
}
