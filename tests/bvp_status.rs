//! One test per run status, one per setup error, the observer, warm starts.

use pontryagin::bvp::models::{max_node_error, Bratu, ShockLayer, TwoRegion};
use pontryagin::bvp::{
    solve, BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStatus, EvalSource, MeshInfo,
    NewtonInfo,
};

/// `y'' = 0` with configurable boundary conditions and a NaN switch.
struct Line {
    kind: LineKind,
}
enum LineKind {
    /// y'(0) = 0, y'(1) = 0: the constant is undetermined (singular).
    NeumannBoth,
    /// y(0)^2 + 1e-4 = 0 has no real root; y(1) = 1.
    NoBcRoot,
    /// rhs component 1 is NaN for t >= 0.5.
    NanRhs,
    /// bc component 1 is NaN.
    NanBc,
    /// dF/dy is NaN (analytic Jacobian) for t > 0.3.
    NanJac,
}

impl BvpProblem for Line {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if matches!(self.kind, LineKind::NanRhs) && t >= 0.5 { f64::NAN } else { 0.0 };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        match self.kind {
            LineKind::NeumannBoth => {
                res[0] = ya[1];
                res[1] = yb[1];
            }
            LineKind::NoBcRoot => {
                res[0] = ya[0] * ya[0] + 1e-4;
                res[1] = yb[0] - 1.0;
            }
            _ => {
                res[0] = ya[0];
                res[1] = if matches!(self.kind, LineKind::NanBc) { f64::NAN } else { yb[0] - 1.0 };
            }
        }
    }
    fn rhs_jac(&self, t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        dfdy.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        if matches!(self.kind, LineKind::NanJac) && t > 0.3 {
            dfdy[2] = f64::NAN;
        }
        true
    }
}

fn line_guess(p: &dyn BvpProblem) -> BvpGuess {
    BvpGuess::from_fn(p, 0.0, 1.0, 11, &[], |t, _, y| {
        y[0] = 0.5 + 0.2 * t;
        y[1] = 0.2;
    })
}

/// A failed run still returns a complete last iterate.
fn assert_last_iterate(sol: &BvpSolution) {
    assert_eq!(sol.y.len(), sol.n_nodes() * sol.n);
    assert!(sol.y.iter().all(|v| v.is_finite()));
    assert_eq!(sol.mesh.len(), sol.n_nodes());
}

#[test]
fn status_converged() {
    let m = Bratu { lambda: 1.0, upper: false, analytic: true };
    let s = BvpSettings::default();
    let sol = solve(&m, &BvpGuess::constant(&m, 0.0, 1.0, 5, &[0.0, 0.0], &[]), &s, None).unwrap();
    assert_eq!(sol.status, BvpStatus::Converged);
    assert!(sol.max_residual <= s.tol);
    assert_eq!(sol.rms_residual.len(), sol.n_nodes() - 1);
}

#[test]
fn status_max_nodes() {
    let m = ShockLayer { eps: 1e-4, analytic: true };
    let g = BvpGuess::from_fn(&m, -1.0, 1.0, 21, &[], |t, _, y| {
        y[0] = t;
        y[1] = 1.0;
    });
    let sol = solve(&m, &g, &BvpSettings::default().with_max_nodes(40), None).unwrap();
    assert_eq!(sol.status, BvpStatus::MaxNodes);
    assert!(sol.n_nodes() <= 40);
    assert!(sol.max_residual > 1e-3);
    assert_last_iterate(&sol);
}

#[test]
fn status_singular_jacobian() {
    let m = Line { kind: LineKind::NeumannBoth };
    let sol = solve(&m, &line_guess(&m), &BvpSettings::default(), None).unwrap();
    assert_eq!(sol.status, BvpStatus::SingularJacobian);
    assert_last_iterate(&sol);
}

#[test]
fn status_not_converged() {
    // Bratu has no solution for lambda > 3.51.
    let m = Bratu { lambda: 10.0, upper: false, analytic: true };
    let sol = solve(&m, &BvpGuess::constant(&m, 0.0, 1.0, 10, &[0.0, 0.0], &[]), &BvpSettings::default(), None).unwrap();
    assert_eq!(sol.status, BvpStatus::NotConverged);
    assert_last_iterate(&sol);
}

#[test]
fn status_bc_not_met() {
    let m = Line { kind: LineKind::NoBcRoot };
    let sol = solve(&m, &line_guess(&m), &BvpSettings::default().with_bc_tol(1e-6), None).unwrap();
    assert_eq!(sol.status, BvpStatus::BcNotMet);
    assert!(sol.bc_residual >= 1e-4);
    assert_last_iterate(&sol);
}

#[test]
fn status_non_finite_rhs_bc_and_jacobian() {
    let s = BvpSettings::default();
    let m = Line { kind: LineKind::NanRhs };
    let sol = solve(&m, &line_guess(&m), &s, None).unwrap();
    // Nodes are evaluated in order: the first bad one is t = 0.5, component 1.
    assert_eq!(sol.status, BvpStatus::NonFinite { t: 0.5, component: 1, source: EvalSource::Rhs });
    let m = Line { kind: LineKind::NanBc };
    let sol = solve(&m, &line_guess(&m), &s, None).unwrap();
    assert_eq!(sol.status, BvpStatus::NonFinite { t: 0.0, component: 1, source: EvalSource::Bc });
    let m = Line { kind: LineKind::NanJac };
    let sol = solve(&m, &line_guess(&m), &s, None).unwrap();
    match sol.status {
        BvpStatus::NonFinite { t, component: 1, source: EvalSource::RhsJacobian } => assert!((t - 0.4).abs() < 1e-12, "t = {t}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn setup_errors_each_variant() {
    let m = Bratu { lambda: 1.0, upper: false, analytic: true };
    let ok = BvpGuess::constant(&m, 0.0, 1.0, 5, &[0.0, 0.0], &[]);
    let s = BvpSettings::default();
    let err = |g: &BvpGuess, s: &BvpSettings| solve(&m, g, s, None).unwrap_err();

    assert!(matches!(err(&ok, &BvpSettings { tol: -1.0, ..s.clone() }), BvpSetupError::InvalidSetting { name: "tol", .. }));
    assert!(matches!(err(&ok, &BvpSettings { bc_tol: f64::NAN, ..s.clone() }), BvpSetupError::InvalidSetting { name: "bc_tol", .. }));
    assert!(matches!(err(&ok, &BvpSettings { max_nodes: 2, ..s.clone() }), BvpSetupError::InvalidSetting { name: "max_nodes", .. }));
    assert!(matches!(
        err(&ok, &BvpSettings { armijo_sigma: 0.7, ..s.clone() }),
        BvpSetupError::InvalidSetting { name: "armijo_sigma", .. }
    ));
    assert_eq!(
        err(&ok, &BvpSettings { max_nodes: 4, ..s.clone() }),
        BvpSetupError::TooManyNodes { nodes: 5, max_nodes: 4 }
    );

    let mut g = ok.clone();
    g.y.pop();
    assert_eq!(err(&g, &s), BvpSetupError::WrongSize { what: "guess.y (mesh.len() * n)", expected: 10, got: 9 });
    let g = ok.clone().with_params(&[1.0]);
    assert_eq!(err(&g, &s), BvpSetupError::WrongSize { what: "guess.p (n_params)", expected: 0, got: 1 });
    let mut g = ok.clone();
    g.mesh[2] = g.mesh[1];
    assert_eq!(err(&g, &s), BvpSetupError::MeshNotIncreasing { index: 2, t_prev: 0.25, t: 0.25 });
    let mut g = ok.clone();
    g.mesh[3] = f64::INFINITY;
    assert!(matches!(err(&g, &s), BvpSetupError::NonFiniteMesh { index: 3, .. }));
    let g = BvpGuess::new(vec![0.0], vec![0.0, 0.0], vec![]);
    assert_eq!(err(&g, &s), BvpSetupError::RegionTooShort { region: 0, nodes: 1 });
    let mut g = ok.clone();
    g.y[7] = f64::NAN;
    assert!(matches!(err(&g, &s), BvpSetupError::NonFiniteGuess { node: 3, component: 1, t, .. } if t == 0.75));

    // Problem-side errors.
    struct Empty;
    impl BvpProblem for Empty {
        fn n_states(&self) -> usize {
            0
        }
        fn rhs(&self, _: f64, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn bc(&self, _: &[f64], _: &[f64], _: &[f64], _: &mut [f64]) {}
    }
    assert_eq!(solve(&Empty, &BvpGuess::new(vec![0.0, 1.0], vec![], vec![]), &s, None).unwrap_err(), BvpSetupError::NoStates);

    let two = TwoRegion { analytic: true };
    // Interface 1.0 outside [0, 0.8].
    let g = BvpGuess::new(vec![0.0, 0.4, 0.8], vec![0.0; 6], vec![]);
    assert!(matches!(solve(&two, &g, &s, None).unwrap_err(), BvpSetupError::InterfaceOutside { index: 0, .. }));
    // Interface inside but not doubled in the mesh.
    let g = BvpGuess::new(vec![0.0, 1.0, 2.0], vec![0.0; 6], vec![]);
    assert_eq!(solve(&two, &g, &s, None).unwrap_err(), BvpSetupError::InterfaceNotInMesh { index: 0, t: 1.0 });
    let g = BvpGuess::new(vec![0.0, 0.5, 1.5, 2.0], vec![0.0; 8], vec![]);
    assert_eq!(solve(&two, &g, &s, None).unwrap_err(), BvpSetupError::InterfaceNotInMesh { index: 0, t: 1.0 });

    // Parameter guess with NaN.
    let sl = pontryagin::bvp::models::SturmLiouville { k: 1, analytic: true };
    let g = BvpGuess::constant(&sl, 0.0, 3.0, 5, &[0.0, 1.0], &[f64::NAN]);
    assert!(matches!(solve(&sl, &g, &s, None).unwrap_err(), BvpSetupError::NonFiniteParam { component: 0, .. }));
    // The error message names the place.
    let msg = BvpSetupError::NonFiniteGuess { node: 3, t: 0.75, component: 1, value: f64::NAN }.to_string();
    assert!(msg.contains("node 3") && msg.contains("0.75") && msg.contains("y[1]"), "{msg}");
}

#[derive(Default)]
struct Count {
    newton: usize,
    mesh: usize,
    finish: usize,
    last_nodes: usize,
}
impl BvpObserver for Count {
    fn on_newton_iteration(&mut self, _: &NewtonInfo) {
        self.newton += 1;
    }
    fn on_mesh_refinement(&mut self, info: &MeshInfo) {
        self.mesh += 1;
        self.last_nodes = info.nodes_after;
    }
    fn on_finish(&mut self, _: &BvpSolution) {
        self.finish += 1;
    }
}

#[test]
fn observer_sees_every_iteration_and_refinement() {
    let m = Bratu { lambda: 1.0, upper: true, analytic: true };
    let g = BvpGuess::from_fn(&m, 0.0, 1.0, 10, &[], |t, _, y| {
        y[0] = 12.0 * t * (1.0 - t);
        y[1] = 12.0 * (1.0 - 2.0 * t);
    });
    let mut obs = Count::default();
    let sol = solve(&m, &g, &BvpSettings::default().with_tol(1e-6), Some(&mut obs)).unwrap();
    assert!(sol.status.is_converged());
    assert_eq!(obs.newton, sol.stats.newton_iterations);
    assert_eq!(obs.mesh, sol.stats.mesh_refinements);
    assert!(obs.mesh > 0);
    assert_eq!(obs.last_nodes, sol.n_nodes());
    assert_eq!(obs.finish, 1);
}

#[test]
fn warm_start_from_solution() {
    let s = BvpSettings::default().with_tol(1e-6);
    let m1 = Bratu { lambda: 1.0, upper: false, analytic: true };
    let sol1 = solve(&m1, &BvpGuess::constant(&m1, 0.0, 1.0, 5, &[0.0, 0.0], &[]), &s, None).unwrap();
    // Same problem from its own solution: nothing to do.
    let again = solve(&m1, &BvpGuess::from_solution(&sol1), &s, None).unwrap();
    assert!(again.status.is_converged());
    assert_eq!(again.stats.newton_iterations, 0);
    assert_eq!(again.mesh, sol1.mesh);
    // Continuation step lambda 1 -> 2 on the previous mesh.
    let m2 = Bratu { lambda: 2.0, upper: false, analytic: true };
    let sol2 = solve(&m2, &BvpGuess::from_solution(&sol1), &s, None).unwrap();
    assert!(sol2.status.is_converged());
    assert!(max_node_error(&m2, &sol2) < 1e-6);
}

/// Bratu (upper branch) whose model is undefined (NaN) above `cap`, counting the NaNs.
struct Capped {
    inner: Bratu,
    cap: f64,
    nans: std::cell::Cell<usize>,
}
impl BvpProblem for Capped {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, r: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        if y[0] > self.cap {
            self.nans.set(self.nans.get() + 1);
            dy.fill(f64::NAN);
        } else {
            self.inner.rhs(t, r, y, p, dy);
        }
    }
    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) {
        self.inner.bc(ya, yb, p, res);
    }
    fn rhs_jac(&self, t: f64, r: usize, y: &[f64], p: &[f64], a: &mut [f64], b: &mut [f64]) -> bool {
        self.inner.rhs_jac(t, r, y, p, a, b)
    }
}

#[test]
fn non_finite_trial_point_only_shortens_the_step() {
    // The upper solution peaks at 4.04; from this guess a full Newton step overshoots the cap.
    let m = Capped { inner: Bratu { lambda: 1.0, upper: true, analytic: true }, cap: 4.2, nans: std::cell::Cell::new(0) };
    let g = BvpGuess::from_fn(&m, 0.0, 1.0, 10, &[], |t, _, y| {
        y[0] = 12.0 * t * (1.0 - t);
        y[1] = 12.0 * (1.0 - 2.0 * t);
    });
    let sol = solve(&m, &g, &BvpSettings::default().with_tol(1e-6), None).unwrap();
    assert!(m.nans.get() > 0, "the test must hit the undefined region");
    assert_eq!(sol.status, BvpStatus::Converged);
    assert!(max_node_error(&m.inner, &sol) < 1e-6);
}
