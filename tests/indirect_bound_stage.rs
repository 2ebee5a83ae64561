//! Control bounds follow every continuation stage: one-link without the state constraint,
//! `|u| <= umax`, a c stage, then a stage on `umax` = 10, 9, 8 (issue 14; before, every
//! step kept the file's `umax = 8` with max u = 8.000 and 0 Newton iterations). And a stage on a
//! constant the transformed problem does not use is refused, naming the stage and the
//! constant.

use pontryagin::ScheduleChoice;
use pontryagin::indirect::pipeline::{InertStage, SolveOcpError};
use pontryagin::indirect::{solve_ocp, SolveSettings, OcpRun, RunStatus};
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::ocp::Ocp;

/// examples/one_link_unconstrained.toml with the bound `umax` (declared `umax_value`), an
/// unused constant `k` and the given schedules.
fn one_link(umax_value: f64, schedules: &str) -> Ocp {
    let text = format!(
        r#"
[ocp]
name = "one_link_umax"
t0 = 0.0
tf = 2.0

[constants]
g = 9.8
l = 1.0
m = 2.0
v = 6.0
umax = {umax_value}
k = 3.0

[states]
x1 = {{ initial = 0.0, final = 0.4 }}
x2 = {{ initial = 0.0, final = 0.0 }}

[controls]
u = {{ lower = "-umax", upper = "umax" }}

[dynamics]
x1 = "x2"
x2 = "-g/l*sin(x1) - v/(m*l^2)*x2 + u/(m*l^2)"

[cost]
running = "0.5*((x1 - 0.4)^2 + (u - 7.63)^2)"

[homotopy.aux.dynamics]
x2 = "-g/l*x1 - v/(m*l^2)*x2 + u/(m*l^2)"

[homotopy.schedules]
{schedules}
"#
    );
    match parse_problem("one_link_umax.toml", &text) {
        Ok(Problem::Ocp(o)) => *o,
        Ok(Problem::Bvp(_)) => panic!("not an OCP"),
        Err(e) => panic!("does not parse:\n{e}"),
    }
}

const C_STAGE: &str = r#"{ parameter = "c", values = [0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1] }"#;

fn max_u(run: &OcpRun, step: usize) -> f64 {
    run.steps[step].solution.controls.iter().map(|u| u[0]).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn a_stage_on_a_bound_constant_moves_the_bound() {
    // At a fixed umax = 10 the bound is inactive: max u = 8.346.
    let fixed = solve_ocp(&one_link(10.0, &format!("paper = [ {C_STAGE} ]")), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None)
        .unwrap();
    assert_eq!(fixed.status, RunStatus::Solved);
    let free = max_u(&fixed, fixed.steps.len() - 1);
    assert!((free - 8.346).abs() < 1e-3, "max u = {free}");
    // The same problem as the first umax step (the c stage ran at umax = 10, its start).
    let ocp = one_link(8.0, &format!(r#"staged = [ {C_STAGE}, {{ parameter = "umax", values = [10, 9, 8] }} ]"#));
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert_eq!(run.status, RunStatus::Solved);
    let umax_steps: Vec<usize> = (0..run.steps.len()).filter(|&k| run.steps[k].parameter == "umax").collect();
    let values: Vec<f64> = umax_steps.iter().map(|&k| run.steps[k].value).collect();
    assert_eq!(values, vec![10.0, 9.0, 8.0]);
    let at10 = max_u(&run, umax_steps[0]);
    assert!((at10 - 8.346).abs() < 1e-3, "umax = 10: max u = {at10}");
    assert!((at10 - free).abs() < 1e-6, "umax = 10: max u = {at10}, fixed problem {free}");
    // umax = 9 lies above the free maximum 8.346: the bound stays inactive and the solution
    // is that of umax = 10. At umax = 8 the bound is active.
    for (&k, bound) in umax_steps[1..].iter().zip([9.0_f64, 8.0]) {
        let mu = max_u(&run, k);
        let expected = bound.min(free);
        assert!((mu - expected).abs() < 1e-6, "umax = {bound}: max u = {mu}, expected {expected}");
        // The reported bound row is the moved one.
        let report = &run.steps[k].solution.constraints;
        assert!(report.iter().any(|c| c.name == format!("u <= {bound}")), "{:?}", report.iter().map(|c| &c.name).collect::<Vec<_>>());
    }
}

#[test]
fn a_stage_on_an_unused_constant_is_refused() {
    let ocp = one_link(10.0, &format!(r#"inert = [ {C_STAGE}, {{ parameter = "k", values = [4, 3] }} ]"#));
    let err = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap_err();
    let expected = InertStage {
        schedule: "inert".into(),
        stage: 1,
        constant: "k".into(),
    };
    assert_eq!(err, SolveOcpError::InertStage(expected));
    let text = err.to_string();
    assert!(text.contains("stage 2 of schedule `inert`") && text.contains("`k`"), "{text}");
}
