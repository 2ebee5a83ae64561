//! Bounded parameters and a bounded free final time (issue #16, item 1). The stationarity
//! of a bounded parameter `b` is the projected row `b = sat(sat(b) - dJ/db, lo, hi)`, so a
//! bound is a solution only where the cost points out of the box; a bounded `tf` keeps eq
//! 29's substitution (its bounds are then both stationary points; the active cases here are
//! the right ones). Closed forms at interior, lower and upper optima, as `pontryagin solve
//! FILE` runs them; the parameter from several guesses.

mod zoo_common;

use pontryagin::indirect::RunStatus;
use pontryagin::ocp::parse_ocp;
use zoo_common::solve;

/// `x' = p u`, `x(0) = 0`, `x(1) = 1`, `min int u^2 dt + w p^2`, `0.5 <= p <= 2`: for a fixed
/// `p`, `u = 1/p` and `J(p) = 1/p^2 + w p^2`, minimal at `p = w^(-1/4)` (`J = 2 sqrt(w)`)
/// where that lies in the box, else at the nearer bound.
fn scaled_control(w: f64, guess: f64) -> String {
    format!(
        r#"
[ocp]
name = "scaled_control"
t0 = 0.0
tf = 1.0
[constants]
w = {w}
[parameters]
p = {{ guess = {guess}, lower = 0.5, upper = 2.0 }}
[states]
x = {{ initial = 0.0, final = 1.0 }}
[controls]
u = {{}}
[dynamics]
x = "p*u"
[cost]
running = "u^2 + w*p^2"
"#
    )
}

#[test]
fn a_bounded_parameter_reaches_interior_lower_and_upper_optima() {
    for w in [1.0_f64, 0.1, 10.0, 100.0, 0.01] {
        let p_opt = w.powf(-0.25).clamp(0.5, 2.0);
        let j_opt = 1.0 / (p_opt * p_opt) + w * p_opt * p_opt;
        for guess in [0.6, 1.0, 1.25, 1.9] {
            let run = solve(&parse_ocp("scaled_control.toml", &scaled_control(w, guess)).unwrap());
            assert_eq!(run.status, RunStatus::Solved, "w = {w}, guess {guess}");
            let sol = run.solution.unwrap();
            assert!((sol.parameters[0] - p_opt).abs() < 1e-6 * p_opt, "w = {w}, guess {guess}: p = {}", sol.parameters[0]);
            assert!((sol.cost - j_opt).abs() < 1e-7 * j_opt, "w = {w}, guess {guess}: J = {} vs {j_opt}", sol.cost);
        }
    }
}

/// Rest-to-rest double integrator over distance 1, `min int (u^2 + 1) dt`: for a fixed
/// horizon `T` the effort is `12/T^3`, so `J(T) = 12/T^3 + T`, minimal at `T = 36^(1/4)`;
/// the bounds on `tf` clamp it. From the zero guess every `dF/dT` vanishes: the designed
/// continuation pins `tf` at its guess at `c = 0`.
fn effort_and_time(lower: f64, upper: f64) -> String {
    let guess = 2.0_f64.clamp(lower, upper);
    format!(
        r#"
[ocp]
name = "effort_and_time"
t0 = 0.0
tf = {{ guess = {guess}, lower = {lower}, upper = {upper} }}
[states]
x = {{ initial = 0.0, final = 1.0 }}
v = {{ initial = 0.0, final = 0.0 }}
[controls]
u = {{}}
[dynamics]
x = "v"
v = "u"
[cost]
running = "u^2 + 1"
"#
    )
}

#[test]
fn a_bounded_final_time_reaches_interior_lower_and_upper_optima() {
    let free = 36.0_f64.powf(0.25);
    for (lower, upper) in [(0.5, 10.0), (0.5, 2.0), (3.0, 10.0)] {
        let t_opt = free.clamp(lower, upper);
        let j_opt = 12.0 / t_opt.powi(3) + t_opt;
        let run = solve(&parse_ocp("effort_and_time.toml", &effort_and_time(lower, upper)).unwrap());
        assert_eq!(run.status, RunStatus::Solved, "tf in [{lower}, {upper}]");
        let sol = run.solution.unwrap();
        assert!((sol.final_time - t_opt).abs() < 1e-6 * t_opt, "tf in [{lower}, {upper}]: tf = {}", sol.final_time);
        assert!((sol.cost - j_opt).abs() < 1e-6 * j_opt, "tf in [{lower}, {upper}]: J = {} vs {j_opt}", sol.cost);
    }
}
