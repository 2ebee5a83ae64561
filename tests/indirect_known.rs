//! The indirect method on problems with known answers (analytic / Riccati).

use pontryagin::bvp::BvpGuess;
use pontryagin::expr::Expr;
use pontryagin::indirect::{Indirect, IndirectRun, SolveSettings, OcpSolution};
use pontryagin::ocp::{final_time, OcpBuilder};

/// A free end (no boundary value).
const FREE: Option<f64> = None;

/// A fixed end value.
fn fixed(v: f64) -> Option<f64> {
    Some(v)
}

/// Adds the state `name` with its end values (`None`: free) to `b`.
fn state(b: &mut OcpBuilder, name: &str, ends: (Option<f64>, Option<f64>)) -> Expr {
    let x = b.state(name);
    if let Some(v) = ends.0 {
        b.initial(&x, v);
    }
    if let Some(v) = ends.1 {
        b.terminal(&x, v);
    }
    x
}

/// The double integrator x'' = u (x' = v, v' = u, u unbounded) on [0, 1] with the boundary
/// values `(x(t0), x(tf))`, `(v(t0), v(tf))`; no cost yet. Returns the builder and x, v, u.
fn double_integrator(
    name: &str,
    x_ends: (Option<f64>, Option<f64>),
    v_ends: (Option<f64>, Option<f64>),
) -> (OcpBuilder, Expr, Expr, Expr) {
    let mut b = OcpBuilder::new(name);
    let x = state(&mut b, "x", x_ends);
    let v = state(&mut b, "v", v_ends);
    let u = b.control("u");
    b.dynamics(&x, v.clone());
    b.dynamics(&v, u.clone());
    (b, x, v, u)
}

/// Builds `b` and solves it (default settings) from `guess(&indirect)`, asserting that the
/// BVP converged: the run and its solution in the user's variables.
fn solve(b: OcpBuilder, guess: impl FnOnce(&Indirect) -> BvpGuess) -> (IndirectRun, OcpSolution) {
    let p = b.build().unwrap();
    let ind = Indirect::from_ocp(&p, &SolveSettings::default()).unwrap();
    let run = ind.solve(&guess(&ind), None).unwrap();
    assert!(run.bvp.status.is_converged(), "{}: {:?} {:?}", p.name, run.bvp.status, run.diagnostic);
    let sol = ind.solution(&run.bvp);
    (run, sol)
}

/// The zero guess on 11 nodes.
fn zero_guess(ind: &Indirect) -> BvpGuess {
    ind.zero_guess(11)
}

/// For the rest-to-rest double integrator with a free final time, whose zero guess is
/// structurally singular (with x = v = lambda = 0 every partial derivative of F with
/// respect to T vanishes): x = tau, v = 1 on 11 nodes.
fn moving_guess(ind: &Indirect) -> BvpGuess {
    BvpGuess::from_fn(&ind.bvp.solve_view(), 0.0, 1.0, 11, &ind.param_guess(), |t, _, y| {
        y.fill(0.0);
        y[0] = t;
        y[1] = 1.0;
    })
}

/// Minimum energy double integrator, rest to rest: x'' = u, x(0) = 0, x(1) = 1,
/// J = 1/2 int u^2. Closed form u = 6 - 12 t, lambda_v = 12 t - 6, lambda_x = -12, J = 6.
#[test]
fn double_integrator_rest_to_rest() {
    let (mut p, _, _, u) = double_integrator("double integrator", (fixed(0.0), fixed(1.0)), (fixed(0.0), fixed(0.0)));
    p.running_cost(0.5 * u.powi(2));
    let (_, s) = solve(p, zero_guess);
    assert!((s.cost - 6.0).abs() < 1e-8, "J = {}", s.cost);
    for k in 0..s.t.len() {
        let t = s.t[k];
        assert!((s.controls[k][0] - (6.0 - 12.0 * t)).abs() < 1e-7);
        assert!((s.costates[k][0] + 12.0).abs() < 1e-7);
        assert!((s.costates[k][1] - (12.0 * t - 6.0)).abs() < 1e-7);
        assert!((s.states[k][0] - (3.0 * t * t - 2.0 * t * t * t)).abs() < 1e-7);
    }
}

/// Scalar LQ: x' = a x + b u, J = 1/2 int (q x^2 + r u^2) + 1/2 s x(T)^2, x(0) = x0, x(T) free.
/// The costate is lambda = P x with the Riccati ODE -P' = 2 a P + q - b^2 P^2 / r, P(T) = s,
/// and u = -(b / r) P x; P and x are integrated here by RK4 with 20000 steps.
#[test]
fn scalar_lq_matches_riccati() {
    let (a, b, q, r, s, tf, x0) = (0.5, 1.0, 1.0, 0.5, 2.0, 2.0, 1.0);
    let mut p = OcpBuilder::new("lq");
    let x = state(&mut p, "x", (fixed(x0), FREE));
    let u = p.control("u");
    p.dynamics(&x, a * &x + b * &u);
    p.running_cost(0.5 * (q * x.powi(2) + r * u.powi(2)));
    p.terminal_cost(0.5 * s * x.powi(2));
    p.horizon(0.0, tf);
    let (_, sol) = solve(p, zero_guess);
    // Reference: RK4 backward for P, then forward for x with the feedback.
    let steps = 20000;
    let h = tf / steps as f64;
    let dp = |pp: f64| -(2.0 * a * pp + q - b * b * pp * pp / r);
    let mut pv = vec![0.0; steps + 1];
    pv[steps] = s;
    for k in (0..steps).rev() {
        let y = pv[k + 1];
        let (k1, k2) = (dp(y), dp(y - 0.5 * h * dp(y)));
        let k3 = dp(y - 0.5 * h * k2);
        let k4 = dp(y - h * k3);
        pv[k] = y - h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    // P at half steps by the same RK4 stages is not needed: x uses P interpolated linearly
    // on a fine grid would lose accuracy, so integrate (P, x) jointly forward instead from P(0).
    let f = |pp: f64, xx: f64| (dp(pp), (a - b * b * pp / r) * xx);
    let mut traj = vec![(0.0, pv[0], x0)];
    let (mut pp, mut xx) = (pv[0], x0);
    for k in 0..steps {
        let (a1, b1) = f(pp, xx);
        let (a2, b2) = f(pp + 0.5 * h * a1, xx + 0.5 * h * b1);
        let (a3, b3) = f(pp + 0.5 * h * a2, xx + 0.5 * h * b2);
        let (a4, b4) = f(pp + h * a3, xx + h * b3);
        pp += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        xx += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        traj.push(((k + 1) as f64 * h, pp, xx));
    }
    for k in 0..sol.t.len() {
        let t = sol.t[k];
        let i = ((t / h).round() as usize).min(steps);
        let (ti, pi, xi) = traj[i];
        assert!((ti - t).abs() < h, "grid");
        // Linear correction for the offset t - ti (|t - ti| <= h/2).
        let (xd, lam, uu) = (sol.states[k][0], sol.costates[k][0], sol.controls[k][0]);
        let xr = xi + (t - ti) * (a - b * b * pi / r) * xi;
        let pr = pi + (t - ti) * dp(pi);
        assert!((xd - xr).abs() < 1e-6, "x({t}) = {xd} vs {xr}");
        assert!(
            (lam - pr * xr).abs() < 1e-6,
            "lambda({t}) = {lam} vs {}",
            pr * xr
        );
        assert!((uu + b / r * pr * xr).abs() < 1e-6, "u({t})");
    }
    // Optimal cost of LQ: J = 1/2 P(0) x0^2.
    assert!(
        (sol.cost - 0.5 * pv[0] * x0 * x0).abs() < 1e-7,
        "J = {} vs {}",
        sol.cost,
        0.5 * pv[0]
    );
}

/// Free final time: x'' = u, rest to rest over distance 1, J = int (1 + u^2 / 2) dt.
/// For fixed tf the energy is 6 / tf^3, so J(tf) = tf + 6/tf^3 is minimal at tf = 18^(1/4)
/// with J = 4 tf / 3; H = 0 along the optimum (autonomous, free tf).
#[test]
fn free_final_time_double_integrator() {
    // Also with bounds on tf (eq 29 applied to T = tf - t0 after the time scaling).
    for bound in [(None, None), (Some(1.0), Some(4.0)), (Some(0.5), None)] {
        let (mut p, _, _, u) = double_integrator("min time + energy", (fixed(0.0), fixed(1.0)), (fixed(0.0), fixed(0.0)));
        p.running_cost(1.0 + 0.5 * u.powi(2));
        p.free_final_time(0.0, 1.5, bound.0, bound.1);
        let (_, s) = solve(p, moving_guess);
        let tf = 18f64.powf(0.25);
        assert!(
            (s.final_time - tf).abs() < 1e-7,
            "{bound:?}: tf = {} vs {tf}",
            s.final_time
        );
        assert!((s.cost - 4.0 * tf / 3.0).abs() < 1e-7, "J = {}", s.cost);
        for (k, hk) in s.hamiltonian.iter().enumerate() {
            assert!(hk.abs() < 1e-6, "H({}) = {hk}", s.t[k]);
            let t = s.t[k];
            assert!((s.controls[k][0] - (6.0 / tf.powi(2) - 12.0 * t / tf.powi(3))).abs() < 1e-6);
        }
    }
}

/// General terminal equation psi = x(1) + v(1) - 1 = 0 (both ends free otherwise), x'' = u,
/// x(0) = v(0) = 0, J = 1/2 int u^2: the min-norm control u = k (2 - t), k = 3/7,
/// J = 3/14; lambda(1) = psi_x^T nu gives lambda_v = nu (2 - t), nu = -3/7.
#[test]
fn general_terminal_equation_with_multiplier() {
    let (mut p, x, v, u) = double_integrator("psi terminal", (fixed(0.0), FREE), (fixed(0.0), FREE));
    p.running_cost(0.5 * u.powi(2));
    let psi = p.at_end(&x) + p.at_end(&v) - 1.0;
    p.boundary_equation("sum", psi);
    let (run, s) = solve(p, zero_guess);
    assert!((s.cost - 3.0 / 14.0).abs() < 1e-9, "J = {}", s.cost);
    assert!(
        (run.bvp.p[0] + 3.0 / 7.0).abs() < 1e-9,
        "nu = {}",
        run.bvp.p[0]
    );
    for k in 0..s.t.len() {
        let t = s.t[k];
        assert!((s.controls[k][0] - 3.0 / 7.0 * (2.0 - t)).abs() < 1e-8);
        assert!((s.costates[k][1] + 3.0 / 7.0 * (2.0 - t)).abs() < 1e-8);
    }
}

/// General initial equation x(0) + v(0) = 0 (both initial values free otherwise),
/// x(1) = 1, v(1) = 0: transversality lambda(0) = -psi_x0^T nu gives lambda_x(0) =
/// lambda_v(0), hence u = 3 (1 - t), x(0) = 1.5, v(0) = -1.5, J = 1.5.
#[test]
fn general_initial_equation_with_multiplier() {
    let (mut p, x, v, u) = double_integrator("psi initial", (FREE, fixed(1.0)), (FREE, fixed(0.0)));
    p.running_cost(0.5 * u.powi(2));
    let psi = p.at_start(&x) + p.at_start(&v);
    p.boundary_equation("start", psi);
    let (_, s) = solve(p, zero_guess);
    assert!((s.cost - 1.5).abs() < 1e-9, "J = {}", s.cost);
    assert!((s.states[0][0] - 1.5).abs() < 1e-9 && (s.states[0][1] + 1.5).abs() < 1e-9);
    for k in 0..s.t.len() {
        assert!((s.controls[k][0] - 3.0 * (1.0 - s.t[k])).abs() < 1e-8);
    }
}

/// The same optimum with the time cost in the terminal cost: J = tf + int u^2 / 2 dt
/// (phi depends on tf: m_T(1) = phi_T, eq 59). Now H(t) = -dphi/dtf = -1 along the optimum.
#[test]
fn free_final_time_with_terminal_time_cost() {
    let (mut p, _, _, u) = double_integrator("tf in phi", (fixed(0.0), fixed(1.0)), (fixed(0.0), fixed(0.0)));
    p.running_cost(0.5 * u.powi(2));
    p.terminal_cost(final_time());
    p.free_final_time(0.0, 1.5, None, None);
    let (_, s) = solve(p, moving_guess);
    let tf = 18f64.powf(0.25);
    assert!((s.final_time - tf).abs() < 1e-7, "tf = {}", s.final_time);
    assert!((s.cost - 4.0 * tf / 3.0).abs() < 1e-7, "J = {}", s.cost);
    assert!(s.hamiltonian.iter().all(|h| (h + 1.0).abs() < 1e-6));
}

/// Brachistochrone (free final time, H nonlinear in the control: Newton inside the control
/// law): x' = v sin(theta), y' = -v cos(theta), v' = g cos(theta), from rest at the origin to
/// the cycloid point of parameter phi = pi/2 with R = 1: x_f = pi/2 - 1, y_f = -1, v(tf)
/// free; the minimal time is tf = phi sqrt(R / g).
#[test]
fn brachistochrone_minimal_time() {
    let g = 9.81;
    let mut p = OcpBuilder::new("brachistochrone");
    let x = state(&mut p, "x", (fixed(0.0), fixed(std::f64::consts::FRAC_PI_2 - 1.0)));
    let y = state(&mut p, "y", (fixed(0.0), fixed(-1.0)));
    let v = state(&mut p, "v", (fixed(0.0), FREE));
    let th = p.control("theta");
    p.dynamics(&x, &v * pontryagin::expr::sin(&th));
    p.dynamics(&y, -(&v * pontryagin::expr::cos(&th)));
    p.dynamics(&v, g * pontryagin::expr::cos(&th));
    p.running_cost(Expr::one());
    p.free_final_time(0.0, 0.6, None, None);
    // A guess with motion and with costates making H locally convex in theta.
    let (_, s) = solve(p, |ind| {
        BvpGuess::from_fn(&ind.bvp.solve_view(), 0.0, 1.0, 21, &ind.param_guess(), |t, _, yv| {
            yv.fill(0.0);
            yv[0] = 0.57 * t;
            yv[1] = -t;
            yv[2] = 3.0 * t + 0.1;
            yv[3] = -0.1;
            yv[4] = 0.3;
            yv[5] = -0.05;
        })
    });
    let tf = std::f64::consts::FRAC_PI_2 * (1.0 / g).sqrt();
    assert!(
        (s.final_time - tf).abs() < 1e-7,
        "tf = {} vs {tf}",
        s.final_time
    );
    assert!((s.cost - tf).abs() < 1e-7, "J = {}", s.cost);
    // On the cycloid the speed at the end is sqrt(2 g |y_f|).
    let k = s.t.len() - 1;
    assert!((s.states[k][2] - (2.0 * g).sqrt()).abs() < 1e-6);
}
