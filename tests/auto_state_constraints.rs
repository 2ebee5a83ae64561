//! State constraints without hand stages (issue #15 item 3): a constraint stated without
//! `method` gets FDA (order 1) or the Taylor form of its order, and `solve` on a file
//! without `[homotopy]` runs the designed continuation (first solve without the
//! constraint, `g - s M <= 0` with `s: 1 -> 0` at a coarse `dt`, then `dt` to its value).
//! Zoo files solved as `pontryagin solve FILE` does, against their references; tolerances
//! about 3x the error measured on 2 shared cores.

mod zoo_common;

use pontryagin::indirect::{designed_continuation, OcpRun, RunStatus};
use pontryagin::ocp::{parse_ocp, StateConstraintMethod, DEFAULT_LOOKAHEAD_DT};
use zoo_common::{load, solve};

/// Solves the zoo file `name`, asserts a converged run with every continued constraint at
/// its stated `dt` and a cost within `tol` (relative to `max(1, |J_ref|)`) of `reference`.
fn check_zoo(name: &str, reference: f64, tol: f64) -> OcpRun {
    let ocp = load(&format!("zoo/{name}.toml"));
    let run = solve(&ocp);
    assert_eq!(run.status, RunStatus::Solved, "{name}: {:?}", run.status);
    let sol = run.solution.as_ref().unwrap();
    let err = (sol.cost - reference).abs() / reference.abs().max(1.0);
    assert!(err <= tol, "{name}: J = {} vs {reference}: relative error {err:e} > {tol:e}", sol.cost);
    let designed = run.designed.as_ref().expect("a designed continuation");
    assert!(!designed.constraints.is_empty());
    for c in &designed.constraints {
        assert_eq!(c.dt_reached, Some(c.dt), "{name}: `{}` stopped at dt = {:?}", c.name, c.dt_reached);
        assert!(c.chosen, "{name}: the file states no method");
    }
    run
}

#[test]
fn van_der_pol_plain_reaches_the_fda_reference() {
    // bench/reference/direct_reference.json `van_der_pol_fda`: 2.9538783579 (+-2.1e-10);
    // measured error 1.6e-9.
    let run = check_zoo("van_der_pol_plain", 2.953_878_357_919_995_4, 5e-9);
    let c = &run.designed.as_ref().unwrap().constraints[0];
    // x1 >= -0.4 is of order 1 (x1' holds u): FDA, from dt = (tf - t0)/20 = 0.25.
    assert_eq!(c.order, 1);
    assert!(matches!(c.method, StateConstraintMethod::Fda { .. }));
    assert_eq!(c.dt_start, 0.25);
    // Without the constraint x1 falls to about -0.51: max g = -0.4 - x1 > 0, relaxed above it.
    let m = c.max_unconstrained.unwrap();
    assert!(m > 0.0 && c.relaxation > m, "max g {m}, M {}", c.relaxation);
    assert!(run.solution.as_ref().unwrap().max_violation() <= 1e-9);
}

#[test]
fn speed_limited_min_time_reaches_the_analytic_time() {
    // tf = x0/vmax + vmax = 2.5; measured error 4.0e-7 (the FDA row at dt = 1e-3 and the
    // regularization settled at eps = 1e-4).
    let run = check_zoo("double_integrator_speed_limit", 2.5, 1.2e-6);
    let reg = run.regularization.as_ref().expect("bang-bang: regularized");
    assert!(reg.final_time_anchor);
    // The two sides of |v| <= vmax, both first order.
    let d = run.designed.as_ref().unwrap();
    assert_eq!(d.constraints.len(), 2);
    assert!(d.constraints.iter().all(|c| c.order == 1));
    // The stages: eps first solve, c (anchor), s, dt_scale, then eps decades.
    let names: Vec<&str> = d.schedule.stages.iter().map(|s| s.parameter.name()).collect();
    assert_eq!(&names[..4], &["eps_reg", "c", "s_relax", "dt_scale"], "{names:?}");
}

#[test]
fn one_link_plain_still_reaches_the_fda_reference() {
    // direct_reference.json `one_link_fda`: 2.1212368823 (+-4.5e-10); measured 2.0e-9.
    let _ = check_zoo("one_link_plain", 2.121_236_882_330_758_4, 6e-9);
}

#[test]
fn a_constraint_without_method_reads_as_automatic() {
    let text = r#"
[ocp]
name = "auto"
t0 = 0.0
tf = 1.0
[states]
x = { initial = 0.0, final = 0.0 }
v = { initial = 1.0, final = -1.0 }
[controls]
u = {}
[dynamics]
x = "v"
v = "u"
[cost]
running = "0.5*u^2"
[[state_constraint]]
name = "ceiling"
constraint = "x <= 0.2"
[[state_constraint]]
name = "speed"
constraint = "v <= 2"
dt = 0.01
"#;
    let ocp = parse_ocp("auto.toml", text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ocp.state_constraints[0].method, StateConstraintMethod::automatic(DEFAULT_LOOKAHEAD_DT));
    assert_eq!(ocp.state_constraints[1].method, StateConstraintMethod::automatic(0.01));
    assert_eq!(ocp.state_constraint_orders().unwrap(), vec![2, 1]);
    assert_eq!(ocp.resolved_method(0).unwrap(), StateConstraintMethod::taylor(DEFAULT_LOOKAHEAD_DT, 2));
    assert_eq!(ocp.resolved_method(1).unwrap(), StateConstraintMethod::fda(0.01));
    // The plan says what the solver builds: left out first, then relaxed at dt = 1/20.
    let plan = designed_continuation(&ocp).unwrap();
    assert!(plan.regularization.is_none() && plan.is_active());
    assert_eq!(plan.constraints[0].dt_start, Some(0.05));
    assert_eq!(plan.constraints[1].dt, Some(0.01));
    let text = plan.to_string();
    assert!(text.contains("`ceiling`: order 2, Taylor order 2 (chosen by the solver)"), "{text}");
    // A Taylor order without a method is refused where it stands.
    let bad = text_with_order();
    let err = parse_ocp("bad.toml", &bad).unwrap_err().to_string();
    assert!(err.contains("`order` needs a `method`") && err.contains("bad.toml:"), "{err}");
}

fn text_with_order() -> String {
    r#"
[ocp]
name = "bad"
t0 = 0.0
tf = 1.0
[states]
x = { initial = 0.0 }
[controls]
u = {}
[dynamics]
x = "u"
[cost]
running = "u^2"
[[state_constraint]]
constraint = "x <= 1"
order = 2
"#
    .to_owned()
}

#[test]
fn second_order_constraints_reach_the_stated_dt() {
    // Bryson-Denham (x <= l, x'' = u): the Taylor row of order 2 has the gain 4/dt^4 in the
    // costate equation, so at dt = 1e-3 the collocation residual carries the rounding of x
    // times 4e12 (the BVP core's rounding floor) and the elimination sees entries of 1e9 next
    // to pivots of 1e-5 (its column-relative pivot test). The designed continuation reaches
    // the stated dt = 1e-3 and the analytic optimum: J = 4/(9 l) = 4 (arc, l = 1/9) and
    // 8 (1 - 6 l + 12 l^2) = 2.24 (touch, l = 1/5), within the O(dt^2) look-ahead bias.
    for (name, exact) in [("bryson_denham_arc", 4.0), ("bryson_denham_touch", 2.24)] {
        let run = solve(&load(&format!("zoo/{name}.toml")));
        assert!(matches!(run.status, RunStatus::Solved), "{name}: {:?}", run.status);
        let c = &run.designed.as_ref().unwrap().constraints[0];
        assert_eq!(c.order, 2);
        let reached = c.dt_reached.unwrap();
        assert!((reached - c.dt).abs() <= 1e-12 * c.dt && c.dt == 1e-3, "{name}: dt reached {reached} of {}", c.dt);
        let cost = run.optimum().unwrap().cost;
        assert!((cost - exact).abs() <= 1e-6 * exact, "{name}: J = {cost}, exact {exact}");
    }
}

#[test]
fn softness_applies_to_a_constraint_without_method() {
    // `--softness` on a plain file: the constraint gets the method the solver chooses, soft.
    let ocp = load("zoo/bryson_denham_arc.toml").with_softness(1e-4);
    assert_eq!(
        ocp.state_constraints[0].method,
        StateConstraintMethod::taylor(DEFAULT_LOOKAHEAD_DT, 2).with_softness(1e-4)
    );
}
