//! A right-hand side that jumps inside an interval (as an optimal control law's multipliers
//! jump at a change of active set at a degenerate point): residual control alone refines
//! the interval holding the jump without end; `BvpSettings::jump_width` accepts it once it
//! is narrow, and the solution is exact to rounding elsewhere.
//!
//! Problem: `y1' = y2`, `y2' = [t > s]` with `s = 1/sqrt(3)` (irrational, so never a node of
//! the refined meshes `k / (7 2^a 3^b)`), `y1(0) = 0`, `y1(1) = 1`. Closed form:
//! `y2 = v + max(0, t - s)`, `y1 = v t + max(0, t - s)^2 / 2`, `v = 1 - (1 - s)^2 / 2`.
//! (A jump at a level of `y` instead of a time can leave the discrete collocation system
//! without a solution, since `F` is then discontinuous in the unknowns; the indirect
//! method's jumps are of that kind but have, in the measured cases, a solution.)

use pontryagin::bvp::{solve, BvpGuess, BvpProblem, BvpSettings, BvpStatus};

/// `1/sqrt(3)`.
const SWITCH: f64 = 0.577_350_269_189_625_7;

fn speed() -> f64 {
    1.0 - 0.5 * (1.0 - SWITCH).powi(2)
}

struct Step;

impl BvpProblem for Step {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if t > SWITCH { 1.0 } else { 0.0 };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0] - 1.0;
    }
    fn rhs_jac(&self, _t: f64, _r: usize, _y: &[f64], _p: &[f64], dfdy: &mut [f64], _dfdp: &mut [f64]) -> bool {
        dfdy.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        true
    }
}

fn exact(t: f64) -> [f64; 2] {
    let s = (t - SWITCH).max(0.0);
    [speed() * t + 0.5 * s * s, speed() + s]
}

/// 7 intervals, so that no initial node sits on the switch; the guess is the straight line.
fn guess() -> BvpGuess {
    let mesh: Vec<f64> = (0..8).map(|k| f64::from(k) / 7.0).collect();
    let y = mesh.iter().flat_map(|&t| [t, 1.0]).collect();
    BvpGuess::new(mesh, y, vec![])
}

fn settings() -> BvpSettings {
    BvpSettings::default().with_tol(1e-6)
}

#[test]
fn a_jump_in_the_right_hand_side_is_located_and_accepted() {
    let s = settings();
    let sol = solve(&Step, &guess(), &s, None).unwrap();
    assert_eq!(sol.status, BvpStatus::Converged);
    // One narrow interval holds the jump, at the switch time.
    assert_eq!(sol.jumps.len(), 1, "{:?}", sol.jumps);
    assert!((sol.jumps[0] - SWITCH).abs() < 1e-8, "jump at {}", sol.jumps[0]);
    let floor = s.jump_floor(0.0, 1.0);
    let i = sol.mesh.windows(2).position(|w| w[0] <= sol.jumps[0] && sol.jumps[0] <= w[1]).unwrap();
    assert!(sol.mesh[i + 1] - sol.mesh[i] <= floor);
    assert!(sol.rms_residual[i] > s.tol, "the accepted interval keeps its residual {}", sol.rms_residual[i]);
    // Every other interval meets the tolerance.
    for (k, r) in sol.rms_residual.iter().enumerate() {
        assert!(k == i || *r <= s.tol, "interval {k}: {r}");
    }
    // The pieces are polynomials of degree <= 2, which the cubic collocation reproduces: the
    // error comes from the narrow interval only.
    let err = sol
        .mesh
        .iter()
        .enumerate()
        .flat_map(|(k, &t)| {
            let e = exact(t);
            [(sol.y[2 * k] - e[0]).abs(), (sol.y[2 * k + 1] - e[1]).abs()]
        })
        .fold(0.0_f64, f64::max);
    assert!(err < 1e-8, "max error {err:e}");
    // And the dense output between the nodes.
    for q in 0..=200 {
        let t = f64::from(q) / 200.0;
        let (y, e) = (sol.eval(t), exact(t));
        assert!((y[0] - e[0]).abs() < 1e-8 && (y[1] - e[1]).abs() < 1e-8, "t = {t}: {y:?} vs {e:?}");
    }
    // Few nodes: the jump costs two nodes per refinement, not a dense mesh.
    assert!(sol.n_nodes() < 60, "{} nodes", sol.n_nodes());
}

#[test]
fn without_the_jump_rule_residual_control_refines_down_to_rounding() {
    // Without the rule the interval holding the jump keeps its residual until it is so
    // narrow that the residual is at its round-off level (mesh::resolved_residuals), far
    // below the default floor, after many more refinements.
    let s = BvpSettings { jump_width: 0.0, ..settings() };
    let off = solve(&Step, &guess(), &s, None).unwrap();
    let on = solve(&Step, &guess(), &settings(), None).unwrap();
    assert!(off.jumps.is_empty());
    let narrowest = off.mesh.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    assert!(narrowest < 1e-3 * settings().jump_floor(0.0, 1.0), "narrowest {narrowest:e}");
    assert!(
        off.stats.mesh_refinements > on.stats.mesh_refinements + 5,
        "refinements without the rule {} vs with {}",
        off.stats.mesh_refinements,
        on.stats.mesh_refinements
    );
}

#[test]
fn a_smooth_problem_never_uses_the_rule() {
    // The shock layer at eps = 1e-4 (the narrowest smooth feature of the test problems):
    // the same mesh with and without the rule.
    let p = pontryagin::bvp::models::ShockLayer { eps: 1e-4, analytic: true };
    let g = BvpGuess::constant(&p, -1.0, 1.0, 11, &[0.0, 0.0], &[]);
    let on = solve(&p, &g, &settings(), None).unwrap();
    let off = solve(&p, &g, &BvpSettings { jump_width: 0.0, ..settings() }, None).unwrap();
    assert_eq!(on.status, BvpStatus::Converged);
    assert!(on.jumps.is_empty());
    assert_eq!(on.mesh, off.mesh);
    assert_eq!(on.y, off.y);
}

#[test]
fn jump_width_is_validated() {
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        let s = BvpSettings { jump_width: bad, ..settings() };
        let e = solve(&Step, &guess(), &s, None).unwrap_err();
        assert!(e.to_string().contains("jump_width"), "{e}");
    }
}

