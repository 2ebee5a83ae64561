//! Bounded parameters and a bounded free final time (issue #16, item 1). The stationarity
//! of a bounded parameter `b` is the projected row `b = sat(sat(b) - dJ/db, lo, hi)`, so a
//! bound is a solution only where the cost points out of the box; a bounded `tf` keeps eq
//! 29's substitution (its bounds are then both stationary points): the certificate checks
//! the sign of `dJ/dtf` at an active bound, and `solve` retries a refuted one. Closed
//! forms at interior, lower and upper optima, as `pontryagin solve FILE` runs them; the
//! parameter from several guesses.

mod zoo_common;

use pontryagin::indirect::certificate::CertificateFailure;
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

/// `x' = u`, `x(0) = 0`, `x(tf) = 1`, `min (tf - 2)^2 + int u^2 dt`, `lower <= tf <= upper`:
/// `u = 1/tf`, `J(tf) = (tf - 2)^2 + 1/tf`, stationary where `2 (tf - 2) = 1/tf^2`
/// (tf* = 2.11208...), and `dJ/dtf = phi_tf + H = 2 (tf - 2) - 1/tf^2`.
fn terminal_time_cost(guess: f64, lower: f64, upper: f64) -> pontryagin::ocp::Ocp {
    let text = format!(
        r#"
[ocp]
name = "terminal_time_cost"
t0 = 0.0
tf = {{ guess = {guess}, lower = {lower}, upper = {upper} }}
[states]
x = {{ initial = 0.0, final = 1.0 }}
[controls]
u = {{}}
[dynamics]
x = "u"
[cost]
running = "u^2"
terminal = "(tf - 2)^2"
"#
    );
    parse_ocp("terminal_time_cost.toml", &text).unwrap()
}

/// The root of `2 (t - 2) = 1/t^2` by Newton.
fn stationary_tf() -> f64 {
    let mut t = 2.0_f64;
    for _ in 0..50 {
        let (f, df) = (2.0 * (t - 2.0) - t.powi(-2), 2.0 + 2.0 * t.powi(-3));
        t -= f / df;
    }
    t
}

#[test]
fn a_final_time_bound_the_cost_points_away_from_is_refuted_and_solved_again() {
    // From a guess next to either bound, eq 29's substitution converges on the bound
    // (dJ/dtf = 2 - 1/9 at tf = 3, -3 at tf = 1): the certificate refutes it, and the
    // solver solves again from the middle of the bounds.
    let t = stationary_tf();
    let j = (t - 2.0).powi(2) + 1.0 / t;
    for guess in [1.001, 2.999] {
        let ocp = terminal_time_cost(guess, 1.0, 3.0);
        let ind = pontryagin::indirect::Indirect::from_ocp(&ocp, &pontryagin::indirect::SolveSettings::default()).unwrap();
        let first = ind.solve(&ind.line_guess(15), None).unwrap();
        assert!(first.bvp.status.is_converged());
        let sol = ind.solution(&first.bvp);
        let (bound, slope) = if guess < 2.0 { (1.0, -3.0) } else { (3.0, 2.0 - 1.0 / 9.0) };
        assert!((sol.final_time - bound).abs() < 1e-9, "the BVP ends on the bound: tf = {}", sol.final_time);
        match ind.certificate(&first.bvp, &sol).failure {
            Some(CertificateFailure::FinalTimeBound { bound: b, derivative }) => {
                assert_eq!(b, bound);
                assert!((derivative - slope).abs() < 1e-6, "dJ/dtf = {derivative} vs {slope}");
            }
            other => panic!("guess {guess}: {other:?}"),
        }
        let run = solve(&ocp);
        let best = run.optimum().unwrap_or_else(|| panic!("guess {guess}: {:?}", run.status));
        assert!((best.final_time - t).abs() < 1e-6 * t, "guess {guess}: tf = {} vs {t}", best.final_time);
        assert!((best.cost - j).abs() < 1e-7, "guess {guess}: J = {} vs {j}", best.cost);
        assert_eq!(run.retried.len(), 1, "{:?}", run.retried);
    }
    // An upper bound below tf* is the optimum: dJ/dtf = 0.1 - 1/2.05^2 < 0 there.
    for guess in [1.5, 2.049] {
        let run = solve(&terminal_time_cost(guess, 1.0, 2.05));
        let best = run.optimum().unwrap_or_else(|| panic!("guess {guess}: {:?}", run.status));
        assert!((best.final_time - 2.05).abs() < 1e-9, "guess {guess}: tf = {}", best.final_time);
        assert!((best.cost - (0.05_f64.powi(2) + 1.0 / 2.05)).abs() < 1e-7, "guess {guess}: J = {}", best.cost);
        assert!(run.retried.is_empty());
    }
}
