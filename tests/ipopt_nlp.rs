//! The NLP layer through IPOPT: reference problems, multiplier sign conventions, and one
//! test per failure status.
#![cfg(feature = "ipopt")]

use approx::assert_relative_eq;
use pontryagin::test_models::Hs071;
use pontryagin::direct::{
    check_derivatives, solve_nlp, solve_nlp_observed, HessianMode, IterationInfo, Nlp,
    NlpObserver, NlpSettings, NlpStatus, ObserverAction, WarmStart,
};

/// KKT stationarity residual max_j |grad f + J^T lambda - z_L + z_U|_j.
fn kkt_residual(nlp: &dyn Nlp, sol: &pontryagin::direct::NlpSolution) -> f64 {
    let n = nlp.n_vars();
    let mut r = vec![0.0; n];
    nlp.gradient(&sol.x, &mut r);
    let s = nlp.jacobian_structure();
    let mut v = vec![0.0; s.len()];
    nlp.jacobian_values(&sol.x, &mut v);
    for (&(i, j), &vij) in s.iter().zip(&v) {
        r[j] += sol.lambda[i] * vij;
    }
    (0..n).map(|j| (r[j] - sol.z_l[j] + sol.z_u[j]).abs()).fold(0.0, f64::max)
}

#[test]
fn hs071_derivatives_match_finite_differences() {
    let x = [1.3, 4.1, 3.7, 1.9];
    let c = check_derivatives(&Hs071, &x, 0.7, &[-0.4, 0.3], 1e-6);
    assert!(c.gradient < 1e-7 && c.jacobian < 1e-7, "{c:?}");
    assert!(c.hessian.unwrap() < 1e-6, "{c:?}");
}

#[test]
fn hs071_exact_hessian() {
    let sol = solve_nlp(&Hs071, &NlpSettings::default()).unwrap();
    assert_eq!(sol.status, NlpStatus::Solved);
    assert_relative_eq!(sol.objective, Hs071::F_OPT, max_relative = 1e-8);
    for (x, xr) in sol.x.iter().zip(Hs071::X_OPT) {
        assert_relative_eq!(*x, xr, epsilon = 1e-7);
    }
    // g1 = prod x >= 25 is active at its lower bound, so lambda_1 <= 0; the equality
    // multiplier and the active lower bound x1 >= 1 (z_L,1 > 0) complete the KKT system.
    assert!(sol.lambda[0] < 0.0);
    assert!(sol.z_l[0] > 0.0);
    assert!(kkt_residual(&Hs071, &sol) < 1e-7);
    // IPOPT relaxes bounds by bound_relax_factor = 1e-8 (relative), so x1 may be 1 - 1e-8.
    assert!(sol.max_violation < 1e-7, "{}", sol.max_violation);
    assert!(sol.stats.iterations > 3 && sol.stats.iterations < 20, "{:?}", sol.stats);
    assert!(sol.stats.n_eval_h > 0 && sol.stats.wall_time_s > 0.0);
}

#[test]
fn hs071_limited_memory() {
    let settings = NlpSettings { hessian: HessianMode::LimitedMemory, ..NlpSettings::default() };
    let sol = solve_nlp(&Hs071, &settings).unwrap();
    assert_eq!(sol.status, NlpStatus::Solved);
    assert_relative_eq!(sol.objective, Hs071::F_OPT, max_relative = 1e-7);
    assert_eq!(sol.stats.n_eval_h, 0);
}

#[test]
fn hs071_warm_start_needs_fewer_iterations() {
    let cold = solve_nlp(&Hs071, &NlpSettings::default()).unwrap();
    let settings = NlpSettings { warm_start: Some(WarmStart::from_solution(&cold)), ..NlpSettings::default() };
    struct AtSolution(Vec<f64>);
    impl Nlp for AtSolution {
        fn n_vars(&self) -> usize { 4 }
        fn n_cons(&self) -> usize { 2 }
        fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) { Hs071.var_bounds(lo, hi) }
        fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) { Hs071.con_bounds(lo, hi) }
        fn initial_point(&self, x0: &mut [f64]) { x0.copy_from_slice(&self.0) }
        fn objective(&self, x: &[f64]) -> f64 { Hs071.objective(x) }
        fn gradient(&self, x: &[f64], g: &mut [f64]) { Hs071.gradient(x, g) }
        fn constraints(&self, x: &[f64], g: &mut [f64]) { Hs071.constraints(x, g) }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> { Hs071.jacobian_structure() }
        fn jacobian_values(&self, x: &[f64], v: &mut [f64]) { Hs071.jacobian_values(x, v) }
        fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> { Hs071.hessian_structure() }
        fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) { Hs071.hessian_values(x, s, l, v) }
    }
    let warm = solve_nlp(&AtSolution(cold.x.clone()), &settings).unwrap();
    assert_eq!(warm.status, NlpStatus::Solved);
    assert_relative_eq!(warm.objective, Hs071::F_OPT, max_relative = 1e-8);
    assert!(
        2 * warm.stats.iterations < cold.stats.iterations,
        "warm {} vs cold {}",
        warm.stats.iterations,
        cold.stats.iterations
    );
}

/// min 1/2 sum q_i x_i^2 + c^T x  s.t.  A x = b, with q = (1, 2, 4), c = (1, 0, -1),
/// A = [[1, 1, 1], [1, 0, -1]], b = (b1, b2).
struct EqQp {
    b: [f64; 2],
}

const Q: [f64; 3] = [1.0, 2.0, 4.0];
const C: [f64; 3] = [1.0, 0.0, -1.0];
const A: [[f64; 3]; 2] = [[1.0, 1.0, 1.0], [1.0, 0.0, -1.0]];

impl Nlp for EqQp {
    fn n_vars(&self) -> usize { 3 }
    fn n_cons(&self) -> usize { 2 }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(f64::NEG_INFINITY);
        hi.fill(f64::INFINITY);
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&self.b);
        hi.copy_from_slice(&self.b);
    }
    fn initial_point(&self, x0: &mut [f64]) { x0.fill(0.0) }
    fn objective(&self, x: &[f64]) -> f64 {
        (0..3).map(|i| 0.5 * Q[i] * x[i] * x[i] + C[i] * x[i]).sum()
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        for i in 0..3 {
            g[i] = Q[i] * x[i] + C[i];
        }
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        for (gi, a) in g.iter_mut().zip(A) {
            *gi = (0..3).map(|j| a[j] * x[j]).sum();
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1), (0, 2), (1, 0), (1, 2)]
    }
    fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[1.0, 1.0, 1.0, 1.0, -1.0]);
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(vec![(0, 0), (1, 1), (2, 2)])
    }
    fn hessian_values(&self, _x: &[f64], s: f64, _l: &[f64], v: &mut [f64]) {
        for i in 0..3 {
            v[i] = s * Q[i];
        }
    }
}

/// KKT of the QP: x = -Q^-1 (c + A^T lambda), A x = b. For b = (1, 0), eliminating x gives
/// 7 l1 + 3 l2 = -7 and 3 l1 + 5 l2 = -5, so lambda = (-10/13, -7/13) and
/// x = (4/13, 5/13, 4/13).
#[test]
fn equality_qp_closed_form_and_multiplier_sign() {
    let sol = solve_nlp(&EqQp { b: [1.0, 0.0] }, &NlpSettings::default()).unwrap();
    assert_eq!(sol.status, NlpStatus::Solved);
    for (x, xr) in sol.x.iter().zip([4.0 / 13.0, 5.0 / 13.0, 4.0 / 13.0]) {
        assert_relative_eq!(*x, xr, epsilon = 1e-9);
    }
    assert_relative_eq!(sol.lambda[0], -10.0 / 13.0, epsilon = 1e-8);
    assert_relative_eq!(sol.lambda[1], -7.0 / 13.0, epsilon = 1e-8);
    // Convention: lambda_i = -d f* / d b_i (IPOPT's L = f + lambda^T g).
    let d = 1e-4;
    for i in 0..2 {
        let (mut bp, mut bm) = ([1.0, 0.0], [1.0, 0.0]);
        bp[i] += d;
        bm[i] -= d;
        let fp = solve_nlp(&EqQp { b: bp }, &NlpSettings::default()).unwrap().objective;
        let fm = solve_nlp(&EqQp { b: bm }, &NlpSettings::default()).unwrap().objective;
        assert_relative_eq!(sol.lambda[i], -(fp - fm) / (2.0 * d), epsilon = 1e-6);
    }
}

/// One variable, min (x - a)^2, with either a variable bound or the same bound written as
/// a constraint g(x) = s x (s = +1 or -1).
struct Scalar {
    a: f64,
    x_bounds: (f64, f64),
    g: Option<(f64, f64, f64)>, // (s, g_L, g_U)
}

impl Nlp for Scalar {
    fn n_vars(&self) -> usize { 1 }
    fn n_cons(&self) -> usize { usize::from(self.g.is_some()) }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo[0] = self.x_bounds.0;
        hi[0] = self.x_bounds.1;
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        if let Some((_, l, h)) = self.g {
            lo[0] = l;
            hi[0] = h;
        }
    }
    fn initial_point(&self, x0: &mut [f64]) { x0[0] = 0.0 }
    fn objective(&self, x: &[f64]) -> f64 { (x[0] - self.a).powi(2) }
    fn gradient(&self, x: &[f64], g: &mut [f64]) { g[0] = 2.0 * (x[0] - self.a) }
    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        if let Some((s, _, _)) = self.g {
            g[0] = s * x[0];
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        if self.g.is_some() { vec![(0, 0)] } else { vec![] }
    }
    fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) {
        if let Some((s, _, _)) = self.g {
            v[0] = s;
        }
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> { Some(vec![(0, 0)]) }
    fn hessian_values(&self, _x: &[f64], s: f64, _l: &[f64], v: &mut [f64]) { v[0] = 2.0 * s }
}

#[test]
fn bound_and_inequality_multiplier_signs() {
    let inf = f64::INFINITY;
    let settings = NlpSettings::default();
    // min (x-2)^2, x <= 1: grad f + z_U = 0 -> z_U = 2.
    let s = solve_nlp(&Scalar { a: 2.0, x_bounds: (-inf, 1.0), g: None }, &settings).unwrap();
    assert_relative_eq!(s.x[0], 1.0, epsilon = 1e-7);
    assert_relative_eq!(s.z_u[0], 2.0, epsilon = 1e-6);
    assert!(s.z_l[0].abs() < 1e-6);
    // min (x+2)^2, x >= -1: grad f - z_L = 0 -> z_L = 2.
    let s = solve_nlp(&Scalar { a: -2.0, x_bounds: (-1.0, inf), g: None }, &settings).unwrap();
    assert_relative_eq!(s.z_l[0], 2.0, epsilon = 1e-6);
    // g = x <= 1 active at the upper bound: lambda = +2 >= 0.
    let s = solve_nlp(&Scalar { a: 2.0, x_bounds: (-inf, inf), g: Some((1.0, -inf, 1.0)) }, &settings)
        .unwrap();
    assert_relative_eq!(s.lambda[0], 2.0, epsilon = 1e-6);
    // g = -x >= -1 active at the lower bound: grad f + lambda * (-1) = 0 -> lambda = -2 <= 0.
    let s = solve_nlp(&Scalar { a: 2.0, x_bounds: (-inf, inf), g: Some((-1.0, -1.0, inf)) }, &settings)
        .unwrap();
    assert_relative_eq!(s.x[0], 1.0, epsilon = 1e-7);
    assert_relative_eq!(s.lambda[0], -2.0, epsilon = 1e-6);
}

/// x1^2 + x2^2 <= 1 and x1 + x2 >= 3: the disc and the half-plane do not meet.
struct Infeasible;

impl Nlp for Infeasible {
    fn n_vars(&self) -> usize { 2 }
    fn n_cons(&self) -> usize { 2 }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(f64::NEG_INFINITY);
        hi.fill(f64::INFINITY);
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&[f64::NEG_INFINITY, 3.0]);
        hi.copy_from_slice(&[1.0, f64::INFINITY]);
    }
    fn initial_point(&self, x0: &mut [f64]) { x0.copy_from_slice(&[0.5, 0.2]) }
    fn objective(&self, x: &[f64]) -> f64 { x[0] + 2.0 * x[1] }
    fn gradient(&self, _x: &[f64], g: &mut [f64]) { g.copy_from_slice(&[1.0, 2.0]) }
    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[0] + x[1] * x[1];
        g[1] = x[0] + x[1];
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![(0, 0), (0, 1), (1, 0), (1, 1)] }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[2.0 * x[0], 2.0 * x[1], 1.0, 1.0]);
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> { Some(vec![(0, 0), (1, 1)]) }
    fn hessian_values(&self, _x: &[f64], _s: f64, l: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&[2.0 * l[0], 2.0 * l[0]]);
    }
}

#[test]
fn infeasible_problem_is_reported() {
    let sol = solve_nlp(&Infeasible, &NlpSettings::default()).unwrap();
    assert_eq!(sol.status, NlpStatus::Infeasible, "{}", sol.status);
    assert!(!sol.status.is_success());
    // The closest the half-plane gets to the unit disc: distance 3/sqrt 2 - 1 from the
    // centre direction; some constraint stays violated by a clear margin.
    assert!(sol.max_violation > 0.1, "{}", sol.max_violation);
}

#[test]
fn max_iterations_is_reported() {
    let settings = NlpSettings { max_iter: 3, ..NlpSettings::default() };
    let sol = solve_nlp(&Hs071, &settings).unwrap();
    assert_eq!(sol.status, NlpStatus::MaxIterations);
    assert_eq!(sol.stats.iterations, 3);
    assert_eq!(sol.x.len(), 4); // the last iterate is kept
}

/// min x - ln x (minimum at x = 1) with x unbounded, started at x0: from x0 = 3 the
/// Newton step lands at x = -3 where ln is NaN, so IPOPT must backtrack. With
/// `panic_outside` the model panics instead of returning NaN for x <= 0.
struct LogBarrier {
    x0: f64,
    panic_outside: bool,
}

impl LogBarrier {
    fn check(&self, x: f64) {
        if self.panic_outside && x <= 0.0 {
            panic!("model evaluated outside its domain at x = {x} (expected in this test)");
        }
    }
}

impl Nlp for LogBarrier {
    fn n_vars(&self) -> usize { 1 }
    fn n_cons(&self) -> usize { 0 }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo[0] = f64::NEG_INFINITY;
        hi[0] = f64::INFINITY;
    }
    fn con_bounds(&self, _lo: &mut [f64], _hi: &mut [f64]) {}
    fn initial_point(&self, x0: &mut [f64]) { x0[0] = self.x0 }
    fn objective(&self, x: &[f64]) -> f64 {
        self.check(x[0]);
        x[0] - x[0].ln()
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        self.check(x[0]);
        g[0] = 1.0 - 1.0 / x[0] + if x[0] > 0.0 { 0.0 } else { f64::NAN };
    }
    fn constraints(&self, _x: &[f64], _g: &mut [f64]) {}
    fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![] }
    fn jacobian_values(&self, _x: &[f64], _v: &mut [f64]) {}
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> { Some(vec![(0, 0)]) }
    fn hessian_values(&self, x: &[f64], s: f64, _l: &[f64], v: &mut [f64]) {
        self.check(x[0]);
        v[0] = s / (x[0] * x[0]) + if x[0] > 0.0 { 0.0 } else { f64::NAN };
    }
}

#[test]
fn nan_at_trial_point_makes_ipopt_backtrack() {
    let sol = solve_nlp(&LogBarrier { x0: 3.0, panic_outside: false }, &NlpSettings::default()).unwrap();
    assert_eq!(sol.status, NlpStatus::Solved);
    assert_relative_eq!(sol.x[0], 1.0, epsilon = 1e-7);
    assert!(sol.stats.n_eval_failures >= 1, "{:?}", sol.stats);
}

#[test]
fn panic_in_model_is_caught_and_treated_as_failed_evaluation() {
    let sol = solve_nlp(&LogBarrier { x0: 3.0, panic_outside: true }, &NlpSettings::default()).unwrap();
    assert_eq!(sol.status, NlpStatus::Solved);
    assert_relative_eq!(sol.x[0], 1.0, epsilon = 1e-7);
    assert!(sol.stats.n_eval_failures >= 1, "{:?}", sol.stats);
}

#[test]
fn nan_at_start_point_is_a_status_not_a_panic() {
    let sol = solve_nlp(&LogBarrier { x0: -1.0, panic_outside: false }, &NlpSettings::default()).unwrap();
    assert!(!sol.status.is_success());
    assert_eq!(sol.status, NlpStatus::InvalidNumberDetected, "{}", sol.status);
    assert!(sol.stats.n_eval_failures >= 1);
}

#[test]
fn observer_sees_iterations_and_can_stop() {
    struct StopAt(usize, Vec<usize>);
    impl NlpObserver for StopAt {
        fn iteration(&mut self, info: &IterationInfo) -> ObserverAction {
            self.1.push(info.iteration);
            if info.iteration >= self.0 { ObserverAction::Stop } else { ObserverAction::Continue }
        }
    }
    let mut obs = StopAt(2, Vec::new());
    let sol = solve_nlp_observed(&Hs071, &NlpSettings::default(), Some(&mut obs)).unwrap();
    assert_eq!(sol.status, NlpStatus::UserRequestedStop);
    assert_eq!(obs.1, vec![0, 1, 2]);
}

#[test]
fn status_codes_roundtrip_header_values() {
    // Values of enum ApplicationReturnStatus in IPOPT 3.11's IpReturnCodes_inc.h.
    let header = [0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199];
    for (s, c) in NlpStatus::ALL.iter().zip(header) {
        assert_eq!(s.code(), c);
        assert_eq!(NlpStatus::from_code(c), *s);
    }
    assert_eq!(NlpStatus::from_code(42), NlpStatus::Unknown(42));
    assert_eq!(NlpStatus::MaxIterations.to_string(), "maximum iterations exceeded (IPOPT status -1)");
}
